"""The exact method (free-flight jumps) reproduces stepping every dt to rounding."""

import numpy as np
import pytest

import rodfall

from .scenes import assert_same_samples, cradle

COLUMNS = ("x", "y", "theta", "vx", "vy", "omega")


def _both(params, **kwargs):
    exact = rodfall.simulate(params, method="exact", **kwargs)
    verlet = rodfall.simulate(params, method="verlet", **kwargs)
    return exact, verlet


@pytest.mark.parametrize(
    ("l", "rho_l2", "seed", "T", "vx_std", "episodes"),
    [(10.0, 5.0, 3, 4.0, 2.0, 2), (30.0, 5.0, 3, 6.0, 1.0, 2), (300.0, 30.0, 1, 5.0, 2.0, 1)],
)
def test_exact_matches_verlet_over_collisions(l, rho_l2, seed, T, vx_std, episodes):
    """Same samples to 1e-9 of their scale through the windows' collisions.

    Contacts amplify rounding differences (measured: a 1e-15 perturbation of a
    step-every-dt run grows 10^2-10^4 times per collision), so the windows hold the
    collisions that rounding survives; beyond them the methods agree statistically.
    """
    p = rodfall.Params(l=l, rho_l2=rho_l2)
    exact, verlet = _both(p, seed=seed, T=T, sample_dt=0.01, vx_std=vx_std)
    assert verlet.stats["contact_episodes"] == episodes
    assert exact.stats["contact_episodes"] == episodes
    assert exact.stats["steps_integrated"] < 0.01 * verlet.stats["steps_integrated"]
    assert_same_samples(exact, verlet)


def test_exact_matches_verlet_across_the_periodic_edges():
    """A rod straddling the corner of the box collides with obstacles wrapped around it."""
    p = rodfall.Params(l=10.0, rho_l2=5.0, g=0.0, box_factor=5.0, allow_dense=True)
    L = p.box
    rng = np.random.default_rng(5)
    xy = rng.uniform(0, L, size=(p.n_obstacles, 2))
    state = rodfall.State(L - 0.3, L - 0.2, 0.7, 2.0, 1.5, 0.3)
    xy = xy[[np.hypot(*(np.mod(q - (L - 0.3, L - 0.2) + L / 2, L) - L / 2)) > 7 for q in xy]]
    exact, verlet = _both(p, obstacles=xy, state=state, T=5.5, sample_dt=0.01)
    assert verlet.stats["contact_episodes"] >= 1
    assert verlet.x.max() > L + 3 or verlet.x.min() < -3  # it crossed into an image box
    assert_same_samples(exact, verlet)


def test_exact_matches_verlet_on_a_run_that_ends_trapped():
    """Settling takes 9 contact episodes: the samples agree to the rounding amplified by
    them, and the trapping time (a threshold crossing of a decaying oscillation) to a
    few tens of steps."""
    p, xy, state = cradle()
    exact, verlet = _both(p, obstacles=xy, state=state, T=2.0, sample_dt=1e-3)
    assert exact.trapped
    assert verlet.trapped
    assert exact.t_trap == pytest.approx(verlet.t_trap, abs=1e-4)
    assert exact.y_trap == pytest.approx(verlet.y_trap, abs=1e-9)
    assert_same_samples(exact, verlet, rtol=1e-9, columns=("x", "y", "theta"))
    assert_same_samples(exact, verlet, rtol=2e-5, columns=("vx", "vy", "omega"))


def test_jumps_are_most_of_a_dilute_run():
    p = rodfall.Params(l=10.0, rho_l2=0.1)
    traj = rodfall.simulate(p, seed=1, T=50.0)
    s = traj.stats
    assert s["steps_integrated"] + s["steps_jumped"] == 50_000_000
    assert s["steps_jumped"] > 0.99 * 50_000_000
    assert s["n_jumps"] < s["steps_jumped"] / 1000
