"""The tables and figures of docs/scaling.md, generated from the committed exports.

    python validation/scaling/report.py           # writes scaling-tables.md and the figures
    python validation/scaling/report.py --check   # exit 1 if scaling-tables.md is not what
                                                  # the data give (tests/analysis run it)

Sources (found under validation/ or, before the record helper's move, benchmarks/results/):
``paper-exact2.h5`` (the exact paper grid), ``paper-fast.h5`` (the fast one, same seeds) and
``validation/scaling/paper-fast-3T.h5`` (the fast grid at l/d = 1000-10000 run to three
times the paper's T; its section is left out while it is not committed). Every number in
the tables comes from :mod:`rodfall.analysis` (local slopes, stationarity, claims); the
figures from :mod:`rodfall.figures.local_slopes`.
"""

from __future__ import annotations

import argparse
import math
import sys
from functools import cache
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

ROOT = Path(__file__).resolve().parents[2]
HERE = Path(__file__).resolve().parent
TABLES = HERE / "scaling-tables.md"
FIG_T = ROOT / "docs" / "images" / "scaling_local_slopes.png"
FIG_3T = ROOT / "docs" / "images" / "scaling_local_slopes_3T.png"
LONG = (1000.0, 3000.0, 10000.0)
#: The dense branch of the stationarity pooling: rho l^2 at and above the upturn's peak
#: region of the three longest rods (their speeds peak at rho l^2 = 23-73).
DENSE_RHO_L2 = 73.0


def find(name: str) -> Path | None:
    """A committed export by file name: validation/ first, then benchmarks/results/."""
    for base in (ROOT / "validation", ROOT / "benchmarks" / "results"):
        hits = sorted(base.rglob(name)) if base.is_dir() else []
        if hits:
            return hits[0]
    return None


@cache
def campaign(name: str) -> Any:
    from rodfall.sweep import load_campaign

    path = find(name)
    return None if path is None else load_campaign(str(path))


@cache
def stationarity(name: str) -> pd.DataFrame:
    from rodfall.analysis import stationarity_table

    ex = campaign(name)
    return stationarity_table(({"l": c.l, "rho_l2": c.rho_l2, "mu": c.mu}, ex.records(c))
                              for c in ex.conditions())


@cache
def summary(name: str, window: str = "paper") -> pd.DataFrame:
    """The stored summary (the paper's reading, t <= 5000), or with ``window="T"`` its
    plateau columns read by the 70% rule over the whole run (the latest time with 70%
    untrapped, up to T) from the export's thinned records
    (:func:`~rodfall.analysis.stationarity.records_plateau`)."""
    from rodfall.analysis.stationarity import records_plateau

    ex = campaign(name)
    table = ex.summary()
    if window == "paper":
        return table
    for i, row in table.iterrows():
        match = [c for c in ex.conditions() if np.isclose(c.l, row["l"], rtol=1e-9)
                 and np.isclose(c.rho_l2, row["rho_l2"], rtol=1e-9)
                 and np.isclose(c.mu, row["mu"], atol=1e-12)]
        p = records_plateau(ex.records(match[0]))
        table.loc[i, ["plateau_speed", "plateau_speed_se", "t_plateau", "n_plateau"]] = \
            [p.speed, p.se, p.t, p.n]
    return table


def _pm(v: float, se: float, digits: int = 2) -> str:
    if not math.isfinite(v):
        return "–"
    return f"{v:.{digits}f} ± {se:.{digits}f}" if math.isfinite(se) else f"{v:.{digits}f}"


def _claims(name: str, window: str = "paper") -> dict[str, Any]:
    from rodfall.analysis import paper_claims

    return {c.key: c for c in paper_claims(summary(name, window),
                                           stationarity=stationarity(name))}


def _peak(table: pd.DataFrame, l: float) -> tuple[float, float]:
    """rho l^2 and speed of the fastest condition of the rising branch's end (the upturn's
    peak, :func:`~rodfall.analysis.claims.speed_upturns`)."""
    from rodfall.analysis.claims import speed_upturns

    up = speed_upturns(table).get(l)
    if up is None or not up["upturn"].significant:
        return math.nan, math.nan
    row = up["rows"].iloc[up["upturn"].i_peak]
    return float(row["rho_l2"]), float(row["plateau_speed"])


