"""Part of a campaign: ``--where`` and ``--shard`` on run, status, show and export.

The parts of a campaign, run into one directory or several, add up to the whole: the
same run ids, seeds and files to the byte, and an export of the parts equal to the
whole campaign's.
"""

from __future__ import annotations

import json

import pandas as pd
import pytest
from click.testing import CliRunner
from sweep_helpers import TINY, assert_same_runs, toml_text

from rodfall.cli import main
from rodfall.sweep import load_campaign, parse_spec, plan_tasks, run_campaign
from rodfall.sweep.export import export_campaign
from rodfall.sweep.select import Selection, SelectionError, parse_where, select_points


@pytest.fixture(scope="module")
def whole_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("whole")
    assert run_campaign(parse_spec({"sweep": dict(TINY)}), out, workers=1).complete
    return out


def _ids(tasks):
    return [t.run_id for t in tasks]


def test_where_compares_numbers_to_a_relative_tolerance_and_bounds_as_written():
    rho = 0.158113883008  # a logspace value, as the paper preset has it
    assert parse_where("rho_l2=0.158113883").matches(rho)  # 5e-11 relative
    assert not parse_where("rho_l2=0.1581138").matches(rho)  # 5e-7 relative
    assert parse_where("l=10,30").matches(30.0)
    assert not parse_where("l=10,30").matches(100)
    assert parse_where("rho_l2>=0.158113883").matches(rho)  # equal within tolerance
    assert not parse_where("rho_l2>0.158113883").matches(rho)  # ... is not greater
    assert parse_where("rho_l2<0.2").matches(rho)
    assert not parse_where("rho_l2<0.1").matches(rho)
    assert parse_where("rho_l2<=0.158113883").matches(rho)
    assert parse_where(" method = exact ").matches("exact")
    assert not parse_where("method=exact").matches("fast")
    for bad, says in (("l", "not an expression"), ("l=", "a value is missing"),
                      ("l=3,", "a value is missing"), ("l>=x", "takes a finite number"),
                      ("l>=nan", "takes a finite number"), ("=3", "not an expression")):
        with pytest.raises(SelectionError, match=says):
            parse_where(bad)


def test_unknown_key_and_empty_selection_are_refused_naming_the_key(tiny_spec):
    with pytest.raises(SelectionError, match=r"eps: no such key .*keys: l, rho_l2, mu, T"):
        select_points(tiny_spec, Selection.parse(["eps=0.9"]))
    with pytest.raises(SelectionError, match=r"l=20: matches no run .*l takes 10, 30"):
        select_points(tiny_spec, Selection.parse(["l=20"]))
    with pytest.raises(SelectionError, match=r"--shard 7/8: empty: the selection has 6"):
        select_points(tiny_spec, Selection.parse(["l=10"], "7/8"))
    for bad in ("0/2", "3/2", "2", "a/b"):
        with pytest.raises(SelectionError, match="--shard"):
            Selection.parse(shard=bad)


def test_shards_are_disjoint_interleaved_and_cover_the_selection(tiny_spec, tmp_path):
    plan = plan_tasks(tiny_spec, tmp_path)
    by_point = {t.point: t for t in plan}
    dense = [t for t in plan if t.point.rho_l2 == 8.0]
    shards = [[by_point[p] for p in select_points(tiny_spec,
                                                  Selection.parse(["rho_l2>2"], f"{i}/4"))]
              for i in (1, 2, 3, 4)]
    assert [len(s) for s in shards] == [2, 2, 1, 1]
    # run k of the selection (plan order) is in shard k mod 4 + 1
    assert [_ids(s) for s in shards] == [_ids(dense[i::4]) for i in range(4)]
    assert sorted(i for s in shards for i in _ids(s)) == sorted(_ids(dense))
    # the same ids and seeds as the whole plan's: selection changes no run
    assert {(t.run_id, t.seed) for s in shards for t in s} <= {(t.run_id, t.seed)
                                                              for t in plan}
    # and T, which the tiny campaign sets, selects like an axis
    assert len(select_points(tiny_spec, Selection.parse(["T=3"]))) == 12


def test_parts_run_into_one_directory_make_the_whole_campaign(whole_dir, tiny_spec, tmp_path):
    out = tmp_path / "parts"
    first = run_campaign(tiny_spec, out, workers=1, select=Selection.parse(["l=10"], "1/2"))
    assert (first.n_planned, first.n_done, first.complete) == (3, 3, True)
    status = load_campaign(out).status()
    assert (status["planned"], status["done"]) == (12, 3)  # the manifest plans the whole
    # a second session's part, then the rest: nothing is run twice
    second = run_campaign(tiny_spec, out, workers=1, select=Selection.parse(["l=10"]))
    assert (second.n_planned, second.n_skipped, second.n_done) == (6, 3, 3)
    rest = run_campaign(tiny_spec, out, workers=2, select=Selection.parse(["l>10"]))
    assert rest.complete
    assert rest.n_done == 6
    assert load_campaign(out).status()["done"] == 12
    assert assert_same_runs(whole_dir, out) == 12
    sessions = json.loads((out / "manifest.json").read_text())["sessions"]
    assert [s.get("select") for s in sessions] == [
        {"where": ["l=10"], "shard": [1, 2]}, {"where": ["l=10"], "shard": None},
        {"where": ["l>10"], "shard": None}]


