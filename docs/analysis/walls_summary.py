"""Summarises a suite table (`cargo xtask eval --scenario all ... --out DIR`, its
`table.csv`) against issue #32's targets: per policy the totals over the suite (successes,
collisions with people and with walls, timeouts, group intersections), with and without
`narrow_hallway`, and the scenarios where the first policy succeeds less often than ORCA or
the social-force robot.

    python docs/analysis/walls_summary.py docs/walls/suite_seed1000.csv
"""

import csv
import sys
from collections import defaultdict

KEYS = ("success", "collision_pedestrian", "collision_wall", "timeout", "group_intersections")


def main(path: str) -> None:
    rows = list(csv.DictReader(open(path)))
    totals: dict[tuple[str, bool], dict[str, float]] = defaultdict(lambda: defaultdict(float))
    success: dict[str, dict[str, float]] = defaultdict(dict)
    for r in rows:
        for all_of_it in (True, False):
            if not all_of_it and r["setting"] == "narrow_hallway":
                continue
            t = totals[(r["method"], all_of_it)]
            for k in KEYS:
                t[k] += float(r[k])
            t["trials"] += float(r["success"]) + float(r["collision"]) + float(r["timeout"])
        success[r["setting"]][r["method"]] = float(r["success"])
    print("| policy | scenarios | success | coll. (people) | coll. (walls) | timeouts | group intersections |")
    print("|---|---|---|---|---|---|---|")
    for (method, all_of_it), t in totals.items():
        n = t["trials"]
        which = "all 23" if all_of_it else "22 (no narrow_hallway)"
        print(f"| {method} | {which} | {t['success']:.0f} / {n:.0f} ({100 * t['success'] / n:.1f} %) "
              f"| {t['collision_pedestrian']:.0f} | {t['collision_wall']:.0f} ({100 * t['collision_wall'] / n:.2f} %) "
              f"| {t['timeout']:.0f} | {t['group_intersections']:.0f} |")
    first = rows[0]["method"]
    print()
    for scenario, by in success.items():
        better = {m: v for m, v in by.items() if m in ("orca", "social-force") and v > by[first]}
        if better:
            print(f"{scenario}: {first} {by[first]:.0f} below {better}")


if __name__ == "__main__":
    main(sys.argv[1])
