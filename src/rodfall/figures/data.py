"""What each figure needs from a campaign, and a thin adapter that reads it.

Figure functions take plain data (a summary ``DataFrame``, lists of run records, lists of
:class:`~rodfall.Trajectory`); the ``from_campaign`` function of each figure module reads
those through :class:`CampaignLike` (what :func:`rodfall.sweep.load_campaign` returns)
and checks them against the figure's :class:`Requirement`: with nothing usable it raises
:class:`MissingDataError` naming the conditions needed and the preset that provides them;
with part of it, it draws what exists and returns notes on what is missing.

Conditions are :class:`rodfall.sweep.Condition`: ``(l, rho_l2, mu)`` in units of ``d``
(``d = g = 1`` as in the paper's campaigns) and the campaign's other axes, if any; two
conditions are the same when their values agree to :data:`REL_TOL` (the sweep's
tolerance). A campaign with other axes (``eps``, ``dt``, ...) is drawn one value of each
at a time: :func:`select` picks them (``rodfall figure 3 DIR --where eps=0.9``), and
:func:`check_single_values` refuses to draw a figure that would mix them.
"""

from __future__ import annotations

import functools
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Protocol, cast

import numpy as np
import pandas as pd

from ..sweep.condition import ABS_TOL, as_condition, same_value

# the sweep's condition type and tolerance (``data.Condition``, ``data.REL_TOL``)
from ..sweep.condition import REL_TOL as REL_TOL
from ..sweep.condition import Condition as Condition

__all__ = [
    "AxisMixError",
    "CampaignLike",
    "MissingDataError",
    "Requirement",
    "check_single_values",
    "describe_conditions",
    "match_condition",
    "paper_grid",
    "preset_conditions",
    "select",
    "summary_rows",
]


class MissingDataError(LookupError):
    """A figure's data is not in the campaign; the message says what and where from."""


class AxisMixError(ValueError):
    """A figure would average or overlay values of an axis it does not plot."""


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

    return tuple(load_spec(name).conditions())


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
        present: list[Condition] = []
        missing: list[Condition] = []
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
    return same_value(float(a), float(b))


def match_condition(cond: Any, available: Iterable[Any]) -> Condition | None:
    """The entry of ``available`` that agrees with ``cond`` within ``REL_TOL`` on every
    axis ``cond`` names, as a :class:`Condition`, or None."""
    cond = as_condition(cond)
    for other in available:
        if cond.matches(other):
            return as_condition(other)
    return None


def describe_conditions(conditions: Sequence[Condition | tuple[float, float, float]],
                        max_values: int = 6, max_groups: int = 4) -> str:
    """Short text for a set of conditions, grouped by ``mu`` and ``l/d``.

    Up to ``max_groups`` groups are listed one by one (values of ``rho l^2`` listed up to
    ``max_values``, else their count and range); more are summarised per ``mu``.
    """
    groups: dict[tuple[float, float], list[float]] = {}
    for l, rho, mu in (as_condition(c)[:3] for c in conditions):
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


def paper_grid(mus: Sequence[float] = (0.0,)) -> tuple[Condition, ...]:
    """The paper's grid (the ``paper`` preset's conditions: 25 log-spaced ``rho l^2`` per
    ``l``, cut at ``rho d l <= 1``) at each friction coefficient of ``mus``."""
    return tuple(Condition(c.l, c.rho_l2, float(mu)) for mu in mus
                 for c in preset_conditions("paper"))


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
            keep |= np.isclose(table["mu"].to_numpy(dtype=float), mu, rtol=REL_TOL,
                               atol=ABS_TOL)
        table = table[keep]
    return table.reset_index(drop=True)


def conditions_of(table: pd.DataFrame) -> list[Condition]:
    """The condition of each row of a summary table (its other axes from the columns
    between ``mu`` and the summary's own)."""
    from ..sweep.campaign import SUMMARY_COLUMNS

    axes = [k for k in table.columns if k not in SUMMARY_COLUMNS]
    mu = table["mu"] if "mu" in table.columns else np.zeros(len(table))
    extra = table[axes].to_dict("records") if axes else [{}] * len(table)
    return [Condition(float(a), float(b), float(c), tuple(e.items()))
            for a, b, c, e in zip(table["l"], table["rho_l2"], mu, extra, strict=True)]


def check(requirement: Requirement, available: Iterable[Condition]) -> tuple[
        list[Condition], list[str]]:
    """Present conditions and notes; raise :class:`MissingDataError` if none is present,
    :class:`AxisMixError` if ``available`` differs in an axis the figures do not plot."""
    available = list(available)
    check_single_values(requirement.figure, available)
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
    check_single_values(requirement.figure, available)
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


