"""Campaign runs continued: from an export's kept ends, and campaigns raised to a longer T."""

from __future__ import annotations

import math

import h5py
import numpy as np
import pytest
from click.testing import CliRunner
from sweep_helpers import TINY

import rodfall
from rodfall.cli import main
from rodfall.resume import ResumeError, exported_run
from rodfall.sweep import parse_spec, run_campaign
from rodfall.sweep.export import ExportedCampaign, export_campaign

COUNTERS = ("steps_integrated", "steps_jumped", "n_jumps", "contact_steps",
            "contact_episodes", "max_overlap", "max_normal_speed")


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    root = tmp_path_factory.mktemp("resume-export")
    run_campaign(parse_spec({"name": "tiny", "sweep": dict(TINY)}), root / "c", workers=1)
    export_campaign(root / "c", root / "c.h5")
    return root, root / "c.h5"


def _one_run(end: rodfall.Trajectory, T: float) -> rodfall.Trajectory:
    """The run of an export's end simulated from t = 0 to ``T`` in one go."""
    s = end.stats
    return rodfall.simulate(end.params, end.seed, T=T, sample_dt=end.sample_dt,
                            method=s["method"], vx_std=s["vx_std"], omega_std=s["omega_std"])


def _same_from(resumed: rodfall.Trajectory, one: rodfall.Trajectory, first: int) -> None:
    """Equal from sample ``first`` on (before it the export keeps none: NaN), and in the
    outcome, final state and counters."""
    assert len(resumed) == len(one)
    assert np.isnan(resumed.y[:first]).all()
    for col in ("t", "x", "y", "theta", "vx", "vy", "omega", "n_contacts"):
        assert np.array_equal(getattr(resumed, col)[first:], getattr(one, col)[first:]), col
    assert np.array_equal(resumed.final_state, one.final_state)
    assert (resumed.outcome, resumed.t_end) == (one.outcome, one.t_end)
    assert resumed.t_trap == one.t_trap or (math.isnan(resumed.t_trap)
                                            and math.isnan(one.t_trap))
    for key in COUNTERS:
        assert resumed.stats[key] == one.stats[key], key


def test_an_export_keeps_every_run_end_and_resumes_each_to_the_one_run(exported):
    _root, path = exported
    camp = ExportedCampaign(path)
    done = [r["run_id"] for r in camp.runs() if r["done"]]
    assert len(done) == 12
    assert camp.ends == set(done)
    assert camp.manifest["counts"]["ends"] == 12
    trapped = 0
    for rid in done:
        end = exported_run(path, rid)
        assert end.sample_dt == TINY["sample_dt"]
        assert end.t_end <= TINY["T"]
        first = len(end)
        resumed = rodfall.resume(path, 6.0, run_id=rid)
        one = _one_run(end, 6.0)
        if end.trapped:  # stays what it was: the one run traps there too
            trapped += 1
            assert one.trapped
            assert one.t_trap == end.t_trap
            continue
        _same_from(resumed, one, first)
    assert trapped < len(done)  # most runs were continued


def test_an_export_of_an_export_keeps_the_ends(exported, tmp_path):
    _root, path = exported
    again = export_campaign(path, tmp_path / "again.h5")
    assert again.ends == 12
    a, b = ExportedCampaign(path), ExportedCampaign(tmp_path / "again.h5")
    assert a.ends == b.ends
    assert a.run_ends(sorted(a.ends)) == b.run_ends(sorted(b.ends))


def test_the_command_line_resumes_a_run_of_an_export(exported, tmp_path):
    _root, path = exported
    camp = ExportedCampaign(path)
    rid = next(r["run_id"] for r in camp.runs() if r["done"]
               and not exported_run(path, r["run_id"]).trapped)
    out = tmp_path / "run.h5"
    result = CliRunner().invoke(main, ["resume", str(path), "--run-id", rid, "--T", "5",
                                       "--out", str(out), "--quiet"])
    assert result.exit_code == 0, result.output
    end = exported_run(path, rid)
    _same_from(rodfall.Trajectory.load(out), _one_run(end, 5.0), len(end))
    result = CliRunner().invoke(main, ["resume", str(path), "--T", "5", "--quiet"])
    assert result.exit_code == 2
    assert "--run-id" in result.output
    result = CliRunner().invoke(main, ["resume", str(path), "--run-id", "f" * 32, "--T", "5",
                                       "--out", str(out), "--quiet"])
    assert result.exit_code == 1
    assert "is not one of its runs" in result.output


def test_an_export_of_format_1_loads_and_says_it_cannot_be_continued(exported, tmp_path):
    _root, path = exported
    old = tmp_path / "old.h5"
    old.write_bytes(path.read_bytes())
    with h5py.File(old, "a") as f:  # what format 1 wrote: no run ends
        del f["checkpoints"]
        f.attrs["format_version"] = 1
    camp = ExportedCampaign(old)
    assert camp.status()["done"] == 12
    assert camp.ends == set()
    rid = next(r["run_id"] for r in camp.runs() if r["done"])
    with pytest.raises(ResumeError, match=r"export format 1.*cannot be continued"):
        rodfall.resume(old, 6.0, run_id=rid)
