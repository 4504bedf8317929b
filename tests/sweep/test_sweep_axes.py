"""Campaigns over any parameter: axes besides l, rho_l2, mu, points, and figures that
refuse to mix an axis they do not plot (issue 18)."""

from __future__ import annotations

import pickle

import numpy as np
import pytest
from sweep_helpers import TINY

from rodfall import figures
from rodfall.figures import data
from rodfall.sweep import (
    Condition,
    SpecError,
    load_campaign,
    load_spec,
    parse_spec,
    plan_tasks,
    run_campaign,
    run_seed,
)
from rodfall.sweep.export import export_campaign
from rodfall.sweep.spec import CampaignSpec
from rodfall.sweep.text import describe_spec


def _spec(**changes):
    return parse_spec({"sweep": {**TINY, **changes}})


def _by_point(spec, tmp_path):
    return {(t.point.l, t.point.rho_l2, t.point.mu, t.point.realization, t.point.axes):
            (t.seed, t.run_id, t.params) for t in plan_tasks(spec, tmp_path)}


def test_an_axis_at_its_default_keeps_the_runs_of_the_campaign_without_it(tmp_path):
    plain = _by_point(_spec(), tmp_path)
    wide = _by_point(_spec(eps=[0.7, 0.9]), tmp_path)
    assert len(wide) == 2 * len(plain)
    for (l, r, mu, k, axes), (seed, rid, params) in wide.items():
        eps = dict(axes)["eps"]
        assert params["eps"] == eps
        if eps == 0.7:  # the default: same seed, same run file as before
            assert (seed, rid) == plain[(l, r, mu, k, ())][:2]
        else:
            assert seed != plain[(l, r, mu, k, ())][0]


def test_axes_take_numbers_lists_and_ranges_and_name_the_conditions():
    spec = _spec(dt={"linspace": [1e-6, 2e-6, 2]}, method=["exact", "fast"],
                 box_factor={"logspace": [50, 200, 3]})
    assert spec.axes == {"box_factor": (50.0, 100.0, 200.0), "dt": (1e-6, 2e-6),
                         "method": ("exact", "fast")}
    assert spec.axis_names == ("l", "rho_l2", "mu", "box_factor", "dt", "method")
    conds = spec.conditions()
    assert len(conds) == 3 * 2 * 2 * 4
    assert len(set(conds)) == len(conds)
    c = conds[-1]
    assert (c.get("method"), c.get("dt"), c.get("box_factor")) == ("fast", 2e-6, 200.0)
    assert spec.params(c).dt == 2e-6
    assert spec.params(c).box_factor == 200.0
    assert "axis dt = 1e-06, 2e-06" in describe_spec(spec)
    assert CampaignSpec.from_dict(spec.to_dict()) == spec
    tasks = plan_tasks(spec, "/nonexistent")
    assert {t.method for t in tasks} == {"exact", "fast"}


def test_condition_is_one_type_with_one_tolerance():
    c = Condition(30.0, 5.0, 0.0, (("eps", 0.9),))
    assert tuple(c) == (30.0, 5.0, 0.0)
    assert c != (30.0, 5.0, 0.0)
    assert Condition(30.0, 5.0) == (30.0, 5.0, 0.0)
    assert hash(Condition(30.0, 5.0)) == hash((30.0, 5.0, 0.0))
    assert pickle.loads(pickle.dumps(c)) == c
    assert Condition(30.0, 5.0 * (1 + 1e-10)).matches(c)
    assert not Condition(30.0, 5.0 * (1 + 1e-7)).matches(c)
    assert data.Condition is Condition
    assert data.REL_TOL == 1e-9
    assert data.paper_grid() == tuple(load_spec("paper").conditions())


def test_points_list_conditions_one_by_one():
    spec = load_spec("convergence")
    assert len(spec.conditions()) == 15
    assert spec.n_runs == 480
    assert spec.axes == {"box_factor": (100.0, 50.0, 200.0), "dt": (2e-6, 1e-6, 5e-7)}
    assert CampaignSpec.from_dict(spec.to_dict()) == spec
    # the paper's own numerics at each condition: the seeds of a three-axis campaign
    # (those of the paper and fig2 presets, seed 2026)
    for t in plan_tasks(spec, "/x"):
        ref = dict(t.point.axes) == {"box_factor": 100.0, "dt": 1e-6}
        same = run_seed(2026, t.point.l, t.point.rho_l2, 0.0, t.point.realization) == t.seed
        assert same == ref
    with pytest.raises(SpecError, match=r"sweep\.l: give it in the points"):
        parse_spec({"sweep": {**TINY, "points": [{"l": 10, "rho_l2": 2}]}})
    with pytest.raises(SpecError, match=r"sweep.points\[0\].rho_l2: required"):
        parse_spec({"sweep": {"points": [{"l": 10}], "realizations": 1, "seed": 1}})


def test_points_without_other_axes_round_trip_and_keep_the_grid_campaigns_runs():
    """A list of (l, rho_l2) points, e.g. the conditions of a part still to run, plans the
    same runs (ids and seeds) as the grid campaign it is cut from."""
    grid = parse_spec({"sweep": {"l": [30, 100], "rho_l2": [1, 2], "realizations": 2,
                                 "seed": 2026}})
    points = parse_spec({"sweep": {"points": [{"l": 100, "rho_l2": 2}, {"l": 30, "rho_l2": 1}],
                                   "realizations": 2, "seed": 2026}})
    assert CampaignSpec.from_dict(points.to_dict()) == points
    ids = {(t.point.l, t.point.rho_l2, t.point.realization): (t.run_id, t.seed)
           for t in plan_tasks(grid, "/x")}
    for t in plan_tasks(points, "/y"):
        assert ids[(t.point.l, t.point.rho_l2, t.point.realization)] == (t.run_id, t.seed)


