"""The numbers of docs/fields.md, generated: the lattices the presets use, the presets'
``sweep show`` estimates, the fast method against exact on the fields (condition by
condition, as docs/methods.md compares them), and, where its export is committed, what
the lattice preset at l/d = 100 finds.

Run from the repository root::

    python validation/fields/report.py [--exact validation/fields/fields-exact.h5]
        [--fast validation/fields/fields-fast.h5] [--lattice validation/fields/lattice-l100.h5]
        [--poisson validation/paper/paper-fast.h5] [--out validation/fields/report.md]

Inputs that do not exist are skipped (their section says so). The comparison uses
:mod:`rodfall.analysis.agreement` one condition at a time (the conditions differ in field
kind, angle, disorder and obstacle radius, which its tables do not key on).
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from rodfall.analysis.agreement import (
    common_time_plateau,
    compare_summaries,
    paired_test,
    paired_trapping,
    z_distribution,
)
from rodfall.obstacles import lattice_geometry
from rodfall.params import Params
from rodfall.sweep import load_campaign, load_spec
from rodfall.sweep.estimate import estimate

ROOT = Path(__file__).resolve().parents[2]
FIELD_AXES = ("field", "field_angle", "field_disorder", "obstacle_radius")


def _label(values: dict[str, Any]) -> str:
    kind = values.get("field", "poisson")
    parts = [str(kind)]
    if kind != "poisson":
        angle = float(values.get("field_angle", 0.0))
        parts.append("angle 0" if angle == 0 else f"angle {angle / math.pi:.4g} pi")
        parts.append(f"sigma {float(values.get('field_disorder', 0.0)):g}")
    a = float(values.get("obstacle_radius", 0.0) or 0.0)
    if a:
        parts.append(f"a/d {a:g}")
    return ", ".join(parts)


def lattice_table() -> str:
    """The lattices of the lattice preset at a few of its densities."""
    lines = ["| l/d | rho l^2 | field | N | density error | shape error | angle error (rad) |",
             "|---|---|---|---|---|---|---|"]
    spec = load_spec("lattice")
    for l in spec.l:
        for rho_l2 in (spec.rho_l2[0], 5.0, spec.rho_l2[-1]):
            if rho_l2 > l:
                rho_l2 = max(r for r in spec.rho_l2 if r <= l)
            for kind in ("square", "triangular"):
                for angle in spec.axes["field_angle"]:
                    p = Params(l=l, rho_l2=rho_l2, field=kind, field_angle=angle)
                    g = lattice_geometry(p)
                    lines.append(
                        f"| {l:g} | {rho_l2:.3g} | {_label(p.__dict__)} | {g.n_points} | "
                        f"{g.density_error:+.2e} | {g.shape_error:.2e} | {g.angle_error:+.2e} |")
    return "\n".join(lines)


def estimates() -> str:
    lines = ["| preset | runs | sweep show: CPU time | on 2 workers | disk |",
             "|---|---|---|---|---|"]
    for name in ("lattice", "obstacle-size"):
        spec = load_spec(name)
        e = estimate(spec)
        lines.append(f"| `{name}` | {e.n_runs} | {e.cpu_seconds / 60:.0f} min | "
                     f"{e.wall_seconds(2) / 60:.0f} min | {e.disk_bytes / 1e9:.2f} GB |")
        at100 = [c for c in spec.conditions() if c.l == 100.0]
        if len(at100) < len(spec.conditions()):
            sub = estimate(_only(spec, 100.0))
            lines.append(f"| `{name}` at l/d = 100 | {sub.n_runs} | "
                         f"{sub.cpu_seconds / 60:.0f} min | {sub.wall_seconds(2) / 60:.0f} min"
                         f" | {sub.disk_bytes / 1e9:.2f} GB |")
    return "\n".join(lines)


def _only(spec, l: float):
    from dataclasses import replace
    return replace(spec, l=(l,))


def _condition_values(c) -> dict[str, Any]:
    return {k: v for k, v in c.values().items() if k in ("l", "rho_l2", "mu", *FIELD_AXES)}


def compare(exact_path: Path, fast_path: Path) -> tuple[pd.DataFrame, dict[str, Any]]:
    """Per condition of both: the agreement table's row, paired trapping and the
    common-time plateau, with the condition's field."""
    a, b = load_campaign(exact_path), load_campaign(fast_path)
    sa, sb = a.summary(), b.summary()
    rows = []
    for c in a.conditions():
        match = [d for d in b.conditions() if d == c]
        if not match:
            continue
        values = c.values()

        def select(table: pd.DataFrame, values: dict[str, Any] = values) -> pd.DataFrame:
            mask = np.ones(len(table), dtype=bool)
            for k, v in values.items():
                if k in table.columns:
                    col = table[k]
                    mask &= (col == v).to_numpy() if isinstance(v, str) else np.isclose(
                        col.astype(float).to_numpy(), float(v), rtol=1e-9, atol=1e-12)
            return table[mask]

        one = compare_summaries(select(sa), select(sb))
        if len(one) != 1:
            raise ValueError(f"condition {c.label()}: {len(one)} rows compared")
        row = one.iloc[0].to_dict()
        rec_a, rec_b = a.records(c), b.records(match[0])
        counts = paired_trapping([x["seed"] for x in rec_a], [x["trapped"] for x in rec_a],
                                 [x["seed"] for x in rec_b], [x["trapped"] for x in rec_b])
        z, p = paired_test(counts["trapped_a_only"], counts["trapped_b_only"])
        common = common_time_plateau(rec_a, float(select(sa)["t_plateau"].iloc[0]),
                                     rec_b, float(select(sb)["t_plateau"].iloc[0]))
        row.update(counts, trapped_paired_z=z, trapped_paired_p=p, **common,
                   field_label=_label(values), rho_l2=c.rho_l2, l=c.l)
        rows.append(row)
    table = pd.DataFrame(rows)
    return table, z_distribution(table)


