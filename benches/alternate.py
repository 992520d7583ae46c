#!/usr/bin/env python3
"""Times binaries of the crowd example one after another, alternating, and summarises each.

    python3 benches/alternate.py REPS ARGS... -- SPEC...

Each SPEC is a binary (for example a copy of `target/release/examples/crowd` built from
some commit) or `NAME=VALUE,...@BINARY` to run it with those environment variables. Every
round runs each SPEC once with ARGS (e.g. `10000 60`); the summary gives, per SPEC, the
median of the runs' median step, the fastest step of all runs and the median over rounds of
the ratio of its median to the first SPEC's in the same round. On a machine whose load
drifts over minutes, alternating is what makes two builds comparable. Standard library
only.
"""
import os
import re
import statistics
import subprocess
import sys


def main() -> None:
    reps = int(sys.argv[1])
    split = sys.argv.index("--")
    args, specs = sys.argv[2:split], sys.argv[split + 1 :]
    # By position, so that a SPEC given twice (an A/A run, for the noise) is timed twice.
    medians: list[list[int]] = [[] for _ in specs]
    fastest: list[list[int]] = [[] for _ in specs]
    for _ in range(reps):
        for k, spec in enumerate(specs):
            env = dict(os.environ)
            binary = spec
            if "@" in spec:
                assignments, binary = spec.split("@", 1)
                for pair in assignments.split(","):
                    name, value = pair.split("=", 1)
                    env[name] = value
            out = subprocess.run(
                [binary, *args], capture_output=True, text=True, env=env, check=True
            ).stdout
            m = re.search(r"median (\d+) us .*fastest (\d+)\)", out)
            if m is None:
                sys.exit(f"{binary}: no timing in its output: {out!r}")
            medians[k].append(int(m.group(1)))
            fastest[k].append(int(m.group(2)))
    for k, spec in enumerate(specs):
        ratio = statistics.median(m / f for m, f in zip(medians[k], medians[0]))
        print(
            f"{spec:40s} median of medians {statistics.median(medians[k]):7.0f} us"
            f"  fastest {min(fastest[k]):6d} us  ratio {ratio:5.3f}"
        )


if __name__ == "__main__":
    main()
