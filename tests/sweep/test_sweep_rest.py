"""`rodfall sweep rest`: the conditions a part left undone, as a campaign of the same runs."""

from __future__ import annotations

import json
import shutil
import tomllib

import h5py
import pandas as pd
import pytest
from click.testing import CliRunner
from sweep_helpers import run_arrays

from rodfall.cli import main
from rodfall.sweep import load_campaign, load_spec, parse_spec, plan_tasks, run_campaign
from rodfall.sweep.export import export_campaign
from rodfall.sweep.rest import rest_spec, spec_toml

GRID = {"l": [10, 30], "rho_l2": [2.0, 8.0], "realizations": 2, "T": 3.0,
        "sample_dt": 0.01, "store_dt": 0.1, "seed": 11}


@pytest.fixture(scope="module")
def whole(tmp_path_factory):
    """The whole tiny campaign, run once (4 conditions x 2 realizations)."""
    out = tmp_path_factory.mktemp("rest") / "whole"
    spec = parse_spec({"name": "tiny", "sweep": GRID})
    run_campaign(spec, out, workers=1)
    return spec, out


def _partial(whole, tmp_path):
    """A copy of ``whole`` as a session might leave it: (30, 2) lacks one realization,
    (30, 8) has none; the l = 10 conditions are complete."""
    _, src = whole
    out = tmp_path / "partial"
    shutil.copytree(src, out)
    c = load_campaign(out)
    c.path(c.runs(30, 2.0)[1]["run_id"]).unlink()
    for r in c.runs(30, 8.0):
        c.path(r["run_id"]).unlink()
    return out


def test_rest_runs_exactly_the_missing_conditions_and_closes_the_campaign(whole, tmp_path):
    spec, whole_dir = whole
    partial = _partial(whole, tmp_path)
    out = tmp_path / "rest.toml"
    result = CliRunner().invoke(main, ["sweep", "rest", "--name", "tiny-rest",
                                       str(_toml(spec, tmp_path)), str(partial), str(out)])
    assert result.exit_code == 0, result.output
    assert "2 condition(s), 4 runs left (2 of 4 complete" in result.output
    rest = load_spec(str(out))
    assert rest.name == "tiny-rest"
    assert rest.points
    assert [(c.l, c.rho_l2) for c in rest.conditions()] == [(30, 2.0), (30, 8.0)]
    # the same runs (state points, so seeds and files) as the whole campaign's
    ids = {t.run_id for t in plan_tasks(spec, tmp_path) if t.point.condition.l == 30}
    assert {t.run_id for t in plan_tasks(rest, tmp_path)} == ids
    # run on a 'fresh machine' and exported with the part's complete conditions, it gives
    # the whole campaign, run files byte for byte
    fresh = tmp_path / "fresh"
    run_campaign(rest, fresh, workers=1)
    for rid in ids:
        a = run_arrays(whole_dir / "runs" / f"{rid}.h5")
        b = run_arrays(fresh / "runs" / f"{rid}.h5")
        assert all(a[k].tobytes() == b[k].tobytes() for k in a)
    part = export_campaign(partial, tmp_path / "part.h5", complete_only=True).path
    both = load_campaign(export_campaign([part, fresh], tmp_path / "both.h5").path)
    ref = load_campaign(export_campaign(whole_dir, tmp_path / "ref.h5").path)
    key = ["l", "rho_l2", "mu"]
    pd.testing.assert_frame_equal(
        both.summary().sort_values(key).reset_index(drop=True),
        ref.summary().sort_values(key).reset_index(drop=True))
    # and its run table: every run done, the rest's by the rest (the part listed them as
    # planned, not done), nothing left out
    assert load_campaign(part).status()["done"] == 4
    assert (both.status()["done"], both.status()["missing"]) == (8, 0)
    with h5py.File(part) as f:
        assert json.loads(f.attrs["manifest"])["complete_only"] == {"conditions_left_out": 2}
    with h5py.File(tmp_path / "both.h5") as f:
        assert json.loads(f.attrs["manifest"])["complete_only"] is None
        made_by = dict(zip(f["runs/run_id"].asstr()[()], f["runs/part"][()], strict=True))
    assert {rid for rid, k in made_by.items() if k == 1} == ids
    # the partial directory itself with the rest: (30, 2) has finished runs in both, the
    # same files; gathered by run id, the export is the whole campaign's
    mixed = load_campaign(export_campaign([partial, fresh], tmp_path / "mixed.h5").path)
    pd.testing.assert_frame_equal(
        mixed.summary().sort_values(key).reset_index(drop=True),
        ref.summary().sort_values(key).reset_index(drop=True))
    # the export and the rest's directory together leave nothing
    again = CliRunner().invoke(main, ["sweep", "rest", str(_toml(spec, tmp_path)), str(part),
                                      str(fresh), str(tmp_path / "none.toml")])
    assert again.exit_code == 0
    assert "nothing left: all 4 conditions" in again.output
    assert not (tmp_path / "none.toml").exists()
    # in either order each condition's records are the whole campaign's, and every row
    # carries its run's own cost
    flipped = load_campaign(export_campaign([fresh, part], tmp_path / "flipped.h5").path)
    for e, name in ((both, "both.h5"), (flipped, "flipped.h5")):
        assert e.status()["done"] == 8
        for c in ref.conditions():
            ends = {r["run_id"]: r["vbar_y"][-1] for r in e.records(c)}
            assert ends == {r["run_id"]: r["vbar_y"][-1] for r in ref.records(c)}
        with h5py.File(tmp_path / name) as f:
            assert (f["runs/wall_seconds"][()] > 0).all()
    # a source holding a subset of another's finished runs of a condition: exported
    subset = load_campaign(export_campaign([whole_dir, partial], tmp_path / "sub.h5").path)
    assert subset.status()["done"] == 8
    # a rest that did not finish either: with --complete-only its complete conditions join
    # the part's; without, (30, 8) is held on part of its ensemble, so not marked complete
    unfinished = tmp_path / "unfinished"
    shutil.copytree(fresh, unfinished)
    u = load_campaign(unfinished)
    u.path(u.runs(30, 8.0)[0]["run_id"]).unlink()
    three = export_campaign([part, unfinished], tmp_path / "three.h5", complete_only=True)
    assert [(c.l, c.rho_l2) for c in load_campaign(three.path).conditions()] == [
        (10, 2.0), (10, 8.0), (30, 2.0)]
    all_of_it = export_campaign([part, unfinished], tmp_path / "all.h5")
    for path, marked in ((three.path, {"conditions_left_out": 1}), (all_of_it.path, None)):
        with h5py.File(path) as f:
            assert json.loads(f.attrs["manifest"])["complete_only"] == marked


