"""A resumed run is the run to the longer T, to the last bit (`rodfall.resume`).

Every comparison is with ``simulate`` of the same run to the new T in one go: every
sample, the final state, the trapping and every counter (the timings aside). The cases
are contact-dominated (``l = 30``, ``rho l^2 = 30``), so that a state that differed in
any bit, any list or spring not restored, or a jump rounded otherwise, would show.
"""

import dataclasses
import math
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import h5py
import numpy as np
import pytest
from click.testing import CliRunner

import rodfall
from rodfall import batch, engine
from rodfall.cli import main
from rodfall.trajectory import COLUMNS

DENSE = {"l": 30.0, "rho_l2": 30.0}
TIMING = ("wall_seconds", "cpu_seconds", "batch", "lane_steps")


def assert_same_run(got: rodfall.Trajectory, one: rodfall.Trajectory) -> None:
    for name in ("t", *COLUMNS, "n_contacts", "final_state"):
        np.testing.assert_array_equal(getattr(got, name), getattr(one, name), err_msg=name)
    assert (got.trapped, got.t_end, got.seed, got.sample_dt) == (
        one.trapped, one.t_end, one.seed, one.sample_dt)
    np.testing.assert_array_equal([got.t_trap, got.y_trap], [one.t_trap, one.y_trap])
    assert ({k: v for k, v in got.stats.items() if k not in TIMING}
            == {k: v for k, v in one.stats.items() if k not in TIMING})


@pytest.mark.parametrize("method", ["exact", "verlet", "fast"])
@pytest.mark.parametrize("mu", [0.0, 0.3])
def test_a_resumed_run_is_the_one_run_to_the_longer_T(method, mu):
    p = rodfall.Params(**DENSE, mu=mu)
    for seed in (41, 42):
        short = rodfall.simulate(p, seed, T=2.0, method=method)
        one = rodfall.simulate(p, seed, T=4.0, method=method)
        assert one.stats["contact_episodes"] > short.stats["contact_episodes"] > 0
        assert not one.trapped
        got = rodfall.resume(short, 4.0)
        assert_same_run(got, one)
        # and on from the resumed run's own checkpoint
        assert_same_run(rodfall.resume(got, 5.0),
                        rodfall.simulate(p, seed, T=5.0, method=method))
    # the methods that jump cut their last jump at T: they continue from before it
    assert (short.checkpoint.step < round(2.0 / p.dt)) == (method != "verlet")


def test_continuing_from_the_end_state_instead_of_the_anchor_would_differ():
    """The anchor matters: the same run continued from its end (the last jump cut at
    the old T) rounds otherwise, and the difference grows through the contacts."""
    p = rodfall.Params(**DENSE)
    short = rodfall.simulate(p, 41, T=2.0)
    run = engine._prepare(p, 41, None, None, 2.0, 0.01, "exact", 1.0, None)
    engine._advance(run)
    end = engine._trajectory(run, 0.0, 0.0)
    kernel = rodfall.checkpoint.capture(run.ws, run.ws.state, run.ws.counters)
    assert kernel["state"][0]["step"] > short.checkpoint.step
    naive = dataclasses.replace(end, checkpoint=dataclasses.replace(end.checkpoint,
                                                                    kernel=kernel))
    one = rodfall.simulate(p, 41, T=4.0)
    wrong = rodfall.resume(naive, 4.0)
    assert not np.array_equal(wrong.y, one.y)
    assert_same_run(rodfall.resume(short, 4.0), one)


def test_a_run_that_traps_after_the_old_T_traps_where_the_one_run_does():
    """The old T falls while the rod rests on obstacles with the trap timer running:
    the timer, the friction springs and the fast method's sustained contacts go on."""
    cases = [(rodfall.Params(**DENSE), 1, "fast", 275.5, 300.0),
             (rodfall.Params(**DENSE, mu=0.3), 4, "exact", 66.8, 100.0),
             (rodfall.Params(**DENSE, mu=0.3), 4, "fast", 66.8, 100.0)]
    for p, seed, method, t_short, t_long in cases:
        one = rodfall.simulate(p, seed, T=t_long, method=method)
        assert one.trapped
        assert t_short < one.t_trap < t_long
        short = rodfall.simulate(p, seed, T=t_short, method=method)
        assert not short.trapped
        rod = short.checkpoint.kernel["state"][0]
        assert rod["n_overlap"] > 0
        assert rod["trap_count"] > 0
        assert (rod["n_hist"] > 0) == (p.mu > 0)
        if method == "fast":
            assert rod["n_con"] > 0
            assert short.stats["coarse_steps"] > 0
        got = rodfall.resume(short, t_long)
        assert_same_run(got, one)
        # a run that trapped stays what it was
        again = rodfall.resume(got, 2 * t_long)
        assert_same_run(again, one)
        assert 2 * t_long == again.checkpoint.T
        with pytest.raises(rodfall.ParameterError, match=f"ran to T = {2 * t_long:g}"):
            rodfall.resume(again, t_long)


