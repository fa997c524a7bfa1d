"""Training the paper's agent from Python: ``aerotrack.train(config) -> dir``.

The training is the Rust one (``aerotrack_ppo::run::ensure``: train, resume a stopped run of
the same config, or reuse a finished one), run with the interpreter released; other Python
threads (a Ray actor's heartbeat, a progress bar) go on meanwhile.
"""

from __future__ import annotations

import json
import os
import sys
from typing import Any, Callable, Dict, Optional, Union

from . import _aerotrack

# the keys of ``train``'s config that are not TrainConfig fields
RUN_KEYS = ("out", "recipe", "world", "recognizer", "fresh", "validation_episodes", "allow_other_world")


def _print_progress(done: int, total: int, message: str) -> None:
    if done == total or done % 50 == 0:
        print(f"training: {done}/{total} episodes {message}", file=sys.stderr, flush=True)


def train(
    config: Optional[Dict[str, Any]] = None,
    *,
    progress: Union[Callable[[int, int, str], None], bool, None] = True,
    **kwargs: Any,
) -> str:
    """Trains the agent and returns its directory (``aerotrack.PPO.load`` reads it).

    ``config`` (and keyword arguments, which win) hold ``TrainConfig`` fields (``seed``,
    ``episodes``, ``envs``, ``hidden``, ``max_steps``, ... see ``docs/PYTHON.md``) and the
    run's settings: ``out`` (the directory, default ``target/aerotrack/ppo-py``), ``recipe``
    (``ours``, ``paper`` or an ablation of ``aerotrack.recipes()``; the TrainConfig
    defaults when absent), ``world`` (a world file), ``recognizer`` (``teacher``,
    ``srm:DIR``, or absent: the paper's SRM trained into ``out/srm`` first), ``fresh``
    (train from the start over what ``out`` holds), ``validation_episodes`` (per scenario
    at each checkpoint, 0 for none). ``progress``: a callable ``(done, total, message)``,
    True for a line on stderr every 50 episodes, False for none.

    The details of the run (best checkpoint, score, episodes, seconds) are in
    ``aerotrack.last_training``.
    """
    merged: Dict[str, Any] = dict(config or {})
    merged.update(kwargs)
    run = {k: merged.pop(k) for k in RUN_KEYS if k in merged}
    out = os.fspath(run.get("out", os.path.join("target", "aerotrack", "ppo-py")))
    callback = _print_progress if progress is True else (progress or None)
    result = _aerotrack.train(
        json.dumps(merged),
        out,
        recipe=run.get("recipe"),
        world=run.get("world"),
        recognizer=run.get("recognizer"),
        fresh=bool(run.get("fresh", False)),
        validation_episodes=run.get("validation_episodes"),
        allow_other_world=bool(run.get("allow_other_world", False)),
        progress=callback,
    )
    global last_training
    last_training = dict(result)
    return out


#: the summary of the last ``train`` call in this process (a dict), None before
last_training: Optional[dict] = None


def recipes() -> Dict[str, str]:
    """The training recipes of the reproduction: name -> what it is."""
    return dict(_aerotrack.recipes())
