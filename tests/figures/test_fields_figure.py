"""The fields in Fig. 1 style (figures/fields.py) and `rodfall animate` drawing obstacles of
finite size at their size (figures/animation.py)."""

import math

import numpy as np
import pytest
from matplotlib.collections import EllipseCollection, PatchCollection, PathCollection

import rodfall
from rodfall.figures import animation, fields
from rodfall.obstacles import closest_points, lattice_spacing


def _obstacles(ax):
    (coll,) = [c for c in ax.collections if c.get_gid() == "obstacles"]
    return coll


def test_each_panel_is_a_free_start_in_its_field():
    fig = fields.draw_fields()
    axes = [ax for ax in fig.axes if ax.get_visible()]
    assert len(axes) == len(fields.PANELS) == 6
    for ax, panel in zip(axes, fields.PANELS, strict=True):
        p = panel.params
        config = fields.configuration(panel)
        assert len(config.obstacles) > 3
        _, q = closest_points(config.x, config.y, config.theta, 0.5 * p.l, config.obstacles)
        assert q.min() > p.contact_radius  # the rod starts free
        coll = _obstacles(ax)
        if p.obstacle_radius > 0:  # disks of radius a, to scale
            assert isinstance(coll, PatchCollection)
            assert {round(path.get_extents().width, 9) for path in coll.get_paths()} == {2.0}
        else:
            assert len(coll.get_offsets()) == len(config.obstacles)
        if p.field != "poisson" and p.field_angle == 0.0 and p.field_disorder == 0.0:
            # rows along x: the obstacles' y take few values, a row spacing apart
            rows = np.unique(np.round(config.obstacles[:, 1], 6))
            gaps = np.diff(rows)
            expected = lattice_spacing(p) * (1.0 if p.field == "square" else math.sqrt(3) / 2)
            np.testing.assert_allclose(gaps, expected, rtol=0.01)


@pytest.mark.parametrize("radius", [0.0, 2.0])
def test_animation_draws_finite_obstacles_at_their_size(radius):
    p = rodfall.Params(l=20.0, rho_l2=3.0, obstacle_radius=radius)
    traj = rodfall.simulate(p, seed=4, T=2.0, method="fast")
    fig, update = animation.scene(traj)
    update(len(traj.t) - 1)
    coll = _obstacles(fig.axes[0])
    near = coll.get_offsets()
    i = len(traj.t) - 1
    expect, _ = rodfall.ObstacleField(rodfall.start.run_obstacles(p, traj.seed), p.box) \
        .near_segment(traj.x[i], traj.y[i], traj.theta[i], 0.5 * p.l, 1.0)
    assert len(near) > 0
    assert {tuple(o) for o in expect} <= {tuple(o) for o in near}
    if radius:
        assert isinstance(coll, EllipseCollection)
        np.testing.assert_array_equal(coll.get_widths(), np.full(len(near), 2 * radius))
        np.testing.assert_array_equal(coll.get_heights(), np.full(len(near), 2 * radius))
    else:
        assert isinstance(coll, PathCollection)
