"""CLI of campaigns: ``rodfall sweep show|run|export|rest|status|presets`` and ``rodfall analyze``.

The commands parse their arguments and hand off to :mod:`rodfall.sweep`;
:mod:`rodfall.cli` mounts them on the ``rodfall`` group.
"""

from __future__ import annotations

import signal
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any, TypeVar

import click

from ..sweep import CampaignSpec, SpecError, load_spec, presets

__all__ = ["analyze", "sweep"]


def _spec(source: str) -> CampaignSpec:
    try:
        return load_spec(source)
    except SpecError as exc:
        raise click.ClickException(str(exc)) from None


def _longer(campaign: CampaignSpec, T: float | None) -> CampaignSpec:
    """``campaign`` with ``--T`` (its runs' length) applied."""
    if T is None:
        return campaign
    from ..sweep.extend import with_T

    try:
        return with_T(campaign, T)
    except SpecError as exc:
        raise click.BadParameter(str(exc), param_hint="--T") from None


_T_HELP = ("Run length of every run instead of SPEC's T. Raised in a campaign directory "
           "whose runs are finished, it continues them from their ends (the same files as "
           "runs to the new T from scratch; where the files keep every sample, store_dt "
           "= sample_dt) instead of rerunning them; lowering it is refused.")


def _campaign(directory: str) -> Any:  # what load_campaign returns
    from ..sweep import load_campaign

    try:
        return load_campaign(directory)
    except (FileNotFoundError, ValueError) as exc:
        raise click.ClickException(str(exc)) from None


F = TypeVar("F", bound=Callable[..., Any])


def _select_options(func: F) -> F:
    """``--where`` (repeatable) and ``--shard``: part of a campaign (rodfall.sweep.select)."""
    func = click.option(
        "--shard", default=None, metavar="I/N",
        help="Only the I-th (1-based) of N interleaved parts of the selected runs, in the "
             "campaign's order (run k of the selection is in part k mod N + 1).")(func)
    return click.option(
        "--where", "where", multiple=True, metavar="EXPR",
        help="Only the runs whose condition has KEY=V[,V...], KEY>=V, KEY<=V, KEY>V or "
             "KEY<V (KEY: l, rho_l2, mu, T or another axis; numbers to a 1e-9 relative "
             "tolerance); repeatable, all must hold. Run ids and seeds do not change.")(func)


def _selection(where: tuple[str, ...], shard: str | None) -> Any:  # a Selection
    from ..sweep.select import Selection, SelectionError, parse_shard, parse_where

    try:
        clauses = tuple(parse_where(w) for w in where)
    except SelectionError as exc:
        raise click.BadParameter(str(exc), param_hint="--where") from None
    try:
        return Selection(clauses, None if shard is None else parse_shard(shard))
    except SelectionError as exc:
        raise click.BadParameter(str(exc), param_hint="--shard") from None


@click.group("sweep")
def sweep() -> None:
    """Parameter campaigns: a grid of (l, rho l^2, mu) x realizations, resumable.

    SPEC is a campaign TOML file or a preset name (see `rodfall sweep presets`).
    """


@sweep.command("presets")
def list_presets() -> None:
    """List the built-in campaigns."""
    for name in presets.NAMES:
        spec = load_spec(name)
        click.echo(f"{name:10s} {spec.n_runs:6d} runs  {spec.description}")


@sweep.command("show")
@click.argument("spec")
@click.option("--workers", "-j", type=click.IntRange(min=1), default=None,
              help="Workers for the wall-time estimate (default: CPUs here).")
@click.option("--T", "T", type=float, default=None, help=_T_HELP)
@click.option("--out", "-o", "out", type=click.Path(file_okay=False, path_type=Path),
              default=None, help="A campaign directory of SPEC: estimate what continuing "
                                 "its finished shorter runs costs (a raised T).")
