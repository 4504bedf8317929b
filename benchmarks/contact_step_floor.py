"""The floor of a velocity-Verlet step at dt in contact: how cheap can it be made?

Issue 13 asks for the exact paper grid in 2.5 h wall on 2 cores, which needs about
22 ns per integrated step at the speed of the cost model's data (67 ns a step), 15 ns
at the speed of the day this was measured (2026-12-24: campaign steps averaged 45 ns). A step in
contact is a serial chain: position -> closest point -> ``sqrt`` -> ``1/q`` -> force
-> kick -> velocity -> next position; the next step cannot start before this one
ends, so its latency, not the number of operations, sets the cost.

This script times, on the rod of ``bench_engine.step_costs`` (l/d = 100 resting on
two supports, every step sums two contact forces), stripped kernels that keep the
physics of the step and drop the engine's work around it, one piece at a time:

``bare``
    half kick, plain drift, exact axis ``cos/sin`` replaced by a small-angle rotation,
    two closest points, two spring-dashpot forces, second half kick: the chain alone.
``+kahan``
    compensated sums of ``x, y, theta, v_y`` (as the engine, for exactness to 1e-16).
``+bookkeeping``
    the engine's per-step work besides the forces: displacement bounds, the
    penetration check, the trapping rule, contact counters.
``short chain``
    the bare step rewritten for latency: leapfrog form (one kick per step, its
    constants folded), and ``F_n / q`` from ``1/q^2`` and ``sqrt(q^2)`` computed side by
    side, so no divide waits for the square root. Mathematically the same step; its
    rounding differs, so adopting it would move every trajectory (a version bump).
``4 rods interleaved``
    the bare step of four independent rods advanced together, one step each in turn,
    so the processor can overlap their chains: the throughput a kernel that integrates
    several realizations at once could reach (ns per rod and step).
``engine``
    ``rodfall.simulate(..., method="verlet")`` on the same rod (``step_costs``).

Each kernel checks itself: it must keep the rod on its supports (a rest force
``m g`` to 1e-3). Run: ``.venv/bin/python benchmarks/contact_step_floor.py``.
"""

from __future__ import annotations

import argparse
import math
import time

import numba
import numpy as np
from bench_engine import step_costs

import rodfall


@numba.njit(cache=False, error_model="numpy")
def _step_chain(n_steps, px, py, r, h, k, eta, m, inertia, g, dt, kahan, bookkeeping):
    """``n_steps`` Verlet steps of a rod at the origin on obstacles ``px, py``.

    Returns ``(mean normal force per step, final y, counters)`` so the work cannot be
    optimised away and the caller can check the physics."""
    x = y = th = 0.0
    cx = cy = cth = cvy = 0.0
    vx = vy = om = 0.0
    ux, uy = 1.0, 0.0
    fx = fy = tau = 0.0
    inv_m, inv_i = 1.0 / m, 1.0 / inertia
    hdt = 0.5 * dt
    f_sum = 0.0
    disp = 0.0
    trap = 0
    contact_steps = 0
    penetrated = 0
    for _ in range(n_steps):
        vx += hdt * fx * inv_m
        if kahan:
            inc = hdt * (fy * inv_m - g) - cvy
            t = vy + inc
            cvy = (t - vy) - inc
            vy = t
        else:
            vy += hdt * (fy * inv_m - g)
        om += hdt * tau * inv_i
        dth = dt * om
        if kahan:
            inc = dt * vx - cx
            t = x + inc
            cx = (t - x) - inc
            x = t
            inc = dt * vy - cy
            t = y + inc
            cy = (t - y) - inc
            y = t
            inc = dth - cth
            t = th + inc
            cth = (t - th) - inc
            th = t
        else:
            x += dt * vx
            y += dt * vy
            th += dth
        a2 = dth * dth
        c = 1.0 - 0.5 * a2
        s_ = dth * (1.0 - a2 * (1.0 / 6.0))
        ux, uy = ux * c - uy * s_, ux * s_ + uy * c
        if bookkeeping:
            disp += dt * (abs(vx) + abs(vy) + h * abs(om))
        fx = fy = tau = 0.0
        n_over = 0
        for j in range(px.shape[0]):
            dx = px[j] - x
            dy = py[j] - y
            s = dx * ux + dy * uy
            s = min(max(s, -h), h)
            nx = dx - s * ux
            ny = dy - s * uy
            q2 = nx * nx + ny * ny
            if q2 >= r * r:
                continue
            n_over += 1
            if bookkeeping and q2 < 0.25 * r * r:
                penetrated += 1
                continue
            q = math.sqrt(q2)
            unx = nx / q
            uny = ny / q
            v_n = (vx - om * s * uy) * unx + (vy + om * s * ux) * uny
            f_n = k * (r - q) + eta * v_n
            f_n = f_n if f_n > 0.0 else 0.0
            fx -= f_n * unx
            fy -= f_n * uny
            tau -= f_n * s * (ux * uny - uy * unx)
            f_sum += f_n
        vx += hdt * fx * inv_m
        if kahan:
            inc = hdt * (fy * inv_m - g) - cvy
            t = vy + inc
            cvy = (t - vy) - inc
            vy = t
        else:
            vy += hdt * (fy * inv_m - g)
        om += hdt * tau * inv_i
        if bookkeeping and n_over > 0:
            contact_steps += 1
            if vx * vx + vy * vy + h * h * om * om < 1e-12:
                trap += 1
            else:
                trap = 0
    return f_sum / n_steps, y, contact_steps + trap + penetrated + int(disp > 1e300)


