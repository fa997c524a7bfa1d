#!/usr/bin/env python3
"""Builds docs/PERFORMANCE.md's ratio table from one sitting of bench/run_all.sh.

Usage: python3 bench/table.py target/perf > target/perf/table.md
Reads criterion's medians (target/criterion/<group>/<case>/new/estimates.json) and the
JSON of the peer scripts beside this file (median per call): bench/peer_torch.py
(torch_1.json), bench/torch_aerotrack.py (torch_ours_*.json) and bench/bench_step.py
(env_step.json: per env-step, the pure-Python peer of bench/pure_python_env.py).
Ratio = peer time / aerotrack time (> 1: ours is faster).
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
    # criterion writes a function id "a/b" as the folder a_b
    for name in (case, case.replace("/", "_")):
        path = os.path.join(crit, group, name, "new", "estimates.json")
        if os.path.exists(path):
            with open(path) as fh:
                return json.load(fh)["median"]["point_estimate"] / 1e3  # ns -> µs
    raise OSError(f"no criterion estimate for {group}/{case}")


def torch(file, name):
    with open(os.path.join(out, file)) as fh:
        rows = json.load(fh)["results"]

    def norm(s):
        return re.sub(r"\s+", " ", s).strip()

    want = norm(name)
    for r in rows:
        # the whole name, or the name followed by a description in brackets
        have = norm(r["name"])
        if have == want or have.startswith(want + " "):
            return r["median_us"]
    raise KeyError(name)


def fmt(us):
    if us >= 1000:
        return f"{us / 1000:.2f} ms"
    if us >= 10:
        return f"{us:.1f} µs"
    return f"{us:.2f} µs"


T1, TO1, TO2, ENV = "torch_1.json", "torch_ours_1.json", "torch_ours_2.json", "env_step.json"
rows = [
    # (work, pytorch (file, name) or None, ours (group, case), per, target µs or None)
    (
        "act, batch 1: actor + critic + GRU (our network)",
        (TO1, "ours act_b1"),
        ("ppo", "act_frozen_batch1"),
        1,
        10.0,
    ),
    (
        "act, batch 1: actor alone (the deployed controller)",
        (TO1, "ours act_actor_only_b1"),
        ("ppo", "act_frozen_actor_only_batch1"),
        1,
        None,
    ),
    (
        "act, batch 1: peer_torch's MLP agent (torch) vs our network (ours)",
        (T1, "e_ppo_act_b1"),
        ("ppo", "act_frozen_batch1"),
        1,
        10.0,
    ),
    (
        "forward, batch 64: actor + critic + GRU (our network)",
        (TO1, "ours forward_b64"),
        ("ppo", "forward_frozen_batch64"),
        1,
        None,
    ),
    (
        "act, batch 64: peer_torch's MLP agent (forward, sample, log-prob)",
        (T1, "e_ppo_act_b64"),
        ("peers", "e_ppo_act_b64"),
        1,
        60.0,
    ),
    (
        "act, batch 1: peer_torch's MLP agent, the same work in our ops",
        (T1, "e_ppo_act_b1"),
        ("peers", "e_ppo_act_b1"),
        1,
        None,
    ),
    (
        "forward, batch 64: 5-128-128-20 tanh MLP",
        (T1, "b_policy_mlp_fwd_b64"),
        ("peers", "b_policy_mlp_fwd_b64"),
        1,
        60.0,
    ),
    (
        "forward, batch 1: 5-128-128-20 tanh MLP",
        (T1, "b_policy_mlp_fwd_b1"),
        ("peers", "b_policy_mlp_fwd_b1"),
        1,
        None,
    ),
    (
        "forward, batch 16: 5-128-128-20 tanh MLP",
        (T1, "b_policy_mlp_fwd_b16"),
        ("peers", "b_policy_mlp_fwd_b16"),
        1,
        None,
    ),
    (
        "forward, batch 256: 5-128-128-20 tanh MLP",
        (T1, "b_policy_mlp_fwd_b256"),
        ("peers", "b_policy_mlp_fwd_b256"),
        1,
        None,
    ),
    (
        "PPO minibatch update, batch 256, MLP body (loss + backward + Adam)",
        (T1, "e_ppo_multidiscrete_b256_step"),
        ("peers", "e_ppo_multidiscrete_b256_step"),
        1,
        900.0,
    ),
    (
        "… the same with gradient-norm clipping 0.5",
        (T1, "e_ppo_multidiscrete_b256_step_clip05"),
        ("peers", "e_ppo_multidiscrete_b256_step_clip05"),
        1,
        None,
    ),
    (
        "MLP train step, batch 256 (MSE + backward + Adam)",
        (T1, "a_policy_mlp_train_b256"),
        ("peers", "a_policy_mlp_train_b256"),
        1,
        None,
    ),
    (
        "recurrent update: GRU(5→128), 16 steps × 64, head, MSE, backward, Adam",
        (T1, "c_gru5_t16_b64_train"),
        ("peers", "c_gru5_t16_b64_train"),
        1,
        4000.0,
    ),
    (
        "… GRU(128→128), the same",
        (T1, "d_gru128_t16_b64_train"),
        ("peers", "d_gru128_t16_b64_train"),
        1,
        None,
    ),
    (
        "GRU(5→128) forward, 16 steps × 64, no gradient",
        (T1, "c_gru5_t16_b64_fwd"),
        ("peers", "c_gru5_t16_b64_fwd"),
        1,
        None,
    ),
    (
        "GRU(128→128) forward, 16 steps × 64, no gradient",
        (T1, "d_gru128_t16_b64_fwd"),
        ("peers", "d_gru128_t16_b64_fwd"),
        1,
        None,
    ),
    (
        "our PPO update: 16 × 16 sequences, both networks, 1 thread",
        (TO1, "ours update_256"),
        ("ppo", "update_recurrent_256_seq16"),
        1,
        None,
    ),
    (
        "our PPO update, 2 threads (torch: 2 intra-op threads; ours: critic beside actor)",
        (TO2, "ours update_256"),
        ("ppo", "update_recurrent_256_seq16_2threads"),
        1,
        None,
    ),
    (
        "our PPO update, 32 × 8 sequences (the default), 1 thread",
        None,
        ("ppo", "update_recurrent_256"),
        1,
        None,
    ),
    (
        "the same update in plain candle-nn (GRU step by step, AdamW)",
        None,
        ("ppo", "update_recurrent_256_seq16_candle_nn_baseline"),
        1,
        None,
    ),
    ("SRM frozen inference, per sample, batch 1", None, ("srm-frozen", "batch-1"), 1, 1.0),
    ("SRM frozen inference, per sample, batch 256", None, ("srm-frozen", "batch-256"), 256, 1.0),
]

ENV_ROWS = [
    # (work, peer (file, name), ours (group, case), per, target µs or None); the peer is
    # bench/pure_python_env.py (the Rust step in plain Python, held to it by
    # python/tests/test_pure_python_env.py), 256 environments, µs per env-step
    (
        "simulator step: pure Python, the same step, vs Env::step, random scenario",
        (ENV, "pure Python, the same step, 256 environments"),
        ("env", "step/random"),
        1,
        0.2,
    ),
    (
        "… vs VecEnv, 256 environments, 1 thread (per env-step)",
        (ENV, "pure Python, the same step, 256 environments"),
        ("vec_env", "batch256/threads1"),
        256,
        None,
    ),
    (
        "… vs VecEnv, 256 environments, 2 threads (per env-step)",
        (ENV, "pure Python, the same step, 256 environments"),
        ("vec_env", "batch256/threads2"),
        256,
        None,
    ),
]


def table(header, rows):
    print(f"| work | {header} | aerotrack | {header.split(',')[0]} ÷ aerotrack | target | met |")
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


table("PyTorch, 1 thread", rows)
print()
table("Python peer", ENV_ROWS)
