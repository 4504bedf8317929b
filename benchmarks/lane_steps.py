"""Many runs stepped at once: the throughput a batched exact engine could reach.

``contact_step_floor.py`` shows that one rod's velocity-Verlet step in contact is the
latency of a serial chain, ~45 ns here, 2-3x above the ~15-22 ns a step that issue 13's
2.5 h target needs. Independent runs have independent chains. This script steps ``K``
runs together, their state in arrays of length ``K`` (one *lane* per run), every
operation a loop over the lanes that the compiler turns into SIMD instructions, with
the engine's arithmetic: the Kahan-summed kicks and drift, the reference-axis rotation
with its resynchronisation (:mod:`rodfall._kernels.verlet`), the closest point and
contact law (:mod:`~rodfall._kernels.geometry`, :mod:`~rodfall._kernels.contact`), the
penetration check, the distance to the nearest untouched obstacle, the displacement
bound and the trapping count. Each lane has its own near list (up to ``J`` obstacles,
padded); a lane's forces from obstacles it does not touch are selected away, not
branched around.

Check: every lane ends where :func:`rodfall._kernels.stepping.integrate_steps` (the
engine's stepping loop, velocity-Verlet mode) takes the same run, equal to the last
bit: rods of l/d = 100 dropped on two or three supports at different heights, so
that each lane has its own impacts, rebounds and rest. The lanes are the engine's step,
not an approximation of it.

Timing: ns per run and step for ``K`` = 1-32 lanes, against the engine on the same
runs (best of ``--repeats``). Run on an idle machine:
``.venv/bin/python benchmarks/lane_steps.py``.
"""

from __future__ import annotations

import argparse
import math
import time

import numba
import numpy as np

import rodfall
from rodfall._kernels.contact import PENETRATION_Q2
from rodfall._kernels.records import MODE_VERLET, R_LIMIT
from rodfall._kernels.stepping import integrate_steps
from rodfall._kernels.verlet import AXIS_RESYNC, AXIS_TURN
from rodfall._kernels.workspace import Workspace, kernel_params

#: Rows of the lane state ``S[row, lane]``.
(X, CX, Y, CY, TH, CTH, VX, VY, CVY, OM, UX, UY, UXR, UYR, TURNED, FX, FY, TAU, DISP,
 MIN_Q2, N_OVERLAP, TRAP, PENETRATED, CONTACT_STEPS, N_ROWS) = range(25)
#: The rows compared with the engine's state (everything a run carries to its next step).
COMPARED = {"x": X, "comp_x": CX, "y": Y, "comp_y": CY, "theta": TH, "comp_theta": CTH,
            "vx": VX, "vy": VY, "comp_vy": CVY, "omega": OM, "ux": UX, "uy": UY,
            "ux_ref": UXR, "uy_ref": UYR, "axis_turned": TURNED, "fx": FX, "fy": FY,
            "torque": TAU, "disp_near": DISP, "trap_count": TRAP}


LANES = 16  # rebound per compilation by lane_steps()


