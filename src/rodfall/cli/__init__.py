"""The ``rodfall`` command line. It only parses and hands off.

==================  ==========================================================
module              commands
==================  ==========================================================
:mod:`.run`         ``rodfall run`` (one simulation)
:mod:`.resume`      ``rodfall resume`` (a run continued to a longer T)
:mod:`.sweep`       ``rodfall sweep presets|show|run|status|export``, ``rodfall analyze``
:mod:`.figures`     ``rodfall figure``, ``rodfall demo``, ``rodfall animate``
:mod:`.reproduce`   ``rodfall reproduce`` (campaigns, Figs. 1-6, claims table)
==================  ==========================================================

Entry point ``rodfall = "rodfall.cli:main"``; ``python -m rodfall.cli`` does the same.
"""

from __future__ import annotations

import click

from . import figures as _figures
from . import reproduce as _reproduce
from . import resume as _resume
from . import run as _run
from . import sweep as _sweep

__all__ = ["main"]


@click.group()
@click.version_option(package_name="rodfall")
def main() -> None:
    """rodfall: a dissipative rod falling through random fixed obstacles."""


main.add_command(_run.run)
main.add_command(_resume.resume)
main.add_command(_sweep.sweep)
main.add_command(_sweep.analyze)
main.add_command(_figures.figure)
main.add_command(_figures.demo)
main.add_command(_figures.animate)
main.add_command(_reproduce.reproduce)