def slopes_table(names: dict[str, str], window: str = "paper") -> list[str]:
    """Per campaign and l/d: the rising branch's straight fit and steepest local slope,
    the dense branch's straight fit, steepest and densest local slope, the peak."""
    from rodfall.analysis.slopes import local_slope_table

    head = ("| campaign | l/d | rising: straight fit | rising: steepest local (at rho l^2) "
            "| dense: straight fit | dense: steepest local (at rho l^2) | dense: densest "
            "local | peak rho l^2 |")
    lines = [head, "|---|---:|---:|---:|---:|---:|---:|---:|"]
    for label, name in names.items():
        claims = _claims(name, window)
        table = summary(name, window)
        local = local_slope_table(table, stationarity=stationarity(name))
        for l in sorted(table["l"].unique()):
            if l < 30:
                continue
            key = f"{l:g}"
            inter = claims["speed_intermediate"].detail.get("per_length", {}).get(key, {})
            dense = claims["speed_dense"].detail.get("per_length", {}).get(key, {})
            il = claims["speed_intermediate_local"].detail.get("per_length", {}).get(key)
            dl = claims["speed_dense_local"].detail.get("per_length", {}).get(key)
            last = local[local["l"] == l].iloc[-1]
            flag = "" if bool(last["stationary"]) else " ◦"
            rise = (f"{_pm(il['slope'], il['se'])} ({il['rho_l2_mid']:.3g})" if il else "–")
            steep = (f"{_pm(dl['slope'], dl['se'])} ({dl['rho_l2_mid']:.3g})" if dl else "–")
            lines.append(
                f"| {label} | {key} | {_pm(inter.get('slope', math.nan), inter.get('se', 0))} "
                f"| {rise} | {_pm(dense.get('slope', math.nan), dense.get('se', 0))} | "
                f"{steep} | {_pm(last['slope'], last['slope_se'])}{flag} | "
                f"{_g(_peak(table, l)[0])} |")
    return lines


def pooled_rise(st: pd.DataFrame, l: float) -> tuple[float, float, int]:
    """Mean relative rise over the dense conditions (rho l^2 >= DENSE_RHO_L2) of ``l``
    and its standard error (independent conditions: sqrt(sum se^2) / n)."""
    rows = st[(st["l"] == l) & (st["rho_l2"] >= DENSE_RHO_L2)
              & (st["stationary"] != "not measured")]
    if rows.empty:
        return math.nan, math.nan, 0
    n = len(rows)
    return (float(rows["rise"].mean()), float(np.sqrt((rows["rise_se"] ** 2).sum()) / n), n)


def stationarity_tables(names: dict[str, str]) -> list[str]:
    lines = ["| campaign | l/d | T/2 → T | conditions flagged | pooled rise, rho l^2 >= "
             f"{DENSE_RHO_L2:g} (conditions) |", "|---|---:|---:|---:|---:|"]
    flagged: list[str] = []
    for label, name in names.items():
        st = stationarity(name)
        for l in LONG:
            rows = st[st["l"] == l]
            if rows.empty:
                continue
            bad = rows[~rows["stationary"].isin(["yes", "not measured"])]
            measured = int((rows["stationary"] != "not measured").sum())
            mean, se, n = pooled_rise(st, l)
            t_half, t_end = float(rows["t_half"].iloc[0]), float(rows["t_end"].iloc[0])
            lines.append(f"| {label} | {l:g} | {t_half:g} → {t_end:g} | {len(bad)} of "
                         f"{measured} | {mean:+.1%} ± {se:.1%} ({n}) |")
            for r in bad.itertuples():
                flagged.append(f"| {label} | {l:g} | {r.rho_l2:.3g} | {r.n_stationarity} | "
                               f"{r.speed_half:.4g} → {r.speed_end:.4g} | "
                               f"{r.speed_late:.4g} | {r.rise:+.1%} ± {r.rise_se:.1%} | "
                               f"{r.rise_z:+.1f} |")
    lines += ["", "Conditions flagged (cumulative speed at T/2 and T over the runs "
              "untrapped through T; the second half's own speed; the rise in paired SE):", "",
              "| campaign | l/d | rho l^2 | runs | v(T/2) → v(T) | v over (T/2, T] | rise | z |",
              "|---|---:|---:|---:|---:|---:|---:|---:|", *flagged]
    return lines


