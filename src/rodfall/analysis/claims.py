"""The paper's claims, measured on a campaign's summary table with standard errors.

:func:`paper_claims` returns one :class:`Claim` per statement of the paper that the
summary table can test (Figs. 3-6): the measured value with its standard error, the
points used and why, and a verdict. Conventions (all stated in each row):

- exponents are common slopes of ``ln y`` on ``ln x`` with one amplitude per ``l/d``
  (:func:`~.fits.loglog_fit`), weighted by the per-condition standard errors of the
  summary (``plateau_speed_se``, ``tau_rot_err``, ``y_trap_se``), errors scaled by the
  Birge ratio when the scatter exceeds them; a slope *agrees* when it lies within
  :data:`Z_AGREE` standard errors of the paper's;
- crossovers are read where the speed turns (:func:`~.fits.upturn`, the largest rise of
  each ``l/d``'s speed along ``rho l^2`` that exceeds ``UPTURN_Z`` combined standard
  errors); a crossover "near 1" *agrees* within a factor :data:`CROSSOVER_FACTOR`;
- conditions without a value, a standard error or :data:`~.fits.MIN_RUNS` untrapped
  runs are left out and counted in the row's notes;
- beside each straight fit (row ``key``), its local slopes (row ``key_local``,
  :func:`~.scaling.local_slopes` between neighbouring densities of each ``l/d`` inside the
  same range): per ``l/d`` the steepest in the direction of the paper's guide (the largest
  for a positive guide, the most negative for a negative one), with its standard error and
  its ``rho l^2`` midpoint; the row's value is that of the longest rod. The steepest of
  several noisy slopes is biased away from zero (by about one SE for eight slopes);
- with a ``stationarity`` table (:func:`~.stationarity.stationarity_table`), the
  conditions whose cumulative speed still rises (or falls) from ``T/2`` to ``T`` beyond
  :data:`~.stationarity.STATIONARY_Z` SE are named in the notes of every speed row whose
  range holds them, and row ``speed_stationary`` counts them;
- with the contact's record in the summary (``n_left_domain``, ``max_overlap``: campaigns
  run since runs record it), row ``contact_domain`` counts the conditions where a run left
  the soft contact's domain (an overlap past ``d/4``) or came near it (past
  :data:`NEAR_GUARD`), and the speed rows name the conditions where runs left.

Units ``d = g = 1`` (the campaigns'); the table's ``rho = rho_l2 / l^2``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from typing import Any, cast

import numpy as np
import pandas as pd

from . import scaling
from .fits import MIN_RUNS, UPTURN_Z, loglog_fit, power_law_exponents, upturn, usable
from .stationarity import STATIONARY_Z

__all__ = ["CROSSOVER_FACTOR", "DENSE_MIN", "DILUTE_MAX", "NEAR_GUARD", "Z_AGREE", "Claim",
           "domain_claim", "friction_claims", "local_slope_claim", "paper_claims",
           "speed_upturns", "stationarity_claim", "trap_length_claim"]

#: A slope agrees with the paper's when within this many standard errors of it.
Z_AGREE = 2.0
#: A crossover "near 1" agrees when within this factor of 1.
CROSSOVER_FACTOR = 3.0
#: Fig. 6's speed-ups use conditions where at least this fraction of runs stays untrapped.
FRICTION_MIN_UNTRAPPED = 0.5
#: Dilute fits use ``rho l^2 <= DILUTE_MAX``: half the onset of the upturn at ~1.
DILUTE_MAX = 0.5
#: Dense fits use ``rho d^(1/3) l^(5/3) >= DENSE_MIN``: a factor 3 past the crossover.
DENSE_MIN = 3.0
#: An overlap past this (in d) came near the domain's guard d/4: a head-on impact overlaps
#: by about ``v sqrt(m/k)``, linear in the impact speed, so such a contact is one impact
#: 25% faster away from leaving the domain.
NEAR_GUARD = 0.2
#: Intermediate ``tau_rot`` fits start at ``rho l^2 = INTERMEDIATE_MIN``, twice the onset.
INTERMEDIATE_MIN = 2.0


@dataclass
class Claim:
    """One row of the claims table.

    ``value`` and ``se`` are the measured number and its standard error (NaN when not
    measured); ``expected`` the paper's number (NaN for qualitative claims), ``z`` their
    difference in standard errors; ``verdict`` is ``"agrees"``, ``"differs"`` or
    ``"not measured"``; ``measured`` is the value as shown in the table (with the
    lengths it rests on); ``notes`` say which conditions were left out.
    """

    key: str
    figure: str
    claim: str
    paper: str
    fit_range: str
    measured: str
    value: float
    se: float
    expected: float
    n_points: int
    verdict: str
    criterion: str
    notes: list[str] = field(default_factory=list)
    detail: dict[str, Any] = field(default_factory=dict)

    @property
    def z(self) -> float:
        """``(value - expected) / se`` for the claims judged in standard errors (NaN for
        those judged by a factor or qualitatively)."""
        if not (self.criterion.startswith("|measured") and math.isfinite(self.expected)
                and math.isfinite(self.value) and self.se > 0):
            return math.nan
        return (self.value - self.expected) / self.se

    def to_dict(self) -> dict[str, Any]:
        """JSON-able form (NaN as None)."""
        out = asdict(self)
        out["z"] = self.z

        def clean(v: Any) -> Any:
            if isinstance(v, float) and not math.isfinite(v):
                return None
            if isinstance(v, dict):
                return {str(k): clean(x) for k, x in v.items()}
            if isinstance(v, list | tuple):
                return [clean(x) for x in v]
            if isinstance(v, np.generic):
                return clean(v.item())
            return v

        return cast("dict[str, Any]", clean(out))


def _lengths(ls: Sequence[float]) -> str:
    return ", ".join(f"{l:g}" for l in sorted(ls)) or "none"


def _rows(summary: pd.DataFrame, mu: float = 0.0) -> pd.DataFrame:
    """Rows of one ``mu`` with ``rho`` and the paper's abscissae added, sorted."""
    table = summary.copy()
    if "mu" in table.columns:
        table = table[np.isclose(table["mu"].to_numpy(dtype=float), mu, atol=1e-12)]
    table = table.sort_values(["l", "rho_l2"]).reset_index(drop=True)
    table["rho"] = table["rho_l2"] / table["l"] ** 2
    table["x_dense"] = scaling.rho_d13_l53(table["rho"], table["l"])
    return table


