"""``rodfall reproduce``: every campaign the paper's figures need, Figs. 1-6, the claims.

It only parses and hands off to :mod:`rodfall.reproduce`.
"""

from __future__ import annotations

import sys
from pathlib import Path

import click

__all__ = ["reproduce"]


def _pairs(values: tuple[str, ...], option: str) -> dict[str, str]:
    out = {}
    for value in values:
        key, sep, path = value.partition("=")
        if not sep or not key or not path:
            raise click.BadParameter(f"{value!r}: use ROLE=PATH", param_hint=option)
        out[key.strip()] = path.strip()
    return out


def _only(value: str | None) -> list[int] | None:
    if not value:
        return None
    try:
        return [int(v) for v in value.replace(" ", "").split(",") if v]
    except ValueError:
        raise click.BadParameter(f"{value!r}: figure numbers separated by commas, e.g. 2,3",
                                 param_hint="--only") from None


@click.command("reproduce", short_help="Run the paper's campaigns; draw Figs. 1-6; "
                                       "measure its claims.")
@click.option("--out", "-o", required=True, type=click.Path(file_okay=False, path_type=Path),
              help="Output directory: campaigns/, figures/, claims.md, claims.json "
                   "(rerun to resume).")
@click.option("--only", default=None, metavar="N,N,...",
              help="Only these figures (e.g. 2,3) and the campaigns they need.")
@click.option("--fast/--exact", default=False, show_default=True,
              help="The fast method wherever it is validated: paper-fast for Figs. 3-5, "
                   "friction-fast for Fig. 6 where that preset exists; Fig. 2 stays exact.")
@click.option("--dry-run", is_flag=True, help="Print the plan and the cost estimate only.")
@click.option("--from", "sources", multiple=True, metavar="ROLE=PATH",
              help="Use an existing campaign directory or export (.h5) for a role "
                   "(fig2, paper, friction) instead of running it; repeatable.")
@click.option("--spec", "specs", multiple=True, metavar="ROLE=SPEC",
              help="Run this campaign file or preset for a role instead of its preset "
                   "(e.g. a smaller try-out); repeatable.")
@click.option("--compare", multiple=True, metavar="LABEL=PATH",
              help="Also measure the claims on this campaign directory or export, in a "
                   "column of its own (e.g. fast=campaigns/paper-fast); repeatable.")
@click.option("--workers", "-j", type=click.IntRange(min=1), default=None,
              help="Local worker processes [default: the CPUs available].")
@click.option("--format", "fmt", type=click.Choice(["pdf", "png", "svg"]), default="pdf",
              show_default=True, help="Figure format.")
@click.option("--progress/--no-progress", default=True, show_default=True)
@click.option("--lanes/--no-lanes", default=True, show_default=True,
              help="Run the exact campaigns in batches whose contact steps 16 runs take at "
                   "once (as `rodfall sweep run`): the same run files in about half the "
                   "CPU time; --no-lanes: one run per task.")
def reproduce(out: Path, only: str | None, fast: bool, dry_run: bool, sources: tuple[str, ...],
              specs: tuple[str, ...], compare: tuple[str, ...], workers: int | None, fmt: str,
              progress: bool, lanes: bool) -> None:
    """Reproduce the paper into --out: run (resume) the campaigns its figures need,
    draw Figs. 1-6 into OUT/figures/, and write OUT/claims.md and OUT/claims.json (each
    claim of the paper against the value measured, with its standard error).

    Campaigns: 'fig2' (Figs. 1, 2), 'paper' (Figs. 3-5; exact method, the paper's model;
    --fast: 'paper-fast') and 'friction' (Fig. 6; --fast: 'friction-fast'). The cost
    estimate is printed first; --dry-run stops there. Exits 1 when runs failed, 2 over
    stale runs (see `rodfall sweep status`).
    """
    import matplotlib

    matplotlib.use("Agg")
    from .. import reproduce as rep
    from ..sweep import (
        CampaignBusyError,
        CampaignInterrupted,
        SpecError,
        StaleRunsError,
        default_workers,
    )
    from ..sweep.control import stop_signals
    from .sweep import exit_interrupted

    for path in _pairs(sources, "--from").values():
        if not Path(path).exists():
            raise click.BadParameter(f"{path}: no such campaign directory or export",
                                     param_hint="--from")
    compared = _pairs(compare, "--compare")
    for path in compared.values():
        if not Path(path).exists():
            raise click.BadParameter(f"{path}: no such campaign directory or export",
                                     param_hint="--compare")
    try:
        steps = rep.plan(out, _only(only), fast, _pairs(sources, "--from"),
                         _pairs(specs, "--spec"))
    except (ValueError, SpecError) as exc:
        raise click.ClickException(str(exc)) from None
    n_workers = workers or default_workers()
    for line in rep.estimate_lines(steps, n_workers):
        click.echo(line)
    if dry_run:
        return
    try:
        with stop_signals() as stop_starting:
            reports = rep.run_steps(steps, workers=n_workers, progress=progress,
                                    log=click.echo, lanes=lanes, stop_starting=stop_starting)
    except StaleRunsError as exc:
        click.echo(f"Error: {exc}\n(redo them with `rodfall sweep run SPEC --out DIR "
                   f"--rerun-stale`, or keep them with --keep-stale)", err=True)
        sys.exit(2)
    except (CampaignBusyError, ValueError) as exc:
        raise click.ClickException(str(exc)) from None
    except CampaignInterrupted as exc:
        exit_interrupted(exc)
    try:
        rep.open_campaigns(steps)
        compared_campaigns = rep.open_compared(compared)
    except (FileNotFoundError, ValueError) as exc:
        raise click.ClickException(str(exc)) from None
    rep.draw_figures(steps, out / "figures", fmt, log=click.echo)
    if any(s.role in ("paper", "friction") for s in steps) or compared:
        md, js = rep.write_claims(out, rep.measure_claims(steps, compared_campaigns))
        click.echo(f"wrote {md} and {js}")
    if any(r.n_failed for r in reports):
        click.echo("some runs failed: `rodfall sweep status DIR -v` lists them", err=True)
        sys.exit(1)
