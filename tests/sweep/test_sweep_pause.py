"""Stopping a campaign from starting runs (``--time-limit``, SIGUSR1): the runs in flight
finish, nothing is discarded, the next call resumes."""

from __future__ import annotations

import contextlib
import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
from click.testing import CliRunner
from sweep_helpers import assert_same_runs, toml_text
from test_sweep_execution import cluster  # noqa: F401 (a fixture)
from test_sweep_faults import _group_alive
from test_sweep_interrupt import SLOW, _default_sigint

from rodfall.cli import main
from rodfall.sweep import load_campaign, parse_spec, run_campaign
from rodfall.sweep.execute import format_duration, parse_duration


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    from sweep_helpers import TINY

    out = tmp_path_factory.mktemp("ref")
    assert run_campaign(parse_spec({"sweep": dict(TINY)}), out, workers=1).complete
    return out


def _stop_after(n: int):
    """An event set once ``n`` outcomes have arrived, and the ``on_outcome`` callback
    that counts them and sets it."""
    stop, seen = threading.Event(), [0]

    def on_outcome(_outcome) -> None:
        seen[0] += 1
        if seen[0] >= n:
            stop.set()
    return stop, on_outcome


@pytest.mark.parametrize("workers", [1, 2])
def test_stop_starting_finishes_the_runs_in_flight_and_the_rerun_completes(
        tiny_spec, tmp_path, reference, workers):
    stop, on_outcome = _stop_after(3)
    out = tmp_path / "out"
    report = run_campaign(tiny_spec, out, workers=workers, stop_starting=stop,
                          on_outcome=on_outcome, lanes=False)  # a batch: test_sweep_lanes
    # no run starts once the third has ended: serially none, on 2 workers the one in
    # flight beside it finishes
    assert 3 <= report.n_done <= 3 + (workers - 1)
    assert report.paused == "asked to start no more runs"
    assert not report.complete
    assert report.n_in_flight == 0
    assert report.n_left == 12 - report.n_done
    assert len(list((out / "runs").glob("*.h5"))) == report.n_done  # nothing half-written
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["sessions"][-1]["status"] == "paused"
    assert manifest["sessions"][-1]["paused"] == "asked to start no more runs"
    assert load_campaign(out).status()["done"] == report.n_done
    status = CliRunner().invoke(main, ["sweep", "status", str(out)])
    assert ("last session: paused (asked to start no more runs), started "
            in status.output)
    assert (f"{report.n_done} runs done, 0 failed" in status.output)

    rest = run_campaign(tiny_spec, out, workers=workers)
    assert rest.complete
    assert rest.n_skipped == report.n_done
    assert not rest.paused
    assert assert_same_runs(reference, out) == 12


def test_time_limit_starts_nothing_after_it_and_is_not_a_pause_when_all_done(
        tiny_spec, tmp_path):
    report = run_campaign(tiny_spec, tmp_path / "a", workers=2, time_limit=1e-6)
    assert report.n_done == 0
    assert report.paused == "time limit of 1e-06s reached"
    assert report.n_left == 12
    full = run_campaign(tiny_spec, tmp_path / "b", workers=2, time_limit=3600)
    assert full.complete
    assert full.paused == ""
    with pytest.raises(ValueError, match="time_limit"):
        run_campaign(tiny_spec, tmp_path / "c", time_limit=0)


def test_dask_stop_starting_cancels_the_queued_runs(tmp_path, cluster):  # noqa: F811
    stop, on_outcome = _stop_after(2)
    out = tmp_path / "dask"
    spec = parse_spec({"sweep": dict(SLOW)})  # runs of ~0.5 s: the gate closes mid-way
    report = run_campaign(spec, out, scheduler=cluster.scheduler_address,
                          stop_starting=stop, on_outcome=on_outcome)
    # the runs a worker was processing when the gate closed may finish (2 workers of
    # one thread, each perhaps with one more assigned): never the whole campaign
    assert 2 <= report.n_done <= 8
    assert report.paused
    assert report.n_in_flight == 0
    assert len(list((out / "runs").glob("*.h5"))) == report.n_done
    rest = run_campaign(spec, out, scheduler=cluster.scheduler_address)
    assert rest.complete
    assert rest.n_skipped == report.n_done
    assert len(list((out / "runs").glob("*.h5"))) == 12


@pytest.mark.parametrize(("text", "seconds"), [
    ("5400", 5400), ("90s", 90), ("45m", 2700), ("2h30m", 9000), ("1.5h", 5400),
    ("1h0m30s", 3630), (" 2H ", 7200), ("0.5s", 0.5)])
def test_parse_duration(text, seconds):
    assert parse_duration(text) == pytest.approx(seconds)


@pytest.mark.parametrize("text", ["", "abc", "0", "-5m", "1h1h", "m", "5 min", "0s",
                                  "1h30", "1m90", "1e3", "\u0663"])
