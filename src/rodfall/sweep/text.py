"""Plain-text reports for the CLI: a campaign spec (``show``) and a directory (``status``)."""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from .condition import run_condition
from .estimate import LANES_FACTOR, estimate, lanes_apply, run_seconds
from .select import Selection, select_points
from .spec import CampaignSpec

if TYPE_CHECKING:
    from .campaign import Campaign

__all__ = ["describe_left_domain", "describe_runs", "describe_spec", "describe_stale",
           "describe_status", "describe_time", "human_bytes", "human_seconds"]


def human_seconds(s: float) -> str:
    for unit, size in (("d", 86400.0), ("h", 3600.0), ("min", 60.0)):
        if s >= size:
            return f"{s / size:.3g} {unit}"
    return f"{s:.3g} s"


def human_bytes(b: float) -> str:
    for unit, size in (("TB", 1e12), ("GB", 1e9), ("MB", 1e6), ("kB", 1e3)):
        if b >= size:
            return f"{b / size:.3g} {unit}"
    return f"{b:.0f} B"


def describe_runs(runs: Sequence[Mapping[str, Any]], max_conditions: int = 6,
                  axes: Sequence[str] = ()) -> str:
    """The conditions of ``runs`` (dicts with ``l, rho_l2, mu`` and the ``axes``) with
    their run counts, e.g. ``2 conditions: l=30 rho_l2=5 mu=0 (3 runs), l=300 rho_l2=5
    mu=0 (1 run)``."""
    counts = Counter(run_condition(dict(r), tuple(axes)) for r in runs)
    parts = [f"{c.label()} ({n} run{'s' if n > 1 else ''})"
             for c, n in list(counts.items())[:max_conditions]]
    more = len(counts) - max_conditions
    return (f"{len(counts)} condition{'s' if len(counts) > 1 else ''}: " + ", ".join(parts)
            + (f", and {more} more" if more > 0 else ""))


def describe_stale(campaign: Campaign) -> str:
    """One line on the campaign's stale runs (empty when there are none)."""
    runs = campaign.stale()
    if not runs:
        return ""
    kept = sum(bool(r["kept"]) for r in runs)
    found = sorted({f"{r['method'] or '(no method)'} v{r['algorithm_version']}" for r in runs})
    method = campaign.spec.method
    return (f"{len(runs)} stale run(s) (made with {', '.join(found)}; installed {method} "
            f"v{campaign.current_version}"
            + (f"; {kept} kept with --keep-stale" if kept else "")
            + f") in {describe_runs(runs, axes=campaign.axes)}")


def _values(xs: tuple[Any, ...]) -> str:
    return ", ".join(f"{x:g}" if isinstance(x, float) else str(x) for x in xs)


def describe_spec(spec: CampaignSpec, workers: int = 1,
                  selection: Selection | None = None) -> str:
    """Run count, grid, settings, CPU / wall / disk estimates and the cut conditions;
    with a ``selection`` (``--where``, ``--shard``), the estimates of that part."""
    points = select_points(spec, selection) if selection else None
    est = estimate(spec, points)
    T = ("per condition (axis T)" if "T" in spec.axes else
         "paper rule (5000; 10000 for l > 3000)" if spec.T is None else f"{spec.T:g}")
    lines = [
        f"campaign {spec.name or '(unnamed)'}" + (f": {spec.description}" if spec.description
                                                  else ""),
        (f"grid: l = {_values(spec.l)}  x  rho_l2 = {_values(spec.rho_l2)}  x  "
         f"mu = {_values(spec.mu)}" if not spec.points else
         f"grid: {len(spec.points)} points (l, rho_l2, mu"
         + "".join(f", {k}" for k in spec.points[0] if k not in ("l", "rho_l2", "mu"))
         + ") listed one by one"),
        *[f"axis {k} = {_values(v)}" for k, v in spec.axes.items()],
        f"conditions: {len(spec.conditions())} to run, {len(spec.cut())} cut by rho d l <= 1",
        f"runs: {spec.n_runs} ({spec.realizations} realizations per condition)",
        *([f"selected ({selection}): {est.n_runs} runs in "
           f"{len({p.condition for p in points or ()})} conditions; the estimates below "
           f"are theirs"] if selection else []),
        f"T = {T}; sample_dt = {spec.sample_dt:g}; store_dt = {spec.store_dt:g}; "
        f"method = {spec.method}; seed = {spec.seed}",
    ]
    if spec.physics:
        lines.append("physics: " + ", ".join(f"{k} = {v:g}" for k, v in spec.physics.items()))
    lines += [
        f"estimated CPU time: {human_seconds(est.cpu_seconds)} (calibrated on measured runs "
        f"of the paper and friction grids, totals within ~1.5x there; "
        f"rodfall.sweep.estimate); wall on "
        f"{workers} worker(s): {human_seconds(est.wall_seconds(workers))}",
        f"estimated disk: {human_bytes(est.disk_bytes)}",
    ]
    if lanes_apply(spec):
        lines.insert(-1, f"in lanes (the default; 16 runs' contact steps at once, the same "
                         f"files; the estimate above is one by one, --no-lanes): about "
                         f"{human_seconds(LANES_FACTOR * est.cpu_seconds)} CPU, "
                         f"{human_seconds(LANES_FACTOR * est.wall_seconds(workers))} wall on "
                         f"{workers} worker(s), given a few dozen runs per worker")
    cut = spec.cut()
    if cut:
        lines.append("cut conditions (rho d l > 1, excluded as in the paper):")
        for mu in spec.mu:
            for l in spec.l:
                values = [c.rho_l2 for c in cut if c.l == l and c.mu == mu]
                if values:
                    lines.append(f"  mu = {mu:g}, l = {l:g}: rho_l2 = {_values(tuple(values))}")
    return "\n".join(lines)


