"""Tables of measured results, generated from the committed exports and comparisons.

The Markdown pages (README.md, docs/*.md, validation/README.md) hold each generated table
between two markers::

    <!-- generated: NAME -->
    ...
    <!-- end generated -->

``python docs/_ext/generated.py`` rewrites every such block from the data in
``validation/``; ``--check`` only reports the blocks that differ (exit status 1). The
blocks are committed, so the pages read the same on GitHub, where nothing is included
when the page is shown, and ``tests/docs/test_docs_text.py`` and the docs build (this
module is also a Sphinx extension) fail when a block no longer matches its data: no
measured number in them is typed by hand.
"""

from __future__ import annotations

import argparse
import json
import math
import re
import sys
from collections.abc import Callable
from functools import cache
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[2]
V = ROOT / "validation"
PAGES = ("README.md", "docs/*.md", "validation/**/*.md")
BLOCK = re.compile(r"(<!-- generated: (?P<name>[\w-]+) -->\n)(?P<body>.*?)(<!-- end generated -->)",
                   re.S)

PAPER_EXACT = V / "paper" / "paper-exact2.h5"
PAPER_FAST = V / "paper" / "paper-fast.h5"
FRICTION_FAST = V / "friction" / "friction-fast.h5"
FRICTION_EXACT = sorted((V / "friction").glob("friction-exact*.h5"))


@cache
def _summary(path: Path) -> Any:
    from rodfall.sweep import load_campaign

    return load_campaign(str(path)).summary()


@cache
def _friction_exact_summary() -> Any:
    """The exact friction grid's parts are disjoint in their conditions: their summaries
    together are the grid's."""
    import pandas as pd

    return pd.concat([_summary(p) for p in FRICTION_EXACT], ignore_index=True)


@cache
def _claims() -> dict[str, Any]:
    from rodfall.analysis.claims import friction_claims, paper_claims

    return {"exact": paper_claims(_summary(PAPER_EXACT)) + friction_claims(
                _friction_exact_summary()),
            "fast": paper_claims(_summary(PAPER_FAST)) + friction_claims(
                _summary(FRICTION_FAST))}


def _cell(text: str) -> str:
    """A table cell of Markdown: no column breaks, no `<v>` taken for an HTML tag."""
    return text.replace("|", "/").replace("<", "&lt;").replace(">", "&gt;")


def _verdict(claim: Any) -> str:
    z = claim.z
    return claim.verdict + (f" ({z:+.1f} SE)" if math.isfinite(z) else "")


def claims_verdicts() -> str:
    """The paper's claims, one row each: the verdict on the exact and on the fast grids;
    a straight fit's local-slope check (key ``..._local``) joins its row."""
    claims = _claims()
    local = {a.key[: -len("_local")]: (a, b) for a, b in zip(claims["exact"], claims["fast"],
                                                             strict=True)
             if a.key.endswith("_local")}
    lines = ["| Fig. | the paper's claim | exact | fast |", "|---|---|---|---|"]
    for a, b in zip(claims["exact"], claims["fast"], strict=True):
        assert a.key == b.key
        if a.key.endswith("_local") and a.key[: -len("_local")] in {c.key for c in
                                                                     claims["exact"]}:
            continue
        va, vb = _verdict(a), _verdict(b)
        if a.key in local:
            la, lb = local[a.key]
            va, vb = f"{va}; local slopes: {la.verdict}", f"{vb}; local slopes: {lb.verdict}"
        lines.append(f"| {a.figure} | {_cell(a.claim)} | {va} | {vb} |")
    return "\n".join(lines) + "\n"


def claims_full() -> str:
    """Each claim with its fit range and the value measured ± SE on both grids."""
    claims = _claims()
    lines = ["| Fig. | the paper's claim | paper | fit range (why) | exact: measured | "
             "verdict | fast: measured | verdict |", "|---|---|---|---|---|---|---|---|"]
    for a, b in zip(claims["exact"], claims["fast"], strict=True):
        cells = [a.figure, a.claim, a.paper, a.fit_range, a.measured, _verdict(a),
                 b.measured, _verdict(b)]
        lines.append("| " + " | ".join(_cell(c) for c in cells) + " |")
    return "\n".join(lines) + "\n"


OBSERVABLES = {"plateau_speed": "plateau speed", "tau_rot": "tau_rot",
               "trapped_fraction": "trapped fraction", "trap_distance": "mean trap distance",
               "plateau_common": "plateau speed at a common time"}


