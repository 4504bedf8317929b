"""Stale runs: finished run files made with another algorithm version than the installed one."""

from __future__ import annotations

import json

import h5py
import pytest
from click.testing import CliRunner
from sweep_helpers import TINY, toml_text

from rodfall import ALGORITHM_VERSIONS
from rodfall.cli import main
from rodfall.sweep import StaleRunsError, load_campaign, parse_spec, run_campaign


def _invoke(*args):
    return CliRunner().invoke(main, [str(a) for a in args])


@pytest.fixture
def campaign_with_stale(tmp_path):
    """A finished tiny campaign whose first two runs claim an older exact version."""
    spec_file = tmp_path / "campaign.toml"
    spec_file.write_text(toml_text(TINY))
    out = tmp_path / "out"
    run_campaign(parse_spec({"sweep": dict(TINY)}), out, workers=1)
    runs = load_campaign(out).runs()
    old = [r for r in runs if r["l"] == 30 and r["rho_l2"] == 8.0][:2]
    for r in old:
        with h5py.File(out / "runs" / f"{r['run_id']}.h5", "a") as f:
            f.attrs["algorithm_version"] = 0
    return spec_file, out, [r["run_id"] for r in old]


def test_status_reports_stale_runs_with_count_and_condition(campaign_with_stale):
    _, out, old = campaign_with_stale
    c = load_campaign(out)
    assert sorted(r["run_id"] for r in c.stale()) == sorted(old)
    assert c.algorithm_versions() == {"exact": [0, ALGORITHM_VERSIONS["exact"]]}
    result = _invoke("sweep", "status", out)
    assert result.exit_code == 0, result.output
    line = next(s for s in result.output.splitlines() if "stale run(s)" in s)
    assert "2 stale run(s)" in line
    assert "exact v0" in line
    assert "l=30 rho_l2=8 mu=0 (2 runs)" in line
    assert "--rerun-stale" in result.output
    assert "--keep-stale" in result.output


def test_run_over_stale_runs_exits_2_naming_them_and_runs_nothing(campaign_with_stale):
    spec_file, out, old = campaign_with_stale
    before = {p.name: p.stat().st_mtime_ns for p in (out / "runs").iterdir()}
    manifest = (out / "manifest.json").read_text()
    result = _invoke("sweep", "run", spec_file, "--out", out, "-j", 1, "--no-progress")
    assert result.exit_code == 2
    assert "2 finished run(s) are stale" in result.output
    assert old[0] in result.output
    assert "--rerun-stale" in result.output
    assert "--keep-stale" in result.output
    assert {p.name: p.stat().st_mtime_ns for p in (out / "runs").iterdir()} == before
    assert (out / "manifest.json").read_text() == manifest
    with pytest.raises(StaleRunsError) as info:
        run_campaign(parse_spec({"sweep": dict(TINY)}), out, workers=1)
    assert sorted(r["run_id"] for r in info.value.runs) == sorted(old)


def test_keep_stale_records_them_and_later_runs_accept_them(campaign_with_stale):
    spec_file, out, old = campaign_with_stale
    result = _invoke("sweep", "run", spec_file, "--out", out, "-j", 1, "--no-progress",
                     "--keep-stale")
    assert result.exit_code == 0, result.output
    assert "0 run, 12 already done" in result.output
    kept = json.loads((out / "manifest.json").read_text())["kept_stale"]
    assert sorted(kept) == sorted(old)
    assert all(v["algorithm_version"] == 0 for v in kept.values())
    again = _invoke("sweep", "run", spec_file, "--out", out, "-j", 1, "--no-progress")
    assert again.exit_code == 0, again.output
    status = _invoke("sweep", "status", out).output
    assert "2 kept with --keep-stale" in status
    assert "refuses them" not in status


def test_rerun_stale_redoes_exactly_the_stale_runs(campaign_with_stale):
    spec_file, out, old = campaign_with_stale
    result = _invoke("sweep", "run", spec_file, "--out", out, "-j", 1, "--no-progress",
                     "--rerun-stale")
    assert result.exit_code == 0, result.output
    assert "2 run, 10 already done" in result.output
    c = load_campaign(out)
    assert c.stale() == []
    assert c.algorithm_versions() == {"exact": ALGORITHM_VERSIONS["exact"]}
    for rid in old:
        with h5py.File(out / "runs" / f"{rid}.h5") as f:
            assert f.attrs["algorithm_version"] == ALGORITHM_VERSIONS["exact"]
    assert "stale run" not in _invoke("sweep", "status", out).output


def test_analyze_and_figure_note_stale_runs(campaign_with_stale, tmp_path):
    _, out, _ = campaign_with_stale
    result = _invoke("analyze", out)
    assert result.exit_code == 0, result.output
    assert "note: 2 stale run(s)" in result.output
    fig = _invoke("figure", 1, out, "--out", tmp_path / "f1.png")
    assert fig.exit_code == 0, fig.output
    assert "note: 2 stale run(s)" in fig.output
    assert "mix algorithms" in fig.output


