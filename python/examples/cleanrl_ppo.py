"""CleanRL-style single-file PPO on the Rust vector environment (torch, MultiDiscrete heads).

    pip install torch
    python python/examples/cleanrl_ppo.py --num-envs 64 --total-steps 500000

The vector environment returns the same numpy buffers every step (``docs/PYTHON.md``):
this loop copies them into its rollout tensors at once, as CleanRL does.
"""

import argparse
import time

import numpy as np
import torch
import torch.nn as nn
from torch.distributions import Categorical

import aerotrack

p = argparse.ArgumentParser()
p.add_argument("--num-envs", type=int, default=64)
p.add_argument("--num-steps", type=int, default=128, help="steps per environment per rollout")
p.add_argument("--total-steps", type=int, default=500_000)
p.add_argument("--scenario", default="random")
p.add_argument("--lr", type=float, default=3e-4)
p.add_argument("--gamma", type=float, default=0.99)
p.add_argument("--gae-lambda", type=float, default=0.95)
p.add_argument("--clip", type=float, default=0.2)
p.add_argument("--epochs", type=int, default=4)
p.add_argument("--minibatches", type=int, default=4)
p.add_argument("--ent-coef", type=float, default=0.003)
p.add_argument("--seed", type=int, default=0)
args = p.parse_args()
torch.manual_seed(args.seed)

envs = aerotrack.make_vec(args.num_envs, scenario=args.scenario, threads=2)
N, T, HEADS, LEVELS = args.num_envs, args.num_steps, 4, 5


class Agent(nn.Module):
    def __init__(self):
        super().__init__()
        self.critic = nn.Sequential(
            nn.Linear(5, 64), nn.Tanh(), nn.Linear(64, 64), nn.Tanh(), nn.Linear(64, 1)
        )
        self.actor = nn.Sequential(
            nn.Linear(5, 64), nn.Tanh(), nn.Linear(64, 64), nn.Tanh(), nn.Linear(64, HEADS * LEVELS)
        )

    def act(self, x, action=None):
        dist = Categorical(logits=self.actor(x).view(-1, HEADS, LEVELS))
        if action is None:
            action = dist.sample()
        return (
            action,
            dist.log_prob(action).sum(1),
            dist.entropy().sum(1),
            self.critic(x).squeeze(1),
        )


agent = Agent()
opt = torch.optim.Adam(agent.parameters(), lr=args.lr, eps=1e-5)
obs_buf = torch.zeros(T, N, 5)
act_buf = torch.zeros(T, N, HEADS, dtype=torch.long)
logp_buf, rew_buf, val_buf = torch.zeros(T, N), torch.zeros(T, N), torch.zeros(T, N)
start_buf = torch.zeros(T, N)  # 1 where the step was NEXT_STEP's reset step (no transition)

obs, _ = envs.reset(seed=args.seed)
next_obs = torch.tensor(obs, dtype=torch.float32)  # a copy of the reused buffer
next_reset = torch.zeros(N)
returns, ep_ret = [], np.zeros(N)
t0, steps = time.time(), 0
for update in range(args.total_steps // (N * T)):
    for t in range(T):
        obs_buf[t], start_buf[t] = next_obs, next_reset
        with torch.no_grad():
            a, logp, _, v = agent.act(next_obs)
        act_buf[t], logp_buf[t], val_buf[t] = a, logp, v
        o, r, term, trunc, _ = envs.step(a.numpy())
        rew_buf[t] = torch.tensor(r, dtype=torch.float32)
        ep_ret += r
        for i in np.flatnonzero(trunc):
            returns.append(ep_ret[i])
            ep_ret[i] = 0.0
        # NEXT_STEP: an environment that ended resets on the next call, ignoring that action
        next_obs, next_reset = (
            torch.tensor(o, dtype=torch.float32),
            torch.tensor(trunc, dtype=torch.float32),
        )
        steps += N
    with torch.no_grad():
        next_v = agent.act(next_obs)[3]
        adv, last = torch.zeros(T, N), torch.zeros(N)
        for t in reversed(range(T)):
            nv = next_v if t == T - 1 else val_buf[t + 1]
            nonterminal = 1.0 - (next_reset if t == T - 1 else start_buf[t + 1])
            delta = rew_buf[t] + args.gamma * nv * nonterminal - val_buf[t]
            last = delta + args.gamma * args.gae_lambda * nonterminal * last
            adv[t] = last
        ret = adv + val_buf
    keep = (start_buf == 0).reshape(-1)  # drop the reset steps: no action took effect there
    b_obs, b_act = obs_buf.reshape(-1, 5)[keep], act_buf.reshape(-1, HEADS)[keep]
    b_logp, b_adv, b_ret = logp_buf.reshape(-1)[keep], adv.reshape(-1)[keep], ret.reshape(-1)[keep]
    size = b_obs.shape[0]
    for _epoch in range(args.epochs):
        for mb in torch.randperm(size).chunk(args.minibatches):
            _, logp, ent, v = agent.act(b_obs[mb], b_act[mb])
            ratio = (logp - b_logp[mb]).exp()
            a_n = (b_adv[mb] - b_adv[mb].mean()) / (b_adv[mb].std() + 1e-8)
            pg = torch.max(-a_n * ratio, -a_n * ratio.clamp(1 - args.clip, 1 + args.clip)).mean()
            loss = pg + 0.5 * ((v - b_ret[mb]) ** 2).mean() - args.ent_coef * ent.mean()
            opt.zero_grad()
            loss.backward()
            nn.utils.clip_grad_norm_(agent.parameters(), 0.5)
            opt.step()
    recent = np.mean(returns[-50:]) if returns else float("nan")
    rate = steps / (time.time() - t0)
    print(f"update {update + 1}: {steps} steps, {rate:.0f} steps/s, return {recent:.2f}")

torch.save(agent.state_dict(), "target/cleanrl_aerotrack.pt")
