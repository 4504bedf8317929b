"""Running campaigns: serial, local pool and Dask cluster agree; resume; failures.

Real worker processes and a real ``distributed.LocalCluster`` (scheduler and worker
processes on localhost); tiny runs.
"""

from __future__ import annotations

import json
import logging
import os
import signal
from dataclasses import replace

import numpy as np
import pandas as pd
import pytest
from sweep_helpers import TINY, assert_same_runs, run_arrays

from rodfall.analysis import SUMMARY_KEYS
from rodfall.sweep import SUMMARY_COLUMNS, load_campaign, plan_tasks, run_campaign


@pytest.fixture(scope="module")
def cluster():
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None, silence_logs=logging.CRITICAL,
                                  ) as cluster:
        yield cluster


@pytest.fixture(scope="module")
def serial_dir(tmp_path_factory):
    from sweep_helpers import TINY

    from rodfall.sweep import parse_spec

    out = tmp_path_factory.mktemp("serial")
    report = run_campaign(parse_spec({"sweep": dict(TINY)}), out, workers=1)
    assert report.complete
    assert report.n_done == 12
    return out


def test_pool_and_dask_cluster_give_byte_identical_runs(serial_dir, tiny_spec, tmp_path,
                                                        cluster):
    pool = run_campaign(tiny_spec, tmp_path / "pool", workers=2)
    assert pool.complete
    assert pool.n_done == 12
    dask = run_campaign(tiny_spec, tmp_path / "dask", scheduler=cluster.scheduler_address)
    assert dask.complete
    assert dask.n_done == 12
    assert assert_same_runs(serial_dir, tmp_path / "pool") == 12
    assert assert_same_runs(serial_dir, tmp_path / "dask") == 12


def test_campaign_reads_back_records_trajectories_summary(serial_dir, tiny_spec):
    campaign = load_campaign(serial_dir)
    assert campaign.spec == tiny_spec
    assert campaign.conditions() == tiny_spec.conditions()
    records = campaign.records(30, 8.0)
    assert [r["realization"] for r in records] == [0, 1, 2]
    # the record is computed at full resolution, the stored trajectory decimated
    assert records[0]["sample_dt"] == pytest.approx(0.01)
    assert records[0]["n_samples"] == 301
    trajs = campaign.trajectories(30, 8.0, n=2)
    assert len(trajs) == 2
    assert trajs[0].sample_dt == pytest.approx(0.1)
    np.testing.assert_allclose(np.diff(trajs[0].t), 0.1)
    assert trajs[0].seed == records[0]["seed"]
    assert trajs[0].params.l == 30
    summary = campaign.summary()
    assert list(summary.columns) == list(SUMMARY_COLUMNS)
    assert set(SUMMARY_KEYS) | {"mu"} <= set(summary.columns)
    assert len(summary) == 4
    assert (summary["n_runs"] == 3).all()
    on_disk = pd.read_parquet(serial_dir / "summary.parquet")
    pd.testing.assert_frame_equal(on_disk, summary)
    assert len(pd.read_csv(serial_dir / "summary.csv")) == 4
    assert campaign.missing() == []
    assert campaign.status()["done"] == 12
    with pytest.raises(KeyError, match="no condition"):
        campaign.records(30, 3.0)


def test_rerun_skips_finished_and_redoes_missing_or_corrupt(serial_dir, tiny_spec, tmp_path):
    out = tmp_path / "c"
    run_campaign(tiny_spec, out, workers=1)
    files = sorted((out / "runs").glob("*.h5"))
    stamps = {p.name: p.stat().st_mtime_ns for p in files}
    files[0].unlink()                          # missing
    files[1].write_bytes(b"not an hdf5 file")  # a damaged file under a final name
    stale = out / "runs" / f".{files[2].stem}.{os.uname().nodename}.999999999.part.h5"
    stale.write_bytes(b"partial")              # temp file of a dead process
    assert load_campaign(out).status()["temporary"] == 1
    report = run_campaign(tiny_spec, out, workers=1)
    assert (report.n_done, report.n_skipped) == (2, 10)
    assert not stale.exists()
    for p in files[2:]:
        assert p.stat().st_mtime_ns == stamps[p.name]
    assert assert_same_runs(serial_dir, out) == 12


