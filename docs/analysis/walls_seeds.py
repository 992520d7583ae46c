"""Puts several evaluations of one recipe side by side (issue #32's training seeds): per
scenario or setting the successes / collisions with people / collisions with walls and group
intersections of each labelled table, then each one's totals and the mean [range] over them.

Each argument is `LABEL=PATH` to a `table.csv` of `cargo xtask eval ... --out DIR`; the rows of
the table's first method are read (so one model per evaluation, or the model of interest
first).

    python docs/analysis/walls_seeds.py seed1=out/walls_suite/table.csv \
        seed2=out/walls_suite_seed2/table.csv seed3=out/walls_suite_seed3/table.csv
"""

import csv
import sys

from walls_summary import KEYS, TOTALS_HEADER, cell, totals_line


def read(path: str) -> dict[str, dict[str, float]]:
    """The first method's rows: setting -> counts (a table without walls has no wall column)."""
    rows = list(csv.DictReader(open(path)))
    if not rows:
        raise SystemExit(f"{path}: no rows")
    first = rows[0]["method"]
    out: dict[str, dict[str, float]] = {}
    for r in rows:
        if r["method"] != first:
            continue
        c = {k: float(r.get(k) or 0) for k in KEYS}
        if "collision_pedestrian" not in r:
            c["collision_pedestrian"] = float(r["collision"])
        c["trials"] = float(r["success"]) + float(r["collision"]) + float(r["timeout"])
        out[r["setting"]] = c
    return out


def spread(values: list[float], fmt: str = ".0f") -> str:
    mean = sum(values) / len(values)
    mean_fmt = ".1f" if fmt == ".0f" else fmt
    return f"{mean:{mean_fmt}} [{min(values):{fmt}}–{max(values):{fmt}}]"


def main(args: list[str]) -> None:
    if not args or any("=" not in a for a in args):
        raise SystemExit(__doc__)
    tables = {label: read(path) for label, path in (a.split("=", 1) for a in args)}
    labels = list(tables)
    settings = list(dict.fromkeys(s for t in tables.values() for s in t))
    print("| scenario | " + " | ".join(labels) + " | successes, mean [range] |")
    print("|---" * (len(labels) + 2) + "|")
    for s in settings:
        cells, successes = [], []
        for label in labels:
            c = tables[label].get(s)
            if c is None:
                cells.append("–")
                continue
            successes.append(c["success"])
            cells.append(cell(c))
        print(f"| {s} | " + " | ".join(cells) + f" | {spread(successes)} |")
    print()
    print(TOTALS_HEADER.replace("| policy |", "| run |", 1))
    totals = {
        label: {k: sum(c[k] for c in t.values()) for k in KEYS + ("trials",)}
        for label, t in tables.items()
    }
    for label, t in totals.items():
        print(totals_line(label, t))
    share = [100 * t["success"] / t["trials"] for t in totals.values()]
    walls = [100 * t["collision_wall"] / t["trials"] for t in totals.values()]
    print(
        f"| mean [range] | {spread(share, '.1f')} % | "
        f"{spread([t['collision_pedestrian'] for t in totals.values()])} | "
        f"{spread(walls, '.2f')} % | {spread([t['timeout'] for t in totals.values()])} | "
        f"{spread([t['group_intersections'] for t in totals.values()])} |"
    )


if __name__ == "__main__":
    main(sys.argv[1:])
