"""The many-seed study's Ray path (``aerotrack.study``) on a one-node cluster started by
``ray start``: a tiny study (2 seeds of each recipe, 8 training episodes, the quick sizes)
whose agents are trained as tasks on that cluster and then reused, every one, by the Rust
command's page step. Skipped without Ray, or without the built ``xtask`` binary
(``cargo build -p xtask``, or ``AEROTRACK_XTASK``)."""

from __future__ import annotations

import os
import socket
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
XTASK = os.environ.get("AEROTRACK_XTASK", str(ROOT / "target" / "debug" / "xtask"))


def test_a_tiny_study_trains_on_the_cluster_and_the_rust_side_reuses_it(tmp_path: Path) -> None:
    ray = pytest.importorskip("ray")
    if not os.access(XTASK, os.X_OK):
        pytest.skip(f"no xtask binary at {XTASK}")
    from aerotrack.study import study

    ray_cli = os.path.join(os.path.dirname(sys.executable), "ray")
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    address = f"127.0.0.1:{port}"
    start = [
        ray_cli,
        "start",
        "--head",
        f"--port={port}",
        "--num-cpus=2",
        "--include-dashboard=false",
        "--disable-usage-stats",
    ]
    subprocess.run(start, check=True, capture_output=True, timeout=180)
    try:
        res = study(
            2,
            address=address,
            quick=True,
            episodes=8,
            checkpoints=str(tmp_path / "ck"),
            out=str(tmp_path / "out"),
            xtask=XTASK,
            extra=["--ro-ours", "7.7,20.7,31.6", "--ro-paper", "0.55,39.0,92.6"],
        )
        got = sorted((a["recipe"], a["seed"]) for a in res["agents"])
        # two seeds of each recipe, two fresh seeds of the recovering agent's (its confirmation)
        assert got == sorted(
            [
                ("ours", 0),
                ("ours", 1),
                ("paper", 0),
                ("paper", 1),
                ("recovery", 0),
                ("recovery", 1),
                ("recovery", 2),
                ("recovery", 3),
            ]
        )
        assert all(a["how"] == "trained" for a in res["agents"])
        # every task ran on the cluster the study joined: its one node
        alive = [n["NodeID"] for n in ray.nodes() if n["Alive"]]
        assert res["nodes"] == alive and len(alive) == 1
        # the page step trained nothing: every agent's checkpoint matched the tasks'
        out = res["stdout"]
        assert out.count(": reused ") == 8 and ": trained " not in out, out
        for a in res["agents"]:
            assert Path(a["dir"]).parent == tmp_path / "ck"
            assert f"{a['recipe']} seed {a['seed']}: reused" in out
        page = Path(res["page"])
        assert page == tmp_path / "out" / "STUDY.md"
        assert "## Power calculation" in page.read_text()
        rows = (tmp_path / "out" / "study" / "study.csv").read_text().splitlines()
        assert rows[0].startswith("# provenance:") and len(rows) == 8
    finally:
        ray.shutdown()
        subprocess.run([ray_cli, "stop", "--force"], capture_output=True, timeout=180)
