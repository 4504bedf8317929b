"""One backward-Euler step of sustained contacts with Cundall-Strack friction (mu > 0).

The frictionless step (:mod:`.implicit`) extended by the tangential force of each
contact. ``T_i = (u_t, (s u + q u_n) x u_t)_z`` maps the velocity to the tangential
velocity ``v_t,i = T_i . v`` of the rod's material point at the obstacle
(``u_t = e_z x u_n``), and the obstacle pushes the rod with ``f_t,i T_i``. Each
contact is in one of three states, found by an active set within the step:

- *stick*: the spring and dashpot, backward Euler in the spring
  (``xi' = xi + h v_t'``): ``f_t' = -k_t xi - (h k_t + eta_t) v_t'``;
- *slip*: the Coulomb force ``f_t' = sigma mu f_n'`` with the normal force of the
  same step (``sigma = +-1``, opposing the slip);
- *released*: the normal force would pull; no force at all.

With ``f_n' = f_n0 + (h k + eta) G . dv`` (``f_n0``: the normal force at ``dv = 0``,
as in the frictionless step) the momentum balance ``M dv = h (F_g + sum_i (-f_n,i' G_i
+ f_t,i' T_i))`` is a 3x3 linear system, symmetric unless a contact slips. It is
solved, every contact's state checked (stick -> slip when ``|f_t'| > mu f_n'``,
slip -> stick when the slip velocity ``v_t'`` reverses within the step, i.e. points
along the friction force; any -> released when ``f_n' < 0``), and solved again until no
state changes. When that does not happen within ``2 n + 2`` solves, or a slip makes the
system singular (``mu`` above about 4/3 at an end cap: the Painlevé case), the step is
taken at ``dt`` with velocity Verlet instead. The spring history is not
written here: the contact sum after the step advances ``xi`` by ``h v_t'`` with the
new velocity and resets it to the cap on slip (:func:`.friction.pair_friction_force`),
which is the same backward-Euler update, so a contact handed between steps at ``dt``
and sustained steps keeps one Cundall-Strack history. The position moves as in the
frictionless step, with the tangential directions of sticking contacts also counted
as constrained (moved by ``h v'``; after all the normals, whose path curvature keeps a
sliding contact closed) and sliding ones free (velocity Verlet).
"""

import numpy as np

from . import jit

RELEASED, STICK, SLIP_POS, SLIP_NEG = 0, 1, 2, 3


@jit
def _solve3(a, b1, b2, b3):
    """Solve the general 3x3 system ``a x = b`` by Cramer's rule; also returns ``det a``."""
    c11 = a[1, 1] * a[2, 2] - a[1, 2] * a[2, 1]
    c12 = a[1, 2] * a[2, 0] - a[1, 0] * a[2, 2]
    c13 = a[1, 0] * a[2, 1] - a[1, 1] * a[2, 0]
    det = a[0, 0] * c11 + a[0, 1] * c12 + a[0, 2] * c13
    c21 = a[0, 2] * a[2, 1] - a[0, 1] * a[2, 2]
    c22 = a[0, 0] * a[2, 2] - a[0, 2] * a[2, 0]
    c23 = a[0, 1] * a[2, 0] - a[0, 0] * a[2, 1]
    c31 = a[0, 1] * a[1, 2] - a[0, 2] * a[1, 1]
    c32 = a[0, 2] * a[1, 0] - a[0, 0] * a[1, 2]
    c33 = a[0, 0] * a[1, 1] - a[0, 1] * a[1, 0]
    return ((c11 * b1 + c21 * b2 + c31 * b3) / det,
            (c12 * b1 + c22 * b2 + c32 * b3) / det,
            (c13 * b1 + c23 * b2 + c33 * b3) / det, det)


@jit
def _normal_force0(row, vx, vy, om, k, eta, step):
    """``f_n'`` at ``dv = 0``: ``f_n + h k G.v + (h k + eta) h kappa``."""
    g_v = row.gx * vx + row.gy * vy + row.gtheta * om
    return row.f_n + step * k * g_v + (step * k + eta) * step * row.kappa


