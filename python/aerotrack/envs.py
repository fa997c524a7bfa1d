"""The Gymnasium environment ``AeroTrack-v0``: one UAV PTZ camera tracking a ground vehicle.

Observation: the paper's state s_t = [x/w, y/h, z/z_max, area/(w*h), f] (``Box(5)``,
float64). Action: four indices in 0..4 for pitch, yaw, roll and zoom (``MultiDiscrete([5,
5, 5, 5])``; index k moves the axis by k - 2 levels). Reward: the paper's m*p_t -
n*|centre offset| (-n when the vehicle is not reported). Episodes end only by the time
limit (``truncated``); tracking has no terminal state. ``info`` holds the ground truth.
"""

from __future__ import annotations

from typing import Any, Optional

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from . import _aerotrack
from .render import draw_frame

# the observation's bounds: centre offsets within the image (|x/w|, |y/h| <= 0.5, kept
# at 1 for margin), zoom and area fractions, the found flag
OBS_LOW = np.array([-1.0, -1.0, 0.0, 0.0, 0.0])
OBS_HIGH = np.array([1.0, 1.0, 1.0, 1.0, 1.0])


def observation_space() -> spaces.Box:
    """The paper's observation space (five float64 values)."""
    return spaces.Box(OBS_LOW, OBS_HIGH, shape=(5,), dtype=np.float64)


def action_space() -> spaces.MultiDiscrete:
    """Four axes (pitch, yaw, roll, zoom), five levels each."""
    return spaces.MultiDiscrete([5, 5, 5, 5])


class AeroTrackEnv(gym.Env):
    """One environment of one scenario of a world (see the module docstring).

    Arguments: ``scenario`` (a name of ``aerotrack.scenario_names()``), ``world`` (a world
    file, the paper's world when None), ``sensor`` (``default`` or ``ideal``), ``recognizer``
    (``teacher`` or ``srm:DIR``: what p_t in the reward is), ``episode_steps`` (the time
    limit, the world's 400 when None), ``render_mode`` (None or ``rgb_array``).

    ``reset(seed=s)`` runs the episode of seed ``s``, bitwise the Rust
    ``aerotrack_sim::Env::reset(s)``; without a seed the next episode's seed is drawn from
    the generator seeded by the last given seed.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}

    def __init__(
        self,
        scenario: str = "s-curve",
        world: Optional[str] = None,
        sensor: str = "default",
        recognizer: str = "teacher",
        episode_steps: Optional[int] = None,
        render_mode: Optional[str] = None,
        allow_other_world: bool = False,
    ):
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"render_mode: expected None or 'rgb_array', got {render_mode!r}"
            )
        self._env = _aerotrack.Env(
            scenario=scenario,
            world=world,
            sensor=sensor,
            recognizer=recognizer,
            episode_steps=episode_steps,
            allow_other_world=allow_other_world,
        )
        self.observation_space = observation_space()
        self.action_space = action_space()
        self.render_mode = render_mode
        self.scenario = scenario

    @property
    def episode_steps(self) -> int:
        """The time limit in steps."""
        return self._env.episode_steps

    @property
    def rust(self) -> "_aerotrack.Env":
        """The Rust environment underneath (footprint, image size, zoom range)."""
        return self._env

    def reset(self, *, seed: Optional[int] = None, options: Optional[dict] = None):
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

    def _action(self, action: Any) -> list:
        a = np.asarray(action)
        if a.shape != (4,):
            raise ValueError(
                f"action: expected four indices in 0..4 (MultiDiscrete([5, 5, 5, 5])), got shape {a.shape}"
            )
        return [int(v) for v in a]

    def step(self, action):
        obs, reward, truncated = self._env.step(self._action(action))
        return obs, float(reward), False, bool(truncated), self._env.info()

    def step_command(self, command):
        """Steps with a continuous command [pitch, yaw, roll (degrees), zoom increments],
        as the PID baseline gives (``aerotrack.PID().act(obs)``)."""
        c = np.asarray(command, dtype=np.float64)
        if c.shape != (4,):
            raise ValueError(f"command: expected four increments, got shape {c.shape}")
        obs, reward, truncated = self._env.step_command([float(v) for v in c])
        return obs, float(reward), False, bool(truncated), self._env.info()

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        return draw_frame(self._env)
