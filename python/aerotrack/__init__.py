"""aerotrack from Python: the air-to-ground active tracking simulator as a Gymnasium
environment (``AeroTrack-v0``), its vector environment stepped in Rust, the paper's
controllers (``PID``, ``PPO``) and protocols (``evaluate``), and the Rust training
(``train``; ``python -m aerotrack.sweep`` runs sweeps on Ray Tune). See docs/PYTHON.md.

Example::

    import aerotrack
    env = aerotrack.make("AeroTrack-v0", scenario="s-curve")
    obs, info = env.reset(seed=7)
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym

from . import _aerotrack
from ._aerotrack import episode_seed, rollout, world_hash
from .control import PID, PPO, Evaluation, evaluate, stability_table
from .envs import AeroTrackEnv
from .training import recipes, train
from .vector import AeroTrackVectorEnv

__version__ = _aerotrack.__version__

ENV_ID = "AeroTrack-v0"

__all__ = [
    "ENV_ID",
    "PID",
    "PPO",
    "AeroTrackEnv",
    "AeroTrackVectorEnv",
    "Evaluation",
    "episode_seed",
    "evaluate",
    "make",
    "make_vec",
    "recipes",
    "rollout",
    "scenario_names",
    "stability_table",
    "train",
    "world_hash",
]


def scenario_names(world: Any = None) -> list:
    """The scenarios of a world (the paper's world when None)."""
    return list(_aerotrack.scenario_names(world))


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


def make(env_id: str = ENV_ID, **kwargs: Any) -> gym.Env:
    """``gymnasium.make`` of ``AeroTrack-v0`` (keyword arguments as ``AeroTrackEnv``)."""
    if env_id != ENV_ID:
        raise ValueError(f"env_id: expected {ENV_ID!r}, got {env_id!r}")
    return gym.make(env_id, **kwargs)


def make_vec(num_envs: int = 1, env_id: str = ENV_ID, **kwargs: Any):
    """``gymnasium.make_vec`` of ``AeroTrack-v0``: the Rust vector environment."""
    if env_id != ENV_ID:
        raise ValueError(f"env_id: expected {ENV_ID!r}, got {env_id!r}")
    return gym.make_vec(env_id, num_envs=num_envs, vectorization_mode="vector_entry_point", **kwargs)
