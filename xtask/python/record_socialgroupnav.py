"""Records golden data for the paper's world: PySocialForce 1.1.2 driven the way the authors'
environment (SocialGroupNav, `CentralizedSocialForce` in crowd_sim/envs/policy/socialforce.py)
drives it, so that `crowdnav`'s `humans.dynamics = "socialgroupnav"` can be checked without
Python (crates/crowdnav/tests/golden/socialgroupnav.json).

Every environment step:
  * each agent (pedestrians, then the visible robot last) gets its preferred velocity: the
    vector to its goal, scaled to unit length when it is longer than 1 m;
  * a fresh `pysocialforce.Simulator` is built from (position, preferred velocity, goal) with
    the multi-member groups and no obstacles, and stepped once (its code defaults: 0.4 s, max
    speed 1.3 x |preferred velocity|);
  * each pedestrian's new velocity is its action, and it moves by velocity x 0.25 s; the
    robot moves by its own (scripted) action.

Scenes follow the authors' circle crossing: Poisson(1.2)+1 group sizes (or one group), one
centre per group on the 4 m circle, goal -100 x centre shared by the members, members placed
from the centre and nudged by 0.3 m random steps until 0.8 m clear of everyone placed (the
robot included), the nudged position carried over to the next member (the aliasing of the
original). The robot walks straight to its goal at a scripted speed; its actions are recorded
so that the Rust test replays them exactly.

Usage (inside a venv with pysocialforce==1.1.2, numba, scipy, toml):
  python xtask/python/record_socialgroupnav.py > crates/crowdnav/tests/golden/socialgroupnav.json
"""
import json
import logging
import platform
import sys

import numpy as np
import numba
import pysocialforce as psf

logging.getLogger().setLevel(logging.WARNING)
for handler in list(logging.getLogger().handlers):
    logging.getLogger().removeHandler(handler)

DT = 0.25
RADIUS = 0.3
CLEARANCE = RADIUS + RADIUS + 0.2
CIRCLE = 4.0


def sample_scene(rng, n_humans, single):
    if single:
        sizes = [n_humans]
    else:
        sizes = []
        while True:
            size = int(rng.poisson(1.2)) + 1
            if sum(sizes) + size > n_humans:
                if n_humans > sum(sizes):
                    sizes.append(n_humans - sum(sizes))
                break
            sizes.append(size)
    robot_start = np.array([0.0, -CIRCLE])
    robot_goal = np.array([0.0, CIRCLE])
    starts, goals, groups = [], [], []
    for size in sizes:
        angle = rng.random() * np.pi * 2
        centre = CIRCLE * np.array([np.cos(angle), np.sin(angle)])
        goal = -100.0 * centre
        first = len(starts)
        pos = centre.copy()
        for _ in range(size):
            while any(np.linalg.norm(pos - q) < CLEARANCE for q in [robot_start] + starts):
                vec = rng.random(2) - 0.5
                pos = pos + vec / np.linalg.norm(vec) * RADIUS
            starts.append(pos.copy())
            goals.append(goal.copy())
        groups.append(list(range(first, first + size)))
    return starts, goals, groups, robot_start, robot_goal


def preferred(p, g):
    velocity = np.array((g[0] - p[0], g[1] - p[1]))
    speed = np.linalg.norm(velocity)
    return velocity / speed if speed > 1 else velocity


