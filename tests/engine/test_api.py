"""Input checking, the neighbour query, and the HDF5 round trip."""

import math

import numpy as np
import pytest

import rodfall

from .scenes import center, obstacles


def _brute_force(xy, box, x, y, theta, h, radius):
    ux, uy = math.cos(theta), math.sin(theta)
    d = np.mod(xy - (x, y) + box / 2, box) - box / 2  # nearest image
    s = np.clip(d @ (ux, uy), -h, h)
    q = np.hypot(d[:, 0] - s * ux, d[:, 1] - s * uy)
    return set(np.nonzero(q < radius)[0])


@pytest.mark.parametrize(("n", "h", "radius"), [(2000, 5.0, 3.0), (20000, 120.0, 1.5),
                                                 (50, 30.0, 10.0)])
def test_neighbour_query_matches_brute_force_including_periodic_images(n, h, radius):
    box = 1000.0
    rng = np.random.default_rng(n)
    xy = rng.uniform(0, box, size=(n, 2))
    field = rodfall.ObstacleField(xy, box)
    for _ in range(30):
        x, y = rng.uniform(-0.1 * box, 1.1 * box, size=2)  # also outside the box
        x, y = (rng.choice([x, 1.0, box - 1.0]), rng.choice([y, 2.0, box - 2.0]))
        theta = rng.uniform(-10, 10)
        pos, ids = field.near_segment(x, y, theta, h, radius)
        assert set(ids.tolist()) == _brute_force(xy, box, x, y, theta, h, radius)
        # positions are the images nearest the rod
        assert np.all(np.hypot(pos[:, 0] - x, pos[:, 1] - y) <= h + radius + 1e-9)


def test_paper_scale_field_fits_in_memory():
    p = rodfall.Params(l=10000.0, rho_l2=500.0, allow_dense=False)
    assert p.n_obstacles == 5_000_000
    xy = rodfall.random_obstacles(p, np.random.default_rng(0))
    field = rodfall.ObstacleField(xy, p.box)
    assert field.nbytes < 400e6
    pos, _ = field.near_segment(0.5 * p.box, 0.5 * p.box, 0.3, 5000.0, 50.0)
    assert 0 < len(pos) < 200  # expected ~ rho * 2 * 50 * 1e4 = 50


def test_bad_obstacles_and_states_are_refused():
    p = rodfall.Params(l=10.0, rho_l2=0.1)
    x, y = center(p)
    with pytest.raises(rodfall.ParameterError, match="shape"):
        rodfall.simulate(p, obstacles=np.zeros((4, 3)), T=1.0)
    with pytest.raises(rodfall.ParameterError, match="finite"):
        rodfall.simulate(p, obstacles=np.array([[1.0, np.nan]]), T=1.0)
    with pytest.raises(rodfall.ParameterError, match="overlaps"):
        rodfall.simulate(p, obstacles=obstacles((x + 2, y + 0.3)),
                         state=rodfall.State(x, y, 0, 0, 0, 0), T=1.0)
    with pytest.raises(rodfall.ParameterError, match=r"State\.vx"):
        rodfall.State(x, y, 0, np.inf, 0, 0)
    with pytest.raises(rodfall.ParameterError, match=r"State\.x .*2\^40"):
        rodfall.State(1e300, y, 0, 0, 0, 0)
    with pytest.raises(rodfall.ParameterError, match=r"State\.theta .*real"):
        rodfall.State(x, y, "0", 0, 0, 0)
    assert rodfall.State(np.asarray(x), np.float32(y), 0, 0, 0, 0).x == x
    with pytest.raises(rodfall.ParameterError, match="real numbers"):
        rodfall.simulate(p, obstacles=np.array([[1.0 + 1j, 2.0]]), T=1.0,
                         state=rodfall.State(x, y, 0, 0, 0, 0))
    with pytest.raises(rodfall.ParameterError, match="method"):
        rodfall.simulate(p, seed=1, T=1.0, method="rk4")
    with pytest.raises(rodfall.ParameterError, match="sample_dt"):
        rodfall.simulate(p, seed=1, T=1.0, sample_dt=1.5e-6)
    with pytest.raises(rodfall.ParameterError, match=r"^T "):
        rodfall.simulate(p, seed=1, T=-1.0)


def test_a_blown_up_run_ends_as_left_domain_not_in_nan_samples():
    # dt far above the contact's stability limit: the rod rattling between two obstacles
    # gains energy every bounce until an overlap passes d/4
    p = rodfall.Params(l=10.0, rho_l2=0.1, g=0.0, dt=2e-4, force_dt=True)
    x, y = center(p)
    traj = rodfall.simulate(p, obstacles=obstacles((x, y - 0.6), (x, y + 0.6)),
                            state=rodfall.State(x, y, 0, 0, -20.0, 0), T=0.4, sample_dt=2e-4)
    assert traj.outcome == "left_domain"
    assert traj.t_end < 0.4
    assert traj.stats["exit_overlap"] > 0.25
    assert traj.stats["exit_normal_speed"] > 20.0
    assert np.isfinite(traj.final_state).all()
    assert np.isfinite(traj.y).all()


