"""How full the lanes stay in a campaign run with ``--lanes``: a model of the batches.

In a batch, up to ``LANES`` runs are in hand; while ``MIN_BUSY`` or more are, their
contact steps are taken together, one tick of the lanes per step of all of them (a tick
costs the same however many lanes are in use); below that the runs left go one by one.
A run's integrated steps (``steps_integrated`` of a campaign export) are what it needs
of the lanes. This replays a campaign's runs, costliest first as ``run_campaign``
orders them, through two ways of cutting them into batches for ``W`` workers:

- *every cost* (the batching until 2026-12-24): each batch a slice of every cost, its
  longest runs started first;
- *similar cost* (``_Lanes.units`` today): the runs dealt in turn to one share per
  worker, each share cut into consecutive batches.

and prints the modelled wall on ``W`` workers and the share of the steps taken in lanes,
per rod length. The costs per tick and per step alone are ``lane_steps.py``'s (18.7 ns
per run and step with 16 lanes in use; 45 ns one by one); free flight, list rebuilds
and the fixed costs of a run are left out. On the exact paper grid (2 workers, idle,
2026-12-24) it gave 2.60 h and 2.25 h where the campaigns took 2.61 h and 2.20 h, and
each length's share in lanes to two digits (``lanes_paper_grid_similar_cost_20261224.txt``).
Example::

    .venv/bin/python benchmarks/lanes_schedule.py validation/paper/paper-exact2.h5
"""

from __future__ import annotations

import argparse
import collections
import heapq
from pathlib import Path

import h5py
import numpy as np

from rodfall.batch import MIN_BUSY
from rodfall.sweep import load_spec
from rodfall.sweep.estimate import run_seconds
from rodfall.sweep.execute import _batch_size, _Lanes

LANES = 16


def replay(batch: list[int], steps: np.ndarray, tick: float, alone: float,
           in_lanes: np.ndarray) -> float:
    """Seconds one worker takes for ``batch`` (run indices into ``steps``); adds each
    run's steps taken in lanes to ``in_lanes``."""
    left = {i: int(steps[i]) for i in batch}
    queue = iter(batch)
    hand: list[int] = []
    seconds = 0.0
    while True:
        hand += [i for _, i in zip(range(LANES - len(hand)), queue, strict=False)]
        if not hand:
            return seconds
        if len(hand) < MIN_BUSY:  # the queue is empty: the rest one by one
            return seconds + alone * sum(left[i] for i in hand)
        m = min(left[i] for i in hand)
        seconds += m * tick
        for i in hand:
            left[i] -= m
            in_lanes[i] += m
        hand = [i for i in hand if left[i] > 0]


def campaign(batches: list[list[int]], steps: np.ndarray, workers: int, tick: float,
             alone: float) -> tuple[float, np.ndarray]:
    """Modelled wall of ``batches`` fed in order to ``workers``, and each run's steps
    taken in lanes."""
    free = [0.0] * workers
    in_lanes = np.zeros(len(steps))
    for batch in batches:
        heapq.heappush(free, heapq.heappop(free) + replay(batch, steps, tick, alone,
                                                          in_lanes))
    return max(free), in_lanes


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("export", type=Path, help="a campaign export (rodfall sweep export)")
    ap.add_argument("--spec", default="paper", help="its campaign (for the run order)")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--ns-lane", type=float, default=18.7,
                    help="ns per run and step with 16 lanes in use")
    ap.add_argument("--ns-alone", type=float, default=45.0, help="ns per step alone")
    args = ap.parse_args()
    with h5py.File(args.export, "r") as f:
        l, rho_l2 = f["runs/l"][()], f["runs/rho_l2"][()]
        steps = f["runs/steps_integrated"][()]
    known = steps >= 0  # -1: a run file from before steps were recorded
    if not known.all():
        print(f"left out: {(~known).sum()} runs without steps_integrated")
        l, rho_l2, steps = l[known], rho_l2[known], steps[known]
    spec = load_spec(args.spec)
    cost = {(c.l, c.rho_l2): run_seconds(spec, c) for c in spec.conditions()}
    est = np.array([cost[(a, b)] for a, b in zip(l, rho_l2, strict=True)])
    order = sorted(range(len(steps)), key=lambda i: -est[i])  # as run_campaign sorts
    size = _batch_size(len(order), args.workers)
    n = -(-len(order) // size)
    ways = {"every cost": [order[k::n] for k in range(n)],
            "similar cost": _Lanes(size, None, "", groups=args.workers).units(order)}
    tick, alone = LANES * args.ns_lane * 1e-9, args.ns_alone * 1e-9
    total = steps.sum()
    print(f"{len(order)} runs, {total:.3g} integrated steps, {args.workers} workers, "
          f"batches of up to {size}; all alone {total * alone / args.workers / 3600:.2f} h, "
          f"all in full lanes {total * args.ns_lane * 1e-9 / args.workers / 3600:.2f} h")
    lengths = sorted(set(l))
    print(f"{'batching':>13} {'batches':>8} {'wall h':>7} {'in lanes':>9}  "
          + " ".join(f"{x:>6g}" for x in lengths))
    for name, batches in ways.items():
        wall, in_lanes = campaign(batches, steps, args.workers, tick, alone)
        by_l = collections.Counter()
        for x, s in zip(l, in_lanes, strict=True):
            by_l[x] += s
        share = [by_l[x] / steps[l == x].sum() for x in lengths]
        print(f"{name:>13} {len(batches):8d} {wall / 3600:7.2f} {in_lanes.sum() / total:9.2f}  "
              + " ".join(f"{s:6.2f}" for s in share))


if __name__ == "__main__":
    main()