def _comparison(path: Path) -> str:
    d = json.loads(path.read_text())
    a, b = d["names"]
    lines = ["| observable | conditions | mean z | spread of z | abs z > 2 | abs z > 3 | "
             "largest (l/d, rho l^2: z) |", "|---|---|---|---|---|---|---|"]
    for key, label in OBSERVABLES.items():
        s = d["distribution"].get(key)
        if not s or not s.get("n"):
            continue
        worst = "; ".join(f"({w['l']:g}, {w['rho_l2']:.3g}"
                          + (f", mu {w['mu']:g}" if w.get("mu") else "") + f": {w['z']:+.1f})"
                          for w in s["worst"][:3])
        lines.append(f"| {label} | {s['n']} | {s['mean']:+.2f} | {s['std']:.2f} | "
                     f"{s['n_above_2']} | {s['n_above_3']} | {worst} |")
    p = d["distribution"]["trapped_paired"]["all"]
    lines += ["", f"`z` = ({b} - {a}) / combined standard error, per condition. Trapping "
              f"paired by seed (both run each seed in the same obstacle field): "
              f"{p['trapped_a_only']} seeds trap in {a} only and {p['trapped_b_only']} in "
              f"{b} only (McNemar p = {p['p']:.2f}; {p['trapped_both']} in both). "
              f"Source: `{path.relative_to(ROOT)}`."]
    return "\n".join(lines) + "\n"


def _by_length(path: Path) -> str:
    """A comparison's ``z`` per observable for each ``l/d`` and over all (mean ± spread, in
    brackets the conditions and the largest ``|z|``), and its trapping paired by seed."""
    d = json.loads(path.read_text())
    a, b = d["names"]
    dist = d["distribution"]
    keys = [k for k in OBSERVABLES if dist.get(k, {}).get("n")]
    paired = dist.get("trapped_paired")

    def cell(g: dict[str, Any]) -> str:
        if not g.get("n"):
            return "-"
        top = g.get("max_abs", max((abs(w["z"]) for w in g.get("worst", ())), default=math.nan))
        return f"{g['mean']:+.2f} ± {g['std']:.2f} ({g['n']}; max {top:.1f})"

    def pair(g: dict[str, Any] | None) -> list[str]:
        if paired is None:
            return []
        if not g or not g["conditions"]:
            return ["-"]
        return [f"{g['trapped_a_only']} / {g['trapped_b_only']} (p {g['p']:.2g})"]

    head = [OBSERVABLES[k] for k in keys] + (
        [f"trapped, paired: {a} only / {b} only (McNemar p)"] if paired else [])
    lines = ["| l/d | " + " | ".join(head) + " |", "|---" * (len(head) + 1) + "|"]
    lengths = sorted({float(x) for k in keys for x in dist[k]["by_l"]})
    for length in lengths:
        name = f"{length:g}"
        lines.append(f"| {name} | " + " | ".join(
            [cell(dist[k]["by_l"].get(name, {})) for k in keys]
            + pair(paired["by_l"].get(name) if paired else None)) + " |")
    lines.append("| all | " + " | ".join(
        [cell(dist[k]) for k in keys] + pair(paired["all"] if paired else None)) + " |")
    lines += ["", f"`z` = ({b} - {a}) / combined standard error, per condition. "
              f"Source: `{path.relative_to(ROOT)}`."]
    return "\n".join(lines) + "\n"


def fast_vs_exact_paper() -> str:
    return _comparison(V / "paper" / "fast_vs_exact_paper.json")


def exact2_vs_exact1_paper() -> str:
    return _comparison(V / "paper" / "exact2_vs_exact1_paper.json")


def friction_fast_vs_exact() -> str:
    return _comparison(V / "friction" / "friction_fast_vs_exact.json")


def friction_fast_vs_exact_by_length() -> str:
    return _by_length(V / "friction" / "friction_fast_vs_exact.json")


def fast_vs_exact_paper_by_length() -> str:
    return _by_length(V / "paper" / "fast_vs_exact_paper.json")


@cache
def _costs(path: Path) -> dict[str, float]:
    import h5py
    import numpy as np

    with h5py.File(path) as f:
        runs = f["runs"]
        done = runs["done"][()].astype(bool)
        if "cpu_seconds" not in runs:  # exported before costs were recorded
            cpu = np.full(int(done.sum()), np.nan)
            steps = np.full(int(done.sum()), -1.0)
        else:
            cpu = runs["cpu_seconds"][()][done]
            steps = runs["steps_integrated"][()][done].astype(float)
        manifest = json.loads(f.attrs["manifest"])
    known = np.isfinite(cpu) & (steps > 0)
    return {"runs": int(done.sum()),
            "cpu_h": float(cpu.sum()) / 3600 if np.isfinite(cpu).all() else math.nan,
            "ns_step": 1e9 * float(cpu[known].sum() / steps[known].sum()) if known.any()
            else math.nan,
            "versions": manifest.get("algorithm_versions", {})}


def _versions(v: dict[str, Any]) -> str:
    return ", ".join(f"{m} {x}" for m, x in v.items())


