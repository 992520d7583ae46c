"""`groupnav.deploy.Controller`: a pose log of a simulated episode replayed with exact
timestamps gives the environment's commands; appearances, dropouts, repeated timestamps."""

from __future__ import annotations

import numpy as np
import pytest

from conftest import ROOT
from groupnav import deploy

MODEL = ROOT / "models/group_aware.safetensors"


@pytest.mark.parametrize("episode", [0, 1, 2])
def test_a_noise_free_replay_commands_what_the_environment_did(episode):
    log, commands = deploy.pose_log(MODEL, seed=3, episode=episode)
    ctl = deploy.Controller(MODEL, goal=log[0]["goal"], speed_scale=1.0)
    for entry, want in zip(log, commands):
        got = ctl.update(entry["t"], entry["robot"], entry["pedestrians"])
        assert got == pytest.approx(want, abs=1e-12), entry["t"]


def test_speed_scale_and_the_observation_frame():
    log, commands = deploy.pose_log(MODEL, seed=3, episode=0)
    half = deploy.Controller(MODEL, goal=log[0]["goal"], speed_scale=0.5)
    for entry, want in zip(log[:10], commands[:10]):
        got = half.update(entry["t"], entry["robot"], entry["pedestrians"])
        # The policy still sees its own unscaled velocity, so only the sent command halves.
        assert got == pytest.approx((want[0] * 0.5, want[1] * 0.5), abs=1e-12)


def test_tracks_appear_disappear_and_repeat():
    ctl = deploy.Controller(MODEL, goal=(0.0, 4.0), forget_after=0.5)
    first = ctl.update(0.0, (0.0, -4.0), {"a": (1.0, 0.0)})
    assert ctl.tracks["a"].velocity.tolist() == [0.0, 0.0]  # new: at rest
    assert ctl.update(0.0, (0.0, -4.0), {"a": (5.0, 5.0)}) == first  # repeated time
    ctl.update(0.25, (0.0, -3.9), {"a": (1.25, 0.0), "b": (2.0, 2.0)})
    np.testing.assert_allclose(ctl.tracks["a"].velocity, [1.0, 0.0])
    ctl.update(0.5, (0.0, -3.8), {"b": (2.0, 2.25)})  # a drops out
    assert "a" in ctl.tracks  # kept for forget_after
    ctl.update(1.5, (0.0, -3.7), {"b": (2.0, 2.5)})
    assert "a" not in ctl.tracks
    assert ctl.update(2.0, (0.0, -3.6), {}) is not None  # nobody in view: towards the goal


def test_noise_drifts_more_as_it_grows():
    small = deploy.drift(MODEL, 0.002, episodes=2)
    large = deploy.drift(MODEL, 0.05, episodes=2)
    assert 0.0 <= small["mean_diff_mps"] <= large["mean_diff_mps"]
    assert deploy.drift(MODEL, 0.0, episodes=1)["same_share"] == 1.0


def test_bad_input():
    with pytest.raises(ValueError, match="speed_scale"):
        deploy.Controller(MODEL, goal=(0, 4), speed_scale=2.0)
    ctl = deploy.Controller(MODEL, goal=(0, 4))
    with pytest.raises(ValueError, match=r"\(k, 2\)"):
        ctl.update(0.0, (0, 0), np.zeros((3, 3)))
    with pytest.raises(ValueError, match="position x = NaN"):
        ctl.update(0.0, (0, 0), {"a": (float("nan"), 0.0)})
    with pytest.raises(ValueError, match="smoothing"):
        deploy.Controller(MODEL, goal=(0, 4), smoothing=1.0)