def test_resume_from_a_run_file_and_in_steps(tmp_path):
    p = rodfall.Params(**DENSE, mu=0.3)
    path = rodfall.simulate(p, 43, T=1.0, method="fast").save(tmp_path / "run.h5")
    loaded = rodfall.Trajectory.load(path)
    assert loaded.checkpoint.kernel["far_x"].size > 0  # its lists travel with it
    step1 = rodfall.resume(path, 2.5)
    step1.save(tmp_path / "run2.h5")
    got = rodfall.resume(tmp_path / "run2.h5", 4.0)
    assert_same_run(got, rodfall.simulate(p, 43, T=4.0, method="fast"))
    assert got.stats["wall_seconds"] > loaded.stats["wall_seconds"]  # the parts add up


def test_resume_across_chunk_boundaries_and_from_one(monkeypatch):
    """Chunks of 0.1 (a boundary rebuilds the lists and cuts jumps in every run): a
    resumed run keeps them where one run has them, also from a run that ended on one."""
    monkeypatch.setattr(engine, "CHUNK_STEPS", 100_000)
    p = rodfall.Params(**DENSE)
    for t_short in (0.5, 0.55):  # on a boundary, between two
        short = rodfall.simulate(p, 44, T=t_short)
        one = rodfall.simulate(p, 44, T=1.23)
        assert_same_run(rodfall.resume(short, 1.23), one)
    assert one.stats["far_list_builds"] >= 12
    monkeypatch.setattr(engine, "CHUNK_STEPS", 1 << 27)
    with pytest.raises(rodfall.ResumeError, match="chunks of 100000 steps"):
        rodfall.resume(short, 2.0)


def test_runs_from_the_lanes_resume_as_simulates(monkeypatch):
    monkeypatch.setattr(batch, "MIN_BUSY", 1)
    runs = [{"params": rodfall.Params(**DENSE), "seed": 50 + i, "T": 1.5,
             "method": "verlet" if i % 3 == 2 else "exact"} for i in range(6)]
    got = dict(rodfall.simulate_many(runs))
    assert sum(t.stats["lane_steps"] for t in got.values()) > 0
    for i, spec in enumerate(runs):
        one = rodfall.simulate(**{**spec, "T": 3.0})
        assert_same_run(rodfall.resume(got[i], 3.0), one)


def test_a_run_on_given_obstacles_needs_them_again():
    p = rodfall.Params(**DENSE)
    field, state, _ = rodfall.start.draw_start(p, 45)
    xy = field.xy
    short = rodfall.simulate(p, obstacles=xy, state=state, T=1.0)
    with pytest.raises(rodfall.ResumeError, match=r"obstacles=\.\.\."):
        rodfall.resume(short, 2.0)
    moved = xy.copy()
    moved[7, 0] = np.nextafter(moved[7, 0], np.inf)
    with pytest.raises(rodfall.ResumeError, match="obstacles: they differ"):
        rodfall.resume(short, 2.0, obstacles=moved)
    got = rodfall.resume(short, 2.0, obstacles=xy)
    assert_same_run(got, rodfall.simulate(p, obstacles=xy, state=state, T=2.0,
                                          seed=short.seed))


