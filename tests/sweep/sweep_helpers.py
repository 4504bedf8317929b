"""Shared helpers of the sweep tests: tiny campaigns and run-file comparison.

(A uniquely named module, not ``conftest``: other test folders have their own conftest.)
"""

from __future__ import annotations

from pathlib import Path

import h5py
import numpy as np

#: A dozen runs of a few time units: milliseconds each once numba is warm.
TINY = {"l": [10, 30], "rho_l2": [2.0, 8.0], "realizations": 3, "T": 3.0,
        "sample_dt": 0.01, "store_dt": 0.1, "seed": 11}


def toml_text(sweep: dict) -> str:
    """A [sweep] table in TOML (numbers and lists only)."""
    def value(v):
        return "[" + ", ".join(map(repr, v)) + "]" if isinstance(v, list) else repr(v)
    return "[sweep]\n" + "".join(f"{k} = {value(v)}\n" for k, v in sweep.items())


def run_arrays(path: Path) -> dict[str, np.ndarray]:
    """Every dataset of a run file and the record's attributes, by name."""
    arrays: dict[str, np.ndarray] = {}
    with h5py.File(path, "r") as f:
        f.visititems(lambda name, obj: arrays.__setitem__(name, obj[()])
                     if isinstance(obj, h5py.Dataset) else None)
        for key, value in f["record"].attrs.items():
            arrays[f"record@{key}"] = np.asarray(value)
        for key in ("trapped", "t_trap", "y_trap", "t_end", "seed", "run_id", "state_point"):
            arrays[f"@{key}"] = np.asarray(f.attrs[key])
    return arrays


def assert_same_runs(a: Path, b: Path, names: list[str] | None = None) -> int:
    """Same run files in two campaign dirs, with byte-identical arrays; returns the count.

    With ``names``, only those files are compared (both dirs may hold others)."""
    if names is None:
        names = sorted(p.name for p in (a / "runs").glob("*.h5"))
        assert names == sorted(p.name for p in (b / "runs").glob("*.h5"))
    for name in names:
        x, y = run_arrays(a / "runs" / name), run_arrays(b / "runs" / name)
        assert x.keys() == y.keys(), name
        for key in x:
            assert x[key].dtype == y[key].dtype, f"{name}: {key} differs"
            assert x[key].tobytes() == y[key].tobytes(), f"{name}: {key} differs"
    return len(names)
