"""Exact free-flight jumps, the fast method and stepping every dt, side by side.

Run: ``.venv/bin/python benchmarks/bench_engine.py [--T 30] [--seeds 3] [--long]``
(``--long``: the paper's long rods instead of the default conditions). Prints the
cost of a velocity-Verlet step in free flight and in contact, then per condition the wall
ratio verlet/exact, the fraction of steps the exact method integrates, the contact
fraction, ns per integrated step of each method, how close the exact method comes to
(integrated steps x the verlet cost per step) and to its limit (each integrated step at
the cost of a free or a contact step), and the wall ratios exact/fast and verlet/fast
(same seeds, one process). Then builds
and queries the paper's largest field (l = 10000, rho l^2 = 500: five million obstacles)
and reports its memory.
"""

from __future__ import annotations

import argparse
import resource
import time
from types import ModuleType

import numpy as np

import rodfall

CONDITIONS = [(10.0, 0.1), (100.0, 1.0), (30.0, 5.0), (100.0, 5.0), (100.0, 30.0),
              (300.0, 30.0)]
#: The paper's long rods (``--long``), where the exact grid spends most of its time.
LONG_CONDITIONS = [(1000.0, 5.0), (3000.0, 50.0), (10000.0, 50.0), (10000.0, 500.0)]


def _peak_rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def _ratio(a: float, b: float) -> float:
    """a / b, or nan where b is 0 (a short dilute run in which exact never integrates)."""
    return a / b if b else float("nan")


def bench_condition(l: float, rho_l2: float, T: float, seeds: list[int],
                    costs: tuple[float, float]) -> dict[str, float]:
    p = rodfall.Params(l=l, rho_l2=rho_l2)
    wall = {"exact": 0.0, "verlet": 0.0, "fast": 0.0}
    integrated = {"exact": 0, "verlet": 0, "fast": 0}
    contact = {"exact": 0, "verlet": 0, "fast": 0}
    n_jumps = 0
    for seed in seeds:
        for method in ("verlet", "exact", "fast"):
            traj = rodfall.simulate(p, seed=seed, T=T, method=method)
            wall[method] += traj.stats["wall_seconds"]
            integrated[method] += traj.stats["steps_integrated"]
            contact[method] += traj.stats["contact_steps"]
            if method == "exact":
                n_jumps += traj.stats["n_jumps"]
    total = integrated["verlet"]
    ns_verlet = 1e9 * wall["verlet"] / total
    ns_exact = 1e9 * wall["exact"] / max(integrated["exact"], 1)
    return {
        "ratio": wall["verlet"] / wall["exact"],
        "integrated": integrated["exact"] / total,
        "contact": contact["verlet"] / total,
        "contact_exact": contact["exact"] / total,
        "ns_verlet": ns_verlet,
        "ns_exact": ns_exact,
        "overhead": _ratio(wall["exact"], integrated["exact"] * ns_verlet * 1e-9),
        # the limit: each integrated step at the cost of a free or a contact step at dt
        "limit": _ratio(wall["exact"],
                        1e-9 * (contact["exact"] * costs[1]
                                + (integrated["exact"] - contact["exact"]) * costs[0])),
        "jumps_per_integrated": n_jumps / max(integrated["exact"], 1),
        "exact_fast": wall["exact"] / wall["fast"],
        "verlet_fast": wall["verlet"] / wall["fast"],
    }


def step_costs(tree: ModuleType = rodfall) -> tuple[float, float]:
    """ns per velocity-Verlet step in free flight and in a sustained two-point contact.

    Free: a rod falling through an empty box. Contact: a horizontal rod resting on two
    supports (every step sums two contact forces), short enough not to trap. ``tree``:
    the ``rodfall`` package to time (``compare_trees.py`` passes another checkout's).
    The thread's CPU time (``cpu_seconds``), so that a loaded machine inflates it less.
    """
    free = tree.simulate(tree.Params(l=100.0, rho_l2=1e-4), seed=1, T=2.0, method="verlet")
    p = tree.Params(l=100.0, rho_l2=1e-4)
    x = y = 0.5 * p.box
    xy = np.array([[x - 30.0, y - 0.5 - 1e-9], [x + 30.0, y - 0.5 - 1e-9]])
    rest = tree.simulate(p, obstacles=xy, state=tree.State(x, y, 0.0, 0.0, 0.0, 0.0),
                         T=0.4, method="verlet")
    assert rest.stats["contact_steps"] > 0.99 * rest.stats["steps_integrated"]
    return (1e9 * free.stats["cpu_seconds"] / free.stats["steps_integrated"],
            1e9 * rest.stats["cpu_seconds"] / rest.stats["steps_integrated"])


