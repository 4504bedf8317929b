"""Hand-made scenes with known answers: trapping, sliding, periodic images, seeds."""

import math

import numpy as np
import pytest

import rodfall
from rodfall.params import TRAP_TIME
from rodfall.start import run_obstacles, seed_sequences

from .scenes import center, cradle, obstacles, rod_point


def test_rod_in_a_three_contact_cradle_is_trapped_after_half_a_time_unit():
    p, xy, state = cradle()
    traj = rodfall.simulate(p, obstacles=xy, state=state, T=3.0, sample_dt=1e-3)
    assert traj.trapped
    # settling takes a few damping times (2m/eta ~ 4e-4) plus the 0.5 of the rule
    assert TRAP_TIME < traj.t_trap < TRAP_TIME + 0.05
    assert traj.t[-1] <= traj.t_trap
    assert abs(traj.y_trap) < 1e-5  # the initial gap plus the static overlap
    assert np.all(traj.n_contacts[traj.t > 0.05] == 3)


def test_rod_sliding_on_one_obstacle_is_not_trapped():
    alpha = math.radians(30)
    p = rodfall.Params(l=30.0, rho_l2=0.01)
    x, y = center(p)
    xy = obstacles(rod_point(x, y, alpha, 0.0, -(0.5 * p.d + 1e-6)))
    traj = rodfall.simulate(p, obstacles=xy, state=rodfall.State(x, y, alpha, 0, 0, 0),
                            T=2.0, sample_dt=1e-3)
    assert not traj.trapped
    assert np.all(traj.n_contacts[traj.t > 0.05] == 1)


def test_rod_on_two_obstacles_slides_down_its_axis_at_g_sin_alpha():
    """Frictionless supports along a line parallel to the axis: a = g sin(alpha)."""
    alpha = math.radians(30)
    p = rodfall.Params(l=30.0, rho_l2=0.01)
    x, y = center(p)
    below = -(0.5 * p.d + 1e-6)
    xy = obstacles(rod_point(x, y, alpha, -7.5, below), rod_point(x, y, alpha, 7.5, below))
    traj = rodfall.simulate(p, obstacles=xy, state=rodfall.State(x, y, alpha, 0, 0, 0),
                            T=2.0, sample_dt=1e-3)
    assert not traj.trapped
    late = traj.t > 0.05
    assert np.all(traj.n_contacts[late] == 2)
    along = -(traj.vx * math.cos(alpha) + traj.vy * math.sin(alpha))
    slope = np.polyfit(traj.t[late], along[late], 1)[0]
    assert slope == pytest.approx(p.g * math.sin(alpha), rel=1e-4)
    np.testing.assert_allclose(traj.omega[late], 0.0, atol=1e-6)


def test_resting_on_two_level_obstacles_counts_as_trapped():
    """Frictionless, horizontal, at rest on two supports: slow and in contact."""
    p = rodfall.Params(l=10.0, rho_l2=0.01)
    x, y = center(p)
    below = -(0.5 * p.d + 1e-6)
    xy = obstacles(rod_point(x, y, 0, -3, below), rod_point(x, y, 0, 3, below))
    traj = rodfall.simulate(p, obstacles=xy, state=rodfall.State(x, y, 0, 0, 0, 0), T=1.0)
    assert traj.trapped


def test_rod_across_the_box_edge_feels_obstacles_on_the_other_side():
    p = rodfall.Params(l=10.0, rho_l2=0.01)
    L = p.box
    # rod center just left of x = L; its right end reaches x = L + 4.5, i.e. x = 4.5
    xy = obstacles((3.0, 0.5 * L - 0.5 - 1e-3))
    state = rodfall.State(L - 1.0, 0.5 * L, 0.0, 0.0, -1.0, 0.0)
    hit = rodfall.simulate(p, obstacles=xy, state=state, T=0.05, sample_dt=1e-3)
    assert hit.stats["contact_episodes"] == 1
    assert hit.final_state[4] > -0.6  # the image obstacle took momentum...
    assert hit.final_state[5] > 0.1  # ...and, hit right of center from below, spins it up
    miss = rodfall.simulate(p, obstacles=obstacles((3.0 + L / 2, 0.1)), state=state,
                            T=0.05, sample_dt=1e-3)
    assert miss.stats["contact_episodes"] == 0


