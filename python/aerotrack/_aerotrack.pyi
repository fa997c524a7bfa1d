# The extension module built from crates/aerotrack-py (PyO3). This stub is held to the
# built module by `python -m mypy.stubtest aerotrack._aerotrack` in scripts/test: names,
# argument names, kinds and defaults must match the Rust signatures.

import os
from collections.abc import Sequence
from typing import Any, Callable, Optional, Union, final

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "Env",
    "Pid",
    "Ppo",
    "Renderer",
    "VecEnv",
    "__version__",
    "episode_seed",
    "evaluate",
    "names",
    "recipes",
    "render_rollout",
    "rollout",
    "scenario_names",
    "stability_table",
    "train",
    "train_config",
    "world_hash",
]

__version__: str

_Path = Union[str, os.PathLike[str]]
# what a fixed-size Rust array argument ([i64; 4], [f64; 5]) is extracted from
_Ints = Union[Sequence[int], NDArray[np.integer[Any]]]
_Floats = Union[Sequence[float], NDArray[np.floating[Any]]]

# a PyO3 class: not subclassable
@final
class Env:
    """One environment of one scenario (``crates/aerotrack-py/src/env.rs``)."""

    def __new__(
        cls,
        scenario: str = "s-curve",
        world: Optional[str] = None,
        sensor: str = "default",
        recognizer: str = "teacher",
        episode_steps: Optional[int] = None,
        allow_other_world: bool = False,
    ) -> Env: ...
    def reset(self, seed: int) -> NDArray[np.float64]: ...
    def step(self, action: _Ints) -> tuple[NDArray[np.float64], float, bool]: ...
    def step_command(self, command: _Floats) -> tuple[NDArray[np.float64], float, bool]: ...
    def info(self) -> dict[str, Any]: ...
    def observation(self) -> NDArray[np.float64]: ...
    def footprint(self) -> Optional[NDArray[np.float64]]: ...
    @property
    def image_size(self) -> tuple[int, int]: ...
    @property
    def episode_steps(self) -> int: ...
    @property
    def steps(self) -> int: ...
    @property
    def seed(self) -> int: ...
    @property
    def scenario(self) -> str: ...
    @property
    def world_hash(self) -> str: ...
    @property
    def zoom_range(self) -> tuple[float, float]: ...

# a PyO3 class: not subclassable
@final
class VecEnv:
    """``num_envs`` copies of an ``Env``'s environment stepped in lock-step into reused
    buffers (``crates/aerotrack-py/src/vec_env.rs``)."""

    def __new__(
        cls,
        num_envs: int,
        env: Env,
        seed: int = 0,
        autoreset: str = "next-step",
        threads: int = 1,
    ) -> VecEnv: ...
    def reset(self, seed: Optional[int] = None) -> NDArray[np.float64]: ...
    def step(
        self, actions: NDArray[np.int64]
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.bool_], NDArray[np.bool_]]: ...
    @property
    def final_observations(self) -> NDArray[np.float64]: ...
    def ground_truth(self) -> dict[str, NDArray[Any]]: ...
    @property
    def num_envs(self) -> int: ...
    @property
    def seed(self) -> int: ...
    @property
    def episode_steps(self) -> int: ...
    @property
    def autoreset(self) -> str: ...
    @property
    def threads(self) -> int: ...
    def __len__(self) -> int: ...

# a PyO3 class: not subclassable
@final
class Renderer:
    """The rendered camera frame of an ``Env``'s latest step
    (``crates/aerotrack-py/src/render.rs``)."""

    def __new__(cls, env: Env, render_width: int = 256, render_height: int = 192) -> Renderer: ...
    def frame(self, env: Env) -> NDArray[np.uint8]: ...
    @property
    def size(self) -> tuple[int, int]: ...

# a PyO3 class: not subclassable
@final
class Pid:
    """The paper's PID baseline (``crates/aerotrack-py/src/control.rs``)."""

    def __new__(cls, variant: str = "pid", world: Optional[str] = None) -> Pid: ...
    def reset(self, seed: int = 0) -> None: ...
    def act(self, obs: _Floats) -> NDArray[np.float64]: ...
    @property
    def name(self) -> str: ...

# a PyO3 class: not subclassable
@final
class Ppo:
    """A trained agent (``crates/aerotrack-py/src/control.rs``)."""

    @staticmethod
    def load(
        dir: _Path,
        world: Optional[str] = None,
        sensor: str = "default",
        allow_other_world: bool = False,
        sampling_seed: Optional[int] = None,
    ) -> Ppo: ...
    def reset(self, seed: int = 0) -> None: ...
    def act(self, obs: _Floats) -> NDArray[np.int64]: ...
    @property
    def name(self) -> str: ...
    @property
    def dir(self) -> _Path: ...

def episode_seed(root: int, index: int, episode: int) -> int: ...
def scenario_names(world: Optional[str] = None) -> list[str]: ...
def world_hash(world: Optional[str] = None, sensor: str = "default") -> str: ...
def names() -> tuple[str, str, str]: ...
def rollout(
    env: Env, seed: int, actions: NDArray[np.int64]
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.bool_]]: ...
def render_rollout(
    env: Env,
    seed: int,
    actions: NDArray[np.int64],
    render_width: int = 256,
    render_height: int = 192,
) -> NDArray[np.uint8]: ...
def evaluate(
    policies: list[tuple[str, Any]],
    protocol: str,
    out: _Path,
    world: Optional[str] = None,
    sensor: str = "default",
    seed: int = 0,
    stability_episodes: int = 30,
    robustness_runs: int = 50,
    steps: int = 400,
    threads: Optional[int] = None,
    allow_other_world: bool = False,
) -> dict[str, Any]: ...
def stability_table(summaries: str) -> str: ...
def train(
    config: str,
    out: _Path,
    recipe: Optional[str] = None,
    world: Optional[str] = None,
    recognizer: Optional[str] = None,
    fresh: bool = False,
    validation_episodes: Optional[int] = None,
    allow_other_world: bool = False,
    progress: Optional[Callable[[int, int, str], object]] = None,
) -> dict[str, Any]: ...
def recipes() -> list[tuple[str, str]]: ...
def train_config(recipe: Optional[str] = None, overrides: str = "{}") -> str: ...
