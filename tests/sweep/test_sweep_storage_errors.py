"""The disk full or the directory read-only while runs are written; damaged run files.

A run whose file cannot be written for a reason that every further run shares (ENOSPC,
EDQUOT, EROFS, EACCES, EPERM) is recorded as failed with the reason and stops the
campaign; nothing partial counts as done, and a rerun once the directory is writable
gives the uninterrupted campaign. ENOSPC is simulated by monkeypatching the writer (no
small file system here); the read-only directory is real (``chattr +i`` binds root too).
"""

from __future__ import annotations

import errno
import os
import shutil
import subprocess

import h5py
import pytest
from click.testing import CliRunner
from sweep_helpers import TINY, assert_same_runs, toml_text

from rodfall.sweep import load_campaign, run_campaign, storage
from rodfall.sweep.storage import storage_errno


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    from rodfall.sweep import parse_spec

    out = tmp_path_factory.mktemp("ref")
    assert run_campaign(parse_spec({"sweep": dict(TINY)}), out, workers=1).complete
    return out


def _disk_full_after(monkeypatch, n_ok: int, how: str) -> list[str]:
    """Let ``n_ok`` run files be written, then fail every write with ENOSPC."""
    calls: list[str] = []
    if how == "fsync":  # the whole temporary file is written, the flush fails
        real = storage._fsync

        def fsync(path):
            calls.append(str(path))
            if len(calls) > n_ok:
                raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(path))
            real(path)

        monkeypatch.setattr(storage, "_fsync", fsync)
    else:  # HDF5 fails part-way through the file: h5py's message, errno only in the text
        real_write = storage.Trajectory.to_group

        def to_group(self, group):
            path = group.file.filename
            calls.append(str(path))
            if len(calls) > n_ok:  # the file is open and partly written
                group.attrs["format"] = "rodfall-trajectory"
                raise OSError("Can't write data (file write failed: time = now, filename = "
                              f"'{path}', errno = 28, error message = 'No space left on "
                              "device', buf = 0x1, total write size = 4096)")
            return real_write(self, group)

        monkeypatch.setattr(storage.Trajectory, "to_group", to_group)
    return calls


def test_storage_errno_reads_oserror_and_h5py_messages():
    assert storage_errno(OSError(errno.EROFS, "Read-only file system")) == errno.EROFS
    assert storage_errno(OSError("Can't write data (errno = 28, error message = 'x')")) == 28
    assert storage_errno(OSError("something else")) == 0
    assert storage_errno(ValueError("errno = 28")) == 0


@pytest.mark.parametrize("how", ["fsync", "hdf5"])
def test_disk_full_records_the_run_failed_stops_and_the_rerun_completes(
        tiny_spec, tmp_path, monkeypatch, reference, how):
    out = tmp_path / "c"
    calls = _disk_full_after(monkeypatch, 3, how)
    report = run_campaign(tiny_spec, out, workers=1)
    assert (report.n_done, report.n_failed, report.n_in_flight) == (3, 1, 0), report
    assert len(calls) == 4  # stopped at the first full-disk error: nothing else attempted
    assert "No space left on device" in report.stopped
    assert "stopped" in report.stopped
    assert not report.complete
    assert report.n_left == 12 - 4
    runs = sorted(p.name for p in (out / "runs").iterdir())
    assert len(runs) == 3
    assert all(not n.startswith(".") for n in runs)
    campaign = load_campaign(out)
    assert campaign.status()["done"] == 3
    assert campaign.status()["temporary"] == 0
    (failure,) = campaign.failed().values()
    assert "No space left on device" in failure["error"]
    assert campaign.manifest["sessions"][-1]["status"] == "stopped"
    monkeypatch.undo()  # space freed
    again = run_campaign(tiny_spec, out, workers=1)
    assert again.complete
    assert (again.n_skipped, again.n_done) == (3, 9)
    assert load_campaign(out).failed() == {}
    assert assert_same_runs(reference, out) == 12


def test_cli_says_why_it_stopped_in_one_line(tmp_path, monkeypatch):
    from rodfall.cli.sweep import sweep

    spec_file = tmp_path / "campaign.toml"
    spec_file.write_text(toml_text(TINY))
    _disk_full_after(monkeypatch, 2, "fsync")
    result = CliRunner().invoke(sweep, ["run", str(spec_file), "--out", str(tmp_path / "c"),
                                        "-j", "1", "--no-progress"])
    assert result.exit_code == 1, result.output
    assert "Traceback" not in result.output
    (line,) = [x for x in result.output.splitlines() if x.startswith("Error:")]
    assert "No space left on device" in line
    assert "campaign stopped" in line
    assert "2 of 12 runs done" in line
    assert "1 failed" in line
    assert "rerun" in line


def _immutable(path, on: bool) -> bool:
    chattr = shutil.which("chattr")
    if chattr is None:
        return False
    done = subprocess.run([chattr, "+i" if on else "-i", str(path)], capture_output=True)
    return done.returncode == 0


def test_read_only_runs_directory_stops_the_pool_campaign(tiny_spec, tmp_path, reference):
    """A real read-only directory, written by real pool workers (root included)."""
    out = tmp_path / "c"
    (out / "runs").mkdir(parents=True)
    if not _immutable(out / "runs", True):
        pytest.skip("chattr +i is not available here")
    try:
        probe = out / "runs" / "probe"
        try:
            probe.write_bytes(b"")
            pytest.skip("an immutable directory is still writable here")
        except PermissionError:
            pass
        report = run_campaign(tiny_spec, out, workers=2)
    finally:
        _immutable(out / "runs", False)
    assert report.n_done == 0
    assert report.n_failed >= 1
    assert not report.complete
    assert "Operation not permitted" in report.stopped or "denied" in report.stopped
    assert list((out / "runs").iterdir()) == []
    assert len(load_campaign(out).failed()) == report.n_failed
    again = run_campaign(tiny_spec, out, workers=2)
    assert again.complete
    assert again.n_done == 12
    assert assert_same_runs(reference, out) == 12


def test_truncated_run_file_is_not_done_and_is_redone(tiny_spec, tmp_path, reference):
    out = tmp_path / "c"
    shutil.copytree(reference, out)
    files = sorted((out / "runs").glob("*.h5"))
    data = files[0].read_bytes()
    files[0].write_bytes(data[: len(data) // 2])           # cut in the middle
    with h5py.File(files[1], "a") as f:                     # complete, but no record
        del f["record"]
    files[2].write_bytes(b"\x89HDF\r\n\x1a\n" + b"\xff" * 64)  # a signature and garbage
    from rodfall.sweep.storage import is_finished

    assert [is_finished(p) for p in files[:4]] == [False, False, False, True]
    report = run_campaign(tiny_spec, out, workers=1)
    assert (report.n_done, report.n_skipped) == (3, 9)
    assert assert_same_runs(reference, out) == 12


def test_cli_on_an_unusable_directory_says_so_in_one_line(tmp_path):
    from rodfall.cli.sweep import sweep

    spec_file = tmp_path / "campaign.toml"
    spec_file.write_text(toml_text(TINY))
    blocker = tmp_path / "a-file"
    blocker.write_text("")
    result = CliRunner().invoke(sweep, ["run", str(spec_file), "--out", str(blocker / "c"),
                                        "--no-progress"])
    assert result.exit_code == 1, result.output
    assert "Traceback" not in result.output, result.output
    assert result.output.startswith("Error: cannot use ")
    assert result.output.count("\n") == 1
    assert "Not a directory" in result.output
