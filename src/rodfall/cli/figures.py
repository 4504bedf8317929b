"""Command line for the figures: ``rodfall figure``, ``rodfall demo``, ``rodfall animate``.

The commands only parse and hand off: campaigns run through :mod:`rodfall.sweep`,
figures are drawn by :mod:`rodfall.figures`. :mod:`rodfall.cli` mounts them on its group.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any, cast

import click

if TYPE_CHECKING:  # the commands import the sweep when they run
    pass

__all__ = ["animate", "demo", "figure"]



def _agg() -> None:
    import matplotlib

    matplotlib.use("Agg")


def _open_campaign(directory: str) -> Any:  # what load_campaign returns
    from ..sweep import load_campaign

    try:
        return load_campaign(directory)
    except FileNotFoundError as exc:
        raise click.ClickException(
            f"{exc}. Run a campaign into it first (`rodfall sweep run SPEC --out "
            f"{directory}`; `rodfall figure --help` names each figure's preset).") from None
    except ValueError as exc:
        raise click.ClickException(str(exc)) from None


def _provenance_line(prov: dict[str, Any]) -> str:
    """The figure's provenance (what its metadata holds) in one line."""
    versions = ", ".join(f"{m} v{v}" for m, v in prov["algorithm_versions"].items())
    return (f"{prov['source']}: {prov['runs']} runs, {prov['conditions']} conditions, "
            f"algorithms {versions or '-'}, rodfall {prov['rodfall_version']}"
            + (f", {prov['stale']} stale" if prov.get("stale") else ""))


def _echo_notes(notes: list[str]) -> None:
    for note in notes:
        click.echo(f"note: {note}", err=True)


# not click.ParamType[int | str]: the generic ParamType is newer than click 8.1
class _FigureName(click.ParamType):  # type: ignore[type-arg]
    """A paper figure number 1-6, or the name of a figure beyond the paper."""

    name = "figure"
    names = ("needle-gas",)

    def convert(self, value: Any, param: click.Parameter | None,
                ctx: click.Context | None) -> int | str:
        if isinstance(value, int) or str(value) in self.names:
            return cast("int | str", value)
        try:
            number = int(value)
        except ValueError:
            number = 0
        if 1 <= number <= 6:
            return number
        self.fail(f"{value!r} is not a figure: 1-6 or {', '.join(self.names)}", param, ctx)


@click.command("figure", short_help="Draw paper figure N (1-6, needle-gas) from a campaign.")
@click.argument("number", type=_FigureName(), metavar="N")
@click.argument("directory", type=click.Path(exists=True), metavar="DIR|EXPORT.h5")
@click.option("--out", "-o", type=click.Path(dir_okay=False), default=None,
              help="Output file, .pdf, .png or .svg [default: DIR/figures/figN.pdf, or "
                   "EXPORT-figures/figN.pdf beside an export].")
@click.option("--where", "where", multiple=True, metavar="AXIS=VALUE",
              help="Draw the conditions with this value of a campaign axis (repeatable), "
                   "e.g. --where eps=0.9: needed when the campaign varies an axis the "
                   "figure does not plot.")
def figure(number: int | str, directory: str, out: str | None, where: tuple[str, ...]) -> None:
    """Draw paper figure N (1-6) from the campaign in DIR (or an export of it).

    Fig. 1 needs any stored run; Fig. 2 the 'fig2' preset (or the demo); Figs. 3-5 the
    'paper' preset; Fig. 6 the 'friction' preset. N = needle-gas draws D_cm and D_rot
    without gravity from the 'needle-gas' preset. With part of the data the figure is
    drawn from what exists and a note names what is missing; with none the command
    fails and says which conditions and preset it needs.
    """
    _agg()
    from .. import figures

    src = Path(directory)
    folder = src / "figures" if src.is_dir() else src.with_name(f"{src.stem}-figures")
    stem = f"fig{number}" if isinstance(number, int) else str(number)
    path = Path(out) if out else folder / f"{stem}.pdf"
    if path.suffix.lower().lstrip(".") not in figures.FORMATS:
        raise click.BadParameter(f"{path.name}: use a .pdf, .png or .svg file",
                                 param_hint="--out")
    campaign = _open_campaign(directory)
    try:
        fig, notes = figures.render(number, campaign, where=_where(where))
    except (figures.MissingDataError, figures.data.AxisMixError) as exc:
        raise click.ClickException(str(exc)) from None
    _echo_notes(notes)
    prov = campaign.provenance()
    figures.save_figure(fig, path, provenance=prov, notes=notes)
    click.echo(f"wrote {path}")
    click.echo(f"provenance: {_provenance_line(prov)}")


