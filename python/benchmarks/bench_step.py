"""Timing of the step from Python (a script, not a test): env-steps per second of

- the Rust vector environment (``AeroTrackVectorEnv``, 256 environments, 1 and 2 threads;
  actions drawn before the clock starts, buffers reused: the zero-copy step);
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
  this is the peer the issue's "≥ 50× a pure-Python environment" is judged against;
- pure Python, simplified step (``PurePythonTracking`` below): the same kind of step with
  less in it (no teacher probabilities, detector misses or latency, vibration, scenario
  motion or resets; white noise on the UAV's position instead of its velocity loop and
  gusts; eight corners through the pinhole instead of the silhouette), the earlier peer,
  kept so that both ratios show;
- the single-environment step through the Gymnasium wrapper (``gym.make``) and bare.

    python python/benchmarks/bench_step.py [--envs 256] [--seconds 2]

The Rust-only figure beside it: ``cargo bench -p aerotrack-sim --bench sim -- vec_env``.
"""

import argparse
import math
import random
import time

import gymnasium as gym
import numpy as np

import aerotrack
from pure_python_env import PurePythonEnv


def rate(step, n_per_call, seconds):
    step()  # warm up
    calls, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        for _ in range(10):
            step()
        calls += 10
    return calls * n_per_call / (time.perf_counter() - t0)


class PurePythonTracking:
    """One environment's simplified step in plain Python (floats and the math module): not
    the Rust step (see ``PurePythonEnv`` for that)."""

    W, H, K = 1920.0, 1080.0, 20.0

    def __init__(self, seed):
        self.rng = random.Random(seed)
        self.x, self.y, self.heading, self.speed = 0.0, 0.0, self.rng.uniform(-math.pi, math.pi), 10.0
        self.t = 0
        self.pan, self.tilt, self.roll, self.zoom = 0.0, -60.0, 0.0, 50.0
        self.ux, self.uy, self.uz, self.phase = -300.0, 0.0, 300.0, 0.0

    def step(self, action):
        dt = 0.1
        k = 2.0 / self.zoom
        self.tilt = min(0.0, max(-90.0, self.tilt + k * (action[0] - 2)))
        self.pan = (self.pan + k * (action[1] - 2) + 180.0) % 360.0 - 180.0
        self.roll = min(10.0, max(-10.0, self.roll + k * (action[2] - 2)))
        self.zoom = min(400.0, max(1.0, self.zoom + 4.0 * (action[3] - 2)))
        self.heading += 0.05 * math.sin(0.01 * self.t) * dt
        self.x += self.speed * math.cos(self.heading) * dt
        self.y += self.speed * math.sin(self.heading) * dt
        self.phase += 0.02 * dt
        self.ux = self.x - 300.0 * math.cos(self.phase) + self.rng.gauss(0.0, 0.2)
        self.uy = self.y - 300.0 * math.sin(self.phase) + self.rng.gauss(0.0, 0.2)
        p, t = math.radians(self.pan), math.radians(self.tilt)
        f = (math.cos(t) * math.cos(p), math.cos(t) * math.sin(p), math.sin(t))
        r = (math.sin(p), -math.cos(p), 0.0)
        d = (f[1] * r[2] - f[2] * r[1], f[2] * r[0] - f[0] * r[2], f[0] * r[1] - f[1] * r[0])
        focal = self.W / 2.0 / (self.K / self.zoom)
        xs, ys = [], []
        ch, sh = math.cos(self.heading), math.sin(self.heading)
        for cx, cy, cz in ((a, b, c) for a in (-2.3, 2.3) for b in (-0.9, 0.9) for c in (0.0, 1.5)):
            wx, wy, wz = self.x + cx * ch - cy * sh - self.ux, self.y + cx * sh + cy * ch - self.uy, cz - self.uz
            zc = wx * f[0] + wy * f[1] + wz * f[2]
            if zc <= 0.1:
                continue
            xs.append(focal * (wx * r[0] + wy * r[1] + wz * r[2]) / zc)
            ys.append(focal * (wx * d[0] + wy * d[1] + wz * d[2]) / zc)
        found = bool(xs) and max(xs) > -self.W / 2 and min(xs) < self.W / 2
        self.t += 1
        if not found:
            return [0.0, 0.0, self.zoom / 400.0, 0.0, 0.0], -0.1, self.t >= 400
        x0, x1 = max(min(xs), -self.W / 2), min(max(xs), self.W / 2)
        y0, y1 = max(min(ys), -self.H / 2), min(max(ys), self.H / 2)
        area = max(0.0, x1 - x0) * max(0.0, y1 - y0)
        ox = (0.5 * (x0 + x1) + self.rng.gauss(0.0, 2.0)) / self.W
        oy = (0.5 * (y0 + y1) + self.rng.gauss(0.0, 2.0)) / self.H
        pix = math.sqrt(area) / 8.0
        prob = pix**2.7 / (1.0 + pix**2.7)
        reward = prob - 0.1 * math.sqrt(ox * ox + oy * oy)
        return [ox, oy, self.zoom / 400.0, area / (self.W * self.H), 1.0], reward, self.t >= 400