def rollout(starts, goals, groups, robot_start, robot_goal, robot_speed, steps):
    n = len(starts)
    pos = [np.array(s, dtype=np.float64) for s in starts]
    vel = [np.zeros(2) for _ in starts]
    robot = np.array(robot_start, dtype=np.float64)
    multi = [g for g in groups if len(g) > 1]
    frames_p = [[list(map(float, p)) for p in pos]]
    frames_v = [[list(map(float, v)) for v in vel]]
    actions, social, total, robot_frames = [], [], [], [list(map(float, robot))]
    for _ in range(steps):
        agents = list(zip(pos, goals)) + [(robot, robot_goal)]
        state = []
        for p, g in agents:
            pv = preferred(p, g)
            state.append((p[0], p[1], pv[0], pv[1], g[0], g[1]))
        sim = psf.Simulator(np.array(state), groups=multi, obstacles=None)
        forces = [f.get_force() for f in sim.forces]
        sim.step()
        new_v = [np.array(sim.peds.state[i, 2:4]) for i in range(n)]
        social.append([[float(x) for x in row] for row in forces[1]])
        total.append([[float(x) for x in row] for row in sum(forces)])
        to_goal = robot_goal - robot
        dist = np.linalg.norm(to_goal)
        a = to_goal / dist * min(robot_speed, dist / DT) if dist > 0 else np.zeros(2)
        actions.append([float(a[0]), float(a[1])])
        for i in range(n):
            pos[i] = np.array((pos[i][0] + new_v[i][0] * DT, pos[i][1] + new_v[i][1] * DT))
            vel[i] = new_v[i]
        robot = np.array((robot[0] + a[0] * DT, robot[1] + a[1] * DT))
        frames_p.append([list(map(float, p)) for p in pos])
        frames_v.append([list(map(float, v)) for v in vel])
        robot_frames.append(list(map(float, robot)))
    return {
        "robot_actions": actions,
        "robot_positions": robot_frames,
        "human_positions": frames_p,
        "human_velocities": frames_v,
        "forces_social": social,
        "forces_total": total,
    }


def main():
    cases = [
        ("single_5", 5, True, 11, 0.9, 60),
        ("stochastic_5", 5, False, 12, 0.9, 60),
        ("single_10", 10, True, 13, 0.7, 60),
        ("stochastic_10", 10, False, 14, 0.7, 60),
        ("stochastic_10_slow_robot", 10, False, 15, 0.3, 60),
    ]
    scenes = []
    for name, n, single, seed, speed, steps in cases:
        rng = np.random.default_rng(seed)
        starts, goals, groups, rs, rg = sample_scene(rng, n, single)
        rec = rollout(starts, goals, groups, rs, rg, speed, steps)
        scenes.append({
            "name": name,
            "human_starts": [list(map(float, s)) for s in starts],
            "human_goals": [list(map(float, g)) for g in goals],
            "groups": groups,
            "robot_start": list(map(float, rs)),
            "robot_goal": list(map(float, rg)),
            "steps": steps,
            **rec,
        })
    # A hand-built scene where goals lie within 1 m (the raw preferred-velocity branch) and
    # pedestrians arrive (PySocialForce's 0.5 m stop).
    starts = [np.array([-1.5, 0.2]), np.array([-1.5, -0.6]), np.array([2.0, 1.0])]
    goals = [np.array([0.5, 0.4]), np.array([0.5, -0.4]), np.array([1.2, 1.5])]
    rec = rollout(starts, goals, [[0, 1], [2]], np.array([0.0, -4.0]), np.array([0.0, 4.0]), 0.8, 24)
    scenes.append({
        "name": "near_goals",
        "human_starts": [list(map(float, s)) for s in starts],
        "human_goals": [list(map(float, g)) for g in goals],
        "groups": [[0, 1], [2]],
        "robot_start": [0.0, -4.0],
        "robot_goal": [0.0, 4.0],
        "steps": 24,
        **rec,
    })
    out = {
        "format": "groupnav-socialgroupnav-golden/1",
        "description": __doc__.strip().splitlines()[0],
        "generator": {
            "pysocialforce": psf.__version__ if hasattr(psf, "__version__") else "1.1.2",
            "numpy": np.__version__,
            "numba": numba.__version__,
            "python": platform.python_version(),
            "machine": platform.machine(),
        },
        "time_step": DT,
        "human_radius": RADIUS,
        "robot_radius": RADIUS,
        "scenes": scenes,
    }
    json.dump(out, sys.stdout, separators=(",", ":"))
    sys.stdout.write("\n")


if __name__ == "__main__":
    main()
