"""The figures beyond the paper (long rods, ordered fields, disks) draw the tables given."""

from __future__ import annotations

import numpy as np
import pandas as pd
from figure_helpers import line_by_gid, xy

from rodfall.figures import field_speeds, long_rods

RHOS = np.array([5.0, 50.0, 500.0])


def test_long_rods_draws_speeds_the_left_fraction_and_orientation():
    speeds = pd.DataFrame({"source": ["paper"] * 3 + ["fast"] * 3 + ["exact", "fast, k = 8e+09"],
                           "l": [1e4] * 3 + [1e5] * 3 + [1e5, 1e5],
                           "rho_l2": [*RHOS, *RHOS, 5.0, 500.0],
                           "v": [100.0, 300.0, 200.0, 900.0, 3000.0, 4000.0, 950.0, 4100.0],
                           "v_se": [1.0] * 8})
    left = pd.DataFrame({"l": [1e5] * 3, "rho_l2": RHOS, "n": [32] * 3,
                         "frac_left": [0.0, 0.25, 0.75]})
    orient = pd.DataFrame({"l": [1e5] * 4, "rho_l2": [500.0] * 4, "quarter": [1, 2, 3, 4],
                           "sin_mean": [0.6, 0.8, 0.9, 0.95], "sin_se": [0.01] * 4})
    _, axes = long_rods.draw(speeds, left, orient, v_guard=5590.0)
    x, y = xy(line_by_gid(axes["a"], "speed l=100000"))
    np.testing.assert_allclose(x, RHOS)
    np.testing.assert_allclose(y, [900.0, 3000.0, 4000.0])
    x, y = xy(line_by_gid(axes["a"], "exact spot"))
    np.testing.assert_allclose([x[0], y[0]], [5.0, 950.0])
    _, y = xy(line_by_gid(axes["a"], "guard speed"))
    np.testing.assert_allclose(y, 5590.0)
    _, y = xy(line_by_gid(axes["a"], "speed fast, k = 8e+09"))
    np.testing.assert_allclose(y, [4100.0])
    x, y = xy(line_by_gid(axes["b"], "left l=100000"))
    np.testing.assert_allclose(y, [0.0, 0.25, 0.75])
    assert [t.get_text() for t in axes["c"].get_legend().get_texts()] == [r"$\rho l^2=500$"]


def _summary(**cols):
    base = {"rho_l2": RHOS, "plateau_speed": [10.0, 5.0, 8.0], "plateau_speed_se": [0.1] * 3,
            "n_trapped": [0, 8, 32], "n_runs": [32] * 3}
    return pd.DataFrame(base | cols)


def test_lattice_figure_draws_each_field_beside_poisson():
    square = _summary(field=["square"] * 3, field_angle=[0.0] * 3, field_disorder=[0.1] * 3)
    tri = _summary(field=["triangular"] * 3, field_angle=[np.pi / 8] * 3,
                   field_disorder=[0.0] * 3, plateau_speed=[1.0, 2.0, 3.0])
    poisson = _summary(plateau_speed=[9.0, 4.0, 7.0])
    _, axes = field_speeds.draw_lattice(pd.concat([square, tri]), poisson)
    _, y = xy(line_by_gid(axes[0, 0], r"speed square $\sigma=0.1$, angle 0"))
    np.testing.assert_allclose(y, [10.0, 5.0, 8.0])
    _, y = xy(line_by_gid(axes[0, 1], r"speed triangular $\sigma=0$, angle $\pi/8$"))
    np.testing.assert_allclose(y, [1.0, 2.0, 3.0])
    _, y = xy(line_by_gid(axes[1, 0], "trapped square Poisson"))
    np.testing.assert_allclose(y, [0.0, 0.25, 1.0])


def test_obstacle_size_figure_draws_speed_and_trapping_against_the_gap():
    table = pd.concat([_summary(l=[100.0] * 3, obstacle_radius=[0.0] * 3, gap=[20.0, 5.0, 0.5]),
                       _summary(l=[100.0] * 3, obstacle_radius=[2.0] * 3, gap=[16.0, 1.0, -3.5],
                                n_trapped=[1, 16, 32])])
    _, (ax_v, ax_t) = field_speeds.draw_obstacle_size(table)
    _, y = xy(line_by_gid(ax_v, "speed l=100 a=2"))
    np.testing.assert_allclose(y, [10.0, 5.0, 8.0])
    x, y = xy(line_by_gid(ax_t, "trapped l=100 a=2"))  # a gap <= 0 is not drawn
    np.testing.assert_allclose(x, [16.0, 1.0])
    np.testing.assert_allclose(y, [1 / 32, 0.5])
