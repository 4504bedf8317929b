"""``rodfall resume``: continue a run file to a longer T (parses and hands off)."""

from __future__ import annotations

from pathlib import Path

import click

from .run import check_writable

__all__ = ["resume"]


@click.command("resume")
@click.argument("run_file", type=click.Path(exists=True, dir_okay=False))
@click.option("--T", "T", type=float, default=None,
              help="The new end (not shorter than the run's); a periodic checkpoint's "
                   "file of a run still going goes on to its own T if omitted.")
@click.option("--out", type=click.Path(dir_okay=False), default=None,
              help="Write the continued run here (default: RUN_FILE itself, replaced "
                   "atomically).")
@click.option("--obstacles", "obstacles_file", type=click.Path(exists=True, dir_okay=False),
              default=None, help="The run's own obstacles (.npy, shape (N, 2)), for a run "
                                 "on obstacles that were given.")
@click.option("--checkpoint-every", type=float, default=300.0, show_default=True,
              help="Wall seconds between checkpoints written to the output while it "
                   "runs (inf: none).")
@click.option("--run-id", default=None,
              help="With a campaign export (rodfall sweep export) as RUN_FILE: the run to "
                   "continue from the end the export keeps (give --out).")
@click.option("--quiet", is_flag=True, help="No progress bar.")
def resume(run_file: str, T: float | None, out: str | None, obstacles_file: str | None,
           checkpoint_every: float, run_id: str | None, quiet: bool) -> None:
    """Continue RUN_FILE to T: the same file as one run to T from the start.

    RUN_FILE may be a campaign export, with --run-id and --out: the run is continued from
    the end the export keeps (its samples before that end are NaN in OUT)."""
    import numpy as np

    from ..engine import SimulationError
    from ..params import ParameterError
    from ..resume import ResumeError, exported_run, is_export, load_run
    from ..resume import resume as _resume

    export = is_export(run_file)
    if export and (run_id is None or out is None):
        raise click.UsageError(f"{run_file} is a campaign export: give --run-id (which run) "
                               f"and --out (where to write it)")
    if run_id is not None and not export:
        raise click.UsageError(f"--run-id goes with a campaign export; {run_file} is not one")
    try:
        traj = exported_run(run_file, str(run_id)) if export else load_run(run_file)
    except (ValueError, OSError) as err:  # ResumeError is a ValueError
        raise click.ClickException(str(err)) from None
    if T is None:
        if not traj.partial:
            raise click.UsageError("give --T: the run is complete (it ran to T = "
                                   f"{traj.t_end:g})")
        T = traj.checkpoint.T  # type: ignore[union-attr]
    out = out or run_file
    check_writable(out)
    obstacles = np.load(obstacles_file) if obstacles_file else None
    saving = checkpoint_every != float("inf")
    try:
        result = _resume(traj, T, obstacles, progress=not quiet,
                         checkpoint=out if saving else None,
                         checkpoint_every=checkpoint_every if saving else 0.0)
    except (ResumeError, ParameterError, SimulationError) as err:
        raise click.ClickException(f"{run_file}{':' + str(run_id) if export else ''}: {err}") \
            from None
    if not saving:
        result.save(out)
    outcome = f"trapped at t = {result.t_trap:.6g}" if result.trapped else \
        f"ran to t = {result.t_end:.6g}"
    name = f"{run_file}:{run_id}" if export else run_file
    click.echo(f"{name}: from t = {traj.t_end:.6g}, {outcome}; written {Path(out)}")
