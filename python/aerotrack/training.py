"""Training the paper's agent from Python: ``aerotrack.train(TrainConfig(...)) -> dir``.

The training is the Rust one (``aerotrack_ppo::run::ensure``: train, resume a stopped run of
the same config, or reuse a finished one), run with the interpreter released; other Python
threads (a Ray actor's heartbeat, a progress bar) go on meanwhile.
"""

from __future__ import annotations

import dataclasses
import json
import os
import sys
from collections.abc import Mapping
from typing import (
    Any,
    Callable,
    Literal,
    Optional,
    TypedDict,
    Union,
    get_args,
    get_origin,
    get_type_hints,
)

from . import _aerotrack

Inputs = Literal[
    "observation", "observation-action", "observation-action-estimate", "observation-estimate"
]
Reward = Literal["paper", "degrees"]

# field -> what its annotation admits at run time (filled from the annotations below the
# class; a field left None takes the recipe's value, or the Rust default)
_KINDS: dict[str, tuple[str, Any]] = {}


@dataclasses.dataclass(frozen=True)
class TrainConfig:
    """The fields of the Rust ``aerotrack_ppo::TrainConfig`` that a run may set
    (``crates/aerotrack-ppo/src/config.rs`` documents each). A field left ``None`` takes the
    recipe's value (``train(recipe=...)``), or the Rust default without a recipe: the
    defaults are written in Rust only, and ``aerotrack.train_config(recipe, config)`` shows
    the config a run would use. A value of the wrong type raises ``TypeError`` naming the
    field here; one out of range raises ``ValueError`` naming it when the run starts."""

    seed: Optional[int] = None
    episodes: Optional[int] = None
    max_steps: Optional[int] = None
    envs: Optional[int] = None
    hidden: Optional[int] = None
    gamma: Optional[float] = None
    gae_lambda: Optional[float] = None
    clip: Optional[float] = None
    lr_actor: Optional[float] = None
    lr_critic: Optional[float] = None
    adam_beta1: Optional[float] = None
    adam_beta2: Optional[float] = None
    adam_eps: Optional[float] = None
    minibatch: Optional[int] = None
    seq_len: Optional[int] = None
    update_every: Optional[int] = None
    updates_per_point: Optional[int] = None
    anneal_lr: Optional[bool] = None
    obs_scale: Optional[tuple[float, float, float, float, float]] = None
    max_grad_norm: Optional[float] = None
    entropy_coef: Optional[float] = None
    normalize_advantages: Optional[bool] = None
    rsum_pos_cap: Optional[float] = None
    rsum_neg_cap: Optional[float] = None
    rsum_stop: Optional[float] = None
    rsum_bootstrap: Optional[bool] = None
    scenarios: Optional[tuple[str, ...]] = None
    checkpoint_every: Optional[int] = None
    threads: Optional[int] = None
    inputs: Optional[Inputs] = None
    reward: Optional[Reward] = None
    centring_weight: Optional[float] = None
    centring_scale_deg: Optional[float] = None
    p_term: Optional[bool] = None
    memory: Optional[bool] = None
    random_cuts: Optional[bool] = None

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if value is None:
                continue
            kind, arg = _KINDS[f.name]
            if kind == "bool":
                ok = isinstance(value, bool)
            elif kind == "int":
                ok = isinstance(value, int) and not isinstance(value, bool)
            elif kind == "float":
                ok = isinstance(value, (int, float)) and not isinstance(value, bool)
            elif kind == "floats":
                ok = (
                    isinstance(value, (tuple, list))
                    and len(value) == arg
                    and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value)
                )
            elif kind == "strs":
                ok = isinstance(value, (tuple, list)) and all(isinstance(v, str) for v in value)
            else:  # one of the literal names
                ok = value in arg
            if not ok:
                raise TypeError(f"{f.name}: expected {_expected(kind, arg)} or None, got {value!r}")

    def overrides(self) -> dict[str, Any]:
        """The fields that are set, as the JSON object the Rust side reads."""
        out: dict[str, Any] = {}
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if value is not None:
                out[f.name] = list(value) if isinstance(value, (tuple, list)) else value
        return out


def _expected(kind: str, arg: Any) -> str:
    if kind == "literal":
        return "one of " + ", ".join(repr(a) for a in arg)
    return {
        "bool": "True or False",
        "int": "an integer",
        "float": "a number",
        "floats": f"{arg} numbers",
        "strs": "a sequence of scenario names",
    }[kind]