@_select_options
def show(spec: str, workers: int | None, T: float | None, out: Path | None,
         where: tuple[str, ...], shard: str | None) -> None:
    """Print the run count, the grid, the cut conditions and CPU / disk estimates (of
    the selected part with --where / --shard); with --out, the cost of continuing its
    finished shorter runs."""
    from ..sweep import default_workers
    from ..sweep.extend import LowerTError
    from ..sweep.select import SelectionError
    from ..sweep.text import describe_continuation, describe_spec

    campaign = _longer(_spec(spec), T)
    n = workers or default_workers()
    try:
        click.echo(describe_spec(campaign, n, _selection(where, shard)))
        if out is not None:
            click.echo(describe_continuation(campaign, out, n, _selection(where, shard)))
    except (SelectionError, LowerTError) as exc:
        raise click.ClickException(str(exc)) from None


@sweep.command("run")
@click.argument("spec")
@click.option("--out", "-o", "out", required=True,
              type=click.Path(file_okay=False, path_type=Path),
              help="Campaign directory (created; rerun to resume).")
@click.option("--workers", "-j", type=click.IntRange(min=1), default=None,
              help="Local worker processes (default: CPUs here; 1 = in this process).")
@click.option("--scheduler", default=None, metavar="tcp://HOST:PORT|FILE",
              help="Run on an existing Dask distributed scheduler (its address or its "
                   "scheduler file) instead of a local pool; the workers must see --out "
                   "under the same path.")
@click.option("--progress/--no-progress", default=True, show_default=True,
              help="Progress bar: runs done, failed, ETA.")
@click.option("--redo-failed/--skip-failed", default=True, show_default=True,
              help="Rerun runs that failed in an earlier session.")
@click.option("--rerun-stale", is_flag=True,
              help="Redo finished runs made with another algorithm version (stale).")
@click.option("--keep-stale", is_flag=True,
              help="Keep stale runs as they are (recorded in the manifest).")
@click.option("--time-limit", default=None, metavar="DURATION",
              help="Start no run after this wall time (5400, 90m, 2h30m; a batch job's "
                   "limit less its longest run): the runs in flight finish, nothing is "
                   "lost, rerun to resume. SIGUSR1 does the same at once.")
@click.option("--replace-spec", is_flag=True,
              help="Run SPEC in an --out that holds a campaign of another name (refused "
                   "otherwise); the runs it shares are reused, the replaced spec recorded.")
@click.option("--lanes/--no-lanes", default=True, show_default=True,
              help="Run in batches whose contact steps 16 runs take at once (SIMD lanes): "
                   "the same run files in about half the CPU time where contacts dominate "
                   "(when every run is exact or verlet without friction; other campaigns "
                   "run one by one). Progress comes per batch; at --time-limit or SIGUSR1 "
                   "each worker's runs in hand (up to 16) finish first. --no-lanes: one "
                   "run per task.")