def test_both_stale_flags_are_refused(campaign_with_stale):
    spec_file, out, _ = campaign_with_stale
    result = _invoke("sweep", "run", spec_file, "--out", out, "--rerun-stale", "--keep-stale")
    assert result.exit_code == 2
    assert "not both" in result.output


def test_newer_campaign_format_is_refused_naming_both_versions(tmp_path):
    out = tmp_path / "out"
    run_campaign(parse_spec({"sweep": {**TINY, "realizations": 1, "l": [10],
                                       "rho_l2": [2.0]}}), out, workers=1)
    manifest = json.loads((out / "manifest.json").read_text())
    manifest["format_version"] = 99
    (out / "manifest.json").write_text(json.dumps(manifest))
    for args in (("sweep", "status", out), ("analyze", out)):
        result = _invoke(*args)
        assert result.exit_code == 1
        assert "format version 99" in result.output
        assert "reads format version 1" in result.output
        assert "Traceback" not in result.output
    spec_file = tmp_path / "c.toml"
    spec_file.write_text(toml_text({**TINY, "realizations": 1, "l": [10], "rho_l2": [2.0]}))
    result = _invoke("sweep", "run", spec_file, "--out", out, "-j", 1, "--no-progress")
    assert result.exit_code == 1
    assert "format version 99" in result.output


def test_run_infos_are_cached_by_file_size_and_time_and_a_changed_file_is_read_again(
        campaign_with_stale, monkeypatch):
    """``sweep status`` and a resumed ``sweep run`` read every run file's attributes (a few
    ms each); the directory's run_infos.json keeps them, keyed by each file's size and
    modification time, so only new or rewritten files are opened again."""
    from rodfall.sweep import storage

    _, out, old = campaign_with_stale
    ids = sorted(r["run_id"] for r in load_campaign(out).runs())
    first = storage.cached_run_infos(out, ids)  # the stale edit came after any cache
    assert {rid for rid, info in first.items() if info["algorithm_version"] == 0} == set(old)
    opened = []
    real = storage.run_info
    monkeypatch.setattr(storage, "run_info", lambda path: opened.append(path) or real(path))
    assert storage.cached_run_infos(out, ids) == first
    assert opened == []
    with h5py.File(out / "runs" / f"{old[0]}.h5", "a") as f:  # rewritten: read again
        f.attrs["algorithm_version"] = ALGORITHM_VERSIONS["exact"]
    again = storage.cached_run_infos(out, ids)
    assert [p.stem for p in opened] == [old[0]]
    assert again[old[0]]["algorithm_version"] == ALGORITHM_VERSIONS["exact"]
    (out / "runs" / f"{old[1]}.h5").unlink()  # gone: out of the answer and the cache
    (out / storage.INFO_CACHE).write_text("{not json")  # a corrupt cache is ignored
    opened.clear()
    rest = storage.cached_run_infos(out, ids)
    assert old[1] not in rest
    assert len(rest) == len(ids) - 1
    assert len(opened) == len(ids) - 1
    assert old[1] not in json.loads((out / storage.INFO_CACHE).read_text())
    assert "stale" not in _invoke("sweep", "status", out).output  # status agrees: none left


def test_a_failed_rerun_of_a_stale_run_is_not_also_counted_done(campaign_with_stale,
                                                                  monkeypatch):
    """The stale file stays in place while its rerun fails: the report counts the run
    failed only (the runs found on disk after the loop must be current ones)."""
    import rodfall.sweep.batching as batching
    from rodfall.sweep.worker import RunOutcome

    _, out, old = campaign_with_stale
    real = batching.execute_task

    def fail_first_stale(task):
        if task.run_id == old[0]:
            return RunOutcome(task.run_id, False, 0.0, error="RuntimeError: test")
        return real(task)

    monkeypatch.setattr(batching, "execute_task", fail_first_stale)
    report = run_campaign(parse_spec({"sweep": dict(TINY)}), out, workers=1, stale="rerun",
                          lanes=False)
    assert (report.n_skipped, report.n_done, report.n_failed, report.n_left) == (10, 1, 1, 0)
    assert not report.complete
    assert json.loads((out / "manifest.json").read_text())["sessions"][-1]["status"] == \
        "incomplete"


def test_stale_runs_not_yet_rerun_are_not_counted_done_when_a_session_stops(
        campaign_with_stale):
    """A --rerun-stale session stopped after its first run: the other stale run's old file
    is still on disk but is not done."""
    import threading

    _, out, _ = campaign_with_stale
    stop = threading.Event()
    report = run_campaign(parse_spec({"sweep": dict(TINY)}), out, workers=1, stale="rerun",
                          stop_starting=stop, on_outcome=lambda _: stop.set())
    assert (report.n_skipped, report.n_done, report.n_left) == (10, 1, 1)
    assert not report.complete
    assert len(load_campaign(out).stale()) == 1
