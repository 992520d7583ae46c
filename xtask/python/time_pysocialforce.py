"""Times PySocialForce 1.1.2 on the scenes that `cargo xtask bench socialforce` times.

Reads a JSON list of cases from stdin, each {"name", "initial_state", "groups", "obstacles",
"warmup", "steps_per_sample", "samples"}, and prints {"name": median seconds per step}.
Run by `cargo xtask bench socialforce --vs-pysocialforce` inside target/pysocialforce-venv.
"""
import json
import logging
import statistics
import sys
import time

import numpy as np
import pysocialforce as psf

# The package sets the root logger to DEBUG on import; keep the timing quiet.
logging.getLogger().setLevel(logging.WARNING)
for handler in list(logging.getLogger().handlers):
    logging.getLogger().removeHandler(handler)


def main():
    cases = json.load(sys.stdin)
    result = {}
    for case in cases:
        state = np.array(case["initial_state"], dtype=np.float64)
        obstacles = [tuple(o) for o in case["obstacles"]] or None
        groups = case["groups"] or None
        base = psf.Simulator(state.copy(), groups=groups, obstacles=obstacles)
        base.step(1)  # numba compilation happens here, before any timing
        samples = []
        for _ in range(case["samples"]):
            sim = psf.Simulator(state.copy(), groups=groups, obstacles=obstacles)
            sim.step(case["warmup"])
            start = time.perf_counter()
            sim.step(case["steps_per_sample"])
            samples.append((time.perf_counter() - start) / case["steps_per_sample"])
        result[case["name"]] = statistics.median(samples)
    json.dump(result, sys.stdout)


if __name__ == "__main__":
    main()
