"""Replays a scenario file in the golden format with PySocialForce 1.1.2 and prints its
trajectory as `cargo xtask sf-replay` does: `{"positions", "velocities"}` laid out
`[frame][agent][2]`, frame 0 being the input.

For whole-process timings against `cargo xtask sf-replay` (docs/perf.md):
    cargo xtask sf-replay --crowd 200 --write target/crowd200.json --steps 100
    hyperfine 'target/release/xtask sf-replay target/crowd200.json --profile corrected' \
        'python xtask/python/replay_pysocialforce.py target/crowd200.json'
The file's `config` is ignored: the package runs with its defaults, as the scenes
`--crowd` writes expect.
"""
import json
import logging
import sys

import numpy as np
import pysocialforce as psf

# The package sets the root logger to DEBUG on import; keep stdout for the trajectory.
logging.getLogger().setLevel(logging.WARNING)
for handler in list(logging.getLogger().handlers):
    logging.getLogger().removeHandler(handler)


def main():
    if len(sys.argv) != 2:
        sys.exit("usage: replay_pysocialforce.py SCENARIO.json")
    with open(sys.argv[1]) as f:
        inputs = json.load(f)["inputs"]
    state = np.array([row[:6] for row in inputs["initial_state"]], dtype=np.float64)
    obstacles = [tuple(o) for o in inputs.get("obstacles", [])] or None
    groups = inputs.get("groups") or None
    sim = psf.Simulator(state, groups=groups, obstacles=obstacles)
    positions = [state[:, 0:2].tolist()]
    velocities = [state[:, 2:4].tolist()]
    for _ in range(inputs["steps"]):
        sim.step(1)
        s = sim.peds.state
        positions.append(s[:, 0:2].tolist())
        velocities.append(s[:, 2:4].tolist())
    json.dump({"positions": positions, "velocities": velocities}, sys.stdout)
    print()


if __name__ == "__main__":
    main()
