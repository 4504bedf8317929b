"""One linearly implicit (backward-Euler) step of sustained frictionless contacts.

The rod's generalized coordinates are ``q = (x, y, theta)`` with mass matrix
``M = diag(m, m, I)``. Obstacle ``i`` pushes with ``-f_i G_i``, where
``f_i = k delta_i + eta v_n,i`` and ``G_i = (u_n, s (u x u_n)_z)`` maps the velocity
to the normal velocity of the touching point, ``v_n,i = G_i . v``. The geometry
curves the path: at fixed velocity the overlap has the second derivative ``kappa_i``
(``omega^2 q - 2 omega v_axial sign`` beside the rod, where the contact point slides
along the axis; ``-v_perp^2 / q - omega^2 s u . u_n`` at an end cap). The overlaps
are only about ``m g / k ~ 1e-9`` d, so this term decides whether a sliding contact
stays closed.

Backward Euler in the contact coordinates: the normal velocity at the end of the
step is ``p_i' = G_i . v' + h kappa_i`` and the overlap ``delta_i' = delta_i + h p_i'``
(``h``: the step length, ``step`` in the code),
so ``f_i' = k delta_i' + eta p_i'``. Linearized in ``v' = v + dv``,

    (M + (h eta + h^2 k) A) dv = h (F + F_gravity - h k A v - sum_i e_i G_i),
    A = sum_i G_i G_i^T,   e_i = (h^2 k + h eta) kappa_i,

(Baraff & Witkin 1998): unconditionally stable and strongly damping for
``omega h >> 1``, so the overlaps follow their slowly changing quasi-static values,
and a steady sliding contact has ``p' = 0`` and no dashpot force whatever ``h``.
The position moves by ``h (v' - dv_f / 2 + sum_i (h kappa_i / 2) w_i)``: ``dv_f`` is
the part of ``dv`` the contacts do not resist (sliding, rotating about a contact,
falling), which so moves as in velocity Verlet, exactly under a constant force; the
``w_i`` (``G_j . w_i = delta_ij``, in the span of ``M^-1 G``) make the overlaps grow by
exactly ``h p_i'`` along the curved path. A contact whose linearized force would turn
attractive within the step is released and the system solved again without it (an
active set): contacts open, never pull.
"""

from . import jit


@jit
def overlap_curvature(s, unx, uny, q, side, ux, uy, vx, vy, om, half_length):
    """``kappa``: ``d^2 delta / dt^2`` of one contact at fixed velocity (module docstring)."""
    if abs(s) < half_length:  # beside the rod: the contact point slides along the axis
        return om * om * q - 2.0 * om * (vx * ux + vy * uy) * side
    px = vx - om * s * uy  # velocity of the end point
    py = vy + om * s * ux
    p_n = px * unx + py * uny
    return -(px * px + py * py - p_n * p_n) / q - om * om * s * (ux * unx + uy * uny)


@jit
def step_rows(con, n_con, vx, vy, om, ux, uy, half_length, r, k, step):
    """Write the step's ``G``, ``f_n`` and ``kappa`` of the ``n_con`` contacts from what
    the contact sum measured (``s, q, nx, ny, f0``), for a step of length ``step`` along
    a path at velocity ``(vx, vy, om)``; returns their total force ``(fx, fy, tau)``.

    A side contact's ``G`` turns with the rod and its arm ``s`` slides at
    ``ds/dt = -v . u + omega q (u x u_n)``, so keeping ``G`` of the step's start would
    make the torque, and the force that balances it, wrong to first order in the slide
    (a long rod slides a quarter of ``d`` in a long step). With ``G`` of the middle of
    the step the overlap's path is ``delta' - delta = G . dq`` to second order, so the
    same backward-Euler equations hold with ``f_n = f0 - (h^2 k / 2) kappa`` (``h``: the
    step; the dashpot term is unchanged). End caps keep ``G`` of the start.
    """
    fx = fy = tau = 0.0
    half = 0.5 * step
    for i in range(n_con):
        row = con[i]
        s, nx, ny = row.s, row.nx, row.ny
        side = ux * ny - uy * nx
        row.kappa = overlap_curvature(s, nx, ny, row.q, side, ux, uy, vx, vy, om, half_length)
        if abs(s) < half_length:
            slide = -(vx * ux + vy * uy) + om * r * side
            row.gx = nx - half * om * ny
            row.gy = ny + half * om * nx
            row.gtheta = (s + half * slide) * side
            row.f_n = row.f0 - half * step * k * row.kappa
        else:
            row.gx, row.gy, row.gtheta, row.f_n = nx, ny, s * side, row.f0
        fx -= row.f_n * row.gx
        fy -= row.f_n * row.gy
        tau -= row.f_n * row.gtheta
    return fx, fy, tau


