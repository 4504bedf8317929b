"""Survival curve and mean trapping distance on exponential samples with censoring."""

import math

import numpy as np
import pytest

from rodfall.analysis import mean_trap_distance, trap_survival


def _censored_sample(rng, mean=100.0, n=32, censor_max=300.0):
    """Exponential trap distances, right-censored at uniform final fall distances."""
    trap = rng.exponential(mean, n)
    final = rng.uniform(0.0, censor_max, n)
    return np.minimum(trap, final), trap <= final


def test_survival_without_censoring_is_the_empirical_fraction_still_falling():
    curve = trap_survival([3.0, 1.0, 4.0, 2.0], [True] * 4)
    np.testing.assert_allclose(curve.distance, [0, 1, 2, 3, 4])
    np.testing.assert_allclose(curve.survival, [1, 0.75, 0.5, 0.25, 0])
    assert list(curve.n_at_risk) == [4, 4, 3, 2, 1]


def test_survival_with_censoring_is_kaplan_meier_by_hand():
    curve = trap_survival([1.0, 2.0, 3.0, 4.0], [True, False, True, False])
    np.testing.assert_allclose(curve.distance, [0, 1, 3, 4])
    np.testing.assert_allclose(curve.survival, [1, 0.75, 0.75 * 0.5, 0.375])
    assert list(curve.n_at_risk) == [4, 4, 2, 1]
    assert list(curve.n_events) == [0, 1, 1, 0]
    untrapped = trap_survival([5.0, 7.0], [False, False])
    np.testing.assert_allclose(untrapped.distance, [0, 7])
    np.testing.assert_allclose(untrapped.survival, [1, 1])


def test_mle_by_hand():
    mean, se = mean_trap_distance([1.0, 2.0, 3.0, 4.0], [True, True, True, False])
    assert mean == pytest.approx(10 / 3)
    assert se == pytest.approx(10 / 3 / math.sqrt(3))


def test_fewer_than_three_traps_gives_no_fit():
    fall, trapped = [10.0, 20.0, 30.0, 40.0], [True, True, False, False]
    for method in ("mle", "lsq"):
        mean, se = mean_trap_distance(fall, trapped, method=method)
        assert math.isnan(mean)
        assert math.isnan(se)
    assert math.isfinite(mean_trap_distance(fall, trapped, min_traps=2).mean)


def test_mle_recovers_the_mean_within_its_standard_error_in_200_trials():
    rng = np.random.default_rng(2024)
    z = []
    for _ in range(200):
        fall, trapped = _censored_sample(rng)  # about 22 of 32 trap
        mean, se = mean_trap_distance(fall, trapped)
        z.append((mean - 100.0) / se)
    z = np.abs(z)
    assert np.all(np.isfinite(z))
    # Measured with this seed: 70.0% within 1 se, 95.5% within 1.96 se. The long-run rates
    # (2e4 trials) are 68.6% and 93.7%: the Wald interval is a little short at ~22 traps.
    assert 0.60 <= np.mean(z <= 1.0) <= 0.77
    assert np.mean(z <= 1.96) >= 0.92
    assert np.mean(z <= 3.0) >= 0.97


def test_lsq_fit_recovers_the_mean_and_its_jackknife_error_covers():
    rng = np.random.default_rng(5)
    fall, trapped = _censored_sample(rng, n=2000, censor_max=1000.0)
    mean, se = mean_trap_distance(fall, trapped, method="lsq")
    # the estimate scatters by 2.7% at this size (200 seeds); the fit's own se is ~0.06
    assert mean == pytest.approx(100.0, rel=0.1)
    assert 0 < se < 1.0
    z_jack, fit_over_jack = [], []
    for _ in range(60):
        fall, trapped = _censored_sample(rng)
        mean, se_jack = mean_trap_distance(fall, trapped, method="lsq", lsq_se="jackknife")
        z_jack.append(abs(mean - 100.0) / se_jack)
        fit_over_jack.append(mean_trap_distance(fall, trapped, method="lsq").se / se_jack)
    assert 0.5 <= np.mean(np.array(z_jack) <= 1.0) <= 0.85
    assert np.median(fit_over_jack) < 0.5  # the fit's own error understates (docstring)
