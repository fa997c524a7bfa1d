"""The Gymnasium environment ``AeroTrack-v0``: one UAV PTZ camera tracking a ground vehicle.

Observation: the paper's state s_t = [x/w, y/h, z/z_max, area/(w*h), f] (``Box(5)``,
float64). Action: four indices in 0..4 for pitch, yaw, roll and zoom (``MultiDiscrete([5,
5, 5, 5])``; index k moves the axis by k - 2 levels). Reward: the paper's m*p_t -
n*|centre offset| (-n when the vehicle is not reported). Episodes end only by the time
limit (``truncated``); tracking has no terminal state. ``info`` holds the ground truth.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Optional, SupportsFloat, TypedDict

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from numpy.typing import ArrayLike, NDArray

from . import _aerotrack
from .render import draw_frame

if TYPE_CHECKING:
    from typing_extensions import Unpack

# the observation's bounds: centre offsets within the image (|x/w|, |y/h| <= 0.5, kept
# at 1 for margin), zoom and area fractions, the found flag
OBS_LOW = np.array([-1.0, -1.0, 0.0, 0.0, 0.0])
OBS_HIGH = np.array([1.0, 1.0, 1.0, 1.0, 1.0])

Observation = NDArray[np.float64]
"""One observation: five float64 values."""


class WorldOptions(TypedDict, total=False):
    """Where an environment runs, as keyword arguments (each optional): ``world`` (a world
    file, the paper's world when None), ``sensor`` (``default`` or ``ideal``),
    ``recognizer`` (``teacher`` or ``srm:DIR``: what p_t in the reward is),
    ``episode_steps`` (the time limit, the world's 400 when None), ``allow_other_world``
    (accept an SRM trained in another world).

    The defaults are the Rust binding's (``aerotrack._aerotrack.Env``), the one place they
    are written; ``docs/PYTHON.md`` lists them."""

    world: Optional[str]
    sensor: str
    recognizer: str
    episode_steps: Optional[int]
    allow_other_world: bool


class EnvOptions(WorldOptions, total=False):
    """``WorldOptions`` and ``scenario`` (a name of ``aerotrack.scenario_names()``,
    ``s-curve`` by default): the keyword arguments of every environment class."""

    scenario: str


def observation_space() -> spaces.Box[np.float64]:
    """The paper's observation space (five float64 values)."""
    return spaces.Box(OBS_LOW, OBS_HIGH, shape=(5,), dtype=np.float64)


def action_space() -> spaces.MultiDiscrete[np.int64]:
    """Four axes (pitch, yaw, roll, zoom), five levels each."""
    return spaces.MultiDiscrete([5, 5, 5, 5])


def indices(action: ArrayLike, field: str = "action") -> list[int]:
    """Four action indices as a list of ints, or a ``ValueError`` naming ``field``."""
    a = np.asarray(action)
    if a.shape != (4,):
        raise ValueError(
            f"{field}: expected four indices in 0..4 (MultiDiscrete([5, 5, 5, 5])), "
            f"got shape {a.shape}"
        )
    return [int(v) for v in a]


class AeroTrackEnv(gym.Env[Observation, NDArray[np.int64]]):
    """One environment of one scenario of a world (see the module docstring).

    Keyword arguments: ``render_mode``, ``render_width`` and ``render_height``, and
    ``EnvOptions``: ``scenario``, ``world``, ``sensor``, ``recognizer``, ``episode_steps``,
    ``allow_other_world``.

    ``render_mode``: None; ``"rgb_array"``, the camera's rendered frame
    (``aerotrack-render``: the procedural desert with its objects and the vehicle, the
    world's haze, blur and sensor noise) as a ``render_height x render_width x 3`` uint8
    array, 256 x 192 by default (each side 16 to 4096 pixels), bitwise the frame the Rust
    renderer draws for the step (``aerotrack.render_rollout``) and the same for the same
    seed and actions; or ``"schematic"``, the numpy picture of ``aerotrack.render`` (a
    top-down map beside the detector's view, 240 x 480 x 3).

    ``reset(seed=s)`` runs the episode of seed ``s``, bitwise the Rust
    ``aerotrack_sim::Env::reset(s)``; without a seed the next episode's seed is drawn from
    the generator seeded by the last given seed.
    """

    # gym.Env declares metadata as an instance attribute, so it cannot be a ClassVar here
    metadata: dict[str, Any] = {"render_modes": ["rgb_array", "schematic"], "render_fps": 10}  # noqa: RUF012

    def __init__(
        self,
        *,
        render_mode: Optional[str] = None,
        render_width: Optional[int] = None,
        render_height: Optional[int] = None,
        **options: Unpack[EnvOptions],
    ):
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"render_mode: expected None, 'rgb_array' or 'schematic', got {render_mode!r}"
            )
        self._env = _aerotrack.Env(**options)
        # the size's defaults are the binding's (aerotrack._aerotrack.Renderer); checked here
        # whatever the mode, the renderer itself starts at the first frame
        size = {
            k: v
            for k, v in (("render_width", render_width), ("render_height", render_height))
            if v is not None
        }
        self._renderer = _aerotrack.Renderer(self._env, **size)
        self.observation_space = observation_space()
        self.action_space = action_space()
        self.render_mode = render_mode
        self.scenario = self._env.scenario

    @property
    def episode_steps(self) -> int:
        """The time limit in steps."""
        return self._env.episode_steps

    @property
    def rust(self) -> _aerotrack.Env:
        """The Rust environment underneath (footprint, image size, zoom range)."""
        return self._env

    def reset(
        self, *, seed: Optional[int] = None, options: Optional[dict[str, Any]] = None
    ) -> tuple[Observation, dict[str, Any]]:
        super().reset(seed=seed)
        if options:
            raise ValueError(f"options: expected none, got {sorted(options)}")
        if seed is None:
            seed = int(self.np_random.integers(0, 2**63 - 1))
        if not 0 <= seed < 2**64:
            raise ValueError(f"seed: expected an integer in [0, 2**64), got {seed}")
        obs = self._env.reset(seed)
        info = self._env.info()
        info["seed"] = seed
        return obs, info

    def step(
        self, action: ArrayLike
    ) -> tuple[Observation, SupportsFloat, bool, bool, dict[str, Any]]:
        obs, reward, truncated = self._env.step(indices(action))
        return obs, float(reward), False, bool(truncated), self._env.info()

    def step_command(
        self, command: ArrayLike
    ) -> tuple[Observation, SupportsFloat, bool, bool, dict[str, Any]]:
        """Steps with a continuous command [pitch, yaw, roll (degrees), zoom increments],
        as the PID baseline gives (``aerotrack.PID().act(obs)``)."""
        c = np.asarray(command, dtype=np.float64)
        if c.shape != (4,):
            raise ValueError(f"command: expected four increments, got shape {c.shape}")
        obs, reward, truncated = self._env.step_command([float(v) for v in c])
        return obs, float(reward), False, bool(truncated), self._env.info()

    @property
    def render_size(self) -> tuple[int, int]:
        """The rendered frame's size in pixels (width, height)."""
        return self._renderer.size

    def render(self) -> Optional[NDArray[np.uint8]]:
        """The picture of the render mode (``docs/PYTHON.md``): the rendered camera frame
        (``rgb_array``), the schematic picture (``schematic``), or None."""
        if self.render_mode == "rgb_array":
            return self._renderer.frame(self._env)
        if self.render_mode == "schematic":
            return draw_frame(self._env)
        return None
