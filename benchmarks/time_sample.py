"""Wall time of one realization per condition of a campaign, run in this process.

Run: ``PYTHONPATH=<tree>/src python benchmarks/time_sample.py
validation/costs/campaigns/paper-sample-fast.toml`` (optionally ``taskset -c 0``). Every
run goes through the worker's whole path (field, start, kernels, run record, file), as
in a campaign, after one run to compile; the digest of the outcomes (end time, trapping,
trap distance, coarse velocities) must be equal between two trees for a timing of them
to compare like with like. Alternate the trees on one core with nothing else running.
"""

from __future__ import annotations

import hashlib
import sys
import tempfile
import time
from pathlib import Path

from rodfall.sweep.plan import plan_tasks
from rodfall.sweep.spec import load_spec
from rodfall.sweep.worker import execute_task


def main(source: str) -> None:
    out = Path(tempfile.mkdtemp())
    (out / "runs").mkdir()
    seen, tasks = set(), []
    for task in plan_tasks(load_spec(source), out):
        key = repr(sorted(task.params.items()))
        if key not in seen:
            seen.add(key)
            tasks.append(task)
    execute_task(tasks[0])  # compiles
    digest = hashlib.sha256()
    start, cpu = time.perf_counter(), time.process_time()
    for task in tasks:
        outcome = execute_task(task)
        if not outcome.ok or outcome.record is None:
            raise RuntimeError(outcome.error)
        rec = outcome.record
        digest.update(repr((rec["t_end"], rec["trapped"], rec["y_trap"],
                            rec["vbar_y"].tolist())).encode())
    print(f"{source}: {len(tasks)} runs, wall {time.perf_counter() - start:.1f} s, "
          f"cpu {time.process_time() - cpu:.1f} s, digest {digest.hexdigest()[:16]}")


if __name__ == "__main__":
    main(sys.argv[1])
