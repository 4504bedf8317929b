"""The cell grid (``_kernels.neighbors.build_cell_grid``) against numpy's stable sort."""

import math

import numpy as np
import pytest

from rodfall._kernels.neighbors import BAND_CELLS, build_cell_grid


def _reference(xy: np.ndarray, box: float, n_cells: int) -> tuple[np.ndarray, ...]:
    cell = box / n_cells
    col = np.minimum((xy[:, 0] / cell).astype(np.int64), n_cells - 1)
    row = np.minimum((xy[:, 1] / cell).astype(np.int64), n_cells - 1)
    index = row * n_cells + col
    order = np.argsort(index, kind="stable")
    cell_start = np.searchsorted(index[order], np.arange(n_cells * n_cells + 1))
    return cell_start, order, xy[order]


@pytest.mark.parametrize(("n", "n_cells"), [
    (0, 4), (1, 4), (37, 4),          # one band holds the whole grid
    (5000, 70),                       # several rows per band, a short last band
    (20000, BAND_CELLS // 2 + 3),     # one row per band, rows longer than half a band
    (3000, BAND_CELLS + 5),           # one row per band, rows longer than a band
])
def test_grid_is_the_stable_sort_by_cell(n: int, n_cells: int) -> None:
    rng = np.random.default_rng(n + n_cells)
    box = 7.3 * n_cells
    xy = rng.uniform(0.0, box, size=(n, 2))
    if n >= 4:  # the box's edges and cell boundaries, and several in one cell
        xy[0] = (math.nextafter(box, 0.0), math.nextafter(box, 0.0))
        xy[1] = (0.0, 0.0)
        xy[2] = (box / n_cells, 2.0 * box / n_cells)
        xy[3] = xy[1] + 1e-9
    got = build_cell_grid(xy, box, n_cells)
    for have, want in zip(got, _reference(xy, box, n_cells), strict=True):
        np.testing.assert_array_equal(have, want)