@numba.njit(cache=False, error_model="numpy")
def _short_chain(n_steps, px, py, r, h, k, eta, m, inertia, g, dt):
    """The bare step with a shorter dependency chain (see the module docstring).

    Returns the mean normal force per step."""
    x = y = th = 0.0
    vx = om = 0.0
    vy = -0.5 * g * dt  # leapfrog: velocities live at half steps
    ux, uy = 1.0, 0.0
    a_m, a_i, g_dt, r2 = dt / m, dt / inertia, g * dt, r * r
    f_sum = 0.0
    for _ in range(n_steps):
        x += dt * vx
        y += dt * vy
        dth = dt * om
        th += dth
        a2 = dth * dth
        c = 1.0 - 0.5 * a2
        s_ = dth * (1.0 - a2 * (1.0 / 6.0))
        ux, uy = ux * c - uy * s_, ux * s_ + uy * c
        fx = fy = tau = 0.0
        for j in range(px.shape[0]):
            dx = px[j] - x
            dy = py[j] - y
            s = dx * ux + dy * uy
            s = min(max(s, -h), h)
            nx = dx - s * ux
            ny = dy - s * uy
            q2 = nx * nx + ny * ny
            if q2 >= r2:
                continue
            inv_q2 = 1.0 / q2
            q = math.sqrt(q2)
            wx = vx - om * s * uy
            wy = vy + om * s * ux
            f_over_q = k * (r * q * inv_q2 - 1.0) + eta * (wx * nx + wy * ny) * inv_q2
            if f_over_q < 0.0:
                f_over_q = 0.0
            fx -= f_over_q * nx
            fy -= f_over_q * ny
            tau -= f_over_q * s * (ux * ny - uy * nx)
            f_sum += f_over_q * q
        vx += a_m * fx
        vy += a_m * fy - g_dt
        om += a_i * tau
    return f_sum / n_steps


