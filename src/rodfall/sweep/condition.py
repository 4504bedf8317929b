"""One point of a campaign grid, and when two of them are the same.

A condition is ``(l, rho_l2, mu)`` (the axes every campaign has, in units of ``d``) plus
the values of the campaign's other axes, if it has any (``eps``, ``dt``, ``box_factor``,
``method``, ``T``, ...), as ``(name, value)`` pairs ordered by name.
Two condition values are the same when they agree to :data:`REL_TOL` (``rho l^2`` is a
float computed from a ``logspace`` rule, and read back from files and exports); strings
(``method``) must be equal. The sweep and the figures use this one definition.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from typing import Any, NamedTuple

__all__ = ["ABS_TOL", "CORE_AXES", "REL_TOL", "Condition", "as_condition", "run_condition",
           "same_value"]

#: Relative tolerance for matching condition values.
REL_TOL = 1e-9
#: Absolute tolerance (for values at or near zero, e.g. ``mu = 0``).
ABS_TOL = 1e-12
#: The axes of every campaign, in this order.
CORE_AXES = ("l", "rho_l2", "mu")

AxisValue = float | str | None


def same_value(a: Any, b: Any) -> bool:
    """Two axis values agree (numbers to :data:`REL_TOL`, anything else exactly)."""
    if isinstance(a, int | float) and isinstance(b, int | float) \
            and not isinstance(a, bool) and not isinstance(b, bool):
        return math.isclose(float(a), float(b), rel_tol=REL_TOL, abs_tol=ABS_TOL)
    return bool(a == b)


class _Core(NamedTuple):
    l: float
    rho_l2: float
    mu: float = 0.0


class Condition(_Core):
    """One grid point: ``l``, ``rho_l2``, ``mu`` and the other axes' values.

    A tuple ``(l, rho_l2, mu)`` (it unpacks and compares like one, so code written for
    campaigns over those three axes keeps working) that also carries the other axes.
    Two conditions are equal when all their axes are; a condition without other axes
    equals the plain tuple ``(l, rho_l2, mu)``.

    Attributes
    ----------
    l, rho_l2, mu : float
        Rod length (``d``), ``rho l^2``, friction coefficient.
    axes : tuple of (str, value)
        The campaign's other axes at this point, e.g. ``(("dt", 2e-06),)``; empty for a
        campaign over ``l, rho_l2, mu`` only.
    """

    axes: tuple[tuple[str, AxisValue], ...]

    def __new__(cls, l: float, rho_l2: float, mu: float = 0.0,
                axes: Iterable[tuple[str, AxisValue]] = ()) -> Condition:
        self = super().__new__(cls, l, rho_l2, mu)
        self.axes = tuple((str(k), v) for k, v in axes)
        return self

    def __getnewargs__(self) -> tuple[Any, ...]:  # pickling keeps the axes
        return (self.l, self.rho_l2, self.mu, self.axes)

    def __eq__(self, other: object) -> bool:
        if isinstance(other, Condition):
            return tuple(self) == tuple(other) and self.axes == other.axes
        if isinstance(other, tuple):
            return not self.axes and tuple(self) == other
        return NotImplemented

    def __ne__(self, other: object) -> bool:
        eq = self.__eq__(other)
        return eq if eq is NotImplemented else not eq

    def __hash__(self) -> int:
        return hash(tuple(self)) if not self.axes else hash((tuple(self), self.axes))

    def __repr__(self) -> str:
        extra = f", axes={self.axes!r}" if self.axes else ""
        return f"Condition(l={self.l!r}, rho_l2={self.rho_l2!r}, mu={self.mu!r}{extra})"

    def get(self, name: str, default: Any = None) -> Any:
        """The value of axis ``name`` (``l``, ``rho_l2``, ``mu`` or another)."""
        if name in CORE_AXES:
            return getattr(self, name)
        return dict(self.axes).get(name, default)

    def values(self) -> dict[str, AxisValue]:
        """Every axis: ``{"l": ..., "rho_l2": ..., "mu": ..., **other axes}``."""
        return {"l": self.l, "rho_l2": self.rho_l2, "mu": self.mu, **dict(self.axes)}

    def names(self) -> tuple[str, ...]:
        return (*CORE_AXES, *(k for k, _ in self.axes))

    def matches(self, other: Any) -> bool:
        """``other`` has this condition's value on every axis this condition names
        (axes that only ``other`` has are not compared)."""
        other = as_condition(other)
        values = other.values()
        return all(name in values and same_value(value, values[name])
                   for name, value in self.values().items())

    def label(self, core: bool = True, sep: str = " ") -> str:
        """``l=30 rho_l2=5 mu=0 dt=2e-06`` (``core=False``: the other axes only)."""
        parts = [f"{k}={v:g}" if isinstance(v, float) else f"{k}={v}"
                 for k, v in (self.values() if core else dict(self.axes)).items()]
        return sep.join(parts)


def as_condition(value: Any, rho_l2: float | None = None, mu: float | None = None,
                 axes: Iterable[tuple[str, Any]] | Mapping[str, Any] | None = None
                 ) -> Condition:
    """A :class:`Condition` from one, from a tuple ``(l, rho_l2[, mu[, axes]])``, a dict of
    axis values, or from ``l, rho_l2, mu, axes`` given separately."""
    if isinstance(value, Condition) and rho_l2 is None and mu is None and not axes:
        return value
    if isinstance(value, Mapping):
        data = dict(value)
        core = {k: float(data.pop(k)) for k in CORE_AXES if k in data}
        return Condition(core["l"], core["rho_l2"], core.get("mu", 0.0), tuple(data.items()))
    if isinstance(value, Condition):
        return Condition(value.l, value.rho_l2, value.mu, value.axes)
    if isinstance(value, tuple) and rho_l2 is None:
        return as_condition(*value)
    if rho_l2 is None:
        raise TypeError("a condition needs l and rho_l2")
    items = tuple(axes.items()) if isinstance(axes, Mapping) else tuple(axes or ())
    return Condition(float(value), float(rho_l2), float(mu or 0.0),
                     tuple((str(k), v) for k, v in items))


def run_condition(run: Mapping[str, Any], axes: Iterable[str]) -> Condition:
    """The condition of a planned-run dict (``l, rho_l2, mu`` and the ``axes`` keys)."""
    return Condition(run["l"], run["rho_l2"], run["mu"], tuple((k, run.get(k)) for k in axes))
