"""`rodfall sweep export`: one file read like the campaign directory, parts combined."""

from __future__ import annotations

import json

import h5py
import matplotlib
import numpy as np
import pandas as pd
import pytest
from click.testing import CliRunner

from rodfall import ALGORITHM_VERSIONS
from rodfall.cli import main
from rodfall.figures import export_needs
from rodfall.sweep import load_campaign, parse_spec, run_campaign
from rodfall.sweep.export import THIN_POINTS, ExportedCampaign, export_campaign

matplotlib.use("Agg")

#: Fig. 2's conditions plus l = 10 (thinned in the export), 2 realizations of T = 3.
GRID = {"rho_l2": [0.1, 0.7, 5.0, 30.0], "realizations": 2, "T": 3.0, "sample_dt": 0.01,
        "store_dt": 0.1, "coarse_dt": 0.05, "seed": 5}


def _spec(ls, name):
    return parse_spec({"name": name, "sweep": {**GRID, "l": ls}})


@pytest.fixture(scope="module")
def campaigns(tmp_path_factory):
    root = tmp_path_factory.mktemp("export")
    whole = root / "whole"
    run_campaign(_spec([10, 30, 300], "whole"), whole, workers=1)
    parts = [root / "part-a", root / "part-b"]
    run_campaign(_spec([30], "part-a"), parts[0], workers=1)
    run_campaign(_spec([10, 300], "part-b"), parts[1], workers=1)
    out = root / "whole.h5"
    export_campaign(whole, out, needs=export_needs)
    return root, whole, out, parts


def _same_record(a, b):
    assert a.keys() == b.keys()
    for key in a:
        if isinstance(a[key], np.ndarray):
            assert a[key].dtype == b[key].dtype, key
            assert a[key].tobytes() == b[key].tobytes(), key
        else:
            assert type(a[key]) is type(b[key]), key
            assert a[key] == b[key] or a[key] != a[key], key  # equal, or both NaN


def _figure_data(fig):
    """Every line's and collection's data of a figure, in drawing order."""
    out = []
    for ax in fig.axes:
        out += [np.asarray(line.get_xydata()) for line in ax.get_lines()]
        out += [np.asarray(c.get_offsets()) for c in ax.collections]
        out.append(np.asarray([ax.get_xlim(), ax.get_ylim()]))
    return out


def test_export_reads_like_the_directory(campaigns):
    _, whole, out, _ = campaigns
    d, e = load_campaign(whole), load_campaign(out)
    assert isinstance(e, ExportedCampaign)
    assert e.conditions() == d.conditions()
    assert e.status()["done"] == d.status()["done"] == 22
    pd.testing.assert_frame_equal(e.summary(), d.summary())
    thinned = 0
    for c in d.conditions():
        for a, b in zip(d.records(*c), e.records(*c), strict=True):
            if c.l == 10:  # not one of Fig. 2's conditions: vbar_y thinned
                assert b.pop("vbar_y_thinned") is True
                assert b["vbar_y"].size == b["t_coarse"].size <= THIN_POINTS < a["vbar_y"].size
                idx = np.searchsorted(a["t_coarse"], b["t_coarse"])
                assert np.array_equal(a["vbar_y"][idx], b["vbar_y"])
                a = {k: v for k, v in a.items() if k not in ("vbar_y", "t_coarse")}
                b = {k: v for k, v in b.items() if k not in ("vbar_y", "t_coarse")}
                thinned += 1
            _same_record(a, b)
    assert thinned == 6
    first = d.trajectories(30, 5.0, 0.0, n=1)[0]
    stored = e.trajectories(30, 5.0, 0.0, n=5)
    assert len(stored) == 1
    assert np.array_equal(stored[0].y, first.y)
    assert stored[0].params == first.params
    assert stored[0].stats == first.stats
    meta = e.manifest
    assert meta["parts"][0]["spec"] == d.spec.to_dict()
    assert meta["parts"][0]["spec_hash"] == d.spec_hash == e.spec_hash
    assert meta["counts"]["records"] == 22
    assert meta["rodfall_version"]
    versions = {"exact": ALGORITHM_VERSIONS["exact"]}
    assert e.algorithm_versions() == d.algorithm_versions() == versions


