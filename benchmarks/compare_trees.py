"""Wall time of two source trees of rodfall side by side, alternating run by run.

Run: ``.venv/bin/python benchmarks/compare_trees.py OLD_SRC [--repeats 5] [--long |
--friction | --paper-row L [--realizations N] | --paper-sample K | --step-costs |
--lane-steps] [--end-to-end] [--cpu]``
where
``OLD_SRC`` is the ``src`` directory of another checkout (``git worktree add /tmp/old REV``;
its ``benchmarks/`` beside it for ``--lane-steps``); ``--long`` times the paper's long rods,
``--friction`` frictional runs, ``--paper-row L`` the ``paper-fast`` preset's runs at ``l/d
= L`` (its first ``N`` realizations of every condition, its seeds and T), ``--paper-sample
K`` every ``K``-th run of the exact paper sample (``paper-sample-exact``: one run per
condition, paper T; sorted by ``l`` then ``rho l^2``, from the ``(K - 1) // 2``-th; ``K =
1`` all 149, one by one through ``simulate``; with ``--l L`` only those at ``l/d = L``),
``--step-costs``
the ns per velocity-Verlet step of ``bench_engine.py`` (free flight and a two-point rest),
and ``--lane-steps`` the ns per run-step of ``lane_steps.py`` (16 and 8 runs in lanes and
the engine's stepping loop on the same runs, each tree timed with its own copy of the
script), instead of the default cases. ``--end-to-end`` (implied by ``--paper-row`` and
``--paper-sample``) times
the whole ``simulate`` call, the field's draw and the start included, not only the
integration (``stats["wall_seconds"]``; with ``--cpu`` its thread CPU time, which a loaded
machine inflates less). Each tree lives in its own worker process (the old
one imported as ``rodfall_old``: its imports are relative), compiled once; then every case
runs alternately old, new, old, new ... and the best of the repeats is compared, so a load
that drifts during the run affects both alike. (One process holding both trees would not do:
numba's dispatcher re-types a structured array whose dtype differs from the last one it saw,
~1 ms a kernel call, as soon as the two trees' state records differ.) Prints new/old per
case and in total; the samples of each case are compared too (identical checksums unless the
change was meant to move trajectories).
"""

from __future__ import annotations

import argparse
import hashlib
import importlib
import multiprocessing
import shutil
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

import rodfall

CASES = [
    ("fast", {"l": 100.0, "rho_l2": 100.0}, 2, 100.0),
    ("fast", {"l": 30.0, "rho_l2": 30.0}, 5, 200.0),
    ("fast", {"l": 30.0, "rho_l2": 30.0, "mu": 0.3}, 5, 50.0),
    ("exact", {"l": 30.0, "rho_l2": 30.0, "mu": 0.3}, 5, 20.0),
    ("exact", {"l": 30.0, "rho_l2": 30.0}, 1, 300.0),
    ("fast", {"l": 1000.0, "rho_l2": 50.0}, 1, 200.0),
    ("exact", {"l": 100.0, "rho_l2": 30.0}, 1, 100.0),
    ("exact", {"l": 300.0, "rho_l2": 30.0}, 2, 100.0),
    ("verlet", {"l": 30.0, "rho_l2": 5.0}, 3, 5.0),
    ("verlet", {"l": 100.0, "rho_l2": 30.0}, 1, 5.0),
]
#: The paper's long rods, where a run is mostly jumps, list rebuilds and sustained steps.
LONG_CASES = [
    ("fast", {"l": 10000.0, "rho_l2": 50.0}, 3, 2000.0),
    ("fast", {"l": 10000.0, "rho_l2": 500.0}, 3, 2000.0),
    ("fast", {"l": 3000.0, "rho_l2": 50.0}, 2, 2000.0),
    ("fast", {"l": 1000.0, "rho_l2": 5.0}, 2, 2000.0),
    ("exact", {"l": 10000.0, "rho_l2": 50.0}, 3, 1000.0),
    ("exact", {"l": 3000.0, "rho_l2": 30.0}, 2, 1000.0),
    ("exact", {"l": 1000.0, "rho_l2": 5.0}, 2, 500.0),
]

