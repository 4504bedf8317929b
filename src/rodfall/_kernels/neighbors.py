"""Neighbour lists: the cell grid over the periodic box, the capsule query that builds
the far list, and the near list filtered from it.

Lists are two-level and conservative. The *far* list holds every obstacle within
``d/2 + margin_far`` of the center line when it was built (from the cell grid); the
*near* list, filtered from it, those within ``d/2 + margin_near``. The state's
``disp_far``, ``disp_near`` bound how far any center-line point moved since each list
was built (``|dx| + |dy| + (l/2)|dtheta|`` per step or jump), so a list stays exact
while its margin exceeds that bound.

The grid is a CSR layout: obstacles sorted by cell, ``cell_start[c]:cell_start[c+1]``
indexes the obstacles of cell ``c = iy * n_cells + ix``.
"""

import math

import numpy as np

from . import jit
from .geometry import segment_distance_sq

#: Cells per band of the grid's two-pass sort (a band's counts and obstacles fit in cache).
BAND_CELLS = 1 << 14


@jit(nrt=True)
def build_cell_grid(xy, box, n_cells):
    """Sort obstacles ``xy`` (N, 2) in ``[0, box)^2`` into ``n_cells x n_cells`` cells.

    Returns ``(cell_start, order, sorted_xy)``: ``order`` lists obstacle indices cell by
    cell (by index within a cell), ``sorted_xy`` their positions in that order.

    A stable counting sort in two passes: into bands of rows (each band a sequential
    stream), then by cell within each band (a band's cells and obstacles fit in cache).
    One pass straight into the ``n_cells^2`` cells of a five-million-obstacle field
    misses the cache at every write: 1.4 s instead of 0.5 s for five million (measured
    side by side on the loaded 2-core machine; identical output). The bands are written
    into the output arrays themselves, each band then sorted in place through a scratch
    copy of its own size: no array of N temporaries (0.59-0.70x the time of sorting
    through full-size band arrays, same output; ``benchmarks/results/cell_grid_build.txt``).
    """
    n = xy.shape[0]
    cell = box / n_cells
    rows_per_band = max(1, BAND_CELLS // n_cells)
    n_bands = (n_cells + rows_per_band - 1) // rows_per_band
    band_start = np.zeros(n_bands + 1, dtype=np.int64)
    for i in range(n):
        band_start[_row(xy[i, 1], cell, n_cells) // rows_per_band + 1] += 1
    band_start = np.cumsum(band_start)
    # pass 1: index and position, band by band (by index within a band)
    order = np.empty(n, dtype=np.int64)
    sorted_xy = np.empty((n, 2))
    fill = band_start[:-1].copy()
    for i in range(n):
        band = _row(xy[i, 1], cell, n_cells) // rows_per_band
        slot = fill[band]
        fill[band] = slot + 1
        order[slot] = i
        sorted_xy[slot, 0] = xy[i, 0]
        sorted_xy[slot, 1] = xy[i, 1]
    # pass 2: by cell within each band, in place through a copy of the band
    cell_start = np.empty(n_cells * n_cells + 1, dtype=np.int64)
    band_cells = rows_per_band * n_cells
    next_slot = np.empty(band_cells, dtype=np.int64)
    largest = 0
    for band in range(n_bands):
        largest = max(largest, band_start[band + 1] - band_start[band])
    band_id = np.empty(largest, dtype=np.int64)
    band_xy = np.empty((largest, 2))
    band_cell = np.empty(largest, dtype=np.int32)  # band-local: < max(BAND_CELLS, n_cells)
    for band in range(n_bands):
        lo, hi = band_start[band], band_start[band + 1]
        first = band * band_cells
        n_here = min(band_cells, n_cells * n_cells - first)
        next_slot[:n_here] = 0
        for j in range(hi - lo):
            px, py = sorted_xy[lo + j, 0], sorted_xy[lo + j, 1]
            band_id[j] = order[lo + j]
            band_xy[j, 0] = px
            band_xy[j, 1] = py
            c = _row(py, cell, n_cells) * n_cells + _row(px, cell, n_cells) - first
            band_cell[j] = c
            next_slot[c] += 1
        offset = lo
        for c in range(n_here):
            count = next_slot[c]
            cell_start[first + c] = offset
            next_slot[c] = offset
            offset += count
        for j in range(hi - lo):
            slot = next_slot[band_cell[j]]
            next_slot[band_cell[j]] = slot + 1
            order[slot] = band_id[j]
            sorted_xy[slot, 0] = band_xy[j, 0]
            sorted_xy[slot, 1] = band_xy[j, 1]
    cell_start[n_cells * n_cells] = n
    return cell_start, order, sorted_xy


@jit(inline="always")
def _row(coordinate, cell, n_cells):
    """The grid row (or column) of a coordinate in ``[0, box)``."""
    return min(int(coordinate / cell), n_cells - 1)


@jit
def query_capsule(segment, origin, grid, box, out_x, out_y, out_id):
    """Obstacles closer than ``radius`` to the segment ``(x, y, ux, uy, half_length,
    radius)`` (its center, axis, half length) of the field's cell grid ``grid``
    (:class:`~.records.CellGrid`).

    ``(x, y)`` is in a local frame whose ``origin = (origin_x, origin_y)`` sits in
    ``[0, box)^2``; the positions written are in that frame, for the periodic image
    nearest the rod (the capsule spans less than half the box). Computing them as
    ``obstacle - (origin - image shift)`` keeps them exact when the origin lies on a
    coarse binary grid, so contacts see obstacle positions with the precision of the
    small local coordinates rather than of the box size.

    Walks the cell columns the capsule covers and, in each, only the rows within
    ``radius`` of the part of the segment above that column, so the cost grows with
    ``l / cell`` and not ``(l / cell)^2``. Writes the first ``len(out_x)`` obstacles
    found into ``out_x, out_y, out_id`` and returns how many there are: a count beyond
    the buffers' length means "grow them and query again" (buffers that grew here would
    be reassigned in the driver's loop: see the package docstring on reference counts).
    All three buffers must have one length.
    """
    x, y, ux, uy, half_length, radius = segment
    origin_x, origin_y = origin
    xy_sorted, ids_sorted, cell_start, n_cells = grid
    cell = box / n_cells
    cx = origin_x + x
    cy = origin_y + y
    ax = cx - half_length * ux
    ay = cy - half_length * uy
    bx = cx + half_length * ux
    by = cy + half_length * uy
    sx_lo = min(ax, bx)
    sx_hi = max(ax, bx)
    ix0 = math.floor((sx_lo - radius) / cell)
    ix1 = math.floor((sx_hi + radius) / cell)
    if ix1 - ix0 + 1 > n_cells:
        ix1 = ix0 + n_cells - 1
    r2 = radius * radius
    count = 0
    for ix in range(ix0, ix1 + 1):
        xa = max(ix * cell - radius, sx_lo)
        xb = min((ix + 1) * cell + radius, sx_hi)
        if xa > xb:
            xa = xb = min(max(ix * cell, sx_lo), sx_hi)
        if abs(ux) > 1e-12:
            slope = uy / ux
            ya = ay + (xa - ax) * slope
            yb = ay + (xb - ax) * slope
        else:
            ya = ay
            yb = by
        iy0 = math.floor((min(ya, yb) - radius) / cell)
        iy1 = math.floor((max(ya, yb) + radius) / cell)
        if iy1 - iy0 + 1 > n_cells:
            iy1 = iy0 + n_cells - 1
        wx = ix % n_cells
        to_local_x = origin_x - (ix - wx) // n_cells * box
        for iy in range(iy0, iy1 + 1):
            wy = iy % n_cells
            to_local_y = origin_y - (iy - wy) // n_cells * box
            c = wy * n_cells + wx
            for j in range(cell_start[c], cell_start[c + 1]):
                px = xy_sorted[j, 0] - to_local_x
                py = xy_sorted[j, 1] - to_local_y
                if segment_distance_sq(px - x, py - y, ux, uy, half_length) < r2:
                    if count < out_x.shape[0]:
                        out_x[count] = px
                        out_y[count] = py
                        out_id[count] = ids_sorted[j]
                    count += 1
    return count


@jit
def filter_near(rod, p, lists):
    """The near list: obstacles of the far list (``rod.n_far``) closer than ``d/2 + a +
    margin_near`` to the segment of the state record ``rod``, written into ``lists.near_*``
    (at least ``n_far`` long); returns their count. ``near_touch`` receives whether each
    touches the rod now (``q^2 < r^2``, NaN touching, as in the stepping loop), which the
    stepping loop keeps up to date so that it knows a contact's first step.
    """
    reach = p.radius + p.margin_near
    reach2 = reach * reach
    r2 = p.radius * p.radius
    x, y, ux, uy, h = rod.x, rod.y, rod.ux, rod.uy, p.half_length
    far_x, far_y, far_id = lists.far_x, lists.far_y, lists.far_id
    near_x, near_y, near_id, near_touch = lists.near_x, lists.near_y, lists.near_id, \
        lists.near_touch
    n_near = 0
    for j in range(rod.n_far):
        q2 = segment_distance_sq(far_x[j] - x, far_y[j] - y, ux, uy, h)
        if q2 < reach2:
            near_x[n_near] = far_x[j]
            near_y[n_near] = far_y[j]
            near_id[n_near] = far_id[j]
            near_touch[n_near] = not q2 >= r2
            n_near += 1
    return n_near