def test_campaign_with_an_axis_reads_back_by_condition_and_figures_refuse_to_mix(tmp_path):
    spec = _spec(l=[30], rho_l2=[2.0, 8.0], eps=[0.5, 0.9], realizations=2)
    out = tmp_path / "eps"
    run_campaign(spec, out, workers=1)
    camp = load_campaign(out)
    conds = camp.conditions()
    assert [c.get("eps") for c in conds] == [0.5, 0.5, 0.9, 0.9]
    assert len(camp.records(conds[2])) == 2
    assert len(camp.records(30, 2.0, eps=0.9)) == 2
    with pytest.raises(KeyError, match="2 conditions match"):
        camp.records(30, 2.0)
    table = camp.summary()
    assert list(table.columns[:4]) == ["l", "rho_l2", "mu", "eps"]
    assert list(table["eps"]) == [0.5, 0.5, 0.9, 0.9]
    export = export_campaign(out, tmp_path / "eps.h5").path

    again = load_campaign(export)
    assert again.conditions() == conds
    np.testing.assert_array_equal(again.summary()["plateau_speed"], table["plateau_speed"])
    assert len(again.records(conds[0])) == 2
    for source in (camp, again):
        with pytest.raises(data.AxisMixError, match=r"differ in eps = 0.5, 0.9.*--where eps=0.5"):
            figures.render(3, source)
        fig, _ = figures.render(3, data.select(source, {"eps": 0.9}))
        assert fig is not None
        with pytest.raises(data.AxisMixError, match="no axis 'dt'"):
            data.select(source, {"dt": 1e-6})
        with pytest.raises(data.AxisMixError, match=r"no condition of the campaign has eps=0\.7"):
            data.select(source, {"eps": 0.7})


def test_figure_cli_selects_with_where_and_refuses_to_mix(tmp_path):
    from click.testing import CliRunner

    from rodfall.cli.figures import figure

    spec = _spec(l=[30], rho_l2=[2.0, 8.0], box_factor=[50.0, 100.0], realizations=2)
    out = tmp_path / "box"
    run_campaign(spec, out, workers=1)
    runner = CliRunner()
    mixed = runner.invoke(figure, ["3", str(out), "--out", str(tmp_path / "a.png")])
    assert mixed.exit_code == 1
    assert "differ in box_factor = 50, 100" in mixed.output
    assert "--where box_factor=50" in mixed.output
    ok = runner.invoke(figure, ["3", str(out), "--where", "box_factor=100",
                                "--out", str(tmp_path / "b.png")])
    assert ok.exit_code == 0, ok.output
    assert (tmp_path / "b.png").is_file()
    bad = runner.invoke(figure, ["3", str(out), "--where", "eps"])
    assert bad.exit_code == 2
    assert "use AXIS=VALUE" in bad.output
    from rodfall.cli.sweep import analyze, sweep

    summary = runner.invoke(analyze, [str(out)])
    assert summary.exit_code == 0
    assert summary.output.splitlines()[1].split()[:4] == [
        "l", "rho_l2", "mu", "box_factor"]
    status = runner.invoke(sweep, ["status", str(out)])
    header = next(line for line in status.output.splitlines() if line.split()[:1] == ["l"])
    assert header.split()[:4] == ["l", "rho_l2", "mu", "box_factor"]


def test_a_method_axis_is_not_reported_stale(tmp_path):
    spec = _spec(l=[30], rho_l2=[2.0], method=["exact", "fast"], realizations=1)
    out = tmp_path / "methods"
    run_campaign(spec, out, workers=1)
    camp = load_campaign(out)
    assert camp.stale() == []
    assert camp.algorithm_versions().keys() == {"exact", "fast"}
    report = run_campaign(spec, out, workers=1)  # refuses stale runs: none here
    assert report.n_stale_rerun == 0


def test_a_campaign_of_points_exports_and_reads_back(tmp_path):
    spec = parse_spec({"sweep": {**{k: v for k, v in TINY.items() if k not in ("l", "rho_l2")},
                                 "realizations": 1,
                                 "points": [{"l": 10, "rho_l2": 2.0},
                                            {"l": 30, "rho_l2": 8.0, "box_factor": 50}]}})
    out = tmp_path / "points"
    run_campaign(spec, out, workers=1)
    camp = load_campaign(out)
    again = load_campaign(export_campaign(out, tmp_path / "points.h5").path)
    assert again.conditions() == camp.conditions() == spec.conditions()
    assert [c.get("box_factor") for c in again.conditions()] == [100.0, 50.0]
    assert list(again.summary()["box_factor"]) == [100.0, 50.0]


def test_exports_keep_fig2_trajectories_at_every_value_of_another_axis():
    conds = [Condition(30.0, 5.0, 0.0, (("eps", e),)) for e in (0.5, 0.9)]
    conds.append(Condition(30.0, 3.0, 0.0, (("eps", 0.5),)))
    trajectories, full = figures.export_needs(conds)
    assert full == conds[:2]
    assert trajectories[:2] == conds[:2]
