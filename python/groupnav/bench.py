"""``python -m groupnav.bench [--json]``: the Python package's speed, side by side in one run.

- the vectorised environment (64 × 10 pedestrians, paper's world, random actions drawn in
  Python) against ``gymnasium.vector.SyncVectorEnv`` over the single environment;
- the single environment's ``step`` from Python (10 pedestrians);
- ``groupnav.socialforce.Simulator.step`` against PySocialForce 1.1.2 (if installed) on the
  same random scenes from 5 to 200 agents, the ratio for every size, in both profiles: the
  default ``pysocialforce`` (PySocialForce's formulas and numbers to the last bit, the C
  library's ``atan2``/``hypot``/``exp`` per pair) and ``corrected`` (the formulas with the
  package's defects fixed, vector math).

Medians of repeated runs; run it on an otherwise idle machine.
"""

from __future__ import annotations

import argparse
import json
import logging
import statistics
import time
from typing import Any

import numpy as np


def _median_rate(fn, items: int, repeats: int) -> float:
    rates = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        rates.append(items / (time.perf_counter() - t))
    return statistics.median(rates)


def bench_vector(num_envs: int = 64, steps: int = 200, repeats: int = 5) -> dict[str, Any]:
    from gymnasium.vector import SyncVectorEnv

    import groupnav

    rng = np.random.default_rng(0)
    ours = groupnav.make_vec(num_envs=num_envs, setting="stochastic", humans=10, copy=False)
    ours.reset(seed=0)
    actions = [rng.integers(0, 81, size=num_envs) for _ in range(steps)]

    def run_ours():
        for a in actions:
            ours.step(a)

    sync = SyncVectorEnv(
        [lambda: groupnav.GroupCrossingEnv(setting="stochastic", humans=10)] * num_envs
    )
    sync.reset(seed=0)

    def run_sync():
        for a in actions[: steps // 4]:
            sync.step(a)

    return {
        "num_envs": num_envs,
        "groupnav_steps_per_s": _median_rate(run_ours, steps * num_envs, repeats),
        "sync_vector_env_steps_per_s": _median_rate(run_sync, steps // 4 * num_envs, repeats),
    }


def bench_single(steps: int = 2000, repeats: int = 5) -> dict[str, Any]:
    import groupnav

    env = groupnav.GroupCrossingEnv(setting="stochastic", humans=10)
    env.reset(seed=0)

    def run():
        for _ in range(steps):
            _, _, terminated, truncated, _ = env.step(0)
            if terminated or truncated:
                env.reset()

    rate = _median_rate(run, steps, repeats)
    return {"step_us": 1e6 / rate}


def _scene(n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    side = max(4.0, np.sqrt(n) * 1.5)
    return np.hstack(
        [rng.uniform(-side, side, (n, 2)), rng.uniform(-1, 1, (n, 2)), rng.uniform(-side, side, (n, 2))]
    )


def bench_socialforce(sizes=(5, 10, 20, 50, 100, 200), steps: int = 20, repeats: int = 5) -> list:
    from groupnav import socialforce as gsf

    try:
        import pysocialforce as psf

        logging.getLogger().setLevel(logging.WARNING)
    except ImportError:
        psf = None
    rows = []
    for n in sizes:
        state = _scene(n, n)
        groups = [list(range(k, min(k + 3, n))) for k in range(0, n, 3)]
        row = {"agents": n}
        ours = gsf.Simulator(state, groups=groups)
        row["groupnav_step_us"] = 1e6 / _median_rate(lambda: ours.step(steps), steps, repeats)
        single = gsf.Simulator(state, groups=groups)

        def one_by_one():
            for _ in range(steps):
                single.step_once()

        row["groupnav_step_once_us"] = 1e6 / _median_rate(one_by_one, steps, repeats)
        corrected = gsf.Simulator(state, groups=groups, profile="corrected")

        def corrected_one_by_one():
            for _ in range(steps):
                corrected.step_once()

        row["groupnav_corrected_step_once_us"] = 1e6 / _median_rate(
            corrected_one_by_one, steps, repeats
        )
        if psf is not None:
            theirs = psf.Simulator(state.copy(), groups=groups)
            theirs.step(1)  # numba compiles here
            row["pysocialforce_step_us"] = 1e6 / _median_rate(
                lambda: theirs.step(steps), steps, max(2, repeats // 2)
            )
            row["ratio_step_once"] = row["pysocialforce_step_us"] / row["groupnav_step_once_us"]
            row["ratio_corrected_step_once"] = (
                row["pysocialforce_step_us"] / row["groupnav_corrected_step_once_us"]
            )
        rows.append(row)
    return rows


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument(
        "--socialforce-only", action="store_true", help="only the simulator against PySocialForce"
    )
    parser.add_argument(
        "--agents", type=int, nargs="+", default=[5, 10, 20, 50, 100, 200], help="crowd sizes"
    )
    parser.add_argument(
        "--steps", type=int, default=20, help="simulator steps per sample (more: steadier)"
    )
    parser.add_argument("--repeats", type=int, default=5, help="samples per case (the median)")
    args = parser.parse_args(argv)
    result: dict[str, Any] = {}
    if not args.socialforce_only:
        result["vector"] = bench_vector()
        result["single"] = bench_single()
    result["socialforce"] = bench_socialforce(
        sizes=tuple(args.agents), steps=args.steps, repeats=args.repeats
    )
    if args.json:
        print(json.dumps(result, indent=2))
        return
    if args.socialforce_only:
        _print_socialforce(result["socialforce"])
        return
    v = result["vector"]
    print(
        f"vector env, {v['num_envs']} x 10 pedestrians: {v['groupnav_steps_per_s']:,.0f} env steps/s "
        f"(SyncVectorEnv: {v['sync_vector_env_steps_per_s']:,.0f}, "
        f"{v['groupnav_steps_per_s'] / v['sync_vector_env_steps_per_s']:.1f}x)"
    )
    print(f"single env step from Python: {result['single']['step_us']:.1f} us")
    _print_socialforce(result["socialforce"])


def _print_socialforce(rows: list) -> None:
    for row in rows:
        line = (
            f"socialforce {row['agents']:4d} agents: pysocialforce profile "
            f"{row['groupnav_step_once_us']:8.1f} us/step, corrected "
            f"{row['groupnav_corrected_step_once_us']:8.1f} us/step"
        )
        if "pysocialforce_step_us" in row:
            line += (
                f"; PySocialForce {row['pysocialforce_step_us']:8.1f} us "
                f"({row['ratio_step_once']:.0f}x, {row['ratio_corrected_step_once']:.0f}x)"
            )
        print(line)


if __name__ == "__main__":
    main()