def _fit_rows(table: pd.DataFrame, value: str, se: str, window: np.ndarray,
              count: str | None) -> tuple[pd.DataFrame, list[str]]:
    rows = table[np.asarray(window, dtype=bool)]
    ok, notes = usable(rows, value, se, MIN_RUNS, count)
    return rows[ok], [f"left out in range: {note}" for note in notes]


def _slope_claim(key: str, figure: str, claim: str, expected: float, table: pd.DataFrame,
                 value: str, se: str, x: str, window: np.ndarray, fit_range: str,
                 count: str | None = None) -> Claim:
    rows, left = _fit_rows(table, value, se, window, count)
    sizes = rows.groupby("l")["l"].transform("size")
    single = rows[sizes < 2]
    rows = rows[sizes >= 2]
    if len(single):
        left.append(f"l/d = {_lengths(single['l'].unique())} with a single point in range")
    criterion = f"|measured - paper| <= {Z_AGREE:g} SE"
    if rows.empty:
        return Claim(key, figure, claim, f"{expected:g}", fit_range, "no points",
                     math.nan, math.nan, expected, 0, "not measured", criterion, left)
    fit = loglog_fit(rows[x], rows[value], rows[se], groups=rows["l"])
    per_l = {}
    for l, part in rows.groupby("l"):
        one = loglog_fit(part[x], part[value], part[se])
        per_l[f"{l:g}"] = {"slope": one.slope, "se": one.se, "n": one.n}
    ls = rows["l"].unique()
    measured = (f"{fit.slope:.3f} ± {fit.se:.3f} ({fit.n} points, l/d = {_lengths(ls)}; "
                f"chi2/dof {fit.chi2_dof:.2g})")
    verdict = ("not measured" if not math.isfinite(fit.slope) else
               "agrees" if abs(fit.slope - expected) <= Z_AGREE * fit.se else "differs")
    return Claim(key, figure, claim, f"{expected:g}", fit_range, measured, fit.slope, fit.se,
                 expected, fit.n, verdict, criterion, left,
                 {"per_length": per_l, "chi2_dof": fit.chi2_dof, "se_stat": fit.se_stat,
                  "x_range": [fit.x_min, fit.x_max]})


