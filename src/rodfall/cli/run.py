"""``rodfall run``: one simulation from the command line (parses and hands off)."""

from __future__ import annotations

import dataclasses
import math
import os
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import click

from ..methods import Method
from ..params import ParameterError, Params, check_run_size


def check_writable(out: str) -> None:
    """Refuse an output path that cannot be written, before simulating (a probe file)."""
    path = Path(out)
    if path.is_dir():
        raise click.BadParameter(f"{out} is a directory", param_hint="--out")
    if path.suffix not in (".h5", ".hdf5"):
        raise click.BadParameter(f"{out}: the trajectory is HDF5, give an .h5 file",
                                 param_hint="--out")
    probe = path.with_name(f".{path.name}.probe{os.getpid()}")
    try:
        probe.open("w").close()
    except OSError as err:
        raise click.BadParameter(f"{out}: cannot write there ({err.strerror or err})",
                                 param_hint="--out") from None
    probe.unlink(missing_ok=True)


def _params_options(fn: Callable[..., Any]) -> Callable[..., Any]:
    """One ``--option`` per Params field (``rho_l2`` becomes ``--rho-l2``)."""
    for f in reversed(dataclasses.fields(Params)):
        name = "--" + f.name.replace("_", "-")
        if f.type in ("bool",) or isinstance(f.default, bool):
            fn = click.option(name, is_flag=True, default=False,
                              help=f"Params.{f.name} (flag).")(fn)
        elif f.name in ("l", "rho_l2"):
            fn = click.option(name, f.name, type=float, required=True,
                              help=f"Params.{f.name} (required).")(fn)
        else:
            fn = click.option(name, f.name, type=float, default=None,
                              help=f"Params.{f.name} (default {f.default}).")(fn)
    return fn


__all__ = ["run"]


@click.command("run")
@_params_options
@click.option("--seed", type=click.IntRange(0, 2**63 - 1), default=None,
              help="Run seed, 0 <= seed < 2^63 (random if omitted).")
@click.option("--sample-dt", type=float, default=0.01, show_default=True)
@click.option("--method", type=click.Choice(["exact", "verlet", "fast"]), default="exact",
              show_default=True)
@click.option("--out", type=click.Path(dir_okay=False), default=None,
              help="Write the trajectory to this HDF5 file.")
@click.option("--force", is_flag=True, help="Overwrite --out if it exists.")
@click.option("--checkpoint-every", type=float, default=300.0, show_default=True,
              help="With --out: wall seconds between checkpoints (the run so far, written "
                   "to --out; after a kill `rodfall resume OUT` finishes it). inf: none.")
@click.option("--quiet", is_flag=True, help="No progress bar.")
def run(seed: int | None, sample_dt: float, method: Method, out: str | None, force: bool,
        checkpoint_every: float, quiet: bool, **fields: Any) -> None:
    """Simulate one rod and print a summary."""
    from ..engine import SimulationError, simulate

    given = {k: v for k, v in fields.items() if v is not None and v is not False}
    try:
        params = Params(**given)
        check_run_size(params, params.run_time, sample_dt)
    except ParameterError as err:  # name the flags, not the Params fields
        raise click.ClickException(str(err).replace("force_dt=True", "--force-dt").replace(
            "allow_dense=True", "--allow-dense")) from None
    if out:
        if Path(out).exists() and not force:
            raise click.ClickException(f"--out {out} exists; give --force to overwrite it")
        check_writable(out)
    try:
        saving = bool(out) and checkpoint_every != float("inf")
        traj = simulate(params, seed=seed, sample_dt=sample_dt, method=method,
                        progress=not quiet, checkpoint=out if saving else None,
                        checkpoint_every=checkpoint_every if saving else 0.0)
    except (ParameterError, SimulationError) as err:
        raise click.ClickException(str(err)) from None
    except OSError as err:  # writing a checkpoint
        raise click.ClickException(f"--out {out}: cannot write: {err}") from None
    s = traj.summary()
    click.echo(f"l = {params.l:g}, rho l^2 = {params.rho_l2:g}, seed = {traj.seed}, "
               f"method = {method}")
    click.echo(f"  simulated time       {s['t_end']:.6g}")
    click.echo(f"  fall distance        {s['fall_distance']:.6g}")
    click.echo(f"  mean descent speed   {s['mean_descent_speed']:.6g}")
    trap = f"yes, at t = {traj.t_trap:.6g}" if traj.trapped else "no"
    click.echo(f"  trapped              {trap}")
    total = s["steps_integrated"] + s["steps_jumped"]
    click.echo(f"  steps integrated     {s['steps_integrated']:,} of {total:,} "
               f"({100 * s['integrated_fraction']:.3g}%), jumped {s['steps_jumped']:,}")
    click.echo(f"  contact episodes     {traj.stats['contact_episodes']:,}")
    click.echo(f"  wall time            {s['wall_seconds']:.3g} s")
    if out:
        try:
            click.echo(f"  written              {out if saving else traj.save(out)}")
        except OSError as err:
            raise click.ClickException(f"--out {out}: cannot write: {err}") from None
    if not math.isfinite(s["fall_distance"]):
        sys.exit(1)
