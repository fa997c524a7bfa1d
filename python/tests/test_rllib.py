"""RLlib PPO on the vector environment (``python/examples/rllib_ppo.py``): two training
iterations on a remote env runner, whose samples are checked against the Rust environment.
Skipped when ``ray.rllib`` (or torch) is not importable: ``scripts/test`` installs them after
its main pytest run and runs this file on its own, since RLlib pins an older Gymnasium
(docs/PYTHON.md)."""

import importlib.util
from pathlib import Path

import numpy as np
import pytest

import aerotrack

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "rllib_ppo.py"


def load_example():
    spec = importlib.util.spec_from_file_location("rllib_ppo_example", EXAMPLE)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_rllib_ppo_trains_on_the_rust_vector_env():
    pytest.importorskip("torch")
    pytest.importorskip("ray.rllib")
    import ray

    example = load_example()
    envs, steps, batch = 8, 20, 320
    argv = [
        "--iterations",
        "2",
        "--envs",
        str(envs),
        "--episode-steps",
        str(steps),
        "--batch",
        str(batch),
        "--minibatch",
        "160",
        "--epochs",
        "2",
        "--hidden",
        "16",
        "--seed",
        "5",
    ]
    lines: list[str] = []
    algo, results = example.main(argv, log=lines.append)
    try:
        assert len(results) == 2 and len(lines) == 2
        for i, r in enumerate(results):
            runners = r["env_runners"]
            # the batch came from the env runner's 8 environments: 40 steps each, so every
            # environment ended two episodes of 20 steps in each iteration
            assert runners["num_env_steps_sampled_lifetime"] == (i + 1) * batch, runners
            assert runners["episode_len_mean"] == steps
            assert np.isfinite(runners["episode_return_mean"])
            # the paper's reward is in [-n, m] = [-0.1, 0.1] per step (configs/world.toml)
            assert abs(runners["episode_return_mean"]) <= 0.1 * steps
            assert np.isfinite(r["learners"]["default_policy"]["total_loss"])

        # a fresh chunk of the env runner's samples, replayed on the Rust vector
        # environment from the root seed it used: the same observations and rewards
        k = 5

        def probe(runner):
            episodes = runner.sample(num_timesteps=runner.num_envs * k, force_reset=True)
            return runner.env.unwrapped.root_seed, [
                (
                    np.asarray(e.get_observations()),
                    np.asarray(e.get_actions()),
                    np.asarray(e.get_rewards()),
                )
                for e in episodes
            ]

        ((root, chunks),) = algo.env_runner_group.foreach_env_runner(probe, local_env_runner=False)
        assert len(chunks) == envs and all(len(c[1]) == k for c in chunks)
        ref = aerotrack.AeroTrackVectorEnv(envs, scenario="random", episode_steps=steps)
        obs, _ = ref.reset(seed=root)
        assert np.array_equal(np.stack([c[0][0] for c in chunks]), obs)
        for t in range(k):
            actions = np.stack([c[1][t] for c in chunks])
            obs, rewards, _, _, _ = ref.step(actions)
            assert np.array_equal(np.stack([c[0][t + 1] for c in chunks]), obs), t
            assert np.array_equal(np.array([c[2][t] for c in chunks]), rewards), t
        # the policy acts: not every environment got the same actions
        assert len({c[1].tobytes() for c in chunks}) > 1
    finally:
        algo.stop()
        ray.shutdown()


def test_rllib_example_refuses_an_older_ray(monkeypatch):
    ray = pytest.importorskip("ray")
    example = load_example()
    monkeypatch.setattr(ray, "__version__", "2.51.3")
    with pytest.raises(SystemExit) as stop:
        example.main(["--iterations", "1"])
    message = str(stop.value)
    assert "2.52 or later" in message and "2.51.3" in message
    # refused before any Ray was started
    assert not ray.is_initialized()
