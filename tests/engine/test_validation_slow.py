"""Statistical validation of the fast method against the exact one (opt in: ``-m slow``).

Same seeds with both methods; beyond the first collisions the trajectories differ
(contacts amplify rounding), so the comparison is of ensemble observables: the
descent speed over the run and the trapped fraction, within combined standard errors.
The full tables are ``benchmarks/validate_fast.py``'s.
"""

import numpy as np
import pytest

import rodfall

pytestmark = pytest.mark.slow


@pytest.mark.parametrize(("l", "rho_l2"), [(30.0, 1.0), (100.0, 30.0)])
def test_fast_descent_speed_matches_exact_within_the_ensemble_error(l, rho_l2):
    p = rodfall.Params(l=l, rho_l2=rho_l2)
    speeds = {}
    for method in ("exact", "fast"):
        v = []
        for seed in range(24):
            traj = rodfall.simulate(p, seed=seed, T=100.0, method=method)
            v.append(traj.fall_distance / traj.t_end)
        speeds[method] = np.array(v)
    a, b = speeds["exact"], speeds["fast"]
    se = np.hypot(a.std(ddof=1) / np.sqrt(a.size), b.std(ddof=1) / np.sqrt(b.size))
    assert abs(a.mean() - b.mean()) < 3.0 * se
