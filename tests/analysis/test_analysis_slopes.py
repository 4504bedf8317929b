"""Local slopes of a summary table per rod length."""

import numpy as np
import pandas as pd
import pytest

from rodfall.analysis.slopes import LOCAL_SLOPE_COLUMNS, local_slope_table


def _summary():
    rows = []
    for l, b in ((100.0, 1.0), (1000.0, -0.5)):
        for r in np.geomspace(1, 100, 5):
            v = 3 * r**b
            rows.append({"l": l, "rho_l2": r, "mu": 0.0, "plateau_speed": v,
                         "plateau_speed_se": 0.05 * v, "n_plateau": 32})
    return pd.DataFrame(rows)


def test_slopes_per_length_with_both_abscissae():
    table = local_slope_table(_summary())
    assert tuple(table.columns) == LOCAL_SLOPE_COLUMNS
    assert len(table) == 8
    for l, b in ((100.0, 1.0), (1000.0, -0.5)):
        rows = table[table["l"] == l]
        np.testing.assert_allclose(rows["slope"], b, atol=1e-12)
        # 5% errors on both ends over a quarter decade
        np.testing.assert_allclose(rows["slope_se"], np.hypot(0.05, 0.05) / np.log(10**0.5))
        rho_mid = rows["rho_l2_mid"] / l**2
        np.testing.assert_allclose(rows["x_dense_mid"], rho_mid * l ** (5 / 3), rtol=1e-12)
        assert rows["stationary"].all()


def test_unusable_conditions_are_skipped_and_unsteady_ends_marked():
    summary = _summary()
    summary.loc[2, "n_plateau"] = 2  # fewer than MIN_RUNS: the slope joins 1 and 3
    summary.loc[6, "mu"] = 0.3  # another friction: not in the table
    st = summary[["l", "rho_l2"]].assign(stationary="yes")
    st.loc[8, "stationary"] = "rising"
    table = local_slope_table(summary, stationarity=st)
    short = table[table["l"] == 100.0]
    assert len(short) == 3
    assert short["rho_l2_lo"].iloc[1] == pytest.approx(summary.loc[1, "rho_l2"])
    assert short["rho_l2_hi"].iloc[1] == pytest.approx(summary.loc[3, "rho_l2"])
    np.testing.assert_allclose(short["slope"], 1.0)
    long = table[table["l"] == 1000.0]
    assert long["stationary"].tolist() == [True, False, False]