@click.option("--T", "T", type=float, default=None, help=_T_HELP)
@_select_options
def run(spec: str, out: Path, workers: int | None, scheduler: str | None, progress: bool,
        redo_failed: bool, rerun_stale: bool, keep_stale: bool,
        time_limit: str | None, replace_spec: bool, lanes: bool, T: float | None,
        where: tuple[str, ...], shard: str | None) -> None:
    """Run the missing runs of SPEC into --out; finished runs are skipped.

    Exits 0 when every run of the campaign is finished, 1 when some failed, 2 when
    finished runs are stale (made with another algorithm version than the installed
    one) and neither --rerun-stale nor --keep-stale is given (nothing is run then), 3
    when it stopped starting runs (--time-limit or SIGUSR1) with runs left (failed ones
    too: rerunning redoes them unless --skip-failed).
    Ctrl-C or SIGTERM stop at once: the runs in flight are discarded.
    With --where / --shard only that part is run (and counted for the exit status);
    parts run into the same --out, one after the other, make up the campaign.
    """
    from ..sweep import CampaignBusyError, CampaignMismatchError, StaleRunsError, run_campaign
    from ..sweep.control import stop_signals
    from ..sweep.execute import CampaignInterrupted, SchedulerError, parse_duration

    if rerun_stale and keep_stale:
        raise click.UsageError("give --rerun-stale or --keep-stale, not both")
    try:
        limit = None if time_limit is None else parse_duration(time_limit)
    except ValueError as exc:
        raise click.BadParameter(str(exc), param_hint="--time-limit") from None
    campaign = _longer(_spec(spec), T)
    select = _selection(where, shard)
    stale = "rerun" if rerun_stale else ("keep" if keep_stale else "refuse")
    try:
        with stop_signals() as stop_starting:
            report = run_campaign(campaign, out, workers=workers, scheduler=scheduler,
                                  progress=progress, redo_failed=redo_failed, stale=stale,
                                  time_limit=limit, stop_starting=stop_starting,
                                  replace_spec=replace_spec, lanes=lanes, select=select)
    except StaleRunsError as exc:
        click.echo(f"Error: {exc}", err=True)
        sys.exit(2)
    except CampaignMismatchError as exc:
        raise click.ClickException(str(CampaignMismatchError(
            exc.out, exc.held, exc.wanted, remedy="--replace-spec"))) from None
    except (CampaignBusyError, SchedulerError, ValueError) as exc:
        raise click.ClickException(str(exc)) from None
    except CampaignInterrupted as exc:
        exit_interrupted(exc)
    except OSError as exc:  # the directory cannot be created, locked or written
        raise click.ClickException(f"cannot use {out} as a campaign directory: "
                                   f"{exc}") from None
    sys.exit(report_run(report))


def exit_interrupted(exc: Any) -> None:
    """Say where an interrupted campaign is (a ``CampaignInterrupted``) and exit 130
    (Ctrl-C) or 143 (SIGTERM)."""
    from ..sweep.control import Terminated

    r = exc.report
    name = "terminated" if isinstance(exc.__cause__, Terminated) else "interrupted"
    click.echo(f"\n{r.out}: {name}: {r.progress_line()}; every finished run is kept: "
               f"rerun the same command to resume", err=True)
    sys.exit(128 + (signal.SIGTERM if name == "terminated" else signal.SIGINT))


def report_run(report: Any) -> int:
    """Print what a ``CampaignReport`` says; returns ``sweep run``'s exit status."""
    if report.n_stale_rerun or report.n_stale_kept:
        click.echo(f"note: stale runs: {report.n_stale_rerun} redone, {report.n_stale_kept} "
                   f"kept", err=True)
    if report.n_continued:
        click.echo(f"note: {report.n_continued} run(s) continued from finished shorter runs "
                   f"(a raised T; their shorter files replaced by the longer)", err=True)
    if report.spec_changed:
        click.echo(f"note: {report.out} held another campaign spec (kept in the manifest's "
                   f"spec_history); its finished runs that this spec shares were reused, the "
                   f"others are kept and ignored", err=True)
    if report.manifest_error:
        click.echo(f"manifest not updated ({report.manifest_error})", err=True)
    if report.stopped:
        click.echo(f"Error: {report.stopped}: {report.progress_line()}; free space or "
                   f"make the directory writable, then rerun to resume", err=True)
        return 1
    if report.summary_error:
        click.echo(f"summary not rebuilt ({report.summary_error}); "
                   f"see `rodfall analyze {report.out}`", err=True)
    click.echo(f"{report.out}: {report.n_done} run, {report.n_skipped} already done, "
               f"{report.n_failed} failed, of {report.n_planned} "
               f"({report.wall_seconds:.1f} s)")
    if report.n_failed:
        click.echo("failed runs are listed by `rodfall sweep status DIR -v`", err=True)
    if report.paused:  # before the failures: the rerun that resumes redoes them too
        click.echo(f"{report.out}: {report.paused}: the runs in flight finished, "
                   f"{report.n_left} left; rerun the same command to resume", err=True)
        return 3
    if report.n_failed:
        return 1
    if not report.complete:  # e.g. runs a Dask scheduler lost without failing them
        click.echo(f"{report.out}: incomplete: {report.n_left} runs not done; rerun the "
                   f"same command", err=True)
        return 1
    return 0


