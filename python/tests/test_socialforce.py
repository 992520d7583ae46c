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


PSF_CONFIGS = {
    # A partial [social_force] (its other keys fall back to the code's defaults), a time
    # step at the top level, a zero (which becomes the default), the Alt sections.
    "partial": 'step_width = 0.25\nmax_speed_multiplier = 1.5\n[social_force]\nfactor = 3.0\n'
               '[desired_force]\ngoal_threshold = 0\n[group_coherence_force_alt]\nfactor = 2.5\n'
               '[group_gaze_force_alt]\nfactor = 0.5\n[group_repulsive_force]\nthreshold = 0.8\n',
    # [scene] given without enable_group: the group forces are off.
    "no-groups": '[scene]\nagent_radius = 0.3\n[obstacle_force]\nfactor = 5.0\nthreshold = 1.0\n',
    # [scene] step_width is ignored by the package (only the top level counts).
    "scene-step": '[scene]\nenable_group = true\nstep_width = 1.0\n',
}


@pytest.mark.parametrize("name", sorted(PSF_CONFIGS))
def test_a_pysocialforce_config_file_means_what_it_means_there(tmp_path, name):
    path = tmp_path / "user.toml"
    path.write_text(PSF_CONFIGS[name])
    rng = np.random.default_rng(3)
    n = 9
    state = np.hstack([rng.uniform(-4, 4, (n, 2)), rng.uniform(-1, 1, (n, 2)), rng.uniform(-6, 6, (n, 2))])
    groups = [[0, 1, 2], [3, 4], [5, 6, 7]]
    obstacles = [(-5.0, 5.0, -3.0, -3.0)]
    theirs = psf.Simulator(state.copy(), groups=groups, obstacles=obstacles, config_file=str(path))
    ours = gsf.Simulator(state, groups=groups, obstacles=obstacles, config_file=path)
    theirs.step(25)
    ours.step(25)
    a, b = ours.get_states()[0], theirs.get_states()[0]
    np.testing.assert_allclose(a[:, :, :4], b[:, :, :4], atol=1e-9, rtol=0)
    # Against the package's defaults: the file matters, except the one whose only change
    # (a [scene] step_width) the package ignores.
    plain = gsf.Simulator(state, groups=groups, obstacles=obstacles).step(25)
    gap = np.abs(plain.get_states()[0][:, :, :2] - b[:, :, :2]).max()
    assert gap < 1e-9 if name == "scene-step" else gap > 1e-3


