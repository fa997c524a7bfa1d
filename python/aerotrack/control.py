"""The paper's controllers and protocols from Python.

``PID()`` is the paper's PID baseline (continuous commands: step them with
``AeroTrackEnv.step_command``); ``PPO.load(dir)`` a trained agent (discrete actions, the
Gymnasium action); ``evaluate(policy, protocol=...)`` puts a controller (one of those, a
controller name of the Rust tools, or any Python policy) through the paper's experiments
and returns the same records and tables as ``cargo run --example evaluate``.
"""

from __future__ import annotations

import json
import os
import tempfile
from dataclasses import dataclass, field
from typing import Any, Callable, Optional, Union

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _aerotrack

PID = _aerotrack.Pid

Record = dict[str, Any]
"""One episode's record, or one scenario's summary, as a dict of the Rust fields."""


class PPO:
    """A trained agent: ``PPO.load(dir)`` (a training run's directory or its ``best/``)."""

    def __init__(self, rust: _aerotrack.Ppo):
        self._rust = rust

    @classmethod
    def load(
        cls,
        dir: Union[str, os.PathLike[str]],
        world: Optional[str] = None,
        sensor: str = "default",
        allow_other_world: bool = False,
        sampling_seed: Optional[int] = None,
    ) -> PPO:
        """Loads the checkpoint in ``dir``, checked against ``world`` (the paper's when None)."""
        return cls(
            _aerotrack.Ppo.load(
                os.fspath(dir),
                world=world,
                sensor=sensor,
                allow_other_world=allow_other_world,
                sampling_seed=sampling_seed,
            )
        )

    def reset(self, seed: int = 0) -> None:
        """Clears the recurrent state (at an episode's start)."""
        self._rust.reset(seed)

    def act(self, obs: ArrayLike) -> NDArray[np.int64]:
        """The action (four indices in 0..4) for one observation; advances the memory."""
        return self._rust.act([float(v) for v in np.asarray(obs, dtype=np.float64)])

    __call__ = act

    def predict(
        self,
        obs: ArrayLike,
        state: object = None,
        episode_start: object = None,
        deterministic: bool = True,
    ) -> tuple[NDArray[np.int64], None]:
        """Stable-Baselines3's signature, for code written for SB3 models (one observation);
        ``state``, ``episode_start`` and ``deterministic`` are ignored (the agent keeps its own
        recurrent state and acts greedily unless loaded with a ``sampling_seed``)."""
        return self.act(obs), None

    @property
    def name(self) -> str:
        return self._rust.name

    @property
    def dir(self) -> str:
        return os.fspath(self._rust.dir)


class _Callable:
    """A Python policy as ``evaluate`` calls it: observation -> four indices."""

    def __init__(self, policy: Any):
        self.policy = policy
        self.reset: Optional[Callable[..., object]] = getattr(policy, "reset", None)
        self.predict: Optional[Callable[..., Any]] = getattr(policy, "predict", None)
        # an SB3 model's predict takes a batch or one observation and returns (action, state)
        self.sb3 = self.predict is not None and not callable(getattr(policy, "act", None))

    def __call__(self, obs: NDArray[np.float64]) -> tuple[int, ...]:
        if self.sb3 and self.predict is not None:
            action, _ = self.predict(obs, deterministic=True)
        elif callable(getattr(self.policy, "act", None)):
            action = self.policy.act(obs)
        else:
            action = self.policy(obs)
        return tuple(int(v) for v in np.asarray(action).reshape(-1))

    def on_reset(self, seed: int) -> None:
        if callable(self.reset):
            try:
                self.reset(seed)
            except TypeError:
                self.reset()


@dataclass
class Evaluation:
    """What ``evaluate`` returns: the Markdown tables, the files written, the records."""

    markdown: str
    files: list[str]
    out: str
    #: per controller, its stability episodes: dicts of the Rust ``EpisodeRecord`` fields
    #: (``controller``, ``scenario``, ``episode``, ``seed``, ``steps``: one dict per frame)
    stability: list[list[Record]] = field(default_factory=list)
    #: per controller, its robustness runs (same form)
    robustness: list[list[Record]] = field(default_factory=list)
    #: per controller, the stability summary of each scenario (CLE, lost share, AR, EL, ...)
    summaries: list[list[Record]] = field(default_factory=list)

    def table(self) -> str:
        """The stability table of every controller (``aerotrack-eval``'s Markdown)."""
        return _aerotrack.stability_table(json.dumps(self.summaries))


def _entry(policy: Any, name: Optional[str]) -> tuple[str, Any]:
    if isinstance(policy, PPO):
        return (name or "ppo", policy._rust)
    if isinstance(policy, _aerotrack.Pid):
        return (name or policy.name, policy)
    if isinstance(policy, str):
        return (name or policy.split(":")[0], policy)
    if not (callable(policy) or hasattr(policy, "predict") or hasattr(policy, "act")):
        raise ValueError(
            "policy: expected a controller name, aerotrack.PID, aerotrack.PPO, an object "
            f"with act(obs) or predict(obs), or a callable; got {type(policy).__name__}"
        )
    return (
        name or getattr(policy, "name", None) or type(policy).__name__.lower(),
        _Callable(policy),
    )


def evaluate(
    policy: Any,
    protocol: str = "all",
    *,
    baseline: Any = None,
    name: Optional[str] = None,
    baseline_name: Optional[str] = None,
    out: Optional[Union[str, os.PathLike[str]]] = None,
    world: Optional[str] = None,
    sensor: str = "default",
    seed: int = 0,
    episodes: int = 30,
    runs: int = 50,
    steps: int = 400,
    threads: Optional[int] = None,
    allow_other_world: bool = False,
) -> Evaluation:
    """Runs the paper's ``protocol`` (``stability``, ``image-quality``, ``robustness`` or
    ``all``) for ``policy`` (and ``baseline``, compared with it), ``episodes`` episodes per
    stability scenario and ``runs`` robustness runs of ``steps`` steps, root seed ``seed``.

    ``policy`` is a controller name (``"pid"``, ``"ppo:DIR"``, ...), ``aerotrack.PID(...)``,
    ``aerotrack.PPO.load(dir)``, an SB3 model (its ``predict``), an object with
    ``act(obs)``, or a callable ``obs -> four action indices``; a Python policy's
    ``reset(seed)`` is called at each episode's start when it has one. The files go into
    ``out`` (a new temporary directory when None).
    """
    entries = [_entry(policy, name)]
    if baseline is not None:
        entries.append(_entry(baseline, baseline_name))
    if out is None:
        out = tempfile.mkdtemp(prefix="aerotrack-eval-")
    r = _aerotrack.evaluate(
        entries,
        protocol,
        os.fspath(out),
        world=world,
        sensor=sensor,
        seed=seed,
        stability_episodes=episodes,
        robustness_runs=runs,
        steps=steps,
        threads=threads,
        allow_other_world=allow_other_world,
    )
    return Evaluation(
        markdown=r["markdown"],
        files=list(r["files"]),
        out=os.fspath(out),
        stability=json.loads(r["stability"]),
        robustness=json.loads(r["robustness"]),
        summaries=json.loads(r["summaries"]),
    )


def stability_table(summaries: list[list[Record]]) -> str:
    """The stability table of summaries as ``Evaluation.summaries`` holds them (e.g. gathered
    from several runs)."""
    return _aerotrack.stability_table(json.dumps(summaries))