# -- campaigns with other axes ----------------------------------------------------------
class Selection:
    """A campaign seen through fixed values of some of its axes (:func:`select`): its
    conditions, summary rows, records and missing runs are those with these values; the
    rest (provenance, stale notes) is the campaign's."""

    def __init__(self, campaign: Any, where: Mapping[str, Any]) -> None:
        self.campaign = campaign
        self.where = dict(where)

    def __getattr__(self, name: str) -> Any:
        return getattr(self.campaign, name)

    def _keep(self, c: Any) -> bool:
        values = as_condition(c).values()
        return all(k in values and same_value(values[k], v) for k, v in self.where.items())

    def conditions(self) -> list[Condition]:
        return [c for c in self.campaign.conditions() if self._keep(c)]

    def _one(self, args: tuple[Any, ...], kwargs: dict[str, Any]) -> Condition:
        pattern = as_condition(*args[:3]) if args else as_condition(kwargs.pop("l"),
                                                                     kwargs.pop("rho_l2"))
        mine = [c for c in self.conditions() if pattern.matches(c)]
        if len(mine) != 1:
            raise KeyError(f"{len(mine)} conditions match {pattern.label()} with "
                           f"{self.where} in this campaign")
        return mine[0]

    def records(self, *args: Any, **kwargs: Any) -> list[dict[str, Any]]:
        return cast("list[dict[str, Any]]", self.campaign.records(self._one(args, kwargs)))

    def trajectories(self, *args: Any, n: int | None = None, **kwargs: Any) -> list[Any]:
        return cast("list[Any]", self.campaign.trajectories(self._one(args, kwargs), n=n))

    def summary(self, **options: Any) -> pd.DataFrame:
        table = self.campaign.summary(**options)
        keep = np.ones(len(table), dtype=bool)
        for key, value in self.where.items():
            if key in table.columns:
                keep &= np.array([same_value(v, value) for v in table[key]], dtype=bool)
        return table[keep].reset_index(drop=True)

    def missing(self) -> list[dict[str, Any]]:
        missing = getattr(self.campaign, "missing", None)
        runs = list(missing()) if callable(missing) else []
        return [r for r in runs if all(k not in r or same_value(r[k], v)
                                       for k, v in self.where.items())]


def axis_values(campaign: Any) -> dict[str, list[Any]]:
    """The other axes of a campaign's conditions (not ``l, rho_l2, mu``; a campaign or a
    list of conditions) and their distinct values, e.g. ``{"eps": [0.5, 0.9]}``."""
    values: dict[str, list[Any]] = {}
    conditions = campaign.conditions() if hasattr(campaign, "conditions") else campaign
    for c in conditions:
        for name, value in as_condition(c).axes:
            seen = values.setdefault(name, [])
            if not any(same_value(value, v) for v in seen):
                seen.append(value)
    return values


def select(campaign: Any, where: Mapping[str, Any] | None) -> Any:
    """The campaign restricted to the given axis values (``{"eps": 0.9}``); the campaign
    itself when ``where`` is empty. Unknown axes and values with no condition are refused."""
    if not where:
        return campaign
    values = axis_values(campaign)
    core = {"l", "rho_l2", "mu"}
    for key in where:
        if key not in values and key not in core:
            raise AxisMixError(f"--where {key}=...: the campaign has no axis {key!r} "
                               f"(its axes: l, rho_l2, mu"
                               + "".join(f", {k}" for k in values) + ")")
    view = Selection(campaign, where)
    if not view.conditions():
        have = "; ".join(f"{k} = {_values_text(v)}" for k, v in values.items())
        raise AxisMixError(f"no condition of the campaign has "
                           f"{', '.join(f'{k}={v}' for k, v in where.items())}"
                           + (f" (values there: {have})" if have else ""))
    return view


def _values_text(values: Sequence[Any]) -> str:
    return ", ".join(f"{v:g}" if isinstance(v, float) else str(v) for v in values)


def check_single_values(figure: str, campaign: Any) -> None:
    """Refuse (:class:`AxisMixError`) to draw ``figure`` from conditions (a campaign or a
    list of them) that differ in an axis the figure does not plot (every axis but ``l``,
    ``rho_l2`` and ``mu``), naming the values and the ``--where`` option that picks one."""
    mixed = {k: v for k, v in axis_values(campaign).items() if len(v) > 1}
    if not mixed:
        return
    text = "; ".join(f"{k} = {_values_text(v)}" for k, v in mixed.items())
    example = " ".join(f"--where {k}={_values_text(v[:1])}" for k, v in mixed.items())
    raise AxisMixError(f"{figure} plots l/d and rho l^2 only, but the campaign's conditions "
                       f"differ in {text}: drawing them together would mix those values. "
                       f"Choose one value of each, e.g. {example}")
