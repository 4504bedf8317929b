"""Many runs stepped at once: the lanes' contact step against the engine's, step for step.

``contact_step_floor.py`` shows that one rod's velocity-Verlet step in contact is the
latency of a serial chain, ~45 ns here, 2-3x above the ~15-22 ns a step that issue 13's
2.5 h target needs. Independent runs have independent chains: the lanes
(:mod:`rodfall._kernels.lanes`) step up to ``LANES`` runs together, their state in rows
of ``LANES`` numbers, each operation a loop over the lanes that the compiler turns into
SIMD instructions, with the engine's arithmetic.

Check: every lane ends where :func:`rodfall._kernels.stepping.integrate_steps` (the
engine's stepping loop, velocity-Verlet mode) takes the same run, equal to the last
bit in every state quantity: rods of l/d = 100 dropped on two to four supports at
different heights (impacts, rebounds) or set down on them (resting contact), so that
each lane has its own contacts.

Timing: ns per run and step with 1-16 of the lanes in use (the others free), against
the engine on the same runs, best of ``--repeats``; the lanes only, not the driver
around them (``compare_lanes.py`` times whole campaigns). Run on an idle machine:
``.venv/bin/python benchmarks/lane_steps.py``.
"""

from __future__ import annotations

import argparse
import math
import time

import numba
import numpy as np

import rodfall
from rodfall._kernels import lanes
from rodfall._kernels.lanes import lanes_step
from rodfall._kernels.records import MODE_VERLET, R_LIMIT, ROD_STATE, NeighbourLists
from rodfall._kernels.stepping import integrate_steps
from rodfall._kernels.workspace import Workspace, kernel_params

#: The state quantities compared with the engine's (everything a run carries to its next
#: step).
COMPARED = ("x", "comp_x", "y", "comp_y", "theta", "comp_theta", "vx", "vy", "comp_vy",
            "omega", "ux", "uy", "ux_ref", "uy_ref", "axis_turned", "fx", "fy", "torque",
            "disp_near", "disp_far", "trap_count", "min_contact_q2", "max_vn")


@numba.njit(cache=False, error_model="numpy")
def _steps(n_steps, S, C, W, step, n_limit, n_near, n_slots, NX, NY, NT):
    """``n_steps`` steps of the lanes (no lane leaves: the step limit is beyond)."""
    for _ in range(n_steps):
        lanes_step(S, C, W, step, n_limit, n_near, n_slots, NX, NY, NT)


def drops(n_runs: int, rng: np.random.Generator) -> list[tuple[np.ndarray, np.ndarray]]:
    """``n_runs`` rods (l/d = 100, at the origin) on two or three supports: every other one
    dropped from up to 2e-3 d (impacts and rebounds), the others set down on them (a
    resting contact, perturbed). ``(start [x, y, theta, vx, vy, omega], obstacles (n, 2))``
    in the rod's local frame."""
    r = 0.5
    runs = []
    for i in range(n_runs):
        resting = i % 2 == 0
        gap = (lambda: 1e-9) if resting else (lambda: rng.uniform(1e-4, 2e-3))
        supports = [[-30.0 + rng.uniform(-5, 5), -r - gap()],
                    [30.0 + rng.uniform(-5, 5), -r - gap()]]
        if i % 3:
            supports.append([rng.uniform(-45, 45), -r - rng.uniform(2e-6, 5e-3)])
        if i % 4 < 2:
            supports.append([rng.uniform(-45, 45), r + 0.05])  # above: in the list, untouched
        speed = 1e-4 if resting else 0.1
        start = np.array([0.0, 0.0, 0.0, speed * rng.uniform(-0.2, 0.2),
                          -speed * rng.uniform(0.2, 1.0), speed * rng.uniform(-1e-3, 1e-3)])
        runs.append((start, np.array(supports)))
    return runs


class _Field:
    """No cell grid: the runs are stepped with their near list given."""

    sorted_xy = np.zeros((1, 2))
    sorted_ids = cell_start = np.zeros(1, np.int64)
    n_cells = 1


def _near_list(obstacles: np.ndarray) -> NeighbourLists:
    """A near list of ``obstacles`` (n, 2), none touching yet (the far list empty)."""
    n = len(obstacles)
    empty = np.zeros(0)
    return NeighbourLists(empty, empty, np.zeros(0, np.int64), obstacles[:, 0].copy(),
                          obstacles[:, 1].copy(), np.arange(n, dtype=np.int64),
                          np.zeros(n, np.bool_))


def _params() -> rodfall.Params:
    return rodfall.Params(l=100.0, rho_l2=1e-4)


