"""What each figure needs from a campaign, and a thin adapter that reads it.

Figure functions take plain data (a summary ``DataFrame``, lists of run records, lists of
:class:`~rodfall.Trajectory`); the ``from_campaign`` function of each figure module reads
those through :class:`CampaignLike` (what :func:`rodfall.sweep.load_campaign` returns)
and checks them against the figure's :class:`Requirement`: with nothing usable it raises
:class:`MissingDataError` naming the conditions needed and the preset that provides them;
with part of it, it draws what exists and returns notes on what is missing.

Conditions are ``(l, rho_l2, mu)`` in units of ``d`` (``d = g = 1`` as in the paper's
campaigns); two conditions are the same when their values agree to ``REL_TOL``.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np
import pandas as pd

__all__ = [
    "REL_TOL",
    "CampaignLike",
    "Condition",
    "MissingDataError",
    "Requirement",
    "describe_conditions",
    "match_condition",
    "paper_grid",
    "preset_conditions",
    "summary_rows",
]

#: Relative tolerance for matching condition values (``rho l^2`` is stored as a float).
REL_TOL = 1e-6

Condition = tuple[float, float, float]


class MissingDataError(LookupError):
    """A figure's data is not in the campaign; the message says what and where from."""


class CampaignLike(Protocol):
    """The part of :class:`rodfall.sweep.Campaign` the figures read."""

    def conditions(self) -> list[Condition]: ...

    def records(self, l: float, rho_l2: float, mu: float = 0.0) -> list[dict[str, Any]]: ...

    def trajectories(self, l: float, rho_l2: float, mu: float = 0.0,
                     n: int | None = None) -> list[Any]: ...

    def summary(self) -> pd.DataFrame: ...


@functools.cache
def preset_conditions(name: str) -> tuple[Condition, ...]:
    """Conditions of a built-in campaign preset (:func:`rodfall.sweep.load_spec`)."""
    from ..sweep.spec import load_spec

    return tuple((float(c.l), float(c.rho_l2), float(c.mu))
                 for c in load_spec(name).conditions())


@dataclass(frozen=True)
class Requirement:
    """Conditions a figure draws and the campaign preset that provides them.

    ``fixed`` lists the conditions; by default they are those of the preset.
    """

    figure: str
    preset: str
    fixed: tuple[Condition, ...] | None = None

    @property
    def conditions(self) -> tuple[Condition, ...]:
        return self.fixed if self.fixed is not None else preset_conditions(self.preset)

    def split(self, available: Iterable[Condition]) -> tuple[list[Condition], list[Condition]]:
        """``(present, missing)``: the required conditions found in ``available`` or not."""
        available = list(available)
        present, missing = [], []
        for cond in self.conditions:
            found = match_condition(cond, available)
            (present if found is not None else missing).append(cond)
        return present, missing

    def missing_message(self, missing: Sequence[Condition], total: bool,
                        n_drawn: int | None = None) -> str:
        """Text naming ``missing`` conditions; ``total``: the figure has no data at all;
        ``n_drawn``: how many conditions the figure was drawn from."""
        what = describe_conditions(missing)
        if total:
            return (f"{self.figure} has no data in this campaign: it needs {what}. "
                    f"The {self.preset!r} campaign preset provides them.")
        drawn = "" if n_drawn is None else f"drawn from {n_drawn} condition(s); "
        return (f"{self.figure}: {drawn}missing {len(missing)} of the "
                f"{len(self.conditions)} conditions of the {self.preset!r} preset "
                f"({what}).")


def _close(a: float, b: float) -> bool:
    return math.isclose(float(a), float(b), rel_tol=REL_TOL, abs_tol=1e-12)


def match_condition(cond: Condition, available: Iterable[Condition]) -> Condition | None:
    """The entry of ``available`` equal to ``cond`` within ``REL_TOL``, or None."""
    for other in available:
        if all(_close(a, b) for a, b in zip(cond, other, strict=True)):
            return tuple(float(v) for v in other)  # type: ignore[return-value]
    return None