def test_what_cannot_be_resumed_is_refused_saying_why(tmp_path):
    p = rodfall.Params(**DENSE)
    short = rodfall.simulate(p, 46, T=1.0)
    with pytest.raises(rodfall.ParameterError, match=r"shorter than the run's.*T = 1"):
        rodfall.resume(short, 0.5)
    with pytest.raises(rodfall.ParameterError, match="multiple of dt"):
        rodfall.resume(short, 1.0 + 0.3e-6)
    off_grid = rodfall.simulate(p, 46, T=1.005)
    assert off_grid.checkpoint.kernel == {}
    with pytest.raises(rodfall.ResumeError, match="not a multiple of its sample_dt"):
        rodfall.resume(off_grid, 2.0)
    stale = dataclasses.replace(short, algorithm_version=short.algorithm_version - 1)
    with pytest.raises(rodfall.ResumeError, match="algorithm version"):
        rodfall.resume(stale, 2.0)
    # a file of the format before checkpoints loads, and says it cannot be resumed
    old = short.save(tmp_path / "old.h5")
    with h5py.File(old, "r+") as f:
        del f["checkpoint"]
        f.attrs["format_version"] = 1
    loaded = rodfall.Trajectory.load(old)
    assert loaded.checkpoint is None
    assert len(loaded) == len(short)
    with pytest.raises(rodfall.ResumeError, match=r"run file format 1.*cannot be resumed"):
        rodfall.resume(old, 2.0)
    # T equal to the run's gives the run
    assert_same_run(rodfall.resume(short, 1.0), short)


def test_the_command_line_resumes_a_file(tmp_path):
    p = rodfall.Params(**DENSE)
    path = rodfall.simulate(p, 47, T=1.0).save(tmp_path / "run.h5")
    result = CliRunner().invoke(main, ["resume", str(path), "--T", "2", "--out",
                                       str(tmp_path / "out.h5"), "--quiet"])
    assert result.exit_code == 0, result.output
    assert_same_run(rodfall.Trajectory.load(tmp_path / "out.h5"),
                    rodfall.simulate(p, 47, T=2.0))
    result = CliRunner().invoke(main, ["resume", str(path), "--T", "0.5", "--quiet"])
    assert result.exit_code == 1
    assert "ran to T = 1" in result.output
    result = CliRunner().invoke(main, ["resume", str(path), "--quiet"])
    assert result.exit_code == 2
    assert "give --T" in result.output


KILLED_RUN = """
import sys
from rodfall import Params, engine, simulate
engine.CHUNK_STEPS = 20_000
simulate(Params(l=30.0, rho_l2=30.0), 48, T=float(sys.argv[2]), checkpoint=sys.argv[1],
         checkpoint_every=0.0)
"""


def test_a_run_killed_with_sigkill_resumes_from_its_checkpoint_to_the_same_file(
        tmp_path, monkeypatch):
    """A run that writes its checkpoint at every chunk (0.02 time units here), killed
    (SIGKILL) as soon as the first is there: the file is a run so far, and resuming it
    gives the same file as the run never interrupted."""
    T = 8.0
    path = tmp_path / "run.h5"
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(
        [str(Path(rodfall.__file__).parents[1]), os.environ.get("PYTHONPATH", "")])}
    proc = subprocess.Popen([sys.executable, "-c", textwrap.dedent(KILLED_RUN), str(path),
                             str(T)], env=env)
    try:
        deadline = time.monotonic() + 300
        while not path.exists() and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.005)
        proc.send_signal(signal.SIGKILL)
    finally:
        proc.wait()
    assert proc.returncode == -signal.SIGKILL
    partial = rodfall.Trajectory.load(path)
    assert partial.partial
    assert 0 < partial.t_end < T
    assert math.isclose(partial.t_end / 0.02, round(partial.t_end / 0.02))
    monkeypatch.setattr(engine, "CHUNK_STEPS", 20_000)
    result = CliRunner().invoke(main, ["resume", str(path), "--quiet"])  # to its own T
    assert result.exit_code == 0, result.output
    whole = rodfall.simulate(rodfall.Params(**DENSE), 48, T=T)
    resumed = rodfall.Trajectory.load(path)
    assert not resumed.partial
    assert_same_run(resumed, whole)
    uninterrupted = whole.save(tmp_path / "whole.h5")
    with h5py.File(path) as a, h5py.File(uninterrupted) as b:
        assert set(a.attrs) == set(b.attrs)
        for key in set(a.attrs) - {"stats"}:
            assert np.array_equal(a.attrs[key], b.attrs[key], equal_nan=key in (
                "t_trap", "y_trap")), key
        for group in ("samples", "checkpoint/kernel"):
            for name in b[group]:
                assert np.array_equal(a[group][name][()], b[group][name][()]), name