def engine_run(start: np.ndarray, obstacles: np.ndarray,
               n_steps: int) -> tuple[dict, float, int]:
    """The engine's stepping loop (velocity Verlet) on one run: ``(final state, seconds,
    steps in contact)``."""
    p = _params()
    kp = kernel_params(p, 1, "verlet", n_steps + 1)._replace(margin_near=math.inf)
    assert kp.mode == MODE_VERLET
    ws = Workspace(rodfall.State(*start), n_samples=1)
    rod = ws.state[0]
    rod["disp_near"] = rod["disp_far"] = 0.0
    rod["n_near"] = len(obstacles)
    arrays = ws.arrays(_Field())
    lists = _near_list(obstacles)
    t0 = time.perf_counter()
    reason = integrate_steps(ws.state, ws.counters, kp, n_steps, lists, arrays.friction,
                             arrays.contacts)
    seconds = time.perf_counter() - t0
    if reason != R_LIMIT:
        raise RuntimeError(f"the engine stopped early (reason {reason}, status {rod['status']})")
    return ({name: rod[name] for name in COMPARED}, seconds,
            int(ws.counters[0]["contact_steps"]))


def lane_run(runs: list[tuple[np.ndarray, np.ndarray]], n_steps: int) -> tuple[np.ndarray, float]:
    """The ``runs`` (at most ``LANES``) stepped together in lanes: ``(their ROD_STATE
    records after, seconds)``. Unused lanes stay free."""
    K = lanes.LANES
    kp = kernel_params(_params(), 1, "verlet", n_steps + 1)._replace(margin_near=math.inf)
    S, C = np.zeros(lanes.N_ROWS * K), np.zeros(lanes.N_CONST * K)
    W = np.zeros(lanes.N_SCRATCH * K)
    slots = max(len(o) for _, o in runs)
    NX, NY, NT = np.zeros(slots * K), np.zeros(slots * K), np.zeros(slots * K)
    step, n_near = np.zeros(K, np.int64), np.zeros(K, np.int64)
    n_limit = np.full(K, n_steps + 1, np.int64)
    rods = np.zeros(len(runs), dtype=ROD_STATE)
    for i, (start, obstacles) in enumerate(runs):
        rods[i] = Workspace(rodfall.State(*start), n_samples=1).state[0]
        rods[i]["n_near"] = n_near[i] = len(obstacles)
        rods[i]["disp_near"] = rods[i]["disp_far"] = 0.0
        lanes.load_lane(S, C, i, rods[i], kp, _near_list(obstacles), NX, NY, NT)
    t0 = time.perf_counter()
    _steps(n_steps, S, C, W, step, n_limit, n_near, slots, NX, NY, NT)
    seconds = time.perf_counter() - t0
    for i in range(len(runs)):
        lanes.store_lane(S, NT, i, rods[i], _near_list(runs[i][1]))
    return rods, seconds


def check(n_runs: int, n_steps: int, seed: int = 0) -> int:
    """Steps ``n_runs`` (<= LANES) drops in lanes and through the engine; raises unless
    every lane equals its engine run in every compared quantity. Returns the steps in
    contact (all engine runs), so a caller can tell the check exercised contacts."""
    runs = drops(n_runs, np.random.default_rng(seed))
    rods, _ = lane_run(runs, n_steps)
    touching = 0
    for i, (start, obstacles) in enumerate(runs):
        ref, _, contact_steps = engine_run(start, obstacles, n_steps)
        touching += contact_steps
        for name in COMPARED:
            if rods[i][name] != ref[name]:
                raise SystemExit(f"lane {i}: {name} = {rods[i][name]!r}, engine {ref[name]!r}")
    return touching


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=200_000)
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    lane_run(drops(1, np.random.default_rng(0)), 2)  # compile
    touching = check(lanes.LANES, args.steps)
    print(f"lanes equal the engine's stepping loop in all {len(COMPARED)} state quantities "
          f"after {args.steps} steps ({lanes.LANES} drops on 2-4 supports, "
          f"{touching} steps in contact)")
    runs = drops(lanes.LANES, np.random.default_rng(1))
    engine = min(sum(engine_run(s, o, args.steps)[1] for s, o in runs)
                 for _ in range(args.repeats)) / (len(runs) * args.steps)
    print(f"{'runs in lanes':>13} {'ns per run-step':>16} {'vs engine':>10}")
    print(f"{'engine':>13} {1e9 * engine:16.1f} {1.0:10.2f}")
    for k in (1, 4, 8, 12, 16):
        best = min(lane_run(runs[:k], args.steps)[1] for _ in range(args.repeats))
        ns = 1e9 * best / (k * args.steps)
        print(f"{k:13d} {ns:16.1f} {ns / (1e9 * engine):10.2f}")


if __name__ == "__main__":
    main()