def test_parts_in_separate_directories_export_as_the_whole(whole_dir, tiny_spec, tmp_path):
    dirs = [tmp_path / f"shard{i}" for i in (1, 2, 3)]
    for i, d in enumerate(dirs, 1):
        assert run_campaign(tiny_spec, d, workers=1,
                            select=Selection.parse(shard=f"{i}/3")).n_done == 4
    ref = load_campaign(export_campaign(whole_dir, tmp_path / "ref.h5").path)
    report = export_campaign(dirs, tmp_path / "parts.h5")
    # every condition has runs in every shard: gathered from all three, by run id
    assert (report.records, report.conditions, report.runs) == (12, 4, 12)
    assert len(report.notes) == 3
    assert "shard1 holds part of the campaign" in report.notes[0]
    assert "4 of 12 runs done, in 4 of 4 conditions (0 complete); run there: shard 1/3" \
        in report.notes[0]
    both = load_campaign(report.path)
    assert both.status()["done"] == 12
    key = ["l", "rho_l2", "mu"]
    pd.testing.assert_frame_equal(both.summary().sort_values(key).reset_index(drop=True),
                                  ref.summary().sort_values(key).reset_index(drop=True))
    for c in ref.conditions():
        assert [r["run_id"] for r in both.records(c)] == [r["run_id"] for r in ref.records(c)]
    full = [export_campaign(d, tmp_path / f"{d.name}-full.h5", full_records=True).path
            for d in dirs]
    again = load_campaign(export_campaign(full, tmp_path / "again.h5").path)
    pd.testing.assert_frame_equal(again.summary().sort_values(key).reset_index(drop=True),
                                  ref.summary().sort_values(key).reset_index(drop=True))
    # export --where: the selected part only
    part = load_campaign(export_campaign(whole_dir, tmp_path / "l30.h5",
                                         select=Selection.parse(["l=30"])).path)
    assert {c.l for c in part.conditions()} == {30.0}
    assert part.status()["planned"] == 6


def test_split_condition_from_thinned_exports_is_refused(tmp_path):
    # a coarse grid of 61 points: exports thin vbar_y to 48 outside Fig. 2's conditions
    spec = parse_spec({"sweep": {**TINY, "l": [10], "rho_l2": [2.0], "coarse_dt": 0.05}})
    dirs = [tmp_path / "a", tmp_path / "b"]
    for i, d in enumerate(dirs, 1):
        run_campaign(spec, d, workers=1, select=Selection.parse(shard=f"{i}/2"))
    thin = [export_campaign(d, tmp_path / f"{d.name}.h5").path for d in dirs]
    assert load_campaign(thin[0]).records(10, 2.0)[0]["vbar_y_thinned"]
    with pytest.raises(ValueError, match=r"l=10, rho_l2=2, mu=0 has finished runs in several "
                                         r"sources, and some of its records are thinned"):
        export_campaign(thin, tmp_path / "thin.h5")
    assert export_campaign(dirs, tmp_path / "dirs.h5").records == 3


def test_cli_where_and_shard_on_run_status_show_export(whole_dir, tmp_path):
    spec = tmp_path / "tiny.toml"
    spec.write_text(toml_text(dict(TINY)))
    out = tmp_path / "cli"
    cli = CliRunner()
    ran = cli.invoke(main, ["sweep", "run", str(spec), "--out", str(out), "-j", "1",
                            "--no-progress", "--where", "l=30", "--where", "rho_l2<5"])
    assert ran.exit_code == 0, ran.output
    assert "3 run, 0 already done, 0 failed, of 3" in ran.output
    whole = cli.invoke(main, ["sweep", "status", str(out)])
    assert "3 done, 0 failed, 9 missing of 12 planned" in whole.output
    part = cli.invoke(main, ["sweep", "status", str(out), "--where", "l=30",
                             "--where", "rho_l2<5"])
    assert part.exit_code == 0
    assert "3 done, 0 failed, 0 missing of 3 planned (selected: l=30, rho_l2<5)" in part.output
    assert len([line for line in part.output.splitlines() if line.startswith("      30")]) == 1
    shown = cli.invoke(main, ["sweep", "show", str(spec), "--shard", "2/3"])
    assert "selected (shard 2/3): 4 runs in 4 conditions" in shown.output
    exported = cli.invoke(main, ["sweep", "export", str(out), str(tmp_path / "o.h5")])
    assert exported.exit_code == 0
    assert "holds part of the campaign" in exported.output
    assert "3 of 12 runs done, in 1 of 4 conditions (1 complete); run there: l=30, rho_l2<5" \
        in exported.output
    # errors name the key, and nothing is made
    for args, says in ((["--where", "eps=1"], "eps: no such key"),
                       (["--where", "l=20"], "matches no run"),
                       (["--where", "l>>2"], "takes a finite number"),
                       (["--shard", "3/2"], "I must be 1 to N")):
        bad = cli.invoke(main, ["sweep", "run", str(spec), "--out", str(tmp_path / "bad"),
                                "--no-progress", *args])
        assert bad.exit_code != 0, bad.output
        assert says in bad.output, bad.output
        assert not (tmp_path / "bad").exists()
    bad = cli.invoke(main, ["sweep", "status", str(out), "--where", "eps=1"])
    assert bad.exit_code == 1
    assert "eps: no such key" in bad.output


def test_show_says_t_comes_from_the_points():
    spec = parse_spec({"sweep": {"realizations": 2, "seed": 1, "sample_dt": 0.01,
                                 "store_dt": 0.1, "points": [
                                     {"l": 10, "rho_l2": 2.0, "T": 3.0},
                                     {"l": 30, "rho_l2": 2.0, "T": 4.0}]}})
    from rodfall.sweep.text import describe_spec

    text = describe_spec(spec)
    assert "T = per condition (axis T)" in text
    assert "paper rule" not in text
    part = describe_spec(spec, selection=Selection.parse(["T>3"]))
    assert "selected (T>3): 2 runs in 1 conditions" in part
