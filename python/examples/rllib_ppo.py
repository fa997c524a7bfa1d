"""RLlib PPO on the Rust vector environment, registered with ``register_env``.

    pip install "ray[rllib]" torch          # beside the aerotrack wheel
    python python/examples/rllib_ppo.py     # 2 small iterations: seconds after Ray is up
    python python/examples/rllib_ppo.py --iterations 200 --envs 64 --batch 16384 \\
        --minibatch 1024 --epochs 10 --episode-steps 400 --hidden 256 --env-runners 1

RLlib's env runners make the environment with ``gym.make_vec``. With
``gym_env_vectorize_mode=VECTOR_ENTRY_POINT`` the registered creator is called once with
``num_envs`` and returns the whole ``AeroTrackVectorEnv`` (stepped in Rust), so RLlib does
not wrap N Python environments itself. Two settings matter:

- ``copy=True``: RLlib keeps every observation row it is handed in its episodes, while the
  vector environment overwrites its buffers in place by default; without copies every stored
  observation of an environment would read as its latest one.
- ``.debugging(seed=S)``: env runner k resets its environments with root seed S + k (RLlib
  adds the runner's index), so the runners' episodes differ and a run is repeatable.

``main(argv)`` returns the algorithm and the results of its iterations (the test of this
example, ``python/tests/test_rllib.py``, calls it).
"""

import argparse
import math
import sys
import time

import gymnasium as gym

import aerotrack

ENV_NAME = "aerotrack-vec"


def make_env(cfg):
    """RLlib's env creator: ``cfg`` is the env config with ``num_envs`` added by RLlib."""
    steps = cfg.get("episode_steps")
    return aerotrack.AeroTrackVectorEnv(
        num_envs=int(cfg.get("num_envs", 1)),
        scenario=cfg.get("scenario", "random"),
        episode_steps=None if steps is None else int(steps),
        threads=int(cfg.get("threads", 1)),
        copy=True,
    )


def parser():
    p = argparse.ArgumentParser(description="RLlib PPO on the aerotrack vector environment")
    p.add_argument("--iterations", type=int, default=2, help="training iterations (default 2)")
    p.add_argument("--envs", type=int, default=16, help="environments per env runner")
    p.add_argument(
        "--env-runners", type=int, default=1, help="remote env runners (0: sample in the driver)"
    )
    p.add_argument("--batch", type=int, default=1024, help="env steps per iteration")
    p.add_argument("--minibatch", type=int, default=256)
    p.add_argument("--epochs", type=int, default=4, help="passes over each batch")
    p.add_argument("--lr", type=float, default=3e-4)
    p.add_argument("--hidden", type=int, default=64, help="width of the two hidden layers")
    p.add_argument("--scenario", default="random")
    p.add_argument(
        "--episode-steps", type=int, default=64, help="the time limit (the paper's is 400)"
    )
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--cpus", type=int, default=2, help="CPUs of the local Ray")
    p.add_argument("--address", default=None, help="a running Ray cluster (ray.init(address=...))")
    return p


def ppo_config(args):
    from ray.rllib.algorithms.ppo import PPOConfig
    from ray.rllib.core.rl_module.default_model_config import DefaultModelConfig

    return (
        PPOConfig()
        .environment(
            ENV_NAME,
            env_config={"scenario": args.scenario, "episode_steps": args.episode_steps},
        )
        .env_runners(
            num_env_runners=args.env_runners,
            num_envs_per_env_runner=args.envs,
            gym_env_vectorize_mode=gym.VectorizeMode.VECTOR_ENTRY_POINT,
            rollout_fragment_length="auto",
        )
        .training(
            train_batch_size_per_learner=args.batch,
            minibatch_size=args.minibatch,
            num_epochs=args.epochs,
            lr=args.lr,
        )
        .rl_module(model_config=DefaultModelConfig(fcnet_hiddens=[args.hidden, args.hidden]))
        .debugging(seed=args.seed)
    )


def main(argv=None, log=print):
    args = parser().parse_args(argv)
    for name in (
        "iterations",
        "envs",
        "batch",
        "minibatch",
        "epochs",
        "hidden",
        "episode_steps",
        "cpus",
    ):
        if getattr(args, name) < 1:
            parser().error(f"--{name.replace('_', '-')}: expected a positive integer")
    if args.env_runners < 0:
        parser().error("--env-runners: expected 0 or more")
    import ray
    from ray.tune.registry import register_env

    if tuple(int(v) for v in ray.__version__.split(".")[:2]) < (2, 52):
        # earlier env runners register no vector entry point: gym.make_vec fails inside
        # each remote env runner, which RLlib restarts instead of stopping
        sys.exit(f"rllib_ppo.py: needs ray[rllib] 2.52 or later, found {ray.__version__}")
    if args.address:
        ray.init(address=args.address, ignore_reinit_error=True)
    else:
        ray.init(num_cpus=args.cpus, include_dashboard=False, ignore_reinit_error=True)
    register_env(ENV_NAME, make_env)
    algo = ppo_config(args).build_algo()
    results = []
    for i in range(args.iterations):
        t0 = time.perf_counter()
        r = algo.train()
        results.append(r)
        runners = r.get("env_runners", {})
        ret = runners.get("episode_return_mean")
        ret = math.nan if ret is None else ret
        steps = runners.get("num_env_steps_sampled_lifetime", 0)
        log(
            f"iteration {i + 1}: {steps} env steps, episode return mean {ret:.3f}, "
            f"{time.perf_counter() - t0:.1f} s"
        )
    return algo, results


if __name__ == "__main__":
    algo, _ = main()
    algo.stop()
    sys.exit(0)