def test_a_temporary_file_left_during_the_campaign_is_removed_at_its_end(tiny_spec, tmp_path):
    """What a worker killed mid-write leaves behind (its pid dead by the end)."""
    out = tmp_path / "c"
    stale = []

    def leave_temp(outcome):
        if not stale:
            name = f".{outcome.run_id}.{os.uname().nodename}.999999999.part.h5"
            stale.append(out / "runs" / name)
            stale[0].write_bytes(b"partial")

    report = run_campaign(tiny_spec, out, workers=1, on_outcome=leave_temp)
    assert report.complete
    assert stale
    assert not stale[0].exists()
    assert load_campaign(out).status()["temporary"] == 0


def test_the_summary_at_the_end_rereads_only_the_runs_of_earlier_sessions(
        serial_dir, tiny_spec, tmp_path, monkeypatch):
    """The workers send each record back, so a fresh campaign's summary reads no run file;
    a resumed one reads only the conditions with runs from before; both summaries equal
    the one rebuilt from the files."""
    import rodfall.sweep.campaign as campaign_module

    read = []
    real = campaign_module.read_record

    def counting(path):
        read.append(path)
        return real(path)

    monkeypatch.setattr(campaign_module, "read_record", counting)
    fresh = tmp_path / "fresh"
    assert run_campaign(tiny_spec, fresh, workers=2).complete
    assert read == []
    from_files = load_campaign(fresh).summary()
    assert len(read) == 12
    pd.testing.assert_frame_equal(pd.read_parquet(fresh / "summary.parquet"), from_files)
    pd.testing.assert_frame_equal(from_files, load_campaign(serial_dir).summary())

    resumed = tmp_path / "resumed"
    tasks = plan_tasks(tiny_spec, resumed)
    run_campaign(tiny_spec, resumed, workers=1, tasks=tasks[:2])  # one condition, 2 of 3
    read.clear()
    assert run_campaign(tiny_spec, resumed, workers=1).complete
    condition = tasks[0].point.condition
    assert len(read) == 3
    assert all(t.point.condition == condition for t in tasks[:3])
    pd.testing.assert_frame_equal(pd.read_parquet(resumed / "summary.parquet"), from_files)


def test_failing_run_is_recorded_and_the_rest_finish(serial_dir, tiny_spec, tmp_path):
    from click.testing import CliRunner

    from rodfall.cli.sweep import sweep

    out = tmp_path / "c"
    tasks = plan_tasks(tiny_spec, out)
    bad = tasks[4]
    tasks[4] = replace(bad, params={**bad.params, "l": -5.0})  # injected bad parameters
    report = run_campaign(tiny_spec, out, workers=2, tasks=tasks)
    assert (report.n_done, report.n_failed, report.failed) == (11, 1, [bad.run_id])
    campaign = load_campaign(out)
    assert campaign.status() == {"planned": 12, "done": 11, "failed": 1, "missing": 0,
                                 "temporary": 0, "unplanned": 0}
    info = campaign.failed()[bad.run_id]
    assert info["error"].startswith("ParameterError: l must be > 0")
    assert "Traceback" in info["traceback"]
    assert info["realization"] == bad.point.realization
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["failures"][bad.run_id]["error"] == info["error"]
    assert [m["failed"] for m in campaign.missing()] == [True]
    assert len(campaign.summary()) == 4  # the condition with 2 of 3 runs is summarized
    result = CliRunner().invoke(sweep, ["status", str(out), "-v"])
    assert result.exit_code == 0, result.output
    assert "11 done, 1 failed, 0 missing of 12" in result.output
    assert bad.run_id in result.output
    assert "l must be > 0" in result.output
    assert "Traceback" in result.output
    # the plain campaign reruns the failed run and clears its failure
    again = run_campaign(tiny_spec, out, workers=1)
    assert (again.n_done, again.n_skipped, again.n_failed) == (1, 11, 0)
    assert load_campaign(out).failed() == {}
    assert assert_same_runs(serial_dir, out) == 12


