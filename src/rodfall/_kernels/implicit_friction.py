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

from . import jit

RELEASED, STICK, SLIP_POS, SLIP_NEG = 0, 1, 2, 3

# The contacts' states are packed two bits a contact into one integer, and the 3x3 system
# and the Gram-Schmidt basis are scalars: this runs once or twice per sustained step, and
# the small arrays it used to allocate (a dozen a call) and their reference counts cost
# more than the arithmetic.


@jit(inline="always")
def _state(states, i):
    """The state of contact ``i`` in the packed ``states``."""
    return (states >> (2 * i)) & 3


@jit(inline="always")
def _with_state(states, i, state):
    """``states`` with contact ``i`` set to ``state``."""
    return (states & ~(3 << (2 * i))) | (state << (2 * i))


@jit
def _solve3(a00, a01, a02, a10, a11, a12, a20, a21, a22, b1, b2, b3):
    """Solve the general 3x3 system ``a x = b`` by Cramer's rule; also returns ``det a``."""
    c11 = a11 * a22 - a12 * a21
    c12 = a12 * a20 - a10 * a22
    c13 = a10 * a21 - a11 * a20
    det = a00 * c11 + a01 * c12 + a02 * c13
    c21 = a02 * a21 - a01 * a22
    c22 = a00 * a22 - a02 * a20
    c23 = a01 * a20 - a00 * a21
    c31 = a01 * a12 - a02 * a11
    c32 = a02 * a10 - a00 * a12
    c33 = a00 * a11 - a01 * a10
    return ((c11 * b1 + c21 * b2 + c31 * b3) / det,
            (c12 * b1 + c22 * b2 + c32 * b3) / det,
            (c13 * b1 + c23 * b2 + c33 * b3) / det, det)


@jit
def _normal_force0(row, vx, vy, om, k, eta, step):
    """``f_n'`` at ``dv = 0``: ``f_n + h k G.v + (h k + eta) h kappa``."""
    g_v = row.gx * vx + row.gy * vy + row.gtheta * om
    return row.f_n + step * k * g_v + (step * k + eta) * step * row.kappa


@jit(inline="always")
def _add_outer(a, c, u, v):
    """The 3x3 matrix ``a`` (a 9-tuple, row by row) plus ``c u v^T`` (``(c u_r) v_k``
    each)."""
    a00, a01, a02, a10, a11, a12, a20, a21, a22 = a
    u0, u1, u2 = u
    v0, v1, v2 = v
    return (a00 + c * u0 * v0, a01 + c * u0 * v1, a02 + c * u0 * v2,
            a10 + c * u1 * v0, a11 + c * u1 * v1, a12 + c * u1 * v2,
            a20 + c * u2 * v0, a21 + c * u2 * v1, a22 + c * u2 * v2)


@jit
def _solve_states(con, n_con, states, vel, m, inertia, g, law, step):
    """``dv`` of the step for the contact ``states`` (packed) from velocity ``vel = (vx,
    vy, om)``, the contact ``law = (k, eta, k_t, eta_t, mu)``, and ``det a / det M`` (not
    positive: a slipping contact makes the step unsolvable, the Painlevé case of ``mu``
    above about 4/3)."""
    vx, vy, om = vel
    k, eta, k_t, eta_t, mu = law
    a = (m, 0.0, 0.0,
         0.0, m, 0.0,
         0.0, 0.0, inertia)
    b1, b2, b3 = 0.0, -step * m * g, 0.0
    cn = step * (step * k + eta)
    ct = step * (step * k_t + eta_t)
    for i in range(n_con):
        state = _state(states, i)
        if state == RELEASED:
            continue
        row = con[i]
        g0, g1, g2 = row.gx, row.gy, row.gtheta
        t0, t1, t2 = row.tx, row.ty, row.ttheta
        fn0 = _normal_force0(row, vx, vy, om, k, eta, step)
        a = _add_outer(a, cn, (g0, g1, g2), (g0, g1, g2))
        b1 -= step * fn0 * g0
        b2 -= step * fn0 * g1
        b3 -= step * fn0 * g2
        if state == STICK:
            ft0 = -k_t * row.xi - (step * k_t + eta_t) * (t0 * vx + t1 * vy + t2 * om)
            a = _add_outer(a, ct, (t0, t1, t2), (t0, t1, t2))
        else:
            sigma = 1.0 if state == SLIP_POS else -1.0
            ft0 = sigma * mu * fn0
            a = _add_outer(a, -(sigma * mu * cn), (t0, t1, t2), (g0, g1, g2))
        b1 += step * ft0 * t0
        b2 += step * ft0 * t1
        b3 += step * ft0 * t2
    a00, a01, a02, a10, a11, a12, a20, a21, a22 = a
    dvx, dvy, dom, det = _solve3(a00, a01, a02, a10, a11, a12, a20, a21, a22, b1, b2, b3)
    return dvx, dvy, dom, det / (m * m * inertia)


