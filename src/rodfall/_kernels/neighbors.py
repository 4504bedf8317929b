"""Neighbour lists: the cell grid over the periodic box, the capsule query that builds
the far list, and the near list filtered from it.

Lists are two-level and conservative. The *far* list holds every obstacle within
``d/2 + margin_far`` of the center line when it was built (from the cell grid); the
*near* list, filtered from it, those within ``d/2 + margin_near``. The state's
``disp_far``, ``disp_near`` bound how far any center-line point moved since each list
was built (``|dx| + |dy| + (l/2)|dtheta|`` per step or jump), so a list stays exact
while its margin exceeds that bound.

The grid is a CSR layout: obstacles sorted by cell, ``cell_start[c]:cell_start[c+1]``
indexes the obstacles of cell ``c = ix * n_cells + iy`` (column by column). It is sorted
lazily, one strip of columns at a time: a query that reaches an unsorted strip returns
``-(strip + 1)`` before reading anything, and the caller sorts that strip and asks again.
"""

import math

from . import jit
from .geometry import segment_distance_sq

#: Most column strips of a cell grid (each sorted the first time a query reaches it).
MAX_STRIPS = 64


@jit(inline="always")
def _column(x, cell, n_cells):
    """Cell column (or row) of coordinate ``x`` in ``[0, box)``."""
    return min(int(x / cell), n_cells - 1)


@jit
def assign_strips(xy, box, n_cells, strip_cols, strip_start, strip_ids, cell_start):
    """Bucket obstacles ``xy`` (N, 2) by column strip: the grid's eager part.

    Strip ``s`` holds the cell columns ``[s strip_cols, (s + 1) strip_cols)``. Writes the
    strips' offsets into ``strip_start`` (n_strips + 1,), the obstacle indices strip by
    strip (by index within a strip) into ``strip_ids`` (N,), and the offsets at each
    strip's first cell (and at the end) of ``cell_start`` (n_cells^2 + 1,), so that a
    strip sorted later (:func:`sort_strip`) ends where the next one begins.
    """
    cell = box / n_cells
    n_strips = strip_start.size - 1
    strip_start[:] = 0
    for i in range(xy.shape[0]):
        strip_start[_column(xy[i, 0], cell, n_cells) // strip_cols + 1] += 1
    for s in range(n_strips):
        strip_start[s + 1] += strip_start[s]
    for s in range(n_strips + 1):
        cell_start[min(s * strip_cols, n_cells) * n_cells] = strip_start[s]
    fill = strip_start  # used as the strips' next free slot, then shifted back
    for i in range(xy.shape[0]):
        s = _column(xy[i, 0], cell, n_cells) // strip_cols
        strip_ids[fill[s]] = i
        fill[s] += 1
    for s in range(n_strips, 0, -1):
        strip_start[s] = strip_start[s - 1]
    strip_start[0] = 0


@jit
def sort_strip(strip, xy, box, n_cells, strip_cols, strip_start, strip_ids, cell_start,
               order, sorted_xy, slots):
    """Sort the obstacles of column strip ``strip`` into its cells (a counting sort).

    Cells are numbered column by column, ``c = ix * n_cells + iy``, so a strip's cells
    and obstacles are contiguous: ``cell_start[c]:cell_start[c + 1]`` indexes into
    ``order`` (obstacle indices, by index within a cell) and ``sorted_xy`` (their
    positions). ``slots`` is scratch of at least ``strip_cols * n_cells``.

    A field is sorted strip by strip as the rod reaches them: a run that never crosses
    the box sideways leaves most of the 64 unsorted (a whole sort took 100-130 ns per
    obstacle here, 0.5-0.7 s for the paper's five million).
    """
    cell = box / n_cells
    first_col = strip * strip_cols
    n_here = min(strip_cols, n_cells - first_col) * n_cells
    first = first_col * n_cells
    lo, hi = strip_start[strip], strip_start[strip + 1]
    for c in range(n_here):
        slots[c] = 0
    for k in range(lo, hi):
        i = strip_ids[k]
        c = ((_column(xy[i, 0], cell, n_cells) - first_col) * n_cells
             + _column(xy[i, 1], cell, n_cells))
        slots[c] += 1
    offset = lo
    for c in range(n_here):
        count = slots[c]
        cell_start[first + c] = offset
        slots[c] = offset
        offset += count
    for k in range(lo, hi):
        i = strip_ids[k]
        c = ((_column(xy[i, 0], cell, n_cells) - first_col) * n_cells
             + _column(xy[i, 1], cell, n_cells))
        slot = slots[c]
        slots[c] = slot + 1
        order[slot] = i
        sorted_xy[slot, 0] = xy[i, 0]
        sorted_xy[slot, 1] = xy[i, 1]


@jit
def query_capsule(x, y, origin_x, origin_y, ux, uy, half_length, radius, xy_sorted,
                  ids_sorted, cell_start, n_cells, strip_cols, strip_sorted, box, out_x, out_y,
                  out_id):
    """Obstacles closer than ``radius`` to the segment of center ``(x, y)``.

    ``(x, y)`` is in a local frame whose origin sits at ``(origin_x, origin_y)`` in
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
    All three buffers must have one length. A negative return ``-(s + 1)`` means "column
    strip ``s`` is not sorted yet" (``strip_sorted[s] == 0``): sort it and query again.
    """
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
        wx = ix % n_cells
        if strip_sorted[wx // strip_cols] == 0:
            return -(wx // strip_cols + 1)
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
        to_local_x = origin_x - (ix - wx) // n_cells * box
        for iy in range(iy0, iy1 + 1):
            wy = iy % n_cells
            to_local_y = origin_y - (iy - wy) // n_cells * box
            c = wx * n_cells + wy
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
def filter_near(x, y, ux, uy, h, reach, far_x, far_y, far_id, n_far, near_x, near_y, near_id):
    """The near list: obstacles of the far list closer than ``reach`` to the segment,
    written into ``near_x, near_y, near_id`` (at least ``n_far`` long); returns their count.
    """
    reach2 = reach * reach
    n_near = 0
    for j in range(n_far):
        if segment_distance_sq(far_x[j] - x, far_y[j] - y, ux, uy, h) < reach2:
            near_x[n_near] = far_x[j]
            near_y[n_near] = far_y[j]
            near_id[n_near] = far_id[j]
            n_near += 1
    return n_near
