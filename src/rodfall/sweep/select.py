"""Part of a campaign: ``--where EXPR`` (repeatable, ANDed) and ``--shard I/N``.

A selection picks runs of a campaign without changing them: the same run ids (file
names) and seeds, so the parts of a campaign run anywhere, into one directory or several,
add up to the whole. ``EXPR`` is ``key=value[,value...]`` or ``key>=value``,
``key<=value``, ``key>value``, ``key<value`` on a condition key: ``l``, ``rho_l2``,
``mu``, ``T`` (the run length, also where it follows the paper's rule) or another axis of
the campaign; numbers compare to :data:`~.condition.REL_TOL` (``rho_l2=0.158113883``
picks the logspace value ``0.158113883008``). ``--shard I/N`` then keeps the ``I``-th
(1-based) of ``N`` interleaved parts of the selected runs, in the campaign's plan order
(condition by condition, realizations in order): run ``k`` (0-based) of the selection is
in shard ``k mod N + 1``, so every shard holds a similar share of every condition's cost.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, TypeVar

from .condition import ABS_TOL, CORE_AXES, REL_TOL, Condition, same_value
from .spec import CampaignSpec, RunPoint

__all__ = ["Clause", "Selection", "SelectionError", "parse_shard", "parse_where",
           "select_points", "select_tasks", "spec_keys"]

T_ = TypeVar("T_")

_EXPR = re.compile(r"\s*([A-Za-z_][A-Za-z0-9_]*)\s*(>=|<=|==|=|>|<)\s*(.*?)\s*")
_SHARD = re.compile(r"\s*([0-9]+)\s*/\s*([0-9]+)\s*")


class SelectionError(ValueError):
    """A ``--where`` or ``--shard`` that cannot be applied; the message names the key."""


def _value(text: str) -> float | str:
    try:
        return float(text)
    except ValueError:
        return text


@dataclass(frozen=True)
class Clause:
    """One ``--where`` expression: ``key``, ``op`` (``=``, ``>=``, ``<=``, ``>``, ``<``)
    and its ``values`` (several for ``=`` only)."""

    key: str
    op: str
    values: tuple[float | str, ...]

    def __str__(self) -> str:
        text = ",".join(f"{v:g}" if isinstance(v, float) else v for v in self.values)
        return f"{self.key}{self.op}{text}"

    def matches(self, value: Any) -> bool:
        """Whether a run whose ``key`` is ``value`` is selected."""
        if self.op == "=":
            return any(same_value(value, v) for v in self.values)
        if value is None or isinstance(value, str | bool):
            return False
        x, v = float(value), float(self.values[0])
        close = math.isclose(x, v, rel_tol=REL_TOL, abs_tol=ABS_TOL)
        if self.op == ">=":
            return x >= v or close
        if self.op == "<=":
            return x <= v or close
        if self.op == ">":
            return x > v and not close
        return x < v and not close


def parse_where(text: str) -> Clause:
    """A :class:`Clause` from ``key=v[,v...]``, ``key>=v``, ``key<=v``, ``key>v`` or
    ``key<v``; :class:`SelectionError` for anything else."""
    m = _EXPR.fullmatch(text)
    if m is None:
        raise SelectionError(f"--where {text!r}: not an expression; expected key=value"
                             f"[,value...], key>=value, key<=value, key>value or key<value "
                             f"(e.g. l=10000, rho_l2>=34)")
    key, op, rest = m.groups()
    op = "=" if op == "==" else op
    values = tuple(_value(v.strip()) for v in rest.split(",")) if op == "=" else (
        _value(rest),)
    if not rest or any(v == "" for v in values):
        raise SelectionError(f"--where {text!r}: {key}: a value is missing")
    if op != "=" and (not isinstance(values[0], float) or not math.isfinite(values[0])):
        raise SelectionError(f"--where {text!r}: {key}{op} takes a finite number, got "
                             f"{rest!r}")
    return Clause(key, op, values)


def parse_shard(text: str) -> tuple[int, int]:
    """``(I, N)`` of ``"I/N"`` with ``1 <= I <= N``; :class:`SelectionError` otherwise."""
    m = _SHARD.fullmatch(text)
    if m is None:
        raise SelectionError(f"--shard {text!r}: expected I/N, the I-th of N parts "
                             f"(1-based, e.g. 2/4)")
    i, n = int(m.group(1)), int(m.group(2))
    if not 1 <= i <= n:
        raise SelectionError(f"--shard {text!r}: I must be 1 to N ({n}), got {i}")
    return i, n


@dataclass(frozen=True)
class Selection:
    """The runs ``where`` (every clause) holds of, then the ``shard`` ``(I, N)``.

    An empty selection (no clause, no shard) keeps every run.
    """

    where: tuple[Clause, ...] = ()
    shard: tuple[int, int] | None = None

    @classmethod
    def parse(cls, where: Iterable[str] = (), shard: str | None = None) -> Selection:
        """From the command line's ``--where`` texts and ``--shard`` text."""
        return cls(tuple(parse_where(w) for w in where),
                   None if shard is None else parse_shard(shard))

    @classmethod
    def from_dict(cls, data: Mapping[str, Any] | None) -> Selection:
        """Inverse of :meth:`to_dict` (``None``: everything)."""
        if not data:
            return cls()
        shard = data.get("shard")
        return cls(tuple(parse_where(w) for w in data.get("where", ())),
                   None if shard is None else (int(shard[0]), int(shard[1])))

    def to_dict(self) -> dict[str, Any]:
        """JSON form, as the manifest's sessions record it."""
        return {"where": [str(c) for c in self.where],
                "shard": None if self.shard is None else list(self.shard)}

    def __bool__(self) -> bool:
        return bool(self.where) or self.shard is not None

    def __str__(self) -> str:
        parts = [str(c) for c in self.where]
        if self.shard is not None:
            parts.append(f"shard {self.shard[0]}/{self.shard[1]}")
        return ", ".join(parts) or "everything"

    def check_keys(self, known: Sequence[str], source: str) -> None:
        """Refuse a clause on a key that is not one of ``known``, naming it."""
        for c in self.where:
            if c.key not in known:
                raise SelectionError(f"--where {c}: {c.key}: no such key in {source} "
                                     f"(keys: {', '.join(known)})")

    def apply(self, items: Sequence[T_], values: Callable[[T_], Mapping[str, Any]],
              known: Sequence[str], source: str) -> list[T_]:
        """The selected ``items`` (in their order); ``values(item)`` gives its keys'
        values. :class:`SelectionError` when a key is unknown or nothing is selected."""
        if not self:
            return list(items)
        self.check_keys(known, source)
        kept = [x for x in items if all(c.matches(values(x).get(c.key)) for c in self.where)]
        if self.where and not kept:
            raise SelectionError(f"--where {' --where '.join(map(str, self.where))}: "
                                 f"matches no run of {source}{_hint(self.where, items, values)}")
        if self.shard is not None:
            i, n = self.shard
            if i > len(kept):
                raise SelectionError(f"--shard {i}/{n}: empty: the selection has "
                                     f"{len(kept)} run(s), fewer than {i}")
            kept = kept[i - 1::n]
        return kept


