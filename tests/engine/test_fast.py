"""method="fast": coarse steps through sustained contacts, checked against the exact method."""

import math

import numpy as np
import pytest

import rodfall

from .scenes import assert_same_samples, center, cradle, obstacles, rod_point

ALPHA = math.radians(30)


def _slide_on(n_supports, alpha=ALPHA, T=2.0, method="fast"):
    p = rodfall.Params(l=30.0, rho_l2=0.01)
    x, y = center(p)
    below = -(0.5 * p.d + 1e-6)
    s_list = [0.0] if n_supports == 1 else [-7.5, 7.5]
    xy = obstacles(*[rod_point(x, y, alpha, s, below) for s in s_list])
    return rodfall.simulate(p, obstacles=xy, state=rodfall.State(x, y, alpha, 0, 0, 0),
                            T=T, sample_dt=1e-3, method=method)


def test_fast_slides_down_two_supports_at_g_sin_alpha():
    alpha = math.radians(30)
    fast = _slide_on(2, alpha)
    assert fast.stats["coarse_steps"] > 0
    assert fast.stats["steps_integrated"] < 0.1 * 2_000_000
    late = fast.t > 0.05
    along = -(fast.vx * math.cos(alpha) + fast.vy * math.sin(alpha))
    slope = np.polyfit(fast.t[late], along[late], 1)[0]
    # the contacts do not resist sliding: that direction moves as in velocity Verlet
    assert slope == pytest.approx(math.sin(alpha), rel=1e-9)
    exact = _slide_on(2, alpha, method="exact")
    for name in ("x", "y"):
        np.testing.assert_allclose(getattr(fast, name), getattr(exact, name), rtol=0,
                                   atol=1e-7, err_msg=name)


def test_fast_follows_a_rod_tipping_off_a_single_obstacle():
    exact = _slide_on(1, method="exact")
    fast = _slide_on(1, method="fast")
    assert fast.stats["steps_integrated"] < 0.2 * exact.stats["steps_integrated"]
    # slow motion over 2 time units: same within 1e-4 of the distance slid (~1)
    for name in ("x", "y", "theta"):
        np.testing.assert_allclose(getattr(fast, name), getattr(exact, name), rtol=0,
                                   atol=1e-4, err_msg=name)


def test_fast_settles_into_the_cradle_like_exact():
    p, xy, state = cradle()
    exact = rodfall.simulate(p, obstacles=xy, state=state, T=2.0, method="exact")
    fast = rodfall.simulate(p, obstacles=xy, state=state, T=2.0, method="fast")
    assert exact.trapped
    assert fast.trapped
    # The settling oscillation is damped by the dashpot from GENTLE_SPEED down to the
    # trapping speed over ~8000 steps (exact: t_trap = 0.514); backward Euler removes
    # that residue within a step, so fast traps up to 0.01 earlier, at the same place.
    assert exact.t_trap - 0.01 <= fast.t_trap <= exact.t_trap
    assert fast.y_trap == pytest.approx(exact.y_trap, abs=1e-9)
    np.testing.assert_allclose(fast.final_state[:3], exact.final_state[:3], rtol=0, atol=1e-8)
    assert fast.stats["steps_integrated"] < 0.1 * exact.stats["steps_integrated"]


def test_fast_keeps_impacts_exact():
    """A bounce is shorter than the settling time: fast is the exact method there."""
    p = rodfall.Params(l=30.0, rho_l2=0.01, g=0.0)
    x, y = center(p)
    xy = obstacles((x + 3.0, y - 0.5 - 1e-3))
    state = rodfall.State(x, y, 0.0, 0.0, -1.0, 0.0)
    kwargs = {"obstacles": xy, "state": state, "T": 0.01, "sample_dt": 1e-4}
    fast = rodfall.simulate(p, method="fast", **kwargs)
    exact = rodfall.simulate(p, method="exact", **kwargs)
    assert fast.stats["coarse_steps"] == 0
    assert_same_samples(fast, exact, rtol=1e-12)


