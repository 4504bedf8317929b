"""Run identities of today's campaigns are pinned: a campaign started before the grid
could take any parameter as an axis resumes unchanged (same seeds, same run files).

The values were recorded from the three-axis code (commit 5b958b9), before any change.
"""

from __future__ import annotations

import hashlib

import pytest

from rodfall.sweep import load_spec, plan_tasks, run_seed
from rodfall.sweep.plan import spec_hash

# (preset, spec hash, runs, sha256 of "run_id:seed;" over the planned runs in order)
PINNED_PRESETS = [
    ("paper", "fa183fc81cacacb4", 4768, "5b1a3457e1ca7b1d"),
    ("paper-fast", "90bee512e1c9199a", 4768, "0ce02911408ec5cb"),
    ("friction", "aa589ab53f235e16", 14304, "2ea4ca5abf215d29"),
    ("demo", "00359818ec043bc5", 128, "be89e2b7849acf36"),
    ("fig2", "60a24a1e94aa3094", 256, "ee823dec1e19f575"),
]

# (index in the paper preset's plan, (l, rho_l2, mu, realization), seed, run id)
PINNED_PAPER_RUNS = [
    (0, (10.0, 0.05, 0.0, 0), 1326000257590156651, "b1058b5271b2b7d6c753512902c0d595"),
    (1, (10.0, 0.05, 0.0, 1), 8309443738500825315, "3bffbf2f0942a7b28a6c3d901155e99d"),
    (2384, (1000.0, 0.05, 0.0, 16), 5088426232148950937, "d4914b2a78589924fb2bea01d01bb2fc"),
    (4767, (10000.0, 500.0, 0.0, 31), 6430538391156340314, "82ec2aaceafea8273356c88afe07bd02"),
]


def test_paper_preset_runs_keep_their_seeds_and_files(tmp_path):
    tasks = plan_tasks(load_spec("paper"), tmp_path)
    for index, point, seed, rid in PINNED_PAPER_RUNS:
        task = tasks[index]
        assert (task.point.l, task.point.rho_l2, task.point.mu, task.point.realization) == point
        assert (task.seed, task.run_id) == (seed, rid)
        assert run_seed(2026, *point) == seed


@pytest.mark.parametrize(("name", "hash_", "n_runs", "digest"), PINNED_PRESETS)
def test_preset_plans_are_unchanged(tmp_path, name, hash_, n_runs, digest):
    spec = load_spec(name)
    tasks = plan_tasks(spec, tmp_path)
    text = "".join(f"{t.run_id}:{t.seed};" for t in tasks)
    assert len(tasks) == n_runs
    assert hashlib.sha256(text.encode()).hexdigest()[:16] == digest
    assert spec_hash(spec) == hash_
