"""V(s) of one or more models on the states the first model's greedy policy visits in the
four training settings (40 episodes each of a scene seed): percentiles, and the states with
the most extreme values with their distance to the goal and largest input feature.

    python xtask/python/probe_values.py MODEL [MODEL ...] [--seed 1000] [--episodes 40]

Used for the collapse of the 14,000-iteration run (docs/results.md), with models made from
kept checkpoints by `cargo xtask train --fork-from CKPT --stop-after 1`.
"""
import argparse

import numpy as np

from groupnav.env import GroupCrossingEnv
from groupnav.policy import Policy


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("models", nargs="+")
    ap.add_argument("--seed", type=int, default=1000)
    ap.add_argument("--episodes", type=int, default=40)
    args = ap.parse_args()
    models = [(m, Policy.load(m)) for m in args.models]
    states = []
    for setting, humans in [("single", 5), ("single", 10), ("stochastic", 5), ("stochastic", 10)]:
        env = GroupCrossingEnv(setting=setting, humans=humans, max_humans=10)
        obs, _ = env.reset(seed=args.seed)
        for _ in range(args.episodes):
            done = False
            while not done:
                states.append(obs.copy())
                obs, _, term, trunc, _ = env.step(int(models[0][1].act(obs)[0]))
                done = term or trunc
            obs, _ = env.reset()
    s = np.stack(states).astype(np.float32)
    real = s[:, :, 13] > 0
    largest = np.where(real[..., None], np.abs(s[:, :, :13]), 0).max(axis=(1, 2))
    to_goal = s[:, 0, 0]
    print(f"{len(s)} states")
    for name, policy in models:
        _, v, _ = policy.forward(s)
        v = np.asarray(v).reshape(-1)
        q = np.percentile(v, [0, 1, 50, 99, 100])
        print(f"{name}: V percentiles 0/1/50/99/100 = {np.round(q, 3)}")
        for k in np.argsort(-np.abs(v - np.median(v)))[:5]:
            print(f"   V = {v[k]:.3f}, goal {to_goal[k]:.2f} m away, largest feature {largest[k]:.1f}")


if __name__ == "__main__":
    main()