def _lane_steps(n_steps, step0, S, near_x, near_y, n_near, h, r, k, eta, inv_m, inv_i, g,
                dt, arm2, trap_speed2):
    """``n_steps`` velocity-Verlet steps at ``dt`` of ``K`` runs at once.

    ``S`` (N_ROWS * K,): the runs' state, row-major (row ``R`` of lane ``i`` at
    ``R * K + i``), updated in place; every run is at step ``step0``. ``near_x, near_y``
    (J * K,): each run's near obstacles in its local frame, slot ``j`` of lane ``i`` at
    ``j * K + i``; ``n_near`` (K,) how many of the ``J`` slots each lane uses. ``K`` is
    the compile-time constant ``LANES``: with constant offsets the compiler proves the
    rows apart and vectorises the lane loops (with runtime strides it does not).
    """
    K = LANES
    J = near_x.shape[0] // K
    W = np.empty(5 * K)  # one slot's closest points over the lanes
    hdt = 0.5 * dt
    r2 = r * r
    pen2 = PENETRATION_Q2 * r2
    for n in range(step0 + 1, step0 + n_steps + 1):
        resync_all = n & (AXIS_RESYNC - 1) == 0
        # -- half kick, drift, axis (the lanes in lockstep: SIMD) --------------------------
        for i in range(K):
            vx = S[VX * K + i] + hdt * S[FX * K + i] * inv_m
            inc = hdt * (S[FY * K + i] * inv_m - g) - S[CVY * K + i]
            t = S[VY * K + i] + inc
            S[CVY * K + i] = (t - S[VY * K + i]) - inc
            vy = t
            om = S[OM * K + i] + hdt * S[TAU * K + i] * inv_i
            inc = dt * vx - S[CX * K + i]
            t = S[X * K + i] + inc
            S[CX * K + i] = (t - S[X * K + i]) - inc
            S[X * K + i] = t
            inc = dt * vy - S[CY * K + i]
            t = S[Y * K + i] + inc
            S[CY * K + i] = (t - S[Y * K + i]) - inc
            S[Y * K + i] = t
            dth = dt * om
            inc = dth - S[CTH * K + i]
            t = S[TH * K + i] + inc
            S[CTH * K + i] = (t - S[TH * K + i]) - inc
            S[TH * K + i] = t
            turned = S[TURNED * K + i] + dth
            a2 = turned * turned
            c = 1.0 - a2 * (0.5 - a2 * (1.0 / 24.0))
            s_ = turned * (1.0 - a2 * (1.0 / 6.0 - a2 * (1.0 / 120.0)))
            S[UX * K + i] = S[UXR * K + i] * c - S[UYR * K + i] * s_
            S[UY * K + i] = S[UXR * K + i] * s_ + S[UYR * K + i] * c
            S[TURNED * K + i] = turned
            S[DISP * K + i] += dt * (abs(vx) + abs(vy) + h * abs(om))
            S[VX * K + i], S[VY * K + i], S[OM * K + i] = vx, vy, om
            S[FX * K + i] = S[FY * K + i] = S[TAU * K + i] = 0.0
            S[MIN_Q2 * K + i] = math.inf
            S[N_OVERLAP * K + i] = 0.0
        # the resynchronised axes: cos/sin, lane by lane (rare: every 4096 steps or 1 mrad)
        for i in range(K):
            if resync_all or abs(S[TURNED * K + i]) > AXIS_TURN:
                S[UX * K + i] = S[UXR * K + i] = math.cos(S[TH * K + i])
                S[UY * K + i] = S[UYR * K + i] = math.sin(S[TH * K + i])
                S[TURNED * K + i] = 0.0
        # -- forces: the near obstacles slot by slot, each slot over the lanes -------------
        for j in range(J):
            # closest points first; the square roots and divisions (the divider's
            # throughput bounds the step) only where some lane touches this slot
            n_touching = 0
            for i in range(K):
                ux, uy = S[UX * K + i], S[UY * K + i]
                dx = near_x[j * K + i] - S[X * K + i]
                dy = near_y[j * K + i] - S[Y * K + i]
                s = min(max(dx * ux + dy * uy, -h), h)
                nx = dx - s * ux
                ny = dy - s * uy
                q2 = nx * nx + ny * ny
                used = j < n_near[i]
                touching = used & (q2 < r2)
                W[0 * K + i], W[1 * K + i], W[2 * K + i], W[3 * K + i] = s, nx, ny, q2
                W[4 * K + i] = 1.0 if touching else 0.0
                n_touching += 1 if touching else 0
                free_q2 = q2 if used & (q2 >= r2) else math.inf
                S[MIN_Q2 * K + i] = min(S[MIN_Q2 * K + i], free_q2)
            if n_touching == 0:
                continue
            for i in range(K):
                s, nx, ny, q2 = W[0 * K + i], W[1 * K + i], W[2 * K + i], W[3 * K + i]
                touching = W[4 * K + i] > 0.0
                pushing = touching & (q2 >= pen2)
                ux, uy = S[UX * K + i], S[UY * K + i]
                q = math.sqrt(q2)
                unx = nx / q
                uny = ny / q
                om = S[OM * K + i]
                v_n = (S[VX * K + i] - om * s * uy) * unx + (S[VY * K + i] + om * s * ux) * uny
                f_n = k * (r - q) + eta * v_n
                f_n = f_n if f_n > 0.0 else 0.0
                S[FX * K + i] += -f_n * unx if pushing else 0.0
                S[FY * K + i] += -f_n * uny if pushing else 0.0
                S[TAU * K + i] += -f_n * s * (ux * uny - uy * unx) if pushing else 0.0
                S[N_OVERLAP * K + i] += 1.0 if touching else 0.0
                S[PENETRATED * K + i] += 1.0 if touching & (q2 < pen2) else 0.0
        # -- second half kick, trapping count (SIMD) ---------------------------------------
        for i in range(K):
            S[VX * K + i] += hdt * S[FX * K + i] * inv_m
            inc = hdt * (S[FY * K + i] * inv_m - g) - S[CVY * K + i]
            t = S[VY * K + i] + inc
            S[CVY * K + i] = (t - S[VY * K + i]) - inc
            S[VY * K + i] = t
            S[OM * K + i] += hdt * S[TAU * K + i] * inv_i
            vx, vy, om = S[VX * K + i], S[VY * K + i], S[OM * K + i]
            slow = vx * vx + vy * vy + arm2 * om * om < trap_speed2
            touching = S[N_OVERLAP * K + i] > 0
            S[TRAP * K + i] = (S[TRAP * K + i] + 1.0 if slow else 0.0) if touching else 0.0
            S[CONTACT_STEPS * K + i] += 1.0 if touching else 0.0


_KERNELS: dict[int, object] = {}


def lane_steps(n_steps, step0, S, *args):
    """:func:`_lane_steps` compiled for ``S.shape[1]`` lanes (a compile-time constant, so
    that the compiler can prove the rows of ``S`` apart and vectorise the lane loops)."""
    K = S.shape[1]
    near_x, near_y, *rest = args
    if K not in _KERNELS:
        glob = dict(globals(), LANES=K)
        fn = type(_lane_steps)(_lane_steps.__code__, glob)
        _KERNELS[K] = numba.njit(cache=False, error_model="numpy")(fn)
    return _KERNELS[K](n_steps, step0, S.reshape(-1), near_x.reshape(-1), near_y.reshape(-1),
                       *rest)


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


