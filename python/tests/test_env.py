"""The single environment: Gymnasium's checker, spaces, seeding, info, rendering, errors."""

import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import aerotrack


def test_check_env_passes_without_warnings():
    env = aerotrack.make(
        "AeroTrack-v0", scenario="s-curve", episode_steps=50, render_mode="rgb_array"
    )
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env.unwrapped)  # the render check included
    assert not caught, [str(w.message) for w in caught]


def test_spaces_are_the_papers():
    env = aerotrack.make("AeroTrack-v0")
    assert env.observation_space.shape == (5,)
    assert isinstance(env.action_space, gym.spaces.MultiDiscrete)
    assert list(env.action_space.nvec) == [5, 5, 5, 5]


def test_same_seed_same_episode_and_the_rust_reference():
    env = aerotrack.make("AeroTrack-v0", scenario="random", episode_steps=60)
    rng = np.random.default_rng(3)
    actions = rng.integers(0, 5, size=(60, 4))
    ref_obs, ref_rew, ref_trunc = aerotrack.rollout("random", 11, actions, episode_steps=60)
    obs, _ = env.reset(seed=11)
    got_obs, got_rew, got_trunc = [obs], [], []
    for a in actions:
        obs, r, term, trunc, _ = env.step(a)
        assert term is False
        got_obs.append(obs)
        got_rew.append(r)
        got_trunc.append(trunc)
    assert np.array_equal(np.array(got_obs), ref_obs)
    assert np.array_equal(np.array(got_rew), ref_rew), "rewards bitwise the Rust episode's"
    assert got_trunc == list(ref_trunc)
    assert got_trunc[-1] and not any(got_trunc[:-1]), "the time limit ends the episode"


def test_arrays_are_fresh_per_call():
    env = aerotrack.make("AeroTrack-v0")
    a, _ = env.reset(seed=1)
    keep = a.copy()
    b, *_ = env.step(env.action_space.sample())
    assert a is not b
    assert np.array_equal(a, keep), "a later step does not overwrite an earlier observation"


def test_reset_without_seed_follows_the_seeded_generator():
    e1 = aerotrack.make("AeroTrack-v0")
    e2 = aerotrack.make("AeroTrack-v0")
    e1.reset(seed=5)
    e2.reset(seed=5)
    o1, i1 = e1.reset()
    o2, i2 = e2.reset()
    assert i1["seed"] == i2["seed"] and np.array_equal(o1, o2)
    _, i3 = e1.reset()
    assert i3["seed"] != i1["seed"]


def test_info_holds_the_ground_truth():
    env = aerotrack.make("AeroTrack-v0", scenario="rectilinear")
    _, info = env.reset(seed=2)
    assert info["step"] == 0 and info["visible"]
    _, _, _, _, info = env.step([2, 2, 2, 2])
    assert info["step"] == 1
    for key in ("cle_px", "cle_deg", "teacher_p", "camera", "vehicle_position", "uav_position"):
        assert key in info
    assert info["vehicle_position"].shape == (3,)
    assert 0.0 <= info["teacher_p"] <= 1.0


def test_pid_commands_step_through_step_command():
    env = aerotrack.make("AeroTrack-v0", scenario="s-curve", episode_steps=100)
    pid = aerotrack.PID()
    obs, info = env.reset(seed=4)
    pid.reset()
    visible = 0
    unwrapped = env.unwrapped
    assert isinstance(unwrapped, aerotrack.AeroTrackEnv)
    for _ in range(100):
        obs, _, _, trunc, info = unwrapped.step_command(pid.act(obs))
        visible += info["visible"]
    assert trunc
    assert visible > 50, "the PID keeps the vehicle in view most of an easy episode"


def test_the_schematic_mode_gives_both_pictures():
    env = aerotrack.make("AeroTrack-v0", render_mode="schematic")
    env.reset(seed=0)
    img = env.render()
    assert isinstance(img, np.ndarray)
    assert img.dtype == np.uint8 and img.ndim == 3 and img.shape[2] == 3
    h, w, _ = img.shape
    assert w == 2 * h
    top, cam = img[:, : w // 2], img[:, w // 2 :]
    assert (top == [200, 30, 30]).all(axis=2).any(), "the vehicle is drawn on the map"
    assert (cam == [240, 240, 240]).all(axis=2).any(), "the detected vehicle is in the frame"


@pytest.mark.parametrize(
    "kwargs, word",
    [
        ({"scenario": "nowhere"}, "scenario"),
        ({"sensor": "sonar"}, "sensor"),
        ({"recognizer": "oracle"}, "recognizer"),
        ({"episode_steps": 0}, "episode_steps"),
        ({"render_mode": "human"}, "render_mode"),
    ],
)
def test_bad_arguments_name_the_field(kwargs, word):
    with pytest.raises(ValueError, match=word):
        aerotrack.AeroTrackEnv(**kwargs)


def test_an_unknown_option_is_refused_by_name():
    with pytest.raises(TypeError, match="scenery"):
        aerotrack.AeroTrackEnv(scenery="random")  # type: ignore[call-arg]
    with pytest.raises(TypeError, match="scenery"):
        aerotrack.AeroTrackVectorEnv(2, scenery="random")  # type: ignore[call-arg]


def test_bad_action_names_the_field():
    env = aerotrack.make("AeroTrack-v0")
    env.reset(seed=0)
    with pytest.raises(ValueError, match="action"):
        env.step([0, 1, 2, 7])
    with pytest.raises(ValueError, match="action"):
        env.step([0, 1])
