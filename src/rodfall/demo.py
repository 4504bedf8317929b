"""The demo: a small campaign and two panels drawn from it (``rodfall demo``).

The demo is Fig. 2's conditions (l/d = 30, 300 at rho l^2 = 0.1, 0.7, 5, 30) with 16
realizations of T = 200 (the ``demo`` preset), run like any campaign through
:func:`rodfall.reproduce.run_steps` (so with lanes, resumable, into an ordinary campaign
directory), and drawn into ``DIR/figures``: Fig. 2 and a speed-vs-density panel.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

__all__ = ["DEMO_FIGURES", "DemoResult", "demo_spec", "run_demo"]

#: Output files of the demo, inside ``DIR/figures``.
DEMO_FIGURES = ("fig2", "speed")


@dataclass
class DemoResult:
    """What :func:`run_demo` did: the campaign's report, the figures written, the notes
    on them, the wall seconds."""

    report: Any
    written: list[Path] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    wall_seconds: float = 0.0


def demo_spec(realizations: int | None = None, T: float | None = None) -> Any:
    """The ``demo`` preset, with another realization count or ``T`` if given."""
    from .sweep import CampaignSpec, load_spec

    spec = load_spec("demo")
    if realizations is None and T is None:
        return spec
    data = spec.to_dict()
    if realizations is not None:
        data["realizations"] = realizations
    if T is not None:
        data["T"] = T
    return CampaignSpec.from_dict(data)


def run_demo(out: str | Path, *, spec: Any = None, workers: int | None = None,
             progress: bool = True, fmt: str = "png",
             log: Callable[[str], None] = print) -> DemoResult:
    """Run (resume) the demo campaign ``spec`` (default :func:`demo_spec`) into ``out`` and
    draw its two figures. Runs of an older algorithm version are redone, not refused;
    ``CampaignMismatchError`` when ``out`` holds another campaign; a figure with no data
    raises :class:`rodfall.figures.MissingDataError`."""
    from .reproduce import Step, run_steps
    from .sweep import load_campaign

    start = time.perf_counter()
    spec = demo_spec() if spec is None else spec
    step = Step("demo", Path(out), spec, figures=(2, 3))
    (report,) = run_steps([step], workers=workers, progress=progress, stale="rerun",
                          log=lambda _: None)
    result = DemoResult(report)
    draw_demo(load_campaign(out), Path(out) / "figures", fmt, result)
    result.wall_seconds = time.perf_counter() - start
    return result


def draw_demo(campaign: Any, folder: Path, fmt: str, result: DemoResult) -> None:
    """Fig. 2 and the speed panel of the demo campaign into ``folder``."""
    from . import figures
    from .figures import fig2_dynamics, fig3_speed
    from .sweep import load_spec

    unfinished = figures.data.unfinished_note(campaign)
    prov = campaign.provenance()
    fig, notes = fig2_dynamics.from_campaign(campaign)
    result.notes += notes + unfinished
    result.written.append(figures.save_figure(fig, folder / f"{DEMO_FIGURES[0]}.{fmt}",
                                              provenance=prov, notes=notes + unfinished))
    fig, notes = fig3_speed.from_campaign(campaign, panels=("l",))
    # Fig. 3's note counts the conditions of the whole paper grid missing here: for the
    # demo's panel that is what it is, not something gone wrong
    notes = [n for n in notes if not n.startswith("Fig. 3:")]
    n = len(campaign.conditions())
    lengths = ", ".join(f"{v:g}" for v in sorted({c.l for c in campaign.conditions()}))
    notes.append(f"the speed panel is Fig. 3's plateau speed against rho l^2 for the demo's "
                 f"{n} condition(s) (l/d = {lengths}); the paper's panel has all "
                 f"{len(load_spec('paper').conditions())} conditions of the 'paper' preset "
                 f"(`rodfall reproduce`)")
    result.notes += notes
    result.written.append(figures.save_figure(fig, folder / f"{DEMO_FIGURES[1]}.{fmt}",
                                              provenance=prov, notes=notes + unfinished))
