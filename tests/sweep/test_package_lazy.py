"""`import rodfall` gives rodfall.analysis, .sweep, .figures lazily (on attribute access)."""

from __future__ import annotations

import subprocess
import sys

import pytest


def _run(code: str) -> str:
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          check=True).stdout.strip()


def test_subpackages_load_on_attribute_access_only():
    out = _run("import sys, rodfall\n"
               "print(sorted(m for m in ('rodfall.sweep', 'rodfall.figures', 'pandas',"
               " 'matplotlib') if m in sys.modules))\n"
               "print(rodfall.sweep.load_campaign.__module__, rodfall.figures.render.__name__,"
               " rodfall.analysis.run_record.__name__)\n"
               "print('matplotlib' in sys.modules, 'sweep' in dir(rodfall))")
    lines = out.splitlines()
    assert lines[0] == "[]"
    assert lines[1] == "rodfall.sweep.load render run_record"
    assert lines[2] == "True True"


def test_unknown_attribute_is_an_attribute_error():
    import rodfall

    with pytest.raises(AttributeError, match="no attribute 'nope'"):
        rodfall.nope  # noqa: B018