def describe_conditions(conditions: Sequence[Condition], max_values: int = 6,
                        max_groups: int = 4) -> str:
    """Short text for a set of conditions, grouped by ``mu`` and ``l/d``.

    Up to ``max_groups`` groups are listed one by one (values of ``rho l^2`` listed up to
    ``max_values``, else their count and range); more are summarised per ``mu``.
    """
    groups: dict[tuple[float, float], list[float]] = {}
    for l, rho, mu in conditions:
        groups.setdefault((float(mu), float(l)), []).append(float(rho))
    if not groups:
        return "no conditions"
    if len(groups) > max_groups:
        parts = []
        for mu in sorted({m for m, _ in groups}):
            ls = sorted(l for m, l in groups if m == mu)
            rhos = [r for (m, _), rs in groups.items() if m == mu for r in rs]
            parts.append(f"{len(rhos)} conditions with l/d = {', '.join(f'{l:g}' for l in ls)}"
                         f" and rho l^2 in [{min(rhos):.3g}, {max(rhos):.3g}]"
                         + (f" at mu={mu:g}" if mu else ""))
        return "; ".join(parts)
    parts = []
    for (mu, l), rhos in sorted(groups.items()):
        rhos = sorted(rhos)
        if len(rhos) <= max_values:
            text = f"l/d={l:g} at rho l^2 = {', '.join(f'{r:.3g}' for r in rhos)}"
        else:
            text = (f"l/d={l:g} at {len(rhos)} values of rho l^2 in "
                    f"[{rhos[0]:.3g}, {rhos[-1]:.3g}]")
        parts.append(text + (f" (mu={mu:g})" if mu else ""))
    return "; ".join(parts)


def paper_grid(
    ls: Sequence[float] = (10, 30, 100, 300, 1000, 3000, 10000),
    mus: Sequence[float] = (0.0,),
    n_rho: int = 25,
    rho_range: tuple[float, float] = (0.05, 500.0),
) -> tuple[Condition, ...]:
    """The paper's grid: ``n_rho`` log-spaced ``rho l^2`` with ``rho d l <= 1`` per ``l``."""
    rhos = np.geomspace(*rho_range, n_rho)
    return tuple(
        (float(l), float(r), float(mu))
        for mu in mus
        for l in ls
        for r in rhos
        if r <= l * (1 + 1e-12)
    )


def summary_rows(campaign: CampaignLike, mus: Sequence[float] | None = None) -> pd.DataFrame:
    """The campaign's summary table, restricted to the friction values ``mus``.

    Campaigns that store no ``mu`` column are frictionless (``mu = 0``).
    """
    table = campaign.summary().copy()
    if "mu" not in table.columns:
        table["mu"] = 0.0
    if mus is not None:
        keep = np.zeros(len(table), dtype=bool)
        for mu in mus:
            keep |= np.isclose(table["mu"].to_numpy(dtype=float), mu, rtol=REL_TOL, atol=1e-12)
        table = table[keep]
    return table.reset_index(drop=True)


def conditions_of(table: pd.DataFrame) -> list[Condition]:
    """``(l, rho_l2, mu)`` of each row of a summary table."""
    mu = table["mu"] if "mu" in table.columns else np.zeros(len(table))
    return [(float(a), float(b), float(c))
            for a, b, c in zip(table["l"], table["rho_l2"], mu, strict=True)]


def check(requirement: Requirement, available: Iterable[Condition]) -> tuple[
        list[Condition], list[str]]:
    """Present conditions and notes; raise :class:`MissingDataError` if none is present."""
    present, missing = requirement.split(available)
    if not present:
        raise MissingDataError(requirement.missing_message(missing, total=True))
    notes = ([requirement.missing_message(missing, total=False, n_drawn=len(present))]
             if missing else [])
    return present, notes


def check_any(requirement: Requirement, available: Sequence[Condition]) -> tuple[
        list[Condition], list[str]]:
    """For figures that draw every condition there is (Figs. 3-6): all of ``available``,
    with notes on the reference conditions it lacks; raise if ``available`` is empty."""
    available = list(available)
    _, missing = requirement.split(available)
    if not available:
        raise MissingDataError(requirement.missing_message(missing, total=True))
    notes = ([requirement.missing_message(missing, total=False, n_drawn=len(available))]
             if missing else [])
    return available, notes


def unfinished_note(campaign: Any) -> list[str]:
    """A note on the campaign's planned runs without a result (``campaign.missing()``),
    grouped by condition; empty when all are there or the campaign cannot tell."""
    missing = getattr(campaign, "missing", None)
    runs = list(missing()) if callable(missing) else []
    if not runs:
        return []
    failed = sum(bool(r.get("failed")) for r in runs)
    conds = sorted({(float(r["l"]), float(r["rho_l2"]), float(r["mu"])) for r in runs})
    why = f" ({failed} failed; see the campaign's failed/ folder)" if failed else ""
    return [f"{len(runs)} planned run(s) of this campaign have no result{why}, in "
            f"{describe_conditions(conds)}; averages use the runs there are."]