@jit
def _solve_states(con, n_con, states, vx, vy, om, m, inertia, g, k, eta, k_t, eta_t, mu,
                  step, a):
    """``dv`` of the step for the contact ``states`` (``a``: a 3x3 scratch matrix), and
    ``det a / det M`` (not positive: a slipping contact makes the step unsolvable, the
    Painlevé case of ``mu`` above about 4/3)."""
    a[:, :] = 0.0
    a[0, 0] = m
    a[1, 1] = m
    a[2, 2] = inertia
    b1, b2, b3 = 0.0, -step * m * g, 0.0
    cn = step * (step * k + eta)
    ct = step * (step * k_t + eta_t)
    for i in range(n_con):
        if states[i] == RELEASED:
            continue
        row = con[i]
        gv = (row.gx, row.gy, row.gtheta)
        tv = (row.tx, row.ty, row.ttheta)
        fn0 = _normal_force0(row, vx, vy, om, k, eta, step)
        for r in range(3):
            for c in range(3):
                a[r, c] += cn * gv[r] * gv[c]
        b1 -= step * fn0 * gv[0]
        b2 -= step * fn0 * gv[1]
        b3 -= step * fn0 * gv[2]
        if states[i] == STICK:
            ft0 = -k_t * row.xi - (step * k_t + eta_t) * (tv[0] * vx + tv[1] * vy + tv[2] * om)
            for r in range(3):
                for c in range(3):
                    a[r, c] += ct * tv[r] * tv[c]
        else:
            sigma = 1.0 if states[i] == SLIP_POS else -1.0
            ft0 = sigma * mu * fn0
            for r in range(3):
                for c in range(3):
                    a[r, c] -= sigma * mu * cn * tv[r] * gv[c]
        b1 += step * ft0 * tv[0]
        b2 += step * ft0 * tv[1]
        b3 += step * ft0 * tv[2]
    dvx, dvy, dom, det = _solve3(a, b1, b2, b3)
    return dvx, dvy, dom, det / (m * m * inertia)


@jit
def _update_states(con, n_con, states, vx, vy, om, dvx, dvy, dom, k, eta, k_t, eta_t, mu,
                   step):
    """Move each contact to the state its forces after ``dv`` call for; True if any moved."""
    changed = False
    for i in range(n_con):
        if states[i] == RELEASED:
            continue
        row = con[i]
        f_n = (_normal_force0(row, vx, vy, om, k, eta, step)
               + (step * k + eta) * (row.gx * dvx + row.gy * dvy + row.gtheta * dom))
        if f_n < 0.0:
            states[i] = RELEASED
            changed = True
            continue
        v_t = row.tx * (vx + dvx) + row.ty * (vy + dvy) + row.ttheta * (om + dom)
        new = states[i]
        if new == STICK:
            f_t = -k_t * row.xi - (step * k_t + eta_t) * v_t
            if abs(f_t) > mu * f_n:
                new = SLIP_POS if f_t > 0.0 else SLIP_NEG
        elif (v_t > 0.0) == (new == SLIP_POS) and v_t != 0.0:
            new = STICK  # the slip reversed within the step: the friction force holds it
        if new != states[i]:
            states[i] = new
            changed = True
    return changed


