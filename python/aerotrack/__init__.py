"""aerotrack from Python: the air-to-ground active tracking simulator as a Gymnasium
environment (``AeroTrack-v0``), its vector environment stepped in Rust, the paper's
controllers (``PID``, ``PPO``) and protocols (``evaluate``), and the Rust training
(``train``; ``python -m aerotrack.sweep`` runs sweeps on Ray Tune, ``study`` /
``python -m aerotrack.study`` the many-seed study on a Ray cluster). See docs/PYTHON.md.

Example::

    import aerotrack
    env = aerotrack.make("AeroTrack-v0", scenario="s-curve")
    obs, info = env.reset(seed=7)
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Optional

import gymnasium as gym
import numpy as np
from gymnasium.vector import VectorEnv
from numpy.typing import ArrayLike, NDArray

from . import _aerotrack
from ._aerotrack import episode_seed, world_hash
from .control import PID, PPO, Evaluation, evaluate, stability_table
from .envs import AeroTrackEnv, EnvOptions, WorldOptions
from .study import study
from .training import TrainConfig, recipes, train, train_config
from .vector import AeroTrackVectorEnv

if TYPE_CHECKING:
    from typing_extensions import Unpack

__version__ = _aerotrack.__version__

ENV_ID = "AeroTrack-v0"

__all__ = [
    "ENV_ID",
    "PID",
    "PPO",
    "AeroTrackEnv",
    "AeroTrackVectorEnv",
    "EnvOptions",
    "Evaluation",
    "TrainConfig",
    "WorldOptions",
    "episode_seed",
    "evaluate",
    "make",
    "make_vec",
    "recipes",
    "render_rollout",
    "rollout",
    "scenario_names",
    "stability_table",
    "study",
    "train",
    "train_config",
    "world_hash",
]


def scenario_names(world: Optional[str] = None) -> list[str]:
    """The scenarios of a world (the paper's world when None)."""
    return list(_aerotrack.scenario_names(world))


def rollout(
    scenario: str, seed: int, actions: ArrayLike, **options: Unpack[WorldOptions]
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.bool_]]:
    """The reference run: episode ``seed`` of ``scenario`` (``options`` as ``AeroTrackEnv``)
    stepped in Rust alone with the T x 4 action indices ``actions``; returns the T + 1
    observations (the reset's first), the T rewards and the T time-limit flags."""
    env = _aerotrack.Env(scenario=scenario, **options)
    return _aerotrack.rollout(env, seed, np.ascontiguousarray(actions, dtype=np.int64))


def render_rollout(
    scenario: str,
    seed: int,
    actions: ArrayLike,
    *,
    render_width: Optional[int] = None,
    render_height: Optional[int] = None,
    **options: Unpack[WorldOptions],
) -> NDArray[np.uint8]:
    """The rendered reference run: episode ``seed`` of ``scenario`` stepped in Rust alone
    with the T x 4 action indices ``actions``, each of its T + 1 steps (the reset's first)
    drawn by the Rust renderer at ``render_width`` x ``render_height`` (``AeroTrackEnv``'s
    defaults when None); returns the frames as a (T + 1) x height x width x 3 uint8 array,
    bitwise the frames ``AeroTrackEnv(render_mode="rgb_array").render()`` gives."""
    env = _aerotrack.Env(scenario=scenario, **options)
    size = {
        k: v
        for k, v in (("render_width", render_width), ("render_height", render_height))
        if v is not None
    }
    return _aerotrack.render_rollout(
        env, seed, np.ascontiguousarray(actions, dtype=np.int64), **size
    )


def _register() -> None:
    if ENV_ID in gym.registry:
        return
    gym.register(
        id=ENV_ID,
        entry_point="aerotrack.envs:AeroTrackEnv",
        vector_entry_point="aerotrack.vector:AeroTrackVectorEnv",
        # the time limit is the simulator's own (episode_steps): no TimeLimit wrapper
        max_episode_steps=None,
        disable_env_checker=False,
    )


_register()


def make(env_id: str = ENV_ID, **kwargs: Any) -> gym.Env[Any, Any]:
    """``gymnasium.make`` of ``AeroTrack-v0`` (keyword arguments as ``AeroTrackEnv``)."""
    if env_id != ENV_ID:
        raise ValueError(f"env_id: expected {ENV_ID!r}, got {env_id!r}")
    return gym.make(env_id, **kwargs)


def make_vec(num_envs: int = 1, env_id: str = ENV_ID, **kwargs: Any) -> VectorEnv[Any, Any, Any]:
    """``gymnasium.make_vec`` of ``AeroTrack-v0``: the Rust vector environment (keyword
    arguments as ``AeroTrackVectorEnv``)."""
    if env_id != ENV_ID:
        raise ValueError(f"env_id: expected {ENV_ID!r}, got {env_id!r}")
    return gym.make_vec(
        env_id, num_envs=num_envs, vectorization_mode="vector_entry_point", **kwargs
    )