def test_dask_worker_killed_mid_campaign_still_completes(tiny_spec, tmp_path, cluster):
    from distributed import Client

    spec = replace(tiny_spec, T=12.0)  # longer runs, so that the kill hits one in flight
    reference = run_campaign(spec, tmp_path / "ref", workers=1)
    assert reference.complete
    killed = []
    with Client(cluster) as client:
        pids = list(client.run(os.getpid).values())

        def kill_one(outcome):
            if not killed:
                os.kill(pids[0], signal.SIGKILL)
                killed.append(pids[0])

        report = run_campaign(spec, tmp_path / "dask", scheduler=client, on_outcome=kill_one)
    assert killed
    assert report.complete, report
    assert report.n_failed == 0, report
    # a kill during a write leaves a temporary file: the driver removes it at the end
    assert load_campaign(tmp_path / "dask").status()["temporary"] == 0
    assert assert_same_runs(tmp_path / "ref", tmp_path / "dask") == 12
    arrays = run_arrays(next((tmp_path / "dask" / "runs").glob("*.h5")))
    assert arrays["samples/t"][-1] > 3.0


def test_extending_a_campaign_reuses_its_runs(serial_dir, tiny_spec, tmp_path):
    import shutil

    out = tmp_path / "c"
    shutil.copytree(serial_dir, out)
    more = replace(tiny_spec, realizations=4, rho_l2=(2.0, 8.0, 4.0))
    report = run_campaign(more, out, workers=1)
    assert report.spec_changed
    assert report.complete
    assert (report.n_skipped, report.n_done) == (12, 24 - 12)
    campaign = load_campaign(out)
    assert campaign.spec == more
    assert len(campaign.summary()) == 6
    assert [r["realization"] for r in campaign.records(10, 2.0)] == [0, 1, 2, 3]
    # the spec it replaced is kept in the manifest
    assert [h["spec"]["realizations"] for h in campaign.manifest["spec_history"]] == [
        tiny_spec.realizations]


def test_a_campaign_of_another_name_is_refused_unless_replaced(serial_dir, tiny_spec,
                                                              tmp_path):
    """A mistyped --out must not re-point a campaign directory at another campaign."""
    import shutil

    from rodfall.sweep import CampaignMismatchError

    out = tmp_path / "c"
    shutil.copytree(serial_dir, out)
    first = replace(tiny_spec, name="first")
    assert run_campaign(first, out, workers=1).n_skipped == 12  # named now: same runs
    before = (out / "manifest.json").read_bytes()
    other = replace(tiny_spec, name="other", seed=tiny_spec.seed + 1)
    with pytest.raises(CampaignMismatchError, match="replace_spec=True"):
        run_campaign(other, out, workers=1)
    assert (out / "manifest.json").read_bytes() == before  # nothing written
    report = run_campaign(other, out, workers=1, replace_spec=True)
    assert report.spec_changed
    assert report.complete
    assert report.n_skipped == 0
    history = load_campaign(out).manifest["spec_history"]
    assert [h["spec"]["name"] for h in history] == ["", "first"]


def test_campaign_with_the_fast_method_runs_it(tmp_path):
    from rodfall.sweep import parse_spec

    sweep = dict(TINY, l=[30], rho_l2=[8.0], realizations=2, method="fast")
    out = tmp_path / "fast"
    run_campaign(parse_spec({"sweep": sweep}), out, workers=1)
    trajectories = load_campaign(out).trajectories(30, 8.0)
    assert len(trajectories) == 2
    assert all(t.stats["method"] == "fast" for t in trajectories)


@pytest.mark.parametrize("workers", [0, -3, 1.5, "2", True])
def test_a_bad_worker_count_is_refused_before_anything_is_written(tiny_spec, tmp_path, workers):
    with pytest.raises(ValueError, match="workers"):
        run_campaign(tiny_spec, tmp_path / "c", workers=workers)
    assert not (tmp_path / "c").exists()


def test_an_unreachable_scheduler_is_reported_and_the_session_says_so(tiny_spec, tmp_path):
    """Nothing runs; the manifest's session is marked "scheduler unreachable" (it said
    "interrupted", as if a run had been cut short)."""
    dask = pytest.importorskip("dask")
    from rodfall.sweep.execute import SchedulerError

    with dask.config.set({"distributed.comm.timeouts.connect": "1s"}), pytest.raises(
            SchedulerError, match=r"cannot reach the Dask scheduler tcp://127\.0\.0\.1:9"):
        run_campaign(tiny_spec, tmp_path / "c", scheduler="tcp://127.0.0.1:9")
    campaign = load_campaign(tmp_path / "c")
    assert campaign.manifest["sessions"][-1]["status"] == "scheduler unreachable"
    assert campaign.status()["done"] == 0
