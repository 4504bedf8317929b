"""The pieces of a velocity-Verlet step (LAMMPS order: half kick, drift, forces, half kick).

Positions, ``theta`` and ``v_y`` (which gravity changes every step) are summed with Kahan
compensation: the increments per step are ~1e-6 of the values, and plain summation
would drift from the exact free-flight solution by ~1e-10 per time unit, which contacts
amplify. The axis ``u`` is a reference axis rotated by the angle turned since it was set
(the sum of the steps' ``omega dt``, a small number that keeps their low-order bits); the
reference is set from ``theta`` after every multi-dt step, every ``AXIS_RESYNC`` steps and
every ``AXIS_TURN`` rad, so the exact and step-every-dt methods resynchronise at the same
steps. Rotating ``u`` itself by each step's ``omega dt`` (exact 1) loses increments below
its rounding (``omega`` under ~1e-10 at dt = 1e-6): the axis of a rod at rest lagged
``theta`` and snapped to it at each resync, which at ``l/d = 10000`` moved the contact
points by a tenth of their ~1e-9 d overlap and kicked resting rods above the trapping
speed.
"""

import math

from . import jit

#: A power of two, so ``n & (AXIS_RESYNC - 1)`` tests it.
AXIS_RESYNC = 4096
#: Largest angle (rad) the reference axis is rotated by (the Taylor rotation's range).
AXIS_TURN = 1e-3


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
def advance_axis(ux_ref, uy_ref, turned, d_theta, theta, n, n_sub):
    """The axis after a step of ``n_sub`` dt (turning it by ``d_theta``) that ended at step
    ``n``, the reference it was rotated from and the angle since: ``(ux, uy, ux_ref,
    uy_ref, turned)``."""
    turned += d_theta
    if n_sub > 1 or n & (AXIS_RESYNC - 1) == 0 or abs(turned) > AXIS_TURN:
        ux, uy = math.cos(theta), math.sin(theta)
        return ux, uy, ux, uy, 0.0
    ux, uy = rotate_axis(ux_ref, uy_ref, turned)
    return ux, uy, ux_ref, uy_ref, turned