def _hint(where: Sequence[Clause], items: Sequence[Any],
          values: Callable[[Any], Mapping[str, Any]]) -> str:
    """`` (l takes 10, 30)``: the values of the first clause's key (a mistyped value)."""
    key = where[0].key
    found = list(dict.fromkeys(values(x).get(key) for x in items))[:12]
    text = ", ".join(f"{v:g}" if isinstance(v, float) else str(v) for v in found)
    return f" ({key} takes {text})" if found else ""


def condition_keys(c: Condition, run_time: float | None) -> dict[str, Any]:
    """The keys a selection compares of a run of condition ``c``: its axes and ``T``."""
    return {**c.values(), "T": run_time}


def known_keys(axes: Iterable[str]) -> tuple[str, ...]:
    """The keys a selection may name: ``l, rho_l2, mu``, the other axes, ``T``."""
    return tuple(dict.fromkeys((*CORE_AXES, *axes, "T")))


def spec_keys(spec: CampaignSpec) -> Callable[[Condition], dict[str, Any]]:
    """``condition -> its keys`` (:func:`condition_keys`, the run length from ``spec``:
    the paper's rule where the campaign sets no ``T``), cached per condition."""
    cache: dict[Condition, dict[str, Any]] = {}

    def keys(c: Condition) -> dict[str, Any]:
        if c not in cache:
            try:
                run_time: float | None = spec.params(c).run_time
            except (ValueError, TypeError, KeyError):  # an export's merged parts
                run_time = c.get("T")
            cache[c] = condition_keys(c, run_time)
        return cache[c]

    return keys


def select_points(spec: CampaignSpec, selection: Selection,
                  points: Sequence[RunPoint] | None = None) -> list[RunPoint]:
    """The runs of ``spec`` (``points``, default :meth:`CampaignSpec.runs`, in plan order)
    that ``selection`` keeps."""
    keys = spec_keys(spec)
    runs = spec.runs() if points is None else points
    return selection.apply(runs, lambda p: keys(p.condition), known_keys(spec.axes),
                           f"campaign {spec.name or '(unnamed)'!r}")


def select_tasks(spec: CampaignSpec, selection: Selection, tasks: Sequence[T_]) -> list[T_]:
    """The tasks (:class:`~.plan.RunTask`, in plan order) that ``selection`` keeps."""
    keys = spec_keys(spec)
    return selection.apply(tasks, lambda t: keys(t.point.condition),  # type: ignore[attr-defined]
                           known_keys(spec.axes), f"campaign {spec.name or '(unnamed)'!r}")
