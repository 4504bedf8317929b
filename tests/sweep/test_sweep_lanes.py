"""Campaigns in lanes (``run_campaign(..., lanes=True)``, ``sweep run --lanes``): batches of
runs through ``simulate_many`` write the run files the one-run-per-task path writes."""

from __future__ import annotations

import dataclasses
import itertools
import json
import os

import h5py
import pytest
from sweep_helpers import assert_same_runs
from test_sweep_execution import cluster  # noqa: F401 (a fixture)

from rodfall.sweep import parse_spec, plan_tasks, run_campaign
from rodfall.sweep.batching import Lanes, batch_size
from rodfall.sweep.worker import execute_batch

#: Contact-dominated tiny runs (3 conditions: rho d l <= 1 cuts l = 10 at 30), so that
#: the lanes take steps.
DENSE = {"l": [10, 30], "rho_l2": [8.0, 30.0], "realizations": 8, "T": 4.0,
         "sample_dt": 0.01, "store_dt": 0.1, "seed": 5}


def _lane_steps(out) -> int:
    total = 0
    for path in (out / "runs").glob("*.h5"):
        with h5py.File(path, "r") as f:
            stats = json.loads(f.attrs["stats"])
            assert stats["batch"] is True
            total += stats["lane_steps"]
    return total


@pytest.fixture(scope="module")
def one_by_one(tmp_path_factory):
    out = tmp_path_factory.mktemp("alone")
    report = run_campaign(parse_spec({"sweep": dict(DENSE)}), out, workers=1, lanes=False)
    assert report.complete
    assert report.n_done == 24
    assert json.loads((out / "manifest.json").read_text())["sessions"][-1]["lanes"] is False
    return out


@pytest.mark.parametrize("workers", [1, 2])
def test_a_campaign_in_lanes_writes_the_same_run_files(one_by_one, tmp_path, workers):
    out = tmp_path / "lanes"
    report = run_campaign(parse_spec({"sweep": dict(DENSE)}), out, workers=workers,
                          lanes=True)
    assert report.complete
    assert report.n_done == 24
    assert assert_same_runs(one_by_one, out) == 24
    assert _lane_steps(out) > 0
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["sessions"][-1]["lanes"] is True
    assert not list(out.glob(".stop-starting*"))


def test_a_campaign_in_lanes_on_a_dask_cluster(one_by_one, tmp_path, cluster):  # noqa: F811
    report = run_campaign(parse_spec({"sweep": dict(DENSE)}), tmp_path / "dask",
                          scheduler=cluster.scheduler_address, lanes=True)
    assert report.complete
    assert report.n_done == 24
    assert assert_same_runs(one_by_one, tmp_path / "dask") == 24
    assert _lane_steps(tmp_path / "dask") > 0
    manifest = json.loads((tmp_path / "dask" / "manifest.json").read_text())
    assert manifest["sessions"][-1]["lanes"] is True


def test_a_gate_closing_inside_a_batch_pauses_the_session(tmp_path, monkeypatch):
    """One serial batch of 24 runs whose gate closes (as at a time limit) after a few runs
    have started: the runs in hand finish, no more start, and the session is paused (so
    ``sweep run`` exits 3). The worker's own deadline: the next test."""
    from rodfall.sweep.control import Gate

    calls = {"n": 0}
    real = Gate.open

    def closing(self):
        calls["n"] += 1
        if calls["n"] > 6 and not self.reason:
            self.reason = "time limit of 1s reached"
        return real(self)

    monkeypatch.setattr(Gate, "open", closing)
    spec = parse_spec({"sweep": dict(DENSE)})
    report = run_campaign(spec, tmp_path, workers=1, lanes=True, time_limit=3600.0)
    assert 0 < report.n_done < 24
    assert report.paused.startswith("time limit")
    assert not list(tmp_path.glob(".stop-starting*"))
    monkeypatch.setattr(Gate, "open", real)
    again = run_campaign(spec, tmp_path, workers=1, lanes=True)
    assert again.complete
    assert again.n_skipped == report.n_done


def test_the_fast_method_ignores_lanes(tmp_path):
    spec = parse_spec({"sweep": {**DENSE, "method": "fast", "realizations": 1}})
    report = run_campaign(spec, tmp_path, workers=1, lanes=True)
    assert report.complete
    manifest = json.loads((tmp_path / "manifest.json").read_text())
    assert manifest["sessions"][-1]["lanes"] is False


def test_a_batch_starts_no_run_past_its_deadline_or_once_told_to_stop(tmp_path):
    tasks = plan_tasks(parse_spec({"sweep": {**DENSE, "realizations": 1}}), tmp_path)
    (tmp_path / "runs").mkdir()
    assert execute_batch(tasks, deadline=0.0) == []
    stop = tmp_path / "stop"
    stop.touch()
    assert execute_batch(tasks, stop_file=str(stop)) == []
    stop.unlink()
    outcomes = execute_batch(tasks, stop_file=str(stop))
    assert sorted(o.run_id for o in outcomes) == sorted(t.run_id for t in tasks)
    assert all(o.ok and o.record is not None for o in outcomes)
    assert all(os.path.exists(t.path) for t in tasks)


