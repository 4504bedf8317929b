"""Stationarity of the descent speed: synthetic runs with known speeds, and its flag."""

import math

import numpy as np
import pytest

from rodfall.analysis.stationarity import (
    STATIONARY_Z,
    condition_stationarity,
    run_displacement,
    speed_stationarity,
    stationarity_table,
)

T = 1000.0
GRID = np.geomspace(0.01, T, 43)  # an export's thinned record grid: log-spaced, T kept


def _record(fall_of_t, trapped=False, t_end=T):
    t = GRID[t_end >= GRID]
    return {"t_coarse": t, "vbar_y": -fall_of_t(t) / t, "trapped": trapped,
            "t_end": float(t[-1])}


def _runs(rng, n, speed, accel=0.0, noise=0.05):
    """Runs falling at ``speed (1 + noise z_r) + accel t``: cumulative speed v + accel t/2."""
    out = []
    for z in rng.standard_normal(n):
        v = speed * (1 + noise * z)
        out.append(_record(lambda t, v=v: v * t + 0.5 * accel * t**2))
    return out


def test_constant_speeds_are_stationary_and_exact():
    rng = np.random.default_rng(2)
    s = condition_stationarity(_runs(rng, 32, 50.0))
    assert s.stationary == "yes"
    assert s.n == 32
    assert (s.t_half, s.t_end) == (T / 2, T)
    # each run falls at a constant speed: both cumulative speeds and the late one agree
    assert s.speed_half == pytest.approx(s.speed_end, rel=1e-9)
    assert s.speed_late == pytest.approx(s.speed_end, rel=1e-9)
    assert abs(s.rise) < 1e-9


def test_a_steady_acceleration_is_measured_and_flagged_rising():
    rng = np.random.default_rng(3)
    accel = 0.01  # speed 50 -> 60 over the window: cumulative 52.5 at T/2, 55 at T
    s = condition_stationarity(_runs(rng, 32, 50.0, accel=accel))
    base = np.mean([-r["vbar_y"][0] for r in _runs(np.random.default_rng(3), 32, 50.0)])
    # T is on the grid; T/2 is not: a linear interpolation of the fall (accel t^2 / 2)
    # over the grid step h around it is off by at most accel h^2 / 8
    h = np.diff(GRID)[np.searchsorted(GRID, T / 2) - 1]
    off = accel * h**2 / 8 / (T / 2)
    assert s.speed_half == pytest.approx(base + accel * T / 4, abs=off)
    assert s.speed_end == pytest.approx(base + accel * T / 2, rel=1e-9)
    # the late half's mean speed is the speed at 3T/4
    assert s.speed_late == pytest.approx(base + accel * 3 * T / 4, abs=2 * off)
    assert s.rise == pytest.approx(2.5 / (base + 2.5), abs=2 * off / base)
    assert s.stationary == "rising"
    assert s.rise_z > STATIONARY_Z


def test_paired_error_is_the_scatter_of_per_run_rises():
    rng = np.random.default_rng(4)
    half, end = rng.normal(100, 10, 32), None
    end = 2 * half + rng.normal(0, 4, 32)  # same speed, noisy second half
    s = speed_stationarity(half, end, 10.0, 20.0)
    d = end / 20 - half / 10
    assert s.rise_z == pytest.approx(d.mean() / (d.std(ddof=1) / math.sqrt(32)))
    # far smaller than the unpaired quadrature sum: the speeds share their first half
    assert s.rise_se * s.speed_half < 0.5 * math.hypot(s.speed_half_se, s.speed_end_se)


def test_flag_is_calibrated_on_stationary_ensembles():
    # no drift, each run's two halves at independent speeds (the first half's and the
    # second's fluctuate): |z| > 3 should flag well under 1% of the conditions
    rng = np.random.default_rng(5)
    walk = []
    for _ in range(300):
        recs = []
        for _ in range(32):
            v1, v2 = rng.normal(40, 4, 2)
            recs.append(_record(lambda t, v1=v1, v2=v2: np.where(
                t <= T / 2, v1 * t, v1 * T / 2 + v2 * (t - T / 2))))
        walk.append(condition_stationarity(recs).stationary)
    assert walk.count("yes") >= 294  # expected ~299 (0.3-0.5% false alarms)
    assert {"rising", "falling"} >= set(walk) - {"yes"}


def test_trapped_and_short_runs_do_not_count():
    rng = np.random.default_rng(6)
    runs = _runs(rng, 10, 20.0)
    runs[0]["trapped"] = True
    runs[1] = _record(lambda t: 20 * t, t_end=0.8 * T)  # ended before T (left the domain)
    s = condition_stationarity(runs, t_end=T)
    assert s.n == 8
    few = condition_stationarity(runs[:4], t_end=T)
    assert few.n == 2
    assert few.stationary == "not measured"
    assert math.isnan(few.rise_z)


def test_run_displacement_interpolates_the_fall_and_refuses_outside():
    t = np.array([1.0, 2.0, 4.0])
    vbar = -np.array([3.0, 3.0, 3.5])  # falls 3, 6, 14
    assert run_displacement(t, vbar, 3.0) == pytest.approx(10.0)
    assert run_displacement(t, vbar, 4.0) == pytest.approx(14.0)
    assert math.isnan(run_displacement(t, vbar, 5.0))


def test_table_has_one_row_per_condition_with_labels():
    rng = np.random.default_rng(7)
    rows = stationarity_table([({"l": 10.0, "rho_l2": 1.0}, _runs(rng, 8, 5.0)),
                               ({"l": 10.0, "rho_l2": 2.0}, _runs(rng, 8, 5.0, accel=0.01))])
    assert list(rows["stationary"]) == ["yes", "rising"]
    assert list(rows["rho_l2"]) == [1.0, 2.0]
    assert (rows["n_stationarity"] == 8).all()


@pytest.mark.parametrize(("args", "match"), [
    (([1.0, 2.0], [1.0], 1.0, 2.0), "one shape"),
    (([1.0], [1.0], 2.0, 1.0), "0 < t_half < t_end"),
])
def test_bad_input_is_refused(args, match):
    with pytest.raises(ValueError, match=match):
        speed_stationarity(*args)
    with pytest.raises(ValueError, match="fraction"):
        condition_stationarity([_record(lambda t: t)], fraction=1.0)
    with pytest.raises(ValueError, match="records"):
        condition_stationarity([])


def test_records_plateau_reads_the_70_percent_rule_across_different_grids():
    from rodfall.analysis.stationarity import records_plateau

    rng = np.random.default_rng(8)
    runs = _runs(rng, 10, 30.0)
    # four runs trap early: their records end there, on grids of their own
    for i, t_trap in enumerate((100.0, 200.0, 300.0, 400.0)):
        t = np.geomspace(0.01, t_trap, 30)
        runs[i] = {"t_coarse": t, "vbar_y": np.full(t.size, -30.0), "trapped": True,
                   "t_trap": t_trap, "t_end": t_trap}
    for r in runs[4:]:
        r["t_trap"] = math.nan
    p = records_plateau(runs, fraction=0.7)
    # 7 of 10 untrapped is needed: the last grid time before the fourth trap (t = 400)
    assert p.t == pytest.approx(GRID[np.searchsorted(GRID, 400.0) - 1])
    assert p.n == 7
    expected = np.mean([-r["vbar_y"][0] for r in runs[3:]])  # constant speeds
    assert p.speed == pytest.approx(expected, rel=1e-9)
    late = records_plateau(runs[4:], fraction=0.7)
    assert late.t == pytest.approx(T)
    assert late.n == 6