def _params() -> rodfall.Params:
    return rodfall.Params(l=100.0, rho_l2=1e-4)


def engine_run(start: np.ndarray, obstacles: np.ndarray, n_steps: int) -> tuple[dict, float]:
    """The engine's stepping loop (velocity Verlet) on one run: ``(final state, seconds)``."""
    p = _params()
    kp = kernel_params(p, 1, "verlet", n_steps + 1)._replace(margin_near=math.inf)
    assert kp.mode == MODE_VERLET
    ws = Workspace(rodfall.State(*start), n_samples=1)
    rod = ws.state[0]
    rod["disp_near"] = rod["disp_far"] = 0.0
    n = len(obstacles)
    near_x, near_y = obstacles[:, 0].copy(), obstacles[:, 1].copy()
    ids = np.arange(n, dtype=np.int64)
    t0 = time.perf_counter()
    reason = integrate_steps(ws.state, ws.counters, kp, n_steps, near_x, near_y, ids, n,
                             ws.hist_id, ws.hist_xi, ws.hist_seen, ws.contacts,
                             ws.contact_ids, ws.previous_ids)
    seconds = time.perf_counter() - t0
    if reason != R_LIMIT:
        raise RuntimeError(f"the engine stopped early (reason {reason}, status {rod['status']})")
    return {name: float(rod[name]) for name in COMPARED}, seconds


def lane_run(runs: list[tuple[np.ndarray, np.ndarray]], n_steps: int,
             slots: int) -> tuple[np.ndarray, float]:
    """All ``runs`` stepped together as lanes: ``(S, seconds)``."""
    p = _params()
    kp = kernel_params(p, 1, "verlet", n_steps + 1)
    K = len(runs)
    S = np.zeros((N_ROWS, K))
    near_x = np.full((slots, K), 1e3)  # unused slots: far away (and masked anyway)
    near_y = np.full((slots, K), 1e3)
    n_near = np.zeros(K, dtype=np.int64)
    for i, (start, obstacles) in enumerate(runs):
        S[[X, Y, TH, VX, VY, OM], i] = start
        S[UX, i] = S[UXR, i] = math.cos(start[2])
        S[UY, i] = S[UYR, i] = math.sin(start[2])
        near_x[:len(obstacles), i] = obstacles[:, 0]
        near_y[:len(obstacles), i] = obstacles[:, 1]
        n_near[i] = len(obstacles)
    args = (near_x, near_y, n_near, kp.half_length, kp.radius, kp.k, kp.eta, 1.0 / kp.m,
            1.0 / kp.inertia, kp.g, kp.dt, kp.speed_arm**2, kp.trap_speed2)
    t0 = time.perf_counter()
    lane_steps(n_steps, 0, S, *args)
    return S, time.perf_counter() - t0


def check(n_runs: int, n_steps: int, seed: int = 0) -> int:
    """Steps ``n_runs`` drops as lanes and through the engine; raises unless every lane
    equals its engine run in every compared quantity. Returns the contacts seen
    (lanes x steps in contact), so a caller can tell the check exercised contacts."""
    runs = drops(n_runs, np.random.default_rng(seed))
    S, _ = lane_run(runs, n_steps, slots=4)
    for i, (start, obstacles) in enumerate(runs):
        ref, _ = engine_run(start, obstacles, n_steps)
        for name, row in COMPARED.items():
            if S[row, i] != ref[name]:
                raise SystemExit(f"lane {i}: {name} = {S[row, i]!r}, engine {ref[name]!r}")
    if S[PENETRATED].any():
        raise SystemExit("a lane penetrated")
    return int(S[CONTACT_STEPS].sum())


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=200_000)
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    lane_steps(2, 0, np.zeros((N_ROWS, 1)), np.zeros((1, 1)), np.zeros((1, 1)),
               np.zeros(1, dtype=np.int64), 1.0, 0.5, 1.0, 1.0, 1.0, 1.0, 1.0, 1e-6, 1.0, 1.0)
    check(16, args.steps)
    print(f"lanes equal the engine's stepping loop in all {len(COMPARED)} state quantities "
          f"after {args.steps} steps (16 drops on 2-4 supports)")
    rng = np.random.default_rng(1)
    runs = drops(64, rng)
    engine = min(sum(engine_run(s, o, args.steps)[1] for s, o in runs[:8])
                 for _ in range(args.repeats)) / (8 * args.steps)
    print(f"{'lanes':>6} {'ns per run-step':>16} {'vs engine':>10}")
    print(f"{'engine':>6} {1e9 * engine:16.1f} {1.0:10.2f}")
    for K in (1, 4, 8, 16, 32, 64):
        best = min(lane_run(runs[:K], args.steps, slots=4)[1] for _ in range(args.repeats))
        ns = 1e9 * best / (K * args.steps)
        print(f"{K:6d} {ns:16.1f} {ns / (1e9 * engine):10.2f}")


if __name__ == "__main__":
    main()
