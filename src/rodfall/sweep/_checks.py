"""Checks of campaign-file values; each error names the key (``sweep.l[1]: ...``)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

__all__ = ["LOGSPACE_DIGITS", "SpecError", "axis", "integer", "multiple", "non_negative",
           "number", "positive"]

#: Significant digits kept from a ``logspace`` rule, so that every platform gets the
#: same grid values (and hence the same run hashes and seeds).
LOGSPACE_DIGITS = 12


class SpecError(ValueError):
    """A campaign file that cannot be run; the message names the key."""


def number(value: Any, key: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise SpecError(f"{key}: must be a number, got {value!r}")
    if not math.isfinite(value):
        raise SpecError(f"{key}: must be finite, got {value!r}")
    return float(value)


def positive(value: Any, key: str) -> float:
    x = number(value, key)
    if x <= 0:
        raise SpecError(f"{key}: must be > 0, got {value!r}")
    return x


def axis(value: Any, key: str, check: Any) -> tuple[Any, ...]:
    """A number, a non-empty list, ``{logspace = [start, stop, n]}`` or
    ``{linspace = [start, stop, n]}`` (values kept to :data:`LOGSPACE_DIGITS` digits)."""
    if isinstance(value, dict):
        if len(value) != 1 or set(value) - {"logspace", "linspace"}:
            raise SpecError(f"{key}: a table must be {{logspace = [start, stop, n]}} or "
                            f"{{linspace = [start, stop, n]}}, got keys {sorted(value)}")
        (rule, spec), = value.items()
        if not isinstance(spec, list) or len(spec) != 3:
            raise SpecError(f"{key}.{rule}: must be [start, stop, n], got {spec!r}")
        bound = positive if rule == "logspace" else number
        start = bound(spec[0], f"{key}.{rule}[0]")
        stop = bound(spec[1], f"{key}.{rule}[1]")
        n = spec[2]
        if isinstance(n, bool) or not isinstance(n, int) or n < 1:
            raise SpecError(f"{key}.{rule}[2]: must be an integer >= 1, got {n!r}")
        grid = (np.logspace(math.log10(start), math.log10(stop), n) if rule == "logspace"
                else np.linspace(start, stop, n))
        values = [check(float(f"{v:.{LOGSPACE_DIGITS}g}"), f"{key}.{rule}[{i}]")
                  for i, v in enumerate(grid)]
    elif isinstance(value, list):
        if not value:
            raise SpecError(f"{key}: must not be empty")
        values = [check(v, f"{key}[{i}]") for i, v in enumerate(value)]
    else:
        values = [check(value, key)]
    if len(set(values)) != len(values):
        raise SpecError(f"{key}: duplicate values in {values}")
    return tuple(values)


def non_negative(value: Any, key: str) -> float:
    x = number(value, key)
    if x < 0:
        raise SpecError(f"{key}: must be >= 0, got {value!r}")
    return x


def integer(value: Any, key: str, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise SpecError(f"{key}: must be an integer, got {value!r}")
    if value < minimum:
        raise SpecError(f"{key}: must be >= {minimum}, got {value!r}")
    return int(value)


def multiple(x: float, step: float, key: str, step_name: str) -> None:
    if not math.isfinite(x / step) or x / step > 2**62:
        raise SpecError(f"{key}: too large: {x!r} is {x / step:.3g} times {step_name} = "
                        f"{step:g}")
    n = round(x / step)
    if n < 1 or abs(n * step - x) > 1e-9 * max(x, step):
        raise SpecError(f"{key}: must be a positive multiple of {step_name} = {step:g}, "
                        f"got {x!r}")
