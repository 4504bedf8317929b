"""The cell grid (``_kernels.neighbors.build_cell_grid``) against numpy's stable sort."""

import math

import numpy as np
import pytest

from rodfall._kernels import neighbors
from rodfall._kernels.neighbors import build_cell_grid


def _reference(xy: np.ndarray, box: float, n_cells: int) -> tuple[np.ndarray, ...]:
    cell = box / n_cells
    col = np.minimum((xy[:, 0] / cell).astype(np.int64), n_cells - 1)
    row = np.minimum((xy[:, 1] / cell).astype(np.int64), n_cells - 1)
    index = row * n_cells + col
    order = np.argsort(index, kind="stable")
    cell_start = np.searchsorted(index[order], np.arange(n_cells * n_cells + 1))
    return cell_start, order, xy[order]


def _field(n: int, n_cells: int) -> tuple[np.ndarray, float]:
    rng = np.random.default_rng(n + n_cells)
    box = 7.3 * n_cells
    xy = rng.uniform(0.0, box, size=(n, 2))
    if n >= 4:  # the box's edges and cell boundaries, and several in one cell
        xy[0] = (math.nextafter(box, 0.0), math.nextafter(box, 0.0))
        xy[1] = (0.0, 0.0)
        xy[2] = (box / n_cells, 2.0 * box / n_cells)
        xy[3] = xy[1] + 1e-9
    return xy, box


@pytest.mark.parametrize(("n", "n_cells"), [
    (0, 4), (1, 4), (37, 4),   # one band holds the whole grid
    (40000, 300),              # 54 rows per band, the last band 30 rows
    (60000, 2236),             # the paper's densest field's layout: 7 rows per band,
])                             # 320 bands, the last one 3 rows
def test_grid_is_the_stable_sort_by_cell(n: int, n_cells: int) -> None:
    xy, box = _field(n, n_cells)
    got = build_cell_grid(xy, box, n_cells)
    for have, want in zip(got, _reference(xy, box, n_cells), strict=True):
        np.testing.assert_array_equal(have, want)


@pytest.mark.parametrize(("n", "n_cells", "band_cells"), [
    (500, 10, 64),     # 6 rows per band, a last band of 4
    (700, 20, 16),     # one row per band, rows longer than a band
    (300, 9, 9),       # one row per band, exactly
    (50, 3, 1 << 14),  # one band
])
def test_band_logic_with_small_bands(n: int, n_cells: int, band_cells: int,
                                     monkeypatch: pytest.MonkeyPatch) -> None:
    """The same sort in plain Python (numpy's bounds checks on every index) with bands of
    a few cells, so that many bands, one-row bands and rows longer than a band are
    exercised on small fields."""
    monkeypatch.setattr(neighbors, "BAND_CELLS", band_cells)
    monkeypatch.setattr(neighbors, "_row", neighbors._row.py_func)
    xy, box = _field(n, n_cells)
    got = build_cell_grid.py_func(xy, box, n_cells)
    for have, want in zip(got, _reference(xy, box, n_cells), strict=True):
        np.testing.assert_array_equal(have, want)
