"""The pieces of a velocity-Verlet step (LAMMPS order: half kick, drift, forces, half kick).

Positions, ``theta`` and ``v_y`` (which gravity changes every step) are summed with Kahan
compensation: the increments per step are ~1e-6 of the values, and plain summation
would drift from the exact free-flight solution by ~1e-10 per time unit, which contacts
amplify. The axis ``u`` is rotated incrementally each dt step and recomputed from
``theta`` after every multi-dt step and every ``AXIS_RESYNC`` steps, so the exact and
step-every-dt methods resynchronise at the same steps.
"""

import math

from . import jit

#: A power of two, so ``n & (AXIS_RESYNC - 1)`` tests it.
AXIS_RESYNC = 4096


@jit(inline="always")
def compensated_add(value, compensation, increment):
    """Kahan summation: ``value + increment`` carrying the lost low-order bits."""
    y = increment - compensation
    t = value + y
    return t, (t - value) - y


@jit
def rotate_axis(ux, uy, angle):
    """Rotate the unit vector ``(ux, uy)`` by a small ``angle`` (Taylor to double precision)."""
    if abs(angle) > 1e-3:
        c = math.cos(angle)
        s = math.sin(angle)
    else:
        a2 = angle * angle
        c = 1.0 - a2 * (0.5 - a2 * (1.0 / 24.0))
        s = angle * (1.0 - a2 * (1.0 / 6.0 - a2 * (1.0 / 120.0)))
    return ux * c - uy * s, ux * s + uy * c


@jit(inline="always")
def half_kick(vx, vy, comp_vy, om, fx, fy, torque, half_step, inv_m, inv_i, g):
    """``v += (h/2) (F/m - g e_y)``, ``omega += (h/2) tau / I``."""
    vx += half_step * fx * inv_m
    vy, comp_vy = compensated_add(vy, comp_vy, half_step * (fy * inv_m - g))
    om += half_step * torque * inv_i
    return vx, vy, comp_vy, om


@jit(inline="always")
def drift(x, comp_x, y, comp_y, theta, comp_theta, vx, vy, om, step):
    """Positions and ``theta`` advanced by ``step`` at the half-step velocity."""
    x, comp_x = compensated_add(x, comp_x, step * vx)
    y, comp_y = compensated_add(y, comp_y, step * vy)
    d_theta = step * om
    theta, comp_theta = compensated_add(theta, comp_theta, d_theta)
    return x, comp_x, y, comp_y, theta, comp_theta, d_theta


@jit(inline="always")
def advance_axis(ux, uy, theta, d_theta, n, n_sub):
    """The axis after a step of ``n_sub`` dt that ended at step ``n``."""
    if n_sub > 1 or n & (AXIS_RESYNC - 1) == 0:
        return math.cos(theta), math.sin(theta)
    return rotate_axis(ux, uy, d_theta)
