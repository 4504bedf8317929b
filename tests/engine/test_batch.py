"""Runs in lanes (`simulate_many`, `simulate_batch`) are `simulate`'s runs, to the last bit.

The lanes take the contact steps of up to LANES runs at once; everything else is the
driver's, run by run. Each test compares every sample, the final state and every step
counter with ``simulate`` (or with the pinned checksums), and checks that the lanes did
take the contact steps, so that an identity does not pass by the lanes standing idle.
"""

import numpy as np
import pytest

import rodfall
from rodfall import batch, engine
from rodfall._kernels import workspace
from rodfall.batch import LANES, MIN_BUSY, batchable, simulate_batch, simulate_many
from rodfall.methods import ALGORITHM_VERSIONS

from .test_checksums import CASES, PINNED, trajectory_digest

TIMING = ("wall_seconds", "cpu_seconds", "batch", "lane_steps")


def assert_same_run(batched: rodfall.Trajectory, alone: rodfall.Trajectory) -> None:
    for name in ("t", "x", "y", "theta", "vx", "vy", "omega", "n_contacts", "final_state"):
        np.testing.assert_array_equal(getattr(batched, name), getattr(alone, name),
                                      err_msg=name)
    assert (batched.outcome, batched.trapped, batched.t_end, batched.seed) == (
        alone.outcome, alone.trapped, alone.t_end, alone.seed)
    assert ({k: v for k, v in batched.stats.items() if k not in TIMING}
            == {k: v for k, v in alone.stats.items() if k not in TIMING})


def dense_runs(n: int, T: float = 20.0) -> list[dict]:
    """``n`` contact-dominated runs of three conditions, exact and velocity Verlet."""
    conditions = [{"l": 30.0, "rho_l2": 30.0}, {"l": 100.0, "rho_l2": 100.0},
                  {"l": 10.0, "rho_l2": 10.0}]
    return [{"params": rodfall.Params(**conditions[i % 3]), "seed": 40 + i, "T": T,
             "method": "verlet" if i % 4 == 3 else "exact"} for i in range(n)]


def test_runs_of_mixed_conditions_and_methods_are_simulates_runs():
    runs = dense_runs(2 * LANES)
    got = dict(simulate_many(runs))
    assert sorted(got) == list(range(len(runs)))
    lane_steps = contact_steps = 0
    for i, spec in enumerate(runs):
        assert got[i].stats["batch"] is True
        assert_same_run(got[i], rodfall.simulate(**spec))
        lane_steps += got[i].stats["lane_steps"]
        contact_steps += got[i].stats["contact_steps"]
    # the lanes took a good part (the last runs, fewer than MIN_BUSY, go one by one)
    assert lane_steps > 0.3 * contact_steps


@pytest.mark.parametrize("method", ["exact", "verlet"])
def test_the_pinned_cases_in_lanes_give_the_pinned_checksums(method):
    """The checksum cases of the batchable methods, each with LANES - 1 companions that
    keep the lanes busy, reproduce the checksums pinned for ``simulate``."""
    version = ALGORITHM_VERSIONS[method]
    cases = [c for c in CASES if c[0] == method and "mu" not in c[1]]
    pinned = [d for c, d in zip((c for c in CASES if c[0] == method), PINNED[(method, version)],
                                strict=True) if "mu" not in c[1]]
    companions = dense_runs(LANES - 1)
    for (_, fields, seed, T), digest in zip(cases, pinned, strict=True):
        runs = [{"params": rodfall.Params(**fields), "seed": seed, "T": T, "method": method},
                *companions]
        traj = dict(simulate_many(runs))[0]
        assert traj.stats["lane_steps"] > 0
        assert trajectory_digest(traj) == digest


def test_chunk_boundaries_and_growing_lists_inside_a_batch(monkeypatch):
    """Chunks of 0.1 time units (simulate's chunk boundaries move trajectories, so the
    batch must keep them) and list buffers of one obstacle (runs leave the batch to grow
    them and come back)."""
    monkeypatch.setattr(engine, "CHUNK_STEPS", 100_003)
    monkeypatch.setattr(workspace, "LIST_CAPACITY", 1)
    runs = dense_runs(LANES, T=3.0)
    alone = [rodfall.simulate(**spec) for spec in runs]
    got = dict(simulate_many(runs))
    for i in range(len(runs)):
        assert_same_run(got[i], alone[i])
    assert sum(t.stats["lane_steps"] for t in got.values()) > 0
    assert min(t.stats["far_list_builds"] for t in alone) >= 29  # a rebuild per chunk


def test_trapped_runs_end_in_the_batch_and_free_their_lanes(monkeypatch):
    """Runs that trap (the trapping rule counted in lanes: every run in hand stays in
    them, MIN_BUSY = 1) end early; their lanes take the next runs."""
    monkeypatch.setattr(batch, "MIN_BUSY", 1)
    p = rodfall.Params(l=30.0, rho_l2=30.0)
    seeds = [1, 2, *range(60, 60 + LANES)]  # 1 and 2 trap (the pinned cases)
    got = simulate_batch(p, seeds, T=300.0)
    assert [t.seed for t in got] == seeds
    assert got[0].trapped
    assert got[1].trapped
    for traj in got[:4]:
        assert traj.stats["lane_steps"] > 0.9 * traj.stats["contact_steps"]
        assert_same_run(traj, rodfall.simulate(p, traj.seed, T=300.0))


def test_a_run_with_no_free_start_is_its_outcome_not_the_batchs():
    """A field with no room for the rod is that run's SimulationError; the others run.
    ``simulate_batch`` raises it, naming the seed."""
    crowded = rodfall.Params(l=10.0, rho_l2=300.0, allow_dense=True, box_factor=10.0)
    good = dense_runs(2)
    got = dict(simulate_many([{"params": crowded, "seed": 1, "T": 1.0}, *good]))
    assert isinstance(got[0], rodfall.SimulationError)
    assert_same_run(got[1], rodfall.simulate(**good[0]))
    with pytest.raises(rodfall.SimulationError, match="seed 1"):
        simulate_batch(crowded, [1], T=1.0)


def test_what_the_lanes_do_not_take_runs_alone_with_the_same_results():
    fast = {"params": rodfall.Params(l=30.0, rho_l2=30.0), "seed": 1, "T": 5.0,
            "method": "fast"}
    friction = {"params": rodfall.Params(l=30.0, rho_l2=30.0, mu=0.3), "seed": 5, "T": 5.0}
    assert not batchable(fast["params"], "fast")
    assert not batchable(friction["params"], "exact")
    got = dict(simulate_many([fast, friction, *dense_runs(MIN_BUSY)]))
    assert "batch" not in got[0].stats
    assert "batch" not in got[1].stats
    assert_same_run(got[0], rodfall.simulate(**fast))
    assert_same_run(got[1], rodfall.simulate(**friction))


def test_bad_runs_are_refused_when_they_are_set_up():
    with pytest.raises(TypeError, match="'params'"):
        list(simulate_many([{"seed": 1}]))
    with pytest.raises(TypeError, match="keys"):
        list(simulate_many([{"params": rodfall.Params(l=30.0, rho_l2=5.0), "dt": 1e-6}]))
    with pytest.raises(rodfall.ParameterError, match="seed"):
        simulate_batch(rodfall.Params(l=30.0, rho_l2=5.0), [-1], T=1.0)