def local_slope_claim(straight: Claim, table: pd.DataFrame, value: str, se: str,
                      window: np.ndarray, count: str | None = None) -> Claim:
    """The local-slope companion (key ``straight.key + "_local"``) of a straight-fit row.

    Within each ``l/d``, :func:`~.scaling.local_slopes` of ``value`` against ``rho l^2``
    between neighbouring usable conditions inside ``window`` (the straight fit's points);
    the steepest in the direction of the paper's exponent, its SE and ``rho l^2``
    midpoint per ``l/d``; the value and verdict are those of the longest rod with a slope
    (within :data:`Z_AGREE` SE of the paper's). At fixed ``l`` a slope against
    ``rho l^2`` equals one against ``rho d^(1/3) l^(5/3)``: both are ``d ln y / d ln rho``.
    """
    rows, left = _fit_rows(table, value, se, window, count)
    expected = straight.expected
    sign = 1.0 if expected >= 0 else -1.0
    per_l: dict[str, dict[str, Any]] = {}
    for l, part in rows.groupby("l"):
        part = part.sort_values("rho_l2")
        if len(part) < 2:
            continue
        x_mid, slope, slope_se = scaling.local_slopes(part["rho_l2"], part[value], part[se])
        i = int(np.argmax(sign * slope))
        per_l[f"{l:g}"] = {"slope": float(slope[i]), "se": float(slope_se[i]),
                           "rho_l2_mid": float(x_mid[i]), "n_slopes": int(slope.size),
                           "slopes": [float(v) for v in slope],
                           "rho_l2_mids": [float(v) for v in x_mid]}
    which = "largest" if sign > 0 else "most negative"
    fit_range = (f"the {which} slope between neighbouring densities of each l/d, over the "
                 f"points of {straight.key}; value: the longest rod's")
    crit = f"longest rod: |measured - paper| <= {Z_AGREE:g} SE"
    name = straight.claim + " (local slopes)"
    if not per_l:
        return Claim(straight.key + "_local", straight.figure, name, straight.paper,
                     fit_range, "no points", math.nan, math.nan, expected, 0,
                     "not measured", crit, left)
    longest = max(per_l, key=float)
    best = per_l[longest]
    measured = "; ".join(f"{l}: {d['slope']:.2f} ± {d['se']:.2f} at rho l^2 = "
                         f"{d['rho_l2_mid']:.3g}" for l, d in per_l.items())
    agrees = abs(best["slope"] - expected) <= Z_AGREE * best["se"]
    return Claim(straight.key + "_local", straight.figure, name, straight.paper, fit_range,
                 f"l/d {measured}", best["slope"], best["se"], expected,
                 sum(d["n_slopes"] for d in per_l.values()),
                 "agrees" if agrees else "differs", crit, left,
                 {"per_length": per_l, "longest": float(longest)})


def _flag_unsteady(claim: Claim, table: pd.DataFrame, window: np.ndarray,
                   unsteady: pd.DataFrame) -> None:
    """Name in ``claim``'s notes the conditions of ``window`` in ``unsteady``."""
    rows = table[np.asarray(window, dtype=bool)]
    hits = [f"{r.l:g}/{r.rho_l2:.3g}" for r in rows.itertuples()
            if ((np.isclose(unsteady["l"], r.l, rtol=1e-9))
                & np.isclose(unsteady["rho_l2"], r.rho_l2, rtol=1e-9)).any()]
    if hits:
        claim.notes.append(f"not stationary at T (l/d / rho l^2): {', '.join(hits)}")
        claim.detail["not_stationary"] = hits


def stationarity_claim(stationarity: pd.DataFrame, min_l: float = 0.0) -> Claim:
    """Row ``speed_stationary``: how many conditions' cumulative speed still changes
    from ``T/2`` to ``T`` beyond :data:`~.stationarity.STATIONARY_Z` paired SE.

    ``stationarity`` is a :func:`~.stationarity.stationarity_table` (``l``, ``rho_l2``,
    ``rise``, ``rise_z``, ``stationary``); ``min_l``: count lengths from this one up.
    """
    rows = stationarity[stationarity["l"] >= min_l]
    measured = rows[rows["stationary"] != "not measured"]
    bad = measured[measured["stationary"] != "yes"]
    crit = f"no condition's speed changes by more than {STATIONARY_Z:g} paired SE"
    fit_range = ("every condition: runs untrapped through T, cumulative speed at T/2 "
                 "against T" + (f"; l/d >= {min_l:g}" if min_l else ""))
    if measured.empty:
        return Claim("speed_stationary", "3", "the plateau speed is a terminal speed",
                     "assumed", fit_range, "no conditions", math.nan, math.nan, math.nan,
                     0, "not measured", crit)
    top = measured.loc[measured["rise_z"].idxmax()]
    text = (f"{len(bad)} of {len(measured)} conditions not stationary"
            + (" (" + ", ".join(f"{r.l:g}/{r.rho_l2:.3g}: {r.rise:+.0%}"
                                for r in bad.itertuples()) + ")" if len(bad) else "")
            + f"; most significant rise {top['rise']:+.1%} ± {top['rise_se']:.1%} "
              f"({top['rise_z']:.1f} SE) at l/d = {top['l']:g}, rho l^2 = {top['rho_l2']:.3g}")
    return Claim("speed_stationary", "3", "the plateau speed is a terminal speed", "assumed",
                 fit_range, text, float(len(bad)), math.nan, 0.0, len(measured),
                 "agrees" if bad.empty else "differs", crit, [],
                 {"not_stationary": [[float(r.l), float(r.rho_l2), r.stationary]
                                     for r in bad.itertuples()]})