#: Frictional fast runs (``--friction``): the implicit step with stick / slip states.
FRICTION_CASES = [
    ("fast", {"l": 30.0, "rho_l2": 30.0, "mu": 0.3}, 5, 50.0),
    ("fast", {"l": 100.0, "rho_l2": 30.0, "mu": 0.3}, 1, 300.0),
    ("fast", {"l": 300.0, "rho_l2": 30.0, "mu": 0.3}, 2, 300.0),
    ("fast", {"l": 100.0, "rho_l2": 10.0, "mu": 1.0}, 3, 300.0),
    ("fast", {"l": 1000.0, "rho_l2": 30.0, "mu": 0.1}, 2, 300.0),
    ("exact", {"l": 30.0, "rho_l2": 30.0, "mu": 0.3}, 5, 20.0),
    ("exact", {"l": 100.0, "rho_l2": 30.0, "mu": 0.3}, 1, 30.0),
    ("exact", {"l": 100.0, "rho_l2": 5.0, "mu": 1.0}, 2, 100.0),
    ("exact", {"l": 300.0, "rho_l2": 30.0, "mu": 0.1}, 2, 30.0),
]


def _digest(traj) -> str:  # type: ignore[no-untyped-def]
    h = hashlib.sha256()
    for a in (traj.x, traj.y, traj.theta, traj.vx, traj.vy, traj.omega):
        h.update(np.ascontiguousarray(a).tobytes())
    return h.hexdigest()[:12]


_TREE = rodfall


def _load(old_copy: str | None) -> None:
    """Worker initializer: import the tree (``old_copy``: the directory holding
    ``rodfall_old``) and compile its kernels (or load them from the cache)."""
    global _TREE
    if old_copy is not None:
        sys.path.insert(0, old_copy)
        import rodfall_old  # type: ignore[import-not-found]

        _TREE = rodfall_old
    for method in ("exact", "fast", "verlet"):
        for mu in (0.0, 0.3):
            _TREE.simulate(_TREE.Params(l=30.0, rho_l2=5.0, mu=mu), seed=1, T=1.0,
                           method=method)


def _step_costs() -> tuple[float, float]:
    """``bench_engine.step_costs`` in this worker's tree."""
    from bench_engine import step_costs  # a sibling script: benchmarks/ is on sys.path

    return step_costs(_TREE)


