"""Samples of the trajectory at ``t = i * sample_dt``: rows ``(x, y, theta, vx, vy, omega)``
in unwrapped coordinates, and the number of overlapping obstacles."""

import math

from . import jit


@jit
def record_sample(out, out_nc, i, rod):
    """Write the state record ``rod`` as sample ``i`` (unwrapped: local frame + shift)."""
    out[i, 0] = rod.x + rod.shift_x
    out[i, 1] = rod.y + rod.shift_y
    out[i, 2] = rod.theta
    out[i, 3] = rod.vx
    out[i, 4] = rod.vy
    out[i, 5] = rod.omega
    out_nc[i] = rod.n_overlap


@jit
def record_flight_samples(out, out_nc, i_sample, n, n_jump, sample_every, rod, g, dt):
    """Fill the samples that fall inside a free-flight jump of ``n_jump`` steps from step
    ``n`` analytically; returns the index of the next sample."""
    n_samples = out.shape[0]
    next_sample = i_sample * sample_every if i_sample < n_samples else -1
    while next_sample >= 0 and next_sample <= n + n_jump:
        tk = (next_sample - n) * dt
        out[i_sample, 0] = rod.x + rod.vx * tk + rod.shift_x
        out[i_sample, 1] = rod.y + rod.vy * tk - 0.5 * g * tk * tk + rod.shift_y
        out[i_sample, 2] = rod.theta + rod.omega * tk
        out[i_sample, 3] = rod.vx
        out[i_sample, 4] = rod.vy - g * tk
        out[i_sample, 5] = rod.omega
        out_nc[i_sample] = 0
        i_sample += 1
        next_sample = i_sample * sample_every if i_sample < n_samples else -1
    return i_sample


@jit
def is_finite(rod):
    """Whether the rod's position and velocity are all finite."""
    return (math.isfinite(rod.x) and math.isfinite(rod.y) and math.isfinite(rod.theta)
            and math.isfinite(rod.vx) and math.isfinite(rod.vy) and math.isfinite(rod.omega))