@jit
def _update_states(con, n_con, states, vel, dv, law, step):
    """The states each contact's forces after ``dv = (dvx, dvy, dom)`` from ``vel = (vx,
    vy, om)`` call for (packed; ``law = (k, eta, k_t, eta_t, mu)``), and whether any
    contact moved."""
    vx, vy, om = vel
    dvx, dvy, dom = dv
    k, eta, k_t, eta_t, mu = law
    changed = False
    for i in range(n_con):
        state = _state(states, i)
        if state == RELEASED:
            continue
        row = con[i]
        f_n = (_normal_force0(row, vx, vy, om, k, eta, step)
               + (step * k + eta) * (row.gx * dvx + row.gy * dvy + row.gtheta * dom))
        if f_n < 0.0:
            states = _with_state(states, i, RELEASED)
            changed = True
            continue
        v_t = row.tx * (vx + dvx) + row.ty * (vy + dvy) + row.ttheta * (om + dom)
        new = state
        if new == STICK:
            f_t = -k_t * row.xi - (step * k_t + eta_t) * v_t
            if abs(f_t) > mu * f_n:
                new = SLIP_POS if f_t > 0.0 else SLIP_NEG
        elif (v_t > 0.0) == (new == SLIP_POS) and v_t != 0.0:
            new = STICK  # the slip reversed within the step: the friction force holds it
        if new != state:
            states = _with_state(states, i, new)
            changed = True
    return states, changed


@jit(inline="always")
def _project_out(e0, e1, e2, b0, b1, b2, norm, inv_m, inv_i):
    """``(p, e - p b)`` with ``p = <b, e> / norm`` in the metric ``M^-1``."""
    p = ((b0 * e0 + b1 * e1) * inv_m + b2 * e2 * inv_i) / norm
    return p, e0 - p * b0, e1 - p * b1, e2 - p * b2


@jit(inline="always")
def _take_out(lag, b, norm, coef, dv, inv_m, inv_i):
    """The ``lag = (lag_x, lag_y, lag_t)`` less basis direction ``b = (b0, b1, b2)``'s part:
    ``w M^-1 b`` (``dv = (dvx, dvy, dom)``)."""
    lag_x, lag_y, lag_t = lag
    b0, b1, b2 = b
    dvx, dvy, dom = dv
    w = 0.5 * (b0 * dvx + b1 * dvy + b2 * dom) / norm + coef
    return lag_x - w * b0 * inv_m, lag_y - w * b1 * inv_m, lag_t - w * b2 * inv_i


