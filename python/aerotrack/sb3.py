"""The Rust vector environment as a Stable-Baselines3 ``VecEnv`` (needs stable-baselines3).

``AeroTrackSB3VecEnv(n, ...)`` steps N environments in Rust with the same-step auto-reset
SB3 expects: a step that reaches the time limit returns ``done=True``, the next episode's
first observation, and the last one in ``infos[i]["terminal_observation"]`` with
``infos[i]["TimeLimit.truncated"] = True`` (a cut-off, so SB3 bootstraps from it). The arrays
it returns are copies (SB3 keeps them in its rollout buffer): one copy a step, of the vector
environment's buffers (it is built with ``copy=False``).

    from stable_baselines3 import PPO
    from aerotrack.sb3 import AeroTrackSB3VecEnv
    model = PPO("MlpPolicy", AeroTrackSB3VecEnv(64, scenario="random")).learn(200_000)
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import TYPE_CHECKING, Any, Optional, Union

import numpy as np
from gymnasium.vector import AutoresetMode
from numpy.typing import NDArray

# stable_baselines3 is typed, but it is not installed in every test run (AEROTRACK_TEST_HEAVY=0),
# so mypy follows it as Any everywhere (python/pyproject.toml) and the results do not depend on
# which packages are installed
from stable_baselines3.common.vec_env.base_vec_env import VecEnv

from .vector import AeroTrackVectorEnv

if TYPE_CHECKING:
    from typing_extensions import Unpack

    from .envs import EnvOptions

Indices = Union[None, int, Iterable[int]]


class AeroTrackSB3VecEnv(VecEnv):  # type: ignore[misc]  # VecEnv is Any to mypy (above)
    """``num_envs`` environments of ``EnvOptions`` (as ``AeroTrackEnv``), root seed
    ``seed``, stepped on ``threads`` threads."""

    def __init__(
        self, num_envs: int, seed: int = 0, threads: int = 1, **options: Unpack[EnvOptions]
    ):
        self.venv = AeroTrackVectorEnv(
            num_envs,
            autoreset_mode=AutoresetMode.SAME_STEP,
            seed=seed,
            threads=threads,
            copy=False,  # step_wait copies what it returns
            **options,
        )
        super().__init__(
            num_envs, self.venv.single_observation_space, self.venv.single_action_space
        )
        self._seed: Optional[int] = seed
        self._actions: Optional[NDArray[np.int64]] = None

    def reset(self) -> NDArray[np.float64]:
        obs, _ = self.venv.reset(seed=self._seed)
        self._seed = None  # later resets draw new roots from the last one
        return obs.copy()

    def step_async(self, actions: NDArray[Any]) -> None:
        self._actions = np.asarray(actions, dtype=np.int64).reshape(self.num_envs, 4)

    def step_wait(
        self,
    ) -> tuple[NDArray[np.float64], NDArray[np.float32], NDArray[np.bool_], list[dict[str, Any]]]:
        if self._actions is None:
            raise RuntimeError("step_wait: no step_async before it")
        obs, rewards, terminated, truncated, infos = self.venv.step(self._actions)
        dones = terminated | truncated
        out: list[dict[str, Any]] = [{} for _ in range(self.num_envs)]
        for i in np.flatnonzero(dones):
            out[i]["terminal_observation"] = infos["final_obs"][i]
            out[i]["TimeLimit.truncated"] = bool(truncated[i] and not terminated[i])
        return obs.copy(), rewards.astype(np.float32), dones.copy(), out

    def seed(self, seed: Optional[int] = None) -> Sequence[None]:
        self._seed = seed
        return [None] * self.num_envs

    def close(self) -> None:
        pass

    def get_attr(self, attr_name: str, indices: Indices = None) -> list[Any]:
        return [getattr(self.venv, attr_name)] * len(self._indices(indices))

    def set_attr(self, attr_name: str, value: Any, indices: Indices = None) -> None:
        setattr(self.venv, attr_name, value)

    def env_method(
        self, method_name: str, *args: Any, indices: Indices = None, **kwargs: Any
    ) -> list[Any]:
        raise AttributeError(
            f"{method_name}: the environments are in Rust and have no Python methods"
        )

    def env_is_wrapped(self, wrapper_class: type, indices: Indices = None) -> list[bool]:
        return [False] * len(self._indices(indices))

    def _indices(self, indices: Indices) -> list[int]:
        if indices is None:
            return list(range(self.num_envs))
        if isinstance(indices, int):
            return [indices]
        return list(indices)
