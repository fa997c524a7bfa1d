"""Writes agent-stats-vectors.json, the reference values of tests/it/agents.rs.

Run by hand, never by the tests (they read the JSON it wrote, which is committed):

    python3 -m venv target/refvenv
    target/refvenv/bin/pip install numpy scipy statsmodels rliable
    target/refvenv/bin/python crates/aerotrack-stats/tests/data/gen_agent_stats.py

What each section holds:

- "aggregates": score matrices (agents x scenarios) with rliable's aggregate_iqm,
  aggregate_mean and aggregate_median of each.
- "improvement": pairs of matrices with rliable's probability_of_improvement.
- "holm": p-value families with statsmodels' multipletests(method="holm") adjusted values
  and decisions.
- "nct": points of scipy.stats.nct.sf and .cdf.
- "power": R's power.t.test definition of the two-sample two-sided power (strict = FALSE:
  the upper tail only; strict = TRUE: both tails), evaluated with scipy's t and noncentral t
  distributions and solved for n with brentq to 1e-13; for strict = TRUE also statsmodels'
  TTestIndPower.solve_power, an independent implementation of the same quantity. R itself is
  not used (not installed where this ran).

The inputs are drawn from numpy's PCG64 with fixed seeds, except the "ro" case: the per-seed
total Ro of the two recipes as docs/results/REPRODUCTION.md printed them (issue 27).
"""

import json
import pathlib

import numpy as np
import rliable
import scipy
import statsmodels
from rliable import metrics
from scipy import optimize, stats
from statsmodels.stats.multitest import multipletests
from statsmodels.stats.power import TTestIndPower

OUT = pathlib.Path(__file__).with_name("agent-stats-vectors.json")


def matrices():
    rng = np.random.default_rng(27)
    cases = {
        "m5x7_continuous": rng.normal(0.12, 0.02, size=(5, 7)),
        "m3x1_no_trim": np.array([[1.0], [2.0], [10.0]]),
        "m4x3_ties": rng.integers(0, 4, size=(4, 3)).astype(float),
        "m20x7_skewed": rng.lognormal(-2.0, 0.8, size=(20, 7)),
        "m6x2_even_scenarios": rng.uniform(0, 100, size=(6, 2)),
        "m1x5_one_agent": rng.normal(size=(1, 5)),
    }
    return {k: v.tolist() for k, v in cases.items()}


def aggregates():
    out = []
    for name, m in matrices().items():
        a = np.array(m)
        out.append(
            {
                "id": name,
                "scores": m,
                "iqm": float(metrics.aggregate_iqm(a)),
                "mean": float(metrics.aggregate_mean(a)),
                "median": float(metrics.aggregate_median(a)),
            }
        )
    return out


def improvement():
    rng = np.random.default_rng(2027)
    pairs = {
        "continuous_5v5x7": (rng.normal(0, 1, (5, 7)), rng.normal(0.5, 1, (5, 7))),
        "ties_6v4x3": (
            rng.integers(0, 3, (6, 3)).astype(float),
            rng.integers(0, 3, (4, 3)).astype(float),
        ),
        "identical_3x2": (np.array([[1.0, 2.0], [3.0, 4.0], [5.0, 6.0]]),) * 2,
        "dominant_2v3x1": (np.array([[10.0], [11.0]]), np.array([[1.0], [2.0], [3.0]])),
        "unequal_25v20x7": (rng.normal(0, 1, (25, 7)), rng.normal(0.2, 1.5, (20, 7))),
    }
    return [
        {
            "id": k,
            "x": x.tolist(),
            "y": y.tolist(),
            "probability": float(metrics.probability_of_improvement(x, y)),
        }
        for k, (x, y) in pairs.items()
    ]


def holm():
    rng = np.random.default_rng(5)
    families = {
        "four": [0.01, 0.04, 0.03, 0.005],
        "ties": [0.02, 0.02, 0.001, 0.5, 0.02],
        "capped": [0.3, 0.6, 0.9, 0.45],
        "bounds": [0.0, 1.0, 0.0125, 0.05],
        "boundary_reject": [0.0125, 0.05 / 3, 0.025, 0.05],
        "one": [0.2],
        "random_30": rng.uniform(0, 0.2, 30).tolist(),
    }
    out = []
    for k, p in families.items():
        reject, adjusted, _, _ = multipletests(p, alpha=0.05, method="holm")
        out.append(
            {
                "id": k,
                "pvalues": p,
                "alpha": 0.05,
                "adjusted": adjusted.tolist(),
                "reject": reject.tolist(),
            }
        )
    return out