@numba.njit(cache=False, error_model="numpy")
def _interleaved_chains(n_steps, n_rods, px, py, r, h, k, eta, m, inertia, g, dt):
    """The bare step of ``n_rods`` independent rods, advanced in turn; returns the mean
    normal force per rod and step."""
    x = np.zeros(n_rods)
    y = np.zeros(n_rods)
    vx = np.zeros(n_rods)
    vy = np.zeros(n_rods)
    om = np.zeros(n_rods)
    ux = np.ones(n_rods)
    uy = np.zeros(n_rods)
    fx = np.zeros(n_rods)
    fy = np.zeros(n_rods)
    tau = np.zeros(n_rods)
    hdt, inv_m, inv_i, r2 = 0.5 * dt, 1.0 / m, 1.0 / inertia, r * r
    f_sum = 0.0
    for _ in range(n_steps):
        for i in range(n_rods):
            vxi = vx[i] + hdt * fx[i] * inv_m
            vyi = vy[i] + hdt * (fy[i] * inv_m - g)
            omi = om[i] + hdt * tau[i] * inv_i
            xi = x[i] + dt * vxi
            yi = y[i] + dt * vyi
            dth = dt * omi
            a2 = dth * dth
            c = 1.0 - 0.5 * a2
            s_ = dth * (1.0 - a2 * (1.0 / 6.0))
            uxi = ux[i] * c - uy[i] * s_
            uyi = ux[i] * s_ + uy[i] * c
            fxi = fyi = taui = 0.0
            for j in range(px.shape[0]):
                dx = px[j] - xi
                dy = py[j] - yi
                s = dx * uxi + dy * uyi
                s = min(max(s, -h), h)
                nx = dx - s * uxi
                ny = dy - s * uyi
                q2 = nx * nx + ny * ny
                if q2 >= r2:
                    continue
                q = math.sqrt(q2)
                unx = nx / q
                uny = ny / q
                v_n = (vxi - omi * s * uyi) * unx + (vyi + omi * s * uxi) * uny
                f_n = k * (r - q) + eta * v_n
                if f_n < 0.0:
                    f_n = 0.0
                fxi -= f_n * unx
                fyi -= f_n * uny
                taui -= f_n * s * (uxi * uny - uyi * unx)
                f_sum += f_n
            vx[i] = vxi + hdt * fxi * inv_m
            vy[i] = vyi + hdt * (fyi * inv_m - g)
            om[i] = omi + hdt * taui * inv_i
            x[i], y[i], ux[i], uy[i] = xi, yi, uxi, uyi
            fx[i], fy[i], tau[i] = fxi, fyi, taui
    return f_sum / (n_steps * n_rods)


VARIANTS = {"bare": (False, False), "+kahan": (True, False), "+bookkeeping": (True, True)}


def time_variant(kahan: bool, bookkeeping: bool, n_steps: int, repeats: int,
                 short: bool = False, n_rods: int = 0) -> tuple[float, float]:
    """Best ns per (rod) step over ``repeats`` runs, and the mean normal force (m g).

    ``short``: the short-chain kernel; ``n_rods > 0``: that many rods interleaved."""
    p = rodfall.Params(l=100.0, rho_l2=1e-4)
    h, r = 0.5 * p.l, 0.5 * p.d
    px = np.array([-30.0, 30.0])
    py = np.array([-r - 1e-9, -r - 1e-9])
    args = (px, py, r, h, p.k, p.eta, p.m, p.inertia, p.g, p.dt, kahan, bookkeeping)
    if n_rods:
        n_steps //= n_rods
        _interleaved_chains(10, n_rods, *args[:-2])  # compile
    elif short:
        _short_chain(10, *args[:-2])
    else:
        _step_chain(10, *args)
    best = math.inf
    force = math.nan
    for _ in range(repeats):
        t0 = time.perf_counter()
        if n_rods:
            force = _interleaved_chains(n_steps, n_rods, *args[:-2])
        elif short:
            force = _short_chain(n_steps, *args[:-2])
        else:
            force = _step_chain(n_steps, *args)[0]
        best = min(best, time.perf_counter() - t0)
    return 1e9 * best / (n_steps * max(n_rods, 1)), force / (p.m * p.g)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=2_000_000)
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args()
    rodfall.simulate(rodfall.Params(l=30.0, rho_l2=5.0), seed=0, T=0.01, method="verlet")
    rows = []
    for name, (kahan, bookkeeping) in VARIANTS.items():
        ns, force = time_variant(kahan, bookkeeping, args.steps, args.repeats)
        if abs(force - 1.0) > 1e-3:
            raise SystemExit(f"{name}: mean support force {force:.4f} m g, not m g")
        rows.append((name, ns))
    for name, extra in (("short chain", {"short": True}), ("4 rods interleaved", {"n_rods": 4})):
        ns, force = time_variant(False, False, args.steps, args.repeats, **extra)
        if abs(force - 1.0) > 1e-3:
            raise SystemExit(f"{name}: mean support force {force:.4f} m g, not m g")
        rows.append((name, ns))
    engine = min(step_costs()[1] for _ in range(args.repeats))
    rows.append(("engine", engine))
    print(f"a velocity-Verlet step at dt in a two-point contact (l/d = 100 at rest), "
          f"best of {args.repeats}:")
    for name, ns in rows:
        print(f"  {name:<18} {ns:6.1f} ns per step   {ns / rows[0][1]:5.2f}x bare")
    print("issue 13's 2.5 h target needs ~22 ns per integrated step at 67 ns-a-step speed "
          "(~15 ns at the speed of 2026-12-24)")


if __name__ == "__main__":
    main()
