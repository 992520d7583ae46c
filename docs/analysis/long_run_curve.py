"""The long-run figure of groupnav's recipe (issue #17, docs/results.md): value loss per
iteration and periodic validation success (50 trials per setting, seed 1000) of PPO runs,
from their `log.csv` (or `.csv.gz`) files, one line each.

    python docs/analysis/long_run_curve.py --out docs/figures/long_run_groupnav.png \
        "LABEL=LOG" ...

Needs numpy and matplotlib.
"""
import argparse
import csv
import gzip

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def read(path: str):
    opener = gzip.open if path.endswith(".gz") else open
    with opener(path, "rt", newline="") as f:
        rows = list(csv.DictReader(f))
    it = np.array([int(r["iteration"]) for r in rows])
    vl = np.array([float(r["value_loss"]) for r in rows])
    ev = [(int(r["iteration"]), float(r["eval_success_rate"]))
          for r in rows if r["eval_success_rate"]]
    return it, vl, np.array(ev).reshape(-1, 2)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("runs", nargs="+", help="LABEL=LOG")
    ap.add_argument("--out", required=True)
    args = ap.parse_args()
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(10, 7), sharex=True)
    for run in args.runs:
        label, _, path = run.partition("=")
        it, vl, ev = read(path)
        # The value loss of single iterations, as a running maximum over 50 iterations
        # (spikes are what matters).
        width = 50
        peaks = np.array([vl[max(0, k - width + 1):k + 1].max() for k in range(len(vl))])
        (line,) = top.plot(it, peaks, lw=0.8, label=label)
        bottom.plot(ev[:, 0], ev[:, 1], lw=0.9, marker=".", ms=3, color=line.get_color(),
                    label=label)
    top.set_yscale("log")
    top.axhline(1.0, color="grey", lw=0.6, ls="--")
    top.set_ylabel("value loss (max over 50 iterations)")
    top.legend(fontsize=8)
    bottom.axhline(0.9, color="grey", lw=0.6, ls="--")
    bottom.axvline(5000, color="grey", lw=0.6, ls=":")
    bottom.set_ylim(0, 1.02)
    bottom.set_ylabel("validation success (greedy, 200 trials)")
    bottom.set_xlabel("PPO iteration (1024 environment steps each)")
    fig.tight_layout()
    fig.savefig(args.out, dpi=110)


if __name__ == "__main__":
    main()