def test_simulate_refuses_bad_arguments_naming_them():
    p = rodfall.Params(l=10.0, rho_l2=1.0)
    for kwargs, name in [({"vx_std": -1.0}, "vx_std"), ({"vx_std": math.nan}, "vx_std"),
                         ({"omega_std": -1.0}, "omega_std"), ({"T": "1"}, "T"),
                         ({"sample_dt": 2.0}, "sample_dt")]:
        with pytest.raises(rodfall.ParameterError, match=rf"^{name} "):
            rodfall.simulate(p, seed=1, **({"T": 1.0} | kwargs))
    with pytest.raises(rodfall.ParameterError, match=r"rodfall\.Params"):
        rodfall.simulate({"l": 10.0, "rho_l2": 1.0}, seed=1, T=1.0)  # type: ignore[arg-type]
    with pytest.raises(rodfall.ParameterError, match=r"rodfall\.State"):
        rodfall.simulate(p, seed=1, T=1.0, state=(1.0, 2.0, 0, 0, 0, 0))  # type: ignore[arg-type]
    # numpy scalars are numbers like any other; a float32 dt stays a divisor of T
    assert rodfall.Params(l=np.float32(10.0), rho_l2=np.int64(1)) == p
    assert rodfall.Params(l=10.0, rho_l2=1.0, dt=np.float32(1e-6)).dt == 1e-6
    with pytest.raises(rodfall.ParameterError, match=r"^T .*> 0"):
        rodfall.simulate(p, seed=1, T=0.0)


def test_a_start_too_fast_to_resolve_contacts_is_refused():
    """Moving a contact radius or more per dt, a rod steps over obstacles unseen (a
    vx_std of 1e7 once ran a whole field without one contact)."""
    p = rodfall.Params(l=10.0, rho_l2=5.0)
    with pytest.raises(rodfall.ParameterError, match="contact radii in its first dt"):
        rodfall.simulate(p, seed=2, T=0.2, vx_std=1e7)
    x, y = center(p)
    free = rodfall.Params(l=10.0, rho_l2=1e-3)
    with pytest.raises(rodfall.ParameterError, match=r"move 0\.2 contact radii"):
        rodfall.simulate(free, obstacles=np.empty((0, 2)), T=0.1,
                         state=rodfall.State(x, y, 0, 0, 0, 2e4))  # its tips at 1e5 d per t
    assert rodfall.simulate(p, seed=2, T=0.2, vx_std=1e3).stats["contact_steps"] > 0
    # the limit is the start's: gravity may take a free fall past it (1e5 d per t at T)
    fall = rodfall.simulate(rodfall.Params(l=10.0, rho_l2=1e-3, g=1e6), T=0.1,
                            obstacles=np.empty((0, 2)), state=rodfall.State(x, y, 0, 0, 0, 0))
    assert fall.vy[-1] == pytest.approx(-1e5)


def test_a_random_field_of_no_obstacle_is_refused_and_a_given_empty_one_runs():
    """N = round(rho_l2 box_factor^2): rho_l2 = 1e-6 drew 0 obstacles, and the rod fell
    freely for a density that asked for some."""
    sparse = rodfall.Params(l=30.0, rho_l2=1e-6)
    with pytest.raises(rodfall.ParameterError,
                       match=r"= 0 obstacles: raise rho_l2 above 0.5 / box_factor\^2 = 5e-05"):
        rodfall.simulate(sparse, seed=1, T=0.1)
    x, y = center(sparse)
    with pytest.raises(rodfall.ParameterError, match="0 obstacles"):
        rodfall.simulate(sparse, seed=1, T=0.1, state=rodfall.State(x, y, 0, 0, 0, 0))
    one = rodfall.Params(l=30.0, rho_l2=6e-5)  # N = round(0.6) = 1
    assert one.n_obstacles == 1
    assert rodfall.simulate(one, seed=1, T=0.1).t_end == pytest.approx(0.1)
    free = rodfall.simulate(sparse, obstacles=np.empty((0, 2)), T=0.1,
                            state=rodfall.State(x, y, 0, 0, 0, 0))
    assert free.vy[-1] == pytest.approx(-0.1)


def test_trajectory_round_trips_through_hdf5(tmp_path):
    p = rodfall.Params(l=30.0, rho_l2=5.0, T=3.0)
    traj = rodfall.simulate(p, seed=5)
    path = traj.save(tmp_path / "run.h5")
    assert not list(tmp_path.glob(".*tmp*"))
    back = rodfall.Trajectory.load(path)
    assert back.params == p
    assert back.seed == 5
    assert back.version == rodfall.__version__
    for name in ("t", "x", "y", "theta", "vx", "vy", "omega", "n_contacts", "final_state"):
        np.testing.assert_array_equal(getattr(back, name), getattr(traj, name))
    assert back.stats == traj.stats
    assert (back.trapped, back.t_end) == (traj.trapped, traj.t_end)
