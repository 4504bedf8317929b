"""Campaign runs continued: from an export's kept ends, and campaigns raised to a longer T."""

from __future__ import annotations

import json
import math

import h5py
import numpy as np
import pytest
from click.testing import CliRunner
from sweep_helpers import TINY, assert_same_runs, toml_text

import rodfall
from rodfall.cli import main
from rodfall.resume import ResumeError, exported_run
from rodfall.sweep import CampaignSpec, SpecError, parse_spec, run_campaign
from rodfall.sweep.export import ExportedCampaign, export_campaign
from rodfall.sweep.extend import LowerTError
from rodfall.sweep.select import Selection, parse_where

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
    # exported again (as a source of a combined export): the same runs, no ends
    report = export_campaign(old, tmp_path / "again.h5")
    again = ExportedCampaign(report.path)
    assert again.status()["done"] == 12
    assert again.ends == set()


# -- campaigns raised to a longer T -------------------------------------------------------

#: Every sample kept (the record reads them all): runs of T = 40 continue to 80.
LONG = {"l": [10, 30], "rho_l2": [2.0, 8.0], "realizations": 2, "T": 40.0,
        "sample_dt": 0.01, "store_dt": 0.01, "coarse_dt": 1.0, "seed": 12}


def _long(T, **more):
    return parse_spec({"name": "long", "sweep": {**LONG, "T": T, **more}})


@pytest.mark.parametrize(("method", "mu"), [("exact", 0.0), ("fast", 0.3)])
def test_a_campaign_raised_from_T_40_to_80_equals_one_run_at_80(tmp_path, method, mu):
    raised, fresh = tmp_path / "raised", tmp_path / "fresh"
    run_campaign(_long(40.0, method=method, mu=[mu]), raised, workers=1)
    shorter = sorted(p.name for p in (raised / "runs").glob("*.h5"))
    report = run_campaign(_long(80.0, method=method, mu=[mu]), raised, workers=1)
    assert report.n_continued == 8
    assert report.n_done == 8
    assert report.complete
    run_campaign(_long(80.0, method=method, mu=[mu]), fresh, workers=1)
    assert assert_same_runs(raised, fresh) == 8  # file for file, dataset for dataset
    assert not set(shorter) & {p.name for p in (raised / "runs").glob("*.h5")}
    manifest = json.loads((raised / "manifest.json").read_text())
    assert [r["T_history"] for r in manifest["runs"]] == [[40.0, 80.0]] * 8
    assert {r["T_history"][0] for r in json.loads(
        (fresh / "manifest.json").read_text())["runs"]} == {80.0}
    # a session after the continuation: nothing left to do, the history kept
    again = run_campaign(_long(80.0, method=method, mu=[mu]), raised, workers=1)
    assert (again.n_done, again.n_continued, again.n_skipped) == (0, 0, 8)
    manifest = json.loads((raised / "manifest.json").read_text())
    assert [r["T_history"] for r in manifest["runs"]] == [[40.0, 80.0]] * 8
    # ... and after a session of a part of it
    part = Selection((parse_where("l=10"),))
    run_campaign(_long(80.0, method=method, mu=[mu]), raised, workers=1, select=part)
    manifest = json.loads((raised / "manifest.json").read_text())
    assert [r["T_history"] for r in manifest["runs"]] == [[40.0, 80.0]] * 8


def test_lowering_T_is_refused_naming_the_runs_T(tmp_path):
    out = tmp_path / "c"
    run_campaign(_long(40.0, realizations=1, l=[10], rho_l2=[2.0]), out, workers=1)
    with pytest.raises(LowerTError, match=r"ran to T = 40, longer than the spec's T = 20"):
        run_campaign(_long(20.0, realizations=1, l=[10], rho_l2=[2.0]), out, workers=1)
    assert len(list((out / "runs").glob("*.h5"))) == 1  # nothing run, nothing removed


def test_the_command_line_raises_T_and_show_estimates_the_continuation(tmp_path):
    spec = tmp_path / "long.toml"
    spec.write_text('name = "long"\n' + toml_text({**LONG, "realizations": 1,
                                                    "l": [10], "rho_l2": [2.0, 8.0]}))
    out = tmp_path / "c"
    result = CliRunner().invoke(main, ["sweep", "run", str(spec), "--out", str(out),
                                       "-j", "1", "--no-progress"])
    assert result.exit_code == 0, result.output
    result = CliRunner().invoke(main, ["sweep", "show", str(spec), "--T", "80", "--out",
                                       str(out)])
    assert result.exit_code == 0, result.output
    assert "2 run(s) continue from their finished shorter runs" in result.output
    result = CliRunner().invoke(main, ["sweep", "show", str(spec), "--T", "20", "--out",
                                       str(out)])
    assert result.exit_code == 1
    assert "lowering T is refused" in result.output
    result = CliRunner().invoke(main, ["sweep", "run", str(spec), "--out", str(out),
                                       "-j", "1", "--no-progress", "--T", "80"])
    assert result.exit_code == 0, result.output
    assert "2 run(s) continued" in result.output