def costs() -> str:
    """Measured kernel CPU time of each committed campaign export."""
    rows = [("paper (exact)", PAPER_EXACT), ("paper-fast", PAPER_FAST),
            ("fig2", V / "paper" / "fig2.h5"), ("friction-fast", FRICTION_FAST),
            *((f"friction exact: {p.stem}", p) for p in FRICTION_EXACT),
            ("convergence", V / "convergence" / "convergence.h5"),
            ("needle-gas", V / "needle-gas" / "needle-gas.h5")]
    lines = ["| campaign | export | runs | kernels, CPU-h | ns per integrated step | "
             "algorithms |", "|---|---|---|---|---|---|"]
    for label, path in rows:
        c = _costs(path)
        cpu = f"{c['cpu_h']:.2f}" if math.isfinite(c["cpu_h"]) else "not recorded"
        ns = f"{c['ns_step']:.1f}" if math.isfinite(c["ns_step"]) else "-"
        lines.append(f"| {label} | `{path.relative_to(ROOT)}` | {c['runs']} | {cpu} | {ns} | "
                     f"{_versions(c['versions'])} |")
    return "\n".join(lines) + "\n"


DATA = ROOT / "src" / "rodfall" / "sweep" / "data"
#: Whole campaigns timed on the reference machine: (label, source, how to read the wall
#: seconds from it).
WALL_SOURCES = (
    ("paper (exact, in lanes)", ROOT / "benchmarks" / "results"
     / "lanes_paper_grid_similar_cost_20261224.txt",
     lambda text: float(re.search(r"^wall: .*?([\d.]+) s similar", text, re.M).group(1))),
    ("paper-fast", V / "costs" / "paper_fast_fresh_timing_fast9.json",
     lambda text: float(json.loads(text)["campaign_wall_seconds"])),
    ("friction-fast", DATA / "friction_fast_costs.json",
     lambda text: float(re.search(r"in ([\d.]+) s wall", json.loads(text)["what"]).group(1))),
)


def _duration(seconds: float) -> str:
    if seconds >= 3600:
        return f"{int(seconds // 3600)} h {round(seconds % 3600 / 60):d} min"
    return f"{seconds / 60:.1f} min" if seconds < 600 else f"{seconds / 60:.0f} min"


@cache
def _walls() -> dict[str, tuple[float, Path]]:
    return {label: (read(path.read_text()), path) for label, path, read in WALL_SOURCES}


def machine() -> str:
    """The reference machine, as the calibration data records it."""
    what = json.loads((DATA / "paper_exact_costs.json").read_text())["machine"]
    return (f"The reference machine of every timing here, as the cost data records it "
            f"(`src/rodfall/sweep/data/paper_exact_costs.json`): {what}.\n")


def wall_times() -> str:
    """Whole campaigns run fresh on the reference machine, wall-clock."""
    lines = ["| campaign | wall time, 2 workers | source |", "|---|---|---|"]
    for label, (seconds, path) in _walls().items():
        lines.append(f"| {label} | {_duration(seconds)} ({seconds:.0f} s) | "
                     f"`{path.relative_to(ROOT)}` |")
    return "\n".join(lines) + "\n"


#: Whole campaigns timed on the reference machine, beside what ``rodfall sweep show``
#: estimates for them: (label, spec, in lanes, measured wall-clock seconds, source).
def _estimated_against_measured() -> list[tuple[str, str, bool, float, Path]]:
    walls = _walls()
    sample = {m: DATA / f"paper_sample_{m}_costs.json" for m in ("exact", "fast")}
    rows = [(f"paper-sample-{m}", str(V / "costs" / "campaigns" / f"paper-sample-{m}.toml"),
             False, float(json.loads(path.read_text())["campaign_wall_seconds"]), path)
            for m, path in sample.items()]
    rows += [(label.split(" ")[0], label.split(" ")[0], "lanes" in label, *walls[label])
             for label in walls]
    return rows


def _short(seconds: float) -> str:
    return f"{seconds:.0f} s" if seconds < 120 else _duration(seconds)


def estimates() -> str:
    """``rodfall sweep show``'s estimate of whole campaigns against their measured wall."""
    from rodfall.sweep import load_spec
    from rodfall.sweep.estimate import LANES_FACTOR, estimate

    lines = ["| campaign | runs | estimated wall, 2 workers | measured wall, 2 workers | "
             "estimated / measured | measured in |", "|---|---|---|---|---|---|"]
    for label, spec, lanes, seconds, path in _estimated_against_measured():
        est = estimate(load_spec(spec))
        wall = est.wall_seconds(2) * (LANES_FACTOR if lanes else 1.0)
        lines.append(f"| {label}{' (in lanes)' if lanes else ''} | {est.n_runs} | "
                     f"{_short(wall)} | {_short(seconds)} | {wall / seconds:.2f} | "
                     f"`{path.relative_to(ROOT)}` |")
    return "\n".join(lines) + "\n"


