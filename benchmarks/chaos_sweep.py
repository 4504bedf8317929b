"""Chaos test of campaigns: random SIGKILLs of the driver and of workers, resumed.

For each backend (a local process pool, and a Dask ``distributed.LocalCluster`` with
2 worker processes), runs a small campaign with ``rodfall sweep run`` in a subprocess and
SIGKILLs either the driver with its whole process group (workers included) or one
worker process (a pool worker, or a Dask worker that its nanny then restarts), at a
random moment 0-1.5 s after the session's next finished run, so that runs are in flight
and some are writing their files. After a driver kill the campaign is resumed by running
the same command again. When a campaign completes before the kills are spent, a new
round starts in a fresh directory. At the end of each round a clean resume finishes the
campaign, and its run files are compared with an uninterrupted campaign: every dataset
and the record's attributes byte for byte (not timestamps or wall times).

Reports kills survived (a round still completed afterwards), runs lost (planned runs
with no finished file at the end), temporary files left behind (right after each kill,
and at the end), processes outliving a killed driver, and whether every round is
byte-identical to the clean campaign. Prints JSON (and writes it with ``--json``).

    nice -n 2 .venv/bin/python benchmarks/chaos_sweep.py --kills 12 \\
        --json benchmarks/results/chaos_sweep.json
"""

from __future__ import annotations

import argparse
import json
import logging
import os
import random
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import h5py
import numpy as np
import psutil

from rodfall.sweep import load_campaign, parse_spec, plan_tasks, run_campaign
from rodfall.sweep.storage import temp_files

#: The campaign: 16 runs of T = 30 at l = 30 (rho l^2 = 40 is cut: rho d l > 1), a few
#: tenths of a second each.
SWEEP = {"l": [30], "rho_l2": [5.0, 20.0, 40.0], "realizations": 8, "T": 30.0,
         "sample_dt": 0.01, "store_dt": 0.1, "seed": 2027}
#: Seconds after which a session that should finish on its own counts as hung.
HANG_S = 300
#: Most seconds to wait for a session's next finished run before killing anyway.
PROGRESS_S = 20.0


def toml_text(sweep: dict[str, Any]) -> str:
    def value(v: Any) -> str:
        return "[" + ", ".join(map(repr, v)) + "]" if isinstance(v, list) else repr(v)
    return "[sweep]\n" + "".join(f"{k} = {value(v)}\n" for k, v in sweep.items())


def run_arrays(path: Path) -> dict[str, bytes]:
    """Every dataset of a run file and the record's attributes (what must not change)."""
    arrays: dict[str, bytes] = {}
    with h5py.File(path, "r") as f:
        f.visititems(lambda name, obj: arrays.__setitem__(
            name, np.asarray(obj[()]).tobytes()) if isinstance(obj, h5py.Dataset) else None)
        for key, value in f["record"].attrs.items():
            arrays[f"record@{key}"] = np.asarray(value).tobytes()
        for key in ("trapped", "t_trap", "y_trap", "t_end", "seed", "run_id", "state_point",
                    "params", "algorithm_version"):
            arrays[f"@{key}"] = np.asarray(f.attrs[key]).tobytes()
    return arrays


def compare(reference: Path, out: Path) -> dict[str, Any]:
    names = sorted(p.name for p in (reference / "runs").glob("[0-9a-f]*.h5"))
    got = sorted(p.name for p in (out / "runs").glob("[0-9a-f]*.h5"))
    differing = [n for n in names if n in got and
                 run_arrays(reference / "runs" / n) != run_arrays(out / "runs" / n)]
    return {"identical": names == got and not differing, "files_compared": len(names),
            "missing": len(set(names) - set(got)), "extra": len(set(got) - set(names)),
            "differing": differing}


def finished(out: Path) -> int:
    return len(list((out / "runs").glob("[0-9a-f]*.h5")))


def group_alive(pgid: int) -> bool:
    try:
        os.killpg(pgid, 0)
    except ProcessLookupError:
        return False
    return True


def pool_workers(driver: int) -> list[int]:
    """The driver's pool worker processes (not the resource tracker)."""
    try:
        children = psutil.Process(driver).children(recursive=True)
    except psutil.NoSuchProcess:
        return []
    pids = []
    for child in children:
        try:
            cmd = " ".join(child.cmdline())
        except psutil.Error:
            continue
        if "spawn_main" in cmd:
            pids.append(child.pid)
    return pids


