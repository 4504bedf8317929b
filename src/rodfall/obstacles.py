"""Obstacle fields: random uniform points in the periodic box, and their cell grid."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ._kernels.geometry import closest_point
from ._kernels.neighbors import build_cell_grid, query_capsule
from .params import ParameterError, Params, check_random_field


def random_obstacles(params: Params, rng: np.random.Generator) -> np.ndarray:
    """``N = round(rho L^2)`` independent uniform points in ``[0, L)^2``, shape (N, 2);
    refuses ``N = 0`` (:func:`~rodfall.params.check_random_field`)."""
    check_random_field(params)
    xy = rng.uniform(0.0, params.box, size=(params.n_obstacles, 2))
    # uniform() may return the upper bound after rounding; keep the half-open box.
    np.copyto(xy, 0.0, where=xy >= params.box)
    return xy


def closest_points(x: float, y: float, theta: float, half_length: float,
                   points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Closest center-line points of a rod at ``(x, y, theta)`` to ``points`` (k, 2).

    Returns ``(s, q)``, each of shape (k,): the axial coordinate in ``[-l/2, l/2]`` of
    the closest point and the distance to it (no periodic images: pass the nearest).
    """
    ux, uy = math.cos(theta), math.sin(theta)
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    s = np.empty(len(pts))
    q = np.empty(len(pts))
    for i, (px, py) in enumerate(pts):
        s[i], _, _, q2 = closest_point(px - x, py - y, ux, uy, half_length)
        q[i] = math.sqrt(q2)
    return s, q


def validate_obstacles(xy: np.ndarray, box: float) -> np.ndarray:
    """Check a user-supplied obstacle array; return it as a C-contiguous float64 (N, 2).

    Positions outside ``[0, L)`` are wrapped into the box (the field is periodic); an
    array already inside it is returned as it is (no copy when it is C-contiguous).
    """
    if np.iscomplexobj(xy) or not np.issubdtype(np.asarray(xy).dtype, np.number):
        raise ParameterError(f"obstacles must be real numbers, got dtype "
                             f"{np.asarray(xy).dtype}")
    arr = np.asarray(xy, dtype=np.float64)
    if arr.ndim != 2 or arr.shape[1] != 2:
        raise ParameterError(f"obstacles must have shape (N, 2), got {arr.shape}")
    if arr.size:
        lo, hi = arr.min(), arr.max()
        if not (math.isfinite(lo) and math.isfinite(hi)):
            raise ParameterError("obstacles must be finite (found NaN or inf)")
        if lo < 0.0 or hi >= box:  # wrapping leaves positions inside the box unchanged
            arr = np.mod(arr, box)
            np.copyto(arr, 0.0, where=arr >= box)
    return np.ascontiguousarray(arr)


@dataclass
class ObstacleField:
    """Obstacles of one run, sorted into a cell grid for neighbour queries.

    Cells have side about ``1 / sqrt(rho)`` (one obstacle per cell on average), never
    fewer than 4 per box side, so memory stays ``O(N)``: the paper's densest, longest
    case (five million obstacles) takes about 200 MB.
    """

    xy: np.ndarray
    box: float
    n_cells: int = field(init=False)
    cell_start: np.ndarray = field(init=False, repr=False)
    sorted_xy: np.ndarray = field(init=False, repr=False)
    sorted_ids: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        self.xy = validate_obstacles(self.xy, self.box)
        n = self.xy.shape[0]
        self.n_cells = max(4, min(int(math.sqrt(max(n, 1))), 1 << 15))
        self.cell_start, self.sorted_ids, self.sorted_xy = build_cell_grid(
            self.xy, self.box, self.n_cells)

    def __len__(self) -> int:
        return self.xy.shape[0]

    @property
    def nbytes(self) -> int:
        """Memory held by the field and its grid, in bytes."""
        return (self.xy.nbytes + self.cell_start.nbytes + self.sorted_xy.nbytes
                + self.sorted_ids.nbytes)

    def near_segment(self, x: float, y: float, theta: float, half_length: float,
                     radius: float) -> tuple[np.ndarray, np.ndarray]:
        """Obstacles within ``radius`` of the segment of center ``(x, y)``, angle ``theta``.

        Returns ``(positions, ids)``: positions are the periodic images nearest the rod,
        in the same (unwrapped) frame as ``(x, y)``.
        """
        ox = math.floor(x / self.box) * self.box
        oy = math.floor(y / self.box) * self.box
        capacity = 16
        while True:
            px, py, ids = np.empty(capacity), np.empty(capacity), np.empty(capacity, np.int64)
            count = query_capsule(
                x - ox, y - oy, 0.0, 0.0, math.cos(theta), math.sin(theta), half_length,
                radius, self.sorted_xy, self.sorted_ids, self.cell_start, self.n_cells,
                self.box, px, py, ids)
            if count <= capacity:
                break
            capacity = count  # the buffers held only the first ones: query again
        pos = np.column_stack((px[:count] + ox, py[:count] + oy))
        return pos, ids[:count].copy()
