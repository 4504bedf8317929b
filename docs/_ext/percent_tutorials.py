"""Tutorials as jupytext percent scripts: run them cell by cell, render them with Sphinx.

A tutorial is a plain Python script (``docs/tutorials/*.py``) in jupytext's percent
format: ``# %%`` starts a code cell, ``# %% [markdown]`` a Markdown cell whose lines
are comments. ``python docs/tutorials/NAME.py`` runs it as it is; ``jupytext`` opens
it as a notebook.

Two roles, no dependency beyond Sphinx and MyST:

- ``python docs/_ext/percent_tutorials.py run SCRIPT OUTDIR`` executes the script's
  cells in order in one namespace, with ``OUTDIR`` as working directory (the files
  it writes land there), echoes its output, and writes ``OUTDIR/cells.json``: per
  code cell, its printed output and the figures left open after it (saved as PNG).
- As a Sphinx extension it registers a source parser for ``.py`` files: a
  tutorial becomes a MyST page of its Markdown and code cells, each code cell
  followed by the output recorded in ``<tutorial_output_dir>/<name>/cells.json``
  when there is one (``scripts/docs.sh`` and the tutorial tests write it).
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import re
import sys
import traceback
from pathlib import Path

_MARKER = re.compile(r"^# %%(?P<rest>.*)$")


def parse_cells(text: str) -> list[tuple[str, str]]:
    """Split a percent script into ``[(kind, source), ...]``, kind "code" or "markdown".

    Markdown cells lose their leading ``# `` (or ``#``); empty cells are dropped.
    """
    cells: list[tuple[str, list[str]]] = []
    kind, lines = "code", []
    for line in text.splitlines():
        m = _MARKER.match(line)
        if m:
            cells.append((kind, lines))
            kind = "markdown" if "[markdown]" in m.group("rest") else "code"
            lines = []
        else:
            lines.append(line)
    cells.append((kind, lines))
    out = []
    for kind, body in cells:
        if kind == "markdown":
            body = [ln[2:] if ln.startswith("# ") else ln.lstrip("#") for ln in body]
        source = "\n".join(body).strip("\n")
        if source.strip():
            out.append((kind, source))
    return out


class _Tee(io.TextIOBase):
    """Writes to the real stdout and keeps a copy."""

    def __init__(self, stream):
        self.stream, self.buffer_ = stream, io.StringIO()

    def write(self, s):
        self.stream.write(s)
        self.buffer_.write(s)
        return len(s)

    def flush(self):
        self.stream.flush()


def run(script: str | Path, outdir: str | Path) -> int:
    """Execute ``script`` cell by cell in ``outdir``; returns the exit status (0 = ok)."""
    script, outdir = Path(script).resolve(), Path(outdir).resolve()
    outdir.mkdir(parents=True, exist_ok=True)
    os.chdir(outdir)
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    namespace = {"__name__": "__main__", "__file__": str(script)}
    record = []
    status = 0
    for i, (kind, source) in enumerate(parse_cells(script.read_text())):
        if kind != "code":
            continue
        tee = _Tee(sys.stdout)
        try:
            with contextlib.redirect_stdout(tee):
                exec(compile(source, f"{script.name} [cell {i}]", "exec"), namespace)
        except BaseException:
            traceback.print_exc()
            status = 1
        figures = []
        for j, num in enumerate(plt.get_fignums()):
            name = f"cell{i}_fig{j}.png"
            plt.figure(num).savefig(outdir / name, dpi=80)
            figures.append(name)
        plt.close("all")
        record.append({"cell": i, "stdout": tee.buffer_.getvalue(), "figures": figures})
        if status:
            break
    (outdir / "cells.json").write_text(json.dumps(record, indent=1))
    return status


def to_myst(text: str, outputs: list[dict] | None, output_dir: str) -> str:
    """The MyST page of a tutorial; ``outputs`` from its ``cells.json`` (or None)."""
    by_cell = {o["cell"]: o for o in outputs or []}
    parts = []
    if outputs is None:
        parts.append("```{note}\nThis page was built without running the tutorial "
                     "(`bash scripts/docs.sh` runs it and shows its output).\n```")
    for i, (kind, source) in enumerate(parse_cells(text)):
        if kind == "markdown":
            parts.append(source)
            continue
        parts.append(f"```python\n{source}\n```")
        out = by_cell.get(i)
        if out is None:
            continue
        if out["stdout"].strip():
            parts.append(f"```text\n{out['stdout'].rstrip()}\n```")
        for name in out["figures"]:
            parts.append(f"```{{image}} {output_dir}/{name}\n:alt: output of the cell above\n```")
    if outputs is not None:
        parts.insert(1 if parts and parts[0].startswith("#") else 0, _source_note())
    return "\n\n".join(parts) + "\n"


def _source_note() -> str:
    return ("```{tip}\nThe code below is a plain Python script "
            "(`docs/tutorials/`, jupytext percent format): run it with `python`, or open "
            "it as a notebook with `jupytext`. The outputs shown were produced when these "
            "docs were built.\n```")


def setup(app):
    from myst_parser.parsers.sphinx_ import MystParser

    class PercentScriptParser(MystParser):
        supported = ("percent-tutorial",)

        def parse(self, inputstring, document):
            env = document.settings.env
            name = Path(env.doc2path(env.docname)).stem
            root = Path(env.config.tutorial_output_dir)
            cells = root / name / "cells.json"
            outputs = json.loads(cells.read_text()) if cells.exists() else None
            # image paths starting with "/" are relative to the source directory
            rel = "/" + os.path.relpath(root / name, env.srcdir).replace(os.sep, "/")
            super().parse(to_myst(inputstring, outputs, rel), document)

    def always_reread(app, env, added, changed, removed):
        return [d for d in env.found_docs if d.startswith("tutorials/t")]

    app.add_config_value("tutorial_output_dir", "", "env")
    app.add_source_suffix(".py", "percent-tutorial")
    app.add_source_parser(PercentScriptParser)
    app.connect("env-get-outdated", always_reread)
    return {"parallel_read_safe": True, "parallel_write_safe": True}


if __name__ == "__main__":
    if len(sys.argv) != 4 or sys.argv[1] != "run":
        sys.exit("usage: percent_tutorials.py run SCRIPT OUTDIR")
    sys.exit(run(sys.argv[2], sys.argv[3]))