def test_parse_duration_refuses(text):
    with pytest.raises(ValueError, match="duration"):
        parse_duration(text)


def test_format_duration():
    assert [format_duration(s) for s in (42.5, 90, 5400, 3630, 7200)] == [
        "42.5s", "1m30s", "1h30m", "1h30s", "2h"]


def test_cli_time_limit(tmp_path):
    spec_file = tmp_path / "campaign.toml"
    from sweep_helpers import TINY

    spec_file.write_text(toml_text(TINY))
    runner = CliRunner()
    bad = runner.invoke(main, ["sweep", "run", str(spec_file), "--out", str(tmp_path / "x"),
                               "--time-limit", "soon"])
    assert bad.exit_code == 2
    assert "not a duration" in bad.output
    # planning alone takes longer than a microsecond: nothing starts, exit 3
    paused = runner.invoke(main, ["sweep", "run", str(spec_file), "--out",
                                  str(tmp_path / "y"), "-j", "1", "--no-progress",
                                  "--time-limit", "0.000001s"])
    assert paused.exit_code == 3, paused.output
    assert "time limit of 1e-06s reached" in paused.output
    assert "12 left" in paused.output


def _start_slow_campaign(tmp_path, out):
    """``rodfall sweep run`` of SLOW into ``out`` on 2 workers, in a process group of its
    own with the default SIGINT: the command and the running process."""
    spec_file = tmp_path / "campaign.toml"
    spec_file.write_text(toml_text(SLOW))
    command = [sys.executable, "-m", "rodfall.cli", "sweep", "run", str(spec_file), "--out",
               str(out), "--workers", "2", "--no-progress"]
    proc = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            text=True, start_new_session=True, preexec_fn=_default_sigint)
    return command, proc


@pytest.mark.skipif(not hasattr(signal, "SIGUSR1"), reason="POSIX signals")
def test_sigusr1_to_the_process_group_drains_and_the_rerun_completes(tmp_path):
    out = tmp_path / "out"
    command, proc = _start_slow_campaign(tmp_path, out)
    try:
        deadline = time.monotonic() + 120
        while len(list((out / "runs").glob("[0-9a-f]*.h5"))) < 2:
            assert proc.poll() is None, proc.communicate()[0]
            assert time.monotonic() < deadline
            time.sleep(0.02)
        os.killpg(proc.pid, signal.SIGUSR1)  # the workers too: they must not die of it
        output, _ = proc.communicate(timeout=120)
    finally:
        if _group_alive(proc.pid):
            os.killpg(proc.pid, signal.SIGKILL)
    assert proc.returncode == 3, output
    assert "asked to start no more runs" in output
    assert "rerun the same command" in output
    done = len(list((out / "runs").glob("*.h5")))
    assert 2 <= done < 12, output
    assert load_campaign(out).status()["temporary"] == 0
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["sessions"][-1]["status"] == "paused"
    assert manifest["sessions"][-1]["n_done"] == done  # nothing discarded
    rest = subprocess.run(command, capture_output=True, text=True, timeout=300)
    assert rest.returncode == 0, rest.stdout + rest.stderr
    assert f"{12 - done} run, {done} already done" in rest.stdout


def test_a_pool_broken_before_a_submission_keeps_the_task_for_the_rebuilt_pool():
    """A worker that dies while another run's result is handled breaks the pool before
    the next submission: the submission's handle says the unit was lost (not failed),
    so that it goes back to the queue of the rebuilt pool."""
    from concurrent.futures.process import BrokenProcessPool

    from rodfall.sweep.batching import Call
    from rodfall.sweep.executors import PoolExecutor

    class Broken:
        def submit(self, *args, **kwargs):
            raise BrokenProcessPool("a worker died")

        def shutdown(self, *args, **kwargs):
            pass

    executor = PoolExecutor(2)
    executor.pool.shutdown()
    executor.pool = Broken()
    handle = executor.submit(Call(print, (), {}), ["task"])
    assert executor.wait([handle], 0) == [handle]
    assert executor.outcomes(handle, ["task"]) is None


class _FlakyExecutor:
    """An executor meeting the protocol in this process whose first unit is lost (as by
    a broken pool), and which gives up after ``recoveries`` rebuilds."""

    in_process = True

    def __init__(self, recoveries: int) -> None:
        self.recoveries, self.submitted, self.lost = recoveries, [], 0

    def slots(self):
        return 2

    def submit(self, call, unit):
        self.submitted.append([t.run_id for t in unit])
        return len(self.submitted)

    def wait(self, handles, timeout):
        return list(handles)

    def outcomes(self, handle, unit):
        from rodfall.sweep.worker import RunOutcome

        if handle == 1:
            self.lost += 1
            return None
        return [RunOutcome(t.run_id, True, 0.0) for t in unit]

    def recover(self):
        self.recoveries -= 1
        return self.recoveries >= 0

    def in_flight(self, running):
        return list(running.values())

    def stop(self):
        pass

    def close(self):
        pass


