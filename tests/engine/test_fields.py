"""Obstacle fields: Poisson points (the paper's, unchanged) and square and triangular
lattices at the same number density, turned by ``field_angle``, displaced by
``field_disorder``, periodic in the box without a seam."""

import hashlib
import math

import numpy as np
import pytest
from scipy.spatial import cKDTree

import rodfall
from rodfall.obstacles import (
    field_obstacles,
    lattice_geometry,
    lattice_points,
    lattice_spacing,
)
from rodfall.params import ParameterError
from rodfall.start import draw_start, run_obstacles
from rodfall.sweep import load_spec, parse_spec, plan_tasks
from rodfall.sweep.spec import AXIS_KEYS, SpecError

from .test_checksums import trajectory_digest

KINDS = ("square", "triangular")
ANGLES = (0.0, math.pi / 8, 1.0)
NEIGHBOURS = {"square": 4, "triangular": 6}


def lattice(kind, angle=0.0, disorder=0.0, l=100.0, rho_l2=1.0, box_factor=100.0):
    return rodfall.Params(l=l, rho_l2=rho_l2, field=kind, field_angle=angle,
                          field_disorder=disorder, box_factor=box_factor)


def periodic_distances(xy, box, k):
    """Distances from each point to its ``k`` nearest others, periodic, shape (N, k)."""
    dist, _ = cKDTree(xy, boxsize=box).query(xy, k=k + 1)
    return dist[:, 1:]


# -- Poisson: today's fields, seeds and run ids -------------------------------------------

def test_poisson_is_the_default_and_its_dict_form_is_unchanged():
    p = rodfall.Params(l=100.0, rho_l2=10.0)
    assert (p.field, p.field_angle, p.field_disorder) == ("poisson", 0.0, 0.0)
    assert not {"field", "field_angle", "field_disorder"} & set(p.to_dict())  # run ids hash it
    q = lattice("triangular", 0.3, 0.1)
    assert {k: q.to_dict()[k] for k in ("field", "field_angle", "field_disorder")} == {
        "field": "triangular", "field_angle": 0.3, "field_disorder": 0.1}
    assert rodfall.Params.from_dict(q.to_dict()) == q


def test_poisson_fields_runs_and_run_ids_are_those_of_before_the_lattices():
    """Pinned from commit 969e82b, before the field generators existed."""
    p = rodfall.Params(l=100.0, rho_l2=10.0)
    xy = run_obstacles(p, 12345)
    assert xy.shape == (100_000, 2)
    assert hashlib.sha256(xy.tobytes()).hexdigest()[:16] == "d4d063ff67e3c584"
    # the same draws as before: uniform points from the run's obstacle seed
    np.testing.assert_array_equal(
        field_obstacles(p, np.random.default_rng(7)),
        rodfall.random_obstacles(p, np.random.default_rng(7)))
    traj = rodfall.simulate(p, seed=12345, T=30.0, method="fast")
    assert traj.stats["contact_steps"] > 0
    if rodfall.methods.ALGORITHM_VERSIONS["fast"] == 9:
        assert trajectory_digest(traj) == "a5fd7205df2d9004"
    tasks = plan_tasks(load_spec("paper-fast"), "/nonexistent-dir")
    pinned = [(0, 1326000257590156651, "da9845336375084942b4dfcee96b659b"),
              (700, 8593254275108966349, "9714cb766f0b8560f83e4bb66cd390d1"),
              (2384, 5088426232148950937, "4f10cf3d382816a23bb670c37b5cf4d3"),
              (4767, 6430538391156340314, "70793c4d4b3a1a57b62ed4357a688930")]
    assert [(i, tasks[i].seed, tasks[i].run_id) for i, _, _ in pinned] == pinned


def test_a_field_axis_keeps_the_poisson_runs_seeds_and_ids():
    base = {"l": [100], "rho_l2": [1.0, 10.0], "realizations": 3, "seed": 5, "T": 10,
            "method": "fast"}
    plain = plan_tasks(parse_spec({"sweep": base}), "/nonexistent-dir")
    both = plan_tasks(parse_spec({"sweep": {**base, "field": ["poisson", "square"]}}),
                      "/nonexistent-dir")
    poisson = [t for t in both if t.point.condition.get("field") == "poisson"]
    assert [(t.seed, t.run_id) for t in poisson] == [(t.seed, t.run_id) for t in plain]
    square = [t for t in both if t.point.condition.get("field") == "square"]
    assert len(square) == 6
    assert not {t.seed for t in square} & {t.seed for t in plain}
    assert all(t.params["field"] == "square" for t in square)


# -- validation ---------------------------------------------------------------------------