@pytest.mark.parametrize("shift", [(3, 0), (0, -2), (-5, 7)])
def test_unwrapped_start_in_an_image_box_gives_the_translated_trajectory(shift):
    p = rodfall.Params(l=30.0, rho_l2=5.0)
    base = rodfall.simulate(p, seed=11, T=3.0, sample_dt=0.01)
    s0 = base.final_state  # not used; the start is the box center
    del s0
    xy = rodfall.random_obstacles(p, np.random.default_rng(seed_sequences(11)[0]))
    start = rodfall.State(base.x[0] + shift[0] * p.box, base.y[0] + shift[1] * p.box,
                          base.theta[0], base.vx[0], base.vy[0], base.omega[0])
    moved = rodfall.simulate(p, obstacles=xy, state=start, T=3.0, sample_dt=0.01)
    assert base.stats["contact_episodes"] >= 1
    np.testing.assert_allclose(moved.x - shift[0] * p.box, base.x, rtol=0, atol=1e-6)
    np.testing.assert_allclose(moved.y - shift[1] * p.box, base.y, rtol=0, atol=1e-6)
    np.testing.assert_allclose(moved.theta, base.theta, rtol=0, atol=1e-9)


def test_same_seed_same_run_and_different_seeds_differ():
    p = rodfall.Params(l=30.0, rho_l2=5.0)
    a = rodfall.simulate(p, seed=7, T=2.0)
    b = rodfall.simulate(p, seed=7, T=2.0)
    c = rodfall.simulate(p, seed=8, T=2.0)
    for name in ("x", "y", "theta", "vx", "vy", "omega"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    assert a.theta[0] != c.theta[0]
    assert a.vx[0] != c.vx[0]


def test_random_start_follows_the_paper():
    p = rodfall.Params(l=300.0, rho_l2=30.0)
    starts = [rodfall.simulate(p, seed=s, T=1e-3, sample_dt=1e-3) for s in range(40)]
    theta = np.array([t.theta[0] for t in starts])
    assert np.all((theta >= 0) & (theta < math.pi))
    assert all(t.x[0] == t.y[0] == 0.5 * p.box and t.vy[0] == 0.0 for t in starts)
    vx = np.array([t.vx[0] for t in starts])
    omega = np.array([t.omega[0] for t in starts])
    assert 0.5 < vx.std() < 1.5
    assert 0.5 / p.l < omega.std() < 1.5 / p.l
    assert all(t.n_contacts[0] == 0 for t in starts)


def test_a_field_with_no_free_start_is_redrawn_from_the_next_child_seed():
    p = rodfall.Params(l=30.0, rho_l2=30.0)
    seed = 149  # its first field has an obstacle within d/2 of the box center
    first = rodfall.random_obstacles(
        p, np.random.default_rng(seed_sequences(seed)[0]))
    c = 0.5 * p.box
    assert np.min(np.hypot(first[:, 0] - c, first[:, 1] - c)) < 0.5 * p.d
    traj = rodfall.simulate(p, seed=seed, T=1.0)
    assert traj.stats["field_redraws"] >= 1
    assert traj.n_contacts[0] == 0
    xy = run_obstacles(p, seed)
    assert np.min(np.hypot(xy[:, 0] - c, xy[:, 1] - c)) >= 0.5 * p.d
    start = rodfall.State(traj.x[0], traj.y[0], traj.theta[0], traj.vx[0], 0.0, traj.omega[0])
    again = rodfall.simulate(p, obstacles=xy, state=start, T=1.0)
    np.testing.assert_array_equal(again.y, traj.y)
    # a seed whose first field is fine keeps it
    assert rodfall.simulate(p, seed=148, T=1e-3, sample_dt=1e-3).stats["field_redraws"] == 0