@jit
def _solve_sym3(s11, s12, s13, s22, s23, s33, b1, b2, b3):
    """Solve the symmetric positive definite 3x3 system by Cramer's rule."""
    c11 = s22 * s33 - s23 * s23
    c12 = s13 * s23 - s12 * s33
    c13 = s12 * s23 - s13 * s22
    c22 = s11 * s33 - s13 * s13
    c23 = s12 * s13 - s11 * s23
    c33 = s11 * s22 - s12 * s12
    det = s11 * c11 + s12 * c12 + s13 * c13
    return ((c11 * b1 + c12 * b2 + c13 * b3) / det,
            (c12 * b1 + c22 * b2 + c23 * b3) / det,
            (c13 * b1 + c23 * b2 + c33 * b3) / det)


@jit
def implicit_contact_kick(con, n_con, force, vel, m, inertia, g, k, eta, step):
    """Velocity change and position lag of one backward-Euler step of length ``step``.

    Parameters
    ----------
    con : ndarray of :data:`~.records.CONTACT`, shape (MAX_CONTACTS,)
        Rows ``(gx, gy, gtheta, f_n, kappa)`` of the ``n_con <= MAX_CONTACTS``
        contacts pushing now.
    force : (fx, fy, tau), floats
        Their total force and torque (``-sum f_i G_i``), gravity excluded.
    vel : (vx, vy, om), floats
        Velocity at the start of the step.
    m, inertia, g, k, eta, step : float
        Mass, moment of inertia, gravity, normal stiffness and damping, step.

    Returns
    -------
    (dvx, dvy, dom, lag_x, lag_y, lag_theta) : the velocity change ``dv`` and
        ``dv_f / 2 - sum_i (step kappa_i / 2) w_i``: the position moves by ``step (v' - lag)``.
    """
    fx, fy, tau = force
    vx, vy, om = vel
    inv_m = 1.0 / m
    inv_i = 1.0 / inertia
    c = step * eta + step * step * k
    hk = step * k
    e_scale = step * step * k + step * eta
    active = (1 << n_con) - 1
    dvx = dvy = dom = 0.0
    # at most n_con + 1 solves, until none releases
    n_solves = 0
    released = 1  # not solved yet
    while released != 0 and n_solves <= n_con:
        a11 = a12 = a13 = a22 = a23 = a33 = 0.0
        f1, f2, f3 = fx, fy, tau
        for i in range(n_con):
            gx, gy, gt = con[i].gx, con[i].gy, con[i].gtheta
            if active & (1 << i):
                a11 += gx * gx
                a12 += gx * gy
                a13 += gx * gt
                a22 += gy * gy
                a23 += gy * gt
                a33 += gt * gt
                e = e_scale * con[i].kappa
                f1 -= e * gx
                f2 -= e * gy
                f3 -= e * gt
            else:  # released: take its force out of the total
                f1 += con[i].f_n * gx
                f2 += con[i].f_n * gy
                f3 += con[i].f_n * gt
        dvx, dvy, dom = _solve_sym3(
            m + c * a11, c * a12, c * a13, m + c * a22, c * a23, inertia + c * a33,
            step * (f1 - hk * (a11 * vx + a12 * vy + a13 * om)),
            step * (f2 - m * g - hk * (a12 * vx + a22 * vy + a23 * om)),
            step * (f3 - hk * (a13 * vx + a23 * vy + a33 * om)))
        released = 0
        for i in range(n_con):
            if active & (1 << i):
                gx, gy, gt = con[i].gx, con[i].gy, con[i].gtheta
                g_dv = gx * dvx + gy * dvy + gt * dom
                g_v = gx * vx + gy * vy + gt * om + g_dv
                if con[i].f_n + hk * g_v + eta * g_dv + e_scale * con[i].kappa < 0.0:
                    released |= 1 << i
        active &= ~released
        n_solves += 1

    lag_x, lag_y, lag_t = _position_lag(con, n_con, active, dvx, dvy, dom, inv_m, inv_i, step)
    return dvx, dvy, dom, lag_x, lag_y, lag_t