@sweep.command("export")
@click.argument("sources", nargs=-1, required=True, metavar="SOURCE... OUT.h5")
@click.option("--trajectories", "-t", type=click.IntRange(min=0), default=0, show_default=True,
              help="Also keep the first N stored trajectories of every condition.")
@click.option("--full-records", is_flag=True,
              help="Keep every record's vbar_y exactly (else thinned outside Fig. 2's "
                   "conditions: a few MB instead of ~100 MB for the paper grid).")
@click.option("--name", default=None, help="Campaign name of the export [default: the "
                                            "parts' names joined by +].")
@click.option("--complete-only", is_flag=True,
              help="Only the conditions whose every run is done (a campaign still "
                   "running); the others' runs are listed as not done.")
@click.option("--force", is_flag=True, help="Overwrite OUT.h5 if it exists.")
@_select_options
def export(sources: tuple[str, ...], trajectories: int, full_records: bool,
           name: str | None, complete_only: bool, force: bool,
           where: tuple[str, ...], shard: str | None) -> None:
    """Write campaign directories (or exports) SOURCE... into one compact file OUT.h5.

    The file holds the manifests with provenance, the summary table, every run's record
    and the trajectories the figures draw; `rodfall figure N OUT.h5` and
    `load_campaign("OUT.h5")` read it as they read the directory. Several sources (the
    parts of one grid, e.g. campaigns/paper-exact-*.toml, or the directories that parts
    of one campaign run with --where / --shard went into) are combined into one file;
    a source holding part of its campaign is named, with the part it holds. With
    --where / --shard only that part of each source is exported.
    """
    from ..figures import export_needs
    from ..sweep.export import export_campaign
    from ..sweep.text import human_bytes

    if len(sources) < 2:
        raise click.UsageError("give the campaign(s) to export and the output file")
    *inputs, out = sources
    if not out.endswith((".h5", ".hdf5")):
        raise click.BadParameter(f"{out}: the output must be an .h5 file (the last argument)",
                                 param_hint="OUT.h5")
    for src in inputs:
        if not Path(src).exists():
            raise click.BadParameter(f"{src}: no such campaign directory or export",
                                     param_hint="SOURCE")
        if Path(src).resolve() == Path(out).resolve():
            raise click.BadParameter(f"{out} is also a source", param_hint="OUT.h5")
    if len({Path(src).resolve() for src in inputs}) < len(inputs):
        raise click.BadParameter("a source is given twice", param_hint="SOURCE")
    if Path(out).exists() and not force:
        raise click.ClickException(f"{out} exists; give --force to overwrite it")
    try:
        report = export_campaign(inputs, out, trajectories=trajectories,
                                 complete_only=complete_only,
                                 full_records=full_records, name=name,
                                 select=_selection(where, shard), needs=export_needs)
    except (FileNotFoundError, ValueError, OSError) as exc:
        raise click.ClickException(str(exc)) from None
    for note in report.notes:
        click.echo(f"note: {note}", err=True)
    click.echo(f"wrote {report.path}: {human_bytes(report.bytes)}, {report.parts} part(s), "
               f"{report.records} records of {report.runs} planned runs in "
               f"{report.conditions} conditions, {report.trajectories} trajectories"
               + (f", {report.thinned} records with vbar_y thinned" if report.thinned else "")
               + f", {report.ends} run ends to continue from (rodfall resume)"
               + (f"; {report.left_out} incomplete condition(s) left out" if complete_only
                  else ""))


@sweep.command("rest")
@click.argument("spec")
@click.argument("sources", nargs=-1, required=True, metavar="SOURCE... OUT.toml")
@click.option("--name", default=None, help="Campaign name of the rest [default: SPEC's "
                                            "name + -rest].")