@pytest.mark.parametrize("number", [1, 2, 3, 4, 5])
def test_figures_from_export_and_directory_draw_the_same_data(campaigns, number):
    from rodfall import figures

    _, whole, out, _ = campaigns
    fig_d, notes_d = figures.render(number, load_campaign(whole))
    fig_e, notes_e = figures.render(number, load_campaign(out))
    a, b = _figure_data(fig_d), _figure_data(fig_e)
    assert len(a) == len(b)
    assert (number in (4, 5) or len(a) > 2)
    for x, y in zip(a, b, strict=True):
        np.testing.assert_array_equal(x, y)
    assert notes_d == notes_e


def test_parts_combine_into_the_whole_campaign(campaigns, tmp_path):
    _, whole, _, parts = campaigns
    runner = CliRunner()
    out = tmp_path / "combined.h5"
    result = runner.invoke(main, ["sweep", "export", *map(str, parts), str(out),
                                  "--full-records", "--name", "whole"])
    assert result.exit_code == 0, result.output
    assert "2 part(s), 22 records of 22 planned runs in 11 conditions" in result.output
    d, e = load_campaign(whole), load_campaign(out)
    assert sorted(map(tuple, e.conditions())) == sorted(map(tuple, d.conditions()))
    assert e.spec.l == (10.0, 30.0, 300.0)
    assert e.name == "whole"
    for c in d.conditions():
        for a, b in zip(d.records(*c), e.records(*c), strict=True):
            _same_record(a, b)
    key = ["mu", "l", "rho_l2"]
    pd.testing.assert_frame_equal(e.summary().sort_values(key).reset_index(drop=True),
                                  d.summary().sort_values(key).reset_index(drop=True))
    assert [p["name"] for p in e.parts] == ["part-a", "part-b"]
    # an export of exports gives the same content
    a_h5, b_h5, again = tmp_path / "a.h5", tmp_path / "b.h5", tmp_path / "again.h5"
    export_campaign(parts[0], a_h5, full_records=True, needs=export_needs)
    export_campaign(parts[1], b_h5, full_records=True, needs=export_needs)
    export_campaign([a_h5, b_h5], again, name="whole", needs=export_needs)
    f = load_campaign(again)
    pd.testing.assert_frame_equal(f.summary(), e.summary())
    assert f.runs() == e.runs()


def test_overlapping_parts_with_other_runs_are_refused(campaigns, tmp_path):
    _, whole, _, _ = campaigns
    other = tmp_path / "other-seed"
    run_campaign(parse_spec({"name": "other", "sweep": {**GRID, "l": [30], "seed": 6,
                                                       "rho_l2": [5.0], "realizations": 1}}),
                 other, workers=1)
    with pytest.raises(ValueError, match="plan the condition l=30, rho_l2=5"):
        export_campaign([whole, other], tmp_path / "x.h5")
    assert not (tmp_path / "x.h5").exists()


def test_export_is_self_describing_and_figure_cli_reads_it(campaigns, tmp_path):
    _, _, out, _ = campaigns
    with h5py.File(out) as f:
        assert f.attrs["format"] == "rodfall-campaign-export"
        manifest = json.loads(f.attrs["manifest"])
        assert set(f) == {"runs", "records", "summary", "trajectories", "checkpoints"}
    assert manifest["parts"][0]["counts"]["done"] == 22
    result = CliRunner().invoke(main, ["figure", "2", str(out), "--out",
                                       str(tmp_path / "f2.png")])
    assert result.exit_code == 0, result.output
    assert (tmp_path / "f2.png").stat().st_size > 1000
    status = CliRunner().invoke(main, ["sweep", "status", str(out)])
    assert status.exit_code == 0
    assert "22 done, 0 failed, 0 missing of 22" in status.output


