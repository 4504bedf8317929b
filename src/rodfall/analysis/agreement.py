"""Two campaigns of the same grid compared condition by condition (e.g. fast vs exact).

Each observable of a summary table (:meth:`rodfall.sweep.Campaign.summary`) is compared by
the difference in combined standard errors, ``z = (b - a) / sqrt(se_a^2 + se_b^2)``:
the plateau speed, ``tau_rot``, the trapped fraction (two-proportion z with the pooled
fraction) and the mean trapping distance. Where the two campaigns share seeds (``paper``
and ``paper-fast``), their start states are the same but their trajectories are not
beyond the first contacts, and the z above treat the two ensembles as independent
samples. They share each seed's obstacle field, though, which the rod crosses many times
in a periodic box: whether a run traps depends on its field, so the two methods'
outcomes are correlated seed by seed, and the unpaired z of the trapped fraction is
conservative there. :func:`paired_trapping`, :func:`paired_test` and
:func:`pooled_paired` (McNemar's test: of the seeds that trap in one campaign only, how
many in each) use the pairing.

The plateau rule takes each ensemble's speed at its own time (the latest at which 70% of
its runs are untrapped), and ``vbar_y(t)`` still grows there (Fig. 3): two ensembles whose
untrapped rods fall alike, but whose trapping differs by a few runs, can take their
plateaus at times ten times apart and differ in plateau speed by several ``z``.
:func:`common_time_plateau` compares both at the earlier of the two times (the
``plateau_common`` observable), which separates the speed from the trapping.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import pandas as pd

from ._stats import mean_se

#: The compared observables: (name, value column, standard-error column).
OBSERVABLES = (
    ("plateau_speed", "plateau_speed", "plateau_speed_se"),
    ("tau_rot", "tau_rot", "tau_rot_err"),
    ("trapped_fraction", None, None),
    ("trap_distance", "y_trap_mean", "y_trap_se"),
)
#: Observables computed from the runs' records rather than the summaries
#: (:func:`common_time_plateau`); compared like the others where a table has them.
RECORD_OBSERVABLES = ("plateau_common",)
KEYS = ("l", "rho_l2")
#: Axes that also identify a condition when both tables have them.
OPTIONAL_KEYS = ("mu",)


def _z(a: float, sa: float, b: float, sb: float) -> float:
    """``(b - a) / sqrt(sa^2 + sb^2)``; NaN where either side is missing."""
    se = math.hypot(sa, sb)
    if not all(np.isfinite([a, sa, b, sb])) or se == 0.0:
        return math.nan
    return (b - a) / se


def _fraction_z(k_a: int, n_a: int, k_b: int, n_b: int) -> tuple[float, float, float]:
    """Trapped fractions of both sides and their two-proportion z (NaN when both are 0 or 1,
    or a side has no runs)."""
    if n_a == 0 or n_b == 0:
        return math.nan, math.nan, math.nan
    fa, fb = k_a / n_a, k_b / n_b
    pooled = (k_a + k_b) / (n_a + n_b)
    var = pooled * (1.0 - pooled) * (1.0 / n_a + 1.0 / n_b)
    return fa, fb, (fb - fa) / math.sqrt(var) if var > 0 else math.nan


def compare_summaries(a: pd.DataFrame, b: pd.DataFrame) -> pd.DataFrame:
    """One row per condition present in both summary tables ``a`` and ``b``.

    Columns: ``l, rho_l2`` (and ``mu`` when both tables have it), the runs of each, then
    per observable ``<name>_a``, ``<name>_a_se``, ``<name>_b``, ``<name>_b_se`` and
    ``<name>_z`` (``trapped_fraction``: the fractions, their binomial standard errors and
    the two-proportion z with the pooled fraction). ``trap_distance`` is the mean
    trapping distance (positive).
    """
    keys = [*KEYS, *(k for k in OPTIONAL_KEYS if k in a.columns and k in b.columns)]
    merged = a.merge(b, on=keys, suffixes=("_a", "_b"))
    rows = []
    for _, r in merged.iterrows():
        row: dict[str, Any] = {k: r[k] for k in keys}
        row.update({"n_runs_a": int(r["n_runs_a"]), "n_runs_b": int(r["n_runs_b"])})
        for name, value, se in OBSERVABLES:
            if value is None:
                n_a, n_b = int(r["n_runs_a"]), int(r["n_runs_b"])
                fa, fb, z = _fraction_z(int(r["n_trapped_a"]), n_a, int(r["n_trapped_b"]), n_b)
                row.update({f"{name}_a": fa, f"{name}_a_se": _binomial_se(fa, n_a),
                            f"{name}_b": fb, f"{name}_b_se": _binomial_se(fb, n_b),
                            f"{name}_z": z})
                continue
            sign = -1.0 if name == "trap_distance" else 1.0
            va, vb = sign * float(r[f"{value}_a"]), sign * float(r[f"{value}_b"])
            sa, sb = float(r[f"{se}_a"]), float(r[f"{se}_b"])
            row.update({f"{name}_a": va, f"{name}_a_se": sa, f"{name}_b": vb,
                        f"{name}_b_se": sb, f"{name}_z": _z(va, sa, vb, sb)})
        rows.append(row)
    if not rows:  # no condition in common
        return pd.DataFrame(columns=[*keys, "n_runs_a", "n_runs_b"])
    return pd.DataFrame(rows).sort_values([*keys[len(KEYS):], *KEYS], ignore_index=True)


def common_time_plateau(records_a: Sequence[Mapping[str, Any]], t_a: float,
                        records_b: Sequence[Mapping[str, Any]], t_b: float) -> dict[str, float]:
    """Both ensembles' ``-<vbar_y>_untrap`` at the earlier of their plateau times.

    Parameters
    ----------
    records_a, records_b : sequences of run records
        The runs of one condition in each campaign (:func:`~.records.run_record`, with
        ``t_coarse``, ``vbar_y`` and ``t_trap``; full or thinned, see
        :func:`untrapped_speed_at`).
    t_a, t_b : float
        Their plateau times (``t_plateau`` of the summaries), grid times.

    Returns
    -------
    dict
        ``plateau_common_t`` (``min(t_a, t_b)``; at least 70% of both sides are untrapped
        there), ``plateau_common_a, _a_se, _b, _b_se`` (speeds in ``sqrt(g d)``) and
        ``plateau_common_z``; all NaN where either time is.
    """
    name = RECORD_OBSERVABLES[0]
    out = {f"{name}_t": math.nan, f"{name}_a": math.nan, f"{name}_a_se": math.nan,
           f"{name}_b": math.nan, f"{name}_b_se": math.nan, f"{name}_z": math.nan}
    if not (math.isfinite(t_a) and math.isfinite(t_b)) or not records_a or not records_b:
        return out
    t = min(t_a, t_b)
    out[f"{name}_t"] = t
    for side, records in (("a", records_a), ("b", records_b)):
        speeds = np.array([untrapped_speed_at(r, t) for r in records])
        mean, se, _ = mean_se(speeds[:, None])
        out[f"{name}_{side}"], out[f"{name}_{side}_se"] = float(mean[0]), float(se[0])
    out[f"{name}_z"] = _z(out[f"{name}_a"], out[f"{name}_a_se"], out[f"{name}_b"],
                          out[f"{name}_b_se"])
    return out


def untrapped_speed_at(record: Mapping[str, Any], t: float) -> float:
    """``-vbar_y(t)`` of one run, NaN once it is trapped (``t >= t_trap``) or past its end.

    Between the points of a thinned record (an export's log-spaced ``vbar_y``) the
    displacement ``t vbar_y`` is interpolated linearly in ``t``; at a point it is exact.
    """
    times = np.asarray(record["t_coarse"], dtype=float)
    if t >= float(record["t_trap"]) or times.size == 0 or not times[0] <= t <= times[-1]:
        return math.nan
    fall = -np.asarray(record["vbar_y"], dtype=float) * times
    return float(np.interp(t, times, fall)) / t


def compared_observables(table: pd.DataFrame) -> list[str]:
    """The observables ``table`` compares: :data:`OBSERVABLES`, then those of
    :data:`RECORD_OBSERVABLES` it has a ``<name>_z`` column for."""
    return [*(name for name, _, _ in OBSERVABLES),
            *(name for name in RECORD_OBSERVABLES if f"{name}_z" in table.columns)]


def combine_parts(tables: list[pd.DataFrame]) -> pd.DataFrame:
    """The summary tables of the parts of one grid (e.g. an exact campaign run length by
    length) as one table, sorted like :func:`compare_summaries` sorts.

    Raises ``ValueError`` when a condition is twice in the tables (in two parts, or twice
    in one over an axis not in the keys): its runs would be counted twice, or two
    ensembles of it silently mixed.
    """
    if not tables:
        raise ValueError("no summary tables to combine")
    whole = pd.concat(tables, ignore_index=True)
    keys = [*KEYS, *(k for k in OPTIONAL_KEYS if all(k in t.columns for t in tables))]
    twice = whole[whole.duplicated(keys, keep=False)]
    if len(twice):
        where = ", ".join(sorted({"(" + ", ".join(f"{v:g}" for v in row) + ")"
                                  for row in twice[keys].itertuples(index=False)}))
        raise ValueError(f"conditions {'/'.join(keys)} twice in the tables: {where}")
    return whole.sort_values([*keys[len(KEYS):], *KEYS], ignore_index=True)


def _binomial_se(f: float, n: int) -> float:
    return math.sqrt(f * (1 - f) / n) if n > 0 else math.nan


def z_distribution(table: pd.DataFrame, worst: int = 5) -> dict[str, Any]:
    """Per observable: the number of compared conditions, mean and spread of ``z``
    (0 and 1 for two samples of one distribution), the count with ``|z| > 2`` and
    ``> 3``, the ``worst`` conditions by ``|z|`` (with ``mu`` where the table has it),
    and the same per ``l`` (over all ``mu``) and, with several ``mu``, per ``mu``."""
    out: dict[str, Any] = {}
    extra = [k for k in OPTIONAL_KEYS if k in table.columns]
    for name in compared_observables(table):
        col = f"{name}_z"
        if col not in table.columns:  # an empty comparison
            out[name] = {"n": 0, "mean": math.nan, "std": math.nan, "n_above_2": 0,
                         "n_above_3": 0, "worst": [], "by_l": {}}
            continue
        ok = table[np.isfinite(table[col].to_numpy(dtype=float))]
        z = ok[col].to_numpy(dtype=float)
        order = np.argsort(-np.abs(z))[:worst]
        out[name] = {
            "n": int(z.size),
            "mean": float(z.mean()) if z.size else math.nan,
            "std": float(z.std(ddof=1)) if z.size > 1 else math.nan,
            "n_above_2": int(np.sum(np.abs(z) > 2)),
            "n_above_3": int(np.sum(np.abs(z) > 3)),
            "worst": [{**{k: float(ok[k].iloc[i]) for k in (*KEYS, *extra)},
                       "z": float(z[i])} for i in order],
            "by_l": _groups(ok, "l", col),
        }
        if "mu" in extra and ok["mu"].nunique() > 1:
            out[name]["by_mu"] = _groups(ok, "mu", col)
    return out


def _groups(ok: pd.DataFrame, key: str, col: str) -> dict[str, dict[str, float]]:
    return {f"{v:g}": {"n": int(g[col].size), "mean": float(g[col].mean()),
                       "std": float(g[col].std(ddof=1)) if g[col].size > 1 else math.nan,
                       "max_abs": float(g[col].abs().max())}
            for v, g in ok.groupby(key)}


#: The columns :func:`paired_trapping` adds (counts of seeds).
PAIRED_COLUMNS = ("trapped_pairs", "trapped_both", "trapped_a_only", "trapped_b_only")


def paired_trapping(seeds_a: Sequence[int], trapped_a: Sequence[bool], seeds_b: Sequence[int],
                    trapped_b: Sequence[bool]) -> dict[str, int]:
    """Trapping of the runs two campaigns made with the same seeds, counted.

    Parameters
    ----------
    seeds_a, trapped_a : sequences, shape (n_a,)
        Each run's seed and whether it trapped, campaign a.
    seeds_b, trapped_b : sequences, shape (n_b,)
        The same for campaign b.

    Returns
    -------
    dict
        :data:`PAIRED_COLUMNS`: the seeds both ran, of them those trapped in both, in
        a only and in b only.
    """
    a = dict(zip((int(s) for s in seeds_a), (bool(t) for t in trapped_a), strict=True))
    b = dict(zip((int(s) for s in seeds_b), (bool(t) for t in trapped_b), strict=True))
    common = a.keys() & b.keys()
    return {"trapped_pairs": len(common),
            "trapped_both": sum(a[s] and b[s] for s in common),
            "trapped_a_only": sum(a[s] and not b[s] for s in common),
            "trapped_b_only": sum(b[s] and not a[s] for s in common)}


def paired_test(a_only: int, b_only: int) -> tuple[float, float]:
    """McNemar's test of the seeds that trap in one campaign only.

    Returns ``(z, p)``: ``z = (b_only - a_only) / sqrt(a_only + b_only)`` (positive:
    b traps more) and the two-sided exact binomial p-value of ``b_only`` among the
    discordant seeds at probability 1/2 (NaN and 1 when there are none).
    """
    from scipy.stats import binomtest

    n = a_only + b_only
    if n == 0:
        return math.nan, 1.0
    return (b_only - a_only) / math.sqrt(n), float(binomtest(b_only, n).pvalue)


def pooled_paired(table: pd.DataFrame, by: str = "l") -> dict[str, dict[str, Any]]:
    """:func:`paired_test` of the counts summed over the conditions of each value of
    ``by`` (a column of ``table``, which has :data:`PAIRED_COLUMNS`) and over all
    (key ``"all"``): ``conditions``, the summed counts, ``z`` and ``p``."""
    out: dict[str, dict[str, Any]] = {}
    groups = [*((f"{v:g}", g) for v, g in table.groupby(by)), ("all", table)]
    for key, g in groups:
        sums = {c: int(g[c].sum()) for c in PAIRED_COLUMNS}
        z, p = paired_test(sums["trapped_a_only"], sums["trapped_b_only"])
        out[key] = {"conditions": int((g["trapped_pairs"] > 0).sum()), **sums, "z": z, "p": p}
    return out
