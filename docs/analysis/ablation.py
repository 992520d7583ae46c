"""The ablation table of groupnav's recipe (issue #17, docs/results.md): each model file
evaluated by `cargo xtask eval` in the paper's world on the validation scenes (seed 1000,
250 trials per setting; never Table I's seed 0), one row per model, and for rows that
group several seeds, their mean and range.

    python docs/analysis/ablation.py [--seed 1000] [--trials 250] [--out target/ablation] \
        "LABEL=MODEL[,MODEL...]" ...

Each cell is successes / collisions / timeouts, group intersections. Needs the release
build (`cargo build --release -p xtask`); only the Python standard library.
"""
import argparse
import json
import os
import statistics
import subprocess
import sys

SETTINGS = ["single/5", "single/10", "stochastic/5", "stochastic/10"]
COUNTS = ["eval/success", "eval/collision", "eval/timeout", "eval/group_intersections"]


def evaluate(model: str, seed: int, trials: int, out: str) -> dict:
    """Counts per setting for one model: {setting: [successes, collisions, timeouts, gi]}."""
    folder = os.path.join(out, model.replace("/", "_").removesuffix(".safetensors"))
    results = os.path.join(folder, "results.json")
    if not os.path.exists(results):
        cmd = ["target/release/xtask", "eval", "--policy", f"learned={model}",
               "--config", "configs/paper.toml", "--seed", str(seed),
               "--trials", str(trials), "--out", folder]
        subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
    with open(results) as f:
        report = json.load(f)
    if report["seed"] != seed or report["trials"] != trials:
        sys.exit(f"{results}: seed/trials differ from --seed/--trials; remove the folder")
    counts = {}
    for s in report["settings"]:
        metrics = s["policies"][0]["metrics"]
        counts[s["setting"]] = [round(sum(metrics[k]["values"])) for k in COUNTS]
    return counts


def cell(values: list) -> str:
    s, c, t, g = values
    return f"{s} / {c} / {t}, {g}"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("rows", nargs="+", help="LABEL=MODEL[,MODEL...]")
    ap.add_argument("--seed", type=int, default=1000)
    ap.add_argument("--trials", type=int, default=250)
    ap.add_argument("--out", default="target/ablation")
    args = ap.parse_args()
    if args.seed == 0:
        sys.exit("--seed 0 is Table I's: the ablation is chosen on validation scenes")
    print("| row | " + " | ".join(SETTINGS) + " |")
    print("|---|" + "---|" * len(SETTINGS))
    for row in args.rows:
        label, _, models = row.partition("=")
        runs = [evaluate(m, args.seed, args.trials, args.out) for m in models.split(",")]
        for m, counts in zip(models.split(","), runs):
            name = label if len(runs) == 1 else f"{label}: `{m}`"
            print(f"| {name} | " + " | ".join(cell(counts[s]) for s in SETTINGS) + " |")
        if len(runs) > 1:
            cells = []
            for s in SETTINGS:
                parts = []
                for k in range(4):
                    xs = [r[s][k] for r in runs]
                    parts.append(f"{statistics.mean(xs):.1f} [{min(xs)}–{max(xs)}]")
                cells.append(f"{parts[0]} / {parts[1]} / {parts[2]}, {parts[3]}")
            print(f"| {label}: mean [range] of {len(runs)} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