def test_sweep_show_gives_the_lanes_estimate_where_they_apply():
    from rodfall.sweep import load_spec
    from rodfall.sweep.estimate import LANES_FACTOR, estimate, lanes_apply
    from rodfall.sweep.text import describe_spec, human_seconds

    paper = load_spec("paper")
    assert lanes_apply(paper)
    assert not lanes_apply(load_spec("paper-fast"))
    assert not lanes_apply(load_spec("friction"))
    text = describe_spec(paper, workers=2)
    cpu = human_seconds(LANES_FACTOR * estimate(paper).cpu_seconds)
    assert (f"in lanes (the default; 16 runs' contact steps at once, the same files; the "
            f"estimate above is one by one, --no-lanes): about {cpu}") in text
    assert "lanes" not in describe_spec(load_spec("friction"))


@pytest.mark.parametrize(("n_runs", "workers"), [(4768, 2), (100, 3), (24, 2), (5, 4), (1, 1)])
def test_batches_hold_runs_of_similar_cost_and_even_shares(n_runs, workers):
    """Runs ranked costliest first (here their ranks): every run in one batch, a multiple
    of ``workers`` batches of at most ``batch_size`` runs, each batch consecutive runs of
    one worker's share (ranks ``workers`` apart), and the shares' batches in turn, so
    that the workers pulling them get the same work."""
    size = batch_size(n_runs, workers)
    units = Lanes(size, None, "", groups=workers).units(list(range(n_runs)))
    assert sorted(r for u in units for r in u) == list(range(n_runs))
    assert all(1 <= len(u) <= size for u in units)
    if n_runs >= workers:
        assert len(units) % workers == 0
    for u in units:
        assert all(b - a == workers for a, b in itertools.pairwise(u))
    for j in range(0, len(units), workers):  # a round of batches: one from every share
        firsts = [u[0] for u in units[j:j + workers]]
        assert firsts == list(range(firsts[0], firsts[0] + len(firsts)))


def test_lanes_are_the_default_and_no_lanes_runs_one_by_one(one_by_one, tmp_path):
    from click.testing import CliRunner
    from sweep_helpers import TINY, toml_text

    from rodfall.cli import main

    report = run_campaign(parse_spec({"sweep": dict(DENSE)}), tmp_path / "d", workers=1)
    assert report.complete
    assert json.loads((tmp_path / "d" / "manifest.json").read_text())["sessions"][-1]["lanes"]
    assert _lane_steps(tmp_path / "d") > 0
    assert assert_same_runs(one_by_one, tmp_path / "d") == 24
    spec = tmp_path / "dense.toml"
    spec.write_text(toml_text(DENSE))
    for flag, lanes in (("--no-lanes", False), ("--lanes", True)):
        out = tmp_path / flag
        result = CliRunner().invoke(main, ["sweep", "run", str(spec), "--out", str(out), "-j",
                                           "1", "--no-progress", flag])
        assert result.exit_code == 0, result.output
        manifest = json.loads((out / "manifest.json").read_text())
        assert manifest["sessions"][-1]["lanes"] is lanes
        assert assert_same_runs(one_by_one, out) == 24
    # 12 runs on 2 workers: batches of 6 would never use the lanes; one by one instead
    run_campaign(parse_spec({"sweep": dict(TINY)}), tmp_path / "tiny", workers=2)
    manifest = json.loads((tmp_path / "tiny" / "manifest.json").read_text())
    assert manifest["sessions"][-1]["lanes"] is False


def test_a_run_of_a_batch_that_cannot_start_fails_alone(tmp_path):
    tasks = plan_tasks(parse_spec({"sweep": {**DENSE, "realizations": 1}}), tmp_path)
    (tmp_path / "runs").mkdir()
    # refused by Params, and by the run's set-up in simulate_many (T < 0)
    bad = dataclasses.replace(tasks[1], params={**tasks[1].params, "l": -1.0})
    bad_t = dataclasses.replace(tasks[2], T=-1.0)
    outcomes = {o.run_id: o for o in execute_batch([bad, tasks[0], bad_t])}
    assert not outcomes[bad.run_id].ok
    assert "l" in outcomes[bad.run_id].error
    assert not outcomes[bad_t.run_id].ok
    assert "T" in outcomes[bad_t.run_id].error
    assert outcomes[tasks[0].run_id].ok
    assert os.path.exists(tasks[0].path)
    assert not os.path.exists(bad.path)
    assert not os.path.exists(bad_t.path)