def domain_claim(summary: pd.DataFrame) -> Claim | None:
    """Row ``contact_domain``: the conditions where a run left the soft contact's domain
    (``n_left_domain > 0``) or came near it (``max_overlap > NEAR_GUARD``); None when the
    summary does not record the contact (exports of runs made before runs recorded it)."""
    if "max_overlap" not in summary.columns or not np.isfinite(
            summary["max_overlap"].to_numpy(dtype=float)).any():
        return None
    left = summary[summary["n_left_domain"].fillna(0).to_numpy(dtype=float) > 0]
    near = summary[(summary["max_overlap"].to_numpy(dtype=float) > NEAR_GUARD)
                   & ~summary.index.isin(left.index)]

    def names(rows: pd.DataFrame, frac: bool) -> str:
        return ", ".join(f"{r.l:g}/{r.rho_l2:.3g}"
                         + (f" ({r.frac_left_domain:.0%})" if frac else "")
                         for r in rows.itertuples())

    text = (f"{len(left)} of {len(summary)} conditions with runs that left (l/d / rho l^2, "
            f"fraction of runs){': ' + names(left, True) if len(left) else ''}; "
            f"{len(near)} more with an overlap past {NEAR_GUARD:g} d"
            + (f": {names(near, False)}" if len(near) else ""))
    crit = f"no run's overlap past d/4, none past {NEAR_GUARD:g} d"
    return Claim("contact_domain", "-", "the soft contact stays in its domain (model)",
                 "overlap << d/4", "every condition: the largest overlap of its runs",
                 text, float(len(left)), math.nan, 0.0, len(summary),
                 "agrees" if left.empty and near.empty else "differs", crit, [],
                 {"left": [[float(r.l), float(r.rho_l2), float(r.frac_left_domain)]
                           for r in left.itertuples()],
                  "near": [[float(r.l), float(r.rho_l2)] for r in near.itertuples()]})


def speed_upturns(summary: pd.DataFrame, mu: float = 0.0, min_untrapped: float = 0.0
                  ) -> dict[float, dict[str, Any]]:
    """Per ``l/d``: the :class:`~.fits.Upturn` of its plateau speed along ``rho l^2`` and
    the rows it was read from (usable conditions only, sorted by ``rho l^2``). With
    ``min_untrapped``, only conditions where at least that fraction of the runs never trap
    (``1 - n_trapped / n_runs``) count: the 70% rule takes the plateau of a mostly trapping
    condition early, before the survivors' speed has settled."""
    table = _rows(summary, mu)
    ok, _ = usable(table, "plateau_speed", "plateau_speed_se", MIN_RUNS, "n_plateau")
    if min_untrapped > 0:
        ok &= (table["n_runs"] - table["n_trapped"] >= min_untrapped * table["n_runs"]).to_numpy()
    out = {}
    for l, rows in table[ok].groupby("l"):
        rows = rows.reset_index(drop=True)
        out[float(l)] = {"rows": rows, "upturn": upturn(rows["plateau_speed"],
                                                        rows["plateau_speed_se"])}
    return out


def _geometric(values: Sequence[float], step: float) -> tuple[float, float]:
    """Geometric mean and its standard error as a factor: the scatter of ``log10`` over
    ``sqrt(n)``, at least half the grid step ``step`` (a factor) over ``sqrt(n)``."""
    logs = np.log10(np.asarray(values, dtype=float))
    spread = float(np.std(logs, ddof=1)) if logs.size > 1 else 0.0
    err = max(spread, 0.5 * math.log10(step)) / math.sqrt(logs.size)
    return float(10 ** logs.mean()), float(10**err)


def _grid_step(table: pd.DataFrame) -> float:
    rhos = np.unique(table["rho_l2"].to_numpy(dtype=float))
    return float(np.exp(np.median(np.diff(np.log(rhos))))) if rhos.size > 1 else 10.0