@click.option("--force", is_flag=True, help="Overwrite OUT.toml if it exists.")
def rest(spec: str, sources: tuple[str, ...], name: str | None, force: bool) -> None:
    """Write the conditions of SPEC that no SOURCE holds complete as a campaign OUT.toml.

    SOURCEs are campaign directories or exports (`rodfall sweep export --complete-only`)
    with runs of SPEC. The rest has SPEC's seeds and run files, so running it on a fresh
    machine and exporting it with the sources gives SPEC's whole campaign, no run done
    twice. A condition is complete only when one source holds all its runs done with the
    installed algorithm.
    """
    from ..sweep.rest import rest_spec, spec_toml

    if len(sources) < 2:
        raise click.UsageError("give the source(s) and the output file")
    *inputs, out = sources
    if not out.endswith(".toml"):
        raise click.BadParameter(f"{out}: the output must be a .toml file (the last "
                                 f"argument)", param_hint="OUT.toml")
    if Path(out).exists() and not force:
        raise click.ClickException(f"{out} exists; give --force to overwrite it")
    whole = _spec(spec)
    campaigns = [_campaign(src) for src in inputs]
    try:
        report = rest_spec(whole, campaigns, name=name)
    except SpecError as exc:
        raise click.ClickException(str(exc)) from None
    if report.spec is None:
        click.echo(f"nothing left: all {report.complete} conditions of {spec} are complete "
                   f"in the sources; {out} not written")
        return
    try:
        text = spec_toml(report.spec)
    except ValueError as exc:
        raise click.ClickException(str(exc)) from None
    Path(out).write_text(text, encoding="utf-8")
    click.echo(f"wrote {out}: {report.rest} condition(s), {report.runs} runs left "
               f"({report.complete} of {report.complete + report.rest} complete in the "
               f"sources)")


@sweep.command("status")
@click.argument("directory", type=click.Path(exists=True))
@click.option("--verbose", "-v", is_flag=True, help="Show the tracebacks of failed runs.")
@click.option("--missing", "list_missing", is_flag=True, help="List the missing runs.")
@click.option("--workers", "-j", type=click.IntRange(min=1), default=None,
              help="Workers for the wall time left (default: CPUs here).")
@_select_options
def status(directory: str, verbose: bool, list_missing: bool, workers: int | None,
           where: tuple[str, ...], shard: str | None) -> None:
    """List done / failed / missing / stale runs of a campaign directory (or export), and
    the time the done runs took and the missing ones should take (of the selected part
    with --where / --shard)."""
    from ..sweep import default_workers
    from ..sweep.select import SelectionError
    from ..sweep.text import describe_status

    try:
        campaign = _campaign(directory).select(_selection(where, shard))
    except SelectionError as exc:
        raise click.ClickException(str(exc)) from None
    click.echo(describe_status(campaign, verbose=verbose,
                               list_missing=list_missing, workers=workers or default_workers()))


@click.command("analyze")
@click.argument("directory", type=click.Path(file_okay=False, exists=True))
def analyze(directory: str) -> None:
    """Rebuild DIRECTORY/summary.csv and summary.parquet from the run files."""
    from ..sweep import write_summary

    for note in _campaign(directory).stale_note():
        click.echo(f"note: {note}", err=True)
    table = write_summary(directory)
    click.echo(f"{directory}: summary of {len(table)} conditions -> summary.csv, "
               f"summary.parquet")
    if len(table):
        from ..sweep import SUMMARY_COLUMNS

        axes = [k for k in table.columns if k not in SUMMARY_COLUMNS]  # the other axes
        cols = ["l", "rho_l2", "mu", *axes, "n_runs", "n_trapped", "plateau_speed",
                "tau_rot", "y_trap_mean"]
        click.echo(table[cols].to_string(index=False, float_format=lambda x: f"{x:.4g}"))