def test_fast_and_exact_give_consistent_descent_speeds():
    """A small seeded ensemble: mean descent speeds within three combined standard errors
    (two would fail one correct method in twenty)."""
    p = rodfall.Params(l=30.0, rho_l2=5.0)
    speeds = {"exact": [], "fast": []}
    for seed in range(24):
        for method in speeds:
            traj = rodfall.simulate(p, seed=seed, T=60.0, sample_dt=0.1, method=method)
            speeds[method].append(traj.fall_distance / traj.t_end)
    a, b = np.array(speeds["exact"]), np.array(speeds["fast"])
    se = math.sqrt(a.var(ddof=1) / a.size + b.var(ddof=1) / b.size)
    assert abs(a.mean() - b.mean()) < 3 * se


def test_fast_keeps_a_spinning_rod_on_the_obstacle_it_slides_over():
    """Sliding at 2 while spinning at 0.3 curves the contact path (kappa ~ 1): the
    overlap (~1e-9) survives the coarse steps only because they follow that curvature."""
    p = rodfall.Params(l=30.0, rho_l2=0.01)
    x, y = center(p)
    xy = obstacles(rod_point(x, y, 0.0, 0.0, -(0.5 * p.d + 1e-6)))
    state = rodfall.State(x, y, 0.0, 2.0, 0.0, 0.3)
    runs = {m: rodfall.simulate(p, obstacles=xy, state=state, T=1.0, sample_dt=1e-3, method=m)
            for m in ("exact", "fast")}
    exact, fast = runs["exact"], runs["fast"]
    assert exact.stats["contact_steps"] > 990_000  # in contact nearly throughout
    assert fast.stats["contact_steps"] == pytest.approx(exact.stats["contact_steps"], rel=2e-3)
    assert fast.stats["contact_episodes"] <= exact.stats["contact_episodes"]
    assert fast.stats["steps_integrated"] < 0.01 * exact.stats["steps_integrated"]
    for name in ("x", "y", "theta"):
        np.testing.assert_allclose(getattr(fast, name), getattr(exact, name), rtol=0,
                                   atol=2e-4, err_msg=name)


def test_fast_steps_a_long_rod_sliding_over_an_obstacle_in_long_steps():
    """A 1000 d rod slides along its axis at 500 over one obstacle for 500 d while it
    tips: the side contact's geometry is linear in the slide, so its steps are bounded
    by rotation and the end of the side, not by a fixed move (0.005 d: 20 dt here)."""
    alpha = math.radians(30)
    p = rodfall.Params(l=1000.0, rho_l2=0.01)
    x, y = center(p)
    xy = obstacles(rod_point(x, y, alpha, -450.0, -(0.5 * p.d + 1e-6)))
    speed = 500.0
    state = rodfall.State(x, y, alpha, -speed * math.cos(alpha), -speed * math.sin(alpha), 0)
    runs = {m: rodfall.simulate(p, obstacles=xy, state=state, T=1.0, sample_dt=1e-3, method=m)
            for m in ("exact", "fast")}
    exact, fast = runs["exact"], runs["fast"]
    assert np.all(exact.n_contacts[10:] == 1)  # in contact from t = 0.01 to the end
    np.testing.assert_array_equal(fast.n_contacts[10:], exact.n_contacts[10:])
    covered = fast.stats["steps_coarse_covered"] / fast.stats["coarse_steps"]
    assert covered > 200
    assert fast.stats["steps_integrated"] < 0.01 * exact.stats["steps_integrated"]
    for name in ("x", "y"):  # moved 433 and 250
        np.testing.assert_allclose(getattr(fast, name), getattr(exact, name), rtol=0,
                                   atol=1e-7, err_msg=name)
    # the velocity changes by up to 0.77 over the run (gravity, tipping)
    for name, atol in (("vx", 5e-5), ("vy", 5e-5), ("omega", 5e-7), ("theta", 5e-9)):
        np.testing.assert_allclose(getattr(fast, name), getattr(exact, name), rtol=0,
                                   atol=atol, err_msg=name)