def bench_big_field() -> dict[str, float]:
    before = _peak_rss_mb()
    p = rodfall.Params(l=10000.0, rho_l2=500.0)
    t0 = time.perf_counter()
    xy = rodfall.random_obstacles(p, np.random.default_rng(0))
    field = rodfall.ObstacleField(xy, p.box)
    build = time.perf_counter() - t0
    del xy
    t0 = time.perf_counter()
    traj = rodfall.simulate(p, seed=1, T=2.0, obstacles=field.xy)
    run = time.perf_counter() - t0
    t0 = time.perf_counter()
    rodfall.simulate(p, seed=1, T=0.01)  # the seeded start: field drawn and built once
    start = time.perf_counter() - t0
    return {"n": len(field), "field_mb": field.nbytes / 2**20, "build_s": build,
            "run_s": run, "start_s": start, "rss_growth_mb": _peak_rss_mb() - before,
            "episodes": traj.stats["contact_episodes"]}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--T", type=float, default=30.0, help="simulated time per run")
    ap.add_argument("--seeds", type=int, default=3, help="realizations per condition")
    ap.add_argument("--long", action="store_true",
                    help="the paper's long rods (l/d = 1000-10000) instead of the default grid")
    args = ap.parse_args()
    for method in ("exact", "verlet", "fast"):  # compile
        rodfall.simulate(rodfall.Params(l=30.0, rho_l2=5.0), seed=0, T=0.01, method=method)
    costs = step_costs()
    print(f"velocity Verlet at dt: {costs[0]:.1f} ns per free step, {costs[1]:.1f} ns per step "
          "in a two-point contact")
    print(f"T = {args.T:g} per run, {args.seeds} seeds per condition, dt = 1e-6; "
          "integrated and the first contact column: exact; second contact column: verlet")
    print("(after a few collisions the methods follow different, equally valid trajectories:"
          " contact fractions are given for each)")
    print(f"{'l':>6} {'rho_l2':>7} | {'verlet/exact':>12} {'integrated':>10} "
          f"{'contact':>8} {'contact':>8} | {'ns/step verlet':>14} {'ns/step exact':>13} "
          f"{'exact/(int x verlet)':>20} {'exact/limit':>11} | {'exact/fast':>10} "
          f"{'verlet/fast':>11}")
    for l, rho_l2 in LONG_CONDITIONS if args.long else CONDITIONS:
        r = bench_condition(l, rho_l2, args.T, list(range(1, args.seeds + 1)), costs)
        print(f"{l:6g} {rho_l2:7g} | {r['ratio']:12.1f} {r['integrated']:10.2e} "
              f"{r['contact_exact']:8.2e} {r['contact']:8.2e} | "
              f"{r['ns_verlet']:14.1f} {r['ns_exact']:13.1f} "
              f"{r['overhead']:20.2f} {r['limit']:11.2f} | {r['exact_fast']:10.1f} "
              f"{r['verlet_fast']:11.0f}")
    big = bench_big_field()
    print(f"l = 10000, rho l^2 = 500: {big['n']:,} obstacles, field + grid "
          f"{big['field_mb']:.0f} MiB, built in {big['build_s']:.1f} s; a T = 2 run "
          f"took {big['run_s']:.1f} s ({big['episodes']} contacts), a seeded T = 0.01 run "
          f"{big['start_s']:.1f} s (field drawn and built); peak RSS grew "
          f"{big['rss_growth_mb']:.0f} MiB")
    print(f"peak RSS of the whole benchmark: {_peak_rss_mb():.0f} MiB")


if __name__ == "__main__":
    main()