def test_runs_whose_files_keep_every_store_dt_th_sample_run_afresh(tmp_path):
    """The record's C reads every sample: a file that keeps one in ten cannot be continued
    to the one run's file, so the longer runs are run from the start (the same files)."""
    out, fresh = tmp_path / "c", tmp_path / "fresh"
    spec = {**TINY, "realizations": 1}
    run_campaign(parse_spec({"sweep": spec}), out, workers=1)
    report = run_campaign(parse_spec({"sweep": {**spec, "T": 6.0}}), out, workers=1)
    assert report.n_continued == 0
    assert report.n_done == 4
    run_campaign(parse_spec({"sweep": {**spec, "T": 6.0}}), fresh, workers=1)
    names = sorted(p.name for p in (fresh / "runs").glob("*.h5"))
    assert assert_same_runs(out, fresh, names) == 4


def test_runs_in_lanes_continue_too(tmp_path, monkeypatch):
    """A lanes session (batches through simulate_many) continues its shorter runs one by
    one inside the batch: the same files."""
    import rodfall.sweep.batching as batching

    monkeypatch.setattr(batching, "MIN_BUSY", 1)  # batches even of a few runs
    raised, fresh = tmp_path / "raised", tmp_path / "fresh"
    run_campaign(_long(40.0), raised, workers=1, lanes=True)
    report = run_campaign(_long(80.0), raised, workers=1, lanes=True)
    assert report.n_continued == 8
    assert report.complete
    run_campaign(_long(80.0), fresh, workers=1, lanes=False)
    assert assert_same_runs(raised, fresh) == 8


def test_an_extendable_campaign_keeps_one_sample_in_ten_and_continues_exactly(tmp_path):
    """``extendable = true``: the run files keep every theta and the record's y besides
    every tenth sample, and a raised T continues them to the one run's files."""
    sweep = {**LONG, "T": 20.0, "store_dt": 0.1, "coarse_dt": 0.05, "extendable": True}
    raised, fresh = tmp_path / "raised", tmp_path / "fresh"
    run_campaign(parse_spec({"sweep": sweep}), raised, workers=1)
    report = run_campaign(parse_spec({"sweep": {**sweep, "T": 40.0}}), raised, workers=1)
    assert report.n_continued == 8
    run_campaign(parse_spec({"sweep": {**sweep, "T": 40.0}}), fresh, workers=1)
    assert assert_same_runs(raised, fresh) == 8
    with h5py.File(next((fresh / "runs").glob("*.h5"))) as f:
        assert f["fine/theta"].shape[0] == f["record"].attrs["n_samples"]
        assert f["samples/theta"].shape[0] < f["fine/theta"].shape[0] / 9


def test_extendable_is_a_key_of_its_own_and_leaves_other_campaigns_as_they_were():
    plain = parse_spec({"sweep": dict(LONG)})
    assert "extendable" not in plain.to_dict()  # the specs before keep their hash
    ext = parse_spec({"sweep": {**LONG, "extendable": True}})
    assert ext.to_dict()["extendable"] is True
    assert CampaignSpec.from_dict(ext.to_dict()).extendable
    with pytest.raises(SpecError, match="extendable: must be true or false"):
        parse_spec({"sweep": {**LONG, "extendable": 1}})


@pytest.mark.parametrize("extendable", [False, True])
def test_a_campaign_run_file_resumes_at_the_runs_own_sample_dt(tmp_path, extendable):
    """A campaign's file keeps every tenth sample: rodfall.resume continues it at
    sample_dt, the one run's samples from its end on and where the file kept them before
    (theta everywhere where the campaign is extendable), NaN elsewhere."""
    sweep = {**LONG, "l": [30], "rho_l2": [2.0], "realizations": 1, "T": 10.0,
             "store_dt": 0.1, "extendable": extendable}
    run_campaign(parse_spec({"sweep": sweep}), tmp_path / "c", workers=1)
    path = next((tmp_path / "c" / "runs").glob("*.h5"))
    stored = rodfall.Trajectory.load(path)
    result = CliRunner().invoke(main, ["resume", str(path), "--T", "20", "--out",
                                       str(tmp_path / "out.h5"), "--quiet"])
    assert result.exit_code == 0, result.output
    resumed = rodfall.Trajectory.load(tmp_path / "out.h5")
    one = rodfall.simulate(stored.params, stored.seed, T=20.0, sample_dt=0.01)
    assert resumed.sample_dt == one.sample_dt
    first = int(stored.checkpoint.kernel["state"][0]["next_sample"])
    kept = np.zeros(len(one), bool)
    kept[:first:10] = True
    kept[first:] = True
    for col in ("y", "vx", "omega"):
        assert np.array_equal(getattr(resumed, col)[kept], getattr(one, col)[kept]), col
    for col in ("vx", "omega"):
        assert np.isnan(getattr(resumed, col)[~kept]).all(), col
    y = ~np.isnan(resumed.y)  # and, extendable, on the record's coarse grid
    assert np.array_equal(resumed.y[y], one.y[y])
    assert y.sum() > kept.sum() if extendable else (y == kept).all()
    theta = slice(None) if extendable else kept
    assert np.array_equal(resumed.theta[theta], one.theta[theta])
    assert np.array_equal(resumed.final_state, one.final_state)
    assert resumed.stats["steps_integrated"] == one.stats["steps_integrated"]