@pytest.mark.parametrize(("fields", "name"), [
    ({"field": "hexagonal"}, "field"), ({"field": 1}, "field"), ({"field": None}, "field"),
    ({"field": "square", "field_disorder": -0.1}, "field_disorder"),
    ({"field": "square", "field_disorder": math.inf}, "field_disorder"),
    ({"field": "square", "field_angle": math.nan}, "field_angle"),
    ({"field": "square", "field_angle": "flat"}, "field_angle"),
    ({"field": "square", "field_angle": 1e9}, "field_angle"),
    ({"field_angle": 0.3}, "field_angle"), ({"field_disorder": 0.5}, "field_disorder"),
])
def test_bad_fields_are_refused_naming_the_field(fields, name):
    with pytest.raises(ParameterError, match=rf"^{name} "):
        rodfall.Params(l=100.0, rho_l2=1.0, **fields)


def test_campaign_keys_field_angle_and_disorder_are_axes_and_checked():
    assert {"field", "field_angle", "field_disorder"} <= set(AXIS_KEYS)
    spec = parse_spec({"sweep": {"l": [100], "rho_l2": [1.0], "realizations": 1, "seed": 1,
                                 "T": 10, "field": ["square", "triangular"],
                                 "field_angle": [0, 0.5], "field_disorder": 0.1}})
    assert spec.n_runs == 4
    assert {spec.params(c).field for c in spec.conditions()} == {"square", "triangular"}
    assert {spec.params(c).field_disorder for c in spec.conditions()} == {0.1}
    with pytest.raises(SpecError, match=r"sweep.field\[1\]: must be one of"):
        parse_spec({"sweep": {"l": [100], "rho_l2": [1.0], "realizations": 1, "seed": 1,
                              "field": ["square", "hex"]}})
    with pytest.raises(SpecError, match=r"sweep.field_angle: field_angle must be 0 for "
                                        r"field = 'poisson'"):
        parse_spec({"sweep": {"l": [100], "rho_l2": [1.0], "realizations": 1, "seed": 1,
                              "field_angle": 0.3}})


# -- lattices: density, periodicity, angle, disorder ----------------------------------------

@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("angle", ANGLES)
@pytest.mark.parametrize(("l", "rho_l2", "box_factor"), [
    (100.0, 0.05, 100.0), (100.0, 1.0, 100.0), (30.0, 3.0, 20.0), (1000.0, 0.5, 100.0)])
def test_lattice_density_and_its_stated_errors(kind, angle, l, rho_l2, box_factor):
    p = lattice(kind, angle, l=l, rho_l2=rho_l2, box_factor=box_factor)
    g = lattice_geometry(p)
    xy = lattice_points(g)
    assert xy.shape == (g.n_points, 2)
    assert g.n_points == round(np.linalg.det(g.counts)) > 0
    assert np.all((xy >= 0) & (xy < p.box))
    assert len(np.unique(np.round(xy, 6), axis=0)) == g.n_points  # no point twice
    density = g.n_points / p.box**2
    assert density / p.rho - 1 == pytest.approx(g.density_error, abs=1e-12)
    bound = 1.5 / math.sqrt(g.n_points)
    assert max(abs(g.density_error), abs(g.shape_error), abs(g.angle_error)) < bound
    # the box vectors are lattice vectors: L I = B' K
    np.testing.assert_allclose(g.basis @ g.counts, p.box * np.eye(2), atol=1e-9 * p.box)
    # the nearest-neighbour distance is the ideal spacing, to the stated strain
    nn = periodic_distances(xy, p.box, 1)[:, 0]
    assert nn.min() / lattice_spacing(p) == pytest.approx(1.0, abs=2 * bound)


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("angle", ANGLES)
def test_lattice_has_no_seam_at_the_box_edge(kind, angle):
    """Every point, at the box edge or inside, has the same neighbour distances, and the
    set maps onto itself under each primitive translation (wrapped)."""
    p = lattice(kind, angle, rho_l2=0.2, box_factor=30.0)  # N ~ 180
    g = lattice_geometry(p)
    xy = lattice_points(g)
    k = NEIGHBOURS[kind]
    dist = periodic_distances(xy, p.box, k + 2)
    spacing = lattice_spacing(p)
    edge = np.any((xy < 1.5 * spacing) | (xy > p.box - 1.5 * spacing), axis=1)
    assert 0 < edge.sum() < len(xy)
    np.testing.assert_allclose(dist[edge], np.broadcast_to(dist[~edge][0], dist[edge].shape),
                               rtol=1e-9)
    np.testing.assert_allclose(dist, np.broadcast_to(dist[0], dist.shape), rtol=1e-9)
    tree = cKDTree(xy, boxsize=p.box)
    for b in g.basis.T:
        shifted = np.mod(xy + b, p.box)
        np.copyto(shifted, 0.0, where=shifted >= p.box)
        assert tree.query(shifted)[0].max() < 1e-9 * p.box


