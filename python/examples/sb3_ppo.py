"""Stable-Baselines3 PPO on AeroTrack-v0, saved for evaluate_sb3.py.

pip install "aerotrack[sb3]"   # or: pip install stable-baselines3
python python/examples/sb3_ppo.py --steps 200000 --out target/sb3_aerotrack
"""

import argparse

from stable_baselines3 import PPO
from stable_baselines3.common.env_util import make_vec_env

import aerotrack  # noqa: F401  (registers AeroTrack-v0)

p = argparse.ArgumentParser()
p.add_argument("--steps", type=int, default=200_000)
p.add_argument("--envs", type=int, default=8)
p.add_argument("--scenario", default="random")
p.add_argument("--out", default="target/sb3_aerotrack")
args = p.parse_args()

venv = make_vec_env(
    "AeroTrack-v0", n_envs=args.envs, seed=0, env_kwargs={"scenario": args.scenario}
)
model = PPO("MlpPolicy", venv, n_steps=512, batch_size=1024, learning_rate=3e-4, seed=0, verbose=1)
model.learn(total_timesteps=args.steps)
model.save(args.out)
print(f"saved {args.out}.zip")
