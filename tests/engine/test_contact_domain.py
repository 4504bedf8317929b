"""How deep and how fast contacts go, and runs that leave the soft contact's domain.

Every run records its largest overlap (``stats["max_overlap"]``, in d) and the largest
normal approach speed of a contact at its first step (``stats["max_normal_speed"]``, in
sqrt(g d)). An overlap past half the contact distance (d/4 for point obstacles) ends the
run as ``outcome == "left_domain"``. Checked against the damped spring's analytic
solution for a head-on impact of a horizontal rod on one obstacle under its center
(no torque, so the effective mass is m).
"""

import json
import math

import h5py
import numpy as np
import pytest

import rodfall
from rodfall import batch
from rodfall.batch import LANES, simulate_many
from rodfall.trajectory import Trajectory

from .scenes import center, obstacles
from .test_batch import assert_same_run, dense_runs

GAP = 1e-3  # the obstacle's distance from the rod's surface at the start, in d


def head_on(speed, g=0.0, dt=1e-6, T=2e-4, method="exact"):
    """A horizontal rod falling at ``speed`` onto an obstacle under its center."""
    p = rodfall.Params(l=30.0, rho_l2=0.01, g=g, dt=dt)
    x, y = center(p)
    xy = obstacles((x, y - 0.5 * p.d - GAP))
    state = rodfall.State(x, y, 0.0, 0.0, -speed, 0.0)
    return p, rodfall.simulate(p, obstacles=xy, state=state, T=T, sample_dt=dt,
                               method=method)


def spring(p):
    """``(gamma, omega_d)`` of the damped spring ``m delta'' = -k delta - eta delta'``."""
    gamma = p.eta / (2.0 * p.m)
    return gamma, math.sqrt(p.k / p.m - gamma**2)


def overlap(p, v0, t):
    """The overlap ``delta(t)`` of an impact at ``v0`` that began at ``t = 0``."""
    gamma, omega = spring(p)
    return v0 / omega * math.exp(-gamma * t) * math.sin(omega * t)


def approach_speed(p, v0, t):
    gamma, omega = spring(p)
    return v0 * math.exp(-gamma * t) * (math.cos(omega * t) - gamma / omega * math.sin(omega * t))


def largest_overlap(p, v0):
    """The damped spring's peak overlap, where ``delta' = 0``."""
    gamma, omega = spring(p)
    return overlap(p, v0, math.atan2(omega, gamma) / omega)


@pytest.mark.parametrize("method", ["exact", "verlet", "fast"])
def test_max_overlap_of_a_slow_impact_is_the_damped_springs_peak(method):
    """At 10 sqrt(g d) the peak overlap is ~4e-4 d. Velocity Verlet with the dashpot's
    velocity-dependent force is first order in ``eta dt / m`` (``test_collisions``), so the
    recorded peak is within ``eta dt / m`` (5e-3 here) of the analytic one and the error
    halves with dt; sampling the flat peak at steps adds only ``(omega dt)^2 / 8``."""
    v0 = 10.0
    errors = []
    for dt in (2e-6, 1e-6):
        p, traj = head_on(v0, dt=dt, method=method)
        assert traj.outcome == "ran_to_T"
        expected = largest_overlap(p, v0) / p.d
        errors.append(traj.stats["max_overlap"] / expected - 1.0)
        assert abs(errors[-1]) < p.eta * dt / p.m
        # the first step's approach speed: the impact speed (no force acted yet)
        assert traj.stats["max_normal_speed"] == pytest.approx(v0, rel=1e-12)
    assert errors[0] / errors[1] == pytest.approx(2.0, rel=0.2)


def test_speeds_are_in_sqrt_g_d_and_no_contact_records_zero():
    v0 = 10.0
    p, traj = head_on(v0, g=4.0)
    # the fall through the gap adds g t ~ 4e-4 to the speed
    assert traj.stats["max_normal_speed"] == pytest.approx(v0 / math.sqrt(p.g * p.d), rel=1e-4)
    assert traj.stats["max_overlap"] == pytest.approx(largest_overlap(p, v0) / p.d, rel=5e-3)
    p, traj = head_on(-1.0, g=0.0)  # moving away from the obstacle
    assert traj.stats["contact_steps"] == 0
    assert traj.stats["max_overlap"] == traj.stats["max_normal_speed"] == 0.0


