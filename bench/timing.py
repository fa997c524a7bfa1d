"""Timing helpers for aerotrack's Python peer benchmarks.

The development machine is a small VM whose cores other jobs (cargo builds, tests) share,
so every case first waits for the machine to fall quiet, then measures, and checks how
much CPU other processes burned while it measured. A disturbed measurement is repeated;
the least disturbed of the tries is kept.

    from timing import time_calls
    stats = time_calls(fn, target_s=1.0)   # {"median_us": ..., "p10_us": ..., ...}

How a case is timed: a warm-up of at least `warmup_s` seconds (and 20 calls) estimates the
cost of one call; that sets the number of timed calls so that they take about `target_s`
seconds; each call is timed alone with `time.perf_counter_ns`, and the figure reported is
the median of those per-call times (p10, p90 and the mean come with it).

Load is read from /proc/stat (busy jiffies of all cores). Where /proc/stat does not exist
(not Linux) the waiting and the accounting are skipped and every try counts as quiet.
"""

from __future__ import annotations

import os
import time
from typing import Any

import numpy as np

_PROC_STAT = "/proc/stat"
_HAVE_PROC = os.path.exists(_PROC_STAT)
_TICKS = os.sysconf("SC_CLK_TCK") if _HAVE_PROC else 100

# How long one case may wait, over all its tries, for a quiet machine before it measures
# anyway, and how many tries a case gets; the scripts' --max-wait-s sets the first (see
# add_wait_option).
SETTINGS: dict[str, Any] = dict(max_wait_s=600.0, tries=6)


def add_wait_option(parser):
    """Adds --max-wait-s to an argparse parser; call apply_wait_option(args) after parsing."""
    parser.add_argument(
        "--max-wait-s",
        type=float,
        default=SETTINGS["max_wait_s"],
        help="longest wait, per case, for an idle machine (default %(default)s s)",
    )


def apply_wait_option(args):
    SETTINGS["max_wait_s"] = args.max_wait_s


def machine_busy_s():
    """CPU-seconds all cores together have spent on anything but idle and I/O wait since
    boot (0.0 where /proc/stat is missing)."""
    if not _HAVE_PROC:
        return 0.0
    with open(_PROC_STAT) as fh:
        # "cpu  user nice system idle iowait irq softirq steal guest guest_nice"
        fields = fh.readline().split()[1:9]
    user, nice, system, _idle, _iowait, irq, softirq, steal = (int(v) for v in fields)
    return (user + nice + system + irq + softirq + steal) / _TICKS


def current_load(window_s=0.5):
    """Average number of busy cores over the next `window_s` seconds."""
    before = machine_busy_s()
    time.sleep(window_s)
    return (machine_busy_s() - before) / window_s


def wait_until_quiet(max_load=0.15, window_s=0.5, give_up_s=None, verbose=False):
    """Blocks until the machine's load over one window is below `max_load` busy cores, or
    until `give_up_s` seconds (default SETTINGS["max_wait_s"]) have passed. Returns (last
    load, seconds waited)."""
    if give_up_s is None:
        give_up_s = SETTINGS["max_wait_s"]
    start = time.monotonic()
    if not _HAVE_PROC:
        return 0.0, 0.0
    told = False
    while True:
        load = current_load(window_s)
        waited = time.monotonic() - start
        if load < max_load or waited >= give_up_s:
            return load, waited
        if verbose and not told and waited > 5.0:
            print(f"  (waiting for an idle machine: load {load:.2f})", flush=True)
            told = True


def summarise(samples_ns):
    """Median, p10, p90 and mean in microseconds of per-call times in nanoseconds."""
    us = np.asarray(samples_ns, dtype=np.float64) / 1e3
    return dict(
        reps=int(us.size),
        median_us=float(np.median(us)),
        p10_us=float(np.percentile(us, 10)),
        p90_us=float(np.percentile(us, 90)),
        mean_us=float(us.mean()),
    )


def measure_quietly(run, max_other=0.15, tries=None):
    """Calls `run()` (which returns a dict, typically `summarise(...)` of its samples)
    after waiting for a quiet machine, and records how many cores other processes kept
    busy meanwhile (`other_load`). Repeats up to `tries` times until that is below
    `max_other` (`tries` default: SETTINGS["tries"]), or until the waits for a quiet
    machine have taken SETTINGS["max_wait_s"] in all; returns the least disturbed try's
    dict with `other_load`, `own_load` and `tries` added."""
    best = None
    deadline = time.monotonic() + SETTINGS["max_wait_s"]
    for attempt in range(1, (tries or SETTINGS["tries"]) + 1):
        left = deadline - time.monotonic()
        if best is not None and left <= 0.0:
            break  # waited long enough for this case: keep the least disturbed try
        wait_until_quiet(max_other, give_up_s=max(left, 0.0), verbose=True)
        busy0, own0, wall0 = machine_busy_s(), time.process_time(), time.perf_counter()
        result = run()
        wall = time.perf_counter() - wall0
        own = time.process_time() - own0
        busy = machine_busy_s() - busy0
        other = max(busy - own, 0.0) / wall if _HAVE_PROC else 0.0
        result = dict(result, other_load=other, own_load=own / wall, tries=attempt)
        if best is None or other < best["other_load"]:
            best = result
        if other < max_other:
            break
    return best


def time_calls(fn, target_s=1.5, warmup_s=0.5, min_reps=50, max_reps=200_000, max_other=0.15):
    """Times `fn()` per call (see the module's docstring) on a quiet machine and returns
    the statistics of `summarise` plus the load figures of `measure_quietly`."""

    def run():
        clock = time.perf_counter_ns
        t0 = time.perf_counter()
        calls = 0
        while calls < 20 or time.perf_counter() - t0 < warmup_s:
            fn()
            calls += 1
        per_call = (time.perf_counter() - t0) / calls
        reps = int(min(max(target_s / per_call, min_reps), max_reps))
        samples = np.empty(reps, dtype=np.int64)
        for i in range(reps):
            a = clock()
            fn()
            samples[i] = clock() - a
        return summarise(samples)

    return measure_quietly(run, max_other=max_other)


def machine_info():
    """A few facts about the machine, for the JSON files."""
    import platform

    info: dict[str, Any] = dict(
        python=platform.python_version(),
        machine=platform.machine(),
        system=platform.system(),
        cpus=os.cpu_count(),
    )
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    info["cpu"] = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    try:
        with open("/proc/loadavg") as fh:
            info["loadavg_at_start"] = fh.read().split()[:3]
    except OSError:
        pass
    info["numpy"] = np.__version__
    return info


def write_results(meta, results, path):
    """Prints the machine facts as one JSON line and, given a path, writes them with the
    results (the file bench/table.py reads)."""
    import json

    print(json.dumps(meta))
    if path:
        with open(path, "w") as fh:
            json.dump(dict(meta=meta, results=results), fh, indent=1)