def describe_continuation(spec: CampaignSpec, out: Path, workers: int = 1,
                          selection: Selection | None = None) -> str:
    """What continuing the finished shorter runs in ``out`` to ``spec``'s ``T`` costs
    (:func:`.extend.continuation_estimate`), against running them afresh."""
    from .extend import continuation_estimate
    from .plan import plan_tasks
    from .select import select_tasks

    tasks = plan_tasks(spec, out)
    if selection:
        tasks = select_tasks(spec, selection, tasks)
    found = continuation_estimate(spec, Path(out), tasks)
    if found is None:
        return f"{out}: no finished shorter run of these runs to continue"
    n, again, fresh = found
    return (f"{out}: {n} run(s) continue from their finished shorter runs: estimated CPU "
            f"time {human_seconds(again)} (wall on {workers} worker(s): "
            f"{human_seconds(again / max(1, workers))}), against "
            f"{human_seconds(fresh)} run afresh")


def describe_time(campaign: Campaign, workers: int = 1) -> str | None:
    """What the done runs cost against their estimate, and what the missing ones should.

    The done runs' kernel CPU time (which the files record) against their whole-run
    estimate (per-run set-up is in the estimate only, so short runs read low); the
    missing runs' estimate, and the same scaled by the done runs' ratio (rough: the
    model errs by regime, 0.2-2.6x on single conditions of the exact friction grid, and a
    campaign runs its costliest conditions first, so the done and the missing runs are
    of different regimes; no subset of the done runs predicted better), and the wall
    time that makes on ``workers`` (no shorter than the longest missing run). Failed runs
    are not counted. None when nothing is done or missing.
    """
    axes = tuple(campaign.axes)
    infos, failed = campaign.run_infos(), campaign.failed()
    per: dict[Any, float] = {}
    done: list[tuple[float, float]] = []  # (estimate, kernel CPU) of each done run
    missing: list[float] = []
    for r in campaign.runs():
        c = run_condition(r, axes)
        if c not in per:
            per[c] = run_seconds(campaign.spec, c)
        est = per[c]
        info = infos.get(r["run_id"])
        if info is not None:
            if math.isfinite(info["cpu_seconds"]):
                done.append((est, info["cpu_seconds"]))
        elif r["run_id"] not in failed:
            missing.append(est)
    parts = []
    cpu, est_done = sum(c for _, c in done), sum(e for e, _ in done)
    ratio = cpu / est_done if est_done > 0 else 1.0
    if done:
        which = f"{len(done)} done runs" if len(done) == len(infos) else (
            f"{len(done)} of the {len(infos)} done runs (those that recorded their cost)")
        parts.append(f"the {which}' kernels took {human_seconds(cpu)} of CPU, "
                     f"{ratio:.2f}x their whole-run estimate")
    if missing:
        left_est, longest = sum(missing), max(missing)
        left = f"the {len(missing)} missing: {human_seconds(left_est)} estimated"
        if done:
            left += f", ~{human_seconds(left_est * ratio)} at the done runs' ratio (rough)"
        # no faster than the longest run, however many workers
        wall = ratio * max(left_est / max(1, min(workers, len(missing))), longest)
        parts.append(left + f", ~{human_seconds(wall)} wall on {workers} worker(s)"
                     + (f" ({len(failed)} failed runs not counted)" if failed else ""))
    return "  time: " + "; ".join(parts) if parts else None


