"""The vector environment: N ``AeroTrack-v0`` environments stepped together in Rust.

``gym.make_vec("AeroTrack-v0", num_envs=N)`` builds it (the registration's
``vector_entry_point``), as does ``AeroTrackVectorEnv(N, ...)``. A step hands the N actions
to Rust, which steps every environment with the interpreter released (on ``threads``
threads) and writes into numpy buffers the vector environment owns: ``step`` and
``reset`` return fresh copies of those buffers by default (``copy=True``, as Gymnasium's
``SyncVectorEnv``: a returned array is never overwritten); ``copy=False`` returns the
buffers themselves, the same arrays every call, overwritten in place by the next (faster;
copy what you keep).

Auto-reset: ``NEXT_STEP`` by default (Gymnasium's default: the step after an episode's
last one resets that environment, ignoring its action, and reports the new episode's first
observation with reward 0); ``SAME_STEP`` on request (``autoreset_mode=
gym.vector.AutoresetMode.SAME_STEP``: the last step reports its reward and ``truncated``,
the next episode's first observation, and the last observation in ``info["final_obs"]``).

Seeds: environment i's episode k is the episode of seed ``aerotrack.episode_seed(root, i,
k)``, bitwise the Rust ``VecEnv`` and single ``aerotrack_sim::Env``s; ``reset(seed=s)`` sets
the root to s; ``reset()`` without a seed draws the next root from a generator seeded by
the last root.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Optional, Union

import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space
from numpy.typing import ArrayLike, NDArray

from . import _aerotrack
from .envs import action_space, observation_space

if TYPE_CHECKING:
    from typing_extensions import Unpack

    from .envs import EnvOptions

Observations = NDArray[np.float64]
"""N observations: an N x 5 float64 array."""

StepResult = tuple[
    Observations, NDArray[np.float64], NDArray[np.bool_], NDArray[np.bool_], dict[str, Any]
]
"""What ``step`` returns: observations, rewards, terminated, truncated, infos."""

_RUST_NAMES = {
    AutoresetMode.NEXT_STEP: "next-step",
    AutoresetMode.SAME_STEP: "same-step",
    AutoresetMode.DISABLED: "disabled",
}


def _mode(mode: Union[AutoresetMode, str]) -> AutoresetMode:
    if isinstance(mode, AutoresetMode):
        return mode
    names = {name: m for m, name in _RUST_NAMES.items()}
    for m in AutoresetMode:
        names[m.value] = m
        names[m.name] = m
    if mode not in names:
        raise ValueError(f"autoreset_mode: expected NEXT_STEP, SAME_STEP or DISABLED, got {mode!r}")
    return names[mode]


class AeroTrackVectorEnv(VectorEnv[Observations, NDArray[np.int64], NDArray[Any]]):
    """``num_envs`` environments (the keyword arguments of ``EnvOptions`` as
    ``AeroTrackEnv``: ``scenario``, ``world``, ``sensor``, ``recognizer``,
    ``episode_steps``, ``allow_other_world``).

    ``autoreset_mode``: ``NEXT_STEP`` (default), ``SAME_STEP`` or ``DISABLED`` (or their
    names). ``threads``: the Rust threads a step uses (results do not depend on it).
    ``ground_truth``: when True, ``info`` carries the ground truth of every environment
    (arrays of N, see ``docs/PYTHON.md``); off by default, since it costs more than the step.
    ``seed``: the root seed of the first episodes. ``copy``: True (default, Gymnasium's
    semantics) returns fresh arrays from ``reset`` and ``step``; False returns the reused
    buffers themselves, overwritten in place by the next call.
    """

    def __init__(
        self,
        num_envs: int = 1,
        *,
        autoreset_mode: Union[AutoresetMode, str] = AutoresetMode.NEXT_STEP,
        threads: int = 1,
        ground_truth: bool = False,
        seed: int = 0,
        render_mode: Optional[str] = None,
        copy: bool = True,
        **options: Unpack[EnvOptions],
    ):
        if render_mode is not None:
            raise ValueError(
                f"render_mode: the vector environment renders nothing, got {render_mode!r}"
            )
        mode = _mode(autoreset_mode)
        proto = _aerotrack.Env(**options)
        self._rust = _aerotrack.VecEnv(
            num_envs, proto, seed=seed, autoreset=_RUST_NAMES[mode], threads=threads
        )
        self.num_envs = num_envs
        self.single_observation_space = observation_space()
        self.single_action_space = action_space()
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.action_space = batch_space(self.single_action_space, num_envs)
        self.metadata = {"autoreset_mode": mode, "render_modes": []}
        self.render_mode = None
        self.autoreset_mode = mode
        self.scenario = proto.scenario
        self.ground_truth = ground_truth
        self.copy = bool(copy)
        self._root = seed

    @property
    def root_seed(self) -> int:
        """The root seed of the episodes under way (set by the last ``reset``)."""
        return self._root

    @property
    def rust(self) -> _aerotrack.VecEnv:
        """The Rust vector environment underneath."""
        return self._rust

    def _infos(self, truncated: Optional[NDArray[np.bool_]]) -> dict[str, Any]:
        infos: dict[str, Any] = {}
        if self.ground_truth:
            mask = np.ones(self.num_envs, dtype=bool)
            for k, v in self._rust.ground_truth().items():
                infos[k] = v
                infos["_" + k] = mask
        if (
            truncated is not None
            and self.autoreset_mode == AutoresetMode.SAME_STEP
            and truncated.any()
        ):
            finals = self._rust.final_observations
            final_obs = np.empty(self.num_envs, dtype=object)
            for i in np.flatnonzero(truncated):
                final_obs[i] = finals[i].copy()
            infos["final_obs"] = final_obs
            infos["_final_obs"] = truncated.copy()
        return infos

    def reset(
        self, *, seed: Optional[int] = None, options: Optional[dict[str, Any]] = None
    ) -> tuple[Observations, dict[str, Any]]:
        if options:
            raise ValueError(f"options: expected none, got {sorted(options)}")
        if seed is None:
            seed = int(np.random.default_rng(self._root).integers(0, 2**63 - 1))
        elif not isinstance(seed, (int, np.integer)):
            raise ValueError(
                f"seed: expected one integer (the root of every environment's seeds), got {seed!r}"
            )
        if not 0 <= int(seed) < 2**64:
            raise ValueError(f"seed: expected an integer in [0, 2**64), got {seed}")
        self._root = int(seed)
        obs = self._rust.reset(self._root)
        return (obs.copy() if self.copy else obs), self._infos(None)

    def step(self, actions: ArrayLike) -> StepResult:
        a = np.ascontiguousarray(actions, dtype=np.int64)
        if a.shape != (self.num_envs, 4):
            if a.size != self.num_envs * 4:
                raise ValueError(
                    f"actions: expected {self.num_envs} x 4 indices in 0..4, got shape {a.shape}"
                )
            a = a.reshape(self.num_envs, 4)
        obs, rewards, terminated, truncated = self._rust.step(a)
        infos = self._infos(truncated)
        if self.copy:
            return obs.copy(), rewards.copy(), terminated.copy(), truncated.copy(), infos
        return obs, rewards, terminated, truncated, infos

    def close_extras(self, **kwargs: Any) -> None:
        pass
