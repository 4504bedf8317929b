"""Two campaigns compared condition by condition: z of each observable."""

import math

import numpy as np
import pandas as pd
import pytest

from rodfall.analysis.agreement import (
    combine_parts,
    common_time_plateau,
    compare_summaries,
    paired_test,
    paired_trapping,
    pooled_paired,
    untrapped_speed_at,
    z_distribution,
)
from rodfall.analysis.records import summarize_condition
from rodfall.sweep.export_read import thin_indices


def _table(rows):
    cols = ["l", "rho_l2", "n_runs", "n_trapped", "plateau_speed", "plateau_speed_se",
            "tau_rot", "tau_rot_err", "y_trap_mean", "y_trap_se"]
    return pd.DataFrame(rows, columns=cols)


def test_z_is_the_difference_in_combined_standard_errors():
    a = _table([(30.0, 1.0, 32, 8, 10.0, 0.3, 5.0, 0.5, -1e4, 2e3),
                (30.0, 5.0, 32, 0, 8.0, 0.2, 9.0, 1.0, math.nan, math.nan)])
    b = _table([(30.0, 1.0, 32, 16, 10.5, 0.4, 4.0, 0.5, -1.3e4, 2e3),
                (30.0, 5.0, 32, 0, 8.0, 0.2, 9.0, 1.0, math.nan, math.nan),
                (100.0, 1.0, 32, 0, 3.0, 0.1, 2.0, 0.1, math.nan, math.nan)])  # not in a
    t = compare_summaries(a, b)
    assert list(t["rho_l2"]) == [1.0, 5.0]  # only the shared conditions
    first = t.iloc[0]
    assert first["plateau_speed_z"] == pytest.approx(0.5 / 0.5)
    assert first["tau_rot_z"] == pytest.approx(-1.0 / math.hypot(0.5, 0.5))
    assert first["trap_distance_a"] == 1e4  # a distance, positive
    assert first["trap_distance_z"] == pytest.approx(3e3 / math.hypot(2e3, 2e3))
    # 8/32 vs 16/32: pooled 0.375, z = 0.25 / sqrt(0.375 * 0.625 * 2 / 32)
    assert first["trapped_fraction_z"] == pytest.approx(0.25 / math.sqrt(0.375 * 0.625 / 16))
    second = t.iloc[1]
    assert second["plateau_speed_z"] == 0.0
    assert math.isnan(second["trapped_fraction_z"])  # no traps on either side: no z
    assert math.isnan(second["trap_distance_z"])


def test_the_z_distribution_of_two_samples_of_one_law_is_a_unit_normal():
    rng = np.random.default_rng(3)
    rows_a, rows_b = [], []
    for l in (10.0, 100.0):
        for rho in np.logspace(-1, 2, 100):
            truth = 10.0 / math.sqrt(rho)
            se = 0.05 * truth
            rows_a.append((l, rho, 32, 4, rng.normal(truth, se), se, 1.0, 0.1, -1e3, 1e2))
            rows_b.append((l, rho, 32, 4, rng.normal(truth, se), se, 1.0, 0.1, -1e3, 1e2))
    dist = z_distribution(compare_summaries(_table(rows_a), _table(rows_b)))
    speed = dist["plateau_speed"]
    assert speed["n"] == 200
    assert abs(speed["mean"]) < 0.25
    assert 0.85 < speed["std"] < 1.15
    assert speed["n_above_3"] <= 3
    assert set(speed["by_l"]) == {"10", "100"}
    assert abs(speed["worst"][0]["z"]) >= abs(speed["worst"][-1]["z"])


def test_conditions_keep_their_friction_coefficient_and_empty_comparisons_are_empty():
    rows = [(30.0, 1.0, 32, 4, 10.0, 0.3, 5.0, 0.5, -1e4, 2e3)]
    a = pd.concat([_table(rows).assign(mu=mu) for mu in (0.1, 1.0)], ignore_index=True)
    b = a.copy()
    b.loc[b["mu"] == 1.0, "plateau_speed"] = 13.0  # z = 3 / hypot(0.3, 0.3) at mu = 1 only
    dist = z_distribution(compare_summaries(a, b))["plateau_speed"]
    assert dist["worst"][0] == {"l": 30.0, "rho_l2": 1.0, "mu": 1.0,
                                "z": pytest.approx(3 / math.hypot(0.3, 0.3))}
    assert dist["by_mu"]["0.1"]["mean"] == 0.0
    assert dist["by_mu"]["1"]["n"] == 1
    other = _table([(100.0, 5.0, 0, 0, 1.0, 0.1, 1.0, 0.1, math.nan, math.nan)])
    empty = compare_summaries(_table(rows), other)
    assert len(empty) == 0
    assert z_distribution(empty)["plateau_speed"]["n"] == 0
    none_run = compare_summaries(other, other)  # a condition without runs: no trapped z
    assert math.isnan(none_run["trapped_fraction_z"].iloc[0])


