"""Per-run records and the per-condition summary on synthetic trajectories."""

import math
from types import SimpleNamespace

import numpy as np
import pytest

from rodfall.analysis import (
    RECORD_KEYS,
    SUMMARY_KEYS,
    condition_descent_speed,
    ensemble_orientation_correlation,
    mean_trap_distance,
    orientation_correlation,
    plateau_speed,
    run_record,
    summarize_condition,
    tau_rot,
)

SAMPLE_DT, RUN_TIME = 0.05, 400.0


def _trajectory(rng, v, t_trap=math.nan, D_r=0.02, l=30.0, rho_l2=5.0):
    """Constant fall speed ``v`` and rotational diffusion, cut at ``t_trap``."""
    n = round(RUN_TIME / SAMPLE_DT) + 1
    if math.isfinite(t_trap):
        n = math.floor(t_trap / SAMPLE_DT + 1e-9) + 1
    t = np.arange(n) * SAMPLE_DT
    theta = np.cumsum(rng.normal(0, math.sqrt(2 * D_r * SAMPLE_DT), n))
    y = 50.0 - v * t
    trapped = math.isfinite(t_trap)
    params = SimpleNamespace(l=l, rho_l2=rho_l2, d=1.0, g=1.0, run_time=RUN_TIME)
    return SimpleNamespace(
        t=t, y=y, theta=theta, x=np.zeros(n), trapped=trapped, t_trap=t_trap,
        y_trap=-v * t_trap if trapped else math.nan, params=params,
    )  # fmt: skip


def _condition(seed=0):
    rng = np.random.default_rng(seed)
    speeds = rng.uniform(0.5, 1.5, 32)
    t_trap = np.full(32, np.nan)
    t_trap[:12] = np.linspace(30.02, 140.02, 12)  # 10th trap at 120.02
    return [_trajectory(rng, v, tt) for v, tt in zip(speeds, t_trap, strict=True)], speeds


def test_record_of_an_untrapped_run():
    traj = _trajectory(np.random.default_rng(1), v=0.8)
    rec = run_record(traj)
    assert tuple(rec) == RECORD_KEYS
    assert (rec["l"], rec["rho_l2"], rec["max_lag"]) == (30.0, 5.0, 200.0)
    assert rec["trapped"] is False
    assert math.isnan(rec["t_trap"])
    assert math.isnan(rec["y_trap"])
    assert rec["fall"] == pytest.approx(0.8 * RUN_TIME)
    assert rec["t_end"] == pytest.approx(RUN_TIME)
    assert rec["n_samples"] == traj.t.size
    np.testing.assert_allclose(rec["vbar_y"], -0.8, rtol=1e-12)
    t_c = rec["t_coarse"]
    assert t_c[0] == SAMPLE_DT
    assert t_c[-1] == pytest.approx(RUN_TIME)
    assert np.all(np.diff(t_c) > 0)
    assert np.max(np.diff(t_c)) == pytest.approx(1.0)
    lags, c = orientation_correlation(traj.theta, SAMPLE_DT, 200.0)
    np.testing.assert_array_equal(rec["lags"], lags)
    np.testing.assert_array_equal(rec["C"], c)
    for key, value in rec.items():  # plain HDF5-friendly types
        assert isinstance(value, bool | int | float | np.ndarray), key
        if isinstance(value, np.ndarray):
            assert value.dtype == np.float64
            assert value.ndim == 1


def test_record_of_a_trapped_run_and_the_array_form_agree():
    traj = _trajectory(np.random.default_rng(2), v=1.2, t_trap=77.777)
    rec = run_record(traj)
    assert rec["trapped"] is True
    assert rec["t_trap"] == 77.777
    assert rec["fall"] == pytest.approx(1.2 * 77.777)
    assert rec["t_end"] <= 77.777
    assert rec["t_coarse"][-1] <= rec["t_end"]
    assert rec["lags"][-1] <= rec["t_end"]
    full = run_record(_trajectory(np.random.default_rng(2), v=1.2))
    n = rec["t_coarse"].size
    np.testing.assert_array_equal(rec["t_coarse"], full["t_coarse"][:n])  # common grid
    np.testing.assert_array_equal(rec["lags"], full["lags"][: rec["lags"].size])
    arrays = run_record(
        t=traj.t, y=traj.y, theta=traj.theta, t_trap=traj.t_trap, y_trap=traj.y_trap,
        l=30.0, rho_l2=5.0, max_lag=200.0,
    )  # fmt: skip
    for key in RECORD_KEYS:
        np.testing.assert_array_equal(arrays[key], rec[key])
    with pytest.raises(ValueError, match="max_lag"):
        run_record(t=traj.t, y=traj.y, theta=traj.theta)
    with pytest.raises(ValueError, match="not both"):
        run_record(traj, t=traj.t)


