#!/usr/bin/env python3
"""aerotrack's own networks in CPU PyTorch: the peer for the `ppo` criterion benches.

The paper's actor-critic exactly as crates/aerotrack-ppo builds it (FC(5->h) -> FC(h->h) +
Mish -> GRU(h) + Mish -> head; the actor's head 4x5 logits, the critic's one value; separate
weights and separate Adam optimisers), timed on the same work as our benches:

  act_b1          actor + critic + GRU step for one observation, log-softmax, sample
  forward_b64     actor + critic + GRU step for 64 observations (no gradient)
  update_256      one PPO minibatch update: 16 sequences x 16 steps replayed from their
                  stored hidden states, clipped surrogate + entropy for the actor, value
                  loss for the critic, backward, gradient-norm clip 0.5, two Adam steps

Usage: python3 bench/torch_aerotrack.py --threads 1 [--json out.json] [--target-s 1.5]
Timing and the idle-machine wait come from bench/timing.py (median of per-call
perf_counter_ns after a warm-up), as in bench/peer_torch.py.
"""

import argparse
import os
import sys

import torch
import torch.nn as nn
import torch.nn.functional as F

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from timing import add_wait_option, apply_wait_option, machine_info, time_calls, write_results

p = argparse.ArgumentParser()
p.add_argument("--threads", type=int, required=True)
p.add_argument("--target-s", type=float, default=1.5)
p.add_argument("--json", type=str, default=None)
add_wait_option(p)
args = p.parse_args()
apply_wait_option(args)
torch.set_num_threads(args.threads)
torch.manual_seed(0)
RESULTS = []


def bench(name, fn):
    r = dict(name=name, threads=args.threads, **time_calls(fn, target_s=args.target_s))
    RESULTS.append(r)
    print(
        f"{name:<40s} thr={args.threads} med={r['median_us']:10.2f}us "
        f"p10={r['p10_us']:10.2f} p90={r['p90_us']:10.2f} other={r['other_load']:.2f}",
        flush=True,
    )


class Net(nn.Module):
    def __init__(self, out, h=128):
        super().__init__()
        self.fc1 = nn.Linear(5, h)
        self.fc2 = nn.Linear(h, h)
        self.gru = nn.GRU(h, h, batch_first=True)
        self.head = nn.Linear(h, out)

    def body_in(self, x):
        return F.mish(self.fc2(self.fc1(x)))

    def step(self, x, h):
        """One step: x (B, 5), h (B, h) -> head (B, out), h'."""
        a = self.body_in(x)
        h2 = torch._VF.gru_cell(
            a,
            h,
            self.gru.weight_ih_l0,
            self.gru.weight_hh_l0,
            self.gru.bias_ih_l0,
            self.gru.bias_hh_l0,
        )
        return self.head(F.mish(h2)), h2

    def seq(self, x, h0):
        """Sequences: x (B, L, 5), h0 (B, h) -> head (B*L, out)."""
        b, length, _ = x.shape
        a = self.body_in(x)
        hs, _ = self.gru(a, h0.unsqueeze(0))
        return self.head(F.mish(hs)).reshape(b * length, -1)


H = 128
actor, critic = Net(20), Net(1)
pa = torch.optim.Adam(actor.parameters(), lr=1e-4)
pc_ = torch.optim.Adam(critic.parameters(), lr=2e-4)

# act at batch 1
x1, ha1, hc1 = torch.randn(1, 5), torch.zeros(1, H), torch.zeros(1, H)


def act_b1():
    with torch.no_grad():
        lg, _ = actor.step(x1, ha1)
        v, _ = critic.step(x1, hc1)
        lp = torch.log_softmax(lg.view(4, 5), -1)
        a = torch.multinomial(lp.exp(), 1)
        return a, lp.gather(-1, a).sum(), v


bench("ours act_b1 (actor+critic+GRU, sample)", act_b1)


def actor_only_b1():
    with torch.no_grad():
        lg, _ = actor.step(x1, ha1)
        lp = torch.log_softmax(lg.view(4, 5), -1)
        return torch.multinomial(lp.exp(), 1)


bench("ours act_actor_only_b1", actor_only_b1)

x64, ha64, hc64 = torch.randn(64, 5), torch.zeros(64, H), torch.zeros(64, H)


def forward_b64():
    with torch.no_grad():
        lg, _ = actor.step(x64, ha64)
        v, _ = critic.step(x64, hc64)
        return torch.log_softmax(lg.view(64, 4, 5), -1), v


bench("ours forward_b64 (actor+critic+GRU)", forward_b64)

# one recurrent PPO minibatch update, 16 x 16
B, L = 16, 16
obs = torch.randn(B, L, 5)
h0a, h0c = torch.randn(B, H) * 0.1, torch.randn(B, H) * 0.1
acts = torch.randint(0, 5, (B * L, 4))
adv = torch.randn(B * L)
ret = torch.randn(B * L)
with torch.no_grad():
    lp0 = torch.log_softmax(actor.seq(obs, h0a).view(-1, 4, 5), -1)
    old = lp0.gather(-1, acts.unsqueeze(-1)).squeeze(-1).sum(-1)


def update_256():
    pa.zero_grad(set_to_none=True)
    lp = torch.log_softmax(actor.seq(obs, h0a).view(-1, 4, 5), -1)
    logp = lp.gather(-1, acts.unsqueeze(-1)).squeeze(-1).sum(-1)
    ent = -(lp.exp() * lp).sum((1, 2))
    ratio = torch.exp(logp - old)
    a = (adv - adv.mean()) / (adv.std() + 1e-8)
    surr = torch.min(ratio * a, torch.clamp(ratio, 0.8, 1.2) * a).mean()
    loss = -surr - 0.01 * ent.mean()
    loss.backward()
    nn.utils.clip_grad_norm_(actor.parameters(), 0.5)
    pa.step()
    pc_.zero_grad(set_to_none=True)
    v = critic.seq(obs, h0c).squeeze(-1)
    lv = 0.5 * ((v - ret) ** 2).mean()
    lv.backward()
    nn.utils.clip_grad_norm_(critic.parameters(), 0.5)
    pc_.step()


bench("ours update_256 (16x16, both nets)", update_256)

meta = machine_info()
meta.update(
    torch=torch.__version__,
    threads=torch.get_num_threads(),
    cpu_capability=torch.backends.cpu.get_cpu_capability(),
)
write_results(meta, RESULTS, args.json)