def describe_left_domain(campaign: Campaign, max_conditions: int = 10) -> list[str]:
    """Lines on the finished runs that left the soft contact's domain (an overlap past half
    the contact distance), per condition with the largest overlap; none when no run did."""
    infos = campaign.run_infos()
    axes = tuple(campaign.axes)
    left: Counter[Any] = Counter()
    finished: Counter[Any] = Counter()
    deepest: dict[Any, float] = {}
    for r in campaign.runs():
        info = infos.get(r["run_id"])
        if info is None:
            continue
        c = run_condition(r, axes)
        finished[c] += 1
        if info.get("left_domain"):
            left[c] += 1
            overlap = float(info.get("max_overlap", math.nan))
            deepest[c] = max(deepest.get(c, 0.0), overlap if math.isfinite(overlap) else 0.0)
    if not left:
        return []
    lines = [f"  left the contact's domain (an overlap past half the contact distance): "
             f"{sum(left.values())} run(s) in {len(left)} condition(s), finished runs whose "
             f"observables are not used (the summary reads them from the other runs):"]
    lines += [f"    {c.label()}: {n} of {finished[c]} finished runs, largest overlap "
              f"{deepest[c]:.3g} d" for c, n in list(left.items())[:max_conditions]]
    if len(left) > max_conditions:
        lines.append(f"    and {len(left) - max_conditions} more condition(s)")
    return lines


def describe_status(campaign: Campaign, verbose: bool = False, list_missing: bool = False,
                    workers: int = 1) -> str:
    """Done / failed / missing counts, the time taken and left (:func:`describe_time`,
    on ``workers``), per condition, and the failed runs' errors."""
    s = campaign.status()
    selection = getattr(campaign, "selection", None)
    lines = [f"{campaign.out}: {s['done']} done, {s['failed']} failed, {s['missing']} missing "
             f"of {s['planned']} planned" + (f" (selected: {selection})" if selection else "")]
    partial = (getattr(campaign, "manifest", None) or {}).get("complete_only")
    if partial and partial.get("conditions_left_out"):
        lines.append(f"  an export of the complete conditions only: "
                     f"{partial['conditions_left_out']} incomplete condition(s) left out, "
                     f"their runs counted missing")
    sessions = (getattr(campaign, "manifest", None) or {}).get("sessions") or []
    if sessions:
        last = sessions[-1]
        why = f" ({last['paused']})" if last.get("paused") else ""
        lines.append(f"  last session: {last.get('status', '?')}{why}, started "
                     f"{last.get('started', '?')} on {last.get('host', '?')}, "
                     f"{last.get('n_done', 0)} runs done, {last.get('n_failed', 0)} failed")
    timing = describe_time(campaign, workers)
    if timing:
        lines.append(timing)
    lines += describe_left_domain(campaign)
    stale = describe_stale(campaign)
    if stale:
        lines.append(f"  stale: {stale}")
        if any(not r["kept"] for r in campaign.stale()):
            lines.append("  `rodfall sweep run SPEC --out DIR` refuses them: add --rerun-stale "
                         "to redo them or --keep-stale to keep them")
    if s["temporary"] or s["unplanned"]:
        lines.append(f"  ({s['temporary']} temporary files, not counted; {s['unplanned']} "
                     f"finished files not in the current spec, ignored)")
    done: Counter[Any] = Counter()
    failed = campaign.failed()
    n_failed: Counter[Any] = Counter()
    axes = tuple(campaign.axes)
    planned: Counter[Any] = Counter()
    for r in campaign.runs():
        key = run_condition(r, axes)
        planned[key] += 1
        done[key] += r["done"]
        n_failed[key] += r["run_id"] in failed
    lines.append(f"{'l':>8} {'rho_l2':>10} {'mu':>5} "
                 + "".join(f"{k:>10} " for k in axes)
                 + f"{'done':>6} {'failed':>6} {'missing':>7}")
    for c in campaign.planned_conditions():
        extra = "".join(f"{v:10g} " if isinstance(v, float) else f"{v!s:>10} "
                        for _, v in c.axes)
        lines.append(f"{c.l:8g} {c.rho_l2:10.4g} {c.mu:5g} {extra}{done[c]:6d} "
                     f"{n_failed[c]:6d} {planned[c] - done[c] - n_failed[c]:7d}")
    if failed:
        lines.append("failed runs:")
        for rid, info in failed.items():
            lines.append(f"  {rid}  l={info.get('l'):g} rho_l2={info.get('rho_l2'):g} "
                         f"mu={info.get('mu'):g}"
                         + "".join(f" {k}={info.get(k)}" for k in axes if k in info)
                         + f" realization={info.get('realization')}: "
                         f"{info.get('error', '')}")
            if verbose and info.get("traceback"):
                lines += ["    " + t for t in info["traceback"].rstrip().splitlines()]
    if list_missing:
        missing = [r for r in campaign.missing() if not r["failed"]]
        if missing:
            lines.append("missing runs:")
            lines += [f"  {r['run_id']}  {run_condition(r, axes).label()} "
                      f"realization={r['realization']}" for r in missing]
    return "\n".join(lines)
