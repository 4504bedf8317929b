"""Reading data back from matplotlib artists."""

from __future__ import annotations

import numpy as np


def line_by_gid(ax, gid):
    """The one Line2D of ``ax`` with this gid."""
    found = [ln for ln in ax.get_lines() if ln.get_gid() == gid]
    assert len(found) == 1, f"expected one line {gid!r}, found {len(found)}"
    return found[0]


def guides(ax):
    return [ln for ln in ax.get_lines() if ln.get_gid() == "guide"]


def xy(line):
    """A Line2D's data as float arrays."""
    x, y = line.get_data()
    return np.asarray(x, dtype=float), np.asarray(y, dtype=float)