def test_parts_of_one_grid_combine_and_a_condition_in_two_parts_is_refused():
    short = pd.concat([_table([(l, 1.0, 32, 4, 10.0, 0.3, 5.0, 0.5, -1e4, 2e3)]).assign(mu=0.3)
                       for l in (30.0, 10.0)], ignore_index=True)
    long = _table([(300.0, 1.0, 32, 4, 12.0, 0.3, 5.0, 0.5, -1e4, 2e3),
                   (300.0, 1.0, 32, 4, 12.0, 0.3, 5.0, 0.5, -1e4, 2e3)]).assign(mu=[0.1, 0.3])
    whole = combine_parts([long, short])
    assert list(zip(whole["mu"], whole["l"], strict=True)) == [(0.1, 300.0), (0.3, 10.0),
                                                                (0.3, 30.0), (0.3, 300.0)]
    # the combined table compares as the whole grid would
    assert len(compare_summaries(whole, whole)) == 4
    with pytest.raises(ValueError, match=r"\(300, 1, 0.3\)"):
        combine_parts([whole, long])
    with pytest.raises(ValueError, match="no summary"):
        combine_parts([])


def test_paired_trapping_counts_the_common_seeds_only():
    counts = paired_trapping([1, 2, 3, 4, 9], [True, True, False, False, True],
                             [4, 3, 2, 1, 7], [True, False, False, True, True])
    assert counts == {"trapped_pairs": 4, "trapped_both": 1, "trapped_a_only": 1,
                      "trapped_b_only": 1}
    z, p = paired_test(0, 6)  # six discordant seeds, all b: p = 2 / 2^6
    assert z == pytest.approx(6 / math.sqrt(6))
    assert p == pytest.approx(2 / 64)
    assert paired_test(3, 3) == (0.0, 1.0)
    z, p = paired_test(0, 0)
    assert math.isnan(z)
    assert p == 1.0


def _shared_field_outcomes(rng, n_conditions, n_seeds, bias):
    """Trapping where the field decides most of it (as a shared obstacle field does):
    ``depth ~ U(0, 1)`` per seed, a traps if ``depth + 0.1 N(0, 1) < 0.5``, b the same with
    its own noise and the threshold moved by ``bias``."""
    rows = []
    seeds = np.arange(n_seeds)
    for i in range(n_conditions):
        depth = rng.uniform(size=n_seeds)
        ta = depth + 0.1 * rng.normal(size=n_seeds) < 0.5
        tb = depth + 0.1 * rng.normal(size=n_seeds) < 0.5 + bias
        rows.append({"l": 30.0 if i % 2 else 300.0, "rho_l2": float(i), "n_a": ta.sum(),
                     "n_b": tb.sum(), **paired_trapping(seeds, ta, seeds, tb)})
    return pd.DataFrame(rows)


def _pooled_z(table):
    """``pooled_paired(table)["all"]["z"]`` without the per-group p-values."""
    return paired_test(int(table["trapped_a_only"].sum()), int(table["trapped_b_only"].sum()))[0]


def test_the_paired_test_is_calibrated_and_finds_a_bias_the_unpaired_z_misses():
    rng = np.random.default_rng(8)
    null = pooled_paired(_shared_field_outcomes(rng, 30, 32, 0.0))
    assert null["all"]["trapped_pairs"] == 960
    assert null["all"]["conditions"] == 30
    assert abs(null["all"]["z"]) < 2
    assert null["all"]["p"] > 0.05
    assert set(null) == {"30", "300", "all"}
    assert null["30"]["trapped_pairs"] + null["300"]["trapped_pairs"] == 960
    # over many such grids the pooled z is a unit normal
    zs = [_pooled_z(_shared_field_outcomes(rng, 10, 32, 0.0)) for _ in range(200)]
    assert abs(np.mean(zs)) < 0.2
    assert 0.8 < np.std(zs) < 1.2
    # b traps 3% more often: over such grids the pairs see it at about twice the z
    paired, unpaired = [], []
    for _ in range(50):
        biased = _shared_field_outcomes(rng, 30, 32, 0.03)
        paired.append(_pooled_z(biased))
        fa, fb = biased["n_a"].sum() / 960, biased["n_b"].sum() / 960
        pooled = (fa + fb) / 2
        unpaired.append((fb - fa) / math.sqrt(pooled * (1 - pooled) * 2 / 960))
    assert np.mean(paired) > 2.2
    assert np.mean(unpaired) < 1.6
    assert np.mean(paired) > 1.8 * np.mean(unpaired)


