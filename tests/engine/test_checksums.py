"""Pinned trajectories: a change that moves what a seed gives must bump the method's version.

Each case is a short run with contacts (impacts, sustained contacts, friction, trapping).
Its checksum covers every sample, the end time and the outcome. When a change of the
engine moves one of them beyond rounding-free identity, the test fails: bump that
method's entry in :data:`rodfall.methods.ALGORITHM_VERSIONS`, record what changed in
``CHANGELOG.md``, and pin the new checksums under the new version below.
"""

import hashlib

import numpy as np
import pytest

import rodfall
from rodfall import engine
from rodfall._kernels import records, workspace
from rodfall.methods import ALGORITHM_VERSIONS

# (method, Params fields, seed, T) -> checksum, per algorithm version
CASES = [
    ("exact", {"l": 30.0, "rho_l2": 5.0}, 3, 20.0),
    ("exact", {"l": 300.0, "rho_l2": 30.0}, 1, 20.0),
    ("exact", {"l": 30.0, "rho_l2": 30.0}, 1, 300.0),          # traps
    ("exact", {"l": 30.0, "rho_l2": 30.0}, 2, 300.0),          # traps (from exact 2 on)
    ("exact", {"l": 30.0, "rho_l2": 30.0, "mu": 0.3}, 5, 20.0),
    ("verlet", {"l": 30.0, "rho_l2": 5.0}, 3, 5.0),
    ("fast", {"l": 100.0, "rho_l2": 100.0}, 2, 50.0),
    ("fast", {"l": 30.0, "rho_l2": 30.0}, 1, 300.0),           # traps
    ("fast", {"l": 30.0, "rho_l2": 30.0, "mu": 0.3}, 5, 50.0),
    # from fast 8 on: a run that meets the bounds fast 8 corrected (same as fast 7 to t = 200)
    ("fast", {"l": 30.0, "rho_l2": 30.0}, 6, 300.0),
]
PINNED = {
    ("exact", 1): ["614fab3a13cc1840", "2739baad6d0ab00c", "44e02dab94e62302",
                   "1ad944bfbf30e626"],
    ("verlet", 1): ["6528e48a44234c1f"],
    # exact 2, verlet 2, fast 9: the axis rotated from a reference (the seed-2 case added)
    ("exact", 2): ["6a9d2afcf93fe0ef", "8de9c26a125a857e", "98c9a33f44c3ff50",
                   "5c72abf884dee5cb", "112bdeb0a902a8be"],
    ("verlet", 2): ["4709b823d99509e9"],
    ("fast", 3): ["d3dc42fecd06f2b7", "7eaa1f78927c2930", "0cf976ef007d8888"],
    ("fast", 4): ["d3dc42fecd06f2b7", "7eaa1f78927c2930", "cea3cf400ef2ae8b"],  # mu = 0 same
    ("fast", 5): ["d634fe85ab00adf0", "61d10d1b064e989c", "bafb1d1e42a2f6e2"],
    ("fast", 6): ["6099ccab1965004f", "2e702fd222d4b366", "e7a3ada0d94942b9"],
    ("fast", 7): ["1a39125c7626594b", "e99b240cc4698712", "05a10da56c2d80b5"],
    ("fast", 8): ["1a39125c7626594b", "e99b240cc4698712", "05a10da56c2d80b5",
                  "b64f4c2c6c907757"],  # the first three as fast 7; fast 7 gave c809f8ababcf65bc
    ("fast", 9): ["521a9365122462b8", "55797786b922edab", "10d116c1e1e4fe4f",
                  "1076391e4e95d106"],
}


def trajectory_digest(traj: rodfall.Trajectory) -> str:
    """SHA-256 (16 hex digits) of every sample, the end time and the outcome."""
    h = hashlib.sha256()
    for a in (traj.x, traj.y, traj.theta, traj.vx, traj.vy, traj.omega, traj.n_contacts):
        h.update(np.ascontiguousarray(a).tobytes())
    h.update(np.array([traj.t_end, float(traj.trapped)]).tobytes())
    return h.hexdigest()[:16]


