"""The ecosystem: Stable-Baselines3 learns on AeroTrack-v0 and is evaluated with the paper's
protocols; a two-trial Ray Tune sweep of the Rust trainer on a local Ray."""

import os
import socket
import subprocess
import sys

import numpy as np
import pytest

import aerotrack

from conftest import TINY

STEPS = 100  # steps per episode in these tests

# a sweep's trials as small as a test allows: tiny trainings, one evaluation episode
TINY_SWEEP = [
    "--recipes",
    "paper",
    "--episodes",
    str(TINY.episodes),
    "--envs",
    "2",
    "--hidden",
    "8",
    "--max-steps",
    "30",
    "--checkpoint-every",
    "2",
    "--minibatch",
    "16",
    "--seq-len",
    "8",
    "--recognizer",
    "teacher",
    "--validation-episodes",
    "1",
    "--eval-episodes",
    "1",
    "--eval-steps",
    "40",
]


def mean_return(model, seeds):
    env = aerotrack.make("AeroTrack-v0", scenario="rectilinear", episode_steps=STEPS)
    total = 0.0
    for s in seeds:
        obs, _ = env.reset(seed=s)
        done = False
        while not done:
            action, _ = model.predict(obs, deterministic=True)
            obs, r, term, trunc, _ = env.step(action)
            total += float(r)
            done = term or trunc
    return total / len(seeds)


def test_sb3_ppo_raises_the_return_and_is_evaluated(tmp_path):
    sb3 = pytest.importorskip("stable_baselines3")
    import torch

    torch.set_num_threads(1)
    from stable_baselines3.common.env_util import make_vec_env

    venv = make_vec_env(
        "AeroTrack-v0",
        n_envs=4,
        seed=0,
        env_kwargs={"scenario": "rectilinear", "episode_steps": STEPS},
    )
    model = sb3.PPO(
        "MlpPolicy", venv, n_steps=256, batch_size=256, learning_rate=1e-3, seed=0, verbose=0
    )
    seeds = list(range(1000, 1008))
    before = mean_return(model, seeds)
    model.learn(total_timesteps=int(os.environ.get("AEROTRACK_SB3_STEPS", "8192")))
    after = mean_return(model, seeds)
    assert after > before + 5.0, (before, after)  # about -10 -> +3 at 5k steps
    ev = aerotrack.evaluate(model, "stability", name="sb3", out=tmp_path, episodes=1, steps=60)
    assert len(ev.stability[0]) == 7 and "## Stability: sb3" in ev.markdown


def test_sb3_vec_env_adapter_is_the_same_step_vector_env():
    pytest.importorskip("stable_baselines3")
    from aerotrack.sb3 import AeroTrackSB3VecEnv

    n, t = 3, 12
    venv = AeroTrackSB3VecEnv(n, seed=4, scenario="random", episode_steps=t)
    ref = aerotrack.AeroTrackVectorEnv(
        n, scenario="random", episode_steps=t, autoreset_mode="same-step"
    )
    obs = venv.reset()
    ref_obs, _ = ref.reset(seed=4)
    assert np.array_equal(obs, ref_obs) and obs is not ref_obs
    rng = np.random.default_rng(0)
    ends = 0
    for _ in range(2 * t):
        a = rng.integers(0, 5, size=(n, 4))
        obs, rew, dones, infos = venv.step(a)
        r_obs, r_rew, _, r_trunc, r_infos = ref.step(a)
        assert np.array_equal(obs, r_obs) and np.array_equal(rew, r_rew.astype(np.float32))
        assert np.array_equal(dones, r_trunc)
        for i in np.flatnonzero(dones):
            ends += 1
            assert infos[i]["TimeLimit.truncated"]
            assert np.array_equal(infos[i]["terminal_observation"], r_infos["final_obs"][i])
    assert ends == 2 * n


def test_ray_tune_sweep_of_two_trials(tmp_path):
    pytest.importorskip("ray")
    from aerotrack import sweep

    args = sweep.parser().parse_args(
        ["--seeds", "0", "1", *TINY_SWEEP, "--cpus", "2", "--out", str(tmp_path)]
    )
    trials = sweep.run(args)
    assert sorted(t["seed"] for t in trials) == [0, 1]
    for t in trials:
        # a committed checkpoint path (OUT/best), loaded through the folder's pointer
        assert aerotrack.PPO.load(t["dir"]) is not None
        assert np.isfinite(t["accumulated_reward"])
    text = (tmp_path / "SWEEP.md").read_text()
    assert "| paper | paper | 0 |" in text and "| paper | paper | 1 |" in text
    assert (tmp_path / "sweep.csv").read_text().count("\n") == 3


def test_ray_sweep_joins_a_running_cluster(tmp_path):
    """``--address``: the sweep runs its trial on a cluster started beforehand (a one-node
    head started by ``ray start`` here), and leaves that cluster running."""
    ray = pytest.importorskip("ray")
    from aerotrack import sweep

    ray_cli = os.path.join(os.path.dirname(sys.executable), "ray")
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    address = f"127.0.0.1:{port}"
    start = [
        ray_cli,
        "start",
        "--head",
        f"--port={port}",
        "--num-cpus=1",
        "--include-dashboard=false",
        "--disable-usage-stats",
    ]
    subprocess.run(start, check=True, capture_output=True, timeout=180)
    try:
        args = sweep.parser().parse_args(
            ["--seeds", "3", *TINY_SWEEP, "--address", address, "--out", str(tmp_path / "out")]
        )
        trials = sweep.run(args)
        assert [t["seed"] for t in trials] == [3]
        assert aerotrack.PPO.load(trials[0]["dir"]) is not None
        # the sweep joined that cluster (one node of one CPU, where a local Ray of its own
        # would have had --cpus, by default every core) and left it up
        assert ray.is_initialized()
        assert len([n for n in ray.nodes() if n["Alive"]]) == 1
        assert ray.cluster_resources().get("CPU") == 1
    finally:
        ray.shutdown()
        subprocess.run([ray_cli, "stop", "--force"], capture_output=True, timeout=180)
