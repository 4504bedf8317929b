"""How many steps of free flight provably stay clear of every candidate obstacle."""

import math

from . import jit
from .geometry import safe_free_steps


@jit
def free_flight_steps(x, y, ux, uy, vx, vy, om, cand_x, cand_y, n_cand, half_length,
                      radius, g, dt, margin_left):
    """Steps ``K`` of free flight (gravity only) during which no candidate touches the rod.

    Two lower bounds on each obstacle's distance are combined, and the larger wins:

    - any center-line point moves at most ``D(t) = (|v| + (l/2)|omega|) t + g t^2/2``,
      so the distance ``q`` to the segment shrinks at most that much;
    - the signed distance ``w`` to the rod's *line* (``|w|`` never exceeds ``q``)
      changes at the rate ``dw/dt = v_perp - omega s`` (``s``: the obstacle's axial
      coordinate), which itself drifts by at most ``B = g + 2|omega| V + omega^2 W`` per
      unit time (``V``, ``W``: bounds on ``|v|`` and the obstacle's distance from the
      center over the jump), so ``|w(t)| >= |w| - a t - B t^2/2`` with ``a`` the rate
      at which ``|w|`` shrinks now (zero when it grows). A rod sliding along its axis
      between obstacles (the tube regime), or leaving one, keeps or increases ``|w|``,
      so this bound allows jumps far longer than ``D`` does.

    Obstacles not in the list are at least ``margin_left`` away. Returns 0 when even
    one step is not provably safe.
    """
    speed = math.sqrt(vx * vx + vy * vy)
    om_abs = abs(om)
    n_cap = safe_free_steps(margin_left * (1.0 - 1e-9), speed, om_abs, half_length, g, dt)
    if n_cap == 0:
        return 0
    t_cap = n_cap * dt
    v_max = speed + g * t_cap
    reach = speed * t_cap + 0.5 * g * t_cap * t_cap
    v_perp = vx * uy - vy * ux
    best = n_cap
    for j in range(n_cand):
        dx = cand_x[j] - x
        dy = cand_y[j] - y
        s_line = dx * ux + dy * uy
        s = min(max(s_line, -half_length), half_length)
        q = math.sqrt((dx - s * ux) ** 2 + (dy - s * uy) ** 2)
        k = safe_free_steps((q - radius) * (1.0 - 1e-9), speed, om_abs, half_length, g, dt)
        if k >= best:
            continue
        w = dy * ux - dx * uy
        gap_line = abs(w) - radius
        if gap_line > 0.0:
            # |w| shrinks at the rate -sign(w) dw/dt (negative when the line recedes)
            dw = v_perp - om * s_line
            a = max(0.0, -dw if w > 0.0 else dw)
            w_max = math.sqrt(dx * dx + dy * dy) + reach
            b = g + 2.0 * om_abs * v_max + om_abs * om_abs * w_max
            gap_line *= 1.0 - 1e-9
            t = 2.0 * gap_line / (a + math.sqrt(a * a + 2.0 * b * gap_line))
            if t >= t_cap:
                k = best
            else:
                k = max(k, math.floor(t / dt))
        best = min(best, k)
    return best
