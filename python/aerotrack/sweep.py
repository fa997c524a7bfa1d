"""Sweeps of the Rust trainer on Ray Tune: ``python -m aerotrack.sweep``.

Every trial is one (seed, world, recipe): it trains the agent (``aerotrack.train``), puts its
best checkpoint through the stability protocol (``aerotrack.evaluate``) and reports the
summary to Tune. The driver gathers the trials into the same stability table as the Rust
tools (``aerotrack.stability_table``), one column block per trial, and a CSV of the trials'
metrics, in ``--out``.

Local by default (``ray.init()`` on this machine, ``--cpus`` workers); ``--address`` joins
a running cluster (``ray.init(address=...)``, e.g. ``auto`` or ``ray://host:10001``), whose
nodes must have the same ``aerotrack`` wheel installed.

Example: ``python -m aerotrack.sweep --seeds 0 1 --recipes ours paper --episodes 300``.
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import sys
from typing import Any, Optional

import aerotrack

METRICS = ("cle_px_median", "lost_share", "accumulated_reward", "success_rate")


def trial(config: dict[str, Any]) -> dict[str, Any]:
    """One trial: train, evaluate, and return the metrics (also reported to Tune)."""
    out = os.path.join(
        config["root"], f"{config['recipe']}-{config['world_name']}-seed{config['seed']}"
    )
    fields: dict[str, Any] = dict(config.get("train") or {})
    fields.update(seed=config["seed"])
    dir_ = aerotrack.train(
        aerotrack.TrainConfig(**fields),
        out=out,
        recipe=config["recipe"],
        world=config["world"],
        recognizer=config.get("recognizer"),
        validation_episodes=config.get("validation_episodes"),
        progress=False,
    )
    summary = aerotrack.training.last_training
    best = (summary["best"] if summary is not None else None) or dir_
    ev = aerotrack.evaluate(
        aerotrack.PPO.load(best, world=config["world"]),
        "stability",
        name=f"{config['recipe']}-s{config['seed']}",
        out=os.path.join(out, "eval"),
        world=config["world"],
        episodes=config["eval_episodes"],
        steps=config["eval_steps"],
        threads=1,
    )
    rows = ev.summaries[0]
    medians = [r["cle_px"]["median"] for r in rows if r.get("cle_px")]
    metrics = {
        "cle_px_median": sum(medians) / len(medians) if medians else float("nan"),
        "lost_share": sum(r["lost_share"] for r in rows) / len(rows),
        "accumulated_reward": sum(r["accumulated_reward"] for r in rows) / len(rows),
        "success_rate": sum(r["success_rate"] for r in rows) / len(rows),
        "summaries": json.dumps(rows),
        "dir": best,
    }
    return metrics


def _tune_trial(config: dict[str, Any]) -> None:
    metrics = trial(config)
    try:
        from ray import tune

        tune.report(metrics)
    except (ImportError, AttributeError):  # older Ray
        from ray import train as ray_train

        ray_train.report(metrics)


def run(args: argparse.Namespace) -> list[dict[str, Any]]:
    """Runs the sweep of ``args`` on Ray Tune; returns one dict per trial (config and
    metrics) and writes ``SWEEP.md`` and ``sweep.csv`` into ``args.out``."""
    # Ray is followed as Any by mypy (python/pyproject.toml): not installed in every run
    import ray
    from ray import tune

    root = os.path.abspath(args.out)
    os.makedirs(root, exist_ok=True)
    worlds = args.worlds or ["paper"]
    world_of = {w: (None if w == "paper" else os.path.abspath(w)) for w in worlds}
    train_cfg: dict[str, Any] = {"episodes": args.episodes}
    for key in ("envs", "hidden", "max_steps", "checkpoint_every", "minibatch", "seq_len"):
        v = getattr(args, key)
        if v is not None:
            train_cfg[key] = v
    space = {
        "seed": tune.grid_search(args.seeds),
        "recipe": tune.grid_search(args.recipes),
        "world_name": tune.grid_search([os.path.splitext(os.path.basename(w))[0] for w in worlds]),
        "root": root,
        "train": train_cfg,
        "recognizer": args.recognizer,
        "validation_episodes": args.validation_episodes,
        "eval_episodes": args.eval_episodes,
        "eval_steps": args.eval_steps,
        "worlds": {os.path.splitext(os.path.basename(w))[0]: world_of[w] for w in worlds},
    }

    def trainable(config: dict[str, Any]) -> None:
        config = dict(config)
        config["world"] = config["worlds"][config["world_name"]]
        _tune_trial(config)

    if args.address:
        ray.init(address=args.address, ignore_reinit_error=True)
    else:
        ray.init(num_cpus=args.cpus, include_dashboard=False, ignore_reinit_error=True)
    try:
        tuner = tune.Tuner(
            tune.with_resources(trainable, {"cpu": 1}),
            param_space=space,
            tune_config=tune.TuneConfig(metric="accumulated_reward", mode="max"),
            run_config=tune.RunConfig(
                name="aerotrack-sweep",
                storage_path=os.path.join(root, "ray"),
                verbose=0,
            ),
        )
        grid = tuner.fit()
    finally:
        if not args.address:
            ray.shutdown()
    trials: list[dict[str, Any]] = []
    for result in grid:
        if result.error:
            raise RuntimeError(f"a trial failed: {result.error}")
        m = result.metrics
        c = result.config
        trials.append(
            {
                "seed": c["seed"],
                "recipe": c["recipe"],
                "world": c["world_name"],
                **{k: m[k] for k in METRICS},
                "dir": m["dir"],
                "summaries": json.loads(m["summaries"]),
            }
        )
    trials.sort(key=lambda t: (t["world"], t["recipe"], t["seed"]))
    write(trials, root)
    return trials


def write(trials: list[dict[str, Any]], root: str) -> None:
    """``SWEEP.md`` (the trials' metrics and their stability table) and ``sweep.csv``."""
    with open(os.path.join(root, "sweep.csv"), "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["world", "recipe", "seed", *METRICS, "dir"])
        for t in trials:
            w.writerow([t["world"], t["recipe"], t["seed"], *(t[k] for k in METRICS), t["dir"]])
    lines = [
        "# Sweep",
        "",
        "| world | recipe | seed | " + " | ".join(METRICS) + " |",
        "|---|---|---|" + "---|" * len(METRICS),
    ]
    for t in trials:
        vals = " | ".join(f"{t[k]:.4g}" for k in METRICS)
        lines.append(f"| {t['world']} | {t['recipe']} | {t['seed']} | {vals} |")
    lines += [
        "",
        "## Stability of every trial",
        "",
        aerotrack.stability_table([t["summaries"] for t in trials]),
    ]
    with open(os.path.join(root, "SWEEP.md"), "w") as f:
        f.write("\n".join(lines) + "\n")


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="python -m aerotrack.sweep", description=(__doc__ or "").split("\n")[0]
    )
    p.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    p.add_argument(
        "--recipes", nargs="+", default=["ours"], help="training recipes (aerotrack.recipes())"
    )
    p.add_argument(
        "--worlds", nargs="+", default=None, help="world files; 'paper' is the paper's world"
    )
    p.add_argument("--episodes", type=int, default=8000, help="training episodes per trial")
    p.add_argument("--envs", type=int, default=None)
    p.add_argument("--hidden", type=int, default=None)
    p.add_argument("--max-steps", dest="max_steps", type=int, default=None)
    p.add_argument("--checkpoint-every", dest="checkpoint_every", type=int, default=None)
    p.add_argument("--minibatch", type=int, default=None)
    p.add_argument("--seq-len", dest="seq_len", type=int, default=None)
    p.add_argument("--recognizer", default=None, help="teacher or srm:DIR (default: the recipe's)")
    p.add_argument("--validation-episodes", dest="validation_episodes", type=int, default=None)
    p.add_argument("--eval-episodes", dest="eval_episodes", type=int, default=30)
    p.add_argument("--eval-steps", dest="eval_steps", type=int, default=400)
    p.add_argument("--out", default=os.path.join("target", "aerotrack", "sweep-py"))
    p.add_argument("--address", default=None, help="a Ray cluster's address (default: a local Ray)")
    p.add_argument("--cpus", type=int, default=os.cpu_count() or 1, help="CPUs of the local Ray")
    return p


def main(argv: Optional[list[str]] = None) -> int:
    args = parser().parse_args(argv)
    for name in args.recipes:
        if name not in aerotrack.recipes():
            known = ", ".join(aerotrack.recipes())
            print(
                f"--recipes: unknown recipe '{name}'; expected one of {known}",
                file=sys.stderr,
            )
            return 2
    try:
        trials = run(args)
    except ValueError as e:
        print(f"sweep: {e}", file=sys.stderr)
        return 2
    except Exception as e:
        print(f"sweep: {e}", file=sys.stderr)
        return 1
    print(f"{len(trials)} trials; {os.path.join(os.path.abspath(args.out), 'SWEEP.md')}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
