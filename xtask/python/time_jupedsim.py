"""Times JuPedSim 1.4.2's SocialForceModel on the crowds that `cargo xtask bench socialforce
--crowd --vs-jupedsim` times, on the same agents and walls.

Reads a JSON list of cases from stdin, each {"name", "side", "positions", "velocities",
"goal", "desired_speed", "dt", "warmup", "steps_per_sample", "samples"}, and prints
{"name": median seconds per iteration}. One iteration is one force evaluation and update
of every agent (`Simulation.iterate()`). The room is the square [0, side]^2 (its walls are
the polygon's boundary), the exit a waypoint of 1 m at `goal`: the scene of
`../shared/peers/time_jupedsim.py`, with our agents instead of `distribute_by_number`'s.
Run inside target/jupedsim-venv (`pip install jupedsim==1.4.2 shapely`).
"""
import json
import statistics
import sys
import time

import jupedsim as jps
from shapely import Polygon


def build(case):
    side = case["side"]
    room = Polygon([(0, 0), (side, 0), (side, side), (0, side)])
    sim = jps.Simulation(model=jps.SocialForceModel(), geometry=room, dt=case["dt"])
    exit_id = sim.add_waypoint_stage(tuple(case["goal"]), 1.0)
    journey = sim.add_journey(jps.JourneyDescription([exit_id]))
    for p, v in zip(case["positions"], case["velocities"]):
        sim.add_agent(
            jps.SocialForceModelAgentParameters(
                journey_id=journey,
                stage_id=exit_id,
                position=tuple(p),
                velocity=tuple(v),
                desired_speed=case["desired_speed"],
            )
        )
    return sim


def main():
    cases = json.load(sys.stdin)
    result = {}
    for case in cases:
        times = []
        for _ in range(case["samples"]):
            sim = build(case)
            sim.iterate(case["warmup"])
            t = time.perf_counter()
            sim.iterate(case["steps_per_sample"])
            times.append((time.perf_counter() - t) / case["steps_per_sample"])
            assert sim.agent_count() == len(case["positions"]), "an agent left the room"
        result[case["name"]] = statistics.median(times)
        print(f"jupedsim {case['name']}: {result[case['name']] * 1e6:.0f} us/iteration", file=sys.stderr)
    json.dump(result, sys.stdout)


if __name__ == "__main__":
    main()
