"""A Ray Tune sweep of the Rust trainer: seeds x recipes, each trial trained and evaluated.

    pip install "aerotrack[ray]"
    python python/examples/ray_sweep.py                    # a local Ray
    python python/examples/ray_sweep.py --address auto     # a running cluster

The same as ``python -m aerotrack.sweep --seeds 0 1 2 --recipes ours paper ...``.
"""

import sys

from aerotrack import sweep

defaults = [
    "--seeds",
    "0",
    "1",
    "2",
    "--recipes",
    "ours",
    "paper",
    "--episodes",
    "300",
    "--recognizer",
    "teacher",
    "--eval-episodes",
    "5",
    "--out",
    "target/aerotrack/ray-sweep",
]
sys.exit(sweep.main(defaults + sys.argv[1:]))
