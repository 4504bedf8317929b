"""Killing the driver with SIGKILL part-way, then rerunning (real processes)."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

import pytest
from sweep_helpers import TINY, assert_same_runs, toml_text

from rodfall.sweep import load_campaign, parse_spec, plan_tasks, run_campaign

pytestmark = pytest.mark.skipif(not hasattr(signal, "SIGKILL"), reason="POSIX signals")

#: Runs of about a tenth of a second or more, so that the kill lands part-way.
SLOW = {**TINY, "l": [30], "rho_l2": [5.0, 20.0], "realizations": 6, "T": 20.0}


def _group_alive(pgid: int) -> bool:
    try:
        os.killpg(pgid, 0)
    except ProcessLookupError:
        return False
    return True


def test_driver_killed_then_rerun_gives_the_uninterrupted_campaign(tmp_path):
    spec = parse_spec({"sweep": dict(SLOW)})
    run_campaign(spec, tmp_path / "ref", workers=1)
    spec_file = tmp_path / "campaign.toml"
    spec_file.write_text(toml_text(SLOW))
    out = tmp_path / "out"
    with open(tmp_path / "driver.log", "w") as log:
        proc = subprocess.Popen(
            [sys.executable, "-m", "rodfall.cli", "sweep", "run", str(spec_file), "--out",
             str(out), "--workers", "2", "--no-progress"],
            stdout=log, stderr=subprocess.STDOUT, start_new_session=True)
        try:
            deadline = time.monotonic() + 120
            while len(list((out / "runs").glob("*.h5"))) < 3:
                assert proc.poll() is None, (tmp_path / "driver.log").read_text()
                assert time.monotonic() < deadline
                time.sleep(0.02)
            os.kill(proc.pid, signal.SIGKILL)
            proc.wait(timeout=10)
            # the pool's workers notice their driver is gone and exit
            deadline = time.monotonic() + 15
            while _group_alive(proc.pid) and time.monotonic() < deadline:
                time.sleep(0.1)
            assert not _group_alive(proc.pid), "worker processes outlived the killed driver"
        finally:
            if _group_alive(proc.pid):
                os.killpg(proc.pid, signal.SIGKILL)
    campaign = load_campaign(out)
    before = campaign.status()
    assert 3 <= before["done"] < 12, before
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["sessions"][-1]["status"] == "running"  # never got to record its end

    report = run_campaign(spec, out, workers=2)
    assert report.complete
    assert report.n_skipped == before["done"]
    assert report.n_done == 12 - before["done"]
    names = sorted(p.name for p in (out / "runs").iterdir())
    assert names == sorted(f"{t.run_id}.h5" for t in plan_tasks(spec, out))  # no temp files
    assert assert_same_runs(tmp_path / "ref", out) == 12
    assert load_campaign(out).status()["done"] == 12


def test_pool_worker_killed_mid_campaign_still_completes(tmp_path):
    spec = parse_spec({"sweep": {**TINY, "T": 12.0}})
    run_campaign(spec, tmp_path / "ref", workers=1)
    killed = []

    def kill_worker(outcome):
        if not killed:  # the pool's other worker is busy with a run: it is lost, then redone
            os.kill(outcome.pid, signal.SIGKILL)
            killed.append(outcome.pid)

    report = run_campaign(spec, tmp_path / "pool", workers=2, on_outcome=kill_worker)
    assert killed
    assert killed[0] != os.getpid()
    assert report.complete, report
    assert report.n_failed == 0, report
    assert report.n_done == 12, report
    assert load_campaign(tmp_path / "pool").status()["temporary"] == 0  # removed at the end
    assert assert_same_runs(tmp_path / "ref", tmp_path / "pool") == 12
