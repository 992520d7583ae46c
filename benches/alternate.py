#!/usr/bin/env python3
"""Times binaries of the crowd example one after another, alternating, and summarises each.

    python3 benches/alternate.py REPS ARGS... -- SPEC...

Each SPEC is a binary (for example a copy of `target/release/examples/crowd` built from
some commit) or `NAME=VALUE,...@BINARY` to run it with those environment variables. Every
round runs each SPEC once with ARGS (e.g. `10000 60`); the summary gives, per SPEC, the
median of the runs' median step and the fastest step of all runs. On a machine whose load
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
    medians: dict[str, list[int]] = {s: [] for s in specs}
    fastest: dict[str, list[int]] = {s: [] for s in specs}
    for _ in range(reps):
        for spec in specs:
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
            medians[spec].append(int(m.group(1)))
            fastest[spec].append(int(m.group(2)))
    for spec in specs:
        print(
            f"{spec:40s} median of medians {statistics.median(medians[spec]):7.0f} us"
            f"  fastest {min(fastest[spec]):6d} us"
        )


if __name__ == "__main__":
    main()