def comparison_markdown(table: pd.DataFrame, dist: dict[str, Any]) -> str:
    def cell(r: dict, name: str) -> str:
        va, vb, z = r.get(f"{name}_a"), r.get(f"{name}_b"), r.get(f"{name}_z")
        if va is None or not (np.isfinite(va) and np.isfinite(vb)):
            return "-"
        sa, sb = r[f"{name}_a_se"], r[f"{name}_b_se"]
        zs = f"{z:+.2f}" if np.isfinite(z) else "-"
        return f"{va:.4g} ± {sa:.2g} / {vb:.4g} ± {sb:.2g} ({zs})"

    lines = ["| field | rho l^2 | plateau speed exact / fast (z) | tau_rot (z) | "
             "trapped fraction (z) | plateau at a common time (z) | trapped: exact only / "
             "fast only |", "|---|---|---|---|---|---|---|"]
    for r in table.to_dict("records"):
        lines.append(f"| {r['field_label']} | {r['rho_l2']:.3g} | {cell(r, 'plateau_speed')} | "
                     f"{cell(r, 'tau_rot')} | {cell(r, 'trapped_fraction')} | "
                     f"{cell(r, 'plateau_common')} | {r['trapped_a_only']} / "
                     f"{r['trapped_b_only']} |")
    lines += ["", "| observable | conditions | mean z | spread of z | abs z > 2 | abs z > 3 |",
              "|---|---|---|---|---|---|"]
    for name, d in dist.items():
        if not isinstance(d, dict) or "n" not in d or not d["n"]:
            continue
        spread = f"{d['std']:.2f}" if np.isfinite(d["std"]) else "-"
        lines.append(f"| {name} | {d['n']} | {d['mean']:+.2f} | {spread} | {d['n_above_2']} | "
                     f"{d['n_above_3']} |")
    a_only, b_only = int(table["trapped_a_only"].sum()), int(table["trapped_b_only"].sum())
    _, p = paired_test(a_only, b_only)
    lines += ["", f"Trapping paired by seed, over all conditions: {a_only} seeds trap in exact "
              f"only, {b_only} in fast only (McNemar p = {p:.2g})."]
    return "\n".join(lines)


