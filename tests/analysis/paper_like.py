"""A synthetic summary table on the paper's grid that obeys the paper's scaling laws.

7 lengths x 25 densities (cut at ``rho d l <= 1``), units ``d = g = 1``. The plateau speed
is the sharp (p-norm) combination of the three regimes the paper states,

    v = max(v_dilute, min(v_intermediate, v_dense)),
    v_dilute = (rho l)^(-1/2),  v_intermediate = rho l^(5/2),  v_dense = a (rho d)^(-1/2),

(crossovers at ``rho l^2 = 1`` and ``rho d^(1/3) l^(5/3) = a^(2/3)``; the speed-up from
the dip to the peak is ``a^(2/3) l^(1/3)``, none where ``a sqrt(l) < 1``), with
relative noise ``NOISE`` and standard errors to match; ``tau_rot sqrt(g/l)`` is
``(rho l^2)^(1/2)`` below ``rho l^2 = 1`` and ``rho l^2`` above, bending up past
``rho d^(1/3) l^(5/3) = 1`` (shorter rods leave the collapse) and omitted beyond the lag
window; ``-<y_trap> = Y0 / (rho^3 d^3 l^2)`` where at least three rods trap. The
figures' tests draw it at full size; the claims' tests check that the measured slopes
come back within their standard errors.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

LS = (10.0, 30.0, 100.0, 300.0, 1000.0, 3000.0, 10000.0)
RHOS = tuple(float(r) for r in np.geomspace(0.05, 500.0, 25))
NOISE = 0.03
P = 12.0  # sharpness of the crossovers
Y0 = 0.05
COLUMNS = ("l", "rho_l2", "mu", "n_runs", "n_trapped", "plateau_speed", "plateau_speed_se",
           "t_plateau", "n_plateau", "tau_rot", "tau_rot_err", "tau_rot_reason",
           "y_trap_mean", "y_trap_se", "n_planned")


def _soft_max(a, b):
    return (a**P + b**P) ** (1 / P)


def _soft_min(a, b):
    return (a**-P + b**-P) ** (-1 / P)


#: Amplitude of the dense branch: l/d = 10 shows no upturn, l/d = 30 a weak one.
A_DENSE = 0.3


def model_speed(l, rho, a=A_DENSE):
    return _soft_max((rho * l) ** -0.5, _soft_min(rho * l**2.5, a * rho**-0.5))


def paper_like_summary(seed: int = 0, mus=(0.0,), a_by_mu=None, noise: float = NOISE,
                       ) -> pd.DataFrame:
    """The synthetic summary (columns of ``rodfall.sweep.SUMMARY_COLUMNS``); ``a_by_mu``
    sets the dense amplitude per friction coefficient (a smaller one, a weaker upturn)."""
    rng = np.random.default_rng(seed)
    rows = []
    for mu in mus:
        a = (a_by_mu or {}).get(mu, A_DENSE)
        for l in LS:
            for rho_l2 in RHOS:
                if rho_l2 > l:
                    continue
                rho = rho_l2 / l**2
                v = model_speed(l, rho, a)
                speed = v * (1 + noise * rng.standard_normal())
                x_dense = rho * l ** (5 / 3)
                tau_l = _soft_max(rho_l2**0.5, rho_l2) * max(1.0, x_dense) ** 1.5
                tau = tau_l * np.sqrt(l) * (1 + noise * rng.standard_normal())
                window = 2500.0
                omitted = tau > window
                trap = Y0 / (rho**3 * l**2)
                traps = trap < 20 * v * 5000 and rho_l2 >= 5
                n_trapped = 20 if traps else 1
                rows.append({
                    "l": l, "rho_l2": rho_l2, "mu": mu, "n_runs": 32, "n_trapped": n_trapped,
                    "plateau_speed": speed, "plateau_speed_se": noise * v,
                    "t_plateau": 5000.0, "n_plateau": 32,
                    "tau_rot": np.nan if omitted else tau,
                    "tau_rot_err": np.nan if omitted else noise * tau_l * np.sqrt(l),
                    "tau_rot_reason": "C does not reach 1/e" if omitted else "",
                    "y_trap_mean": -trap * (1 + 2 * noise * rng.standard_normal())
                    if traps else np.nan,
                    "y_trap_se": 2 * noise * trap if traps else np.nan,
                    "n_planned": 32,
                })
    return pd.DataFrame(rows, columns=list(COLUMNS))


def paper_like_records(summary: pd.DataFrame, seed: int = 0, n: int = 32):
    """Run records (``fall``, ``trapped``) per ``(l, rho_l2)`` for the survival curves:
    exponential trapping distances of mean ``-y_trap_mean``, censored at the distance
    fallen in ``T = 5000`` at the plateau speed."""
    rng = np.random.default_rng(seed)
    out = {}
    for row in summary.itertuples():
        if row.mu != 0.0:
            continue
        reach = row.plateau_speed * 5000.0
        mean = -row.y_trap_mean if np.isfinite(row.y_trap_mean) else 1e3 * reach
        fall = rng.exponential(mean, n)
        trapped = fall < reach
        out[(row.l, row.rho_l2)] = [{"fall": float(min(f, reach)), "trapped": bool(t)}
                                    for f, t in zip(fall, trapped, strict=True)]
    return out
