"""Ctrl-C (SIGINT to the process group, as a terminal sends it) on `rodfall sweep run`."""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import time

import pytest
from sweep_helpers import TINY, assert_same_runs, toml_text
from test_sweep_faults import SLOW as FAULTS_SLOW
from test_sweep_faults import _group_alive

from rodfall.sweep import CampaignInterrupted, load_campaign, parse_spec, run_campaign

pytestmark = pytest.mark.skipif(not hasattr(signal, "SIGKILL"), reason="POSIX signals")
#: Runs long enough (~0.5 s each on an idle 2-core machine) that the interrupt lands
#: mid-campaign: with T = 20 the 12 runs took 1.1 s and could finish before it.
SLOW = {**FAULTS_SLOW, "T": 100.0}


def _default_sigint() -> None:
    signal.signal(signal.SIGINT, signal.SIG_DFL)


@pytest.fixture(scope="module")
def slow_reference(tmp_path_factory):
    out = tmp_path_factory.mktemp("ref")
    assert run_campaign(parse_spec({"sweep": dict(SLOW)}), out, workers=1).complete
    return out


@pytest.mark.parametrize(("workers", "lanes"), [(1, False), (2, False), (1, True)])
def test_ctrl_c_stops_cleanly_says_what_is_done_and_the_rerun_completes(
        tmp_path, slow_reference, workers, lanes):
    spec_file = tmp_path / "campaign.toml"
    spec_file.write_text(toml_text(SLOW))
    out = tmp_path / "out"
    command = [sys.executable, "-m", "rodfall.cli", "sweep", "run", str(spec_file), "--out",
               str(out), "--workers", str(workers), "--no-progress",
               "--lanes" if lanes else "--no-lanes"]
    # a terminal's foreground job handles SIGINT; a job started in the background of a
    # non-interactive shell (`cmd &`, as a CI runner may start the suite) inherits it
    # ignored, and Python then keeps ignoring it: give the child the terminal's default
    proc = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            text=True, start_new_session=True, preexec_fn=_default_sigint)
    try:
        deadline = time.monotonic() + 120
        while len([p for p in (out / "runs").glob("[0-9a-f]*.h5")]) < 3:
            assert proc.poll() is None, proc.communicate()[0]
            assert time.monotonic() < deadline
            time.sleep(0.02)
        os.killpg(proc.pid, signal.SIGINT)
        output, _ = proc.communicate(timeout=60)
    finally:
        if _group_alive(proc.pid):
            os.killpg(proc.pid, signal.SIGKILL)
    assert proc.returncode == 130, output
    assert "Traceback" not in output, output
    assert "KeyboardInterrupt" not in output, output
    (line,) = [x for x in output.splitlines() if "interrupted" in x]
    m = re.search(r"(\d+) of 12 runs done \((\d+) in this session\), (\d+) failed, (\d+) in "
                  r"flight \(discarded\), (\d+) not started", line)
    assert m, line
    done, _session, failed, in_flight, left = map(int, m.groups())
    assert failed == 0, line
    assert 3 <= done < 12, line
    assert done + in_flight + left == 12, line
    # one run per worker in flight, or in lanes up to 16 (a batch's runs in hand)
    assert in_flight <= (16 if lanes else 1) * workers
    assert "rerun the same command" in line
    deadline = time.monotonic() + 15
    while _group_alive(proc.pid) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not _group_alive(proc.pid), "worker processes outlived the interrupted driver"
    campaign = load_campaign(out)
    assert campaign.status()["done"] == done
    assert campaign.status()["temporary"] == 0
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["sessions"][-1]["status"] == "interrupted"
    assert manifest["sessions"][-1]["n_done"] == _session

    rerun = subprocess.run(command, capture_output=True, text=True, timeout=300)
    assert rerun.returncode == 0, rerun.stdout + rerun.stderr
    assert f"{12 - done} run, {done} already done, 0 failed, of 12" in rerun.stdout
    assert assert_same_runs(slow_reference, out) == 12


def test_a_ctrl_c_while_a_finished_run_is_booked_still_counts_it(tmp_path, monkeypatch):
    """The interrupt can land while the driver books a run whose file is already in place
    (here: while it clears the run's old failure record, the first I/O after the outcome
    arrives). The report and the manifest must count that run as done, as the rerun will:
    under load the suite's Ctrl-C test once saw 3 files on disk and a report of 2."""
    import rodfall.sweep.session as session

    calls = []

    def clear_then_interrupt(out, run_id):
        calls.append(run_id)
        if len(calls) == 2:
            raise KeyboardInterrupt

    monkeypatch.setattr(session, "clear_failure", clear_then_interrupt)
    out = tmp_path / "out"
    with pytest.raises(CampaignInterrupted) as info:  # one by one: a run's outcome each
        run_campaign(parse_spec({"sweep": dict(TINY)}), out, workers=1, lanes=False)
    report = info.value.report
    on_disk = load_campaign(out).status()["done"]
    assert on_disk == 2
    assert report.n_done == 2
    assert report.n_in_flight == 0
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["sessions"][-1]["status"] == "interrupted"
    assert manifest["sessions"][-1]["n_done"] == 2