def test_summary_row_from_records_alone():
    trajs, speeds = _condition()
    records = [run_record(tr) for tr in trajs]
    row = summarize_condition(records)
    assert tuple(row) == SUMMARY_KEYS
    assert (row["l"], row["rho_l2"], row["n_runs"], row["n_trapped"]) == (30.0, 5.0, 32, 12)
    # 70% rule: the 10th trap is at t = 120.02; the coarse grid has t = 120
    assert row["t_plateau"] == pytest.approx(120.0)
    assert row["n_plateau"] == 23
    assert row["plateau_speed"] == pytest.approx(speeds[9:].mean(), rel=1e-12)
    assert row["plateau_speed_se"] == pytest.approx(
        speeds[9:].std(ddof=1) / math.sqrt(23), rel=1e-9
    )
    # same answer from the full arrays, on the sample grid (latest sample 120.0 < 120.02)
    t = trajs[-1].t
    y = np.full((32, t.size), np.nan)
    for i, tr in enumerate(trajs):
        y[i, : tr.y.size] = tr.y
    full = plateau_speed(t, y, [tr.t_trap for tr in trajs])
    assert full.t == pytest.approx(120.0)
    assert full.speed == pytest.approx(row["plateau_speed"])
    ens = ensemble_orientation_correlation([orientation_correlation(tr.theta, SAMPLE_DT, 200.0)
                                            for tr in trajs])  # fmt: skip
    ref = tau_rot(ens.lags, ens.C, ens.se, max_lag=200.0)
    assert row["tau_rot"] == pytest.approx(ref.tau)
    assert row["tau_rot_err"] == ref.err
    assert row["tau_rot"] == pytest.approx(1 / (4 * 0.02), rel=0.15)
    assert row["tau_rot_reason"] == ""
    fall = [-tr.y_trap if tr.trapped else tr.y[0] - tr.y[-1] for tr in trajs]
    mean, se = mean_trap_distance(fall, [tr.trapped for tr in trajs])
    assert row["y_trap_mean"] == pytest.approx(-mean)
    assert row["y_trap_se"] == pytest.approx(se)


def test_condition_descent_speed_from_records_holds_trapped_runs():
    trajs, speeds = _condition(seed=3)
    ens = condition_descent_speed([run_record(tr) for tr in trajs])
    assert ens.t[0] == 0.0
    assert ens.n_all[0] == 0
    late = ens.t > 140.02
    np.testing.assert_allclose(ens.mean_untrap[late], -speeds[12:].mean())
    held = np.array([tr.y_trap for tr in trajs[:12]])
    expect = (held.sum() / ens.t[late] - speeds[12:].sum()) / 32
    np.testing.assert_allclose(ens.mean_all[late], expect)
    assert np.all(ens.n_untrap[late] == 20)
    assert np.all(ens.n_all[1:] == 32)


def test_summary_without_traps_or_crossing_reports_nan_and_why():
    rng = np.random.default_rng(4)
    records = [run_record(_trajectory(rng, v=1.0, D_r=1e-5)) for _ in range(4)]
    row = summarize_condition(records)
    assert row["n_trapped"] == 0
    assert math.isnan(row["y_trap_mean"])
    assert math.isnan(row["tau_rot"])
    assert "above 1/e" in row["tau_rot_reason"]
    assert row["t_plateau"] == pytest.approx(RUN_TIME)
    assert row["plateau_speed"] == pytest.approx(1)
    mixed = [*records, run_record(_trajectory(rng, v=1.0, l=100.0))]
    with pytest.raises(ValueError, match="'l'"):
        summarize_condition(mixed)