def test_config_file_errors_name_the_file(tmp_path):
    state = np.zeros((2, 6))
    state[1, 0] = 1.0
    with pytest.raises(FileNotFoundError, match="nope.toml"):
        gsf.Simulator(state, config_file=tmp_path / "nope.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("[social_force\nfactor = 1\n")
    with pytest.raises(ValueError, match="bad.toml"):
        gsf.Simulator(state, config_file=bad)
    bad.write_text('[social_force]\nfactor = "strong"\n')
    with pytest.raises(ValueError, match="factor"):
        gsf.Simulator(state, config_file=bad)
    with pytest.raises(ValueError, match="not both"):
        gsf.Simulator(state, config_file=bad, config=bad)


def _crossing():
    state = np.array([[0.0, 0.0, 0.5, 0.0, 8.0, 0.0], [0.5, 0.5, 0.5, 0.0, 8.0, 0.5],
                      [8.0, 0.2, -0.5, 0.0, 0.0, 0.2]])
    return state, [[0, 1], [2]], np.array([[3.0, 5.0, 2.0, 2.0], [3.0, 5.0, -2.0, -2.0]])


def test_obstacles_in_every_form_the_package_takes():
    state, groups, walls = _crossing()
    theirs = psf.Simulator(state.copy(), groups=groups, obstacles=walls).step(20)
    for form in (walls, walls.tolist(), [tuple(w) for w in walls]):
        ours = gsf.Simulator(state.copy(), groups=groups, obstacles=form).step(20)
        np.testing.assert_allclose(ours.get_states()[0], theirs.get_states()[0], atol=1e-9)
    for empty in (None, [], np.zeros((0, 4))):
        assert gsf.Simulator(state.copy(), groups=groups, obstacles=empty).get_obstacles() == []
    with pytest.raises(ValueError, match=r"obstacles\[1\] has 3 values"):
        gsf.Simulator(state.copy(), obstacles=[[0, 1, 0, 1], [0, 1, 0]])
    with pytest.raises(ValueError, match=r"obstacles\[0\]\[2\] = nan"):
        gsf.Simulator(state.copy(), obstacles=np.array([[0, 1, np.nan, 1.0]]))


def test_scene_visualizer_draws_what_the_packages_draws(tmp_path):
    pytest.importorskip("matplotlib")
    import matplotlib

    matplotlib.use("Agg")
    state, groups, walls = _crossing()
    for name, mod in (("ours", gsf), ("theirs", psf)):
        sim = mod.Simulator(state.copy(), groups=groups, obstacles=walls).step(10)
        with mod.plot.SceneVisualizer(sim, str(tmp_path / name)) as sv:
            fig = sv.plot()
        assert (tmp_path / f"{name}.png").stat().st_size > 0
        # The same artists: one path per pedestrian and one line per obstacle.
        assert len(fig.axes[0].lines) == 3 + 2
        sim = mod.Simulator(state.copy(), groups=groups, obstacles=walls).step(5)
        with mod.plot.SceneVisualizer(sim, str(tmp_path / f"{name}_anim"), writer="pillow") as sv:
            sv.animate()
        assert (tmp_path / f"{name}_anim.gif").stat().st_size > 0


def _room(n: int) -> tuple[np.ndarray, list[tuple[float, float, float, float]]]:
    """``n`` agents on a jittered grid in a walled square room (0.5 per m²), walking at
    1.3 m/s towards one exit point: the crowd benchmark's scene."""
    side = max(20.0, (n / 0.5) ** 0.5)
    cols = int(np.ceil(np.sqrt(n)))
    k = np.arange(n)
    jitter = np.stack([(k * 0.618033988749895) % 1.0, (k * 0.754877666246693) % 1.0], 1) - 0.5
    cell = (side - 4.0) / cols
    pos = 1.0 + cell * (np.stack([k % cols, k // cols], 1) + 0.5 + 0.4 * jitter)
    goal = np.array([side - 1.5, side / 2.0])
    heading = goal - pos
    vel = 1.3 * heading / np.linalg.norm(heading, axis=1, keepdims=True)
    state = np.hstack([pos, vel, np.tile(goal, (n, 1))])
    walls = [(0.0, side, 0.0, 0.0), (side, side, 0.0, side), (side, 0.0, side, side), (0.0, 0.0, side, 0.0)]
    return state, walls


def test_a_crowd_is_one_argument_and_keeps_every_pair_that_matters(tmp_path):
    # crowd=True against the corrected profile evaluating every pair (ε = 0), on 2,000
    # agents converging on one exit: a skipped pair pushes less than 10⁻³ m/s², so an
    # agent's force moves by less than 1,999 × 10⁻³; measured, the skipped pairs of an
    # agent together stay below 0.03 m/s² in such flows (`cargo xtask bench socialforce
    # --crowd`, docs/socialforce.md "Crowds"), 1 % of the 2.6 m/s² of a start from rest.
    state, walls = _room(2000)
    every_pair = tmp_path / "every_pair.toml"
    every_pair.write_text("[social_force]\npair_force_epsilon = 0.0\n")
    crowd = gsf.Simulator(state, obstacles=walls, crowd=True)
    assert crowd.profile == "corrected"
    exact = gsf.Simulator(state, obstacles=walls, profile="corrected", config=every_pair)
    gap = np.linalg.norm(crowd.compute_forces() - exact.compute_forces(), axis=1)
    assert gap.max() < 0.05, gap.max()
    crowd.step(3)
    assert np.isfinite(crowd.get_states()[0]).all() and crowd.get_states()[0].shape == (4, 2000, 7)
    with pytest.raises(ValueError, match="crowd=True needs profile='corrected'"):
        gsf.Simulator(state, obstacles=walls, crowd=True, profile="pysocialforce")
