"""`groupnav.socialforce.Simulator` against the real PySocialForce 1.1.2, on the golden
scenes and on random ones, with the tolerances of the Rust golden tests."""

from __future__ import annotations

import json
import logging

import numpy as np
import pytest

from conftest import ROOT
from groupnav import socialforce as gsf

psf = pytest.importorskip("pysocialforce")
logging.getLogger().setLevel(logging.WARNING)  # pysocialforce sets the root logger to DEBUG

GOLDEN = sorted((ROOT / "crates/socialforce/tests/golden").glob("*.json"))
GOLDEN = [p for p in GOLDEN if p.name != "manifest.json"]


def run_both(state, groups, obstacles, steps):
    theirs = psf.Simulator(np.array(state, dtype=float), groups=groups, obstacles=obstacles)
    ours = gsf.Simulator(np.array(state, dtype=float), groups=groups, obstacles=obstacles)
    assert ours.step(steps) is ours
    theirs.step(steps)
    return ours, theirs


@pytest.mark.parametrize("path", GOLDEN, ids=lambda p: p.stem)
def test_golden_scenes_match_the_package(path):
    scene = json.loads(path.read_text())
    inputs = scene["inputs"]
    ours, theirs = run_both(inputs["initial_state"], inputs["groups"] or None,
                            inputs["obstacles"] or None, inputs["steps"])
    a, ga = ours.get_states()
    b, gb = theirs.get_states()
    assert a.shape == b.shape == (inputs["steps"] + 1, inputs["n_agents"], 7)
    assert ours.get_length() == theirs.get_length()
    tol = 1e-7 if path.stem == "repo_gate" else 1e-9
    np.testing.assert_allclose(a[:, :, :2], b[:, :, :2], atol=tol, rtol=0)
    np.testing.assert_allclose(a[:, :, 4:], b[:, :, 4:], atol=0, rtol=0)
    assert [list(map(list, g)) for g in ga] == [list(map(list, g)) for g in gb]
    for x, y in zip(ours.get_obstacles(), theirs.get_obstacles()):
        np.testing.assert_allclose(x, y, atol=1e-12)
    np.testing.assert_allclose(ours.peds.pos(), theirs.peds.pos(), atol=tol)
    np.testing.assert_allclose(ours.peds.vel(), theirs.peds.vel(), atol=1e-6)
    np.testing.assert_array_equal(ours.peds.goal(), theirs.peds.goal())


@pytest.mark.parametrize("seed", range(4))
def test_random_scenes_match_the_package(seed):
    rng = np.random.default_rng(seed)
    n = 12
    pos = rng.uniform(-6, 6, size=(n, 2))
    vel = rng.uniform(-1, 1, size=(n, 2))
    goal = rng.uniform(-8, 8, size=(n, 2))
    state = np.hstack([pos, vel, goal])
    groups = [[0, 1, 2], [3, 4], [5]]
    obstacles = [(-7.0, 7.0, 7.0, 7.0), (-7.0, -7.0, -7.0, 7.0)]
    ours, theirs = run_both(state, groups, obstacles, 20)
    np.testing.assert_allclose(ours.get_states()[0][:, :, :4], theirs.get_states()[0][:, :, :4],
                               atol=1e-7, rtol=0)
    np.testing.assert_allclose(ours.compute_forces(), theirs.compute_forces(), atol=1e-6)


def test_the_callers_state_is_left_alone_and_bad_input_is_named():
    state = np.array([[0.0, 0.0, 1.0, 0.0, 5.0, 0.0, 0.5], [1.0, 1.0, 0.0, 1.0, 1.0, 5.0, 0.5]])
    copy = state.copy()
    gsf.Simulator(state).step(3)
    np.testing.assert_array_equal(state, copy)
    with pytest.raises(ValueError, match=r"\(n, 6\)"):
        gsf.Simulator(np.zeros((3, 4)))
    with pytest.raises(ValueError, match="group"):
        gsf.Simulator(state, groups=[[0, 7]])
    with pytest.raises(ValueError, match="obstacles\\[0\\]"):
        gsf.Simulator(state, obstacles=[(0.0, 1.0, 2.0)])
    with pytest.raises(ValueError, match="profile"):
        gsf.Simulator(state, profile="fastest")
    with pytest.raises(ValueError, match="non-finite|finite"):
        gsf.Simulator(np.array([[np.nan, 0, 0, 0, 1, 1]]))
