"""Free flight: the exact jump under gravity and the bounds that prove it collision-free.

Between contacts the only force is gravity, and velocity Verlet is exact for a constant
force, so ``K`` free steps are one analytic jump (:func:`jump`). A jump is taken only
when a lower bound on every candidate obstacle's distance proves that none comes
within ``d/2`` of the center line at any of those steps (:func:`free_flight_steps`).
The same bound makes force-free steps near obstacles exact multi-dt steps, and
:func:`flight_is_safe` decides when stepping can hand back to jumping.
"""

import math

from . import jit
from .geometry import closest_point

#: Smallest jump worth planning, and the free-flight margin (in steps) that ends stepping.
K_MIN = 16
K_EXIT = 32


@jit
def safe_free_steps(gap, speed, omega_abs, half_length, g, dt):
    """Largest number of steps ``K`` during which free flight cannot close ``gap``.

    No point of the center line moves farther than
    ``D(t) = (|v| + (l/2)|omega|) t + g t^2 / 2`` in time ``t``, so no contact can
    start while ``D(K dt) < gap`` (conservative advancement).
    """
    if gap <= 0.0:
        return 0
    a = speed + half_length * omega_abs
    denominator = a + math.sqrt(a * a + 2.0 * g * gap)
    if denominator * 4e18 * dt <= 2.0 * gap:
        return 4_000_000_000_000_000_000
    return math.floor(2.0 * gap / denominator / dt)


@jit
def free_flight_steps(motion, cand_x, cand_y, n_cand, half_length, radius, g, dt,
                      margin_left, skip_touching=False):
    """Steps ``K`` of free flight (gravity only) during which no candidate touches the rod
    (with ``skip_touching``: no candidate not touching it now; the fast method's bound on
    a sustained step's straight path, ``g = 0``), the rod's ``motion = (x, y, ux, uy, vx,
    vy, omega)``.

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
    x, y, ux, uy, vx, vy, om = motion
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
        q = math.sqrt(closest_point(dx, dy, ux, uy, half_length)[3])
        if skip_touching and q < radius:
            continue
        n_steps = safe_free_steps((q - radius) * (1.0 - 1e-9), speed, om_abs, half_length,
                                  g, dt)
        if n_steps >= best:
            continue
        w = dy * ux - dx * uy
        gap_line = abs(w) - radius
        if gap_line > 0.0:
            # |w| shrinks at the rate -sign(w) dw/dt (negative when the line recedes)
            dw = v_perp - om * (dx * ux + dy * uy)
            a = max(0.0, -dw if w > 0.0 else dw)
            w_max = math.sqrt(dx * dx + dy * dy) + reach
            b = g + 2.0 * om_abs * v_max + om_abs * om_abs * w_max
            gap_line *= 1.0 - 1e-9
            t = 2.0 * gap_line / (a + math.sqrt(a * a + 2.0 * b * gap_line))
            n_steps = best if t >= t_cap else max(n_steps, math.floor(t / dt))
        best = min(best, n_steps)
    return best


@jit(inline="always")
def flight_is_safe(vx, vy, om, half_length, radius, g, dt, margin_left, min_q2):
    """Whether free flight is safe for ``K_EXIT`` steps: the nearest candidate (at
    ``sqrt(min_q2)``) and the list margin are both farther than the L1-bounded reach."""
    t_exit = K_EXIT * dt
    reach = (abs(vx) + abs(vy) + half_length * abs(om)) * t_exit + 0.5 * g * t_exit * t_exit
    return reach < margin_left and min_q2 > (radius + reach) ** 2


@jit
def jump(rod, n_jump, g, dt, half_length):
    """Jump ``n_jump`` collision-free steps at once: velocity Verlet is exact under gravity.

    ``r += v K dt - (g/2)(K dt)^2 e_y``, ``v -= g K dt e_y``, ``theta += omega K dt``
    on the state record ``rod``. Returns the bound on the center-line displacement used
    by the neighbour lists.
    """
    tk = n_jump * dt
    dx = rod.vx * tk
    dy = rod.vy * tk - 0.5 * g * tk * tk
    dth = rod.omega * tk
    rod.x += dx
    rod.y += dy
    rod.theta += dth
    rod.comp_x = rod.comp_y = rod.comp_theta = 0.0
    rod.vy -= g * tk
    rod.comp_vy = 0.0
    rod.ux = rod.ux_ref = math.cos(rod.theta)
    rod.uy = rod.uy_ref = math.sin(rod.theta)
    rod.axis_turned = 0.0
    return abs(dx) + abs(dy) + half_length * abs(dth)
