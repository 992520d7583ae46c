"""SARL's value along a straight approach to the goal with nobody near.

    pip install .   # the groupnav package
    python docs/analysis/sarl_value_probe.py models/sarl.safetensors [OLD_MODEL ...]

For each model: V(s) of its value network with the robot d metres below its goal, moving
towards it at full speed, one pedestrian standing 20 m away; beside it the true value of
that state under the model's training reward when the robot keeps going straight
(progress C_prog per metre, C_goal on arrival within d_coll, discount γ^(Δt·v_pref) per
step). A value network whose V is not monotone in d, or above the true value, makes
staying outside the goal look better than arriving.
"""

from __future__ import annotations

import math
import sys

import numpy as np

import groupnav

DT, V_PREF = 0.25, 1.0


def true_value(d: float, reward: dict, gamma: float) -> float:
    g = gamma ** (DT * V_PREF)
    total, k = 0.0, 0
    while True:
        d_next = max(d - V_PREF * DT, 0.0)
        r = reward["progress"] * (d - d_next)
        arrived = d_next < reward["d_coll"]
        if arrived:
            r += reward["goal"]
        total += g**k * r
        if arrived:
            return total
        d, k = d_next, k + 1


def main(paths: list[str]) -> None:
    distances = [0.7, 0.85, 1.0, 1.5, 2.0, 3.0, 4.0, 6.0, 8.0]
    far = np.array([[20.0, -20.0, 0.0, 0.0]])
    for path in paths:
        policy = groupnav.Policy.load(path)
        meta = policy.config
        reward = meta["train_config"]["world"]["reward"]
        gamma = meta["acting"]["gamma"]
        rule = {k: meta["acting"].get(k, "(not recorded)") for k in ("propagation", "bootstrap")}
        print(f"{path}: {policy.name}, acting {rule}")
        print("| d (m) | V(s) | true value going straight |")
        print("|---|---|---|")
        values = []
        for d in distances:
            v = policy.value((0.0, 4.0 - d, 0.0, V_PREF), (0.0, 4.0), far)
            values.append(v)
            print(f"| {d:.2f} | {v:.3f} | {true_value(d, reward, gamma):.3f} |")
        monotone = all(a >= b for a, b in zip(values, values[1:]))
        print(f"V decreasing with distance: {monotone}; max V - true: "
              f"{max(v - true_value(d, reward, gamma) for d, v in zip(distances, values)):+.3f}\n")


if __name__ == "__main__":
    main(sys.argv[1:] or ["models/sarl.safetensors"])