def _toml(spec, tmp_path):
    """``spec`` as a campaign file (the CLI takes files or presets)."""
    path = tmp_path / "tiny.toml"
    lines = ['name = "tiny"', "[sweep]"]
    lines += [f"{k} = {v!r}" for k, v in GRID.items()]
    path.write_text("\n".join(lines) + "\n")
    assert load_spec(str(path)).to_dict() == spec.to_dict()
    return path


def test_an_export_counts_as_the_directory_it_came_from(whole, tmp_path):
    spec, _ = whole
    partial = _partial(whole, tmp_path)
    from_dir = rest_spec(spec, [load_campaign(partial)])
    exported = export_campaign(partial, tmp_path / "p.h5").path  # (30, 2) in it, incomplete
    from_export = rest_spec(spec, [load_campaign(exported)])
    assert from_dir.spec is not None
    assert from_export.spec is not None
    assert from_export.spec.conditions() == from_dir.spec.conditions()
    assert str(exported) in from_export.spec.description  # says what it rests on
    assert (from_dir.complete, from_dir.rest, from_dir.runs) == (2, 2, 4)


def test_runs_of_another_seed_or_algorithm_version_do_not_count(whole, tmp_path):
    spec, whole_dir = whole
    other = parse_spec({"name": "tiny", "sweep": {**GRID, "seed": 12}})
    assert rest_spec(other, [load_campaign(whole_dir)]).rest == 4  # no run of `other`
    stale = tmp_path / "stale"
    shutil.copytree(whole_dir, stale)
    c = load_campaign(stale)
    with h5py.File(c.path(c.runs(10, 8.0)[0]["run_id"]), "r+") as f:
        f.attrs["algorithm_version"] = 0  # made by an older exact method
    report = rest_spec(spec, [load_campaign(stale)])
    assert report.spec is not None
    assert [(x.l, x.rho_l2) for x in report.spec.conditions()] == [(10, 8.0)]
    # the complete-only export leaves that condition out too, so the rest's fresh runs
    # are the only ones of it when the two are exported together
    part = load_campaign(export_campaign(stale, tmp_path / "s.h5", complete_only=True).path)
    assert (10, 8.0) not in [(x.l, x.rho_l2) for x in part.conditions()]
    assert len(part.conditions()) == 3
    assert not [r for r in part.stale() if r["done"]]


