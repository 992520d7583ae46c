#!/bin/bash
# The crowd-scale timings of docs/perf.md (issue #18), into folder $1 (default target/bench):
#  vs_pysf.txt     `cargo xtask bench socialforce --vs-pysocialforce`, both profiles
#  ab_exact.txt    the bit-exact profile's lanes against its scalar loop, interleaved
#                  (SOCIALFORCE_SIMD=avx512 | avx2 | portable; portable takes the scalar loop)
#  ab_corrected.txt the corrected profile at 200 and 1000 agents on each instruction set
#  hyperfine.txt   whole processes over a 200-agent scene, 100 steps, against PySocialForce
# Needs the release build (cargo build --release -p xtask), PySocialForce in
# target/pysocialforce-venv (as for --vs-pysocialforce) and hyperfine (apt-get install
# hyperfine). Run it with nothing else on the machine.
set -euo pipefail
out=${1:-target/bench}
mkdir -p "$out"
x=target/release/xtask
py=target/pysocialforce-venv/bin/python
lscpu | grep -E "Model name|^CPU\(s\)" > "$out/machine.txt"
date >> "$out/machine.txt"
$x bench socialforce --vs-pysocialforce --passes 3 --budget 0.3 > "$out/vs_pysf.txt" 2>&1
: > "$out/ab_exact.txt"
: > "$out/ab_corrected.txt"
for k in 1 2 3; do
  for v in avx512 avx2 portable; do
    SOCIALFORCE_SIMD=$v $x bench socialforce --filter pysocialforce/n --passes 1 --budget 0.2 2>&1 |
      sed "s/^/$v $k /" >> "$out/ab_exact.txt"
  done
done
for k in 1 2 3; do
  for v in avx512 avx2; do
    SOCIALFORCE_SIMD=$v $x bench socialforce --filter corrected/n --passes 1 --budget 0.2 2>&1 |
      grep -E "n200|n1000" | sed "s/^/$v $k /" >> "$out/ab_corrected.txt"
  done
done
$x sf-replay --crowd 200 --write target/crowd200.json --steps 100 > /dev/null
hyperfine -N -w 1 -r 5 --export-json "$out/hyperfine.json" \
  "$x sf-replay target/crowd200.json --profile corrected" \
  "$x sf-replay target/crowd200.json --profile pysocialforce" \
  "env SOCIALFORCE_SIMD=portable $x sf-replay target/crowd200.json --profile pysocialforce" \
  "$py xtask/python/replay_pysocialforce.py target/crowd200.json" > "$out/hyperfine.txt" 2>&1
date >> "$out/machine.txt"