@pytest.mark.parametrize("method", ["exact", "verlet", "fast"])
def test_an_impact_past_a_quarter_d_ends_the_run_as_left_domain(method):
    """At 8000 sqrt(g d) the damped spring would overlap by 0.30 d: the run ends at the
    first step past d/4, with that contact's overlap and approach speed."""
    v0 = 8000.0
    p, traj = head_on(v0, method=method)
    assert traj.outcome == "left_domain"
    assert not traj.trapped
    assert math.isnan(traj.t_trap)
    assert math.isnan(traj.y_trap)
    # the contact began when the rod crossed the gap; the run ends within the step that
    # passed d/4
    gamma, omega = spring(p)
    t0 = GAP / v0
    lo, hi = 0.0, math.atan2(omega, gamma) / omega
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if overlap(p, v0, mid) < 0.25 * p.d else (lo, mid)
    t_exit = t0 + lo
    assert 0.0 <= traj.t_end - t_exit < p.dt * (1 + 1e-6)
    s = traj.stats
    assert 0.25 <= s["exit_overlap"] <= 0.25 + v0 * p.dt / p.d
    assert s["max_overlap"] == s["exit_overlap"]
    assert s["max_normal_speed"] == pytest.approx(v0, rel=1e-12)
    # v_n is taken at the half-kicked velocity: the spring's speed half a step before
    assert s["exit_normal_speed"] == pytest.approx(
        approach_speed(p, v0, traj.t_end - t0 - 0.5 * p.dt), rel=p.eta * p.dt / p.m)
    # the samples run to the end, the final state is where it left
    assert traj.t[-1] == pytest.approx(traj.t_end)
    assert traj.final_state[1] == pytest.approx(traj.y[-1])
    assert traj.y[0] - traj.final_state[1] == pytest.approx(GAP + s["exit_overlap"], rel=1e-3)


def test_a_left_domain_run_round_trips_through_its_file(tmp_path):
    _, traj = head_on(8000.0)
    back = Trajectory.load(traj.save(tmp_path / "run.h5"))
    assert back.outcome == "left_domain"
    assert back.stats == traj.stats
    assert back.t_end == traj.t_end
    np.testing.assert_array_equal(back.final_state, traj.final_state)


def test_a_run_file_of_format_1_loads_with_its_outcome_and_nan_contact_stats(tmp_path):
    _, traj = head_on(10.0)
    path = traj.save(tmp_path / "old.h5")
    with h5py.File(path, "r+") as f:  # as format 1 wrote it
        f.attrs["format_version"] = 1
        del f.attrs["outcome"]
        stats = {k: v for k, v in traj.stats.items()
                 if k not in ("max_overlap", "max_normal_speed")}
        f.attrs["stats"] = json.dumps(stats)
    back = Trajectory.load(path)
    assert back.outcome == "ran_to_T"
    assert math.isnan(back.stats["max_overlap"])
    assert math.isnan(back.stats["max_normal_speed"])


def blowing_up(n):
    """Runs whose dt (1e-4, 2.2 sqrt(m/k)) is past velocity Verlet's stability limit: their
    contacts gain energy until an overlap passes d/4 (most within T = 5)."""
    p = rodfall.Params(l=10.0, rho_l2=10.0, dt=1e-4, force_dt=True)
    return [{"params": p, "seed": seed, "T": 5.0, "sample_dt": 1e-2} for seed in range(n)]


def test_runs_leaving_the_domain_in_lanes_are_simulates_runs(monkeypatch):
    monkeypatch.setattr(batch, "MIN_BUSY", 1)  # every run in hand takes its steps in lanes
    runs = [*blowing_up(LANES // 2), *dense_runs(LANES // 2, T=1.0)]
    got = dict(simulate_many(runs))
    left = 0
    for i, spec in enumerate(runs):
        alone = rodfall.simulate(**spec)
        assert got[i].outcome == alone.outcome
        assert_same_run(got[i], alone)
        if alone.outcome == "left_domain":
            left += 1
            assert got[i].stats["max_overlap"] >= got[i].stats["exit_overlap"] > 0.25
    assert left >= LANES // 4
    assert sum(got[i].stats["lane_steps"] for i in range(LANES // 2)) > 0