@pytest.mark.parametrize("recoveries", [1, 0])
def test_drive_requeues_lost_units_and_fails_them_when_the_backend_gives_up(
        tmp_path, recoveries):
    from sweep_helpers import TINY

    from rodfall.sweep import plan_tasks
    from rodfall.sweep.batching import OneByOne
    from rodfall.sweep.control import Gate
    from rodfall.sweep.executors import drive

    tasks = plan_tasks(parse_spec({"sweep": dict(TINY)}), tmp_path)[:4]
    executor, seen = _FlakyExecutor(recoveries), []
    assert drive(executor, OneByOne(), tasks, seen.append, Gate(0.0, None, None)) == 0
    ids = [t.run_id for t in tasks]
    assert executor.lost == 1
    assert sorted(o.run_id for o in seen) == sorted(ids)
    if recoveries:  # the lost unit (the first) is run again, first in the new queue
        assert executor.submitted == [[i] for i in (ids[0], ids[1], ids[0], ids[2], ids[3])]
        assert all(o.ok for o in seen)
    else:  # every run not done fails, the lost one included, none submitted again
        assert [o.run_id for o in seen if not o.ok] == [ids[0], ids[2], ids[3]]
        assert "died" in seen[-1].error


@pytest.mark.parametrize(("failed", "paused", "left", "code"), [
    (1, "time limit of 1h reached", 5, 3), (1, "", 0, 1), (0, "", 2, 1), (0, "", 0, 0)])
def test_cli_exit_code_paused_before_failed(tmp_path, monkeypatch, failed, paused, left,
                                            code):
    """Paused with runs left exits 3 even where runs failed (the resuming rerun redoes
    them), failures alone 1, runs neither done nor failed (lost by a scheduler) 1."""
    import rodfall.sweep
    from rodfall.sweep.session import CampaignReport

    def fake(spec, out, **kwargs):
        report = CampaignReport(out, 10, 0)
        report.n_done, report.n_failed, report.paused = 10 - left - failed, failed, paused
        return report

    monkeypatch.setattr(rodfall.sweep, "run_campaign", fake)
    spec_file = tmp_path / "campaign.toml"
    from sweep_helpers import TINY

    spec_file.write_text(toml_text(TINY))
    result = CliRunner().invoke(main, ["sweep", "run", str(spec_file), "--out",
                                       str(tmp_path / "x"), "--no-progress"])
    assert result.exit_code == code, result.output
    assert ("rerun the same command to resume" in result.output) == bool(paused)
    assert ("failed runs are listed" in result.output) == bool(failed)


@pytest.mark.skipif(not hasattr(signal, "SIGUSR1") or not os.path.isdir("/proc"),
                    reason="POSIX signals, Linux /proc")
def test_sigusr1_while_workers_start_kills_neither_them_nor_the_resource_tracker(tmp_path):
    """A SIGUSR1 sent to the process group reaches the pool's workers while they are
    still starting (before their initializer ignores it), and multiprocessing's resource
    tracker, which never ignores it: both are started with it blocked, so none dies (no
    broken pool, no tracker traceback) and the campaign completes."""
    out = tmp_path / "out"
    _, proc = _start_slow_campaign(tmp_path, out)

    def children() -> list[int]:
        """The driver's multiprocessing children (workers, tracker) now."""
        found = []
        try:
            pids = Path(f"/proc/{proc.pid}/task/{proc.pid}/children").read_text().split()
            for pid in pids:
                if b"multiprocessing" in Path(f"/proc/{pid}/cmdline").read_bytes():
                    found.append(int(pid))
        except OSError:  # gone meanwhile
            pass
        return found

    signalled: set[int] = set()
    try:
        deadline = time.monotonic() + 120
        while not children():  # the tracker or the first worker is starting
            assert proc.poll() is None, proc.communicate()[0]
            assert time.monotonic() < deadline
            time.sleep(0.002)
        for _ in range(15):  # through the workers' start-up (imports take ~1 s)
            for pid in children():
                with contextlib.suppress(ProcessLookupError):
                    os.kill(pid, signal.SIGUSR1)
                    signalled.add(pid)
            time.sleep(0.05)
        alive = [pid for pid in signalled if Path(f"/proc/{pid}").exists()]
        output, _ = proc.communicate(timeout=120)
    finally:
        if _group_alive(proc.pid):
            os.killpg(proc.pid, signal.SIGKILL)
    assert len(signalled) >= 2, (signalled, alive, output)
    assert len(alive) == len(signalled), (signalled, alive, output)
    assert proc.returncode == 0, output
    assert "Traceback" not in output, output
    assert "12 run, 0 already done, 0 failed" in output, output
    assert load_campaign(out).status()["done"] == 12
