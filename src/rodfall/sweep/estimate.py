"""CPU-time and disk estimates of a campaign (for ``rodfall sweep show``).

CPU per run: ``seconds ~ SETUP + N_obstacles * PER_OBSTACLE + (T / sample_dt) *
PER_SAMPLE + kernel``. The fixed terms (the rest of ``simulate``: field, cell grid,
initial state, buffers; the run record, whose orientation correlation is summed at its
log-spaced lags; the file) were measured run by run by
``benchmarks/measure_fixed_costs.py`` on realization 0 of every paper condition and the
demo's 128 short runs (``src/rodfall/sweep/data/fixed_costs.json``): 10.7 CPU-s for those 277
runs, beside 66 s of kernels. The worker processes' start (imports, compiled kernels
loaded: a few seconds a campaign) is not in the estimate.

Kernel, exact method: free flight costs little; the steps it integrates one by one
(contacts) dominate. A run of length ``T`` integrates ``min(f (E + t0), F_MAX E) / dt``
steps, each at ``STEP_SECONDS``, fitted by ``benchmarks/fit_exact_cost.py``
(``src/rodfall/sweep/data/exact_cost_fit.json``; ``x = log10(rho l^2)``, ``y = log10(l/d)``
with ``l`` in units of ``d``):

* ``f`` is the integrated steps per step of the time a run lasts (its end time, or ``T``),
  ``10**P(x, y)`` with ``P`` cubic in ``x`` with linear and quadratic terms in ``y``
  (:data:`EXACT_FRACTION_COEFFS`), fitted to 145 measured conditions of the paper grid (2
  realizations at l <= 300, all 32 at l = 1000 and 3000, one at l = 10000; those
  integrating under 1e-5 of their steps, which cost milliseconds, left out): scatter
  0.16 in log10 (factor 1.5);
* ``E = E[min(T, t_trap)] = (1 - exp(-lambda T)) / lambda`` is how long a run lasts on
  average when frictionless rods trap at the rate ``lambda = 10**(c0 + c1 x + c2 y)`` per
  unit time (:data:`TRAP_RATE_COEFFS`), fitted to the maximum-likelihood rates of the 31
  conditions of the exact paper campaign where runs trapped (6e-6 to 3e-3 per unit time,
  scatter 0.31 in log10); at the other 118 conditions the fit is extrapolated to rates
  that, over the paper's ``T``, trap almost nothing;
* ``t0 = a (l/d)^b`` (:data:`TRANSIENT_COEFFS`, 63 at l/d = 10, 500 at 10000) is extra
  time for a run's first contacts, which come faster than the long-run rate (a rod
  starting at rest meets obstacles before it aligns and speeds up), fitted to the
  integrated steps of exact campaigns of the paper grid at ``T = 200`` and 1000 and of the
  demo (``cost_T*_exact_costs.json``, ``demo_exact_costs.json``);
* the cap ``F_MAX E``: a run cannot integrate more steps than it lasts; it binds only
  beyond the paper grid's densest short rods, where the fitted rate makes runs end within
  a few time units.

Estimated over measured integrated steps: the paper grid 0.99 (each length 0.86-1.10), the
grid at ``T = 200`` 1.05 and at 1000 0.83 (each length 0.64-1.54), the demo 0.80; not in
the fit, ``fig2`` (``T = 600``) 0.83 and exact-2 reruns of the 31 frictionless paper
conditions where rods trap 0.81-0.89 (the same conditions and seeds as the trapping
fit's, run again with exact 2; the model before this one: docs/campaigns.md).
``STEP_SECONDS`` is the median CPU time
of an integrated step, 67 ns, measured with 2-3 processes on the 2-core machine (as a
campaign runs) in December 2026; the machine's speed varies between days (45 ns per step
in the campaigns of 2026-12-24), so estimates of CPU time carry that factor of 1.5.
``method = "verlet"`` integrates every step.

Kernel, fast method: ``T * 10**P(x, y)`` seconds with ``x = log10(rho l^2)``, ``y =
log10(l/d)`` and ``P`` the quadratic :data:`FAST_KERNEL_COEFFS` fitted by
``benchmarks/fit_fast_cost.py`` to the kernel CPU time of all 149 conditions of
``paper-fast`` run fresh with fast 9 (4768 runs; 2-core VM, 2 workers;
``src/rodfall/sweep/data/paper_fast_costs.json``; scatter 0.11 in log10 about the fit, factor
1.30, each length's kernel total within 0.82-1.07 of measured). The rate is per unit of
``T``, so short runs' first contacts are missing: the fast grid at ``T = 200`` and 1000 (8
realizations, ``cost_T*_fast_costs.json``) took 1.5x and 1.3x its kernel estimate, a few
CPU-s a realization, which the fixed per-run terms outweigh (with them: 0.99x and 1.02x).

Friction (``mu > 0``): either method's kernel is its frictionless estimate times
:func:`friction_factor`, ``10**(c0 + c1 m + c2 m y)`` with ``m = log10(mu)`` clipped to
``[-1, 0]`` (:data:`FRICTION_COEFFS`), fitted by ``benchmarks/fit_friction_cost.py`` to
the kernel totals of each ``(l, mu)`` part of the ``friction`` grid run here
(``src/rodfall/sweep/data/friction_{exact,fast}_costs.json``): rods that stick integrate
fewer steps and trapped runs end early, while each frictional step costs more. Exact
(over the frictionless model with its trapping; all 21 parts): 0.59 at ``mu = 1`` for every
length and 2.2-0.71 at ``mu = 0.1`` (``l/d = 10`` to 10000); each part 0.54-1.44 of
measured, the grid 0.99. Fast:
0.33 at ``mu = 1`` and 0.69-1.07 at ``mu = 0.1`` (``l/d = 10`` to 10000).

Disk: stored samples ``T / store_dt + 1`` of 8 columns plus the record's coarse grid,
compressed, plus a fixed HDF5 overhead per file.
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass

from .spec import CampaignSpec, Condition, RunPoint

__all__ = ["LANES_FACTOR", "CampaignEstimate", "estimate", "lanes_apply", "run_seconds"]

STEP_SECONDS = 67e-9

#: CPU time of a campaign in lanes (``sweep run --lanes``) over one run per task, for the
#: exact and verlet methods without friction: measured here on 2026-12-24 in ns per
#: integrated step, 0.44x on the ``l/d = 10000, rho l^2 >= 34`` part of the paper grid (32
#: realizations, 98% of the steps in lanes) and 0.39-0.53x at ``l/d <= 300`` in the
#: one-run-per-condition sample (``benchmarks/compare_lanes.py``); with few runs per
#: worker the lanes stay emptier (0.8x at ``l/d = 10000`` in that sample).
LANES_FACTOR = 0.45
SETUP_SECONDS = 0.0093
PER_OBSTACLE_SECONDS = 5.3e-8
PER_SAMPLE_SECONDS = 5.0e-8
F_MAX = 0.9
#: The exact method's integrated steps per step run: ``10**P`` with ``P`` the sum of these
#: coefficients times :func:`exact_terms` (module docstring).
EXACT_FRACTION_TERMS = ("1", "x", "x^2", "x^3", "y", "y^2", "x y", "x^2 y")
EXACT_FRACTION_COEFFS = (-1.8891, 0.9461, -0.3068, 0.0497, -0.1530, 0.0225, -0.0448, 0.0167)
#: Frictionless trapping rate per unit time, ``10**(c0 + c1 x + c2 y)`` (module docstring).
TRAP_RATE_COEFFS = (-1.9027, 2.3924, -2.7829)
#: The exact method's first contacts as time at its long-run rate, ``a (l/d)^b``.
TRANSIENT_COEFFS = (31.6, 0.30)
#: The fast method's kernel seconds per unit of ``T``: ``10**(c0 + c1 x + c2 x^2 + c3 y +
#: c4 x y + c5 y^2)``, ``x = log10(rho l^2)``, ``y = log10(l/d)`` (module docstring).
FAST_KERNEL_COEFFS = (-4.411, -0.0099, -0.018, -0.4793, 0.1134, 0.0703)
#: Each method's kernel factor with friction: ``10**(c0 + c1 m + c2 m y)``, ``m =
#: log10(mu)`` clipped to ``[-1, 0]``, ``y = log10(l/d)`` (module docstring).
FRICTION_COEFFS: dict[str, tuple[float, float, float]] = {
    "exact": (-0.2295, -0.7404, 0.1650),
    "fast": (-0.4792, -0.2558, -0.0632),
}
FILE_OVERHEAD_BYTES = 20_000
STORED_SAMPLE_BYTES = 40.0
RECORD_POINT_BYTES = 10.0
#: An extendable campaign's every ``theta`` sample (``fine``), float64 before compression.
FINE_SAMPLE_BYTES = 8.0


@dataclass(frozen=True)
class CampaignEstimate:
    n_runs: int
    cpu_seconds: float
    disk_bytes: float

    def wall_seconds(self, workers: int) -> float:
        return self.cpu_seconds / max(1, workers)


def run_seconds(spec: CampaignSpec, c: Condition) -> float:
    """Estimated CPU seconds of one run of condition ``c`` (exact: trapping through
    :func:`trap_rate`; fast: a rate per unit of ``T``, trapping as the fit saw it)."""
    p = spec.params(c)
    method = spec.setting(c, "method")  # a campaign may have the method as an axis
    if method == "fast":
        kernel = p.run_time * fast_kernel_rate(c.rho_l2, p.l) * friction_factor(p.mu, p.l,
                                                                                "fast")
    elif method == "verlet":
        kernel = p.run_time / p.dt * STEP_SECONDS
    else:
        kernel = exact_kernel_seconds(c.rho_l2, p.l, p.run_time, p.dt, p.mu)
    return (SETUP_SECONDS + p.n_obstacles * PER_OBSTACLE_SECONDS
            + p.run_time / spec.sample_dt * PER_SAMPLE_SECONDS + kernel)


def exact_terms(x: float, y: float) -> tuple[float, ...]:
    """The terms of the exact method's fitted integrated fraction (:data:`EXACT_FRACTION_TERMS`)
    at ``x = log10(rho l^2)``, ``y = log10(l/d)``."""
    return (1.0, x, x * x, x * x * x, y, y * y, x * y, x * x * y)


def exact_fraction(rho_l2: float, l: float) -> float:
    """Integrated steps per step run of the exact method, uncapped (module docstring)."""
    terms = exact_terms(math.log10(rho_l2), math.log10(l))
    return float(10.0 ** sum(c * t for c, t in zip(EXACT_FRACTION_COEFFS, terms, strict=True)))


def friction_factor(mu: float, l: float, method: str) -> float:
    """A method's (``"exact"`` or ``"fast"``) kernel with friction ``mu`` over its
    frictionless estimate (module docstring); 1 for ``mu = 0``."""
    if mu <= 0:
        return 1.0
    m = min(0.0, max(-1.0, math.log10(mu)))
    c0, c1, c2 = FRICTION_COEFFS[method]
    return float(10.0 ** (c0 + c1 * m + c2 * m * math.log10(l)))


def exact_kernel_seconds(rho_l2: float, l: float, run_time: float, dt: float,
                         mu: float = 0.0) -> float:
    """Estimated kernel CPU seconds of one exact run (module docstring)."""
    return (exact_steps(rho_l2, l, run_time, dt) * STEP_SECONDS
            * friction_factor(mu, l, "exact"))


def exact_steps(rho_l2: float, l: float, run_time: float, dt: float) -> float:
    """Estimated integrated steps of one frictionless exact run (module docstring)."""
    lasts = mean_run_time(trap_rate(rho_l2, l), run_time)
    return min(exact_fraction(rho_l2, l) * (lasts + transient_time(l)), F_MAX * lasts) / dt


def trap_rate(rho_l2: float, l: float) -> float:
    """Frictionless trapping rate per unit time (module docstring)."""
    c0, c1, c2 = TRAP_RATE_COEFFS
    return float(10.0 ** (c0 + c1 * math.log10(rho_l2) + c2 * math.log10(l)))


def mean_run_time(rate: float, run_time: float) -> float:
    """``E[min(T, t_trap)]`` for trapping at ``rate`` per unit time: ``(1 - exp(-rate T))
    / rate``."""
    u = rate * run_time
    return run_time if u < 1e-12 else run_time * -math.expm1(-u) / u


def transient_time(l: float) -> float:
    """The exact method's first contacts of a run, as time at its long-run contact rate
    (module docstring)."""
    a, b = TRANSIENT_COEFFS
    return float(a * l ** b)


def fast_kernel_rate(rho_l2: float, l: float) -> float:
    """The fast method's kernel seconds per unit of simulated time (module docstring)."""
    x, y = math.log10(rho_l2), math.log10(l)
    c0, c1, c2, c3, c4, c5 = FAST_KERNEL_COEFFS
    return float(10.0 ** (c0 + c1 * x + c2 * x * x + c3 * y + c4 * x * y + c5 * y * y))