@jit
def _lag(dirs, targets, n_dirs, dvx, dvy, dom, inv_m, inv_i):
    """``dv_f / 2 - d`` for the constrained directions ``dirs[:n_dirs]`` (rows of 3) with
    required ``dir . d = targets`` (see :mod:`.implicit`): Gram-Schmidt in ``M^-1``."""
    basis = np.zeros((3, 3))
    norms = np.ones(3)
    coef = np.zeros(3)        # d = sum_j coef_j M^-1 e_j
    n_basis = 0
    for i in range(n_dirs):
        if n_basis == 3:
            break
        e = dirs[i].copy()
        full = (e[0] * e[0] + e[1] * e[1]) * inv_m + e[2] * e[2] * inv_i
        p = np.zeros(3)
        for j in range(n_basis):
            p[j] = ((basis[j, 0] * e[0] + basis[j, 1] * e[1]) * inv_m
                    + basis[j, 2] * e[2] * inv_i) / norms[j]
            e -= p[j] * basis[j]
        norm = (e[0] * e[0] + e[1] * e[1]) * inv_m + e[2] * e[2] * inv_i
        if norm <= 1e-12 * full:
            continue  # dependent on the directions before it
        basis[n_basis] = e
        norms[n_basis] = norm
        rest = targets[i]
        for j in range(n_basis):
            rest -= p[j] * coef[j] * norms[j]
        coef[n_basis] = rest / norm
        n_basis += 1
    lag_x, lag_y, lag_t = 0.5 * dvx, 0.5 * dvy, 0.5 * dom
    for j in range(n_basis):
        w = 0.5 * (basis[j, 0] * dvx + basis[j, 1] * dvy + basis[j, 2] * dom) / norms[j] + coef[j]
        lag_x -= w * basis[j, 0] * inv_m
        lag_y -= w * basis[j, 1] * inv_m
        lag_t -= w * basis[j, 2] * inv_i
    return lag_x, lag_y, lag_t


@jit
def implicit_friction_kick(con, n_con, vx, vy, om, m, inertia, g, k, eta, k_t, eta_t, mu,
                           step):
    """Velocity change and position lag of one frictional backward-Euler step.

    ``con`` holds the :data:`~.records.CONTACT` rows of the ``n_con`` pushing contacts,
    with their tangential rows ``T``, springs ``xi`` and current ``f_t``. Returns
    ``(ok, dvx, dvy, dom, lag_x, lag_y, lag_theta)``, the last six as
    :func:`.implicit.implicit_contact_kick` does; ``ok`` is False when the active set did
    not settle within ``2 n + 2`` solves (about 1% of random multi-contact steps) or the
    system is singular: no state set then gives forces inside the Coulomb cone, and the
    caller takes the step at ``dt`` with velocity Verlet instead.
    """
    states = np.empty(n_con, dtype=np.int64)
    for i in range(n_con):
        row = con[i]
        if abs(row.f_t) < mu * row.f0:  # the measured force: f_n has the curvature term
            states[i] = STICK
        else:
            states[i] = SLIP_POS if row.f_t > 0.0 else SLIP_NEG
    a = np.empty((3, 3))
    used = states.copy()
    dvx = dvy = dom = 0.0
    converged = False
    for _ in range(2 * n_con + 2):
        used[:] = states
        dvx, dvy, dom, det_ratio = _solve_states(con, n_con, used, vx, vy, om, m, inertia, g,
                                                 k, eta, k_t, eta_t, mu, step, a)
        if not det_ratio > 1e-12:
            break  # unsolvable (a slip with mu above ~4/3): the caller steps at dt
        if not _update_states(con, n_con, states, vx, vy, om, dvx, dvy, dom, k, eta, k_t,
                              eta_t, mu, step):
            converged = True
            break
    if not converged:  # the caller steps at dt: the forces of no state set are consistent
        return False, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    # constrained directions: every pushing normal first (their path curvature keeps a
    # sliding contact closed), then the tangents of sticking contacts
    dirs = np.empty((2 * n_con, 3))
    targets = np.zeros(2 * n_con)
    n_dirs = 0
    for i in range(n_con):
        if used[i] != RELEASED:
            row = con[i]
            dirs[n_dirs, 0], dirs[n_dirs, 1], dirs[n_dirs, 2] = row.gx, row.gy, row.gtheta
            targets[n_dirs] = 0.5 * step * row.kappa
            n_dirs += 1
    for i in range(n_con):
        if used[i] == STICK:
            row = con[i]
            dirs[n_dirs, 0], dirs[n_dirs, 1], dirs[n_dirs, 2] = row.tx, row.ty, row.ttheta
            n_dirs += 1
    lag_x, lag_y, lag_t = _lag(dirs, targets, n_dirs, dvx, dvy, dom, 1.0 / m, 1.0 / inertia)
    return True, dvx, dvy, dom, lag_x, lag_y, lag_t