def _accelerating_runs(rng, n_runs, t_traps, v=200.0, tau=500.0):
    """Records of rods whose ``vbar_y`` grows towards ``-v`` over ``tau`` (the pre-trapping
    rise of Fig. 3), each with its own speed (10% spread); ``t_traps[i]`` stops run ``i``
    (NaN: never)."""
    t = np.arange(1.0, 5001.0)
    records = []
    for i in range(n_runs):
        t_trap = t_traps[i] if i < len(t_traps) else math.nan
        fall = v * (1 + 0.1 * rng.standard_normal()) * (t - tau * (1 - np.exp(-t / tau)))
        end = t.size if math.isnan(t_trap) else int(t_trap)
        records.append({"l": 10000.0, "rho_l2": 34.0, "t_coarse": t[:end],
                        "vbar_y": -fall[:end] / t[:end], "t_trap": t_trap,
                        "y_trap": -fall[end - 1] if end < t.size else math.nan,
                        "trapped": not math.isnan(t_trap), "fall": fall[end - 1],
                        "max_lag": 5000.0, "lags": np.array([1.0]), "C": np.array([1.0])})
    return records


def test_the_common_time_plateau_separates_the_speed_from_the_trapping():
    # the same fall, but 6 more runs of b trap: b's 70% time comes ~20x earlier, where
    # vbar_y has not risen yet, and its plateau speed is far below a's; at the earlier of
    # the two times both fall alike
    rng = np.random.default_rng(5)
    a = _accelerating_runs(rng, 32, [120.0, 150.0, 190.0, 230.0, 260.0, 330.0, 1000.0, 2700.0])
    b = _accelerating_runs(rng, 32, [90.0, 90.0, 120.0, 150.0, 190.0, 230.0, 240.0, 260.0,
                                     260.0, 265.0, 330.0, 1000.0, 2600.0, 2800.0])
    sa, sb = summarize_condition(a), summarize_condition(b)
    assert sa["t_plateau"] > 10 * sb["t_plateau"]
    plateau_z = (sb["plateau_speed"] - sa["plateau_speed"]) / math.hypot(
        sa["plateau_speed_se"], sb["plateau_speed_se"])
    assert plateau_z < -5
    common = common_time_plateau(a, sa["t_plateau"], b, sb["t_plateau"])
    assert common["plateau_common_t"] == sb["t_plateau"]
    assert common["plateau_common_b"] == pytest.approx(sb["plateau_speed"], rel=1e-12)
    assert abs(common["plateau_common_z"]) < 2
    # a real difference in speed still shows at the common time
    slow = _accelerating_runs(rng, 32, [], v=150.0)
    common = common_time_plateau(a, sa["t_plateau"], slow, summarize_condition(slow)["t_plateau"])
    assert common["plateau_common_z"] < -5


def test_a_runs_speed_at_a_time_is_exact_on_its_points_and_interpolated_between():
    rng = np.random.default_rng(6)
    (run,) = _accelerating_runs(rng, 1, [3000.0])
    assert untrapped_speed_at(run, 1234.0) == pytest.approx(-run["vbar_y"][1233], rel=1e-12)
    assert math.isnan(untrapped_speed_at(run, 3000.0))  # trapped from t_trap on
    assert math.isnan(untrapped_speed_at(run, 0.5))  # before the first point
    thinned = dict(run)
    keep = thin_indices(run["t_coarse"].size)  # an export's 48 log-spaced points
    thinned["t_coarse"], thinned["vbar_y"] = run["t_coarse"][keep], run["vbar_y"][keep]
    assert keep.size < 50
    for t in (263.0, 1234.0, 2734.0):
        assert untrapped_speed_at(thinned, t) == pytest.approx(untrapped_speed_at(run, t),
                                                               rel=0.01)
    empty = common_time_plateau([run], math.nan, [run], 100.0)
    assert all(math.isnan(v) for v in empty.values())