def lattice_findings(lattice_path: Path, poisson_path: Path) -> str:
    """The lattice preset's plateau speeds and trapped fractions at l/d = 100 beside
    Poisson (paper-fast at the same seeds)."""
    lat = load_campaign(lattice_path).summary()
    poi = load_campaign(poisson_path).summary()
    poi = poi[np.isclose(poi["l"].astype(float), 100.0)]
    lat = lat[np.isclose(lat["l"].astype(float), 100.0)]
    fields = sorted({(r["field"], float(r["field_angle"]), float(r["field_disorder"]))
                     for r in lat.to_dict("records")})
    rhos = sorted(float(r) for r in lat["rho_l2"].unique())
    head = ["rho l^2", "Poisson", *(_label({"field": f, "field_angle": a, "field_disorder": s})
                                     for f, a, s in fields)]
    lines = ["| " + " | ".join(head) + " |", "|---" * len(head) + "|"]

    def fmt(t: pd.DataFrame) -> str:
        if len(t) != 1:
            return "-"
        r = t.iloc[0]
        v, se = float(r["plateau_speed"]), float(r["plateau_speed_se"])
        trapped = f" [{int(r['n_trapped'])}/{int(r['n_runs'])}]" if r["n_trapped"] else ""
        return (f"{v:.3g} ± {se:.2g}" if np.isfinite(v) else "-") + trapped

    for rho in rhos:
        cells = [f"{rho:.3g}", fmt(poi[np.isclose(poi["rho_l2"].astype(float), rho)])]
        for f, a, s in fields:
            t = lat[np.isclose(lat["rho_l2"].astype(float), rho) & (lat["field"] == f)
                    & np.isclose(lat["field_angle"].astype(float), a)
                    & np.isclose(lat["field_disorder"].astype(float), s)]
            cells.append(fmt(t))
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def _trapped(r: dict[str, Any]) -> float:
    return float(r["n_trapped"]) / float(r["n_runs"]) if r["n_runs"] else math.nan


def size_table(size_path: Path, poisson_path: Path) -> pd.DataFrame:
    """The obstacle-size preset's rows (a > 0) with paper-fast's at a = 0, same lengths,
    and the gap between obstacle surfaces ``1/(2 sqrt(rho)) - 2a`` (in d)."""
    size = load_campaign(size_path).summary()
    poi = load_campaign(poisson_path).summary()
    ls = sorted(float(x) for x in size["l"].unique())
    poi = poi[np.isin(poi["l"].astype(float), ls)].copy()
    poi["obstacle_radius"] = 0.0
    table = pd.concat([poi, size[size["obstacle_radius"].astype(float) > 0]],
                      ignore_index=True)
    rho = table["rho_l2"].astype(float) / table["l"].astype(float) ** 2
    table["gap"] = 1.0 / (2.0 * np.sqrt(rho)) - 2.0 * table["obstacle_radius"].astype(float)
    return table


def size_findings(table: pd.DataFrame) -> str:
    """Per l/d and a/d: the upturn (dip and peak of the plateau speed, their ratio) and
    where trapping sets in (the lowest density at which half the runs trap), with the gap
    between obstacle surfaces and rho d^2 there."""
    from rodfall.analysis.claims import speed_upturns

    lines = ["| l/d | a/d | speed upturn: dip rho l^2 -> peak rho l^2, ratio (z) | "
             "half the runs trap from rho l^2 | gap there (d) | rho d^2 there |",
             "|---|---|---|---|---|---|"]
    for (l, a), rows in table.groupby(["l", "obstacle_radius"], sort=True):
        rows = rows.sort_values("rho_l2")
        up = speed_upturns(rows.assign(mu=0.0)).get(float(l))
        if up is None or up["upturn"].i_dip < 0:
            turn = "none"
        else:
            u, r = up["upturn"], up["rows"]
            turn = (f"{float(r['rho_l2'].iloc[u.i_dip]):.3g} -> "
                    f"{float(r['rho_l2'].iloc[u.i_peak]):.3g}, x{u.ratio:.2f} ± "
                    f"{u.ratio_se:.2f} ({u.z:.1f})"
                    + ("" if u.significant else ", not significant"))
        half = [r for r in rows.to_dict("records") if _trapped(r) >= 0.5]
        if half:
            r = half[0]
            onset = (f"{float(r['rho_l2']):.3g} | {float(r['gap']):.3g} | "
                     f"{float(r['rho_l2']) / float(l) ** 2:.3g}")
        else:
            onset = "none | - | -"
        lines.append(f"| {l:g} | {a:g} | {turn} | {onset} |")
    return "\n".join(lines)


