"""Are the paper's numerics converged? Tables from the ``convergence`` campaign, and the
restitution the engine gives at each time step.

    rodfall sweep run convergence --out DIR -j 1
    rodfall sweep export DIR validation/convergence/convergence.h5 --force
    python benchmarks/convergence.py validation/convergence/convergence.h5 \
        --json validation/convergence/convergence.json --figure docs/images/convergence.png

For each condition (l/d, rho l^2) and each value of ``dt`` (box 100 l) and ``box_factor``
(dt = 1e-6): the plateau speed, ``tau_rot`` and the trapped fraction with their standard
errors, and ``z``, the difference from the paper's choice (dt = 1e-6, box 100 l) in units
of the combined standard error. The restitution is measured as in
``tests/engine/test_collisions.py``: a horizontal rod (l = 30, g = 0) moving down at unit
speed onto one obstacle under its center; the rebound speed against the clamped-dashpot
formula (:func:`rodfall.params.clamped_restitution`, 0.7182 for the paper's k, eps).
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import numpy as np

import rodfall
from rodfall.params import clamped_restitution
from rodfall.sweep import load_campaign

REFERENCE = {"dt": 1e-6, "box_factor": 100.0}
DTS = (2e-6, 1e-6, 5e-7, 2.5e-7)


def restitution(dt: float, l: float = 30.0) -> tuple[float, float]:
    """``(measured, formula)`` rebound speed of a head-on drop at unit speed."""
    p = rodfall.Params(l=l, rho_l2=0.01, g=0.0, dt=dt)
    c = 0.5 * p.box
    xy = np.array([[c, c - 0.5 * p.d - 1e-3]])
    state = rodfall.State(c, c, 0.0, 0.0, -1.0, 0.0)
    traj = rodfall.simulate(p, obstacles=xy, state=state, T=0.01, sample_dt=dt * 100)
    return float(traj.final_state[4]), float(clamped_restitution(p.k, p.m, p.eta))


def rows(campaign) -> list[dict]:  # type: ignore[no-untyped-def]
    table = campaign.summary()
    out = []
    for rec in table.to_dict("records"):
        n, k = int(rec["n_runs"]), int(rec["n_trapped"])
        frac = k / n if n else math.nan
        out.append({
            "l": rec["l"], "rho_l2": rec["rho_l2"], "dt": rec["dt"],
            "box_factor": rec["box_factor"], "n_runs": n, "n_trapped": k,
            "trapped_fraction": frac,
            "trapped_fraction_se": math.sqrt(frac * (1 - frac) / n) if n else math.nan,
            "plateau_speed": rec["plateau_speed"], "plateau_speed_se": rec["plateau_speed_se"],
            "t_plateau": rec["t_plateau"], "n_plateau": rec["n_plateau"],
            "tau_rot": rec["tau_rot"], "tau_rot_err": rec["tau_rot_err"],
        })
    for r in out:
        ref = next(x for x in out if (x["l"], x["rho_l2"]) == (r["l"], r["rho_l2"])
                   and x["dt"] == REFERENCE["dt"] and x["box_factor"] == REFERENCE["box_factor"])
        for key, se in (("plateau_speed", "plateau_speed_se"), ("tau_rot", "tau_rot_err")):
            err = math.hypot(r[se] or 0.0, ref[se] or 0.0)
            r[f"z_{key}"] = (r[key] - ref[key]) / err if err > 0 else math.nan
        # two-proportion z with the pooled fraction (0 when both fractions agree)
        pooled = (r["n_trapped"] + ref["n_trapped"]) / (r["n_runs"] + ref["n_runs"])
        err = math.sqrt(pooled * (1 - pooled) * (1 / r["n_runs"] + 1 / ref["n_runs"]))
        diff = r["trapped_fraction"] - ref["trapped_fraction"]
        r["z_trapped_fraction"] = diff / err if err > 0 else 0.0
    return out


def _pm(x: float, se: float, digits: int = 3) -> str:
    if x is None or not np.isfinite(x):
        return "-"
    return f"{x:.{digits}g} ± {se:.2g}" if se is not None and np.isfinite(se) else f"{x:.{digits}g}"


def markdown(table: list[dict]) -> str:
    lines = ["| l/d | rho l^2 | dt | box/l | plateau speed | z | tau_rot | z | trapped | z |",
             "|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for r in table:
        lines.append(
            f"| {r['l']:g} | {r['rho_l2']:g} | {r['dt']:g} | {r['box_factor']:g} | "
            f"{_pm(r['plateau_speed'], r['plateau_speed_se'])} | {r['z_plateau_speed']:+.1f} | "
            f"{_pm(r['tau_rot'], r['tau_rot_err'])} | {r['z_tau_rot']:+.1f} | "
            f"{r['n_trapped']}/{r['n_runs']} | {r['z_trapped_fraction']:+.1f} |")
    return "\n".join(lines)


def consistency(table: list[dict], key: str = "plateau_speed",
                se: str = "plateau_speed_se") -> list[dict]:
    """Per condition and axis: chi^2 of the three values about their weighted mean
    (2 degrees of freedom, p = exp(-chi^2 / 2))."""
    out = []
    for l, rho in sorted({(r["l"], r["rho_l2"]) for r in table}):
        for axis, fixed in (("dt", "box_factor"), ("box_factor", "dt")):
            sel = [r for r in table if (r["l"], r["rho_l2"]) == (l, rho)
                   and r[fixed] == REFERENCE[fixed] and np.isfinite(r[key])]
            if len(sel) < 3:
                continue
            x = np.array([r[key] for r in sel])
            w = 1 / np.array([r[se] for r in sel]) ** 2
            chi2 = float((w * (x - (w * x).sum() / w.sum()) ** 2).sum())
            out.append({"l": l, "rho_l2": rho, "axis": axis, "observable": key,
                        "chi2": chi2, "dof": len(sel) - 1,
                        "p": math.exp(-chi2 / 2) if len(sel) == 3 else math.nan})
    return out


def figure(table: list[dict], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    conds = sorted({(r["l"], r["rho_l2"]) for r in table})
    fig, axes = plt.subplots(2, 2, figsize=(7.0, 5.0), sharex="col", constrained_layout=True)
    for col, (axis, fixed) in enumerate((("dt", "box_factor"), ("box_factor", "dt"))):
        for row, (key, se) in enumerate((("plateau_speed", "plateau_speed_se"),
                                         ("tau_rot", "tau_rot_err"))):
            ax = axes[row, col]
            for (l, rho), marker in zip(conds, "osD", strict=False):
                sel = sorted((r for r in table if (r["l"], r["rho_l2"]) == (l, rho)
                              and r[fixed] == REFERENCE[fixed]), key=lambda r: r[axis])
                x = np.array([r[axis] for r in sel])
                y = np.array([r[key] for r in sel], dtype=float)
                e = np.array([r[se] for r in sel], dtype=float)
                ref = next(r[key] for r in sel if r[axis] == REFERENCE[axis])
                if not np.isfinite(ref) or np.isfinite(y).sum() < 2:
                    continue  # tau_rot not reached within the lag window
                ax.errorbar(x, y / ref, yerr=e / abs(ref), marker=marker, capsize=2,
                            label=f"l/d={l:g}, rho l²={rho:g}")
            ax.set_xscale("log")
            ticks = sorted({r[axis] for r in table})
            ax.set_xticks(ticks, [f"{t:g}" for t in ticks])
            ax.minorticks_off()
            ax.axhline(1.0, color="0.6", lw=0.8)
            ax.axvline(REFERENCE[axis], color="0.8", lw=0.8, ls=":")
            if col == 0:
                ax.set_ylabel({"plateau_speed": "plateau speed",
                               "tau_rot": r"$\tau_{rot}$",
                               "trapped_fraction": "trapped fraction"}[key]
                              + "\n/ paper's choice")
            if row == 1:
                ax.set_xlabel(r"$\Delta t$ (box 100 l)" if axis == "dt"
                              else r"box / l ($\Delta t = 10^{-6}$)")
    axes[0, 0].legend(fontsize=7)
    fig.savefig(path, dpi=130)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("campaign", nargs="?", help="convergence campaign dir or export")
    parser.add_argument("--json", type=Path)
    parser.add_argument("--figure", type=Path)
    args = parser.parse_args()
    result: dict = {"restitution": []}
    print("restitution, head-on drop at unit speed (l = 30, g = 0):")
    print("      dt   measured   formula   measured - formula")
    for dt in DTS:
        e, formula = restitution(dt)
        result["restitution"].append({"dt": dt, "measured": e, "formula": formula})
        print(f"{dt:8.2g}   {e:.5f}    {formula:.5f}    {e - formula:+.2e}")
    if args.campaign:
        camp = load_campaign(args.campaign)
        table = rows(camp)
        result["conditions"] = table
        result["source"] = camp.provenance()
        print()
        print(markdown(table))
        result["consistency"] = (consistency(table)
                                 + consistency(table, "tau_rot", "tau_rot_err"))
        print()
        for c in result["consistency"]:
            print(f"l/d={c['l']:g} rho l^2={c['rho_l2']:g} {c['observable']} over "
                  f"{c['axis']}: chi2 = {c['chi2']:.2f} ({c['dof']} dof), p = {c['p']:.2f}")
        if args.figure:
            figure(table, args.figure)
    if args.json:
        args.json.write_text(json.dumps(result, indent=1, default=float) + "\n")


if __name__ == "__main__":
    main()
