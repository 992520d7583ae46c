"""`python -m groupnav.bench` runs (tiny sizes; the numbers are for docs/perf.md)."""

from groupnav import bench


def test_every_bench_runs_and_reports_positive_rates():
    v = bench.bench_vector(num_envs=4, steps=8, repeats=1)
    assert v["groupnav_steps_per_s"] > 0 and v["sync_vector_env_steps_per_s"] > 0
    assert bench.bench_single(steps=20, repeats=1)["step_us"] > 0
    rows = bench.bench_socialforce(sizes=(5,), steps=2, repeats=1)
    assert rows[0]["agents"] == 5 and rows[0]["groupnav_step_once_us"] > 0
    assert rows[0]["groupnav_corrected_step_once_us"] > 0
