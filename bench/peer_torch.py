#!/usr/bin/env python3
"""CPU PyTorch twins of the cases in crates/aerotrack-ppo/benches/peers.rs.

Each case here does the work of the criterion case of the same name (shapes, losses,
optimiser settings), so that bench/table.py can set the two medians side by side:

  a_policy_mlp_train_b256            5-128-128-20 tanh MLP, batch 256: forward, MSE,
                                     backward, Adam (lr 3e-4)
  b_policy_mlp_fwd_b{1,16,64,256}    the same MLP's forward without gradients
  c_gru5_t16_b64_train               GRU(5 -> 128) over 16 steps x 64 sequences, then
                                     Linear(128 -> 20), MSE, backward, Adam
  c_gru5_t16_b64_fwd                 the GRU's forward alone, without gradients
  d_gru128_t16_b64_train / _fwd      the same with GRU(128 -> 128)
  e_ppo_multidiscrete_b256_step      PPO loss for a MultiDiscrete 4 x 5 policy, batch 256:
                                     shared tanh body, policy and value heads, clipped
                                     surrogate + 0.5 value loss - 0.01 entropy, backward,
                                     one Adam (eps 1e-5) over all parameters
  e_ppo_multidiscrete_b256_step_clip05   ... with gradient-norm clipping at 0.5
  e_ppo_act_b{1,64}                  the same agent choosing actions (forward, one draw per
                                     head, the draws' summed log-probability), no gradient

Extra cases, for reading only (no Rust twin in the table):

  x_gru_cell_step_b{1,64}            one GRUCell(128 -> 128) step without gradients
  x_policy_mlp_train_b256_fused      case a with Adam(fused=True)

Usage: python3 bench/peer_torch.py --threads 1 --json target/perf/torch_1.json [--target-s 1.5]
       [--only SUBSTRING]
Timing: bench/timing.py (idle-machine wait, warm-up, median of per-call perf_counter_ns).
"""

import argparse
import os
import sys

import torch
import torch.nn as nn
import torch.nn.functional as F

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from timing import add_wait_option, apply_wait_option, machine_info, time_calls, write_results

HIDDEN = 128
HEADS, CHOICES = 4, 5


def tanh_mlp(sizes):
    """Linear -> tanh -> ... -> Linear (no activation after the last layer)."""
    layers = []
    for i, (n_in, n_out) in enumerate(zip(sizes[:-1], sizes[1:])):
        layers.append(nn.Linear(n_in, n_out))
        if i < len(sizes) - 2:
            layers.append(nn.Tanh())
    return nn.Sequential(*layers)


def supervised_step(params, loss_fn, **adam):
    """One optimiser step on `loss_fn()`: clear gradients, backward, Adam."""
    opt = torch.optim.Adam(params, **adam)

    def step():
        opt.zero_grad(set_to_none=True)
        loss_fn().backward()
        opt.step()

    return step


def no_grad(fn):
    def wrapped():
        with torch.no_grad():
            return fn()

    return wrapped


class MultiDiscreteAgent(nn.Module):
    """Tanh body 5-128-128 with a 4 x 5 logits head and a value head."""

    def __init__(self):
        super().__init__()
        self.body = tanh_mlp([5, HIDDEN, HIDDEN])
        self.body.append(nn.Tanh())
        self.logits = nn.Linear(HIDDEN, HEADS * CHOICES)
        self.value = nn.Linear(HIDDEN, 1)

    def forward(self, obs):
        h = self.body(obs)
        return self.logits(h).view(-1, HEADS, CHOICES), self.value(h).squeeze(-1)