def _where(options: tuple[str, ...]) -> dict[str, float | str]:
    """``("eps=0.9", "method=fast")`` -> ``{"eps": 0.9, "method": "fast"}``."""
    out: dict[str, float | str] = {}
    for option in options:
        key, sep, value = option.partition("=")
        if not sep or not key.strip() or not value.strip():
            raise click.BadParameter(f"{option!r}: use AXIS=VALUE, e.g. eps=0.9",
                                     param_hint="--where")
        try:
            out[key.strip()] = float(value)
        except ValueError:
            out[key.strip()] = value.strip()
    return out


@click.command("demo", short_help="Run the demo campaign; draw Figure 2 and a speed panel.")
@click.option("--out", "-o", type=click.Path(file_okay=False), default="rodfall-demo",
              show_default=True, help="Campaign directory (reused: finished runs are kept).")
@click.option("--workers", "-j", type=click.IntRange(min=1), default=None,
              help="Local worker processes [default: the CPUs available].")
@click.option("--format", "fmt", type=click.Choice(["png", "pdf", "svg"]), default="png",
              show_default=True)
@click.option("--realizations", type=int, default=None, hidden=True)
@click.option("--T", "T", type=float, default=None, hidden=True)
@click.option("--quiet", is_flag=True, help="No progress bar.")
def demo(out: str, workers: int | None, fmt: str, realizations: int | None,
         T: float | None, quiet: bool) -> None:
    """Run the 'demo' campaign and draw Fig. 2 and a speed-vs-density panel from it.

    The demo is Fig. 2's conditions (l/d = 30, 300 at rho l^2 = 0.1, 0.7, 5, 30) with
    16 realizations of T = 200 (128 runs): about a minute of runs on 2 cores. DIR is an
    ordinary campaign directory: `rodfall figure 2 DIR` and `rodfall figure 3 DIR` redraw
    from it.
    """
    _agg()
    from ..demo import demo_spec, run_demo
    from ..figures import MissingDataError
    from ..sweep import CampaignMismatchError

    spec = demo_spec(realizations, T)
    length = "the paper's T" if spec.T is None else f"T = {spec.T:g}"
    click.echo(f"demo: {spec.n_runs} runs ({len(spec.conditions())} conditions x "
               f"{spec.realizations} realizations, {length}) into {out}")
    try:
        result = run_demo(out, spec=spec, workers=workers, progress=not quiet, fmt=fmt)
    except CampaignMismatchError as exc:
        raise click.ClickException(f"{exc.out} holds the campaign {exc.held!r}, not the "
                                   f"demo: give the demo another --out") from None
    except MissingDataError as exc:
        raise click.ClickException(str(exc)) from None
    report = result.report
    if report.n_stale_rerun:
        click.echo(f"note: {report.n_stale_rerun} run(s) of an older algorithm version "
                   f"redone", err=True)
    if report.n_failed:
        click.echo(f"warning: {report.n_failed} run(s) failed; see {out}/failed/", err=True)
    _echo_notes(result.notes)
    click.echo(f"demo done in {result.wall_seconds:.0f} s ({report.n_done} runs simulated, "
               f"{report.n_skipped} already there)")
    for path in result.written:
        click.echo(f"wrote {path}")
    click.echo(f"redraw with: rodfall figure 2 {out} --out fig2.pdf; "
               f"rodfall figure 3 {out} --out fig3.pdf")


@click.command("animate", short_help="Animate one run file (MP4, or GIF without ffmpeg).")
@click.argument("run", type=click.Path(exists=True, dir_okay=False), metavar="RUN.h5")
@click.option("--out", "-o", type=click.Path(dir_okay=False), required=True,
              help="Output .mp4 (needs ffmpeg; else a .gif is written) or .gif.")
@click.option("--fps", type=click.IntRange(1, 120), default=25, show_default=True)
@click.option("--frames", "max_frames", type=click.IntRange(1), default=300,
              show_default=True, help="Most frames, evenly spaced in time.")
@click.option("--t-max", type=click.FloatRange(min=0.0, min_open=True), default=None,
              help="Last time shown [default: the end].")
def animate(run: str, out: str, fps: int, max_frames: int, t_max: float | None) -> None:
    """Animate one run file: the rod and the obstacles around it, with the time shown.

    The obstacles are regenerated from the run's parameters and seed.
    """
    _agg()
    from ..figures.animation import animate as write_animation
    from ..figures.animation import resolve_output
    from ..trajectory import Trajectory

    try:
        resolve_output(out)
    except ValueError as exc:
        raise click.BadParameter(str(exc), param_hint="--out") from None
    try:
        trajectory = Trajectory.load(run)
    except (OSError, ValueError, KeyError) as exc:  # the message names the file
        raise click.ClickException(f"cannot animate: {exc}") from None
    if trajectory.seed is None:
        raise click.ClickException(f"{run} has no seed (its obstacles were supplied), so "
                                   f"they cannot be regenerated for the animation")
    path, note = write_animation(trajectory, out, fps=fps, max_frames=max_frames, t_max=t_max)
    if note:
        click.echo(f"note: {note}", err=True)
    click.echo(f"wrote {path}")
