"""Timing of the step from Python (a script, not a test): env-steps per second of

- the Rust vector environment (``AeroTrackVectorEnv``, 256 environments, 1 and 2 threads;
  actions drawn before the clock starts, ``copy=False`` so that the step returns its reused
  buffers: the zero-copy step);
- Gymnasium's ``SyncVectorEnv`` over 256 ``AeroTrackEnv`` (the Rust step, one Python call
  per environment);
- pure Python, the same step: 256 ``pure_python_env.PurePythonEnv`` (this folder), the
  Rust step of ``AeroTrackVectorEnv(256, scenario="random")`` written in plain Python
  (floats, ``math``, a ``random.Random`` per random stream): the random motion, the UAV's
  orbit, lag and gusts, the vibration, the gimbal, the camera, the box's silhouette
  projected and clipped, the motion blur, the teacher's and the detector's probabilities,
  the detector's misses, jitter and latency, the reward, and NEXT_STEP auto-reset.
  ``python/tests/test_pure_python_env.py`` checks that it is the Rust step (fed the Rust
  random generator, every observation, reward and ground-truth value agrees to rounding);
  it is the one pure-Python peer of the step, the one every Python ratio is taken against;
- the single-environment step through the Gymnasium wrapper (``gym.make``) and bare.

    python bench/bench_step.py [--envs 256] [--seconds 2] [--rounds 3] [--json FILE]

It needs the ``aerotrack`` package installed (``pip install ./python``). ``--json`` writes
``{"meta": ..., "results": [{"name", "median_us", ...}]}`` as the other scripts here do,
``median_us`` being the median time of one env-step (``bench/table.py`` reads it). The
Rust-only figures beside it: ``cargo bench -p aerotrack-sim --bench sim``.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Sequence
from typing import Any, Callable

import gymnasium as gym
import numpy as np

import aerotrack

from pure_python_env import PurePythonEnv
from timing import machine_info, write_results

Case = tuple[str, Callable[[], object], int]

SAME = "pure Python, the same step"


def rate(step: Callable[[], object], n_per_call: int, seconds: float) -> float:
    step()  # warm up
    calls, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        for _ in range(10):
            step()
        calls += 10
    return calls * n_per_call / (time.perf_counter() - t0)


def cycling(f: Callable[[Any], object], items: Sequence[Any]) -> Callable[[], object]:
    """A call of ``f`` on the next of ``items``, round and round."""
    k = iter(range(10**12))
    return lambda: f(items[next(k) % len(items)])


def cases(n: int) -> list[Case]:
    """(name, step, env-steps per call) of every case, built before any clock starts."""
    rng = np.random.default_rng(0)
    actions = [rng.integers(0, 5, size=(n, 4)) for _ in range(16)]
    out: list[Case] = []
    for threads in (1, 2):
        # copy=False: the step hands back its reused buffers (the benchmark keeps nothing),
        # as a learner that copies what it stores would run it
        v = aerotrack.AeroTrackVectorEnv(n, scenario="random", threads=threads, copy=False)
        v.reset(seed=0)
        out.append(
            (f"AeroTrackVectorEnv({n}).step, threads={threads}", cycling(v.step, actions), n)
        )
        proto = aerotrack._aerotrack.Env(scenario="random")
        b = aerotrack._aerotrack.VecEnv(n, proto, threads=threads)
        b.reset(0)
        out.append(
            (
                f"the binding's VecEnv({n}).step alone, threads={threads}",
                cycling(b.step, actions),
                n,
            )
        )
    sync = gym.vector.SyncVectorEnv(
        [lambda: aerotrack.AeroTrackEnv(scenario="random") for _ in range(n)]
    )
    sync.reset(seed=0)
    out.append((f"gymnasium SyncVectorEnv({n} x AeroTrackEnv)", cycling(sync.step, actions), n))
    lists = [a.tolist() for a in actions]
    envs = [PurePythonEnv(0, i) for i in range(n)]  # the vector env's seeds under root 0

    def pure_step(acts: list[list[int]]) -> None:
        for e, act in zip(envs, acts):
            e.step(act)

    out.append((f"{SAME}, {n} environments", cycling(pure_step, lists), n))
    one = [np.array(r) for r in actions[0]]
    single = gym.make("AeroTrack-v0", scenario="random")
    single.reset(seed=0)
    out.append(("gym.make('AeroTrack-v0').step (wrappers included)", cycling(single.step, one), 1))
    bare = aerotrack.AeroTrackEnv(scenario="random")
    bare.reset(seed=0)
    out.append(("AeroTrackEnv.step (no wrapper)", cycling(bare.step, one), 1))
    rust = aerotrack._aerotrack.Env(scenario="random")
    rust.reset(0)
    indices = [[int(k) for k in r] for r in one]
    out.append(
        ("aerotrack._aerotrack.Env.step (the binding alone)", cycling(rust.step, indices), 1)
    )
    return out


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--envs", type=int, default=256)
    p.add_argument("--seconds", type=float, default=2.0, help="per case and round")
    p.add_argument("--rounds", type=int, default=3, help="rounds over every case, interleaved")
    p.add_argument("--json", default=None, help="write the results here (bench/table.py)")
    a = p.parse_args()
    n = a.envs
    meta = machine_info()
    meta.update(aerotrack=aerotrack.__version__, gymnasium=gym.__version__, envs=n)
    all_cases = cases(n)
    rates: dict[str, list[float]] = {name: [] for name, _, _ in all_cases}
    # round-robin: every case is timed once per round, so a change in the machine's load
    # shows in every figure of that round rather than in one figure
    for _ in range(a.rounds):
        for name, step, per_call in all_cases:
            rates[name].append(rate(step, per_call, a.seconds))
    calls = {name: k for name, _, k in all_cases}
    width = max(len(name) for name in rates)
    print(f"{'what':<{width}}  {'env-steps/s':>12}  {'us/call':>9}  range over {a.rounds} rounds")
    median = {}
    results = []
    for name, rs in rates.items():
        m = float(np.median(rs))
        median[name] = m
        print(
            f"{name:<{width}}  {m:>12,.0f}  {calls[name] / m * 1e6:>9.2f}  "
            f"{min(rs):,.0f} .. {max(rs):,.0f}"
        )
        results.append(
            {
                "name": name,
                "median_us": 1e6 / m,
                "env_steps_per_call": calls[name],
                "env_steps_per_s": rs,
            }
        )
    same = median[f"{SAME}, {n} environments"]
    for threads in (1, 2):
        py = median[f"AeroTrackVectorEnv({n}).step, threads={threads}"]
        bare = median[f"the binding's VecEnv({n}).step alone, threads={threads}"]
        print(
            f"threads={threads}: vector step / pure Python, the same step {py / same:.0f}x "
            f"(the issue's target: >= 50x); the Python class adds "
            f"{(n / py - n / bare) * 1e6:.1f} us per batch over the binding"
        )
    write_results(meta, results, a.json)


if __name__ == "__main__":
    main()