def three_t_table(paper: str, long: str) -> list[str]:
    """Per l/d and dense condition: the paper-T plateau (paper-fast), the 3T campaign's
    own reading at the paper's rule (an independent ensemble) and at its whole window."""
    p, own, whole = summary(paper), summary(long), summary(long, "T")
    lines = ["| l/d | rho l^2 | paper-fast, t <= 5000 | 3T runs, t <= 5000 | 3T runs, "
             "t <= 3T | ratio 3T / paper |", "|---:|---:|---:|---:|---:|---:|"]
    for l in LONG:
        for rho in sorted(whole.loc[whole["l"] == l, "rho_l2"]):
            if rho < 20:
                continue
            pick = [t[(t["l"] == l) & np.isclose(t["rho_l2"], rho, rtol=1e-9)] for t in
                    (p, own, whole)]
            if any(x.empty for x in pick):
                continue
            a, b, c = (x.iloc[0] for x in pick)
            ratio = c["plateau_speed"] / a["plateau_speed"]
            a_v, b_v, c_v = (_pm(x["plateau_speed"], x["plateau_speed_se"], 1)
                             for x in (a, b, c))
            lines.append(f"| {l:g} | {rho:.3g} | {a_v} | {b_v} | {c_v} (t = "
                         f"{c['t_plateau']:g}) | {ratio:.2f} |")
    return lines


def _g(v: float) -> str:
    return f"{v:.3g}" if math.isfinite(v) else "– (no upturn)"


def _z(v: float, se: float, target: float) -> float:
    return (v - target) / se if se > 0 else math.nan


def _per_l(claim: Any, key: str = "per_length") -> dict[str, dict[str, Any]]:
    return dict(claim.detail.get(key, {}))


def findings(name: str, label: str, window: str = "paper") -> list[str]:
    """The page's statements, with their numbers, for one campaign."""
    c = _claims(name, window)
    table = summary(name, window)
    out = []
    inter, inter_l = c["speed_intermediate"], c["speed_intermediate_local"]
    fits = _per_l(inter)
    locs = _per_l(inter_l)
    if not locs:
        out.append(f"- **Rising branch ({label})**: no upturn in these conditions.")
    else:
        longest = max(locs, key=float)
        best = locs[longest]
        out.append(
            f"- **Rising branch ({label})**: the straight fit over every length gives "
            f"{inter.measured} ({inter.verdict}); one l/d at a time it is "
            + ", ".join(f"{_pm(d['slope'], d['se'])} (l/d = {l})" for l, d in fits.items())
            + ". The steepest local slope is "
            + ", ".join(f"{_pm(d['slope'], d['se'])} ({l})" for l, d in locs.items())
            + f": at l/d = {longest}, {_z(best['slope'], best['se'], 1.0):+.1f} SE from 1.")
    dense, dense_l = c["speed_dense"], c["speed_dense_local"]
    fits = _per_l(dense)
    long_z = [abs(_z(d["slope"], d["se"], -0.5)) for l, d in fits.items() if float(l) >= 1000]
    ends = [(d["slopes"][0], d["slopes"][-1]) for l, d in _per_l(dense_l).items()
            if float(l) >= 1000]
    first, last = (float(np.mean([e[i] for e in ends])) if ends else math.nan
                   for i in (0, 1))
    out.append(
        f"- **Dense branch ({label})**: the straight fit over every length gives "
        f"{dense.measured} ({dense.verdict}); one l/d at a time it is "
        + ", ".join(f"{_pm(d['slope'], d['se'])} ({l})" for l, d in fits.items())
        + (f", within {max(long_z):.1f} SE of -1/2 for every l/d >= 1000" if long_z else "")
        + f". Its local slopes (l/d >= 1000, mean over the lengths) go from {first:.2f} "
          f"at the start of that range to {last:.2f} at its densest pair: "
        + ("steeper with density, not a constant slope." if last < first - 0.2 else
           "about constant."))
    peaks = {l: _peak(table, l)[0] for l in sorted(table["l"].unique()) if l >= 100}
    xd = {l: r * l ** (-1 / 3) for l, r in peaks.items() if math.isfinite(r)}
    out.append(
        f"- **Crossover and onset ({label})**: the speed peaks at rho l^2 = "
        + ", ".join(f"{_g(r)} ({l:g})" for l, r in peaks.items())
        + ", i.e. at rho d^(1/3) l^(5/3) = "
        + ", ".join(f"{x:.2g}" for x in xd.values())
        + f"; the claims table's crossover: {c['speed_crossover'].measured} "
          f"({c['speed_crossover'].verdict}); onset: {c['upturn_onset'].measured} "
          f"({c['upturn_onset'].verdict}).")
    st = c.get("speed_stationary")
    if st is not None:
        pooled = ", ".join(f"{m:+.1%} ± {e:.1%} ({l:g})" for l in LONG
                           for m, e, n in [pooled_rise(stationarity(name), l)] if n)
        out.append(f"- **Stationarity ({label})**: {st.measured}. Pooled over rho l^2 >= "
                   f"{DENSE_RHO_L2:g}, the cumulative speed rises from T/2 to T by {pooled}.")
    return out


