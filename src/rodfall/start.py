"""The start of a run: its seeds, obstacle field and initial state.

``SeedSequence(seed).spawn(2)`` gives the obstacle field and the initial state of run
``seed``. The paper's start puts the rod at the box center with ``theta ~ U[0, pi)``
redrawn until it overlaps no obstacle; a field that leaves no free orientation is
redrawn from the next child seed (:func:`draw_start`). The field is of the kind
``params.field`` (:func:`rodfall.obstacles.field_obstacles`): a lattice is drawn with a
random offset (and its points' displacements), Poisson points as they always were.
"""

from __future__ import annotations

import math

import numpy as np

from .obstacles import ObstacleField, field_obstacles
from .params import Params, State

__all__ = ["SimulationError", "draw_start", "initial_state", "overlapping", "run_obstacles",
           "seed_sequences"]

#: Redraws of theta, then of the whole field, allowed before giving up on a free start.
MAX_THETA_REDRAWS = 10_000
MAX_FIELD_REDRAWS = 100


class SimulationError(RuntimeError):
    """The integration broke down (non-finite state, an obstacle through the axis...)."""


def seed_sequences(seed: int) -> tuple[np.random.SeedSequence, np.random.SeedSequence]:
    """Independent seed sequences for the obstacle field and the initial state."""
    obstacles_seq, state_seq = np.random.SeedSequence(seed).spawn(2)
    return obstacles_seq, state_seq


def _field_seed(obstacle_seq: np.random.SeedSequence, attempt: int) -> np.random.SeedSequence:
    if attempt == 0:
        return obstacle_seq
    return np.random.SeedSequence(obstacle_seq.entropy,
                                  spawn_key=(*obstacle_seq.spawn_key, attempt))


def overlapping(field: ObstacleField, params: Params, x: float, y: float, theta: float) -> int:
    """Number of obstacles overlapping a rod at ``(x, y, theta)`` (centers closer than
    the contact distance ``d/2 + a`` to its center line)."""
    pos, _ = field.near_segment(x, y, theta, 0.5 * params.l, params.contact_radius)
    return int(pos.shape[0])


def initial_state(params: Params, field: ObstacleField, rng: np.random.Generator,
                  vx_std: float = 1.0, omega_std: float | None = None) -> tuple[State, int]:
    """The paper's start: box center, ``theta ~ U[0, pi)``, ``v_y = 0``, random ``v_x, omega``.

    ``v_x ~ N(0, vx_std^2)`` and ``omega ~ N(0, omega_std^2)`` with ``omega_std = 1/l``
    by default. ``theta`` is redrawn until the rod overlaps no obstacle.

    Returns
    -------
    (state, redraws) : the state and how many times ``theta`` was redrawn.

    Raises
    ------
    SimulationError
        When no orientation is free: an obstacle within ``d/2 + a`` of the center, or
        ``MAX_THETA_REDRAWS`` draws all overlapping.
    """
    if omega_std is None:
        omega_std = 1.0 / params.l
    vx = rng.normal(0.0, vx_std)
    omega = rng.normal(0.0, omega_std)
    center = 0.5 * params.box
    if field.near_segment(center, center, 0.0, 0.0, params.contact_radius)[0].shape[0]:
        raise SimulationError("an obstacle lies within d/2 + a of the box center: "
                              "every orientation overlaps it")
    for redraws in range(MAX_THETA_REDRAWS):
        theta = rng.uniform(0.0, math.pi)
        if overlapping(field, params, center, center, theta) == 0:
            return State(center, center, theta, vx, 0.0, omega), redraws
    raise SimulationError(
        f"no overlap-free orientation at the box center after {MAX_THETA_REDRAWS} draws")


def draw_start(params: Params, seed: int, vx_std: float = 1.0, omega_std: float | None = None,
               ) -> tuple[ObstacleField, State, dict[str, int]]:
    """Obstacle field and initial state of run ``seed``, as :func:`simulate` draws them.

    When the field leaves no free orientation at the box center (an obstacle within
    ``d/2 + a`` of it: a chance of about ``pi rho (d/2 + a)^2``, 2.6% at ``rho d l = 1`` for
    ``l = 30``), the field is redrawn from the next child seed: runs are conditioned
    on a free start, as the paper's "no rod-obstacle overlap" requires.

    Returns ``(field, state, counts)``: the :class:`~rodfall.ObstacleField` (its cell grid
    built once, for the run too), the state, and ``counts = {"field_redraws": ...,
    "theta_redraws": ...}``.
    """
    obstacle_seq, state_seq = seed_sequences(seed)
    rng = np.random.default_rng(state_seq)
    for attempt in range(MAX_FIELD_REDRAWS):
        xy = field_obstacles(params, np.random.default_rng(_field_seed(obstacle_seq, attempt)))
        field = ObstacleField(xy, params.box)
        try:
            state, redraws = initial_state(params, field, rng, vx_std, omega_std)
        except SimulationError:
            continue
        return field, state, {"field_redraws": attempt, "theta_redraws": redraws}
    raise SimulationError(f"no field with a free start in {MAX_FIELD_REDRAWS} draws")


def run_obstacles(params: Params, seed: int) -> np.ndarray:
    """The obstacle positions (N, 2) that run ``seed`` of ``params`` used (any
    ``params.field``: Poisson points or a lattice)."""
    return draw_start(params, seed)[0].xy
