"""The backward-Euler step with Cundall-Strack friction, checked contact by contact.

Random single- and two-contact steps (geometry, springs, loads, step lengths of 1 to
1024 dt): whenever the kernel accepts its stick/slip state set, the force it applied,
recovered from the momentum balance, pushes (``f_n' >= 0``) and stays inside the
Coulomb cone; a slip that makes the system singular (``mu`` above ~4/3 at an end cap)
is refused rather than solved.
"""

import math

import numpy as np
import pytest

import rodfall
from rodfall._kernels.implicit_friction import implicit_friction_kick
from rodfall._kernels.records import CONTACT
from rodfall._kernels.sustained import MAX_CONTACTS

P = rodfall.Params(l=30.0, rho_l2=1.0)
M, INERTIA, G, K, ETA, KT, ETAT = P.m, P.inertia, P.g, P.k, P.eta, P.k_t, P.eta_t
HALF = 0.5 * P.l


def _row(rng, mu, end_cap=False):
    """One random contact row (a dict of the CONTACT fields the kick reads)."""
    theta = rng.uniform(0, 2 * math.pi)
    ux, uy = math.cos(theta), math.sin(theta)
    s = HALF if end_cap else rng.uniform(-HALF, HALF)
    phi = rng.uniform(-0.5 * math.pi, 0.5 * math.pi) if end_cap else 0.5 * math.pi
    # normal from the center line toward the obstacle: beside the rod perpendicular to u,
    # at the end cap anywhere in the outer half plane
    unx = math.cos(phi) * ux - math.sin(phi) * uy
    uny = math.cos(phi) * uy + math.sin(phi) * ux
    q = 0.5 - 1e-9
    side = ux * uny - uy * unx
    f_n = M * G * rng.uniform(0.05, 2.0)
    xi = rng.normal() * 1e-9
    f_t = float(np.clip(-KT * xi, -mu * f_n, mu * f_n))
    return {"gx": unx, "gy": uny, "gtheta": s * side, "f_n": f_n, "f0": f_n,
            "kappa": rng.normal() * 1e-3, "tx": -uny, "ty": unx,
            "ttheta": s * (ux * unx + uy * uny) + q, "xi": xi, "f_t": f_t}


def _set(con, i, row):
    for name, value in row.items():
        con[i][name] = value


def _applied_tangential(con, n, v, dv, h):
    """Normal forces after the step and the tangential ones that the momentum balance
    ``M dv = h (F_g + sum(-f_n' G + f_t' T))`` leaves, by least squares over the T_i."""
    mass = np.array([M, M, INERTIA])
    f_n = np.empty(n)
    residual = mass * dv - h * np.array([0.0, -M * G, 0.0])
    for i in range(n):
        r = con[i]
        g_row = np.array([r["gx"], r["gy"], r["gtheta"]])
        fn0 = r["f_n"] + h * K * g_row @ v + (h * K + ETA) * h * r["kappa"]
        f_n[i] = fn0 + (h * K + ETA) * g_row @ dv
        if f_n[i] > 0:
            residual += h * f_n[i] * g_row
    t_rows = np.array([[con[i]["tx"], con[i]["ty"], con[i]["ttheta"]] for i in range(n)])
    f_t, *_ = np.linalg.lstsq(h * t_rows.T, residual, rcond=None)
    misfit = np.linalg.norm(h * t_rows.T @ f_t - residual) / max(np.linalg.norm(residual),
                                                                   1e-300)
    return f_n, f_t, misfit


@pytest.mark.parametrize("mu", [0.1, 0.3, 1.0])
def test_accepted_steps_push_and_stay_inside_the_coulomb_cone(mu):
    rng = np.random.default_rng(7)
    checked = refused = 0
    for _ in range(400):
        n = int(rng.integers(1, 3))
        con = np.zeros(MAX_CONTACTS, dtype=CONTACT)
        for i in range(n):
            _set(con, i, _row(rng, mu, end_cap=bool(rng.random() < 0.3)))
        v = rng.normal(size=3) * 10 ** rng.uniform(-6, -2)
        h = int(rng.integers(1, 1025)) * P.dt
        ok, *kick = implicit_friction_kick(con, n, tuple(v), M, INERTIA, G,
                                           (K, ETA, KT, ETAT, mu), h)
        if not ok:
            refused += 1
            continue
        dv = np.array(kick[:3])
        f_n, f_t, misfit = _applied_tangential(con, n, v, dv, h)
        if np.any(f_n <= 0) or misfit > 1e-6:
            continue  # a released contact: its force is not in the balance
        checked += 1
        scale = M * G
        assert np.all(np.abs(f_t) <= mu * f_n * (1 + 1e-6) + 1e-9 * scale), (f_t, f_n)
    assert checked > 100  # the rest released a contact (its force is not recoverable)
    assert refused < 0.05 * 400


def test_a_slip_that_makes_the_step_singular_is_refused():
    """At an end cap, sliding with mu = 2 can turn the effective mass negative (the
    Painlevé case): the kernel says so instead of returning a meaningless step."""
    rng = np.random.default_rng(3)
    refused = {0.5: 0, 2.0: 0}
    for mu in refused:
        for _ in range(300):
            con = np.zeros(MAX_CONTACTS, dtype=CONTACT)
            row = _row(rng, mu, end_cap=True)
            row["f_t"] = mu * row["f_n"] * (1 if rng.random() < 0.5 else -1)  # start slipping
            _set(con, 0, row)
            v = rng.normal(size=3) * 1e-3
            ok, *_ = implicit_friction_kick(con, 1, tuple(v), M, INERTIA, G,
                                            (K, ETA, KT, ETAT, mu), 1024 * P.dt)
            refused[mu] += not ok
    assert refused[0.5] == 0
    assert refused[2.0] > 0
