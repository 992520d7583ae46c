"""Summarises a suite table (`cargo xtask eval --scenario all ... --out DIR`, its
`table.csv`) against issue #32's targets: per scenario and policy the successes /
collisions with people / collisions with walls and group intersections; per policy the
totals over the suite (successes, collisions with people and with walls, timeouts, group
intersections); and the scenarios where the first policy succeeds less often than ORCA or
the social-force robot.

    python docs/analysis/walls_summary.py docs/walls/suite_seed1000.csv
"""

import csv
import sys
from collections import defaultdict

KEYS = ("success", "collision_pedestrian", "collision_wall", "timeout", "group_intersections")
TOTALS_HEADER = (
    "| policy | success | coll. (people) | coll. (walls) | timeouts | group intersections |\n"
    "|---|---|---|---|---|---|"
)


def cell(c: dict[str, float]) -> str:
    """A table cell: successes / collisions with people / with walls, group intersections."""
    return (
        f"{c['success']:.0f} / {c['collision_pedestrian']:.0f} / "
        f"{c['collision_wall']:.0f}, {c['group_intersections']:.0f}"
    )


def totals_line(label: str, t: dict[str, float]) -> str:
    """A row of totals over a suite (`trials` is the number of trials)."""
    n = t["trials"]
    return (
        f"| {label} | {t['success']:.0f} / {n:.0f} ({100 * t['success'] / n:.1f} %) "
        f"| {t['collision_pedestrian']:.0f} | {t['collision_wall']:.0f} "
        f"({100 * t['collision_wall'] / n:.2f} %) | {t['timeout']:.0f} "
        f"| {t['group_intersections']:.0f} |"
    )


def main(path: str) -> None:
    rows = list(csv.DictReader(open(path)))
    methods = list(dict.fromkeys(r["method"] for r in rows))
    totals: dict[str, dict[str, float]] = defaultdict(lambda: defaultdict(float))
    cells: dict[str, dict[str, str]] = defaultdict(dict)
    success: dict[str, dict[str, float]] = defaultdict(dict)
    for r in rows:
        t = totals[r["method"]]
        for k in KEYS:
            t[k] += float(r[k])
        t["trials"] += float(r["success"]) + float(r["collision"]) + float(r["timeout"])
        success[r["setting"]][r["method"]] = float(r["success"])
        cells[r["setting"]][r["method"]] = cell({k: float(r[k]) for k in KEYS})
    print("| scenario | " + " | ".join(methods) + " |")
    print("|---" * (len(methods) + 1) + "|")
    for scenario, by in cells.items():
        print(f"| {scenario} | " + " | ".join(by.get(m, "–") for m in methods) + " |")
    print()
    print(TOTALS_HEADER)
    for method, t in totals.items():
        print(totals_line(method, t))
    first = methods[0]
    print()
    for scenario, by in success.items():
        better = {m: v for m, v in by.items() if m in ("orca", "social-force") and v > by[first]}
        if better:
            print(f"{scenario}: {first} {by[first]:.0f} below {better}")


if __name__ == "__main__":
    main(sys.argv[1])
