"""The benchmarks' pure-Python peer (bench/pure_python_env.py) computes the Rust
step: fed a Python port of the Rust random generator, it gives the Rust environment's
observations, rewards, time limits and ground truth, noise included, across auto-resets."""

import math
import random
import sys
from pathlib import Path

import numpy as np
import pytest

import aerotrack

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "bench"))
import pure_python_env as pp

MASK32 = (1 << 32) - 1
MASK64 = (1 << 64) - 1
MASK128 = (1 << 128) - 1


class RustRng:
    """rand_pcg's Pcg64Mcg (128-bit MCG, XSL-RR output) seeded by rand_core's
    `seed_from_u64` (PCG32 fills the 16-byte seed), with rand 0.9's samplers behind the
    interface the peer uses: `random()` is `Rng::random::<f64>()` (53 high bits),
    `uniform(a, b)` is `random_range` on floats (52 bits in [1, 2) minus 1, times the
    width, plus the low end) and `getrandbits(1)` is `Rng::random::<bool>()` (the sign bit
    of `next_u32`, the low half of `next_u64`)."""

    MULTIPLIER = 0x2360_ED05_1FC6_5DA4_4385_DF64_9FCC_F645

    def __init__(self, seed):
        s = seed & MASK64
        words = []
        for _ in range(4):
            s = (s * 6364136223846793005 + 11634580027462260723) & MASK64
            x = (((s >> 18) ^ s) >> 27) & MASK32
            rot = s >> 59
            words.append((x >> rot) | ((x << (32 - rot)) & MASK32))
        state = words[0] | words[1] << 32 | words[2] << 64 | words[3] << 96
        self.state = state | 1

    def next_u64(self):
        self.state = state = (self.state * self.MULTIPLIER) & MASK128
        rot = state >> 122
        x = ((state >> 64) ^ state) & MASK64
        return (x >> rot) | ((x << (64 - rot)) & MASK64)

    def random(self):
        return (self.next_u64() >> 11) * 2.0**-53

    def uniform(self, a, b):
        return (self.next_u64() >> 12) * 2.0**-52 * (b - a) + a

    def getrandbits(self, k):
        assert k == 1, "the peer draws single bits only"
        return (self.next_u64() & MASK32) >> 31


# Python's math functions are the platform's libm, the Rust step's are the libm crate's
# (and its own series for the camera's sin/cos and the vehicle's small turns): the last bits
# may differ, so values are compared to 1e-11 relative, and within 1e-11 absolute on the
# scale of each quantity (a centre that is 0 up to rounding at a reset, say). Measured: the
# largest difference is 3e-14 of a value's size here, and 2e-13 (a box's area) over 9,000
# frames of long episodes with other actions.
RTOL = 1e-11
SCALE = {
    "obs": 1.0,
    "reward": 1.0,
    "centre_px": 1e3,
    "cle_px": 1e3,
    "cle_deg": 1.0,
    "area_px": 1e3,
    "teacher_p": 1.0,
    "reward_p": 1.0,
    "range_m": 1e3,
    "aspect_deg": 180.0,
    "camera": 180.0,
    "commanded": 180.0,
    "zoom": 100.0,
    "uav_position": 1e3,
    "uav_velocity": 10.0,
    "vehicle_position": 1e3,
    "vehicle_velocity": 10.0,
    "vehicle_heading_rad": 1.0,
}
EXACT = ("step", "visible", "detected", "signal_cut")


def close(field, got, want, worst):
    if want is None or got is None:
        assert got is None and want is None, (field, got, want)
        return
    got, want = np.atleast_1d(np.asarray(got, float)), np.atleast_1d(np.asarray(want, float))
    assert got.shape == want.shape, (field, got, want)
    err = np.abs(got - want)
    tol = RTOL * np.maximum(np.abs(got), np.abs(want)) + RTOL * SCALE[field]
    assert np.all(err <= tol), (field, got.tolist(), want.tolist())
    worst[field] = max(worst.get(field, 0.0), float(np.max(err / (np.abs(want) + SCALE[field]))))


def compare(port, rust, obs, rust_obs, worst):
    close("obs", obs, rust_obs, worst)
    mine, theirs = port.info(), rust.info()
    assert set(mine) == set(theirs)
    for k, v in theirs.items():
        if k in EXACT:
            assert mine[k] == v, (k, mine[k], v)
        else:
            close(k, mine[k], v, worst)


def test_seed_derivation_matches_rust():
    for root, index, episode in [(0, 0, 0), (0, 1, 2), (7, 255, 3), (2**64 - 1, 5, 9)]:
        assert pp.episode_seed(root, index, episode) == aerotrack.episode_seed(root, index, episode)


