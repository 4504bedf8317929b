"""`rodfall animate` on files that are no rodfall run: one line saying so, no traceback."""

from __future__ import annotations

import h5py
import numpy as np
import pytest
from click.testing import CliRunner

from rodfall.cli.figures import animate


def _foreign_hdf5(path):
    with h5py.File(path, "w") as f:
        f.create_dataset("data", data=np.arange(10.0))
        f.attrs["creator"] = "some other program"


def _rodfall_without_samples(path):
    with h5py.File(path, "w") as f:
        f.attrs["format"] = "rodfall-trajectory"


@pytest.mark.parametrize(("make", "says"), [
    (_foreign_hdf5, "is not a rodfall run file (an HDF5 file without rodfall's 'format'"),
    (lambda p: p.write_bytes(b"just text\n"), "is not a readable HDF5 file"),
    (_rodfall_without_samples, "damaged rodfall run file"),
])
def test_animate_on_a_file_that_is_no_rodfall_run_says_so_in_one_line(tmp_path, make, says):
    run_file = tmp_path / "other.h5"
    make(run_file)
    result = CliRunner().invoke(animate, [str(run_file), "--out", str(tmp_path / "a.gif")])
    assert result.exit_code == 1, result.output
    assert result.output.count("\n") == 1, result.output
    assert result.output.startswith("Error: "), result.output
    assert says in result.output
    assert str(run_file) in result.output
    assert "Traceback" not in result.output
    assert not (tmp_path / "a.gif").exists()