def paper_ways() -> str:
    """The three ways to the paper's Figs. 3-5, side by side, with measured costs."""
    exact, fast = _costs(PAPER_EXACT), _costs(PAPER_FAST)
    wall = {k: _duration(s) for k, (s, _) in _walls().items()}
    return "\n".join([
        "| way | command (Figs. 3-5 and their claims) | what runs | measured cost |",
        "|---|---|---|---|",
        "| redraw | `rodfall reproduce --out DIR --only 3,4,5 --from "
        "paper=validation/paper/paper-exact2.h5` | nothing: the committed export | seconds |",
        f"| fast | `rodfall reproduce --out DIR --only 3,4,5 --fast` | the `paper-fast` "
        f"grid, {fast['runs']} runs, fast {fast['versions'].get('fast')} | "
        f"{wall['paper-fast']} on 2 cores ({60 * fast['cpu_h']:.0f} CPU-min of kernels) |",
        f"| exact | `rodfall reproduce --out DIR --only 3,4,5` | the `paper` grid, "
        f"{exact['runs']} runs, exact {exact['versions'].get('exact')} | "
        f"{wall['paper (exact, in lanes)']} on 2 cores ({exact['cpu_h']:.1f} CPU-h of "
        f"kernels) |"]) + "\n"


def methods_table() -> str:
    """The three methods with the algorithm versions installed (rodfall.ALGORITHM_VERSIONS)."""
    from rodfall import ALGORITHM_VERSIONS as v
    from rodfall._kernels.sustained import IMPLICIT_MAX_STEPS as steps

    return "\n".join([
        "| method | what it integrates at `dt` | relation to the paper's model | "
        "algorithm version |", "|---|---|---|---|",
        "| `verlet` | every step, velocity Verlet in the LAMMPS order | the paper's "
        f"integrator, the reference | {v['verlet']} |",
        "| `exact` | contacts and the steps near obstacles; free flight is jumped "
        f"analytically | the same samples as `verlet` to rounding | {v['exact']} |",
        f"| `fast` | impacts; sustained contacts take backward-Euler steps of up to {steps} dt | "
        f"another discretisation of sustained contacts, validated statistically | "
        f"{v['fast']} |"]) + "\n"


def worker_memory() -> str:
    """Memory a worker needs for the paper's longest rods in their densest field (from the
    code, not measured)."""
    import numpy as np

    from rodfall import Params
    from rodfall._kernels.lanes import LANES
    from rodfall.obstacles import ObstacleField
    from rodfall.sweep import load_spec

    spec = load_spec("paper")
    longest = max(c.l for c in spec.conditions())
    worst = max((c for c in spec.conditions() if c.l == longest),
                key=lambda c: spec.params(c).n_obstacles)
    p = spec.params(worst)
    small = Params(l=100.0, rho_l2=50.0)
    xy = np.random.default_rng(0).uniform(0.0, small.box, size=(small.n_obstacles, 2))
    per_obstacle = ObstacleField(xy, small.box).nbytes / small.n_obstacles
    field_mib = p.n_obstacles * per_obstacle / 2**20
    t_max = p.run_time
    samples_mib = (t_max / spec.sample_dt + 1) * 8 * 8 / 2**20  # 8 float64 columns
    one = field_mib + samples_mib
    return "\n".join([
        f"The paper's densest field of its longest rods, `l/d = {worst.l:g}` at "
        f"`rho l^2 = {worst.rho_l2:g}`, "
        f"holds {p.n_obstacles / 1e6:.1f} million obstacles: {per_obstacle:.0f} bytes each "
        f"with the cell grid, {field_mib:.0f} MiB; a run of `T = {t_max:g}` sampled every "
        f"{spec.sample_dt:g} keeps {samples_mib:.0f} MiB of samples. A worker running one "
        f"run at a time needs about {one:.0f} MiB beyond the interpreter with numba "
        f"loaded; in lanes (the default for exact campaigns) up to {LANES} runs are in "
        f"hand at once, {LANES * one / 1024:.1f} GiB. (Computed from the code when the docs "
        f"are built.)"]) + "\n"


def presets() -> str:
    """Every preset of ``rodfall sweep``, from its campaign file."""
    from rodfall.sweep import load_spec
    from rodfall.sweep.presets import NAMES

    lines = ["| preset | method | runs | what it is |", "|---|---|---|---|"]
    for name in NAMES:
        spec = load_spec(name)
        runs = len(spec.conditions()) * spec.realizations
        what = _cell(" ".join(spec.description.split()))
        lines.append(f"| `{name}` | {spec.method} | {runs} | {what} |")
    return "\n".join(lines) + "\n"


def _convergence() -> dict[str, Any]:
    return json.loads((V / "convergence" / "convergence.json").read_text())


def convergence_restitution() -> str:
    """The engine's restitution at each dt against the clamped-dashpot formula."""
    lines = ["| dt | measured | formula | measured - formula |", "|---:|---:|---:|---:|"]
    for r in _convergence()["restitution"]:
        lines.append(f"| {r['dt']:g} | {r['measured']:.5f} | {r['formula']:.5f} | "
                     f"{r['measured'] - r['formula']:.2e} |")
    return "\n".join(lines) + "\n"