@pytest.mark.parametrize(
    "scenario, sensor, limit, steps",
    [
        ("random", "default", 60, 150),  # the benchmark's case, across two auto-resets
        ("vibration", "default", 50, 60),  # rectilinear motion, the gimbal vibration on
        ("robustness", "default", 125, 130),  # the signal cut of steps [100, 120)
        ("random", "ideal", 40, 50),  # the ground truth as the detection, no latency
    ],
)
def test_the_port_steps_as_the_rust_environment(scenario, sensor, limit, steps):
    root, index = 11, 3
    rng = np.random.default_rng(5)
    port = pp.PurePythonEnv(
        root, index, scenario=scenario, sensor=sensor, episode_steps=limit, rng=RustRng
    )
    rust = aerotrack._aerotrack.Env(scenario, sensor=sensor, episode_steps=limit)
    worst: dict[str, float] = {}
    episode = 0
    compare(port, rust, port.obs, rust.reset(aerotrack.episode_seed(root, index, 0)), worst)
    ended, resets = False, 0
    seen = dict(detected=0, lost=0, partly_in_image=0, missed=0, vibrating=0, cut=0)
    for _ in range(steps):
        a = [int(k) for k in rng.integers(0, 5, size=4)]
        obs, reward, truncated = port.step(a)
        if ended:
            episode += 1
            resets += 1
            want, want_reward, want_truncated = (
                rust.reset(aerotrack.episode_seed(root, index, episode)),
                0.0,
                False,
            )
        else:
            want, want_reward, want_truncated = rust.step(a)
        ended = want_truncated
        assert truncated == want_truncated
        close("reward", reward, want_reward, worst)
        compare(port, rust, obs, want, worst)
        info = port.info()
        seen["detected" if obs[4] > 0.5 else "lost"] += 1
        seen["partly_in_image"] += 0.0 < port.truth[10] < 1.0
        seen["missed"] += port.pending is None and info["area_px"] > 0.0 and sensor != "ideal"
        seen["vibrating"] += info["camera"][1] != info["commanded"][1]
        seen["cut"] += info["signal_cut"]
    assert resets == (steps - 1) // (limit + 1)
    # the comparison went through the branches of the step: reported and lost frames, a
    # box cut by the image border, the detector's misses, the vibration, the signal cut
    assert seen["detected"] > 0 and seen["lost"] > 0 and seen["partly_in_image"] > 0, seen
    if sensor == "ideal":
        assert seen["missed"] == 0, seen
    elif scenario == "random":
        assert seen["missed"] > 0, seen
    assert (seen["vibrating"] > 0) == (scenario == "vibration"), seen
    assert seen["cut"] == (20 if scenario == "robustness" else 0), seen
    print(scenario, sensor, seen, {k: f"{v:.1e}" for k, v in worst.items()})


def test_the_port_is_the_rust_vector_environment():
    """256 would be the benchmark's; 6 environments with NEXT_STEP auto-reset, as
    `AeroTrackVectorEnv(n, scenario="random")` steps them."""
    n, limit, root = 6, 30, 4
    envs = [pp.PurePythonEnv(root, i, episode_steps=limit, rng=RustRng) for i in range(n)]
    proto = aerotrack._aerotrack.Env(scenario="random", episode_steps=limit)
    vec = aerotrack._aerotrack.VecEnv(n, proto, seed=root)
    obs = vec.reset(root)
    worst: dict[str, float] = {}
    for i, e in enumerate(envs):
        close("obs", e.obs, obs[i], worst)
    rng = np.random.default_rng(1)
    for _ in range(70):
        a = rng.integers(0, 5, size=(n, 4))
        obs, rew, term, trunc = vec.step(a)
        for i, e in enumerate(envs):
            o, r, t = e.step(a[i].tolist())
            close("obs", o, obs[i], worst)
            close("reward", r, rew[i], worst)
            assert t == trunc[i] and not term[i]
    assert all(e.episode == 2 for e in envs)


def test_the_generator_port_is_rands():
    """The generator port's first two draws are the Rust ones: they place the vehicle, and
    its position at a reset involves no rounding of ours, so it is equal to the bit."""
    seed = aerotrack.episode_seed(0, 0, 0)
    init = RustRng(pp.derive_seed(seed, pp.INIT))
    x, y = init.uniform(-2000.0, 2000.0), init.uniform(-2000.0, 2000.0)
    rust = aerotrack._aerotrack.Env("random")
    rust.reset(seed)
    vehicle = rust.info()["vehicle_position"]
    assert (x, y) == (vehicle[0], vehicle[1])


def test_with_pythons_generator_the_episodes_run_and_reset():
    """The benchmark's configuration (random.Random): observations in the observation
    space, the time limit, the auto-reset's zero reward, and tracking that sees the
    vehicle (a held camera loses it only slowly)."""
    e = pp.PurePythonEnv(0, 0, episode_steps=50)
    assert e.rng is random.Random
    found = 0
    for t in range(102):
        obs, reward, truncated = e.step([2, 2, 2, 2])
        assert len(obs) == 5 and all(math.isfinite(v) for v in obs)
        assert -1.0 <= obs[0] <= 1.0 and -1.0 <= obs[1] <= 1.0 and 0.0 <= obs[3] <= 1.0
        assert truncated == (t in (49, 100))
        if t == 50:
            assert reward == 0.0 and e.steps == 0 and e.episode == 1
        found += obs[4] == 1.0
    assert found > 50