def nct():
    points = [
        (2.0, 10.0, 1.5),
        (2.0423, 38.0, 2.8),
        (1.96, 1000.0, 3.0),
        (0.5, 3.0, -1.0),
        (-1.0, 5.0, 2.0),
        (-2.1, 40.0, 2.9),
        (0.0, 7.0, 0.7),
        (4.0, 2.5, 6.0),
        (1.0, 20.0, 0.0),
    ]
    return [
        {
            "t": t,
            "df": df,
            "nc": nc,
            "sf": float(stats.nct.sf(t, df, nc)),
            "cdf": float(stats.nct.cdf(t, df, nc)),
        }
        for t, df, nc in points
    ]


def power_t(n, delta, sd, alpha, strict):
    """power.t.test's two-sample, two-sided power (R's stats package definition)."""
    nu = 2.0 * (n - 1.0)
    qu = stats.t.isf(alpha / 2.0, nu)
    ncp = np.sqrt(n / 2.0) * delta / sd
    p = stats.nct.sf(qu, nu, ncp)
    if strict:
        p += stats.nct.cdf(-qu, nu, ncp)
    return float(p)


def solve_n(delta, sd, alpha, power, strict):
    f = lambda n: power_t(n, delta, sd, alpha, strict) - power
    hi = 4.0  # scipy's nct gives NaN far out (huge df and ncp): bracket the root first
    while f(hi) < 0:
        hi *= 2.0
    return float(optimize.brentq(f, 2.0, hi, xtol=1e-13, rtol=4 * np.finfo(float).eps))


def power():
    ours = [54.03, 7.68, 11.31, 30.02, 20.74]
    paper = [31.61, 92.62, 70.00, 0.55, 15.41]
    na, nb = len(ours), len(paper)
    pooled = float(
        np.sqrt(((na - 1) * np.var(ours, ddof=1) + (nb - 1) * np.var(paper, ddof=1)) / (na + nb - 2))
    )
    designs = [
        ("unit_effect", 1.0, 1.0, 0.05, 0.8),
        ("unit_effect_power90", 1.0, 1.0, 0.05, 0.9),
        ("half_effect", 0.5, 1.0, 0.05, 0.8),
        ("large_effect_alpha01", 3.0, 2.0, 0.01, 0.8),
        ("small_effect", 0.1, 1.0, 0.05, 0.8),
        ("ro_25_points", 25.0, pooled, 0.05, 0.8),
        ("ro_17_points", 17.0, pooled, 0.05, 0.8),
        ("ro_50_points", 50.0, pooled, 0.05, 0.8),
    ]
    solved = []
    for name, delta, sd, alpha, pw in designs:
        row = {"id": name, "delta": delta, "sd": sd, "alpha": alpha, "power": pw}
        for strict in (False, True):
            key = "strict" if strict else "upper"
            n = solve_n(delta, sd, alpha, pw, strict)
            row[f"n_{key}"] = n
            row[f"power_at_ceil_{key}"] = power_t(np.ceil(n), delta, sd, alpha, strict)
        row["n_strict_statsmodels"] = float(
            TTestIndPower().solve_power(delta / sd, alpha=alpha, power=pw, alternative="two-sided")
        )
        solved.append(row)
    powers = [
        {"n": n, "delta": d, "sd": s, "alpha": a, "strict": st, "power": power_t(n, d, s, a, st)}
        for n, d, s, a, st in [
            (20.0, 1.0, 1.0, 0.05, False),
            (5.0, 25.0, pooled, 0.05, False),
            (2.0, 1.0, 1.0, 0.05, True),
            (7.5, 0.8, 1.2, 0.1, True),
        ]
    ]
    return {"ro": {"ours": ours, "paper": paper, "pooled_sd": pooled}, "solve": solved, "power_at": powers}


def main():
    data = {
        "meta": {
            "about": "Reference values for tests/it/agents.rs, written by gen_agent_stats.py.",
            "numpy": np.__version__,
            "scipy": scipy.__version__,
            "statsmodels": statsmodels.__version__,
            "rliable": getattr(rliable, "__version__", "1.2.0"),
        },
        "aggregates": aggregates(),
        "improvement": improvement(),
        "holm": holm(),
        "nct": nct(),
        "power": power(),
    }
    OUT.write_text(json.dumps(data, indent=1) + "\n")


if __name__ == "__main__":
    main()
