"""The Rust vector environment as a Stable-Baselines3 ``VecEnv`` (needs stable-baselines3).

``AeroTrackSB3VecEnv(n, ...)`` steps N environments in Rust with the same-step auto-reset
SB3 expects: a step that reaches the time limit returns ``done=True``, the next episode's
first observation, and the last one in ``infos[i]["terminal_observation"]`` with
``infos[i]["TimeLimit.truncated"] = True`` (a cut-off, so SB3 bootstraps from it). The arrays
it returns are copies (SB3 keeps them in its rollout buffer).

    from stable_baselines3 import PPO
    from aerotrack.sb3 import AeroTrackSB3VecEnv
    model = PPO("MlpPolicy", AeroTrackSB3VecEnv(64, scenario="random")).learn(200_000)
"""

from __future__ import annotations

from typing import Any, List, Optional, Sequence

import numpy as np
from gymnasium.vector import AutoresetMode
from stable_baselines3.common.vec_env.base_vec_env import VecEnv

from .vector import AeroTrackVectorEnv


class AeroTrackSB3VecEnv(VecEnv):
    """``num_envs`` environments (keyword arguments as ``AeroTrackVectorEnv``)."""

    def __init__(self, num_envs: int, seed: int = 0, **kwargs: Any):
        kwargs.pop("autoreset_mode", None)
        self.venv = AeroTrackVectorEnv(num_envs, autoreset_mode=AutoresetMode.SAME_STEP, seed=seed, **kwargs)
        super().__init__(num_envs, self.venv.single_observation_space, self.venv.single_action_space)
        self._seed: Optional[int] = seed
        self._actions: Optional[np.ndarray] = None

    def reset(self) -> np.ndarray:
        obs, _ = self.venv.reset(seed=self._seed)
        self._seed = None  # later resets draw new roots from the last one
        return obs.copy()

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.asarray(actions, dtype=np.int64).reshape(self.num_envs, 4)

    def step_wait(self):
        obs, rewards, terminated, truncated, infos = self.venv.step(self._actions)
        dones = terminated | truncated
        out: List[dict] = [{} for _ in range(self.num_envs)]
        for i in np.flatnonzero(dones):
            out[i]["terminal_observation"] = infos["final_obs"][i]
            out[i]["TimeLimit.truncated"] = bool(truncated[i] and not terminated[i])
        return obs.copy(), rewards.astype(np.float32), dones.copy(), out

    def seed(self, seed: Optional[int] = None) -> Sequence[None]:
        self._seed = seed
        return [None] * self.num_envs

    def close(self) -> None:
        pass

    def get_attr(self, attr_name: str, indices=None) -> List[Any]:
        return [getattr(self.venv, attr_name)] * len(self._indices(indices))

    def set_attr(self, attr_name: str, value: Any, indices=None) -> None:
        setattr(self.venv, attr_name, value)

    def env_method(self, method_name: str, *args, indices=None, **kwargs) -> List[Any]:
        raise AttributeError(f"{method_name}: the environments are in Rust and have no Python methods")

    def env_is_wrapped(self, wrapper_class, indices=None) -> List[bool]:
        return [False] * len(self._indices(indices))

    def _indices(self, indices) -> list:
        if indices is None:
            return list(range(self.num_envs))
        if isinstance(indices, int):
            return [indices]
        return list(indices)