SAME = "pure Python, the same step"
SIMPLIFIED = "pure Python, simplified step"


def cases(n):
    """(name, step, env-steps per call) of every case, built before any clock starts."""
    rng = np.random.default_rng(0)
    actions = [rng.integers(0, 5, size=(n, 4)) for _ in range(16)]
    out = []

    def cycling(f, items):
        k = iter(range(10**12))
        return lambda: f(items[next(k) % len(items)])

    for threads in (1, 2):
        v = aerotrack.AeroTrackVectorEnv(n, scenario="random", threads=threads)
        v.reset(seed=0)
        out.append((f"AeroTrackVectorEnv({n}).step, threads={threads}", cycling(v.step, actions), n))
        b = aerotrack._aerotrack.VecEnv(n, scenario="random", threads=threads)
        b.reset(0)
        out.append((f"the binding's VecEnv({n}).step alone, threads={threads}", cycling(b.step, actions), n))
    sync = gym.vector.SyncVectorEnv([lambda: aerotrack.AeroTrackEnv(scenario="random") for _ in range(n)])
    sync.reset(seed=0)
    out.append((f"gymnasium SyncVectorEnv({n} x AeroTrackEnv)", cycling(sync.step, actions), n))
    lists = [a.tolist() for a in actions]
    for label, envs in (
        (SAME, [PurePythonEnv(0, i) for i in range(n)]),  # the vector env's seeds under root 0
        (SIMPLIFIED, [PurePythonTracking(i) for i in range(n)]),
    ):
        def pure_step(acts, envs=envs):
            for e, act in zip(envs, acts):
                e.step(act)

        out.append((f"{label}, {n} environments", cycling(pure_step, lists), n))
    one = [np.array(r) for r in actions[0]]
    single = gym.make("AeroTrack-v0", scenario="random")
    single.reset(seed=0)
    out.append(("gym.make('AeroTrack-v0').step (wrappers included)", cycling(single.step, one), 1))
    bare = aerotrack.AeroTrackEnv(scenario="random")
    bare.reset(seed=0)
    out.append(("AeroTrackEnv.step (no wrapper)", cycling(bare.step, one), 1))
    rust = aerotrack._aerotrack.Env("random")
    rust.reset(0)
    out.append(("aerotrack._aerotrack.Env.step (the binding alone)", cycling(rust.step, [list(map(int, r)) for r in one]), 1))
    return out


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--envs", type=int, default=256)
    p.add_argument("--seconds", type=float, default=2.0, help="per case and round")
    p.add_argument("--rounds", type=int, default=3, help="rounds over every case, interleaved")
    a = p.parse_args()
    n = a.envs
    all_cases = cases(n)
    rates = {name: [] for name, _, _ in all_cases}
    # round-robin: every case is timed once per round, so a change in the machine's load
    # shows in every figure of that round rather than in one figure
    for _ in range(a.rounds):
        for name, step, per_call in all_cases:
            rates[name].append(rate(step, per_call, a.seconds))
    per_call = {name: k for name, _, k in all_cases}
    width = max(len(name) for name in rates)
    print(f"{'what':<{width}}  {'env-steps/s':>12}  {'us/call':>9}  range over {a.rounds} rounds")
    median = {}
    for name, rs in rates.items():
        m = float(np.median(rs))
        median[name] = m
        print(f"{name:<{width}}  {m:>12,.0f}  {per_call[name] / m * 1e6:>9.2f}  {min(rs):,.0f} .. {max(rs):,.0f}")
    same = median[f"{SAME}, {n} environments"]
    simplified = median[f"{SIMPLIFIED}, {n} environments"]
    for threads in (1, 2):
        py = median[f"AeroTrackVectorEnv({n}).step, threads={threads}"]
        bare = median[f"the binding's VecEnv({n}).step alone, threads={threads}"]
        print(
            f"threads={threads}: vector step / pure Python, the same step {py / same:.0f}x "
            f"(the issue's target: >= 50x); / pure Python, simplified step {py / simplified:.0f}x; "
            f"the Python class adds {(n / py - n / bare) * 1e6:.1f} us per batch over the binding"
        )
    print(f"the simplified step is {simplified / same:.1f}x as fast as the same step in pure Python")


if __name__ == "__main__":
    main()