def longer_window(paper: str, long: str) -> list[str]:
    """How the dense slope, the peak and the dense speeds move from the paper's T to 3T."""
    c_t, c_3t = _claims(paper), _claims(long, "T")
    s_t, s_3t = summary(paper), summary(long, "T")
    d_t, d_3t = _per_l(c_t["speed_dense"]), _per_l(c_3t["speed_dense"])
    l_t, l_3t = _per_l(c_t["speed_dense_local"]), _per_l(c_3t["speed_dense_local"])
    ls = [f"{l:g}" for l in LONG if f"{l:g}" in d_3t and f"{l:g}" in d_t]
    fits = "; ".join(f"{l}: {_pm(d_t[l]['slope'], d_t[l]['se'])} → "
                     f"{_pm(d_3t[l]['slope'], d_3t[l]['se'])}" for l in ls)
    last = "; ".join(f"{l}: {l_t[l]['slopes'][-1]:.2f} → {l_3t[l]['slopes'][-1]:.2f}"
                     for l in ls if l in l_t and l in l_3t)
    peaks = "; ".join(f"{l:g}: {_g(_peak(s_t, l)[0])} → {_g(_peak(s_3t, l)[0])}" for l in LONG)
    ratios = []
    for l in LONG:
        a = s_t[(s_t["l"] == l) & (s_t["rho_l2"] >= DENSE_RHO_L2)].set_index("rho_l2")
        b = s_3t[(s_3t["l"] == l) & (s_3t["rho_l2"] >= DENSE_RHO_L2)].set_index("rho_l2")
        common = a.index.intersection(b.index)
        if len(common):
            r = b.loc[common, "plateau_speed"] / a.loc[common, "plateau_speed"]
            ratios.append(f"{l:g}: ×{float(np.median(r)):.2f} ({len(common)} conditions)")
    r_t, r_3t = _per_l(c_t["speed_intermediate_local"]), _per_l(c_3t["speed_intermediate_local"])
    steep = "; ".join(
        f"{l:g}: {_pm(r_t[k]['slope'], r_t[k]['se'])} at {r_t[k]['rho_l2_mid']:.3g} → "
        f"{_pm(r_3t[k]['slope'], r_3t[k]['se'])} at {r_3t[k]['rho_l2_mid']:.3g}"
        for l in LONG if (k := f"{l:g}") in r_t and k in r_3t)
    st = c_3t.get("speed_stationary")
    return [
        f"- **Paper's T → 3 x T (fast)**: the dense straight fit per l/d goes {fits}; the "
        f"densest local slope {last}. The steepest local slope of the rising branch (at "
        f"rho l^2) {steep or '– (no rising branch at 3T yet)'}. The speed peaks at "
        f"rho l^2 = {peaks}. The dense speeds "
        f"(rho l^2 >= {DENSE_RHO_L2:g}, median ratio of the plateau read over the whole 3T "
        f"window to the paper's reading) change by {'; '.join(ratios)}."
        + (f" Over the 3T window: {st.measured}." if st is not None else "")]


