#!/bin/bash
# Interleaved before/after timing of `cargo xtask bench socialforce` cases (docs/perf.md):
# for each case, the two xtask binaries alternately, three times each; prints the median of
# each and the ratio. Build the "before" binary from an older commit first, e.g.
#   git worktree add /tmp/before 6735e65 && (cd /tmp/before && cargo build --release -p xtask)
#   benches/ab_socialforce.sh /tmp/before/target/release/xtask target/release/xtask
set -euo pipefail
before=$1
after=$2
cases=${CASES:-"corrected/n5/open corrected/n5/walls corrected/n10/open corrected/n10/walls corrected/n20/open corrected/n50/open corrected/n200/open corrected/n200/walls corrected/n1000/walls corrected-cut8m/n5/open corrected-cut8m/n10/walls corrected-cut8m/n200/open"}
time_case() {
  "$1" bench socialforce --filter "$2" --passes 1 --budget 0.2 2>&1 | awk -v c="$2" '$1 == c {print $3}'
}
median() { printf '%s\n' "$@" | sort -g | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}'; }
printf '%-28s %10s %10s %8s\n' case before after speedup
for c in $cases; do
  b=(); a=()
  for _ in 1 2 3; do
    b+=("$(time_case "$before" "$c")")
    a+=("$(time_case "$after" "$c")")
  done
  mb=$(median "${b[@]}"); ma=$(median "${a[@]}")
  printf '%-28s %10s %10s %7.2fx\n' "$c" "$mb" "$ma" "$(awk -v b="$mb" -v a="$ma" 'BEGIN {print b / a}')"
done
