"""Two campaigns compared condition by condition: z of each observable."""

import math

import numpy as np
import pandas as pd
import pytest

from rodfall.analysis.agreement import (
    combine_parts,
    compare_summaries,
    paired_test,
    paired_trapping,
    pooled_paired,
    z_distribution,
)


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
    assert dist["by_mu"]["0.1"]["mean"] == 0.0 and dist["by_mu"]["1"]["n"] == 1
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
    assert z == pytest.approx(6 / math.sqrt(6)) and p == pytest.approx(2 / 64)
    assert paired_test(3, 3) == (0.0, 1.0)
    z, p = paired_test(0, 0)
    assert math.isnan(z) and p == 1.0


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
    assert null["all"]["trapped_pairs"] == 960 and null["all"]["conditions"] == 30
    assert abs(null["all"]["z"]) < 2 and null["all"]["p"] > 0.05
    assert set(null) == {"30", "300", "all"}
    assert null["30"]["trapped_pairs"] + null["300"]["trapped_pairs"] == 960
    # over many such grids the pooled z is a unit normal
    zs = [_pooled_z(_shared_field_outcomes(rng, 10, 32, 0.0)) for _ in range(200)]
    assert abs(np.mean(zs)) < 0.2 and 0.8 < np.std(zs) < 1.2
    # b traps 3% more often: over such grids the pairs see it at about twice the z
    paired, unpaired = [], []
    for _ in range(50):
        biased = _shared_field_outcomes(rng, 30, 32, 0.03)
        paired.append(_pooled_z(biased))
        fa, fb = biased["n_a"].sum() / 960, biased["n_b"].sum() / 960
        pooled = (fa + fb) / 2
        unpaired.append((fb - fa) / math.sqrt(pooled * (1 - pooled) * 2 / 960))
    assert np.mean(paired) > 2.2 and np.mean(unpaired) < 1.6
    assert np.mean(paired) > 1.8 * np.mean(unpaired)