def render() -> str:
    """The whole of scaling-tables.md."""
    src = {"exact": "paper-exact2.h5", "fast": "paper-fast.h5"}
    out = ["<!-- written by validation/scaling/report.py from the committed exports; "
           "do not edit -->", "",
           "### What the data say", "",
           *findings("paper-exact2.h5", "exact, paper's T"),
           *findings("paper-fast.h5", "fast, paper's T"),
           *(findings("paper-fast-3T.h5", "fast, 3 x the paper's T", "T")
             + longer_window("paper-fast.h5", "paper-fast-3T.h5")
             if find("paper-fast-3T.h5") is not None else []), "",
           "### Local slopes at the paper's T", "",
           "Straight fits per l/d (the claims table's `speed_intermediate`, `speed_dense` "
           "ranges, one l/d at a time) beside the local slopes between neighbouring "
           "densities (`speed_intermediate_local`, `speed_dense_local`); "
           "◦: an end of that slope not stationary.", "",
           *slopes_table(src), "",
           "### Stationarity at the paper's T", "",
           *stationarity_tables(src), ""]
    if find("paper-fast-3T.h5") is not None:
        out += ["### Three times the paper's T (fast)", "",
                "The figure of these local slopes beside the paper's T is above the tables "
                "(docs/images/scaling_local_slopes_3T.png).", "",
                "Local slopes with the plateau read over the whole window (the 70% rule "
                "up to T = 3 x the paper's):", "",
                *slopes_table({"fast 3T": "paper-fast-3T.h5"}, window="T"), "",
                "Stationarity over the 3T window:", "",
                *stationarity_tables({"fast 3T": "paper-fast-3T.h5"}), "",
                "Dense plateau speeds at both T:", "",
                *three_t_table("paper-fast.h5", "paper-fast-3T.h5"), ""]
    else:
        out += ["### Three times the paper's T (fast)", "",
                "(validation/scaling/paper-fast-3T.h5 is not committed yet.)", ""]
    return "\n".join(out)


def figures() -> list[Path]:
    """The local-slope figures at the paper's T (exact grid, l/d >= 100) and, with the 3T
    export, paper T (paper-fast) against 3T for l/d = 1000-10000."""
    from rodfall.analysis.slopes import local_slope_table
    from rodfall.figures import local_slopes, style

    def tables(name: str, window: str = "paper", min_l: float = 100.0) -> tuple[Any, Any]:
        s = summary(name, window)
        s = s[s["l"] >= min_l]
        return (local_slope_table(s, stationarity=stationarity(name)),
                local_slope_table(s, "tau_rot", "tau_rot_err", None))

    written = []
    fig, _ = local_slopes.draw(*tables("paper-exact2.h5"))
    written.append(style.save_figure(fig, FIG_T, provenance=campaign(
        "paper-exact2.h5").provenance()))
    if find("paper-fast-3T.h5") is not None:
        fast = tables("paper-fast.h5", min_l=1000.0)
        fig, _ = local_slopes.draw(*fast, compare=tables("paper-fast-3T.h5", "T", 1000.0),
                                   labels=("paper's T", "3 x the paper's T"))
        written.append(style.save_figure(fig, FIG_3T, provenance=campaign(
            "paper-fast-3T.h5").provenance()))
    return written


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true",
                        help="compare scaling-tables.md with the data; write nothing")
    args = parser.parse_args(argv)
    text = render()
    if args.check:
        same = TABLES.is_file() and TABLES.read_text(encoding="utf-8") == text
        if not same:
            print(f"{TABLES.relative_to(ROOT)} differs from what the data give: run "
                  f"python validation/scaling/report.py", file=sys.stderr)
        return 0 if same else 1
    TABLES.write_text(text, encoding="utf-8")
    print(f"wrote {TABLES.relative_to(ROOT)}")
    for path in figures():
        print(f"wrote {path.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
