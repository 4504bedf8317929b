"""Fit a method's friction cost factor of ``rodfall sweep show`` to measured parts.

Run: ``.venv/bin/python benchmarks/fit_friction_cost.py EXPORT.h5 ... [--method
exact|fast] [--write OUT.json]``, each export a part of the ``friction`` grid run with
that method (``friction`` or ``friction-fast``), or a costs JSON written by
``benchmarks/calibrate_estimate.py --json``. With friction a method integrates a
different number of steps than the frictionless fit says (rods stick, slide and trap
differently, and trapped runs end early) and each costs more (the tangential spring),
both by ``mu`` and ``l``. The model (:mod:`rodfall.sweep.estimate`,
:data:`~rodfall.sweep.estimate.FRICTION_COEFFS`): the frictionless kernel estimate
times ``10**(c0 + c1 m + c2 m y)``, ``m = log10(mu)`` clipped to the fitted range ``[-1,
0]``, ``y = log10(l/d)``, fitted by least squares in ``log10(measured / frictionless
estimate)`` of each ``(l, mu)`` part's kernel total (a part's total is what one plans
with; single conditions scatter by a factor ~1.8 about any smooth model). Prints the
coefficients and, per ``(l, mu)``, the estimate over measured before and after.
"""

from __future__ import annotations

import argparse
import collections
import importlib
import json
import math
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from calibrate_estimate import read_runs

from rodfall.sweep import load_campaign
from rodfall.sweep.spec import load_spec

est = importlib.import_module("rodfall.sweep.estimate")  # the package exports a function


def frictionless_kernel(method: str, l: float, rho_l2: float, T: float, dt: float) -> float:
    """The method's kernel estimate without friction, seconds of one run."""
    if method == "fast":
        return T * est.fast_kernel_rate(rho_l2, l)
    return est.exact_kernel_seconds(rho_l2, l, T, dt, mu=0.0)


def source_method(path: Path) -> str | None:
    """The method a source's runs used: an export's or a campaign directory's spec, a
    costs JSON's ``"method"`` key (None when it has none)."""
    if path.suffix == ".json":
        return json.loads(path.read_text()).get("method")
    spec = load_campaign(path).spec
    methods = {spec.setting(c, "method") for c in spec.conditions()}
    if len(methods) != 1:
        raise SystemExit(f"{path}: runs of several methods ({sorted(methods)})")
    return methods.pop()


def condition_rows(paths: list[Path], run_time: dict[float, float]) -> list[dict]:
    """Per frictional condition: ``l, rho_l2, mu``, realizations ``n``, mean kernel CPU
    seconds, ``T`` and ``dt``."""
    rows = []
    for path in paths:
        if path.suffix == ".json":
            rows += [{k: r[k] for k in ("l", "rho_l2", "mu", "n", "kernel_seconds", "T", "dt")}
                     for r in json.loads(path.read_text())["conditions"] if r["mu"] > 0]
            continue
        for (l, rho_l2, mu), runs in sorted(read_runs(path).items()):
            if mu > 0:
                rows.append({"l": l, "rho_l2": rho_l2, "mu": mu, "n": len(runs),
                             "kernel_seconds": float(np.mean([s["kernel_seconds"]
                                                              for s in runs])),
                             "T": run_time[l], "dt": 1e-6})
    return rows


def totals(rows: list[dict], method: str) -> dict[tuple[float, float], list[float]]:
    """``{(l, mu): [measured kernel s, frictionless estimate s]}`` summed over runs."""
    out: dict[tuple[float, float], list[float]] = collections.defaultdict(lambda: [0.0, 0.0])
    for r in rows:
        t = out[(r["l"], r["mu"])]
        t[0] += r["n"] * r["kernel_seconds"]
        t[1] += r["n"] * frictionless_kernel(method, r["l"], r["rho_l2"], r["T"], r["dt"])
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("sources", type=Path, nargs="+")
    ap.add_argument("--method", choices=("exact", "fast"), default="exact")
    ap.add_argument("--write", type=Path,
                    help="write the fit, the per-part totals and the conditions as JSON")
    args = ap.parse_args()
    for source in args.sources:
        method = source_method(source)
        if method is not None and method != args.method:
            raise SystemExit(f"{source}: runs of method {method!r}, fitted as "
                             f"{args.method!r} (pass --method {method})")
    spec = load_spec("friction")
    rows = condition_rows(args.sources, {c.l: spec.params(c).run_time
                                         for c in spec.conditions()})
    parts = totals(rows, args.method)
    keys = sorted(parts)
    y = np.log10([k[0] for k in keys])
    m = np.clip(np.log10([k[1] for k in keys]), -1.0, 0.0)
    z = np.log10([parts[k][0] / parts[k][1] for k in keys])
    a = np.c_[np.ones_like(m), m, m * y]
    coef, *_ = np.linalg.lstsq(a, z, rcond=None)
    resid = z - a @ coef
    print(f"{len(keys)} (l, mu) parts from {len(args.sources)} source(s); "
          f"{sum(v[0] for v in parts.values()) / 3600:.2f} CPU-h of kernels measured")
    print("coefficients: (" + ", ".join(f"{c:.4f}" for c in coef) + ")")
    print(f"log10 scatter of the parts about the fit: {resid.std():.3f} "
          f"(max {np.abs(resid).max():.2f})")
    print(f"{'l':>6s} {'mu':>4s} {'measured h':>10s} {'est/meas before':>15s} "
          f"{'after':>6s}")
    for k, zi, ri in zip(keys, z, resid, strict=True):
        print(f"{k[0]:6g} {k[1]:4g} {parts[k][0] / 3600:10.3f} {10 ** -zi:15.2f} "
              f"{10 ** -ri:6.2f}")
    meas = sum(v[0] for v in parts.values())
    after = sum(v[1] * 10 ** (a[i] @ coef) for i, v in enumerate(parts[k] for k in keys))
    print(f"all: estimate / measured {sum(v[1] for v in parts.values()) / meas:.2f} before, "
          f"{after / meas:.2f} after")
    if args.write:
        args.write.write_text(json.dumps({
            "method": args.method,
            "model": "10**(c0 + c1 m + c2 m y), m = log10(mu) clipped to [-1, 0], y = log10(l)",
            "coefficients": [float(c) for c in coef], "scatter": float(resid.std()),
            "parts": [{"l": k[0], "mu": k[1], "measured_kernel_seconds": parts[k][0],
                       "frictionless_estimate_seconds": parts[k][1]} for k in keys],
            "conditions": rows},
            indent=1) + "\n")
    assert all(math.isfinite(c) for c in coef)


if __name__ == "__main__":
    main()
