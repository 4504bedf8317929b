"""Helpers for placing a rod and obstacles by hand."""

import math

import numpy as np

import rodfall


def rod_point(x, y, theta, s, offset):
    """Point at axial coordinate ``s`` and perpendicular offset ``offset`` (left of u)."""
    ux, uy = math.cos(theta), math.sin(theta)
    return (x + s * ux - offset * uy, y + s * uy + offset * ux)


def kinetic_energy(traj, params):
    return 0.5 * params.m * (traj.vx**2 + traj.vy**2) + 0.5 * params.inertia * traj.omega**2


def center(params):
    c = 0.5 * params.box
    return c, c


def obstacles(*points):
    return np.array(points, dtype=float).reshape(-1, 2)


__all__ = ["center", "kinetic_energy", "obstacles", "rod_point", "rodfall"]