def _upturn_claims(table: pd.DataFrame, ups: dict[float, dict[str, Any]]) -> list[Claim]:
    detail = {f"{l:g}": {"ratio": u["upturn"].ratio, "ratio_se": u["upturn"].ratio_se,
                         "z": u["upturn"].z, "significant": u["upturn"].significant}
              for l, u in ups.items()}
    shown = sorted(l for l, u in ups.items() if u["upturn"].significant)
    long_rods = [l for l in ups if l >= 100]
    crit = (f"every l/d >= 100 rises by more than {UPTURN_Z:g} SE between its dip and peak, "
            f"l/d = 10 does not")
    if not long_rods:
        verdict = "not measured"
    else:
        verdict = ("agrees" if all(ups[l]["upturn"].significant for l in long_rods)
                   and not (10.0 in ups and ups[10.0]["upturn"].significant) else "differs")
    ratios = "; ".join(f"{l:g}: ×{ups[l]['upturn'].ratio:.2f}±{ups[l]['upturn'].ratio_se:.2f}"
                       for l in shown)
    lengths = Claim(
        "upturn_lengths", "3(a)", "the speed rises again with density for long rods",
        "weak at l/d = 30, clear for l/d >= 100", "per l/d, the largest rise of the speed "
        "along rho l^2 (lowest point before, highest after)",
        f"l/d = {_lengths(shown)}" + (f" (speed-up {ratios})" if ratios else ""),
        math.nan, math.nan, math.nan, len(ups), verdict, crit, [],
        {"per_length": detail})
    step = _grid_step(table)
    claims = [lengths]
    for key, figure, claim, col, which, reading in (
            ("upturn_onset", "3(b)", "the upturn sets in when rho l^2 is of order unity",
             "rho_l2", "i_dip", "rho l^2 at the dip"),
            ("speed_crossover", "3(c)", "intermediate-dense crossover at "
             "rho d^(1/3) l^(5/3) ~ 1", "x_dense", "i_peak", "rho d^(1/3) l^(5/3) at the peak")):
        picks = {l: float(u["rows"].iloc[getattr(u["upturn"], which)][col])
                 for l, u in ups.items() if u["upturn"].significant
                 and (which == "i_dip" or u["upturn"].peak_interior)}
        crit = f"within a factor {CROSSOVER_FACTOR:g} of 1"
        fit_range = (f"{reading} of each l/d with an upturn"
                     + (" and a downturn after it" if which == "i_peak" else "")
                     + "; geometric mean, error from the spread (at least half a grid step)")
        if not picks:
            claims.append(Claim(key, figure, claim, "~ 1", fit_range, "no upturn", math.nan,
                                math.nan, 1.0, 0, "not measured", crit))
            continue
        mean, factor = _geometric(list(picks.values()), step)
        ok = 1 / CROSSOVER_FACTOR <= mean <= CROSSOVER_FACTOR
        each = ", ".join(f"{l:g}: {v:.2g}" for l, v in sorted(picks.items()))
        claims.append(Claim(key, figure, claim, "~ 1", fit_range,
                            f"{mean:.2g} ×/÷ {factor:.2g} (l/d {each})", mean,
                            mean * (factor - 1), 1.0, len(picks),
                            "agrees" if ok else "differs", crit, [],
                            {"per_length": picks, "factor_se": factor}))
    return claims


def _intermediate_speed(table: pd.DataFrame, ups: dict[float, dict[str, Any]]
                        ) -> tuple[Claim, Claim, pd.DataFrame]:
    """The straight fit of the rising branch, its local slopes (over the whole branch,
    dip to peak: the local slopes need no margin from the turning points) and the rows."""
    parts, branch, left = [], [], []
    for l, u in ups.items():
        up = u["upturn"]
        inner = u["rows"].iloc[up.i_dip + 1: up.i_peak] if up.significant else u["rows"][:0]
        if up.significant:
            branch.append(u["rows"].iloc[up.i_dip: up.i_peak + 1])
        if up.significant and len(inner) < 2:
            left.append(f"l/d = {l:g}: fewer than 2 points between dip and peak")
        elif len(inner):
            parts.append(inner)
    rows = pd.concat(parts) if parts else table.iloc[:0]
    claim = _slope_claim(
        "speed_intermediate", "3(b)", "intermediate upturn -<v> ~ sqrt(g) rho l^(5/2)", 1.0,
        rows, "plateau_speed", "plateau_speed_se", "rho_l2", np.ones(len(rows), dtype=bool),
        "straight fit to the points strictly between each l/d's dip and peak (its rising "
        "branch, clear of the curved turning points); lengths with an upturn only",
        "n_plateau")
    claim.notes = left + claim.notes
    whole = pd.concat(branch) if branch else table.iloc[:0]
    local = local_slope_claim(claim, whole, "plateau_speed", "plateau_speed_se",
                              np.ones(len(whole), dtype=bool), "n_plateau")
    local.fit_range = local.fit_range.replace(
        "over the points of speed_intermediate", "from each l/d's dip to its peak")
    return claim, local, whole