@pytest.mark.parametrize("kind", KINDS)
def test_lattice_rows_at_angle_zero_lie_exactly_along_the_box_axes(kind):
    p = lattice(kind, 0.0, rho_l2=3.4064, box_factor=100.0)  # N ~ 34000
    g = lattice_geometry(p)
    assert g.angle_error == 0.0
    assert g.angle == 0.0
    xy = lattice_points(g)
    rows = np.unique(xy[:, 1])
    assert len(rows) * len(np.unique(np.round(xy[xy[:, 1] == rows[0], 0], 9))) == g.n_points
    if kind == "square":  # columns along gravity too
        assert g.shape_error == 0.0
        assert g.counts[0, 1] == g.counts[1, 0] == 0
        assert len(np.unique(xy[:, 0])) ** 2 == g.n_points


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("angle", [math.pi / 8, 0.3, 1.0, -0.7])
def test_lattice_bonds_are_turned_by_the_field_angle(kind, angle):
    """The nearest-neighbour bonds of the field drawn point at ``angle`` modulo the
    lattice's symmetry (90 or 60 degrees), to the stated angle error."""
    p = lattice(kind, angle, rho_l2=1.0, box_factor=40.0)
    xy = field_obstacles(p, np.random.default_rng(3))
    k = NEIGHBOURS[kind]
    _, idx = cKDTree(xy, boxsize=p.box).query(xy, k=k + 1)
    bonds = xy[idx[:, 1:]] - xy[:, None, :]
    bonds = (bonds + 0.5 * p.box) % p.box - 0.5 * p.box
    period = 0.5 * math.pi if kind == "square" else math.pi / 3
    phases = np.exp(1j * (2 * math.pi / period) * np.arctan2(bonds[..., 1], bonds[..., 0]))
    measured = np.angle(phases.mean()) * period / (2 * math.pi)
    expected = (angle + period / 2) % period - period / 2
    g = lattice_geometry(p)
    assert abs(measured - expected) <= abs(g.angle_error) + 0.02 * abs(g.shape_error) + 1e-9
    assert abs(measured - expected) < 1.5 / math.sqrt(g.n_points)


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("sigma", [0.05, 0.3])
def test_disorder_displaces_each_point_by_a_gaussian_of_sigma_spacings(kind, sigma):
    p = lattice(kind, 0.4, sigma, rho_l2=1.0)  # N ~ 1e4
    ordered = field_obstacles(lattice(kind, 0.4, 0.0, rho_l2=1.0), np.random.default_rng(11))
    xy = field_obstacles(p, np.random.default_rng(11))  # the same offset, then displaced
    shift = (xy - ordered + 0.5 * p.box) % p.box - 0.5 * p.box
    s = sigma * lattice_spacing(p)
    n = shift.size
    assert abs(shift.mean()) < 4 * s / math.sqrt(n)
    assert shift.std() / s == pytest.approx(1.0, abs=4 / math.sqrt(2 * n))
    assert abs(np.corrcoef(shift[:, 0], shift[:, 1])[0, 1]) < 4 / math.sqrt(len(shift))
    within = np.mean(np.abs(shift) < s)  # Gaussian: 68.27% within one sigma
    assert within == pytest.approx(0.6827, abs=4 * math.sqrt(0.22 / n))
    assert np.all((xy >= 0) & (xy < p.box))


def test_large_disorder_tends_to_poisson():
    """Nearest-neighbour distances: a lattice's are all one spacing; at sigma = 10 their
    mean is Poisson's 1 / (2 sqrt(rho)) and their distribution Poisson's
    P(r > x) = exp(-pi rho x^2)."""
    rho_l2 = 1.0
    poisson = rodfall.Params(l=100.0, rho_l2=rho_l2)
    p = lattice("square", 0.0, 10.0, rho_l2=rho_l2)
    nn = periodic_distances(field_obstacles(p, np.random.default_rng(2)), p.box, 1)[:, 0]
    mean = 0.5 / math.sqrt(poisson.rho)
    assert nn.mean() / mean == pytest.approx(1.0, abs=0.02)
    for x in (0.5 * mean, mean, 2 * mean):
        assert np.mean(nn > x) == pytest.approx(math.exp(-math.pi * poisson.rho * x * x),
                                                abs=0.015)
    ordered = field_obstacles(lattice("square", rho_l2=rho_l2), np.random.default_rng(2))
    nn0 = periodic_distances(ordered, p.box, 1)[:, 0]
    assert nn0.std() < 1e-9 * nn0.mean()
    assert nn0.mean() > 1.9 * mean


# -- runs in lattice fields -----------------------------------------------------------------