class Chaos:
    def __init__(self, backend: str, spec_file: Path, reference: Path, root: Path,
                 rng: random.Random, cluster: Any) -> None:
        self.backend, self.spec_file, self.reference = backend, spec_file, reference
        self.root, self.rng, self.cluster = root, rng, cluster
        self.scheduler = cluster.scheduler_address if cluster is not None else None
        self.kills: list[dict[str, Any]] = []
        self.rounds: list[dict[str, Any]] = []
        self.sessions = 0
        self.outlived = 0
        self.hangs = 0  # sessions that did not end within HANG_S (killed, then resumed)
        self.worker_shortfalls = 0  # Dask sessions started with fewer than 2 workers

    def command(self, out: Path) -> list[str]:
        cmd = [sys.executable, "-m", "rodfall.cli", "sweep", "run", str(self.spec_file),
               "--out", str(out), "--no-progress", "--workers", "2"]
        return cmd + (["--scheduler", self.scheduler] if self.scheduler else [])

    def start(self, out: Path) -> subprocess.Popen[bytes]:
        if self.backend == "dask":  # a killed Dask worker is restarted by its nanny
            deadline = time.monotonic() + 60
            while len(self.workers(0)) < 2 and time.monotonic() < deadline:
                time.sleep(0.1)
            self.worker_shortfalls += len(self.workers(0)) < 2
        self.sessions += 1
        with open(out.with_suffix(".log"), "ab") as log:  # the child keeps its own copy
            return subprocess.Popen(self.command(out), stdout=log, stderr=subprocess.STDOUT,
                                    start_new_session=True)

    def workers(self, driver: int) -> list[int]:
        if self.backend == "pool":
            return pool_workers(driver)
        return [pid for nanny in self.cluster.workers.values() if (pid := nanny.pid)]

    def kill(self, proc: subprocess.Popen[bytes], out: Path, t0: float) -> None:
        kind = self.rng.choice(["driver", "worker"])
        workers = self.workers(proc.pid) if kind == "worker" else []
        if kind == "worker" and not workers:
            kind = "driver"
        done = finished(out)
        if kind == "driver":
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
            deadline = time.monotonic() + 15
            while group_alive(proc.pid) and time.monotonic() < deadline:
                time.sleep(0.05)
            if group_alive(proc.pid):
                self.outlived += 1
                os.killpg(proc.pid, signal.SIGKILL)
        else:
            victim = self.rng.choice(workers)
            os.kill(victim, signal.SIGKILL)
        time.sleep(0.2)
        self.kills.append({"kind": kind, "t": round(time.monotonic() - t0, 2),
                           "runs_done": done, "temp_files": len(temp_files(out)),
                           "workers_before": len(workers) if kind == "worker" else None,
                           "driver_exited": proc.poll() is not None})
        print(f"{self.backend}: kill {len(self.kills)}: {self.kills[-1]}", file=sys.stderr,
              flush=True)

    def round(self, index: int, kills: int) -> None:
        """Kill until ``kills`` are spent or the campaign completes, then finish it."""
        out = self.root / f"{self.backend}-{index}"
        t0 = time.monotonic()
        n_before = len(self.kills)
        complete_early = False
        proc = self.start(out)
        while len(self.kills) - n_before < kills:
            # kill while runs are in flight: once the session has finished a run (or
            # after PROGRESS_S), a random 0-1.5 s later
            done = finished(out)
            deadline = time.monotonic() + PROGRESS_S
            while (finished(out) == done and time.monotonic() < deadline
                   and proc.poll() is None):
                time.sleep(0.02)
            deadline = time.monotonic() + self.rng.uniform(0.0, 1.5)
            while time.monotonic() < deadline and proc.poll() is None:
                time.sleep(0.02)
            if proc.poll() is not None:  # it ended (complete, or runs failed): resume
                if proc.returncode == 0:
                    complete_early = True
                    break
                proc = self.start(out)
                continue
            self.kill(proc, out, t0)
            if proc.poll() is not None:
                proc = self.start(out)
        try:
            proc.wait(timeout=HANG_S)
        except subprocess.TimeoutExpired:
            self.hangs += 1
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
        temp_before_final = len(temp_files(out))
        final = subprocess.run(self.command(out), capture_output=True, text=True,
                               timeout=HANG_S)
        self.sessions += 1
        status = load_campaign(out).status()
        self.rounds.append({
            "dir": out.name, "kills": len(self.kills) - n_before,
            "completed_before_kills_spent": complete_early,
            "final_resume_rc": final.returncode, "final_resume": final.stdout.strip(),
            "runs_lost": status["planned"] - status["done"],
            "temp_files_before_final_resume": temp_before_final,
            "temp_files_left": status["temporary"], **compare(self.reference, out),
            "wall_s": round(time.monotonic() - t0, 1)})


