"""Fit the exact method's cost model of ``rodfall sweep show`` to measured campaigns.

Run: ``.venv/bin/python benchmarks/fit_exact_cost.py COSTS.json ... [--write OUT.json]``,
each ``COSTS.json`` written by ``benchmarks/calibrate_estimate.py --json`` for an exact
campaign of the paper grid. The model (:mod:`rodfall.sweep.estimate`): integrated steps
per step of ``T``, ``f = min(F_MAX, 10**P(x, y))`` with ``x = log10(rho l^2)``, ``y =
log10(l/d)`` and ``P`` cubic in ``x`` with ``y`` terms (:data:`EXACT_FRACTION_TERMS`),
least squares in ``log10 f`` over the conditions that integrate more than
``--min-fraction`` of their steps, each weighted by the square root of its realizations;
a run costs ``(T / dt) f STEP_SECONDS`` of kernel, ``STEP_SECONDS`` the median CPU seconds
per integrated step of the conditions with CPU times that integrate at least 1% of their
steps. Fitted to ``benchmarks/results/paper_exact_costs.json``.
Prints the coefficients, the scatter and, per length, measured against fitted kernel.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import numpy as np

from rodfall.sweep.estimate import EXACT_FRACTION_TERMS, exact_terms


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("costs", type=Path, nargs="+")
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
    x = np.log10([r["rho_l2"] for r in rows])
    y = np.log10([r["l"] for r in rows])
    f = np.array([r["steps_integrated"] / (r["T"] / r["dt"]) for r in rows])
    w = np.sqrt([r["n"] for r in rows])
    a = np.array([exact_terms(xi, yi) for xi, yi in zip(x, y, strict=True)])
    coef, *_ = np.linalg.lstsq(a * w[:, None], np.log10(f) * w, rcond=None)
    resid = np.log10(f) - a @ coef
    per_step = [r["kernel_seconds"] / r["steps_integrated"] for r in rows
                if r["steps_integrated"] / (r["T"] / r["dt"]) > 0.01 and r.get("cpu")]
    step_seconds = float(np.median(per_step)) if per_step else math.nan
    print(f"{len(rows)} conditions from {len(args.costs)} file(s); terms {EXACT_FRACTION_TERMS}")
    print("coefficients: (" + ", ".join(f"{c:.4f}" for c in coef) + ")")
    print(f"log10 scatter of f about the fit: {resid.std():.3f} (max {np.abs(resid).max():.2f})")
    print(f"STEP_SECONDS (median CPU s per integrated step, {len(per_step)} conditions with "
          f"CPU times): {step_seconds:.3g}")
    fit = 10 ** (a @ coef)
    for l in sorted({r["l"] for r in rows}):
        sel = [i for i, r in enumerate(rows) if r["l"] == l]
        m = sum(rows[i]["steps_integrated"] for i in sel)
        e = sum(fit[i] * rows[i]["T"] / rows[i]["dt"] for i in sel)
        print(f"  l = {l:6g}: {len(sel):3d} conditions, integrated steps fitted / measured "
              f"{e / m:.2f}")
    if args.write:
        args.write.write_text(json.dumps({"terms": list(EXACT_FRACTION_TERMS),
                                          "coefficients": list(coef),
                                          "step_seconds": step_seconds,
                                          "scatter": float(resid.std())}, indent=1) + "\n")


if __name__ == "__main__":
    main()
