"""Times `groupnav.socialforce.Simulator(..., crowd=True)` at 10,000 agents from Python.

    RAYON_NUM_THREADS=1 python benches/python_crowd.py   # or =2

The crowd room of `cargo xtask bench socialforce --crowd` in PySocialForce's state format
(0.5 agents/m² on a grid, four walls, every agent heading for one exit), the Python
package's default step width; prints the median and fastest time of ten `sim.step(2)` calls
per step, and a checksum of the final positions (the same on any number of threads). Needs
the package installed (`pip install .`).
"""

import time

import numpy as np

from groupnav import socialforce as psf


def main() -> None:
    n = 10_000
    side = (n / 0.5) ** 0.5
    cols = int(np.ceil(np.sqrt(n)))
    k = np.arange(n)
    state = np.zeros((n, 6))
    state[:, 0] = 1.0 + (side - 4.0) / cols * (k % cols + 0.5)
    state[:, 1] = 1.0 + (side - 2.0) / cols * (k // cols + 0.5)
    state[:, 4], state[:, 5] = side - 1.5, side / 2
    walls = [[0, side, 0, 0], [side, side, 0, side], [0, side, side, side], [0, 0, 0, side]]
    sim = psf.Simulator(state, obstacles=walls, crowd=True)
    sim.step(2)
    times = []
    for _ in range(10):
        start = time.perf_counter()
        sim.step(2)
        times.append((time.perf_counter() - start) / 2)
    times.sort()
    states, _ = sim.get_states()
    print(
        f"{n} agents: median {times[5] * 1e6:.0f} us per step, fastest {times[0] * 1e6:.0f};"
        f" checksum {states[-1][:, 0].sum():.6f}"
    )


if __name__ == "__main__":
    main()
