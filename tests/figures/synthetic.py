"""A small synthetic campaign (no engine): made-up trajectories reduced by rodfall.analysis.

Each run falls at a speed that depends on ``(l, rho l^2)``, with noise, while its
orientation diffuses; runs at the higher densities trap part-way. The figures are
checked against the analysis functions applied to these data, so the physics of the
synthetic model does not matter, only that every observable is defined.
"""

from __future__ import annotations

import math

import matplotlib

matplotlib.use("Agg")

import numpy as np
import pandas as pd

from rodfall import Params, Trajectory
from rodfall.analysis import run_record, summarize_condition

LS = (30.0, 300.0)
RHOS = (0.1, 0.7, 5.0, 30.0)
MUS = (0.1, 0.3, 1.0)
T = 200.0
SAMPLE_DT = 0.5
N_RUNS = 6


def synthetic_trajectory(l: float, rho_l2: float, mu: float, k: int) -> Trajectory:
    """Run ``k`` of a condition: drift, noise, rotational diffusion, maybe trapping."""
    rng = np.random.default_rng([int(l), int(1000 * rho_l2), int(10 * mu), k])
    t = np.arange(0.0, T + 0.5 * SAMPLE_DT, SAMPLE_DT)
    speed = (1.0 + math.log10(l)) * (1.0 + 0.5 * k) / (1.0 + rho_l2) ** 0.3 / (1 + mu)
    noise = np.cumsum(rng.normal(0.0, 0.5, t.size))
    y = 1000.0 - speed * t - 0.5 * np.minimum(t, 2.0) ** 2 + noise - noise[0]
    x = 500.0 + np.cumsum(rng.normal(0.0, 1.0, t.size))
    diffusion = 0.05 / (1.0 + rho_l2)
    theta = 1.0 + np.cumsum(rng.normal(0.0, math.sqrt(2 * diffusion * SAMPLE_DT), t.size))
    trapped = rho_l2 >= 5.0 and k % 3 != 0  # four of six trap at the high densities
    if trapped:
        n = int(t.size * (0.3 + 0.1 * k) / (1 + rho_l2 / 30))
        t, x, y, theta = t[:n], x[:n], y[:n], theta[:n]
    zeros = np.zeros_like(t)
    return Trajectory(
        t=t, x=x, y=y, theta=theta, vx=zeros, vy=zeros, omega=zeros,
        n_contacts=(np.arange(t.size) % 7 == 3).astype(np.int32),
        trapped=trapped, t_trap=float(t[-1]) if trapped else math.nan,
        y_trap=float(y[-1] - y[0]) if trapped else math.nan,
        params=Params(l=l, rho_l2=rho_l2, mu=mu, T=T), seed=100 + k, sample_dt=SAMPLE_DT,
        t_end=float(t[-1]),
    )


class FakeCampaign:
    """In-memory stand-in for :class:`rodfall.sweep.Campaign` (the figures' interface)."""

    def __init__(self, conditions):
        self._trajs = {c: [synthetic_trajectory(*c, k) for k in range(N_RUNS)]
                       for c in conditions}
        self._records = {c: [run_record(tr) for tr in trs] for c, trs in self._trajs.items()}

    def _key(self, l, rho_l2, mu):
        for c in self._trajs:
            if np.allclose(c, (l, rho_l2, mu)):
                return c
        raise KeyError((l, rho_l2, mu))

    def conditions(self):
        return list(self._trajs)

    def records(self, l, rho_l2, mu=0.0):
        return self._records[self._key(l, rho_l2, mu)]

    def trajectories(self, l, rho_l2, mu=0.0, n=None):
        return self._trajs[self._key(l, rho_l2, mu)][:n]

    def summary(self):
        rows = [{**summarize_condition(recs), "mu": c[2]} for c, recs in self._records.items()]
        return pd.DataFrame(rows)