def test_a_condition_split_between_two_sources_is_not_complete(whole, tmp_path):
    spec, whole_dir = whole
    a, b = tmp_path / "a", tmp_path / "b"
    shutil.copytree(whole_dir, a)
    shutil.copytree(whole_dir, b)
    ca, cb = load_campaign(a), load_campaign(b)
    first, second = (r["run_id"] for r in ca.runs(30, 2.0))
    ca.path(second).unlink()  # a holds realization 0 of (30, 2), b realization 1
    cb.path(first).unlink()
    report = rest_spec(spec, [load_campaign(a), load_campaign(b)])
    assert report.spec is not None
    assert report.rest == 1
    assert [(x.l, x.rho_l2) for x in report.spec.conditions()] == [(30, 2.0)]


def test_other_axes_and_a_method_axis_through_an_export(tmp_path):
    spec = parse_spec({"name": "axes", "sweep": {**GRID, "l": [10], "rho_l2": [2.0],
                                                 "eps": [0.7, 0.9],
                                                 "method": ["exact", "verlet"]}})
    out = tmp_path / "axes"
    run_campaign(spec, out, workers=1)
    c = load_campaign(out)
    gone = c.runs(10, 2.0, 0.0, eps=0.9, method="verlet")[0]["run_id"]
    c.path(gone).unlink()
    e = load_campaign(export_campaign(out, tmp_path / "axes.h5", complete_only=True).path)
    assert not e.stale()  # the verlet runs are no exact runs of another version
    assert {r["method"] for r in e.runs()} == {"exact", "verlet"}  # the axis survives
    assert len(e.conditions()) == 3
    for source in (load_campaign(out), e):
        report = rest_spec(spec, [source])
        assert report.spec is not None
        assert report.rest == 1
        assert report.runs == 2
        (left,) = report.spec.conditions()
        assert dict(left.axes) == {"eps": 0.9, "method": "verlet"}
        back = load_spec(_write(report.spec, tmp_path))
        assert {t.run_id for t in plan_tasks(back, tmp_path)} == {
            r["run_id"] for r in c.runs(left)}


def _write(spec, tmp_path):
    path = tmp_path / "rest.toml"
    path.write_text(spec_toml(spec))
    return str(path)


def test_the_written_file_reads_back_the_same_spec_with_other_axes():
    spec = parse_spec({"name": 'odd "name"\x7f', "description": "a\\b\nc ü", "sweep": {
        "points": [{"l": 30, "rho_l2": 0.0733899633811, "eps": 0.7},
                   {"l": 300, "rho_l2": 5.0, "eps": 0.9, "T": 4.0}],
        "realizations": 3, "seed": 2**62, "sample_dt": 0.01, "store_dt": 0.1, "T": 3.0,
        "method": "fast", "omega_std": 0.5, "k": 2e4}})
    text = spec_toml(spec)
    back = parse_spec(tomllib.loads(text))
    assert back.to_dict() == spec.to_dict()
    assert [t.run_id for t in plan_tasks(back, ".")] == [t.run_id for t in plan_tasks(spec, ".")]
    with pytest.raises(ValueError, match="points specs only"):
        spec_toml(parse_spec({"sweep": GRID}))


def test_cli_refuses_to_overwrite_or_to_write_elsewhere_than_toml(whole, tmp_path):
    spec, whole_dir = whole
    src = str(_toml(spec, tmp_path))
    existing = tmp_path / "there.toml"
    existing.write_text("keep me")
    runner = CliRunner()
    r = runner.invoke(main, ["sweep", "rest", src, str(tmp_path / "nowhere"), str(existing)])
    assert r.exit_code != 0
    assert "exists; give --force" in r.output
    assert existing.read_text() == "keep me"
    r = runner.invoke(main, ["sweep", "rest", src, str(whole_dir), str(tmp_path / "x.h5")])
    assert r.exit_code != 0
    assert "must be a .toml file" in r.output
    r = runner.invoke(main, ["sweep", "rest", src, str(tmp_path / "nowhere"),
                             str(tmp_path / "y.toml")])
    assert r.exit_code != 0
    assert "nowhere" in r.output
