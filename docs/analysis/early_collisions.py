"""Early collisions of a learned policy, from `cargo xtask eval --trajectories` output.

Usage (standard library only):
    cargo xtask eval --policy learned=models/group_aware_single10.safetensors \
        --config configs/paper.toml --setting single --humans 10 --seed 1000 \
        --trajectories --out runs/early
    python3 docs/analysis/early_collisions.py runs/early/trajectories.jsonl

For every collision that ends within `--within` seconds (default 1 s) it prints the
colliding pedestrian's start relative to the robot, the robot's first velocity, and whether
that first move alone meets a pedestrian standing at its start (robot and pedestrian discs,
the robot moving in a straight line for one step): such a collision is the policy's own,
whatever the pedestrians then do, and the robot's start distance to the nearest group's
convex hull (the reward's group term applies below 0.6 m). See docs/results.md.
"""

import argparse
import json
import math


def segment_point_distance(a, b, p):
    """Distance from point p to the segment a-b."""
    ab = (b[0] - a[0], b[1] - a[1])
    ap = (p[0] - a[0], p[1] - a[1])
    den = ab[0] * ab[0] + ab[1] * ab[1]
    t = 0.0 if den == 0 else max(0.0, min(1.0, (ap[0] * ab[0] + ap[1] * ab[1]) / den))
    q = (a[0] + t * ab[0], a[1] + t * ab[1])
    return math.dist(q, p)


def hull(points):
    """Convex hull (counter-clockwise, Andrew's monotone chain)."""
    pts = sorted(set(map(tuple, points)))
    if len(pts) < 3:
        return pts

    def cross(o, a, b):
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower, upper = [], []
    for p in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 0:
            lower.pop()
        lower.append(p)
    for p in reversed(pts):
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 0:
            upper.pop()
        upper.append(p)
    return lower[:-1] + upper[:-1]


def hull_distance(poly, p):
    """Distance from p to a convex polygon (0 inside)."""
    if len(poly) == 1:
        return math.dist(poly[0], p)
    edges = list(zip(poly, poly[1:] + poly[:1])) if len(poly) > 2 else [(poly[0], poly[1])]
    inside = len(poly) > 2 and all(
        (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0]) >= 0 for a, b in edges
    )
    return 0.0 if inside else min(segment_point_distance(a, b, p) for a, b in edges)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("trajectories")
    ap.add_argument("--within", type=float, default=1.0)
    ap.add_argument("--d-group", type=float, default=0.6, help="a group's space (reward.d_group)")
    args = ap.parse_args()
    keys = ["trials", "collisions", "early", "own", "behind", "space", "starts_in_space", "their_collisions", "forward"]
    summary = {}
    for line in open(args.trajectories):
        r = json.loads(line)
        pol = f"{r['policy']} {r['setting']}"
        s = summary.setdefault(pol, dict.fromkeys(keys, 0))
        s["trials"] += 1
        reach = r["robot_radius"] + r["human_radius"]
        rs = r["robot_start"]
        d_group = min(
            (hull_distance(hull([r["human_starts"][i] for i in g]), rs) for g in r["groups"] if len(g) > 1),
            default=math.inf,
        )
        in_space = d_group < args.d_group
        s["starts_in_space"] += in_space
        if in_space:
            # First move "forward": more than 0.5 m/s of it towards the goal.
            g, v = r["robot_goal"], r["steps"][0]["robot_velocity"]
            to_goal = (g[0] - rs[0], g[1] - rs[1])
            s["forward"] += (v[0] * to_goal[0] + v[1] * to_goal[1]) / math.hypot(*to_goal) > 0.5
        if r["outcome"] != "collision":
            continue
        s["collisions"] += 1
        s["their_collisions"] += in_space
        last = r["steps"][-1]
        if last["time"] > args.within + 1e-9:
            continue
        s["early"] += 1
        first = r["steps"][0]
        end = first["robot_position"]
        own = any(segment_point_distance(rs, end, h) < reach for h in r["human_starts"])
        k = min(range(len(last["human_distances"])), key=lambda i: last["human_distances"][i])
        h = r["human_starts"][k]
        rel = (h[0] - rs[0], h[1] - rs[1])
        # "Behind": on the far side of the robot from its goal.
        goal = r["robot_goal"]
        ahead = (goal[0] - rs[0]) * rel[0] + (goal[1] - rs[1]) * rel[1]
        s["own"] += own
        s["space"] += in_space
        s["behind"] += ahead < 0
        v = first["robot_velocity"]
        print(
            f"{pol:<26} trial {r['trial']:>3}  t = {last['time']:.2f} s  pedestrian at "
            f"{math.hypot(*rel):.2f} m, {math.degrees(math.atan2(rel[1], rel[0])):4.0f} deg  "
            f"start {d_group:.2f} m from a group's hull  "
            f"first velocity ({v[0]:5.2f}, {v[1]:5.2f})  first move meets a standing pedestrian: "
            f"{'yes' if own else 'no'}"
        )
    for pol, s in summary.items():
        print(
            f"{pol}: {s['collisions']} collisions in {s['trials']} trials, {s['early']} within "
            f"{args.within:g} s; of those, the colliding pedestrian started behind the robot in "
            f"{s['behind']}, the robot started within {args.d_group:g} m of a group's hull (its space) in "
            f"{s['space']}, and the first move alone meets a standing pedestrian in {s['own']}. "
            f"The robot started in a group's space in {s['starts_in_space']} trials, "
            f"{s['their_collisions']} of them collisions; its first move there was forward in "
            f"{s['forward']}."
        )


if __name__ == "__main__":
    main()
