"""The many-seed study on a Ray cluster: ``python -m aerotrack.study``.

The agents of ``cargo xtask study`` (N training seeds of ``ours``, ``paper`` and
the recovering agent's ``recovery``, and that recipe's confirmation seeds after them) are
trained as Ray tasks, one per (recipe, seed), on the cluster at ``--address`` (by default a
local Ray); then the page step, ``cargo xtask study`` with the same sizes and checkpoints,
runs on the driver, reuses every agent the tasks trained, evaluates them and writes
``STUDY.md``.

Each task runs the Rust command itself with ``--only RECIPE:SEED`` rather than the
extension's ``aerotrack.train``: an agent's checkpoint directory is named by its run's
identity (the study plan's training config, world, validation episodes, SRM and code), which
only the Rust plan computes; running its own stage is what makes the checkpoint a task
writes exactly the one the page step looks for, with nothing of the plan copied here. A
first task ensures the SRM, so that the agent tasks do not train it side by side.

The checkpoint directory must be one every node reaches (a shared filesystem on a cluster
of several machines), and every node needs the built ``xtask`` binary (``--xtask``; by
default ``cargo xtask``, run from the workspace).

Example: ``python -m aerotrack.study --address auto --seeds 20``.
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
from typing import Any, Optional

RECIPES = ("ours", "paper", "recovery")
# the recovering agent's recipe, confirmed on up to this many training seeds after the study's
CANDIDATE = "recovery"
CONFIRM_SEEDS = 10


def _command(xtask: Optional[str]) -> list[str]:
    if xtask:
        return [xtask]
    cargo = shutil.which("cargo")
    if cargo is None:
        raise ValueError("--xtask: no xtask binary given and cargo is not on PATH")
    return [cargo, "xtask"]


def _sizes(
    seeds: int, quick: bool, episodes: Optional[int], checkpoints: Optional[str], fresh: bool
) -> list[str]:
    """The options every step shares, so that the identities agree."""
    args = ["study", "--seeds", str(seeds)]
    if checkpoints is not None:
        args += ["--checkpoints", os.path.abspath(checkpoints)]
    if quick:
        args.append("--quick")
    if episodes is not None:
        args += ["--episodes", str(episodes)]
    if fresh:
        args.append("--fresh")
    return args


def _run(cmd: list[str]) -> str:
    done = subprocess.run(cmd, capture_output=True, text=True)
    if done.returncode != 0:
        raise RuntimeError(
            f"{' '.join(cmd)} exited {done.returncode}: {done.stderr.strip()[-2000:]}"
        )
    return done.stdout


def _agent_lines(stdout: str) -> list[dict[str, Any]]:
    """The ``study agent RECIPE SEED PROVENANCE DIR`` lines of an ``--only`` run."""
    rows = []
    for line in stdout.splitlines():
        parts = line.split(" ", 5)
        if len(parts) == 6 and parts[:2] == ["study", "agent"]:
            rows.append(
                {"recipe": parts[2], "seed": int(parts[3]), "how": parts[4], "dir": parts[5]}
            )
    return rows


def _task(cmd: list[str]) -> dict[str, Any]:
    """One Ray task: the Rust command, and the node it ran on."""
    import ray

    out = _run(cmd)
    return {"agents": _agent_lines(out), "node": ray.get_runtime_context().get_node_id()}


def study(
    seeds: int = 20,
    *,
    address: Optional[str] = None,
    quick: bool = False,
    episodes: Optional[int] = None,
    checkpoints: Optional[str] = None,
    out: Optional[str] = None,
    fresh: bool = False,
    xtask: Optional[str] = None,
    cpus: Optional[int] = None,
    extra: Optional[list[str]] = None,
) -> dict[str, Any]:
    """Trains the study's agents as Ray tasks, then writes the page.

    Returns ``{"agents": [...], "nodes": [...], "page": PATH, "stdout": ...}``: one dict per
    agent (recipe, seed, how the task got it: trained/resumed/reused, its checkpoint dir,
    the Ray node id of its task), the page's path (``None`` without ``out``: then the Rust
    command's default folder) and the page step's output. ``checkpoints`` defaults to the
    Rust command's (``target/aerotrack`` of its workspace). ``extra`` is passed to the page
    step only (e.g. ``["--ro-ours", "…", "--ro-paper", "…"]``).
    """
    if seeds < 2:
        raise ValueError(f"seeds: expected at least 2, got {seeds}")
    import ray

    base = _command(xtask) + _sizes(seeds, quick, episodes, checkpoints, fresh)
    if address:
        ray.init(address=address, ignore_reinit_error=True)
    else:
        ray.init(num_cpus=cpus, include_dashboard=False, ignore_reinit_error=True)
    try:
        remote = ray.remote(num_cpus=1)(_task)
        ray.get(remote.remote([*base, "--only", "srm"]))
        pairs = [(r, k) for r in RECIPES for k in range(seeds)]
        pairs += [(CANDIDATE, seeds + k) for k in range(min(CONFIRM_SEEDS, seeds))]
        jobs = [remote.remote([*base, "--only", f"{r}:{k}"]) for r, k in pairs]
        results = ray.get(jobs)
    finally:
        if not address:
            ray.shutdown()
    agents = [dict(a, node=res["node"]) for res in results for a in res["agents"]]
    page_cmd = [c for c in base if c != "--fresh"]
    if out is not None:
        page_cmd += ["--out", os.path.abspath(out)]
    stdout = _run([*page_cmd, *(extra or [])])
    return {
        "agents": agents,
        "nodes": sorted({a["node"] for a in agents}),
        "page": os.path.join(os.path.abspath(out), "STUDY.md") if out is not None else None,
        "stdout": stdout,
    }


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="python -m aerotrack.study", description=(__doc__ or "").split("\n")[0]
    )
    p.add_argument("--seeds", type=int, default=20, help="agents per recipe")
    p.add_argument("--quick", action="store_true", help="the reproduction's small sizes")
    p.add_argument("--episodes", type=int, default=None, help="training episodes per agent")
    p.add_argument("--checkpoints", default=None, help="default the Rust command's")
    p.add_argument("--out", default=None, help="the page's folder")
    p.add_argument("--fresh", action="store_true", help="train again over matching checkpoints")
    p.add_argument("--xtask", default=None, help="the xtask binary (default: cargo xtask)")
    p.add_argument("--address", default=None, help="a Ray cluster's address (default: local)")
    p.add_argument("--cpus", type=int, default=None, help="CPUs of the local Ray")
    return p


def main(argv: Optional[list[str]] = None) -> int:
    args = parser().parse_args(argv)
    try:
        res = study(
            args.seeds,
            address=args.address,
            quick=args.quick,
            episodes=args.episodes,
            checkpoints=args.checkpoints,
            out=args.out,
            fresh=args.fresh,
            xtask=args.xtask,
            cpus=args.cpus,
        )
    except ValueError as e:
        print(f"study: {e}", file=sys.stderr)
        return 2
    except Exception as e:
        print(f"study: {e}", file=sys.stderr)
        return 1
    where = res["page"] or "the Rust command's results folder"
    print(f"{len(res['agents'])} agents on {len(res['nodes'])} node(s); {where}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