def test_export_cli_refuses_bad_arguments(tmp_path):
    runner = CliRunner()
    r = runner.invoke(main, ["sweep", "export", str(tmp_path / "nope"), str(tmp_path / "o.h5")])
    assert r.exit_code == 2
    assert "no such campaign" in r.output
    r = runner.invoke(main, ["sweep", "export", str(tmp_path)])
    assert r.exit_code == 2
    r = runner.invoke(main, ["sweep", "export", str(tmp_path), str(tmp_path / "o.txt")])
    assert r.exit_code == 2
    assert ".h5" in r.output
    r = runner.invoke(main, ["sweep", "export", str(tmp_path), str(tmp_path),
                             str(tmp_path / "o.h5")])
    assert r.exit_code == 2
    assert "twice" in r.output
    (tmp_path / "kept.h5").write_bytes(b"someone's file")
    r = runner.invoke(main, ["sweep", "export", str(tmp_path), str(tmp_path / "kept.h5")])
    assert r.exit_code == 1
    assert "--force" in r.output
    assert (tmp_path / "kept.h5").read_bytes() == b"someone's file"
    (tmp_path / "x.h5").write_bytes(b"not hdf5")
    r = runner.invoke(main, ["figure", "3", str(tmp_path / "x.h5")])
    assert r.exit_code == 1
    assert "not a readable HDF5" in r.output


def test_export_keeps_each_runs_cost_and_reads_older_exports_without_it(campaigns, tmp_path):
    _, whole, out, _ = campaigns
    d = load_campaign(whole)
    with h5py.File(out) as f:
        runs = f["runs"]
        ids = [v.decode() for v in runs["run_id"][()]]
        cost = {k: dict(zip(ids, runs[k][()], strict=True))
                for k in ("wall_seconds", "cpu_seconds", "steps_integrated")}
    for r in d.runs():
        with h5py.File(d.path(r["run_id"])) as h:
            stats = json.loads(h.attrs["stats"])
        for key, values in cost.items():
            assert values[r["run_id"]] == stats[key], key
        # the integration's CPU time: positive, and not above its wall time
        assert 0 < stats["cpu_seconds"] <= stats["wall_seconds"] + 1e-3
    # an export from before the cost columns: NaN / -1 when read and re-exported
    old = tmp_path / "old.h5"
    old.write_bytes(out.read_bytes())
    with h5py.File(old, "a") as f:
        for key in cost:
            del f["runs"][key]
    again = tmp_path / "again.h5"
    export_campaign([old], again, needs=export_needs)
    with h5py.File(again) as f:
        assert np.isnan(f["runs/wall_seconds"][()]).all()
        assert (f["runs/steps_integrated"][()] == -1).all()
    assert load_campaign(again).runs() == load_campaign(out).runs()


def test_complete_only_leaves_out_the_conditions_still_running(campaigns, tmp_path):
    import shutil

    _, _, _, parts = campaigns
    running = tmp_path / "running"
    shutil.copytree(parts[1], running)
    d = load_campaign(running)
    cut = d.conditions()[0]
    first = d.runs(cut)[0]["run_id"]
    d.path(first).unlink()  # one realization of `cut` not done yet
    d = load_campaign(running)
    out = tmp_path / "complete.h5"
    result = CliRunner().invoke(main, ["sweep", "export", str(running), str(out),
                                       "--complete-only", "--full-records"])
    assert result.exit_code == 0, result.output
    assert "1 incomplete condition(s) left out" in result.output
    e = load_campaign(out)
    assert cut not in e.conditions()
    assert len(e.conditions()) == len(d.conditions()) - 1
    assert len(e.summary()) == len(d.summary()) - 1
    for c in e.conditions():
        for a, b in zip(d.records(c), e.records(c), strict=True):
            _same_record(a, b)
    s = e.status()  # both of cut's runs count as missing: the export holds neither
    assert (s["planned"], s["missing"]) == (d.status()["planned"], 2)
    with h5py.File(out) as f:
        assert json.loads(f.attrs["manifest"])["complete_only"] == {"conditions_left_out": 1}
    status = CliRunner().invoke(main, ["sweep", "status", str(out)]).output
    assert "complete conditions only: 1 incomplete condition(s) left out" in status
    # an export of it keeps saying so; the export and the directory that went on running
    # plan the same conditions, complete in one and not the other: refused
    again = export_campaign(out, tmp_path / "again.h5")
    with h5py.File(again.path) as f:
        assert json.loads(f.attrs["manifest"])["complete_only"] == {"conditions_left_out": 1}
    with pytest.raises(ValueError, match="is in two sources"):
        export_campaign([out, running], tmp_path / "both.h5", complete_only=True)
    # without the flag the condition is there, on its one run
    everything = load_campaign(export_campaign(running, tmp_path / "all.h5").path)
    assert cut in everything.conditions()
    assert len(everything.records(cut)) == 1
