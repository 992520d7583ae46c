#!/bin/bash
# Behaviour check of a reshaping: the same commands with the xtask binary of an earlier
# commit and of this tree, compared bit for bit (git commits and wall-clock fields aside):
# a 30-iteration PPO run and a resumed one (model, checkpoint, log.csv), SARL's first three
# units, SocialNCE's first two (SOCIALNCE=1; a few minutes), and an evaluation of the
# shipped models and the built-in robots (results.json). Build the "before" binary first:
#   git worktree add /tmp/before 375e640 && (cd /tmp/before && cargo build --release -p xtask)
#   cargo build --release -p xtask
#   benches/behaviour_ab.sh /tmp/before target/release/xtask /tmp/behaviour
# BEFORE is the earlier checkout (its binary in BEFORE/target/release/xtask), AFTER this
# tree's binary; every run starts from its own checkout's root.
set -euo pipefail
before_tree=$(cd "$1" && pwd)
after_bin=$(realpath "$2")
out=$3
before_bin=$before_tree/target/release/xtask
after_tree=$(cd "$(dirname "$0")/.." && pwd)
export RAYON_NUM_THREADS=${RAYON_NUM_THREADS:-2}
rm -rf "$out" && mkdir -p "$out"

runs() { # $1 tree, $2 binary, $3 label
  cd "$1"
  "$2" train --iterations 30 --out "$out/$3/ppo" >/dev/null 2>&1
  "$2" train --iterations 30 --stop-after 13 --out "$out/$3/ppo-resumed" >/dev/null 2>&1
  "$2" train --iterations 30 --resume --out "$out/$3/ppo-resumed" >/dev/null 2>&1
  "$2" train --config configs/train/sarl.toml --stop-after 3 --out "$out/$3/sarl" >/dev/null 2>&1
  if [ "${SOCIALNCE:-0}" = 1 ]; then
    "$2" train --config configs/train/socialnce.toml --stop-after 2 --out "$out/$3/snce" >/dev/null 2>&1
  fi
  "$2" eval --config configs/paper.toml --trials 10 --out "$out/$3/eval" \
    --policy learned=models/group_aware.safetensors --policy learned=models/sarl.safetensors \
    --policy learned=models/socialnce.safetensors --policy learned=models/groupnav.safetensors \
    --policy orca --policy social-force --policy straight >/dev/null 2>&1
}
runs "$before_tree" "$before_bin" before
runs "$after_tree" "$after_bin" after

python3 - "$out" <<'PY'
import csv, json, struct, sys
from pathlib import Path
out = Path(sys.argv[1])
TIMES = {"wall_s", "env_steps_per_s", "sim_s", "rollout_s", "update_s", "act_s"}

def safetensors(p):
    b = p.read_bytes(); n = struct.unpack("<Q", b[:8])[0]
    head = json.loads(b[8:8 + n]); meta = head.pop("__metadata__", {})
    for k, v in meta.items():
        try:
            m = json.loads(v)
        except ValueError:
            continue
        if isinstance(m, dict):
            m.pop("git_commit", None); m.get("extra", {}).pop("git_commit", None)
        meta[k] = m
    return head, meta, b[8 + n:]

def log(p):
    rows = list(csv.DictReader(p.open()))
    return [{k: v for k, v in r.items() if k not in TIMES} for r in rows], list(rows[0])

ok = True
for run in sorted(p.name for p in (out / "before").iterdir()):
    a, b = out / "before" / run, out / "after" / run
    if run == "eval":
        ra, rb = (json.loads((d / "results.json").read_text()) for d in (a, b))
        for r in (ra, rb):
            for k in ("git_commit", "evaluation_s", "wall_s"):
                r.pop(k, None)
        same = {"results.json": ra == rb}
    else:
        same = {f: safetensors(a / f) == safetensors(b / f)
                for f in ("model.safetensors", "checkpoint.safetensors")}
        same["log.csv (timings aside)"] = log(a / "log.csv") == log(b / "log.csv")
    for what, s in same.items():
        print(f"{run:12} {what:26} {'same' if s else 'DIFFERS'}")
        ok &= s
sys.exit(0 if ok else 1)
PY
