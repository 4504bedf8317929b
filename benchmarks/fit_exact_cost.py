"""Fit the exact method's cost model of ``rodfall sweep show`` to measured campaigns.

Run: ``.venv/bin/python benchmarks/fit_exact_cost.py PAPER_COSTS.json --trapping
EXPORT.h5 [--other-T COSTS.json ...] [--write OUT.json]``, each ``COSTS.json`` written
by ``benchmarks/calibrate_estimate.py --json`` (the first for exact campaigns of the
paper grid at the paper's ``T``; ``--other-T`` for frictionless exact campaigns at other
``T``), ``EXPORT.h5`` an exact paper campaign's export (its runs' end times).

The model (:mod:`rodfall.sweep.estimate`): a run integrates ``f (E + t0) / dt`` steps (at
most ``F_MAX E / dt``), ``E = E[min(T, t_trap)]`` the time it lasts on average, with

* ``f = 10**P(x, y)`` the integrated steps per step run, ``x = log10(rho l^2)``, ``y =
  log10(l/d)``, ``P`` cubic in ``x`` with ``y`` terms (:data:`EXACT_FRACTION_TERMS`):
  least squares in ``log10 f`` over the paper-``T`` conditions that integrate more
  than ``--min-fraction`` of their steps, each weighted by the square root of its
  realizations, ``f`` = mean integrated steps ``dt`` over (mean end time ``+ t0``);
* ``t_trap`` exponential at the frictionless trapping rate ``lambda = 10**(c0 + c1 x +
  c2 y)``: each condition's maximum-likelihood rate in the export (trapped runs over the
  summed run time), fitted in ``log10 lambda`` weighted by the square root of its
  trapped runs; ``E[min(T, t_trap)] = (1 - exp(-lambda T)) / lambda``;
* ``t0 = a (l/d)^b`` the first contacts (a rod starting at rest meets obstacles before
  it aligns and speeds up) as time at the long-run rate: the ``(a, b)`` of a grid that
  best fits the per-length totals of integrated steps of the ``--other-T`` campaigns and
  the paper ones (least squares in the log of estimated over measured, one point per
  length and campaign; steps, because the machine's speed per step varies between days
  by up to 1.5x and they do not).

A run costs ``STEP_SECONDS`` per integrated step, the median CPU seconds per integrated
step of the paper-``T`` conditions with CPU times that integrate at least 1% of their
steps. The constants of :mod:`rodfall.sweep.estimate` (and
``src/rodfall/sweep/data/exact_cost_fit.json``) come from::

    .venv/bin/python benchmarks/fit_exact_cost.py src/rodfall/sweep/data/paper_exact_costs.json \
        --trapping validation/paper/paper-exact.h5 \
        --other-T src/rodfall/sweep/data/cost_T200_exact_costs.json \
        src/rodfall/sweep/data/cost_T1000_exact_costs.json \
        src/rodfall/sweep/data/demo_exact_costs.json \
        --write src/rodfall/sweep/data/exact_cost_fit.json

Prints the coefficients, the scatter and, per campaign and length, estimated over
measured integrated steps.
"""

from __future__ import annotations

import argparse
import itertools
import json
import math
from pathlib import Path

import h5py
import numpy as np

from rodfall.sweep.estimate import EXACT_FRACTION_TERMS, F_MAX, exact_terms, mean_run_time


def trap_rates(export: Path) -> list[tuple[float, float, int, float]]:
    """``(l, rho_l2, trapped, rate)`` of each frictionless condition of an export where a
    run trapped: the rate is trapped runs over the summed run time."""
    with h5py.File(export, "r") as h:
        runs, rec = h["runs"], h["records"]
        row = rec["run"][()]
        t_end = rec["t_end"][()]
        trapped_run = rec["trapped"][()].astype(bool)
        l = runs["l"][()][row]
        rho = runs["rho_l2"][()][row]
        mu = runs["mu"][()][row]
    out = []
    for key in sorted(set(zip(l[mu == 0], np.round(rho[mu == 0], 6), strict=True))):
        sel = (l == key[0]) & (np.round(rho, 6) == key[1]) & (mu == 0)
        trapped = int(np.sum(trapped_run[sel]))
        if trapped:
            out.append((float(key[0]), float(key[1]), trapped, trapped / t_end[sel].sum()))
    return out


def fit_rate(rates: list[tuple[float, float, int, float]]) -> tuple[np.ndarray, float]:
    """Coefficients ``(c0, c1, c2)`` of ``log10 lambda`` and the scatter about them."""
    x = np.log10([r[1] for r in rates])
    y = np.log10([r[0] for r in rates])
    w = np.sqrt([r[2] for r in rates])
    target = np.log10([r[3] for r in rates])
    a = np.c_[np.ones_like(x), x, y]
    coef, *_ = np.linalg.lstsq(a * w[:, None], target * w, rcond=None)
    return coef, float(np.std(target - a @ coef))