@jit
def _position_lag(con, n_con, active, dvx, dvy, dom, inv_m, inv_i, step):
    """``dv_f / 2 - sum_i (step kappa_i / 2) w_i`` of the ``active`` contacts (a bit mask)."""
    # Gram-Schmidt of the active G_i in the metric <a, b> = a . M^-1 b gives the contact
    # directions e_0..e_2 (scalars, not arrays: this runs once per coarse step and
    # allocations would cost more than the arithmetic), with G = e_j + sum_l m_jl e_l.
    e0x = e0y = e0t = e1x = e1y = e1t = e2x = e2y = e2t = 0.0
    n0 = n1 = n2 = 1.0
    m10 = m20 = m21 = 0.0
    t0 = t1 = t2 = 0.0  # required G_j . d: step kappa_j / 2
    n_basis = 0
    for i in range(n_con):
        if n_basis == 3 or not active & (1 << i):
            continue
        ex, ey, et = con[i].gx, con[i].gy, con[i].gtheta
        full = (ex * ex + ey * ey) * inv_m + et * et * inv_i
        p0 = p1 = 0.0
        if n_basis > 0:
            p0 = ((e0x * ex + e0y * ey) * inv_m + e0t * et * inv_i) / n0
            ex, ey, et = ex - p0 * e0x, ey - p0 * e0y, et - p0 * e0t
        if n_basis > 1:
            p1 = ((e1x * ex + e1y * ey) * inv_m + e1t * et * inv_i) / n1
            ex, ey, et = ex - p1 * e1x, ey - p1 * e1y, et - p1 * e1t
        norm = (ex * ex + ey * ey) * inv_m + et * et * inv_i
        if norm <= 1e-12 * full:
            continue  # dependent on the contacts before it
        if n_basis == 0:
            e0x, e0y, e0t, n0, t0 = ex, ey, et, norm, 0.5 * step * con[i].kappa
        elif n_basis == 1:
            e1x, e1y, e1t, n1, t1, m10 = ex, ey, et, norm, 0.5 * step * con[i].kappa, p0
        else:
            e2x, e2y, e2t, n2, t2, m20, m21 = ex, ey, et, norm, 0.5 * step * con[i].kappa, p0, p1
        n_basis += 1
    # d = sum_j c_j M^-1 e_j with G_j . d = t_j; dv_f = dv minus its projection on the
    # e_j; lag = dv_f / 2 - d = dv / 2 - sum_j (<e_j, dv>/(2 n_j) + c_j) M^-1 e_j
    c0 = t0 / n0
    c1 = (t1 - m10 * c0 * n0) / n1
    c2 = (t2 - m20 * c0 * n0 - m21 * c1 * n1) / n2
    w0 = w1 = w2 = 0.0
    if n_basis > 0:
        w0 = 0.5 * (e0x * dvx + e0y * dvy + e0t * dom) / n0 + c0
    if n_basis > 1:
        w1 = 0.5 * (e1x * dvx + e1y * dvy + e1t * dom) / n1 + c1
    if n_basis > 2:
        w2 = 0.5 * (e2x * dvx + e2y * dvy + e2t * dom) / n2 + c2
    lag_x = 0.5 * dvx - (w0 * e0x + w1 * e1x + w2 * e2x) * inv_m
    lag_y = 0.5 * dvy - (w0 * e0y + w1 * e1y + w2 * e2y) * inv_m
    lag_t = 0.5 * dom - (w0 * e0t + w1 * e1t + w2 * e2t) * inv_i
    return lag_x, lag_y, lag_t