def figures(lattice_path: Path | None, size: pd.DataFrame | None,
            poisson_path: Path) -> list[Path]:
    """docs/images/fields_lattice.png and fields_obstacle_size.png from the exports."""
    from rodfall.figures import field_speeds, style

    written = []
    if lattice_path is not None:
        lat = load_campaign(lattice_path).summary()
        lat = lat[np.isclose(lat["l"].astype(float), 100.0)]
        poi = load_campaign(poisson_path).summary()
        poi = poi[np.isclose(poi["l"].astype(float), 100.0)]
        fig, _ = field_speeds.draw_lattice(lat, poi)
        written.append(style.save_figure(fig, ROOT / "docs/images/fields_lattice.png"))
    if size is not None:
        fig, _ = field_speeds.draw_obstacle_size(size)
        written.append(style.save_figure(fig, ROOT / "docs/images/fields_obstacle_size.png"))
    return written


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    here = ROOT / "validation" / "fields"
    ap.add_argument("--exact", type=Path, default=here / "fields-exact.h5")
    ap.add_argument("--fast", type=Path, default=here / "fields-fast.h5")
    ap.add_argument("--lattice", type=Path, default=here / "lattice-l100.h5")
    ap.add_argument("--poisson", type=Path, default=ROOT / "validation/paper/paper-fast.h5")
    ap.add_argument("--size", type=Path, default=here / "obstacle-size.h5")
    ap.add_argument("--out", type=Path, default=here / "report.md")
    ap.add_argument("--json", type=Path, default=here / "fast_vs_exact_fields.json")
    args = ap.parse_args()
    parts = ["<!-- generated by validation/fields/report.py: do not edit -->", "",
             "### The lattices the presets use", "", lattice_table(), "",
             "### The presets' estimates (`rodfall sweep show`)", "", estimates(), ""]
    parts += ["### Fast against exact on the fields (l/d = 100, 32 seeds)", ""]
    if args.exact.exists() and args.fast.exists():
        table, dist = compare(args.exact, args.fast)
        parts += [f"From `{args.exact.relative_to(ROOT)}` and `{args.fast.relative_to(ROOT)}`; "
                  "each cell: exact ± se / fast ± se (z, the difference over the combined "
                  "standard error).", "", comparison_markdown(table, dist), ""]
        doc = {"distribution": dist, "conditions": json.loads(table.to_json(orient="records"))}
        args.json.write_text(json.dumps(doc, indent=1, default=str) + "\n")
    else:
        parts += ["Not run yet: no committed export.", ""]
    parts += ["### The lattice preset at l/d = 100", ""]
    if args.lattice.exists() and args.poisson.exists():
        parts += [f"Plateau speed `-<vbar_y>` (sqrt(g d)) ± se, [trapped / runs] where any "
                  f"trapped; from `{args.lattice.relative_to(ROOT)}` and, for Poisson, "
                  f"`{args.poisson.relative_to(ROOT)}` (paper-fast, the same seeds).", "",
                  lattice_findings(args.lattice, args.poisson), ""]
    else:
        parts += ["Not run yet: no committed export.", ""]
    parts += ["### The obstacle-size preset", ""]
    size = None
    if args.size.exists() and args.poisson.exists():
        size = size_table(args.size, args.poisson)
        parts += [f"From `{args.size.relative_to(ROOT)}` (a/d > 0) and "
                  f"`{args.poisson.relative_to(ROOT)}` (a = 0, the same seeds): the upturn "
                  "of the plateau speed as `rodfall.analysis.claims.speed_upturns` finds it "
                  "(z: the rise in combined standard errors), and where trapping sets in.", "",
                  size_findings(size), ""]
    else:
        parts += ["Not run yet: no committed export.", ""]
    args.out.write_text("\n".join(parts))
    written = figures(args.lattice if args.lattice.exists() else None, size, args.poisson)
    print(f"wrote {args.out}" + "".join(f", {p}" for p in written))


if __name__ == "__main__":
    main()
