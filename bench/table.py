#!/usr/bin/env python3
"""Builds docs/PERFORMANCE.md's ratio table from one sitting of bench/run_all.sh.

Usage: python3 bench/table.py target/perf > target/perf/table.md
Reads criterion's medians (target/criterion/<group>/<case>/new/estimates.json) and the
PyTorch scripts' JSON (median per call). Ratio = PyTorch time / aerotrack time (> 1: ours
is faster).
"""
import json
import os
import re
import sys

out = sys.argv[1]
crit = os.path.join(os.path.dirname(os.path.abspath(out)), "criterion")
if not os.path.isdir(crit):
    crit = os.path.join("target", "criterion")


def ours(group, case):
    path = os.path.join(crit, group, case, "new", "estimates.json")
    with open(path) as fh:
        return json.load(fh)["median"]["point_estimate"] / 1e3  # ns -> µs


def torch(file, name):
    with open(os.path.join(out, file)) as fh:
        rows = json.load(fh)["results"]
    norm = lambda s: re.sub(r"\s+", " ", s).strip()
    for r in rows:
        if norm(r["name"]).startswith(norm(name)):
            return r["median_us"]
    raise KeyError(name)


def fmt(us):
    if us >= 1000:
        return f"{us / 1000:.2f} ms"
    if us >= 10:
        return f"{us:.1f} µs"
    return f"{us:.2f} µs"


T1, TO1, TO2 = "torch_1.json", "torch_ours_1.json", "torch_ours_2.json"
rows = [
    # (work, pytorch (file, name) or None, ours (group, case), per, target µs or None)
    ("act, batch 1: actor + critic + GRU (our network)", (TO1, "ours act_b1"),
     ("ppo", "act_frozen_batch1"), 1, 10.0),
    ("act, batch 1: actor alone (the deployed controller)", (TO1, "ours act_actor_only_b1"),
     ("ppo", "act_frozen_actor_only_batch1"), 1, None),
    ("act, batch 1: bench_torch's MLP agent (torch) vs our network (ours)",
     (T1, "e+ PPO act (fwd+sample+logp) no_grad B=1"), ("ppo", "act_frozen_batch1"), 1, 10.0),
    ("forward, batch 64: actor + critic + GRU (our network)", (TO1, "ours forward_b64"),
     ("ppo", "forward_frozen_batch64"), 1, None),
    ("act, batch 64: bench_torch's MLP agent (forward, sample, log-prob)",
     (T1, "e+ PPO act (fwd+sample+logp) no_grad B=64"), ("peers", "e_ppo_act_b64"), 1, 60.0),
    ("act, batch 1: bench_torch's MLP agent, the same work in our ops",
     (T1, "e+ PPO act (fwd+sample+logp) no_grad B=1"), ("peers", "e_ppo_act_b1"), 1, None),
    ("forward, batch 64: 5-128-128-20 tanh MLP", (T1, "b policy MLP fwd no_grad B=64"),
     ("peers", "b_policy_mlp_fwd_b64"), 1, 60.0),
    ("forward, batch 1: 5-128-128-20 tanh MLP", (T1, "b policy MLP fwd no_grad B=1"),
     ("peers", "b_policy_mlp_fwd_b1"), 1, None),
    ("forward, batch 256: 5-128-128-20 tanh MLP", (T1, "b policy MLP fwd no_grad B=256"),
     ("peers", "b_policy_mlp_fwd_b256"), 1, None),
    ("PPO minibatch update, batch 256, MLP body (loss + backward + Adam)",
     (T1, "e PPO MultiDiscrete 4x5 B=256 loss fwd+bwd+Adam"),
     ("peers", "e_ppo_multidiscrete_b256_step"), 1, 900.0),
    ("… the same with gradient-norm clipping 0.5", (T1, "e+ PPO ... + clip_grad_norm_(0.5)"),
     ("peers", "e_ppo_multidiscrete_b256_step_clip05"), 1, None),
    ("MLP train step, batch 256 (MSE + backward + Adam)",
     (T1, "a policy MLP 5-128-128-20 train (fwd+MSE+bwd+Adam) B=256"),
     ("peers", "a_policy_mlp_train_b256"), 1, None),
    ("recurrent update: GRU(5→128), 16 steps × 64, head, MSE, backward, Adam",
     (T1, "c GRU(5,128) T=16 B=64 fwd+Linear(128,20)+MSE+bwd+Adam"),
     ("peers", "c_gru5_t16_b64_train"), 1, 4000.0),
    ("… GRU(128→128), the same", (T1, "d GRU(128,128) T=16 B=64 fwd+Linear(128,20)+MSE+bwd+Adam"),
     ("peers", "d_gru128_t16_b64_train"), 1, None),
    ("GRU(5→128) forward, 16 steps × 64, no gradient", (T1, "c GRU(5,128) T=16 B=64 fwd no_grad"),
     ("peers", "c_gru5_t16_b64_fwd"), 1, None),
    ("our PPO update: 16 × 16 sequences, both networks, 1 thread", (TO1, "ours update_256"),
     ("ppo", "update_recurrent_256_seq16"), 1, None),
    ("our PPO update, 2 threads (torch: 2 intra-op threads; ours: critic beside actor)",
     (TO2, "ours update_256"), ("ppo", "update_recurrent_256_seq16_2threads"), 1, None),
    ("our PPO update, 32 × 8 sequences (the default), 1 thread", None,
     ("ppo", "update_recurrent_256"), 1, None),
    ("the same update in plain candle-nn (GRU step by step, AdamW)", None,
     ("ppo", "update_recurrent_256_seq16_candle_nn_baseline"), 1, None),
    ("SRM frozen inference, per sample, batch 1", None, ("srm-frozen", "batch-1"), 1, 1.0),
    ("SRM frozen inference, per sample, batch 256", None, ("srm-frozen", "batch-256"), 256, 1.0),
]

print("| work | PyTorch, 1 thread | aerotrack | PyTorch ÷ aerotrack | target | met |")
print("|---|---:|---:|---:|---:|:-:|")
for work, peer, mine, per, target in rows:
    try:
        o = ours(*mine) / per
    except (OSError, KeyError):
        print(f"| {work} | | (no figure) | | | |")
        continue
    if peer is not None:
        try:
            t = torch(*peer)
            ratio = f"{t / o:.2f}×"
            ts = fmt(t)
        except (OSError, KeyError):
            ts, ratio = "(no figure)", ""
    else:
        ts, ratio = "—", ""
    tg = f"≤ {fmt(target)}" if target else ""
    met = ("yes" if o <= target else "no") if target else ""
    print(f"| {work} | {ts} | {fmt(o)} | {ratio} | {tg} | {met} |")