def convergence_observables() -> str:
    """Plateau speed, tau_rot and trapping at each dt and box size, z against the paper's."""
    def val(x: Any, se: Any, digits: int = 3) -> str:
        if x is None or not math.isfinite(x):
            return "-"
        return f"{x:.{digits}g} ± " + (f"{se:.0f}" if se >= 10 else f"{se:.2g}")

    def z(x: Any, paper: bool) -> str:
        return "" if paper or x is None or not math.isfinite(x) else f"{x:+.1f}"

    d = _convergence()
    lines = ["| l/d | rho l^2 | dt | box/l | plateau speed | z | tau_rot | z | trapped | z |",
             "|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for c in d["conditions"]:
        paper = c["dt"] == 1e-6 and c["box_factor"] == 100.0
        dt, box = (f"**{c['dt']:g}**", f"**{c['box_factor']:g}**") if paper else (
            f"{c['dt']:g}", f"{c['box_factor']:g}")
        tau = c["tau_rot"] if c["tau_rot"] is not None else math.nan
        lines.append(
            f"| {c['l']:g} | {c['rho_l2']:g} | {dt} | {box} | "
            f"{val(c['plateau_speed'], c['plateau_speed_se'])} | "
            f"{z(c['z_plateau_speed'], paper)} | {val(tau, c['tau_rot_err'])} | "
            f"{z(c['z_tau_rot'] if math.isfinite(tau) else None, paper)} | "
            f"{c['n_trapped']}/{c['n_runs']} | {z(c['z_trapped_fraction'], paper)} |")
    p = "; ".join(f"{r['observable'].replace('_', ' ')} over {r['axis'].replace('_', ' ')} "
                  f"at ({r['l']:g}, {r['rho_l2']:g}): p = {r['p']:.2f}"
                  for r in d["consistency"])
    lines += ["", "Consistency of the three values of each axis (chi^2 about their weighted "
              f"mean, 2 degrees of freedom): {p}. Source: "
              "`validation/convergence/convergence.json` (algorithms "
              f"{_versions(d['source']['algorithm_versions'])})."]
    return "\n".join(lines) + "\n"


def convergence_summary() -> str:
    """The numbers the convergence page reads off its table: how far any setting is from
    the paper's, what the ensembles resolve, the closest call, the restitution's offset."""
    d = _convergence()
    conds = d["conditions"]

    def is_paper(c: dict[str, Any]) -> bool:
        return c["dt"] == 1e-6 and c["box_factor"] == 100.0

    def finite(x: Any) -> bool:
        return x is not None and math.isfinite(x)

    zs = [abs(c[k]) for c in conds if not is_paper(c) for k in ("z_plateau_speed", "z_tau_rot")
          if finite(c[k])]
    paper = [c for c in conds if is_paper(c)]
    where = [f"({c['l']:g}, {c['rho_l2']:g})" for c in paper]
    speed = [f"{100 * c['plateau_speed_se'] / c['plateau_speed']:.0f}% at {w}"
             for c, w in zip(paper, where, strict=True)]
    tau = []
    for c, w in zip(paper, where, strict=True):
        rel = [100 * o["tau_rot_err"] / o["tau_rot"] for o in conds
               if (o["l"], o["rho_l2"]) == (c["l"], c["rho_l2"]) and finite(o["tau_rot"])]
        if rel:
            lo, hi = round(min(rel)), round(max(rel))
            tau.append(f"{lo}-{hi}% at {w}" if lo != hi else f"{lo}% at {w}")
    first = paper[0]
    others = [o["plateau_speed"] for o in conds if not is_paper(o)
              and (o["l"], o["rho_l2"]) == (first["l"], first["rho_l2"])]
    p_dt = next(r["p"] for r in d["consistency"] if r["observable"] == "plateau_speed"
                and r["axis"] == "dt" and (r["l"], r["rho_l2"]) == (first["l"], first["rho_l2"]))
    e = next(r for r in d["restitution"] if r["dt"] == 1e-6)
    trapped = sum(c["n_trapped"] for c in conds)
    runs = sum(c["n_runs"] for c in conds)
    return "\n".join([
        f"- Largest difference from the paper's setting: {max(zs):.1f} standard errors "
        f"({sum(z > 2 for z in zs)} of {len(zs)} comparisons above 2). The ensembles resolve "
        f"the plateau speed to {', '.join(speed)}, and `tau_rot` to {', '.join(tau)}.",
        f"- Closest call: the plateau speed at {where[0]}, where the paper's setting gives "
        f"{first['plateau_speed']:.3g} against {min(others):.3g}-{max(others):.3g} for the "
        f"others (over `dt`, p = {p_dt:.2f}).",
        f"- Restitution at `dt = 1e-6`: {100 * (e['formula'] - e['measured']) / e['formula']:.2f}% "
        f"below the formula. Trapped by `t = 500`: {trapped} of {runs} runs.",
        "",
        "Source: `validation/convergence/convergence.json`."]) + "\n"


NEEDLE = V / "needle-gas" / "needle-gas.h5"


@cache
def _needle() -> dict[str, Any]:
    import numpy as np

    from rodfall.figures.needle_gas import diffusion_table
    from rodfall.sweep import load_campaign

    c = load_campaign(NEEDLE)
    drift: dict[float, float] = {}
    v_t: list[float] = []
    for cond in c.conditions():
        l, rho_l2, mu = (float(v) for v in tuple(cond)[:3])
        worst = 0.0
        for tr in c.trajectories(l, rho_l2, mu):
            p = tr.params
            e = 0.5 * p.m * (tr.vx**2 + tr.vy**2) + 0.5 * p.inertia * tr.omega**2
            worst = max(worst, float(np.max(np.abs(e / e[0] - 1.0))))
            v_t.append(float(np.sqrt(2.0 * e.mean() / (3.0 * p.m))))
        drift[rho_l2] = worst
    return {"table": diffusion_table(c), "early": diffusion_table(c, window=(0.02, 0.1)),
            "drift": drift, "v_t": float(np.mean(v_t)), "T": max(
                float(tr.t[-1]) for tr in c.trajectories(*tuple(c.conditions()[0])[:3]))}


def _pm(v: float, se: float) -> str:
    """``v ± se`` to the second significant digit of ``se``, in powers of ten below 0.01."""
    exp = math.floor(math.log10(abs(v))) if v < 0.01 else 0
    v, se = v / 10.0**exp, se / 10.0**exp
    digits = max(0, 1 - math.floor(math.log10(se))) if se > 0 else 2
    text = f"{v:.{digits}f} ± {se:.{digits}f}"
    return f"({text})e{exp}" if exp else text


def needle_gas_table() -> str:
    """D_cm and D_rot of the needle-gas campaign, per density, from its export."""
    n = _needle()
    lines = ["| `rho l^2` | `rho d l` | `D_cm / (l v_T)` | `D_rot l / v_T` | `D_cm`, window "
             "`[0.02 T, 0.1 T]` | `D_cm`, first half of the window | energy drift, largest |",
             "|---:|---:|---:|---:|---:|---:|---:|"]
    for r, e in zip(n["table"].itertuples(), n["early"].itertuples(), strict=True):
        lines.append(f"| {r.rho_l2:g} | {r.rho_l2 / r.l:g} | {_pm(r.D_cm, r.D_cm_se)} | "
                     f"{_pm(r.D_rot, r.D_rot_se)} | {e.D_cm:.2f} | {r.D_cm_early:.2f} | "
                     f"{100 * n['drift'][r.rho_l2]:.1f}% |")
    lines += ["", "Source: `validation/needle-gas/needle-gas.h5` "
              "(`rodfall.figures.needle_gas.diffusion_table`); the energy drift is the "
              "largest `abs(E / E(0) - 1)` at the stored samples of any run."]
    return "\n".join(lines) + "\n"


def _sci(x: float, digits: int) -> str:
    """``2.5e4`` rather than ``2.5e+04``."""
    m, e = f"{x:.{digits - 1}e}".split("e")
    return f"{m}e{int(e)}"


def needle_gas_slopes() -> str:
    """The power-law slopes the needle-gas page discusses, from the same table."""
    from rodfall.analysis import power_law_slope

    n = _needle()
    tab = n["table"]
    x = tab["rho_l2"].to_numpy()

    def slope(col: str, lo: float, hi: float) -> str:
        f = power_law_slope(x, tab[col].to_numpy(), tab[f"{col}_se"].to_numpy(), (lo, hi))
        return f"`{f.slope:.2f} ± {f.se:.2f}` over {lo:g}-{hi:g}"

    d = tab["D_cm"].to_numpy()
    i_min = next(i for i in range(1, len(d) - 1) if d[i] < d[i - 1] and d[i] < d[i + 1])
    i_max = next(i for i in range(i_min + 1, len(d) - 1) if d[i] > d[i - 1] and d[i] > d[i + 1])
    lo, hi = tab.iloc[i_min], tab.iloc[i_max]
    rel = (tab["D_cm_se"] / tab["D_cm"]).to_numpy()
    last = tab.iloc[-1]
    tau = 1.0 / last["D_rot"]
    return "\n".join([
        f"- `D_cm`: minimum at `rho l^2 = {lo.rho_l2:g}` ({_pm(lo.D_cm, lo.D_cm_se)}), "
        f"maximum after it at `{hi.rho_l2:g}` ({_pm(hi.D_cm, hi.D_cm_se)}, "
        f"{hi.D_cm / lo.D_cm:.1f} times the minimum); slopes {slope('D_cm', 5, 100)}, "
        f"{slope('D_cm', 10, 100)}, {slope('D_cm', 5, 50)}; above the maximum "
        f"{slope('D_cm', 200, 1000)}.",
        f"- `D_rot`: slopes {slope('D_rot', 20, 1000)}, {slope('D_rot', 100, 1000)}, "
        f"{slope('D_rot', 10, 1000)}.",
        f"- Relative errors of `D_cm`: {100 * rel.min():.0f}-{100 * rel.max():.0f}% per "
        f"point ({int(tab['n'].min())} realizations each). At `rho l^2 = {last.rho_l2:g}` "
        f"the rotational time `1 / D_rot` is {_sci(tau, 2)} `l / v_T`, about "
        f"{_sci(tau * last.l / n['v_t'], 1)} time units, against `T = {_sci(n['T'], 1)}`.",
        "",
        "Slopes: `rodfall.analysis.power_law_slope`, weighted by the standard "
        "errors."]) + "\n"


def _ratio(x: float) -> str:
    return f"{math.floor(x + 0.5)}x" if x >= 100 else f"{x:.1f}x"


def _bench_engine(path: Path) -> str:
    """The table of a ``benchmarks/bench_engine.py`` result: per condition the wall
    ratios, the exact method's integrated steps, the contact fractions and ns per step."""
    text = path.read_text()
    verlet = re.search(r"^velocity Verlet at dt: ([\d.]+) ns per free step, ([\d.]+) ns",
                       text, re.M)
    lines = ["| l | rho l^2 | verlet/exact wall | steps integrated (exact) | contact fraction "
             "exact / verlet | ns per step (verlet) | exact / its limit | exact/fast wall | "
             "verlet/fast wall |", "|---" * 9 + "|"]
    for row in re.finditer(r"^\s*(\d+)\s+([\d.]+) \|(.*)$", text, re.M):
        a, b, c = (part.split() for part in row.group(3).split("|"))
        lines.append(f"| {row.group(1)} | {float(row.group(2)):g} | {_ratio(float(a[0]))} | "
                     f"{_sci(float(a[1]), 2)} | {_sci(float(a[2]), 2)} / {_sci(float(a[3]), 2)} | "
                     f"{float(b[0]):.1f} | {float(b[3]):.2f} | {_ratio(float(c[0]))} | "
                     f"{_ratio(float(c[1]))} |")
    lines += ["", f"Velocity Verlet at `dt` in the same run: {verlet.group(1)} ns a free step, "
              f"{verlet.group(2)} ns a step in a two-point contact. Source: "
              f"`{path.relative_to(ROOT)}`."]
    return "\n".join(lines) + "\n"


def bench_engine() -> str:
    return _bench_engine(ROOT / "benchmarks" / "results" / "bench_engine_T100_seeds2.txt")


def bench_engine_long() -> str:
    return _bench_engine(ROOT / "benchmarks" / "results" / "bench_engine_T100_seeds2_long.txt")


def _sig(x: float | None, digits: int) -> str:
    """``x`` to ``digits`` significant digits, without an exponent (``1880``, ``0.029``)."""
    return f"{float(f'{x:.{digits}g}'):g}"


def _pm_sig(value: float | None, se: float | None) -> str:
    if value is None or se is None:
        return "-"
    return f"{_sig(value, 3)} ± {_sig(se, 2)}"


def _validate_fast_rows(path: Path) -> list[dict[str, Any]]:
    """The rows of a ``benchmarks/validate_fast.py`` result, each with the run's ``T``
    and ``mu``."""
    d = json.loads(path.read_text())
    return [{**r, "T": d["T"], "mu": d.get("mu") or 0.0} for r in d["rows"]]


def _validate_fast_cells(r: dict[str, Any]) -> list[str]:
    e, f = r["exact"], r["fast"]
    return [_pm_sig(e["plateau_speed"], e["plateau_speed_se"]),
            _pm_sig(f["plateau_speed"], f["plateau_speed_se"]), f"{abs(r['z_plateau']):.2f}",
            _pm_sig(e["tau_rot"], e["tau_rot_err"]), _pm_sig(f["tau_rot"], f["tau_rot_err"]),
            f"{e['n_trapped']}/{f['n_trapped']}"]


def validate_fast_friction() -> str:
    """Fast 4 against exact with friction (``validate_fast.py --mu``), one row a condition."""
    paths = [V / "fast" / f"validate_fast_friction_mu{m}.json"
             for m in ("0.1_T300", "0.3_T200", "1.0_T300")]
    lines = ["| mu | l | rho l^2 | T | plateau exact | plateau fast | z | tau_rot exact | "
             "tau_rot fast | trapped exact/fast | trap distance z | KS p | wall exact/fast |",
             "|---" * 13 + "|"]
    for r in (r for path in paths for r in _validate_fast_rows(path)):
        zy = "-" if r["z_y_trap"] is None else f"{abs(r['z_y_trap']):.2f}"
        lines.append(f"| {r['mu']:g} | {r['l']:g} | {r['rho_l2']:g} | {r['T']:g} | "
                     + " | ".join(_validate_fast_cells(r))
                     + f" | {zy} | {r['ks_p_final_vbar']:.2f} | {r['wall_ratio']:.0f}x |")
    lines += ["", "Source: " + ", ".join(f"`{p.relative_to(ROOT)}`" for p in paths) + "."]
    return "\n".join(lines) + "\n"


def validate_fast_t500() -> str:
    """Fast 3 against exact, frictionless, ``T = 500`` (``validate_fast.py --T 500``)."""
    path = V / "fast" / "validate_fast_T500.json"
    lines = ["| l | rho l^2 | plateau exact | plateau fast | z | tau_rot exact | tau_rot fast | "
             "trapped exact/fast | trap distance exact | trap distance fast | wall exact/fast "
             "| steps exact/fast |", "|---" * 12 + "|"]
    for r in _validate_fast_rows(path):
        e, f = r["exact"], r["fast"]
        dist = [_pm_sig(None if x["y_trap_mean"] is None else abs(x["y_trap_mean"]), x["y_trap_se"])
                for x in (e, f)]
        lines.append(f"| {r['l']:g} | {r['rho_l2']:g} | " + " | ".join(
            [*_validate_fast_cells(r), *dist]) + f" | {r['wall_ratio']:.0f}x | "
            f"{r['steps_ratio']:.0f}x |")
    lines += ["", f"Source: `{path.relative_to(ROOT)}`."]
    return "\n".join(lines) + "\n"


def chaos() -> str:
    """The chaos test's outcome, from benchmarks/results/chaos_sweep.json."""
    path = ROOT / "benchmarks" / "results" / "chaos_sweep.json"
    d = json.loads(path.read_text())
    parts = []
    for b in d["backends"]:
        kinds = b["kills_by_kind"]
        name = "local pool" if b["backend"] == "pool" else "Dask LocalCluster"
        parts.append(f"{name}: {kinds.get('driver', 0)} driver and {kinds.get('worker', 0)} "
                     f"worker kills over {b['rounds']} campaigns")
    c = d["campaign"]
    return (f"Measured (`--kills {d['kills'] // len(d['backends'])}`, seed {d['seed']}, "
            f"campaigns of {d['runs']} runs of `T = {c['T']:g}` on {d['host_cpus']} CPUs): "
            f"**{d['kills']} kills, {d['kills_survived']} survived** ({'; '.join(parts)}), "
            f"**{d['runs_lost']} runs lost**, **{d['temp_files_left_at_end']} temporary "
            f"files left**, and every campaign's run files "
            f"{'**byte-identical**' if d['byte_identical'] else '**not identical**'} to a "
            f"clean campaign's (all datasets and the record; not timestamps). Source: "
            f"`{path.relative_to(ROOT)}`.\n")


GENERATORS: dict[str, Callable[[], str]] = {
    "claims-verdicts": claims_verdicts, "claims-full": claims_full,
    "fast-vs-exact-paper": fast_vs_exact_paper, "exact2-vs-exact1-paper": exact2_vs_exact1_paper,
    "friction-fast-vs-exact": friction_fast_vs_exact,
    "friction-fast-vs-exact-by-length": friction_fast_vs_exact_by_length,
    "fast-vs-exact-paper-by-length": fast_vs_exact_paper_by_length,
    "costs": costs, "paper-ways": paper_ways,
    "methods-table": methods_table, "machine": machine, "wall-times": wall_times,
    "worker-memory": worker_memory,
    "presets": presets, "convergence-restitution": convergence_restitution,
    "convergence-observables": convergence_observables,
    "convergence-summary": convergence_summary, "needle-gas-table": needle_gas_table,
    "needle-gas-slopes": needle_gas_slopes, "chaos": chaos,
    "bench-engine": bench_engine, "bench-engine-long": bench_engine_long,
    "estimates": estimates, "validate-fast-friction": validate_fast_friction,
    "validate-fast-t500": validate_fast_t500}


def pages() -> list[Path]:
    return sorted({p for pattern in PAGES for p in ROOT.glob(pattern)})


def render(text: str) -> str:
    """``text`` with every generated block rebuilt."""
    def one(m: re.Match[str]) -> str:
        name = m.group("name")
        if name not in GENERATORS:
            raise KeyError(f"unknown generated block {name!r} (known: {sorted(GENERATORS)})")
        return m.group(1) + GENERATORS[name]() + m.group(4)
    return BLOCK.sub(one, text)


def stale() -> list[str]:
    """The pages whose generated blocks differ from what the data give."""
    return [str(p.relative_to(ROOT)) for p in pages()
            if BLOCK.search(text := p.read_text()) and render(text) != text]


def setup(app: Any) -> dict[str, Any]:
    """Sphinx: refuse to build pages whose generated tables do not match the data."""
    def check(app: Any) -> None:
        if bad := stale():
            raise RuntimeError(f"generated tables out of date in {bad}: run "
                               f"python docs/_ext/generated.py")
    app.connect("builder-inited", check)
    return {"parallel_read_safe": True}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--check", action="store_true", help="report stale pages, write nothing")
    args = ap.parse_args()
    bad = stale()
    if args.check:
        for p in bad:
            print(f"stale: {p}")
        return 1 if bad else 0
    for p in pages():
        text = p.read_text()
        if BLOCK.search(text) and (new := render(text)) != text:
            p.write_text(new)
            print(f"wrote {p.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