def test_runs_draw_their_lattice_with_a_random_offset_and_a_free_start(tmp_path):
    p = lattice("triangular", math.pi / 8, 0.1, l=30.0, rho_l2=5.0)
    a, b = run_obstacles(p, 1), run_obstacles(p, 2)
    g = lattice_geometry(p)
    assert a.shape == b.shape == (g.n_points, 2)
    assert not np.allclose(a, b)
    np.testing.assert_array_equal(a, run_obstacles(p, 1))
    field, state, _ = draw_start(p, 1)
    near, _ = field.near_segment(state.x, state.y, state.theta, 0.5 * p.l, p.contact_radius)
    assert len(near) == 0
    traj = rodfall.simulate(p, seed=1, T=5.0, method="fast")
    assert traj.stats["contact_steps"] > 0
    traj.save(tmp_path / "run.h5")
    back = rodfall.Trajectory.load(tmp_path / "run.h5")
    assert (back.params.field, back.params.field_angle, back.params.field_disorder) == (
        "triangular", math.pi / 8, 0.1)
    np.testing.assert_array_equal(run_obstacles(back.params, int(back.seed)), a)


def test_a_centered_lattice_point_is_redrawn_with_another_offset():
    """With sigma = 0 a field is its offset: a start on a lattice point (no free
    orientation) is redrawn from the next child seed, as a Poisson field is."""
    p = lattice("square", 0.0, rho_l2=30.0, l=30.0)  # spacing 5.5 d: often within d/2
    redrawn = [draw_start(p, seed)[2]["field_redraws"] for seed in range(200)]
    assert max(redrawn) >= 1


def test_presets_lattice_and_obstacle_size_and_their_poisson_runs():
    """The lattice preset's fields are every kind x angle x disorder; obstacle-size's
    a = 0 runs, and the Poisson field the lattice preset is read beside, are paper-fast's
    runs (the same seeds and files)."""
    lat = load_spec("lattice")
    assert lat.method == "fast"
    assert lat.l == (100.0, 1000.0)
    assert lat.seed == 2026
    assert lat.axes == {"field": ("square", "triangular"),
                        "field_angle": (0.0, 0.392699081699),
                        "field_disorder": (0.0, 0.1, 1.0)}
    paper_fast = load_spec("paper-fast")
    assert lat.rho_l2 == paper_fast.rho_l2
    size = load_spec("obstacle-size")
    assert size.axes == {"obstacle_radius": (0.0, 0.5, 2.0, 5.0)}
    for c in size.conditions():  # the cut counts d + 2a
        assert c.rho_l2 <= c.l / (1.0 + 2.0 * c.get("obstacle_radius")) * (1 + 1e-12)
    ids = {t.run_id: t.seed for t in plan_tasks(paper_fast, "/nonexistent-dir")
           if t.point.l in (100.0, 1000.0)}
    points = [t for t in plan_tasks(size, "/nonexistent-dir")
              if t.point.condition.get("obstacle_radius") == 0.0]
    assert len(points) == len(ids) == (20 + 25) * 32
    assert {t.run_id: t.seed for t in points} == ids


def test_the_committed_lattice_l100_campaign_is_the_presets_l100_part():
    from pathlib import Path

    path = Path(__file__).resolve().parents[2] / "validation" / "fields" / "lattice-l100.toml"
    part = {(t.run_id, t.seed) for t in plan_tasks(load_spec(str(path)), "/nonexistent-dir")}
    preset = {(t.run_id, t.seed) for t in plan_tasks(load_spec("lattice"), "/nonexistent-dir")
              if t.point.l == 100.0}
    assert part == preset
    assert len(part) == 12 * 20 * 32


def test_the_fast_validation_runs_on_lattices_are_the_lattice_presets():
    """fields-fast.toml and fields-exact.toml share seeds; their lattice conditions are
    conditions of the lattice preset, with the same fast runs."""
    from pathlib import Path

    here = Path(__file__).resolve().parents[2] / "validation" / "fields"
    fast = plan_tasks(load_spec(str(here / "fields-fast.toml")), "/nonexistent-dir")
    exact = plan_tasks(load_spec(str(here / "fields-exact.toml")), "/nonexistent-dir")
    assert [t.seed for t in fast] == [t.seed for t in exact]
    assert len(fast) == 11 * 32
    assert {t.method for t in fast} == {"fast"}
    assert {t.method for t in exact} == {"exact"}
    preset = {t.run_id for t in plan_tasks(load_spec("lattice"), "/nonexistent-dir")}
    on_lattices = [t for t in fast if t.params.get("field", "poisson") != "poisson"]
    assert len(on_lattices) == 8 * 32
    assert {t.run_id for t in on_lattices} <= preset
