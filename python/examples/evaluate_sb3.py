"""The paper's protocols on an SB3 model (from sb3_ppo.py), beside the PID baseline.

python python/examples/evaluate_sb3.py --model target/sb3_aerotrack.zip --episodes 30
"""

import argparse

from stable_baselines3 import PPO

import aerotrack

p = argparse.ArgumentParser()
p.add_argument("--model", default="target/sb3_aerotrack.zip")
p.add_argument("--protocol", default="all", help="stability, image-quality, robustness or all")
p.add_argument("--episodes", type=int, default=30, help="episodes per stability scenario")
p.add_argument("--runs", type=int, default=50, help="robustness runs")
p.add_argument("--out", default="target/sb3_eval")
args = p.parse_args()

model = PPO.load(args.model)
ev = aerotrack.evaluate(
    model,  # its predict(obs, deterministic=True) acts
    args.protocol,
    name="sb3-ppo",
    baseline=aerotrack.PID(),
    episodes=args.episodes,
    runs=args.runs,
    out=args.out,
)
print(ev.markdown)
print(f"files in {ev.out}")
