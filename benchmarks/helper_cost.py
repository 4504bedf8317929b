"""What a kernel helper that takes arrays costs, inlined or called, with and without numba's
reference counting.

Run: ``.venv/bin/python benchmarks/helper_cost.py [--steps 2000000] [--repeats 7]``.

A loop of ``--steps`` steps, each a short chain on a rod's scalars (kick, drift) and, on
seven steps in eight (a call on some paths only, as the stepping loop's helpers are), a
helper's force sum over four near obstacles read from arrays, is compiled five ways in one
process: the helper written into the loop (``inline="always"``, as the phases of
:mod:`rodfall._kernels.stepping` are), called as a separate kernel taking six arrays,
or one NamedTuple of them, each with the package's flags (``_nrt=False``,
:func:`rodfall._kernels.jit`) and with numba's default reference counting (``_nrt=True``).
The variants run in turn, round after round, and the best round of each is printed in ns
per step, with each one's difference from the inlined helper: what passing the arrays to a
called helper costs. All five give the same sums (checked). Each loop's machine code is
searched too: the calls to the helper left in it (LLVM may inline a called kernel itself)
and the reference-count operations (``NRT_incref``/``NRT_decref`` sites).
"""

from __future__ import annotations

import argparse
import re
import time
from typing import Any, NamedTuple

import numpy as np
from numba import njit

from rodfall._kernels import JIT


class Near(NamedTuple):
    """The arrays a helper reads: near obstacles and a scratch row."""

    near_x: np.ndarray
    near_y: np.ndarray
    near_id: np.ndarray
    touch: np.ndarray
    hist: np.ndarray
    seen: np.ndarray


def _force(near_x: Any, near_y: Any, near_id: Any, touch: Any, hist: Any, seen: Any,
           x: float, y: float, n: int) -> tuple[float, float]:
    """A spring-like force from the ``n`` near obstacles, touching the arrays as a contact
    sum does (read positions and ids, write a flag and a stamp)."""
    fx = fy = 0.0
    for j in range(n):
        dx = near_x[j] - x
        dy = near_y[j] - y
        q2 = dx * dx + dy * dy
        close = q2 < 1.0
        touch[j] = close
        if close:
            f = 1.0 - q2
            fx -= f * dx
            fy -= f * dy
            hist[near_id[j]] += f
            seen[j] += 1
    return fx, fy


def _flags(nrt: bool) -> dict[str, Any]:
    return {**JIT, "cache": False, "_nrt": nrt}


#: The sum itself, inlined (numba IR) into whatever calls it.
_force_body = njit(inline="always", **_flags(False))(_force)


def _force_packed(near: Any, x: float, y: float, n: int) -> tuple[float, float]:
    """:func:`_force` on the arrays of a :class:`Near`."""
    return _force_body(near.near_x, near.near_y, near.near_id, near.touch, near.hist,
                       near.seen, x, y, n)


def build() -> dict[str, Any]:
    """The five loops, by name."""
    loops = {}
    for name, helper, packed, nrt in (
            ("inlined helper", _force_body, False, False),
            ("called, 6 arrays, no NRT", njit(**_flags(False))(_force), False, False),
            ("called, NamedTuple, no NRT", njit(**_flags(False))(_force_packed), True, False),
            ("called, 6 arrays, NRT", njit(**_flags(True))(_force), False, True),
            ("called, NamedTuple, NRT", njit(**_flags(True))(_force_packed), True, True)):
        loops[name] = _loop(helper, packed, nrt)
    return loops


def _loop(helper: Any, packed: bool, nrt: bool) -> Any:
    if packed:
        def loop(near, n_steps, n):  # type: ignore[no-untyped-def]
            x, y, vx, vy, dt, sx, sy = 0.0, 0.0, 0.3, -0.2, 1e-3, 0.0, 0.0
            for i in range(n_steps):
                fx = fy = 0.0
                if i % 8 != 7:  # on some paths only, as a contact sum is
                    fx, fy = helper(near, x, y, n)
                vx += 0.5 * dt * fx
                vy += 0.5 * dt * (fy - 1.0)
                x += dt * vx
                y += dt * vy
                if x > 1.0 or x < -1.0:
                    vx = -vx
                if y < -1.0:
                    vy = -vy
                sx += fx
                sy += fy
            return sx, sy
    else:
        def loop(near, n_steps, n):  # type: ignore[no-untyped-def]
            near_x, near_y, near_id = near.near_x, near.near_y, near.near_id
            touch, hist, seen = near.touch, near.hist, near.seen
            x, y, vx, vy, dt, sx, sy = 0.0, 0.0, 0.3, -0.2, 1e-3, 0.0, 0.0
            for i in range(n_steps):
                fx = fy = 0.0
                if i % 8 != 7:  # on some paths only, as a contact sum is
                    fx, fy = helper(near_x, near_y, near_id, touch, hist, seen, x, y, n)
                vx += 0.5 * dt * fx
                vy += 0.5 * dt * (fy - 1.0)
                x += dt * vx
                y += dt * vy
                if x > 1.0 or x < -1.0:
                    vx = -vx
                if y < -1.0:
                    vy = -vy
                sx += fx
                sy += fy
            return sx, sy
    return njit(**_flags(nrt))(loop)


def near_arrays() -> Near:
    rng = np.random.default_rng(1)
    return Near(rng.uniform(-1, 1, 16), rng.uniform(-1, 1, 16), np.arange(16),
                np.zeros(16, np.bool_), np.zeros(16), np.zeros(16, np.int64))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=2_000_000)
    ap.add_argument("--repeats", type=int, default=7)
    args = ap.parse_args()
    loops = build()
    sums = {name: loop(near_arrays(), 1000, 4) for name, loop in loops.items()}  # compile
    assert len(set(sums.values())) == 1, sums
    best = dict.fromkeys(loops, float("inf"))
    for _ in range(args.repeats):
        for name, loop in loops.items():  # in turn, so that a drifting load hits all
            near = near_arrays()
            start = time.thread_time()
            loop(near, args.steps, 4)
            best[name] = min(best[name], time.thread_time() - start)
    base = 1e9 * best["inlined helper"] / args.steps
    print(f"{args.steps} steps, 4 near obstacles, best of {args.repeats} rounds "
          "(thread CPU time):")
    for name, seconds in best.items():
        ns = 1e9 * seconds / args.steps
        asm = loops[name].inspect_asm(loops[name].signatures[0]).splitlines()
        calls = sum(bool(re.search(r"\bcall", line)) and "_force" in line for line in asm)
        nrt = sum("NRT_incref" in line or "NRT_decref" in line for line in asm)
        print(f"  {name:28s} {ns:7.2f} ns a step  ({ns - base:+6.2f} ns against inlined; "
              f"helper calls in the machine code {calls}, NRT sites {nrt})")


if __name__ == "__main__":
    main()
