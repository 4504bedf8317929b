"""Rough CPU-time and disk estimates of a campaign (for ``rodfall sweep show``).

CPU: the exact method costs little in free flight; the steps it integrates one by one
(contacts) dominate. Per run, ``seconds ~ SETUP + N_obstacles * PER_OBSTACLE +
(T / sample_dt) * PER_SAMPLE + (T / dt) * f(rho l^2) * STEP_SECONDS`` with the
integrated fraction ``f = min(F_MAX, F_SCALE * (rho l^2)^F_POWER)``, calibrated on the
``demo`` preset (2-core x86 machine, l = 30 and 300; measured f = 0.05 at rho l^2 = 5 and
0.05-0.16 at 30, about 110-145 ns per integrated step). Runs that trap stop early, so
this is an upper-side estimate; real campaigns at high density finish sooner.
``method = "verlet"`` integrates every step (``f = 1``); ``method = "fast"`` integrates
the contact steps about ``FAST_STEP_GAIN`` times more cheaply (calibrated on the paper
grid with 2 realizations: 464 CPU-s measured, 600 s estimated).

Disk: stored samples ``T / store_dt + 1`` of 8 columns plus the record's coarse grid,
compressed, plus a fixed HDF5 overhead per file.
"""

from __future__ import annotations

from dataclasses import dataclass

from .spec import CampaignSpec, Condition

__all__ = ["CampaignEstimate", "estimate", "run_seconds"]

STEP_SECONDS = 120e-9
SETUP_SECONDS = 0.05
PER_OBSTACLE_SECONDS = 3.5e-7
PER_SAMPLE_SECONDS = 1.5e-6
F_SCALE = 0.012
F_POWER = 0.75
F_MAX = 0.9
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
    fraction = 1.0 if method == "verlet" else min(F_MAX, F_SCALE * c.rho_l2**F_POWER)
    if method == "fast":
        fraction /= FAST_STEP_GAIN
    steps = p.run_time / p.dt
    return (SETUP_SECONDS + p.n_obstacles * PER_OBSTACLE_SECONDS
            + p.run_time / spec.sample_dt * PER_SAMPLE_SECONDS + steps * fraction * STEP_SECONDS)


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
