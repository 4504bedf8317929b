"""The tutorials (docs/tutorials/*.py) run, and what they print and write is physical.

Each runs in a subprocess through ``docs/_ext/percent_tutorials.py`` (cell by cell, as
the docs render it). With ``RODFALL_TUTORIAL_OUTPUT`` set (``scripts/test.sh`` sets it),
the outputs go there, where the docs build picks them up; otherwise to a temporary dir.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest

ROOT = Path(__file__).resolve().parents[2]
TUTORIALS = ROOT / "docs" / "tutorials"
RUNNER = ROOT / "docs" / "_ext" / "percent_tutorials.py"
NAMES = sorted(p.stem for p in TUTORIALS.glob("t*.py"))


def run_tutorial(name: str, tmp_path: Path) -> tuple[Path, str]:
    """Run tutorial ``name``; returns its output directory and everything it printed."""
    root = os.environ.get("RODFALL_TUTORIAL_OUTPUT")
    out = Path(root) / name if root else tmp_path / name
    shutil.rmtree(out, ignore_errors=True)
    proc = subprocess.run([sys.executable, str(RUNNER), "run", str(TUTORIALS / f"{name}.py"),
                           str(out)], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, f"{name} failed:\n{proc.stdout}\n{proc.stderr}"
    cells = json.loads((out / "cells.json").read_text())
    assert cells
    assert all(c["figures"] is not None for c in cells)
    return out, proc.stdout


def numbers(pattern: str, text: str) -> list[float]:
    found = re.findall(pattern, text)
    assert found, f"{pattern!r} not in the output:\n{text}"
    return [float(x) for x in found]


def test_every_tutorial_has_a_test_and_is_listed_in_the_index():
    assert [n.removeprefix("test_") for n in sorted(
        k for k in globals() if k.startswith("test_t0"))] == NAMES
    index = (TUTORIALS / "index.md").read_text()
    assert all(name in index for name in NAMES)


def test_t01_one_run(tmp_path):
    out, text = run_tutorial("t01_one_run", tmp_path)
    assert (out / "trajectory.png").stat().st_size > 0
    assert (out / "correlation.png").stat().st_size > 0
    (speed,) = numbers(r"-vbar_y\(T\) = ([-\d.eE+]+)", text)
    assert 0 < speed < 10.0  # slower than free fall over T = 20 (g T / 2)
    (c_last,) = numbers(r"C at the largest lag 10: ([-\d.eE+]+)", text)
    assert -1 <= c_last < 1


def test_t02_own_obstacles(tmp_path):
    out, text = run_tutorial("t02_own_obstacles", tmp_path)
    assert (out / "lattice.png").exists()
    assert (out / "cluster.png").exists()
    falls = numbers(r"fell ([\d.]+) d", text)
    assert len(falls) == 2
    assert all(f > 0 for f in falls)
    (t_first,) = numbers(r"first contact at t = ([\d.]+)", text)
    assert t_first == pytest.approx(9.0, abs=0.5)  # free fall to the cluster's top


def test_t03_small_campaign(tmp_path):
    out, text = run_tutorial("t03_small_campaign", tmp_path)
    assert "first call: 12 done, 0 skipped, 0 failed" in text
    assert "second call: 0 done, 12 skipped" in text
    assert (out / "fig3-small.png").stat().st_size > 0
    summary = pd.read_csv(out / "small-campaign" / "summary.csv")
    assert len(summary) == 4
    assert (summary["n_runs"] == 3).all()
    assert ((summary["plateau_speed"] > 0) & (summary["plateau_speed"] <= 2.5)).all()


def test_t04_pandas_summary(tmp_path):
    out, _ = run_tutorial("t04_pandas_summary", tmp_path)
    assert (out / "speed.png").exists()
    summary = pd.read_parquet(out / "grid-campaign" / "summary.parquet")
    assert len(summary) == 7  # (10, 30) is cut: rho d l = 3
    assert ((summary["plateau_speed"] > 0) & (summary["plateau_speed"] <= 5.0)).all()


def test_t05_friction_slope(tmp_path):
    out, text = run_tutorial("t05_friction_slope", tmp_path)
    assert (out / "slope.png").exists()
    pairs = re.findall(r"a = ([\d.]+) g, g \(sin - mu cos\) = ([\d.]+) g", text)
    assert len(pairs) == 3
    for measured, expected in pairs:
        assert float(measured) == pytest.approx(float(expected), rel=2e-3)
    assert text.count("trapped True") == 2


def test_t06_dask_cluster(tmp_path):
    _, text = run_tutorial("t06_dask_cluster", tmp_path)
    assert "4 runs done on Dask, 0 failed" in text
    assert "rerun locally: 4 skipped" in text
