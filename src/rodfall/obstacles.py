"""Obstacle fields in the periodic box (Poisson points, square and triangular lattices)
and their cell grid.

A lattice is periodic in the box only when both box translations ``(L, 0)`` and
``(0, L)`` are lattice vectors. :func:`lattice_geometry` builds the lattice nearest the
ideal one (spacing from ``rho``, turned by ``field_angle``) that has this property: the
box vectors in the ideal lattice's coordinates, ``C = L B^-1``, rounded to an integer
matrix ``K`` (the best of the integer matrices within 2 of ``C`` in every entry), and the
lattice built from it, ``B' = L K^-1``, holding ``N = det K`` points. The square lattice
at angle 0 (or any multiple of pi/4) and the triangular one at angle 0 keep their rows
exactly along the box's axes; a triangular lattice cannot tile a square box exactly
(``i`` is not in ``Q(sqrt -3)``), so it is strained slightly. The errors of the lattice
built against the ideal one (density, the anisotropy of the strain, the angle) are
returned, each below ``1.5 / sqrt(N)`` for ``N >= 100`` (tested) and under 1% from
``N = 10^4`` on (the paper's box at ``rho l^2 >= 1``).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field

import numpy as np

from ._kernels.geometry import closest_point
from ._kernels.neighbors import build_cell_grid, query_capsule
from ._kernels.records import CellGrid
from .params import ParameterError, Params, check_random_field

__all__ = ["LatticeGeometry", "ObstacleField", "closest_points", "field_obstacles",
           "lattice_geometry", "lattice_points", "lattice_spacing", "random_obstacles",
           "validate_obstacles"]

#: Weight of the angle error (radians) against the density and shape errors when the
#: integer lattice is chosen: a row turned by ``delta`` drifts ``n delta`` spacings over a
#: box length, so the angle is held tighter than the density.
ANGLE_WEIGHT = 4.0
#: Entries of ``K`` tried on either side of ``round(C)``.
SEARCH_RADIUS = 2


def random_obstacles(params: Params, rng: np.random.Generator) -> np.ndarray:
    """``N = round(rho L^2)`` independent uniform points in ``[0, L)^2``, shape (N, 2);
    refuses ``N = 0`` (:func:`~rodfall.params.check_random_field`)."""
    check_random_field(params)
    xy = rng.uniform(0.0, params.box, size=(params.n_obstacles, 2))
    # uniform() may return the upper bound after rounding; keep the half-open box.
    np.copyto(xy, 0.0, where=xy >= params.box)
    return xy


def field_obstacles(params: Params, rng: np.random.Generator) -> np.ndarray:
    """The obstacle field of ``params.field``, shape (N, 2), positions in ``[0, L)``.

    ``"poisson"``: :func:`random_obstacles` (the same draws from ``rng``, so Poisson runs
    keep their fields). A lattice: :func:`lattice_points` translated by a uniform random
    offset in the box (two draws from ``rng``), then each point displaced by a Gaussian of
    standard deviation ``field_disorder`` times :func:`lattice_spacing` (``2 N`` draws,
    none when it is 0), wrapped into the box.
    """
    if params.field == "poisson":
        return random_obstacles(params, rng)
    check_random_field(params)
    xy = lattice_points(lattice_geometry(params))
    xy += rng.uniform(0.0, params.box, size=2)
    if params.field_disorder > 0.0:
        xy += rng.normal(0.0, params.field_disorder * lattice_spacing(params), size=xy.shape)
    np.mod(xy, params.box, out=xy)
    np.copyto(xy, 0.0, where=xy >= params.box)
    return xy


def lattice_spacing(params: Params) -> float:
    """Nearest-neighbour distance of the ideal lattice of density ``rho`` (units of ``d``):
    ``1/sqrt(rho)`` (square), ``sqrt(2 / (sqrt(3) rho))`` (triangular); for a Poisson
    field, ``1/sqrt(rho)``."""
    if params.field == "triangular":
        return math.sqrt(2.0 / (math.sqrt(3.0) * params.rho))
    return 1.0 / math.sqrt(params.rho)


@dataclass(frozen=True)
class LatticeGeometry:
    """A lattice commensurate with the periodic box, and how it differs from the ideal.

    Attributes
    ----------
    kind : str
        ``"square"`` or ``"triangular"``.
    box : float
        Box side ``L`` (``d``).
    counts : ndarray of int, shape (2, 2)
        ``K``: column ``j`` holds the coordinates of the box vector ``L e_j`` in the basis.
    basis : ndarray, shape (2, 2)
        The lattice built, its primitive vectors as columns (``d``): ``L K^-1``.
    n_points : int
        Points in the box, ``det K``.
    density_error : float
        ``N / (rho L^2) - 1``.
    shape_error : float
        Ratio of the principal stretches from the ideal to the lattice built, minus 1 (0:
        the ideal shape, only scaled and turned).
    angle_error : float
        Rotation (radians) from the ideal to the lattice built (polar decomposition).
    """

    kind: str
    box: float
    counts: np.ndarray
    basis: np.ndarray
    n_points: int
    density_error: float
    shape_error: float
    angle_error: float

    @property
    def angle(self) -> float:
        """Angle of the first primitive vector against the x axis (radians)."""
        return math.atan2(self.basis[1, 0], self.basis[0, 0])


def _ideal_basis(kind: str, spacing: float, angle: float) -> np.ndarray:
    second = 0.5 * math.pi if kind == "square" else math.pi / 3.0
    return spacing * np.array([[math.cos(angle), math.cos(angle + second)],
                               [math.sin(angle), math.sin(angle + second)]])


def _errors(ideal: np.ndarray, built: np.ndarray) -> tuple[float, float, float]:
    """(density, shape, angle) errors of ``built`` against ``ideal`` (bases as columns)."""
    w, s, vt = np.linalg.svd(built @ np.linalg.inv(ideal))
    rotation = w @ vt
    density = 1.0 / (s[0] * s[1]) - 1.0
    return float(density), float(s[0] / s[1] - 1.0), math.atan2(rotation[1, 0], rotation[0, 0])


def lattice_geometry(params: Params) -> LatticeGeometry:
    """The lattice of ``params`` (``field`` square or triangular) commensurate with the box.

    Of the integer matrices ``K`` within :data:`SEARCH_RADIUS` of ``C = L B^-1`` in every
    entry (``B``: the ideal basis), the one of smallest ``max(|density error|, |shape
    error|, ANGLE_WEIGHT |angle error|)``; ties go to the first in a fixed order, so a
    ``Params`` always gives the same lattice. Deterministic: the run's seed only offsets
    and displaces it (:func:`field_obstacles`).
    """
    if params.field not in ("square", "triangular"):
        raise ParameterError(f"field must be 'square' or 'triangular' for a lattice, got "
                             f"{params.field!r}")
    return _lattice_geometry(params.field, params.box, lattice_spacing(params),
                             params.field_angle, params.rho_l2)


@functools.lru_cache(maxsize=64)
def _lattice_geometry(kind: str, box: float, spacing: float, angle: float,
                      rho_l2: float) -> LatticeGeometry:
    ideal = _ideal_basis(kind, spacing, angle)
    center = np.rint(box * np.linalg.inv(ideal))
    steps = np.arange(-SEARCH_RADIUS, SEARCH_RADIUS + 1)
    best: tuple[float, np.ndarray, tuple[float, float, float]] | None = None
    for d00 in steps:
        for d01 in steps:
            for d10 in steps:
                for d11 in steps:
                    k = center + np.array([[d00, d01], [d10, d11]])
                    det = k[0, 0] * k[1, 1] - k[0, 1] * k[1, 0]
                    if det < 1:
                        continue
                    errs = _errors(ideal, box * np.linalg.inv(k))
                    cost = max(abs(errs[0]), abs(errs[1]), ANGLE_WEIGHT * abs(errs[2]))
                    if best is None or cost < best[0] - 1e-15:
                        best = (cost, k, errs)
    if best is None:
        raise ParameterError(f"rho_l2 = {rho_l2:g} is too low for a {kind} lattice in the "
                             f"box (no integer lattice fits it)")
    _, k, errs = best
    counts = k.astype(np.int64)
    n = int(counts[0, 0] * counts[1, 1] - counts[0, 1] * counts[1, 0])
    basis = box * np.linalg.inv(k)
    for array in (counts, basis):
        array.flags.writeable = False  # shared by the cache
    return LatticeGeometry(kind, box, counts, basis, n, *errs)


def lattice_points(geometry: LatticeGeometry) -> np.ndarray:
    """The ``N`` points of the lattice in ``[0, L)^2``, shape (N, 2), one at the origin.

    The basis is reduced to the Hermite normal form ``U K = [[h1, h12], [0, h2]]``
    (``U`` unimodular): the points lie on ``h2`` rows ``y = j L / h2`` of ``h1`` points each,
    ``x = (i - j h12 / h2) L / h1`` (mod L).
    """
    (a, b), (c, e) = (int(v) for v in geometry.counts[0]), (int(v) for v in geometry.counts[1])
    g, s, t = _extended_gcd(a, c)
    h1, h12, h2 = g, s * b + t * e, (a * e - b * c) // g
    if h1 * h2 != geometry.n_points or h2 <= 0:
        raise ValueError(f"inconsistent lattice counts {geometry.counts.tolist()}")
    box = geometry.box
    j = np.repeat(np.arange(h2), h1)
    i = np.tile(np.arange(h1), h2)
    x = np.mod((i - j * (h12 / h2)) * (box / h1), box)
    y = j * (box / h2)
    xy = np.column_stack((x, y))
    np.copyto(xy, 0.0, where=xy >= box)
    return xy


def _extended_gcd(a: int, b: int) -> tuple[int, int, int]:
    """``(g, s, t)`` with ``g = gcd(a, b) > 0`` and ``s a + t b = g``."""
    old_r, r, old_s, s, old_t, t = a, b, 1, 0, 0, 1
    while r:
        q = old_r // r
        old_r, r = r, old_r - q * r
        old_s, s = s, old_s - q * s
        old_t, t = t, old_t - q * t
    if old_r < 0:
        old_r, old_s, old_t = -old_r, -old_s, -old_t
    return old_r, old_s, old_t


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
        return int(self.xy.shape[0])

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
        grid = CellGrid(self.sorted_xy, self.sorted_ids, self.cell_start, self.n_cells)
        while True:
            px, py, ids = np.empty(capacity), np.empty(capacity), np.empty(capacity, np.int64)
            count = query_capsule(
                (x - ox, y - oy, math.cos(theta), math.sin(theta), half_length, radius),
                (0.0, 0.0), grid, self.box, px, py, ids)
            if count <= capacity:
                break
            capacity = count  # the buffers held only the first ones: query again
        pos = np.column_stack((px[:count] + ox, py[:count] + oy))
        return pos, ids[:count].copy()