def trap_length_claim(table: pd.DataFrame) -> Claim:
    """The length exponent of ``-<y_trap>`` at fixed ``rho`` (paper: ``l^-2``)."""
    ok, notes = usable(table, "y_trap_mean_pos", "y_trap_se")
    rows = table[ok]
    crit = f"|measured - paper| <= {Z_AGREE:g} SE"
    fit_range = "every condition with >= 3 traps; fit -<y_trap> = A rho^a l^b"
    if rows["l"].nunique() < 2 or len(rows) < 4:
        return Claim("trap_length", "5(b)", "-<y_trap> ~ (rho^3 d^3 l^2)^-1: the l^2",
                     "-2", fit_range, "too few lengths", math.nan, math.nan, -2.0, len(rows),
                     "not measured", crit, notes)
    exps, errs, chi2 = power_law_exponents([rows["rho"], rows["l"]], rows["y_trap_mean_pos"],
                                           rows["y_trap_se"])
    value, se = float(exps[1]), float(errs[1])
    return Claim("trap_length", "5(b)", "-<y_trap> ~ (rho^3 d^3 l^2)^-1: the l^2", "-2",
                 fit_range, f"{value:.3f} ± {se:.3f} (rho exponent {exps[0]:.3f} ± "
                 f"{errs[0]:.3f}; {len(rows)} points)", value, se, -2.0, len(rows),
                 "agrees" if abs(value + 2.0) <= Z_AGREE * se else "differs", crit, notes,
                 {"rho_exponent": float(exps[0]), "rho_exponent_se": float(errs[0]),
                  "chi2_dof": chi2})