@pytest.mark.parametrize("method", sorted(ALGORITHM_VERSIONS))
def test_trajectories_match_the_pinned_checksums_of_the_installed_version(method):
    version = ALGORITHM_VERSIONS[method]
    assert (method, version) in PINNED, (
        f"no checksums pinned for {method} version {version}: pin the new ones below")
    cases = [c for c in CASES if c[0] == method]
    got = []
    for _, fields, seed, T in cases:
        traj = rodfall.simulate(rodfall.Params(**fields), seed=seed, T=T, method=method)
        assert traj.algorithm_version == version
        assert traj.stats["contact_steps"] > 0  # the case exercises contacts
        got.append(trajectory_digest(traj))
    assert got == PINNED[(method, version)], (
        f"the trajectories of method {method!r} changed: if that is intended, bump "
        f"ALGORITHM_VERSIONS[{method!r}] in rodfall/methods.py (now {version}), say why in "
        f"CHANGELOG.md and pin these checksums under the new version: {got}")


@pytest.mark.parametrize("method", sorted(ALGORITHM_VERSIONS))
def test_lists_outgrowing_their_buffers_leave_the_trajectories_unchanged(method, monkeypatch):
    """With buffers of one obstacle the neighbour lists outgrow them at once, and again:
    each time the driver stops before the list, Python grows the buffers, and the run
    resumes as if they had been long enough (the mode it resumes in: the next test)."""
    grown = []
    grow = workspace.Workspace.grow_lists

    def spy(self, n):
        grown.append(n)
        grow(self, n)

    monkeypatch.setattr(workspace, "LIST_CAPACITY", 1)
    monkeypatch.setattr(workspace.Workspace, "grow_lists", spy)
    got = []
    for _, fields, seed, T in (c for c in CASES if c[0] == method):
        before = len(grown)
        traj = rodfall.simulate(rodfall.Params(**fields), seed=seed, T=T, method=method)
        assert len(grown) > before
        got.append(trajectory_digest(traj))
    assert got == PINNED[(method, ALGORITHM_VERSIONS[method])]


@pytest.mark.parametrize("method", ["exact", "fast"])
def test_a_run_resumed_in_the_middle_of_stepping_is_the_run_with_long_buffers(method,
                                                                             monkeypatch):
    """Buffers grown to exactly the list's length overflow again and again, also while
    the rod steps clear of every obstacle (where a fresh call would plan a jump): the
    run must resume in the mode it stopped in, so samples and counters stay those of a
    run whose buffers were long enough."""
    fields, seed, T = {"l": 100.0, "rho_l2": 100.0}, 87, 20.0  # seed 11 to exact 1, fast 8
    reference = rodfall.simulate(rodfall.Params(**fields), seed=seed, T=T, method=method)
    resumed_stepping_clear = []
    chunk = engine.run_chunk

    def spy(state, *args):
        n_far = chunk(state, *args)
        rod = state[0]
        if n_far and rod["resume"] == records.RESUME_STEPPING and rod["n_overlap"] == 0:
            resumed_stepping_clear.append(int(rod["step"]))
        return n_far

    monkeypatch.setattr(workspace, "LIST_CAPACITY", 1)
    monkeypatch.setattr(workspace.Workspace, "grow_lists", lambda ws, n: ws._allocate_lists(n))
    monkeypatch.setattr(engine, "run_chunk", spy)
    traj = rodfall.simulate(rodfall.Params(**fields), seed=seed, T=T, method=method)
    assert resumed_stepping_clear  # the case a fresh call would get wrong
    assert trajectory_digest(traj) == trajectory_digest(reference)
    timing = ("wall_seconds", "cpu_seconds")
    assert ({k: v for k, v in traj.stats.items() if k not in timing}
            == {k: v for k, v in reference.stats.items() if k not in timing})


def test_every_version_pins_distinct_trajectories():
    """A bump without a change (or a change without a bump) shows as equal checksums."""
    for method in ALGORITHM_VERSIONS:
        seen = [tuple(v) for (m, _), v in PINNED.items() if m == method]
        assert len(seen) == len(set(seen))


def test_run_files_record_the_method_and_its_algorithm_version(tmp_path):
    traj = rodfall.simulate(rodfall.Params(l=30.0, rho_l2=1.0), seed=1, T=1.0, method="fast")
    back = rodfall.Trajectory.load(traj.save(tmp_path / "run.h5"))
    assert back.algorithm_version == ALGORITHM_VERSIONS["fast"]
    assert back.stats["method"] == "fast"
