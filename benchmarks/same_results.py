"""Are two exports of one campaign the same results? Run by run, and kernel CPU by length.

Run: ``python benchmarks/same_results.py A.h5 B.h5``. Matches runs by ``run_id`` and
reports, for each record column, whether it is identical (the lag sums of ``C`` are
reassociated, so ``C`` is compared to 1e-10: exports made with the FFT, before the direct
lag sums, differ from later ones by up to 3e-11), then each export's kernel CPU seconds
(``runs/cpu_seconds``) by rod length. For a rerun of a campaign on new code that is
meant not to move any trajectory.
"""

from __future__ import annotations

import sys
from typing import Any

import h5py
import numpy as np


def _load(path: str) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    with h5py.File(path, "r") as f:
        ids = f["runs/run_id"][()]
        order = np.argsort(ids)
        runs = {name: f["runs"][name][()][order] for name in ("run_id", "l", "cpu_seconds")}
        records: dict[str, Any] = {}  # ragged columns as lists of arrays
        for name, item in f["records"].items():
            if isinstance(item, h5py.Group):  # ragged: offsets and values
                offsets, values = item["offsets"][()], item["values"][()]
                records[name] = [values[offsets[i]:offsets[i + 1]] for i in order]
            else:
                records[name] = item[()][order]
    return runs, records


def main(a: str, b: str) -> int:
    runs_a, rec_a = _load(a)
    runs_b, rec_b = _load(b)
    if not np.array_equal(runs_a["run_id"], runs_b["run_id"]):
        print("the exports hold different runs")
        return 1
    same = True
    for name in sorted(rec_a):
        x, y = rec_a[name], rec_b[name]
        if isinstance(x, list):
            if any(u.shape != v.shape for u, v in zip(x, y, strict=True)):
                print(f"{name}: lengths differ")
                same = False
                continue
            worst = max((np.nanmax(np.abs(u - v)) if u.size else 0.0 for u, v in zip(x, y,
                         strict=True)), default=0.0)
        else:
            equal = np.array_equal(x, y, equal_nan=x.dtype.kind == "f")
            worst = 0.0 if equal else float(np.nanmax(np.abs(x.astype(float) - y)))
        tolerance = 1e-10 if name == "C" else 0.0
        print(f"{name}: {'identical' if worst == 0 else f'largest difference {worst:.2e}'}")
        same &= worst <= tolerance
    print("kernel CPU seconds by l:  l  A  B  A/B")
    for length in np.unique(runs_a["l"]):
        pick = runs_a["l"] == length
        ca, cb = runs_a["cpu_seconds"][pick].sum(), runs_b["cpu_seconds"][pick].sum()
        print(f"  {length:g}  {ca:.1f}  {cb:.1f}  {ca / cb:.2f}")
    ta, tb = runs_a["cpu_seconds"].sum(), runs_b["cpu_seconds"].sum()
    print(f"  all  {ta:.1f}  {tb:.1f}  {ta / tb:.2f}")
    print("same results" if same else "DIFFERENT results")
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1], sys.argv[2]))
