"""The rendered camera frame (``render_mode="rgb_array"``): the Rust renderer's bits, the
same for the same seed, its size option and errors, and Gymnasium's ``RecordVideo``."""

from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.wrappers import RecordVideo

import aerotrack

STEPS = 12


def frame(env: aerotrack.AeroTrackEnv) -> np.ndarray:
    img = env.render()
    assert img is not None
    return img


def frames(env: aerotrack.AeroTrackEnv, seed: int, actions: np.ndarray) -> np.ndarray:
    env.reset(seed=seed)
    out = [frame(env)]
    for a in actions:
        env.step(a)
        out.append(frame(env))
    return np.stack(out)


def test_the_frame_is_the_rust_renderers_bit_for_bit():
    env = aerotrack.AeroTrackEnv(render_mode="rgb_array", scenario="random", episode_steps=STEPS)
    actions = np.random.default_rng(4).integers(0, 5, size=(STEPS, 4))
    got = frames(env, 9, actions)
    ref = aerotrack.render_rollout("random", 9, actions, episode_steps=STEPS)
    assert got.dtype == np.uint8
    assert got.shape == (STEPS + 1, 192, 256, 3), "256 x 192 by default"
    assert env.render_size == (256, 192)
    assert np.array_equal(got, ref), "the binding's frames are the Rust renderer's"
    # a picture, not a blank: the ground's texture and the sky or objects vary
    assert got.std() > 1.0
    # the frames of an episode move with the camera
    assert not np.array_equal(got[0], got[-1])


def test_the_frame_is_the_same_for_a_seed_and_another_for_another_seed():
    actions = np.random.default_rng(5).integers(0, 5, size=(STEPS, 4))
    a = aerotrack.AeroTrackEnv(render_mode="rgb_array", scenario="s-curve")
    b = aerotrack.AeroTrackEnv(render_mode="rgb_array", scenario="s-curve")
    first = frames(a, 3, actions)
    assert np.array_equal(first, frames(b, 3, actions)), "two environments, one seed"
    other = frames(a, 4, actions)
    assert not np.array_equal(first, other), "another seed, another scene and noise"
    assert np.array_equal(first, frames(a, 3, actions)), "the seed's scene comes back"


def test_the_size_is_an_option():
    env = aerotrack.make("AeroTrack-v0", render_mode="rgb_array", render_width=64, render_height=48)
    env.reset(seed=1)
    img = env.render()
    assert isinstance(img, np.ndarray)
    assert img.shape == (48, 64, 3)
    ref = aerotrack.render_rollout(
        "s-curve", 1, np.zeros((0, 4), dtype=np.int64), render_width=64, render_height=48
    )
    assert np.array_equal(img, ref[0])


@pytest.mark.parametrize(
    "kwargs, word",
    [
        ({"render_width": 0}, "render_width"),
        ({"render_width": -5}, "render_width"),
        ({"render_height": 10**6}, "render_height"),
        ({"render_height": 8}, "render_height"),
    ],
)
def test_a_bad_size_names_the_field(kwargs, word):
    with pytest.raises(ValueError, match=word):
        aerotrack.AeroTrackEnv(render_mode="rgb_array", **kwargs)
    with pytest.raises(ValueError, match=word):
        aerotrack.AeroTrackEnv(**kwargs)  # checked whatever the mode


def test_record_video_writes_a_video(tmp_path: Path):
    env = RecordVideo(
        gym.make("AeroTrack-v0", render_mode="rgb_array", episode_steps=20),
        video_folder=str(tmp_path / "videos"),
        episode_trigger=lambda episode: True,
        disable_logger=True,
    )
    env.reset(seed=2)
    truncated = False
    while not truncated:
        _, _, _, truncated, _ = env.step(env.action_space.sample())
    env.close()
    videos = list((tmp_path / "videos").glob("*.mp4"))
    assert len(videos) == 1, list((tmp_path / "videos").iterdir())
    assert videos[0].stat().st_size > 1000