def run_bytes(spec: CampaignSpec, c: Condition) -> float:
    run_time = spec.params(c).run_time
    fine = run_time / spec.sample_dt * FINE_SAMPLE_BYTES if spec.extendable else 0.0
    return (FILE_OVERHEAD_BYTES + (run_time / spec.store_dt + 1) * STORED_SAMPLE_BYTES
            + (run_time / spec.coarse_dt + 40) * RECORD_POINT_BYTES + fine)


def estimate(spec: CampaignSpec, points: Sequence[RunPoint] | None = None
             ) -> CampaignEstimate:
    """Totals over the campaign's runs (cut conditions excluded), or over ``points`` (a
    selection of them, :func:`~.select.select_points`)."""
    if points is None:
        counts = dict.fromkeys(spec.conditions(), spec.realizations)
    else:
        counts = Counter(p.condition for p in points)
    cpu = disk = 0.0
    for c, n in counts.items():
        cpu += n * run_seconds(spec, c)
        disk += n * run_bytes(spec, c)
    return CampaignEstimate(sum(counts.values()), cpu, disk)


def lanes_apply(spec: CampaignSpec) -> bool:
    """Whether ``sweep run --lanes`` batches this campaign: exact or verlet, no friction."""
    return (spec.method in ("exact", "verlet") and all(c.mu == 0.0 for c in spec.conditions())
            and not spec.physics.get("mu"))