class Model:
    """One candidate model: trapping rate, transient ``(a, b)``, and ``P`` fitted to the
    paper-``T`` rows given them."""

    def __init__(self, rows: list[dict], rate: np.ndarray, a: float, b: float) -> None:
        self.rate, self.a, self.b = rate, a, b
        x = np.log10([r["rho_l2"] for r in rows])
        y = np.log10([r["l"] for r in rows])
        run = np.array([r["t_end"] + self.t0(r["l"]) for r in rows])
        f = np.array([r["steps_integrated"] * r["dt"] for r in rows]) / run
        w = np.sqrt([r["n"] for r in rows])
        design = np.array([exact_terms(xi, yi) for xi, yi in zip(x, y, strict=True)])
        self.coef, *_ = np.linalg.lstsq(design * w[:, None], np.log10(f) * w, rcond=None)
        self.scatter = float(np.std(np.log10(f) - design @ self.coef))

    def t0(self, l: float) -> float:
        return self.a * l ** self.b

    def steps(self, row: dict) -> float:
        """Integrated steps of one run of a condition (a costs row: l, rho_l2, T, dt)."""
        x, y = math.log10(row["rho_l2"]), math.log10(row["l"])
        lam = 10.0 ** (self.rate[0] + self.rate[1] * x + self.rate[2] * y)
        f = 10.0 ** float(np.dot(self.coef, exact_terms(x, y)))
        lasts = mean_run_time(lam, row["T"])
        return min(f * (lasts + self.t0(row["l"])), F_MAX * lasts) / row["dt"]

    def totals(self, rows: list[dict]) -> dict[float, tuple[float, float]]:
        """``{l: (estimated, measured)}`` integrated steps over a campaign's runs (steps,
        not seconds: the machine's speed varies between days, its steps do not)."""
        out: dict[float, list[float]] = {}
        for r in rows:
            t = out.setdefault(r["l"], [0.0, 0.0])
            t[0] += r["n"] * self.steps(r)
            t[1] += r["n"] * r["steps_integrated"]
        return {l: (e, m) for l, (e, m) in out.items()}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("costs", type=Path, nargs="+", help="paper-T exact costs JSON")
    ap.add_argument("--trapping", type=Path, required=True,
                    help="an exact paper campaign's export (runs' end times)")
    ap.add_argument("--other-T", type=Path, nargs="*", default=[],
                    help="costs JSON of frictionless exact campaigns at other T")
    ap.add_argument("--write", type=Path, help="write the fit (coefficients, rows) as JSON")
    ap.add_argument("--min-fraction", type=float, default=1e-5,
                    help="leave out conditions integrating fewer steps per step of T: they "
                         "cost milliseconds, and one realization's fraction there scatters "
                         "by decades")
    args = ap.parse_args()
    rows = []
    for path in args.costs:
        rows += [dict(r, source=path.name) for r in json.loads(path.read_text())["conditions"]
                 if r["steps_integrated"] > args.min_fraction * r["T"] / r["dt"]]
    per_step = [r["kernel_seconds"] / r["steps_integrated"] for r in rows
                if r["steps_integrated"] / (r["T"] / r["dt"]) > 0.01 and r.get("cpu")]
    step_seconds = float(np.median(per_step)) if per_step else math.nan
    rates = trap_rates(args.trapping)
    rate, rate_scatter = fit_rate(rates)
    campaigns = {"paper-T": [r for path in args.costs
                             for r in json.loads(path.read_text())["conditions"]]}
    for path in args.other_T:
        campaigns[path.name] = [r for r in json.loads(path.read_text())["conditions"]
                                if r["mu"] == 0]

    def misfit(model: Model) -> float:
        return sum(math.log(e / m) ** 2 for c in campaigns.values()
                   for e, m in model.totals(c).values())

    grid = itertools.product([0.0, *np.geomspace(1.0, 1000.0, 31)], np.linspace(0, 0.6, 13))
    best = min((Model(rows, rate, a, b) for a, b in grid), key=misfit)
    print(f"{len(rows)} paper-T conditions from {len(args.costs)} file(s); terms "
          f"{EXACT_FRACTION_TERMS}")
    print("coefficients: (" + ", ".join(f"{c:.4f}" for c in best.coef) + ")")
    print(f"log10 scatter of f about the fit: {best.scatter:.3f}")
    print(f"trapping rate: {len(rates)} conditions with trapped runs; log10 lambda = "
          f"{rate[0]:.4f} + {rate[1]:.4f} x + {rate[2]:.4f} y (scatter {rate_scatter:.2f})")
    print(f"transient t0 = {best.a:.3g} (l/d)^{best.b:.2f}: {best.t0(10):.0f} at l/d = 10, "
          f"{best.t0(10000):.0f} at 10000; misfit {misfit(best):.2f}")
    print(f"STEP_SECONDS (median CPU s per integrated step, {len(per_step)} conditions with "
          f"CPU times): {step_seconds:.3g}")
    report = {}
    for name, c in campaigns.items():
        tot = best.totals(c)
        print(f"{name}: estimated / measured integrated steps per length")
        print("  " + "  ".join(f"{l:g}: {e / m:.2f}" for l, (e, m) in sorted(tot.items())))
        e, m = (sum(v[i] for v in tot.values()) for i in (0, 1))
        seconds = sum(r["n"] * r["kernel_seconds"] for r in c)
        print(f"  all: {e / m:.2f} of {m:.3g} steps measured; {1e9 * seconds / m:.1f} ns "
              f"per step (CPU where recorded)")
        report[name] = {"by_l": {str(l): list(v) for l, v in sorted(tot.items())},
                        "total": [e, m], "ns_per_step": 1e9 * seconds / m}
    if args.write:
        args.write.write_text(json.dumps({
            "description": "the exact cost model fitted by benchmarks/fit_exact_cost.py; "
                           "campaigns: per length [estimated, measured] integrated steps",
            "terms": list(EXACT_FRACTION_TERMS), "coefficients": list(best.coef),
            "scatter": best.scatter, "step_seconds": step_seconds,
            "trap_rate_coefficients": list(rate), "trap_rate_scatter": rate_scatter,
            "trap_rates": [list(r) for r in rates],
            "transient": {"a": best.a, "b": best.b}, "campaigns": report}, indent=1) + "\n")


if __name__ == "__main__":
    main()
