"""Step lengths of the fast method's sustained contacts (:mod:`rodfall._kernels.sustained`)."""

import math

import numpy as np
import pytest

from rodfall._kernels.records import CONTACT
from rodfall._kernels.sustained import (
    FAST_MAX_STEPS,
    FAST_MOVE,
    IMPLICIT_MAX_STEPS,
    MAX_CONTACTS,
    OVERLAP_TOL,
    geometric_step_time,
    sustained_step_length,
)

DT, R, HALF = 1e-6, 0.7, 70.0  # a rod of l/d = 100, d = 1.4 (d enters the bounds)
LONGEST = IMPLICIT_MAX_STEPS * DT


def _contact(s, q, nx, ny, stale=(0.0, 0.0)):
    """One row as the contact sum leaves it: ``s, q, nx, ny`` measured; ``gx, gy`` still
    those of whatever row was there before (``stale``)."""
    con = np.zeros(MAX_CONTACTS, dtype=CONTACT)
    con[0]["s"], con[0]["q"], con[0]["nx"], con[0]["ny"] = s, q, nx, ny
    con[0]["gx"], con[0]["gy"] = stale
    return con


@pytest.mark.parametrize("stale", [(0.0, 0.0), (0.0, 1.0), (0.6, -0.8)])
def test_an_end_cap_contact_is_crossed_by_at_most_fast_move_whatever_the_row_held(stale):
    """A horizontal rod whose end cap touches an obstacle straight ahead (normal +x) while
    the rod moves at 5 along -y (across the cap): the end point may cross FAST_MOVE d."""
    con = _contact(HALF, R - 1e-9, 1.0, 0.0, stale)
    vx, vy, om = 0.0, -5.0, 0.0
    span = geometric_step_time(con, 1, vx, vy, om, 1.0, 0.0, HALF, R, LONGEST)
    assert span * 5.0 == pytest.approx(FAST_MOVE * 2 * R, rel=1e-12)
    # moving along the normal (into the obstacle) does not cross the cap
    assert geometric_step_time(con, 1, -5.0, 0.0, 0.0, 1.0, 0.0, HALF, R, LONGEST) == LONGEST


def test_a_side_contact_slides_to_the_end_of_the_side_and_barely_onto_the_cap():
    """Sliding along the axis at 10 with the contact 0.005 d from the rod's end: the step
    ends where the cap's curvature (not in the step) would cost OVERLAP_TOL of overlap."""
    q = R - 1e-9
    con = _contact(HALF - 0.005 * 2 * R, q, 0.0, -1.0)
    span = geometric_step_time(con, 1, -10.0, 0.0, 0.0, 1.0, 0.0, HALF, R, LONGEST)
    past_end = 10.0 * span - 0.005 * 2 * R
    assert past_end > 0.0
    assert past_end**2 / (2 * q) == pytest.approx(OVERLAP_TOL * 2 * R)


def test_touching_without_pushing_keeps_implicit_steps_short():
    """An obstacle that touches but does not push has no row: the step may not run
    thousands of dt towards it (nor move farther than FAST_MOVE d)."""
    con = _contact(0.0, R - 1e-9, 0.0, -1.0)
    # motion (vx, vy, om, ux, uy), body (half_length, g, r), room (min_q2, near_left)
    args = (con, 1, 2, 0.0, DT, 10**6, (0.0, 0.0, 0.0, 1.0, 0.0), (HALF, 1.0, R),
            (math.inf, math.inf))
    assert sustained_step_length(True, *args) == FAST_MAX_STEPS
    moving = (*args[:6], (300.0, *args[6][1:]), *args[7:])  # vx = 300: the move cap binds
    n = sustained_step_length(True, *moving)
    assert n < FAST_MAX_STEPS
    assert n * DT * 300.0 <= FAST_MOVE * 2 * R
    pushing = (con, 1, 1, *args[3:])  # every touching obstacle pushes: the geometry rules
    assert sustained_step_length(True, *pushing) == IMPLICIT_MAX_STEPS


def test_pushing_rows_keep_their_bounds_while_another_obstacle_touches_without_pushing():
    """A side contact 1e-5 d from the end sliding at 10, beside an obstacle that touches
    without pushing: the step still stops where the side ends (not 64 dt later, 6e-4 d
    onto the cap)."""
    q = R - 1e-9
    con = _contact(HALF - 1e-5 * 2 * R, q, 0.0, -1.0)
    args = (con, 1, 2, 0.0, DT, 10**6, (-10.0, 0.0, 0.0, 1.0, 0.0), (HALF, 1.0, R),
            (math.inf, math.inf))
    n = sustained_step_length(True, *args)
    span = geometric_step_time(con, 1, -10.0, 0.0, 0.0, 1.0, 0.0, HALF, R, LONGEST)
    assert n == max(int(span / DT), 1)
    assert n < 5
