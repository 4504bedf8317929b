"""Two campaigns of one grid compared condition by condition (fast vs exact).

Run: ``.venv/bin/python benchmarks/compare_campaigns.py A [A ...] B [--names exact fast]
[--json validation/paper/fast_vs_exact_paper.json] [--figure docs/images/x.png]``,
with ``A`` and ``B`` campaign directories or exports (``rodfall sweep export``); several
``A`` are parts of one grid (e.g. the exact friction grid, run length by length), whose
summaries are combined (a condition in two parts is an error). Prints
per observable (plateau speed, ``tau_rot``, trapped fraction, mean trapping distance, and the
plateau speeds of both at the earlier of their two plateau times: ``plateau_common``)
the distribution of ``z`` (the difference in combined standard errors: mean and spread,
which are 0 and 1 for two samples of one distribution), the conditions with ``|z| > 3``,
and the same per ``l``; then the trapping paired by seed (campaigns sharing seeds share
each run's obstacle field: McNemar's test of the seeds that trap in one campaign only,
pooled per ``l``, per ``mu`` and over all); writes the per-condition table and the
distribution as JSON and draws :mod:`rodfall.figures.agreement`.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import numpy as np
import pandas as pd

from rodfall.analysis.agreement import (
    PAIRED_COLUMNS,
    combine_parts,
    common_time_plateau,
    compare_summaries,
    compared_observables,
    paired_test,
    paired_trapping,
    pooled_paired,
    z_distribution,
)
from rodfall.figures import agreement, style
from rodfall.sweep import load_campaign


def _clean(value: object) -> object:
    if isinstance(value, float | np.floating):
        return None if not math.isfinite(float(value)) else float(value)
    if isinstance(value, np.integer):
        return int(value)
    return value


def _where(worst: dict, with_mu: bool) -> str:
    """``l, rho_l2`` of a condition (and ``mu`` where the comparison has several)."""
    return f"{worst['l']:g}, {worst['rho_l2']:.3g}" + (f", mu {worst['mu']:g}" if with_mu else "")


def _add_from_records(table: pd.DataFrame, parts: list, other) -> pd.DataFrame:
    """``table`` with, per condition, :data:`PAIRED_COLUMNS` and ``trapped_paired_z, _p``
    (from the runs' seeds and trapping outcomes) and the ``plateau_common_*`` columns of
    :func:`common_time_plateau` (from their ``vbar_y``)."""
    def by_key(campaign) -> dict:
        return {(c.l, c.rho_l2, c.mu): (campaign, c) for c in campaign.conditions()}

    in_a = {k: v for part in parts for k, v in by_key(part).items()}
    in_b = by_key(other)
    rows = []
    for r in table.to_dict("records"):
        key = (r["l"], r["rho_l2"], r.get("mu", 0.0))
        rec_a = in_a[key][0].records(in_a[key][1])
        rec_b = in_b[key][0].records(in_b[key][1])
        counts = paired_trapping([x["seed"] for x in rec_a], [x["trapped"] for x in rec_a],
                                 [x["seed"] for x in rec_b], [x["trapped"] for x in rec_b])
        z, p = paired_test(counts["trapped_a_only"], counts["trapped_b_only"])
        common = common_time_plateau(rec_a, float(r["t_plateau_a"]), rec_b,
                                     float(r["t_plateau_b"]))
        rows.append({**counts, "trapped_paired_z": z, "trapped_paired_p": p, **common})
    columns = [*PAIRED_COLUMNS, "trapped_paired_z", "trapped_paired_p",
               *common_time_plateau([], math.nan, [], math.nan)]
    return pd.concat([table, pd.DataFrame(rows, columns=columns, index=table.index)], axis=1)


def _paired_cell(g: dict) -> str:
    if not g or not g["conditions"]:
        return "-"
    return f"{g['trapped_a_only']} / {g['trapped_b_only']} (p {g['p']:.2g})"


def _markdown(dist: dict, paired: dict | None = None,
              names: tuple[str, str] = ("a", "b")) -> str:
    """The z distribution per observable by ``l`` and over all: ``mean ± spread (n)``,
    and the largest ``|z|``; with ``paired``, the seeds trapped in a only / b only and
    McNemar's p."""
    observables = [name for name in dist if name != "trapped_paired"]
    lengths = sorted({float(v) for name in observables for v in dist[name]["by_l"]})

    def cell(g: dict) -> str:
        if not g.get("n"):
            return "-"
        spread = f"{g['std']:.2f}" if math.isfinite(g["std"]) else "-"
        top = g["max_abs"] if "max_abs" in g else max((abs(w["z"]) for w in g["worst"]),
                                                       default=math.nan)
        return f"{g['mean']:+.2f} ± {spread} ({g['n']}; max {top:.1f})"

    extra = [f"trapped, paired: {names[0]} only / {names[1]} only (McNemar p)"] if paired \
        else []
    lines = ["| l/d | " + " | ".join([*observables, *extra]) + " |",
             "|---" * (len(observables) + len(extra) + 1) + "|"]
    for l in lengths:
        more = [_paired_cell(paired["by_l"].get(f"{l:g}", {}))] if paired else []
        lines.append(f"| {l:g} | " + " | ".join([*(cell(dist[n]["by_l"].get(f"{l:g}", {}))
                                                   for n in observables), *more]) + " |")
    more = [_paired_cell(paired["all"])] if paired else []
    lines.append("| all | " + " | ".join([*(cell(dist[n]) for n in observables), *more]) + " |")
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("a", type=Path, nargs="+", help="campaign A, or the parts of its grid")
    ap.add_argument("b", type=Path)
    ap.add_argument("--names", nargs=2, default=("exact", "fast"))
    ap.add_argument("--json", type=Path)
    ap.add_argument("--figure", type=Path)
    ap.add_argument("--markdown", action="store_true",
                    help="also print the z distribution by l/d as a Markdown table")
    args = ap.parse_args()
    parts = [load_campaign(p) for p in args.a]
    other = load_campaign(args.b)
    camps = [*parts, other]
    summary_a, summary_b = combine_parts([c.summary() for c in parts]), other.summary()
    table = compare_summaries(summary_a, summary_b)
    keys = ["l", "rho_l2", *(["mu"] if "mu" in table.columns else [])]
    table = table.merge(summary_a[[*keys, "t_plateau"]], on=keys).merge(
        summary_b[[*keys, "t_plateau"]], on=keys, suffixes=("_a", "_b"))
    table = _add_from_records(table, parts, other)
    dist = z_distribution(table)
    paired = {"by_l": pooled_paired(table, "l")}
    if "mu" in table.columns and table["mu"].nunique() > 1:
        paired["by_mu"] = pooled_paired(table, "mu")
    paired["all"] = paired["by_l"].pop("all")
    paired.get("by_mu", {}).pop("all", None)
    dist["trapped_paired"] = paired
    print(f"{args.names[1]} vs {args.names[0]}: {len(table)} common conditions")
    for name in compared_observables(table):
        d = dist[name]
        print(f"{name:17s} n = {d['n']:3d}  z = {d['mean']:+.2f} +- {d['std']:.2f}  "
              f"|z|>2: {d['n_above_2']:2d}  |z|>3: {d['n_above_3']:2d}  worst: "
              + ", ".join(f"({_where(w, 'by_mu' in d)}) {w['z']:+.1f}" for w in d["worst"][:3]))
        for key in ("l", "mu"):
            if f"by_{key}" in d:
                groups = (f"{v}: {g['mean']:+.2f}+-{g['std']:.2f} (max {g['max_abs']:.1f})"
                          for v, g in d[f"by_{key}"].items())
                print(f"    by {key}: " + "  ".join(groups))
    a_name, b_name = args.names
    g = paired["all"]
    print(f"trapped, paired by seed: {g['trapped_pairs']} pairs in {g['conditions']} "
          f"conditions; {g['trapped_both']} trapped in both, {g['trapped_a_only']} {a_name} "
          f"only, {g['trapped_b_only']} {b_name} only: z = {g['z']:+.2f}, McNemar p = "
          f"{g['p']:.3g}")
    for key in ("by_l", "by_mu"):
        if key in paired:
            print(f"    {key.replace('_', ' ')}: " + "  ".join(
                f"{v}: {x['trapped_a_only']}/{x['trapped_b_only']} (p {x['p']:.2g})"
                for v, x in paired[key].items() if x["conditions"]))
    if args.markdown:
        print(_markdown(dist, paired, tuple(args.names)))
    if args.json:
        provenance = [c.provenance() for c in camps]
        a = str(args.a[0]) if len(args.a) == 1 else [str(p) for p in args.a]
        doc = {"a": a, "b": str(args.b), "names": list(args.names),
               "provenance": provenance, "distribution": dist,
               "conditions": [{k: _clean(v) for k, v in row.items()}
                              for row in table.to_dict("records")]}
        args.json.write_text(json.dumps(doc, indent=1, default=_clean) + "\n")
        print(f"wrote {args.json}")
    if args.figure:
        fig, _ = agreement.draw(table, names=tuple(args.names))
        style.save_figure(fig, args.figure, provenance={
            "source": f"{args.names[1]} ({args.b.name}) vs {args.names[0]} "
                      f"({' + '.join(p.name for p in args.a)})",
            "campaigns": [c.provenance() for c in camps]})
        print(f"wrote {args.figure}")


if __name__ == "__main__":
    main()