def paper_claims(summary: pd.DataFrame, mu: float = 0.0,
                 stationarity: pd.DataFrame | None = None) -> list[Claim]:
    """The claims of Figs. 3-5 measured on a summary table (rows of friction ``mu``).

    ``summary`` has the columns of :data:`rodfall.sweep.SUMMARY_COLUMNS` (a campaign's
    ``summary()``, ``summary.csv`` or an export's). Each straight-fit row ``key`` of a
    slope is followed by ``key_local`` (:func:`local_slope_claim`). ``stationarity``, a
    :func:`~.stationarity.stationarity_table` of the same campaign, adds the row
    ``speed_stationary`` and names the conditions that are not stationary in the notes
    of the speed rows.
    """
    table = _rows(summary, mu)
    ups = speed_upturns(summary, mu)
    rl2, xd = table["rho_l2"].to_numpy(), table["x_dense"].to_numpy()
    speed = ("plateau_speed", "plateau_speed_se")
    dilute = _slope_claim(
        "speed_dilute", "3(b)", "dilute: -<v> ~ sqrt(g/(rho l))", -0.5, table,
        *speed, "rho_l2", rl2 <= DILUTE_MAX,
        f"straight fit, rho l^2 <= {DILUTE_MAX:g}, half the onset of the upturn (~1); all l/d",
        "n_plateau")
    dilute_local = local_slope_claim(dilute, table, *speed, rl2 <= DILUTE_MAX, "n_plateau")
    claims = [dilute, dilute_local]
    upturn_rows = _upturn_claims(table, ups)
    inter, inter_local, branch = _intermediate_speed(table, ups)
    claims += [upturn_rows[0], upturn_rows[1], inter, inter_local]
    dense = _slope_claim(
        "speed_dense", "3(c)", "dense: -<v> ~ sqrt(g/(rho d))", -0.5, table,
        *speed, "x_dense", xd >= DENSE_MIN,
        f"straight fit, rho d^(1/3) l^(5/3) >= {DENSE_MIN:g}, a factor 3 past the crossover "
        "(~1); all l/d", "n_plateau")
    dense_local = local_slope_claim(dense, table, *speed, xd >= DENSE_MIN, "n_plateau")
    claims += [dense, dense_local]
    claims.append(upturn_rows[2])
    tau = ("tau_rot", "tau_rot_err")
    tau_dilute = _slope_claim(
        "tau_rot_dilute", "4", "tau_rot sqrt(g/l) ~ (rho l^2)^(1/2) for rho l^2 < 1", 0.5,
        table, *tau, "rho_l2", rl2 <= DILUTE_MAX,
        f"straight fit, rho l^2 <= {DILUTE_MAX:g}, below the crossover at ~1; all l/d")
    tau_dilute_local = local_slope_claim(tau_dilute, table, *tau, rl2 <= DILUTE_MAX)
    claims += [tau_dilute, tau_dilute_local]
    inter_tau = (rl2 >= INTERMEDIATE_MIN) & (xd <= 1.0)
    tau_inter = _slope_claim(
        "tau_rot_intermediate", "4", "tau_rot sqrt(g/l) ~ rho l^2 for rho l^2 > 1", 1.0,
        table, *tau, "rho_l2", inter_tau,
        f"straight fit, rho l^2 >= {INTERMEDIATE_MIN:g} (twice the crossover) up to "
        "rho d^(1/3) l^(5/3) = 1, where the shorter rods leave the collapse")
    tau_inter_local = local_slope_claim(tau_inter, table, *tau, inter_tau)
    claims += [tau_inter, tau_inter_local]
    for straight, local in ((dilute, dilute_local), (inter, inter_local), (dense, dense_local),
                            (tau_dilute, tau_dilute_local), (tau_inter, tau_inter_local)):
        if straight.verdict == "differs" and local.verdict == "agrees":
            straight.notes.append(
                f"the longest rod's local slope reaches the paper's {straight.paper} "
                f"({local.key}): the straight fit averages a curved branch; the claim holds "
                "where the branch is long enough, i.e. asymptotically in l/d")
    if stationarity is not None:
        st = stationarity
        if "mu" in st.columns:
            st = st[np.isclose(st["mu"].to_numpy(dtype=float), mu, atol=1e-12)]
        unsteady = st[~st["stationary"].isin(["yes", "not measured"])]
        whole = np.ones(len(branch), dtype=bool)
        for claim, rows, window in ((dilute, table, rl2 <= DILUTE_MAX),
                                    (dilute_local, table, rl2 <= DILUTE_MAX),
                                    (inter, branch, whole), (inter_local, branch, whole),
                                    (dense, table, xd >= DENSE_MIN),
                                    (dense_local, table, xd >= DENSE_MIN)):
            _flag_unsteady(claim, rows, window, unsteady)
        claims.append(stationarity_claim(st))
    domain = domain_claim(table)
    if domain is not None:
        gone = table["n_left_domain"].fillna(0).to_numpy(dtype=float) > 0
        for claim, window in ((dilute, rl2 <= DILUTE_MAX), (dense, xd >= DENSE_MIN),
                              (inter, _among(table, branch))):
            hits = [f"{r.l:g}/{r.rho_l2:.3g}" for r in table[window & gone].itertuples()]
            if hits:
                claim.notes.append("runs left the contact's domain (observables read from "
                                   f"the others) at l/d / rho l^2: {', '.join(hits)}")
        claims.append(domain)
    table["y_trap_mean_pos"] = -table["y_trap_mean"]
    claims.append(_slope_claim(
        "trap_distance", "5(b)", "-<y_trap> l^2/d^3 ~ (rho d^2)^-3", -3.0, table,
        "y_trap_mean_pos", "y_trap_se", "rho", np.ones(len(table), dtype=bool),
        "every condition with >= 3 traps (the paper's fits); slope within each l/d"))
    claims.append(trap_length_claim(table))
    return claims


def _among(table: pd.DataFrame, rows: pd.DataFrame) -> np.ndarray:
    """Whether each condition (``l``, ``rho_l2``) of ``table`` is one of ``rows``."""
    return np.array([bool((np.isclose(rows["l"], r.l, rtol=1e-9)
                           & np.isclose(rows["rho_l2"], r.rho_l2, rtol=1e-9)).any())
                     for r in table.itertuples()], dtype=bool)


def _holds(rho: np.ndarray, ends: Sequence[float]) -> bool:
    """Whether the densities ``rho`` include every one of ``ends`` (to rounding)."""
    return all(np.isclose(rho, end, rtol=1e-9).any() for end in ends)