def _kind(annotation: Any) -> tuple[str, Any]:
    inner = next(a for a in get_args(annotation) if a is not type(None))
    if inner in (bool, int, float):
        return (inner.__name__, None)
    if get_origin(inner) is Literal:
        return ("literal", get_args(inner))
    args = get_args(inner)
    if args == (str, Ellipsis):
        return ("strs", None)
    if args and all(a is float for a in args):
        return ("floats", len(args))
    raise TypeError(f"TrainConfig: no check for the annotation {annotation!r}")


_KINDS.update({name: _kind(t) for name, t in get_type_hints(TrainConfig).items()})


class TrainingSummary(TypedDict):
    """What a ``train`` call did (``last_training``)."""

    out: str
    best: Optional[str]
    score: Optional[float]
    provenance: str
    episodes: int
    updates: int
    seconds: float


Progress = Union[Callable[[int, int, str], object], bool, None]


def _print_progress(done: int, total: int, message: str) -> None:
    if done == total or done % 50 == 0:
        print(f"training: {done}/{total} episodes {message}", file=sys.stderr, flush=True)


def train(
    config: Optional[TrainConfig] = None,
    *,
    out: Union[str, os.PathLike[str], None] = None,
    recipe: Optional[str] = None,
    world: Optional[str] = None,
    recognizer: Optional[str] = None,
    fresh: bool = False,
    validation_episodes: Optional[int] = None,
    allow_other_world: bool = False,
    progress: Progress = True,
) -> str:
    """Trains the agent and returns its directory (``aerotrack.PPO.load`` reads it).

    ``config``: a ``TrainConfig`` (its unset fields take the recipe's values). The run's
    settings: ``out`` (the directory, default ``target/aerotrack/ppo-py``), ``recipe``
    (``ours``, ``paper`` or an ablation of ``aerotrack.recipes()``; the TrainConfig
    defaults when None), ``world`` (a world file), ``recognizer`` (``teacher``,
    ``srm:DIR``, or None: the paper's SRM trained into ``out/srm`` first, unless the recipe
    uses the teacher), ``fresh`` (train from the start over what ``out`` holds),
    ``validation_episodes`` (per scenario at each checkpoint, 0 for none),
    ``allow_other_world`` (accept an SRM of another world). ``progress``: a callable
    ``(done, total, message)``, True for a line on stderr every 50 episodes, False for none.

    The details of the run (best checkpoint, score, episodes, seconds) are in
    ``aerotrack.training.last_training``.
    """
    overrides = _overrides(config)
    out_dir = os.fspath(out) if out is not None else os.path.join("target", "aerotrack", "ppo-py")
    callback = _print_progress if progress is True else (progress or None)
    result = _aerotrack.train(
        json.dumps(overrides),
        out_dir,
        recipe=recipe,
        world=world,
        recognizer=recognizer,
        fresh=bool(fresh),
        validation_episodes=validation_episodes,
        allow_other_world=bool(allow_other_world),
        progress=callback,
    )
    global last_training
    last_training = TrainingSummary(
        out=str(result["out"]),
        best=result["best"],
        score=result["score"],
        provenance=str(result["provenance"]),
        episodes=int(result["episodes"]),
        updates=int(result["updates"]),
        seconds=float(result["seconds"]),
    )
    return out_dir


def _overrides(config: object) -> dict[str, Any]:
    if config is None:
        return {}
    if isinstance(config, TrainConfig):
        return config.overrides()
    if isinstance(config, Mapping):
        raise TypeError(
            "config: expected an aerotrack.TrainConfig, got a dict; write "
            "aerotrack.TrainConfig(**d) (the dict form was dropped in issue 26) and pass the "
            "run's settings (out, recipe, world, recognizer, ...) as keyword arguments"
        )
    raise TypeError(
        f"config: expected an aerotrack.TrainConfig or None, got {type(config).__name__}"
    )


def train_config(
    recipe: Optional[str] = None, config: Optional[TrainConfig] = None
) -> dict[str, Any]:
    """The full training config a run of ``recipe`` with ``config`` would use (every field
    of the Rust ``TrainConfig``; its defaults when neither is given)."""
    resolved: dict[str, Any] = json.loads(
        _aerotrack.train_config(recipe, json.dumps(_overrides(config)))
    )
    return resolved


#: the summary of the last ``train`` call in this process, None before
last_training: Optional[TrainingSummary] = None


def recipes() -> dict[str, str]:
    """The training recipes of the reproduction: name -> what it is."""
    return dict(_aerotrack.recipes())
