"""RLlib PPO on the Rust vector environment, registered with ``register_env``.

    pip install "ray[rllib]" torch
    python python/examples/rllib_ppo.py --iterations 20

RLlib's env runners make the environment with ``gym.make_vec``; with
``gym_env_vectorize_mode=VECTOR_ENTRY_POINT`` the registered creator is called with
``num_envs`` and returns the whole ``AeroTrackVectorEnv`` (stepped in Rust), so RLlib does
not wrap N Python environments itself.
"""

import argparse

import gymnasium as gym
from ray.rllib.algorithms.ppo import PPOConfig
from ray.tune.registry import register_env

import aerotrack

p = argparse.ArgumentParser()
p.add_argument("--iterations", type=int, default=20)
p.add_argument("--envs", type=int, default=64)
p.add_argument("--scenario", default="random")
args = p.parse_args()

register_env(
    "aerotrack-vec",
    # RLlib passes its env config with num_envs; each env runner gets its own root seed
    lambda cfg: aerotrack.AeroTrackVectorEnv(
        num_envs=cfg.get("num_envs", 1),
        scenario=cfg.get("scenario", "random"),
        seed=getattr(cfg, "worker_index", 0),
    ),
)
config = (
    PPOConfig()
    .environment("aerotrack-vec", env_config={"scenario": args.scenario})
    .env_runners(
        num_env_runners=1,
        num_envs_per_env_runner=args.envs,
        gym_env_vectorize_mode=gym.VectorizeMode.VECTOR_ENTRY_POINT,
    )
    .training(train_batch_size_per_learner=4096, minibatch_size=512, lr=3e-4)
)
algo = config.build_algo()
for i in range(args.iterations):
    r = algo.train()
    ret = r.get("env_runners", {}).get("episode_return_mean")
    print(f"iteration {i + 1}: episode return mean {ret}")
algo.stop()
