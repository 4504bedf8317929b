"""CPU-time and disk estimates of a campaign (for ``rodfall sweep show``).

CPU: the exact method costs little in free flight; the steps it integrates one by one
(contacts) dominate. Per run, ``seconds ~ SETUP + N_obstacles * PER_OBSTACLE +
(T / sample_dt) * PER_SAMPLE + (T / dt) * f(rho l^2) * STEP_SECONDS``, where ``f`` is the
number of integrated steps per step of ``T`` (so trapping, which ends runs early, is in
it): ``f = min(F_SCALE (rho l^2)^F_POWER, F_DENSE_SCALE (rho l^2)^F_DENSE_POWER)``. The
dilute branch is the demo's (l = 30, 300; f = 0.05 at rho l^2 = 5); the dense branch is
fitted to 47 measured conditions of the exact paper grid at ``rho l^2 >= 7`` (all 32
realizations at l <= 300, one at l >= 1000; scatter 0.23 in log10 about the fit). With
``STEP_SECONDS = 60 ns`` it gives 1250 CPU-s for one realization of the whole paper grid,
against 1004 CPU-s measured for such a sample (issue 13; 1.25x), and ~11 CPU-hours for the
grid. ``method = "verlet"`` integrates every step (``f = 1``); ``method = "fast"``
integrates the dilute branch's steps ``FAST_STEP_GAIN`` times more cheaply (calibrated on
the paper grid: 464 CPU-s measured for 2 realizations, 600 s estimated; 427 s measured
for one realization at one worker on a loaded machine, 298 s estimated).

Disk: stored samples ``T / store_dt + 1`` of 8 columns plus the record's coarse grid,
compressed, plus a fixed HDF5 overhead per file.
"""

from __future__ import annotations

from dataclasses import dataclass

from .spec import CampaignSpec, Condition

__all__ = ["CampaignEstimate", "estimate", "run_seconds"]

STEP_SECONDS = 60e-9
SETUP_SECONDS = 0.05
PER_OBSTACLE_SECONDS = 3.5e-7
PER_SAMPLE_SECONDS = 1.5e-6
F_SCALE = 0.012
F_POWER = 0.75
F_MAX = 0.9
F_DENSE_SCALE = 0.0151
F_DENSE_POWER = 0.228
#: The fast method's estimate keeps its own calibration (of the dilute branch and the
#: former 120 ns per step).
FAST_STEP_SECONDS = 120e-9
FAST_STEP_GAIN = 100.0
FILE_OVERHEAD_BYTES = 20_000
STORED_SAMPLE_BYTES = 40.0
RECORD_POINT_BYTES = 10.0


@dataclass(frozen=True)
class CampaignEstimate:
    n_runs: int
    cpu_seconds: float
    disk_bytes: float

    def wall_seconds(self, workers: int) -> float:
        return self.cpu_seconds / max(1, workers)


def run_seconds(spec: CampaignSpec, c: Condition) -> float:
    """Estimated CPU seconds of one untrapped run of condition ``c``."""
    p = spec.params(c)
    method = spec.setting(c, "method")  # a campaign may have the method as an axis
    dilute = min(F_MAX, F_SCALE * c.rho_l2**F_POWER)
    if method == "verlet":
        step_cost = 1.0 * STEP_SECONDS
    elif method == "fast":
        step_cost = dilute / FAST_STEP_GAIN * FAST_STEP_SECONDS
    else:
        step_cost = min(dilute, F_DENSE_SCALE * c.rho_l2**F_DENSE_POWER) * STEP_SECONDS
    steps = p.run_time / p.dt
    return (SETUP_SECONDS + p.n_obstacles * PER_OBSTACLE_SECONDS
            + p.run_time / spec.sample_dt * PER_SAMPLE_SECONDS + steps * step_cost)


def run_bytes(spec: CampaignSpec, c: Condition) -> float:
    run_time = spec.params(c).run_time
    return (FILE_OVERHEAD_BYTES + (run_time / spec.store_dt + 1) * STORED_SAMPLE_BYTES
            + (run_time / spec.coarse_dt + 40) * RECORD_POINT_BYTES)


def estimate(spec: CampaignSpec) -> CampaignEstimate:
    """Totals over the campaign's runs (cut conditions excluded)."""
    cpu = disk = 0.0
    for c in spec.conditions():
        cpu += spec.realizations * run_seconds(spec, c)
        disk += spec.realizations * run_bytes(spec, c)
    return CampaignEstimate(spec.n_runs, cpu, disk)
