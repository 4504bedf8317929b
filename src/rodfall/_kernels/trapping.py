"""The paper's trapping rule, counted in time (a step of ``n_sub`` dt adds ``n_sub``)."""

from . import jit


@jit(inline="always")
def trap_count_after(trap_count, n_sub, vx, vy, om, arm2, trap_speed2):
    """Steps the rule has held after a step in contact: ``sqrt(|v|^2 + (arm omega)^2)``
    below the threshold (``arm = (l + d)/2``) adds ``n_sub``, anything else resets it."""
    if vx * vx + vy * vy + arm2 * om * om < trap_speed2:
        return trap_count + n_sub
    return 0