def _lane_steps(n_steps: int) -> tuple[float, float, float]:
    """ns of CPU time per run-step of ``lane_steps.py`` in this worker's tree: 16 and 8
    runs in lanes, and the engine's stepping loop on the 16 runs."""
    lane_steps = importlib.import_module("lane_steps_old" if _TREE is not rodfall
                                         else "lane_steps")
    runs = lane_steps.drops(16, np.random.default_rng(1))
    lane_steps.lane_run(runs[:1], 2)  # compile
    costs = []
    for k in (16, 8):
        start = time.thread_time()
        lane_steps.lane_run(runs[:k], n_steps)
        costs.append(1e9 * (time.thread_time() - start) / (k * n_steps))
    start = time.thread_time()
    for run in runs:
        lane_steps.engine_run(*run, n_steps // 4)
    costs.append(1e9 * (time.thread_time() - start) / (len(runs) * (n_steps // 4)))
    return costs[0], costs[1], costs[2]


def compare_step_costs(trees: dict[str, ProcessPoolExecutor], repeats: int,
                       lanes: bool = False) -> None:
    """Print the best of ``repeats`` alternating step-cost measurements of each tree (with
    ``lanes``: ``lane_steps.py``'s instead of ``bench_engine.py``'s)."""
    costs: dict[str, list[tuple[float, ...]]] = {"old": [], "new": []}
    for _ in range(repeats):
        for name, tree in trees.items():  # one at a time: never both running
            costs[name].append(tree.submit(_lane_steps, 100_000).result() if lanes
                               else tree.submit(_step_costs).result())
    scenes = (("16 in lanes", "8 in lanes", "engine loop") if lanes
              else ("free flight", "two-point rest"))
    for i, scene in enumerate(scenes):
        old = min(c[i] for c in costs["old"])
        new = min(c[i] for c in costs["new"])
        ratios = np.percentile([n[i] / o[i] for o, n in zip(costs["old"], costs["new"],
                                                             strict=True)], [25, 75, 50])
        spread = {name: np.percentile([c[i] for c in costs[name]], [25, 75])
                  for name in costs}
        kind = "run-step" if lanes else "verlet step"
        print(f"{kind}, {scene:14s}: old {old:6.2f} ns  new {new:6.2f} ns  "
              f"new/old {new / old:5.3f}  (quartiles old {spread['old'][0]:.2f}-"
              f"{spread['old'][1]:.2f}, new {spread['new'][0]:.2f}-{spread['new'][1]:.2f};"
              f" new/old of each round {ratios[0]:.3f}-{ratios[1]:.3f}, median "
              f"{ratios[2]:.3f})", flush=True)


def _run(method: str, fields: dict[str, float], seed: int, T: float,
         end_to_end: bool = False, cpu: bool = False) -> tuple[float, str]:
    start, start_cpu = time.perf_counter(), time.thread_time()
    traj = _TREE.simulate(_TREE.Params(**fields), seed=seed, T=T, method=method)
    if end_to_end:
        wall = time.thread_time() - start_cpu if cpu else time.perf_counter() - start
    else:
        wall = traj.stats["cpu_seconds" if cpu else "wall_seconds"]
    return wall, _digest(traj)


def paper_row(l: float, realizations: int) -> list[tuple[str, dict[str, float], int, float]]:
    """The ``paper-fast`` preset's runs at ``l/d = l``: its first ``realizations`` of
    every condition, with the preset's seeds and durations."""
    from rodfall.sweep import load_spec, plan_tasks

    spec = load_spec("paper-fast")
    assert not spec.physics, "paper_row passes only l and rho_l2 to Params"
    with tempfile.TemporaryDirectory() as out:  # planning writes nothing there
        tasks = plan_tasks(spec, out)
    return [("fast", {"l": t.point.l, "rho_l2": t.point.rho_l2}, t.seed, t.T)
            for t in tasks if t.point.l == l and t.point.realization < realizations]


#: The exact paper sample: one run per condition of the paper grid at the paper's T.
PAPER_SAMPLE = (Path(__file__).resolve().parents[1] / "validation" / "costs" / "campaigns"
                / "paper-sample-exact.toml")


def paper_sample(every: int, l: float | None = None
                 ) -> list[tuple[str, dict[str, float], int, float]]:
    """Every ``every``-th run of the exact paper sample (sorted by ``l``, then ``rho
    l^2``; those at ``l/d = l`` only, if given), with its method, seed and duration."""
    from rodfall.sweep import load_spec, plan_tasks

    spec = load_spec(str(PAPER_SAMPLE))
    assert not spec.physics, "paper_sample passes only l and rho_l2 to Params"
    with tempfile.TemporaryDirectory() as out:  # planning writes nothing there
        tasks = sorted(plan_tasks(spec, out), key=lambda t: (t.point.l, t.point.rho_l2))
    return [(t.method, {"l": t.point.l, "rho_l2": t.point.rho_l2}, t.seed, t.T)
            for t in tasks[(every - 1) // 2::every] if l is None or t.point.l == l]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("old_src", type=Path, help="the src/ directory of the other tree")
    ap.add_argument("--repeats", type=int, default=5)
    cases = ap.add_mutually_exclusive_group()
    cases.add_argument("--long", action="store_true",
                       help="the paper's long rods (l/d = 1000-10000) instead of the default cases")
    cases.add_argument("--friction", action="store_true",
                       help="frictional runs (mu = 0.1-1) instead of the default cases")
    cases.add_argument("--paper-row", type=float, metavar="L",
                       help="the paper-fast preset's runs at l/d = L (implies --end-to-end)")
    cases.add_argument("--paper-sample", type=int, metavar="K",
                       help="every K-th run of the exact paper sample (implies --end-to-end)")
    cases.add_argument("--step-costs", action="store_true",
                       help="ns per verlet step (free flight, two-point rest) instead")
    cases.add_argument("--lane-steps", action="store_true",
                       help="ns per run-step in lanes and in the engine loop instead")
    ap.add_argument("--l", type=float, default=None,
                    help="with --paper-sample: only its runs at l/d = L")
    ap.add_argument("--realizations", type=int, default=1,
                    help="with --paper-row: realizations per condition (default 1)")
    ap.add_argument("--cpu", action="store_true",
                    help="the integration's thread CPU time instead of its wall time")
    ap.add_argument("--end-to-end", action="store_true",
                    help="time the whole simulate call (field and start included)")
    args = ap.parse_args()
    if args.realizations != 1 and args.paper_row is None:
        ap.error("--realizations goes with --paper-row")
    if args.l is not None and args.paper_sample is None:
        ap.error("--l goes with --paper-sample")
    chosen = ([] if args.step_costs or args.lane_steps
              else paper_row(args.paper_row, args.realizations) if args.paper_row is not None
              else paper_sample(args.paper_sample, args.l) if args.paper_sample is not None
              else LONG_CASES if args.long else FRICTION_CASES if args.friction else CASES)
    if not chosen and args.paper_row is not None:
        ap.error(f"paper-fast has no runs at l/d = {args.paper_row:g}")
    end_to_end = args.end_to_end or args.paper_row is not None or args.paper_sample is not None
    tmp = Path(tempfile.mkdtemp())
    shutil.copytree(args.old_src / "rodfall", tmp / "rodfall_old")
    old_script = args.old_src.parent / "benchmarks" / "lane_steps.py"
    if args.lane_steps:  # the old tree's own script, importing the old tree
        text = old_script.read_text().replace("rodfall", "rodfall_old")
        (tmp / "lane_steps_old.py").write_text(text)
    spawn = multiprocessing.get_context("spawn")
    trees = {name: ProcessPoolExecutor(1, mp_context=spawn, initializer=_load,
                                       initargs=(copy,))
             for name, copy in (("old", str(tmp)), ("new", None))}
    if args.step_costs or args.lane_steps:
        compare_step_costs(trees, args.repeats, lanes=args.lane_steps)
    total = {"old": 0.0, "new": 0.0}
    for method, fields, seed, T in chosen:
        walls: dict[str, list[float]] = {"old": [], "new": []}
        digests = {}
        for _ in range(args.repeats):
            for name, tree in trees.items():  # one at a time: never both running
                wall, digests[name] = tree.submit(_run, method, fields, seed, T,
                                                        end_to_end, args.cpu).result()
                walls[name].append(wall)
        old, new = min(walls["old"]), min(walls["new"])
        total["old"] += old
        total["new"] += new
        same = "same samples" if digests["old"] == digests["new"] else "samples differ"
        print(f"{method:6s} {fields!s:42s} old {old:8.4f} s  new {new:8.4f} s  "
              f"new/old {new / old:5.2f}  ({same})", flush=True)
    if chosen:
        print(f"total: old {total['old']:.3f} s, new {total['new']:.3f} s, "
              f"new/old {total['new'] / total['old']:.3f}")
    for tree in trees.values():
        tree.shutdown()
    shutil.rmtree(tmp)


if __name__ == "__main__":
    main()
