"""Tunes the shield's horizon and margin on the validation scenes (seed 1000) and prints
one row per choice: successes / collisions / timeouts and group intersections per setting,
for `models/groupnav.safetensors` behind the shield (docs/deploy.md, "A safety layer").

    python docs/analysis/shield_tune.py [XTASK] [--seed 1000] [--model PATH]

XTASK defaults to target/release/xtask (build it with cargo build --release -p xtask).
The rule (fixed before the run): fewest collisions summed over the four settings, then most
successes, then fewest group intersections, then the shorter horizon and smaller margin."""

import argparse
import json
import subprocess
import tempfile
from pathlib import Path

HORIZONS = [0.5, 1.0, 1.5, 2.0]
MARGINS = [0.0, 0.05, 0.1, 0.2]


def row(xtask: str, policy: str, seed: int) -> list[tuple[int, int, int, int]]:
    with tempfile.TemporaryDirectory() as out:
        subprocess.run([xtask, "eval", "--policy", policy, "--config", "configs/paper.toml",
                        "--seed", str(seed), "--trials", "250", "--out", out],
                       check=True, capture_output=True)
        d = json.loads((Path(out) / "results.json").read_text())
    cells = []
    for s in d["settings"]:
        m = s["policies"][0]["metrics"]
        t = lambda k: int(round(m[f"eval/{k}"]["total"]))  # noqa: E731
        cells.append((t("success"), t("collision"), t("timeout"), t("group_intersections")))
    return cells


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("xtask", nargs="?", default="target/release/xtask")
    ap.add_argument("--seed", type=int, default=1000)
    ap.add_argument("--model", default="models/groupnav.safetensors")
    args = ap.parse_args()
    results = {}
    bare = row(args.xtask, f"learned={args.model}", args.seed)
    print("| horizon, margin | single/5 | single/10 | stochastic/5 | stochastic/10 |")
    print("|---|---|---|---|---|")
    fmt = lambda cells: " | ".join(f"{s} / {c} / {t}, {g}" for s, c, t, g in cells)  # noqa: E731
    print(f"| no shield | {fmt(bare)} |")
    for h in HORIZONS:
        for m in MARGINS:
            cells = row(args.xtask, f"learned={args.model}+shield={h},{m}", args.seed)
            results[(h, m)] = cells
            print(f"| {h} s, {m} m | {fmt(cells)} |", flush=True)
    key = lambda hm: (sum(c[1] for c in results[hm]), -sum(c[0] for c in results[hm]),  # noqa: E731
                      sum(c[3] for c in results[hm]), hm[0], hm[1])
    best = min(results, key=key)
    print(f"\nchosen: horizon {best[0]} s, margin {best[1]} m")


if __name__ == "__main__":
    main()