@jit
def _lag(con, n_con, states, step, dvx, dvy, dom, inv_m, inv_i):
    """``dv_f / 2 - d`` for the constrained directions (see :mod:`.implicit`): every
    pushing normal ``G`` (required ``G . d = step kappa / 2``), then the tangents ``T`` of
    sticking contacts (``T . d = 0``); Gram-Schmidt in ``M^-1``, at most three."""
    b00 = b01 = b02 = b10 = b11 = b12 = b20 = b21 = b22 = 0.0  # the basis, row by row
    n0 = n1 = n2 = 1.0  # their norms
    k0 = k1 = k2 = 0.0  # d = sum_j k_j M^-1 b_j
    n_basis = 0
    for d in range(2 * n_con):
        normal = d < n_con
        i = d if normal else d - n_con
        state = _state(states, i)
        if n_basis == 3 or (state == RELEASED if normal else state != STICK):
            continue
        row = con[i]
        if normal:
            e0, e1, e2, target = row.gx, row.gy, row.gtheta, 0.5 * step * row.kappa
        else:
            e0, e1, e2, target = row.tx, row.ty, row.ttheta, 0.0
        full = (e0 * e0 + e1 * e1) * inv_m + e2 * e2 * inv_i
        p0 = p1 = 0.0
        if n_basis > 0:
            p0, e0, e1, e2 = _project_out(e0, e1, e2, b00, b01, b02, n0, inv_m, inv_i)
        if n_basis > 1:
            p1, e0, e1, e2 = _project_out(e0, e1, e2, b10, b11, b12, n1, inv_m, inv_i)
        norm = (e0 * e0 + e1 * e1) * inv_m + e2 * e2 * inv_i
        if norm <= 1e-12 * full:
            continue  # dependent on the directions before it
        rest = target
        if n_basis > 0:
            rest -= p0 * k0 * n0
        if n_basis > 1:
            rest -= p1 * k1 * n1
        if n_basis == 0:
            b00, b01, b02, n0, k0 = e0, e1, e2, norm, rest / norm
        elif n_basis == 1:
            b10, b11, b12, n1, k1 = e0, e1, e2, norm, rest / norm
        else:
            b20, b21, b22, n2, k2 = e0, e1, e2, norm, rest / norm
        n_basis += 1
    dv = (dvx, dvy, dom)
    lag = (0.5 * dvx, 0.5 * dvy, 0.5 * dom)
    if n_basis > 0:
        lag = _take_out(lag, (b00, b01, b02), n0, k0, dv, inv_m, inv_i)
    if n_basis > 1:
        lag = _take_out(lag, (b10, b11, b12), n1, k1, dv, inv_m, inv_i)
    if n_basis > 2:
        lag = _take_out(lag, (b20, b21, b22), n2, k2, dv, inv_m, inv_i)
    return lag


@jit
def implicit_friction_kick(con, n_con, vel, m, inertia, g, law, step):
    """Velocity change and position lag of one frictional backward-Euler step from
    velocity ``vel = (vx, vy, om)``, with the contact ``law = (k, eta, k_t, eta_t, mu)``.

    ``con`` holds the :data:`~.records.CONTACT` rows of the ``n_con`` pushing contacts,
    with their tangential rows ``T``, springs ``xi`` and current ``f_t``. Returns
    ``(ok, dvx, dvy, dom, lag_x, lag_y, lag_theta)``, the last six as
    :func:`.implicit.implicit_contact_kick` does; ``ok`` is False when the active set did
    not settle within ``2 n + 2`` solves (about 1% of random multi-contact steps) or the
    system is singular: no state set then gives forces inside the Coulomb cone, and the
    caller takes the step at ``dt`` with velocity Verlet instead.
    """
    mu = law[4]
    states = 0
    for i in range(n_con):
        row = con[i]
        if abs(row.f_t) < mu * row.f0:  # the measured force: f_n has the curvature term
            state = STICK
        else:
            state = SLIP_POS if row.f_t > 0.0 else SLIP_NEG
        states = _with_state(states, i, state)
    used = states
    dvx = dvy = dom = 0.0
    converged = False
    solvable = True
    n_solves = 0
    while solvable and not converged and n_solves < 2 * n_con + 2:
        used = states
        dvx, dvy, dom, det_ratio = _solve_states(con, n_con, used, vel, m, inertia, g, law,
                                                 step)
        n_solves += 1
        if not det_ratio > 1e-12:
            solvable = False  # a slip with mu above ~4/3: the caller steps at dt
        else:
            states, changed = _update_states(con, n_con, states, vel, (dvx, dvy, dom), law,
                                             step)
            converged = not changed
    if not converged:  # the caller steps at dt: the forces of no state set are consistent
        return False, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    # constrained directions: every pushing normal first (their path curvature keeps a
    # sliding contact closed), then the tangents of sticking contacts
    lag_x, lag_y, lag_t = _lag(con, n_con, used, step, dvx, dvy, dom, 1.0 / m, 1.0 / inertia)
    return True, dvx, dvy, dom, lag_x, lag_y, lag_t