def build_cases():
    """[(name, callable)] in the order they run."""
    cases = []

    def add(name, fn):
        cases.append((name, fn))

    # a: MLP train step at batch 256
    policy = tanh_mlp([5, HIDDEN, HIDDEN, 20])
    x256, y256 = torch.rand(256, 5) * 2 - 1, torch.rand(256, 20) * 2 - 1
    add(
        "a_policy_mlp_train_b256",
        supervised_step(
            policy.parameters(), lambda: F.mse_loss(policy(x256), y256), lr=3e-4, eps=1e-8
        ),
    )
    fused_policy = tanh_mlp([5, HIDDEN, HIDDEN, 20])
    add(
        "x_policy_mlp_train_b256_fused",
        supervised_step(
            fused_policy.parameters(),
            lambda: F.mse_loss(fused_policy(x256), y256),
            lr=3e-4,
            fused=True,
        ),
    )

    # b: MLP forward without gradients
    for batch in (1, 16, 64, 256):
        xb = torch.rand(batch, 5) * 2 - 1
        add(f"b_policy_mlp_fwd_b{batch}", no_grad(lambda xb=xb: policy(xb)))

    # c / d: a GRU layer over 16 steps x 64 sequences (batch first, like peers.rs)
    for tag, n_in in (("c", 5), ("d", HIDDEN)):
        gru = nn.GRU(n_in, HIDDEN, batch_first=True)
        head = nn.Linear(HIDDEN, 20)
        xs = torch.rand(64, 16, n_in) * 2 - 1
        h0 = torch.zeros(1, 64, HIDDEN)
        target = torch.rand(64 * 16, 20) * 2 - 1

        def seq_loss(gru=gru, head=head, xs=xs, h0=h0, target=target):
            hs, _ = gru(xs, h0)
            return F.mse_loss(head(hs.reshape(-1, HIDDEN)), target)

        params = list(gru.parameters()) + list(head.parameters())
        add(f"{tag}_gru{n_in}_t16_b64_train", supervised_step(params, seq_loss, lr=3e-4))
        add(f"{tag}_gru{n_in}_t16_b64_fwd", no_grad(lambda gru=gru, xs=xs, h0=h0: gru(xs, h0)))

    cell = nn.GRUCell(HIDDEN, HIDDEN)
    for batch in (1, 64):
        xc, hc = torch.rand(batch, HIDDEN), torch.zeros(batch, HIDDEN)
        add(f"x_gru_cell_step_b{batch}", no_grad(lambda xc=xc, hc=hc: cell(xc, hc)))

    # e: the MultiDiscrete PPO loss step
    agent = MultiDiscreteAgent()
    obs = torch.rand(256, 5) * 2 - 1
    actions = torch.randint(0, CHOICES, (256, HEADS))
    adv_raw = torch.rand(256) * 2 - 1
    returns = torch.rand(256) * 2 - 1

    def policy_terms():
        logits, value = agent(obs)
        logp_all = torch.log_softmax(logits, dim=-1)
        logp = logp_all.gather(-1, actions.unsqueeze(-1)).squeeze(-1).sum(-1)
        entropy = -(logp_all.exp() * logp_all).sum((-1, -2))
        return logp, entropy, value

    with torch.no_grad():
        old_logp = policy_terms()[0]

    def ppo_loss():
        logp, entropy, value = policy_terms()
        ratio = (logp - old_logp).exp()
        adv = (adv_raw - adv_raw.mean()) / (adv_raw.std() + 1e-8)  # unbiased, as ours
        surrogate = torch.minimum(ratio * adv, ratio.clamp(0.8, 1.2) * adv).mean()
        value_loss = 0.5 * (value - returns).pow(2).mean()
        return -surrogate + 0.5 * value_loss - 0.01 * entropy.mean()

    ppo_opt = torch.optim.Adam(agent.parameters(), lr=3e-4, eps=1e-5)

    def ppo_step(clip=None):
        ppo_opt.zero_grad(set_to_none=True)
        ppo_loss().backward()
        if clip is not None:
            nn.utils.clip_grad_norm_(agent.parameters(), clip)
        ppo_opt.step()

    add("e_ppo_multidiscrete_b256_step", ppo_step)
    add("e_ppo_multidiscrete_b256_step_clip05", lambda: ppo_step(0.5))

    for batch in (1, 64):
        ob = torch.rand(batch, 5) * 2 - 1

        def act(ob=ob):
            logits, value = agent(ob)
            logp_all = torch.log_softmax(logits, dim=-1)
            choice = torch.multinomial(logp_all.exp().view(-1, CHOICES), 1)
            logp = logp_all.view(-1, CHOICES).gather(-1, choice).sum()
            return choice, logp, value

        add(f"e_ppo_act_b{batch}", no_grad(act))
    return cases


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--threads", type=int, required=True, help="torch intra-op threads")
    ap.add_argument("--target-s", type=float, default=1.5, help="timed seconds per case")
    ap.add_argument("--json", default=None, help="write the results here")
    ap.add_argument("--only", default=None, help="run only cases whose name contains this")
    add_wait_option(ap)
    args = ap.parse_args()
    apply_wait_option(args)

    torch.set_num_threads(args.threads)
    torch.manual_seed(0)
    results = []
    for name, fn in build_cases():
        if args.only and args.only not in name:
            continue
        r = dict(name=name, threads=args.threads, **time_calls(fn, target_s=args.target_s))
        results.append(r)
        print(
            f"{name:<40s} median {r['median_us']:10.2f} µs  p10 {r['p10_us']:10.2f}  "
            f"p90 {r['p90_us']:10.2f}  n {r['reps']:7d}  other load {r['other_load']:.2f}",
            flush=True,
        )

    meta = machine_info()
    meta.update(
        torch=torch.__version__,
        threads=torch.get_num_threads(),
        interop_threads=torch.get_num_interop_threads(),
        cpu_capability=torch.backends.cpu.get_cpu_capability(),
    )
    write_results(meta, results, args.json)


if __name__ == "__main__":
    main()