def chaos(backend: str, n_kills: int, spec_file: Path, reference: Path, root: Path,
          rng: random.Random) -> dict[str, Any]:
    cluster = client = None
    if backend == "dask":
        from distributed import Client, LocalCluster

        cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                               dashboard_address=None, silence_logs=logging.CRITICAL)
        client = Client(cluster)
    try:
        c = Chaos(backend, spec_file, reference, root, rng, cluster)
        index = 0
        while len(c.kills) < n_kills:
            c.round(index, n_kills - len(c.kills))
            index += 1
    finally:
        if client is not None:
            client.close()
        if cluster is not None:
            cluster.close()
    survived = sum(r["kills"] for r in c.rounds if r["final_resume_rc"] == 0
                   and r["runs_lost"] == 0)
    return {
        "backend": backend, "kills": len(c.kills),
        "kills_by_kind": {k: sum(x["kind"] == k for x in c.kills) for k in ("driver", "worker")},
        "kills_survived": survived, "rounds": len(c.rounds), "sessions": c.sessions,
        "runs_lost": sum(r["runs_lost"] for r in c.rounds),
        "temp_files_right_after_kills": sum(k["temp_files"] for k in c.kills),
        "temp_files_left_at_end": sum(r["temp_files_left"] for r in c.rounds),
        "processes_outliving_a_killed_driver": c.outlived,
        "sessions_hung": c.hangs, "dask_sessions_short_of_workers": c.worker_shortfalls,
        "byte_identical": all(r["identical"] for r in c.rounds),
        "round_details": c.rounds, "kill_details": c.kills}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--kills", type=int, default=12, help="SIGKILLs per backend")
    ap.add_argument("--backends", default="pool,dask")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--json", type=Path, default=None)
    ap.add_argument("--keep", action="store_true", help="keep the campaign directories")
    args = ap.parse_args()
    rng = random.Random(args.seed)
    root = Path(tempfile.mkdtemp(prefix="rodfall-chaos-"))
    t0 = time.monotonic()
    try:
        spec_file = root / "campaign.toml"
        spec_file.write_text(toml_text(SWEEP))
        spec = parse_spec({"sweep": dict(SWEEP)})
        reference = root / "clean"
        clean = run_campaign(spec, reference, workers=2)
        assert clean.complete
        assert clean.n_done == len(plan_tasks(spec, reference))
        results = [chaos(b, args.kills, spec_file, reference, root, rng)
                   for b in args.backends.split(",")]
        report = {
            "campaign": SWEEP, "runs": clean.n_done, "clean_wall_s": round(clean.wall_seconds, 1),
            "seed": args.seed, "host_cpus": os.cpu_count(),
            "kills": sum(r["kills"] for r in results),
            "kills_survived": sum(r["kills_survived"] for r in results),
            "runs_lost": sum(r["runs_lost"] for r in results),
            "temp_files_left_at_end": sum(r["temp_files_left_at_end"] for r in results),
            "byte_identical": all(r["byte_identical"] for r in results),
            "wall_s": round(time.monotonic() - t0, 1), "backends": results}
    finally:
        if not args.keep:
            shutil.rmtree(root, ignore_errors=True)
    text = json.dumps(report, indent=1)
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(text + "\n")
    summary = {k: v for k, v in report.items() if k != "backends"}
    for r in results:
        summary[r["backend"]] = {k: v for k, v in r.items()
                                 if k not in ("round_details", "kill_details")}
    print(json.dumps(summary, indent=1))


if __name__ == "__main__":
    main()
