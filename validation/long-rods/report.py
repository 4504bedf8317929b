"""The long-rods validation: rods 3 and 10 times longer than the paper's longest.

    python validation/long-rods/report.py --from-runs FAST_DIR [EXACT_DIR]
        # reads the raw run files of the campaigns (rodfall sweep run long-rods ...,
        # rodfall sweep run validation/long-rods/exact-spot.toml ...) and writes
        # runs.json: one compact row per run (outcome, overlaps, speeds, orientation)
    python validation/long-rods/report.py          # writes report.md from runs.json
    python validation/long-rods/report.py --check  # exit 1 if report.md is not what
                                                   # runs.json gives (a test runs it)

``runs.json`` is committed (a few hundred kB); the raw run files are not. Every number in
``report.md`` comes from it, through :mod:`rodfall.analysis` where an observable exists there.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections import defaultdict
from pathlib import Path
from typing import Any

import numpy as np

HERE = Path(__file__).resolve().parent
RUNS = HERE / "runs.json"
REPORT = HERE / "report.md"
FIGURE = HERE.parents[1] / "docs" / "images" / "long_rods.png"
#: The paper's exact grid, whose three longest rods panel (a) draws beside the long ones.
PAPER = HERE.parent / "paper" / "paper-exact2.h5"
#: Quarters of the run in which the orientation is summarised.
QUARTERS = 4
#: |sin theta| above this counts as upright (within 26 degrees of vertical).
UPRIGHT = 0.9


def run_row(path: Path) -> dict[str, Any]:
    """One run file as a compact row: its condition, outcome, the contact's largest
    overlap and impact speed, the cumulative fall speed -(y(t) - y(0)) / t at the quarters
    of T (NaN past the run's end) and the mean |sin theta| (theta from the horizontal)
    and the upright fraction in each quarter that the run reached."""
    from rodfall import Trajectory

    traj = Trajectory.load(path)
    p, stats = traj.params, traj.stats
    row: dict[str, Any] = {
        "method": stats["method"], "l": p.l, "rho_l2": p.rho_l2, "k": p.k, "dt": p.dt,
        "seed": traj.seed,
        "outcome": traj.outcome, "t_end": float(traj.t_end),
        "max_overlap": float(stats["max_overlap"]),
        "max_normal_speed": float(stats["max_normal_speed"]),
        "exit_normal_speed": (float(stats["exit_normal_speed"])
                              if traj.outcome == "left_domain" else None),
        "cpu_seconds": float(stats["cpu_seconds"]),
    }
    row["sin_mean"], row["upright"] = [], []
    return row | {"_t": traj.t, "_fall": traj.y[0] - traj.y,
                  "_sin": np.abs(np.sin(traj.theta))}


def finish_rows(rows: list[dict[str, Any]], T_of: dict[float, float]) -> list[dict[str, Any]]:
    """Fill the quarter-wise speeds and orientations, given each length's planned T."""
    for row in rows:
        T = T_of[row["l"]]
        t, fall, sin = row.pop("_t"), row.pop("_fall"), row.pop("_sin")
        speeds = []
        for q in range(1, QUARTERS + 1):
            tq = T * q / QUARTERS
            i = int(np.searchsorted(t, tq - 1e-9))
            speeds.append(float(fall[i] / t[i]) if i < len(t) and t[i] > 0 else math.nan)
        row["speed_at"] = speeds
        for q in range(QUARTERS):
            inside = (t >= T * q / QUARTERS) & (t < T * (q + 1) / QUARTERS)
            if inside.sum() >= 0.9 * T / QUARTERS / max(t[1] - t[0], 1e-300):
                row["sin_mean"].append(float(sin[inside].mean()))
                row["upright"].append(float((sin[inside] > UPRIGHT).mean()))
            else:
                row["sin_mean"].append(math.nan)
                row["upright"].append(math.nan)
    return rows


def from_runs(dirs: list[Path]) -> dict[str, Any]:
    """runs.json's content from campaign directories."""
    from rodfall.sweep import load_campaign

    rows, T_of, names = [], {}, []
    for d in dirs:
        ex = load_campaign(str(d))
        names.append(ex.name)
        for c in ex.conditions():
            T_of[c.l] = float(ex.spec.setting(c, "T"))
        for f in sorted((d / "runs").rglob("*.h5")):
            rows.append(run_row(f))
    return {"campaigns": names, "T": {str(k): v for k, v in T_of.items()},
            "runs": finish_rows(rows, T_of)}


def _mean_se(values: list[float]) -> tuple[float, float, int]:
    v = np.array([x for x in values if x is not None and math.isfinite(x)])
    if len(v) == 0:
        return math.nan, math.nan, 0
    se = float(v.std(ddof=1) / math.sqrt(len(v))) if len(v) > 1 else math.nan
    return float(v.mean()), se, len(v)


def _fmt(m: float, se: float) -> str:
    if not math.isfinite(m):
        return "-"
    return f"{m:.4g} ± {se:.2g}" if math.isfinite(se) else f"{m:.4g}"


def _label(row: dict[str, Any]) -> str:
    """The method, with the contact's stiffness where it is not the paper's."""
    from rodfall import Params

    k = row.get("k", Params.k)
    return row["method"] if k == Params.k else f"{row['method']}, k = {k:.2g}"


def conditions(data: dict[str, Any]) -> dict[tuple[str, float, float], list[dict[str, Any]]]:
    groups: dict[tuple[str, float, float], list[dict[str, Any]]] = defaultdict(list)
    for r in data["runs"]:
        groups[(_label(r), r["l"], r["rho_l2"])].append(r)
    return dict(sorted(groups.items(), key=lambda kv: (kv[0][0] != "fast", kv[0][1], kv[0][2])))


def findings(data: dict[str, Any]) -> list[str]:
    """The findings in words, with their numbers (fast runs at the paper's k unless said)."""
    from rodfall.analysis import local_slopes

    half, last = QUARTERS // 2 - 1, QUARTERS - 1
    groups = conditions(data)
    out = ["### Findings", ""]
    fast = {(l, rho): rows for (m, l, rho), rows in groups.items() if m == "fast"}
    for l in sorted({l for l, _ in fast}):
        rows = sorted((rho, r) for (ll, rho), r in fast.items() if ll == l)
        left = [(rho, sum(x["outcome"] == "left_domain" for x in r) / len(r)) for rho, r in rows]
        onset = next((rho for rho, f in left if f >= 0.1), math.nan)
        worst = max(left, key=lambda t: t[1])
        pts = [(rho, *_mean_se([x["speed_at"][last] for x in r if x["outcome"] == "ran_to_T"])[:2])
               for rho, r in rows]
        pts = [p for p in pts if math.isfinite(p[1]) and math.isfinite(p[2])]
        if len(pts) < 3:  # too few densities for the findings of a length
            continue
        x, y, e = (np.array(v) for v in zip(*pts, strict=True))
        xm, sl, se = local_slopes(x, y, e)
        i = int(np.nanargmax(sl))
        ran = {rho: [x for x in r if x["outcome"] == "ran_to_T"] for rho, r in rows}
        ratios = [(rho, _mean_se([x["speed_at"][last] for x in ran[rho]])[0]
                   / _mean_se([x["speed_at"][half] for x in ran[rho]])[0])
                  for rho, _ in rows if rho >= 50 and len(ran[rho]) >= 2]
        out.append(
            f"- **l/d = {l:g}, the contact's domain**: runs leave it at every density, rarely "
            f"in dilute fields (the fast falls there reach the d/4 impact speed too) and from "
            f"rho l^2 = {onset:.3g} on in a tenth or more of the runs, up to {worst[1]:.0%} at "
            f"{worst[0]:.3g}. The speed that a head-on impact needs for d/4 at the paper's k, "
            f"{v_guard():.0f} sqrt(g d), is below the dense-branch estimate "
            f"(l/d)/sqrt(rho l^2) = {l / math.sqrt(onset):.0f} there.")
        out.append(
            f"- **l/d = {l:g}, speeds**: the steepest local slope of v(T) is "
            f"{sl[i]:.2f} ± {se[i]:.2f} at rho l^2 = {xm[i]:.3g} (the rising branch's 1); at "
            f"rho l^2 >= 50 the mean cumulative speed of the runs that ran to T rises from T/2 "
            f"to T by a factor "
            + ", ".join(f"{r:.2f} ({rho:.3g})" for rho, r in ratios if math.isfinite(r))
            + ": where it rises by half or more there is no terminal speed within T, and at "
            "the densest the rods turn upright (the orientation table). The survivors there "
            "are the runs whose impacts stayed below the guard: their speeds are a biased "
            "sample.")
    exact = [(rho, rows) for (m, l, rho), rows in groups.items() if m == "exact"]
    zs = []
    for rho, rows in exact:
        seeds = {r["seed"] for r in rows}
        f = [r for r in groups.get(("fast", rows[0]["l"], rho), []) if r["seed"] in seeds]
        me, se_e, _ = _mean_se([r["speed_at"][last] for r in rows if r["outcome"] == "ran_to_T"])
        mf, se_f, _ = _mean_se([r["speed_at"][last] for r in f if r["outcome"] == "ran_to_T"])
        zs.append((rho, (me - mf) / math.hypot(se_e, se_f)))
    if zs:
        out.append("- **Exact against fast** (same seeds): v(T) differs by "
                   + ", ".join(f"{z:+.2f} SE ({rho:.3g})" for rho, z in zs)
                   + f": within {max(abs(z) for _, z in zs):.1f} SE at every spot checked.")
    stiff = sorted((k, rho, rows) for (m, l, rho), rows in groups.items()
                   for k in [rows[0].get("k")] if m.startswith("fast, k"))
    if stiff:
        rho = stiff[0][1]
        paper = groups.get(("fast", stiff[0][2][0]["l"], rho), [])
        cells = []
        for label, rows in [("the paper's k", paper), *((f"k = {k:.2g}", r) for k, _, r in stiff)]:
            m, se, n = _mean_se([r["speed_at"][last] for r in rows if r["outcome"] == "ran_to_T"])
            gone = sum(r["outcome"] == "left_domain" for r in rows)
            cells.append(f"{label}: {gone} of {len(rows)} left, v(T) = {_fmt(m, se)} over {n}")
        two = [_mean_se([r["speed_at"][last] for r in rows if r["outcome"] == "ran_to_T"])
               for _, _, rows in stiff[-2:]]
        z = (two[0][0] - two[1][0]) / math.hypot(two[0][1], two[1][1]) if len(two) == 2 \
            else math.nan
        out.append(f"- **A stiffer contact at rho l^2 = {rho:.3g}** (dt as 1/sqrt(k)): "
                   + "; ".join(cells) + ". The stiffer contacts keep every run in the domain, "
                   f"but v(T) still moves with k ({z:+.1f} SE between the two stiffest): the "
                   "paper's model has no k-independent answer there yet, and a user needs "
                   "stiffer contacts still, checked for convergence, before reading a "
                   "terminal speed.")
    return [*out, ""]


def render(data: dict[str, Any]) -> str:
    """report.md from runs.json's content."""
    from rodfall.analysis import local_slopes

    out = ["<!-- written by validation/long-rods/report.py from runs.json: do not edit -->", ""]
    out += findings(data)
    out += ["### Per condition", "",
            "Speeds are the cumulative fall speed -(y(t) - y(0))/t in sqrt(g d), mean ± SE "
            "over the runs that ran to T (runs that left the contact's domain are counted in "
            "*left*, not in the speeds); `|sin θ|` is the mean over the last quarter of T "
            "(1: upright); *overlap* the largest overlap of any contact over the run, in d "
            "(the domain's guard is 0.25).", "",
            "| method | l/d | ρl² | runs | left | v(T/2) | v(T) | v(T)/v(T/2) "
            "| \\|sin θ\\| last quarter | upright, last quarter | overlap max (median) |",
            "|---|---|---|---|---|---|---|---|---|---|---|"]
    half, last = QUARTERS // 2 - 1, QUARTERS - 1
    curves: dict[tuple[str, float], list[tuple[float, float, float]]] = defaultdict(list)
    for (method, l, rho), rows in conditions(data).items():
        ran = [r for r in rows if r["outcome"] == "ran_to_T"]
        left = sum(r["outcome"] == "left_domain" for r in rows)
        vh, vh_se, _ = _mean_se([r["speed_at"][half] for r in ran])
        vt, vt_se, n = _mean_se([r["speed_at"][last] for r in ran])
        ratio = [r["speed_at"][last] / r["speed_at"][half] for r in ran
                 if r["speed_at"][half] > 0]
        rm, rse, _ = _mean_se(ratio)
        sm, sse, _ = _mean_se([r["sin_mean"][last] for r in ran])
        um, use, _ = _mean_se([r["upright"][last] for r in ran])
        ov = [r["max_overlap"] for r in rows]
        out.append(f"| {method} | {l:g} | {rho:.3g} | {len(rows)} | {left} | {_fmt(vh, vh_se)} "
                   f"| {_fmt(vt, vt_se)} | {_fmt(rm, rse)} | {_fmt(sm, sse)} | {_fmt(um, use)} "
                   f"| {max(ov):.3f} ({float(np.median(ov)):.3f}) |")
        if n >= 2 and math.isfinite(vt):
            curves[(method, l)].append((rho, vt, vt_se))
    out += ["", "### Local slopes of v(T) against ρl²", "",
            "From `rodfall.analysis.local_slopes` between neighbouring densities with at "
            "least two runs that ran to T (the paper's guides: +1 on the rising branch, -1/2 "
            "on the dense one).", "",
            "| method | l/d | ρl² (midpoint) | slope |", "|---|---|---|---|"]
    for (method, l), pts in curves.items():
        if len(pts) < 2:
            continue
        x, y, se = (np.array(v) for v in zip(*pts, strict=True))
        xm, s, s_se = local_slopes(x, y, se)
        for a, b, c in zip(xm, s, s_se, strict=True):
            out.append(f"| {method} | {l:g} | {a:.3g} | {_fmt(float(b), float(c))} |")
    out += ["", "### Orientation over time where the speed keeps rising", "",
            "Mean |sin θ| per quarter of T (runs that reached the quarter), fast runs, at the "
            "conditions whose v(T)/v(T/2) exceeds 1.05.", "",
            "| l/d | ρl² | Q1 | Q2 | Q3 | Q4 |", "|---|---|---|---|---|---|"]
    for (method, l, rho), rows in conditions(data).items():
        ran = [r for r in rows if r["outcome"] == "ran_to_T"]
        rm, _, n = _mean_se([r["speed_at"][last] / r["speed_at"][half] for r in ran
                             if r["speed_at"][half] > 0])
        if method != "fast" or n < 2 or not rm > 1.05:
            continue
        cells = [_fmt(*_mean_se([r["sin_mean"][q] for r in rows])[:2]) for q in range(QUARTERS)]
        out.append(f"| {l:g} | {rho:.3g} | " + " | ".join(cells) + " |")
    guard = v_guard()
    out += ["", "### Where the contact leaves its domain", "",
            "Runs that left the domain, per condition, with the impact speed at exit (a "
            f"head-on impact overlaps by about v sqrt(m/k): d/4 at v = {guard:.0f} sqrt(g d) "
            "at the paper's k).", "",
            "| method | l/d | ρl² | left / runs | t at exit (median) | exit speed (median) "
            "| d/4 impact speed at this k | largest impact speed (median over runs) |",
            "|---|---|---|---|---|---|---|---|"]
    for (method, l, rho), rows in conditions(data).items():
        gone = [r for r in rows if r["outcome"] == "left_domain"]
        if not gone and not method.startswith("fast, k"):
            continue
        k = rows[0].get("k", guard ** 2 * 16.0)
        exits = [f"{float(np.median([r[key] for r in gone])):.4g}" if gone else "-"
                 for key in ("t_end", "exit_normal_speed")]
        out.append(f"| {method} | {l:g} | {rho:.3g} | {len(gone)} / {len(rows)} | "
                   f"{exits[0]} | {exits[1]} | {0.25 * math.sqrt(k):.4g} | "
                   f"{float(np.median([r['max_normal_speed'] for r in rows])):.4g} |")
    out += ["", "### Exact against fast at the spot checks", "",
            "Same seeds (the exact spot checks take the preset's first realizations); z is "
            "the difference of the mean v(T) over the combined SE.", "",
            "| l/d | ρl² | exact: runs, left, v(T) | fast: runs, left, v(T) | z |",
            "|---|---|---|---|---|"]
    groups = conditions(data)
    for (method, l, rho), rows in groups.items():
        if method != "exact" or ("fast", l, rho) not in groups:
            continue
        seeds = {r["seed"] for r in rows}
        fast = [r for r in groups[("fast", l, rho)] if r["seed"] in seeds] or \
            groups[("fast", l, rho)]
        cells, ms = [], []
        for rs in (rows, fast):
            m, se, _ = _mean_se([r["speed_at"][last] for r in rs if r["outcome"] == "ran_to_T"])
            left = sum(r["outcome"] == "left_domain" for r in rs)
            cells.append(f"{len(rs)}, {left}, {_fmt(m, se)}")
            ms.append((m, se))
        z = (ms[0][0] - ms[1][0]) / math.hypot(ms[0][1], ms[1][1]) \
            if all(math.isfinite(v) for pair in ms for v in pair) else math.nan
        out.append(f"| {l:g} | {rho:.3g} | {cells[0]} | {cells[1]} | "
                   f"{'-' if not math.isfinite(z) else f'{z:+.2f}'} |")
    cpu: dict[tuple[str, float], list[float]] = defaultdict(list)
    for r in data["runs"]:
        cpu[(_label(r), r["l"])].append(r["cpu_seconds"])
    out += ["", "### Cost", "", "| method | l/d | runs | CPU s (kernels) |", "|---|---|---|---|"]
    for (method, l), secs in sorted(cpu.items()):
        out.append(f"| {method} | {l:g} | {len(secs)} | {sum(secs):.0f} |")
    return "\n".join(out) + "\n"


def v_guard() -> float:
    """The head-on impact speed whose overlap ``v sqrt(m/k)`` is the domain's guard d/4,
    at the paper's contact (sqrt(g d))."""
    from rodfall import Params

    p = Params(l=10.0, rho_l2=1.0)
    return 0.25 * p.d * math.sqrt(p.k / p.m)


def figure_tables(data: dict[str, Any]) -> tuple[Any, Any, Any]:
    """The tables :func:`rodfall.figures.long_rods.draw` takes: speeds at T (the paper's
    exact grid at l/d = 1000-10000 from its export's summary, the long rods from runs.json),
    the fraction of fast runs that left the domain, the orientation by quarter where the
    speed still rises."""
    import pandas as pd

    from rodfall.sweep import load_campaign

    half, last = QUARTERS // 2 - 1, QUARTERS - 1
    speeds, left, orient = [], [], []
    paper = load_campaign(str(PAPER)).summary()
    for _, r in paper[paper["l"] >= 1000].iterrows():
        speeds.append({"source": "paper", "l": r["l"], "rho_l2": r["rho_l2"],
                       "v": r["plateau_speed"], "v_se": r["plateau_speed_se"]})
    for (method, l, rho), rows in conditions(data).items():
        ran = [r for r in rows if r["outcome"] == "ran_to_T"]
        v, se, n = _mean_se([r["speed_at"][last] for r in ran])
        if n >= 2:
            speeds.append({"source": method, "l": l, "rho_l2": rho, "v": v, "v_se": se})
        if method != "fast":
            continue
        left.append({"l": l, "rho_l2": rho, "n": len(rows),
                     "frac_left": sum(r["outcome"] == "left_domain" for r in rows) / len(rows)})
        rise, _, n = _mean_se([r["speed_at"][last] / r["speed_at"][half] for r in ran
                               if r["speed_at"][half] > 0])
        if n >= 2 and rise > 1.05:
            for q in range(QUARTERS):
                m, e, _ = _mean_se([r["sin_mean"][q] for r in ran])
                orient.append({"l": l, "rho_l2": rho, "quarter": q + 1, "sin_mean": m,
                               "sin_se": e})
    columns = ["l", "rho_l2", "quarter", "sin_mean", "sin_se"]
    return pd.DataFrame(speeds), pd.DataFrame(left), pd.DataFrame(orient, columns=columns)


def figure(data: dict[str, Any]) -> Path:
    """docs/images/long_rods.png from runs.json's content and the paper's exact export."""
    from rodfall.figures import long_rods, style

    fig, _ = long_rods.draw(*figure_tables(data), v_guard=v_guard())
    return style.save_figure(fig, FIGURE)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--from-runs", nargs="+", type=Path, metavar="DIR")
    ap.add_argument("--check", action="store_true")
    args = ap.parse_args(argv)
    if args.from_runs:
        RUNS.write_text(json.dumps(from_runs(args.from_runs), allow_nan=True) + "\n")
    data = json.loads(RUNS.read_text())
    text = render(data)
    if args.check:
        if REPORT.read_text(encoding="utf-8") != text:
            print("report.md is not what runs.json gives: run validation/long-rods/report.py")
            return 1
        return 0
    REPORT.write_text(text, encoding="utf-8")
    print(f"wrote {REPORT.name} and {figure(data)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