def friction_claims(summary: pd.DataFrame) -> list[Claim]:
    """Fig. 6's statement: the upturn stays at mu = 0.1, 0.3 and weakens at mu = 1.

    The speed-up of a length is its :class:`~.fits.Upturn` ratio (peak over dip speed),
    over the conditions where at least half the runs never trap
    (:data:`FRICTION_MIN_UNTRAPPED`): where most rods trap, the 70% rule reads the speed
    early, before it settles, and one such condition made a dip or a peak of its own
    (x12 +- 4 at mu = 1 with 8 realizations). Where at mu = 1 most rods trap at the
    dip or the peak of the mu = 0.3 upturn compared with, the weakening is read as the
    paper reads its Fig. 6 (the 70% rule at every condition), over that upturn's range of
    ``rho l^2`` only, and the claim's ``measured`` says so.
    """
    ups = {mu: speed_upturns(summary, mu, FRICTION_MIN_UNTRAPPED) for mu in (0.1, 0.3, 1.0)}
    best = {}
    for mu, per_l in ups.items():
        sig = {l: u["upturn"] for l, u in per_l.items() if u["upturn"].significant}
        best[mu] = max(sig.items(), key=lambda kv: kv[1].ratio) if sig else None
    crit = f"a rise of more than {UPTURN_Z:g} SE for some l/d at both mu"
    text = "; ".join(f"mu={mu:g}: " + (f"×{b[1].ratio:.2f}±{b[1].ratio_se:.2f} at l/d={b[0]:g}"
                                       if b else "none")
                     for mu, b in best.items() if mu < 1)
    measured_any = any(ups[mu] for mu in (0.1, 0.3))
    moderate = Claim(
        "friction_moderate", "6", "the nonmonotonic drift remains pronounced at mu = 0.1, 0.3",
        "upturn at mu = 0.1 and 0.3", "per mu, the largest speed-up (peak over dip speed) "
        "among the l/d, over conditions where at least half the runs never trap (else the "
        "70% rule reads the speed before it settles)", text or "no data",
        min((b[1].ratio for mu, b in best.items() if mu < 1 and b), default=math.nan),
        math.nan, math.nan, sum(len(ups[mu]) for mu in (0.1, 0.3)),
        "not measured" if not measured_any else
        "agrees" if best[0.1] and best[0.3] else "differs", crit)
    crit = f"speed-up at mu = 1 below that at mu = 0.3 by more than {Z_AGREE:g} SE, same l/d"
    strong = Claim("friction_strong", "6", "strong friction (mu = 1) weakens the speed-up",
                   "smaller speed-up at mu = 1", "the l/d with the largest speed-up at "
                   "mu = 0.3, compared with mu = 1 (same conditions as above; where most "
                   "mu = 1 rods trap there, every condition of that upturn's range, as the "
                   "paper reads it)", "no data",
                   math.nan, math.nan, math.nan, 0, "not measured", crit)
    if best[0.3] and _rows(summary, 1.0).size:
        l, at3 = best[0.3]
        rho3 = ups[0.3][l]["rows"]["rho_l2"].to_numpy(dtype=float)
        strict = ups[1.0].get(l)
        rho1 = (strict["rows"]["rho_l2"].to_numpy(dtype=float) if strict
                else np.empty(0))
        ends = (rho3[at3.i_dip], rho3[at3.i_peak])
        reading = ""
        if strict and _holds(rho1, ends):
            at1 = strict["upturn"]
        else:
            # most mu = 1 rods trap there (or the campaign lacks those conditions): read
            # them as the paper does, the 70% rule at every condition, over the range of
            # the mu = 0.3 upturn only (beyond it a few survivors' speed makes peaks)
            every = speed_upturns(summary, 1.0).get(l)
            rows = every["rows"] if every else None
            rho = rows["rho_l2"].to_numpy(dtype=float) if rows is not None else np.empty(0)
            if rows is None or not _holds(rho, ends):
                # a campaign still running: mu = 1 lacks the dip or the peak compared with
                strong.measured = (f"l/d={l:g} at mu=1 lacks the conditions of the mu=0.3 "
                                   f"upturn (rho l^2 = {ends[0]:.3g} to {ends[1]:.3g})")
                return [moderate, strong]
            inside = (rho >= ends[0] * (1 - 1e-9)) & (rho <= ends[1] * (1 + 1e-9))
            window = rows[inside]
            at1 = upturn(window["plateau_speed"], window["plateau_speed_se"])
            mostly = int((window["n_trapped"] > 0.5 * window["n_runs"]).sum())
            reading = (f"; the paper's reading, the 70% rule at every condition: at mu=1 "
                       f"most rods trap at {mostly} of its {len(window)} conditions, whose "
                       f"speed is read before it settles")
        diff = at1.ratio - at3.ratio
        se1 = at1.ratio_se if math.isfinite(at1.ratio_se) else 0.0
        se = math.hypot(at3.ratio_se, se1)
        strong.measured = (f"×{at1.ratio:.2f}±{se1:.2f} "
                           f"at mu=1 vs ×{at3.ratio:.2f}±{at3.ratio_se:.2f} at mu=0.3 "
                           f"(l/d={l:g}{reading})")
        strong.value, strong.se, strong.n_points = diff, se, 2
        strong.verdict = "agrees" if diff < -Z_AGREE * se else "differs"
    return [moderate, strong]
