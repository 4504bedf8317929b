"""Campaign files, presets, seeds and run identities (no simulation)."""

from __future__ import annotations

import itertools
import json
from pathlib import Path

import numpy as np
import pytest
from sweep_helpers import TINY, toml_text

from rodfall.sweep import (
    PRESETS,
    SpecError,
    estimate,
    load_spec,
    parse_spec,
    plan_tasks,
    run_seed,
)
from rodfall.sweep.estimate import (
    PER_OBSTACLE_SECONDS,
    PER_SAMPLE_SECONDS,
    SETUP_SECONDS,
    exact_kernel_seconds,
    exact_steps,
    fast_kernel_rate,
    friction_factor,
    mean_run_time,
    transient_time,
    trap_rate,
)
from rodfall.sweep.estimate import run_seconds as estimate_run_seconds

ROOT = Path(__file__).resolve().parents[2]
RESULTS = ROOT / "src" / "rodfall" / "sweep" / "data"  # the cost model's calibration data


def _spec(**changes):
    return parse_spec({"sweep": {**TINY, **changes}})


def test_presets_load_and_match_the_paper_grid():
    assert PRESETS[:7] == ("paper", "paper-fast", "fig2", "friction", "friction-fast", "demo",
                           "convergence")  # then the later ones (long-rods, needle-gas, ...)
    assert {"needle-gas", "long-rods"} <= set(PRESETS)
    assert all(load_spec(name).n_runs > 0 for name in PRESETS)
    paper = load_spec("paper")
    assert paper.l == (10, 30, 100, 300, 1000, 3000, 10000)
    assert len(paper.rho_l2) == 25
    assert paper.rho_l2[0] == 0.05
    assert paper.rho_l2[-1] == 500
    assert paper.realizations == 32
    assert paper.T is None
    assert paper.mu == (0.0,)
    # rho d l <= 1 keeps rho l^2 <= l: 14, 17, 20, 23 of 25 values for l = 10 ... 300
    assert len(paper.conditions()) == 14 + 17 + 20 + 23 + 3 * 25
    assert paper.n_runs == 149 * 32
    assert all(c.rho_l2 > c.l for c in paper.cut())
    fast = load_spec("paper-fast")
    assert fast.method == "fast"
    assert fast.conditions() == paper.conditions()
    assert (fast.seed, fast.realizations) == (paper.seed, paper.realizations)
    fig2 = load_spec("fig2")
    assert fig2.T == 600
    assert fig2.rho_l2 == (0.1, 0.7, 5, 30)
    assert fig2.l == (30, 300)
    assert load_spec("friction").mu == (0.1, 0.3, 1.0)
    assert load_spec("demo").n_runs <= 128


def test_logspace_rule_gives_rounded_grid():
    spec = _spec(rho_l2={"logspace": [0.05, 500, 25]})
    expected = np.logspace(np.log10(0.05), np.log10(500), 25)
    np.testing.assert_allclose(spec.rho_l2, expected, rtol=1e-11)
    assert spec.rho_l2[12] == 5.0


def test_dense_conditions_are_listed_not_dropped():
    spec = _spec(l=[10], rho_l2=[5, 10, 20])
    assert [c.rho_l2 for c in spec.conditions()] == [5, 10]
    assert [c.rho_l2 for c in spec.cut()] == [20]
    assert len(_spec(l=[10], rho_l2=[5, 20], allow_dense=True).conditions()) == 2


@pytest.mark.parametrize(("changes", "message"), [
    ({"colour": 3}, "sweep.colour: unknown key"),
    ({"l": [30, -1]}, "sweep.l[1]: must be > 0"),
    ({"l": "thirty"}, "sweep.l: must be a number"),
    ({"realizations": 0}, "sweep.realizations: must be >= 1"),
    ({"realizations": 2.5}, "sweep.realizations: must be an integer"),
    ({"mu": [-0.1]}, "sweep.mu[0]: must be >= 0"),
    ({"seed": -1}, "sweep.seed: must be >= 0"),
    ({"T": 0}, "sweep.T: must be > 0"),
    ({"store_dt": 0.015}, "sweep.store_dt: must be a positive multiple of sample_dt"),
    ({"sample_dt": 1.5e-6}, "sweep.sample_dt: must be a positive multiple of dt"),
    ({"method": "leapfrog"}, "sweep.method: must be one of"),
    ({"eps": 1.5}, "sweep.eps: eps must be in (0, 1]"),
    ({"rho_l2": {"range": [1, 2, 3]}}, "sweep.rho_l2: a table must be"),
    ({"eps": [0.5, 1.5]}, "sweep.eps: eps must be in (0, 1]"),
    ({"method": ["exact", "leapfrog"]}, "sweep.method[1]: must be one of"),
    ({"dt": {"linspace": [1e-6, 0, 2]}}, "sweep.dt: dt must be > 0"),
    ({"rho_l2": [40]}, "every condition is cut"),
    ({"l": [10, 10]}, "sweep.l: duplicate"),
])
def test_bad_values_are_refused_naming_the_key(changes, message):
    with pytest.raises(SpecError) as info:
        _spec(**changes)
    assert message in str(info.value)


def test_missing_and_top_level_keys():
    with pytest.raises(SpecError, match=r"sweep\.seed: required"):
        parse_spec({"sweep": {k: v for k, v in TINY.items() if k != "seed"}})
    with pytest.raises(SpecError, match="unknown top-level"):
        parse_spec({"sweep": dict(TINY), "grid": {}})


def test_files_and_malformed_toml(tmp_path):
    good = tmp_path / "good.toml"
    good.write_text('name = "x"\n' + toml_text(TINY))
    assert load_spec(good).name == "x"
    bad = tmp_path / "bad.toml"
    bad.write_text("[sweep\nl = 3\n")
    with pytest.raises(SpecError, match="malformed TOML"):
        load_spec(bad)
    with pytest.raises(SpecError, match="no such campaign file or preset"):
        load_spec(tmp_path / "nope.toml")


def test_spec_round_trips_through_its_dict():
    spec = _spec(eps=0.5, omega_std=0.1, mu=[0, 0.3])
    assert type(spec).from_dict(spec.to_dict()) == spec


def test_seeds_depend_only_on_condition_and_realization(tmp_path):
    a = {(t.point, t.seed, t.run_id) for t in plan_tasks(_spec(), tmp_path)}
    # another order of the axes, a larger grid, more realizations: same runs, same seeds
    b = {(t.point, t.seed, t.run_id)
         for t in plan_tasks(_spec(l=[30, 10, 100], rho_l2=[8.0, 2.0, 1.0], realizations=5),
                             tmp_path / "elsewhere")}
    assert a <= b
    seeds = [t.seed for t in plan_tasks(_spec(), tmp_path)]
    assert len(set(seeds)) == len(seeds)
    assert all(0 <= s < 2**63 for s in seeds)
    assert run_seed(11, 10, 2.0, 0.0, 0) == run_seed(11, 10.0, 2, 0, 0)
    assert run_seed(11, 10, 2.0, 0.0, 0) != run_seed(12, 10, 2.0, 0.0, 0)


def test_run_length_changes_the_run_id_but_not_the_seed(tmp_path):
    short, long = plan_tasks(_spec(), tmp_path)[0], plan_tasks(_spec(T=6.0), tmp_path)[0]
    assert short.seed == long.seed
    assert short.run_id != long.run_id


def test_estimate_scales_with_runs_and_length():
    small, big = estimate(_spec()), estimate(_spec(T=30.0, realizations=6))
    assert small.n_runs == 12
    assert big.n_runs == 24
    assert big.cpu_seconds > 2 * small.cpu_seconds
    assert big.disk_bytes > 2 * small.disk_bytes
    paper = estimate(load_spec("paper"))
    assert 1e4 < paper.cpu_seconds < 1e6
    assert 1e8 < paper.disk_bytes < 1e10


def test_the_exact_estimate_is_within_1_5x_of_the_measured_paper_grid_at_every_length():
    """Measured on this 2-core machine (src/rodfall/sweep/data/paper_exact_costs.json): every
    condition of the paper grid, 2 to 32 realizations each; and the l/d = 3000 part of
    the exact campaign, 789 runs in 5430 s wall on 2 workers."""
    spec = load_spec("paper")
    measured = json.loads((RESULTS / "paper_exact_costs.json").read_text())["conditions"]
    assert len(measured) == 149
    by_l: dict[float, list[float]] = {}
    for row in measured:
        c = next(c for c in spec.conditions()
                 if c.l == row["l"] and abs(c.rho_l2 / row["rho_l2"] - 1) < 1e-5)
        kernel = exact_kernel_seconds(c.rho_l2, c.l, row["T"], row["dt"])
        by_l.setdefault(c.l, [0.0, 0.0])
        by_l[c.l][0] += kernel
        by_l[c.l][1] += row["kernel_seconds"]
    for l, (est, got) in by_l.items():
        assert 1 / 1.5 < est / got < 1.5, (l, est / got)
    part = estimate(load_spec(str(ROOT / "validation/paper/campaigns/paper-exact-l3000.toml")))
    assert 1 / 1.25 < part.cpu_seconds / (2 * 5430 * 800 / 789) < 1.25


def test_the_exact_estimate_follows_the_run_length_through_trapping_and_the_first_contacts():
    """Exact campaigns of the whole paper grid at T = 200 and 1000 (2 realizations) and
    the demo (T = 200, 16), in the fit, and out of it fig2 (T = 600, 32) and the exact-2
    reruns of the 31 frictionless paper conditions where rods trap (32 each), all run
    here (src/rodfall/sweep/data/*_costs.json): each campaign's estimated integrated steps
    within 1.25x of measured, each length's within 1.6x (0.64-1.54 measured; 2
    realizations make the short campaigns' lengths noisy). Steps, not seconds: the
    machine's time per step varies between days (67 ns in the fits' data, 45 ns on the
    day these ran). Scaling the paper-T steps by T / T_paper
    instead (the model before) gave 0.41 of the steps at T = 200 and 0.37 of the demo's."""
    names = ("cost_T200_exact_costs", "cost_T1000_exact_costs", "demo_exact_costs",
             "fig2_exact_costs", "paper_exact2_trapping_l10-30_costs",
             "paper_exact2_trapping_l100-3000_costs")
    for name in names:
        rows = json.loads((RESULTS / f"{name}.json").read_text())["conditions"]
        assert {r["mu"] for r in rows} == {0.0}
        by_l: dict[float, list[float]] = {}
        for r in rows:
            t = by_l.setdefault(r["l"], [0.0, 0.0])
            t[0] += r["n"] * exact_steps(r["rho_l2"], r["l"], r["T"], r["dt"])
            t[1] += r["n"] * r["steps_integrated"]
        est, got = (sum(v[i] for v in by_l.values()) for i in (0, 1))
        assert 1 / 1.25 < est / got < 1.25, (name, est / got)
        for l, (e, m) in by_l.items():
            assert 1 / 1.6 < e / m < 1.6, (name, l, e / m)
    assert {json.loads((RESULTS / f"{n}.json").read_text())["conditions"][0]["T"]
            for n in names[:4]} == {200.0, 600.0, 1000.0}
    # where most rods trap early a longer run costs hardly more; where none trap, T-fold
    dense, dilute = (23.2079441681, 30.0), (5.0, 300.0)
    assert exact_kernel_seconds(*dense, 10000.0, 1e-6) < 1.1 * exact_kernel_seconds(
        *dense, 5000.0, 1e-6)
    assert exact_kernel_seconds(*dilute, 10000.0, 1e-6) == pytest.approx(
        2 * exact_kernel_seconds(*dilute, 5000.0, 1e-6), rel=0.05)
    # a run never integrates more steps than it lasts, however dense (beyond the grid the
    # fitted trapping rate ends runs within time units), and longer runs never cost less
    for rho_l2, l in ((500.0, 10.0), (500.0, 30.0), (100.0, 10.0), (0.05, 10000.0)):
        lasts = mean_run_time(trap_rate(rho_l2, l), 5000.0)
        assert exact_steps(rho_l2, l, 5000.0, 1e-6) <= 0.9 * lasts / 1e-6 * (1 + 1e-12)
        costs = [exact_steps(rho_l2, l, T, 1e-6) for T in (10.0, 200.0, 5000.0, 1e5)]
        assert all(b >= a * (1 - 1e-12) for a, b in itertools.pairwise(costs))
    assert mean_run_time(0.0, 500.0) == 500.0
    assert mean_run_time(1e-9, 500.0) == pytest.approx(500.0, rel=1e-6)
    assert mean_run_time(0.01, 1e6) == pytest.approx(100.0, rel=1e-9)
    assert trap_rate(*dense) > 100 * trap_rate(*dilute)
    assert transient_time(10000) < 1000


def test_the_exact_friction_estimate_is_within_1_6x_of_each_measured_part():
    """The exact friction parts run here (src/rodfall/sweep/data/friction_exact_costs.json,
    per condition: realizations and mean kernel CPU seconds): each (l, mu) part's kernel
    estimate within 1.6x of measured where it took an hour or more ((3000, 1): 0.67),
    within 2x where less ((10, 0.3): 0.54), and the whole within 1.15x."""
    rows = json.loads((RESULTS / "friction_exact_costs.json").read_text())["conditions"]
    parts: dict[tuple[float, float], list[float]] = {}
    for r in rows:
        t = parts.setdefault((r["l"], r["mu"]), [0.0, 0.0])
        t[0] += r["n"] * exact_kernel_seconds(r["rho_l2"], r["l"], r["T"], r["dt"], r["mu"])
        t[1] += r["n"] * r["kernel_seconds"]
    assert {mu for _, mu in parts} == {0.1, 0.3, 1.0}
    assert len(parts) >= 17
    for key, (est, got) in parts.items():
        bound = 1.6 if got >= 3600 else 2.0
        assert 1 / bound < est / got < bound, (key, est / got)
    total = [sum(v[i] for v in parts.values()) for i in (0, 1)]
    assert 1 / 1.15 < total[0] / total[1] < 1.15
    # the factor is what run_seconds applies to friction with the exact method
    spec = load_spec("friction")
    c = next(c for c in spec.conditions() if c.l == 1000 and c.mu == 1.0)
    p = spec.params(c)
    setup = estimate_run_seconds(spec, c) - exact_kernel_seconds(c.rho_l2, c.l, p.run_time,
                                                                 p.dt, c.mu)
    assert 0 < setup < 1
    for method in ("exact", "fast"):
        assert friction_factor(0.0, 1000, method) == 1.0
        assert friction_factor(0.01, 1000, method) == friction_factor(0.1, 1000, method)
        assert friction_factor(1.0, 30, method) == pytest.approx(
            friction_factor(1.0, 3000, method))


def test_the_fast_friction_estimate_is_within_1_5x_of_the_measured_friction_fast_campaign():
    """friction-fast (fast 9, 14304 runs) run fresh on 2 workers in 851 s; its per-condition
    kernel costs in src/rodfall/sweep/data/friction_fast_costs.json: each (l, mu) part's kernel
    estimate within 1.5x of measured and the whole campaign's wall within 1.5x. Without
    the friction factor the estimate is 1.6x too high overall and 3.7x at mu = 1."""
    costs = json.loads((RESULTS / "friction_fast_costs.json").read_text())
    parts: dict[tuple[float, float], list[float]] = {}
    for r in costs["conditions"]:
        t = parts.setdefault((r["l"], r["mu"]), [0.0, 0.0])
        t[0] += r["n"] * r["T"] * fast_kernel_rate(r["rho_l2"], r["l"]) * friction_factor(
            r["mu"], r["l"], "fast")
        t[1] += r["n"] * r["kernel_seconds"]
    assert len(parts) == 21
    assert sum(r["n"] for r in costs["conditions"]) == 14304
    for key, (est, got) in parts.items():
        assert 1 / 1.5 < est / got < 1.5, (key, est / got)
    assert friction_factor(1.0, 1000, "fast") < 0.5  # sticking rods trap: runs end early
    spec = load_spec("friction-fast")
    wall = estimate(spec).wall_seconds(2)
    assert 851 / 1.25 < wall < 851 * 1.25, wall
    # run_seconds applies the fast factor: a fast run at mu = 1 is its fixed terms plus
    # the frictionless kernel rate times the factor
    c = next(c for c in spec.conditions() if c.l == 1000 and c.mu == 1.0)
    p = spec.params(c)
    fixed = (SETUP_SECONDS + p.n_obstacles * PER_OBSTACLE_SECONDS
             + p.run_time / spec.sample_dt * PER_SAMPLE_SECONDS)
    kernel = p.run_time * fast_kernel_rate(c.rho_l2, c.l) * friction_factor(1.0, c.l, "fast")
    assert estimate_run_seconds(spec, c) == pytest.approx(fixed + kernel, rel=1e-12)


def test_the_fixed_per_run_terms_are_those_measured_run_by_run():
    """benchmarks/measure_fixed_costs.py on the paper sample and the demo (277 runs, CPU
    seconds outside the kernel: the rest of simulate, the record, the file): the
    constants are its fit, and over those runs they give the measured total within 10%,
    the paper-T runs and the demo's short ones alike."""
    from scipy.optimize import nnls

    runs = json.loads((RESULTS / "fixed_costs.json").read_text())["runs"]
    assert len(runs) == 277
    fixed = np.array([r["simulate_rest"] + r["record"] + r["file"] for r in runs])
    a = np.c_[np.ones(len(runs)), [r["n_obstacles"] for r in runs],
              [r["samples"] for r in runs]]
    fit, _ = nnls(a, fixed)
    model = np.array([SETUP_SECONDS, PER_OBSTACLE_SECONDS, PER_SAMPLE_SECONDS])
    np.testing.assert_allclose(model, fit, rtol=0.1)
    short = np.array([r["T"] < 1000 for r in runs])
    assert 100 < short.sum() < len(runs) - 100
    for part in (short, ~short):
        assert (a[part] @ model).sum() == pytest.approx(fixed[part].sum(), rel=0.1)


@pytest.mark.parametrize("method", ["exact", "fast"])
def test_the_estimate_is_within_1_5x_of_a_one_realization_sample_of_the_paper_grid(method):
    """Issue 13's check: realization 0 of every paper condition (149 runs), run fresh with
    2 workers and nothing else running; its wall time from start to end
    (src/rodfall/sweep/data/paper_sample_*_costs.json; 932 s exact, 13.6 s fast)."""
    measured = json.loads((RESULTS / f"paper_sample_{method}_costs.json").read_text())
    assert len(measured["conditions"]) == 149
    spec = load_spec(str(ROOT / f"validation/costs/campaigns/paper-sample-{method}.toml"))
    ratio = estimate(spec).wall_seconds(2) / measured["campaign_wall_seconds"]
    assert 1 / 1.5 < ratio < 1.5, ratio


def test_the_fast_estimate_is_within_1_5x_of_the_measured_paper_fast_campaign():
    """The whole paper-fast campaign (fast 9) run fresh on 2 workers, its
    wall time and per-condition costs in src/rodfall/sweep/data/paper_fast_costs.json."""
    fast = load_spec("paper-fast")
    costs = json.loads((RESULTS / "paper_fast_costs.json").read_text())
    wall = costs["campaign_wall_seconds"]
    assert 2 * wall / 1.5 < estimate(fast).cpu_seconds < 2 * wall * 1.5
    measured = costs["conditions"]
    ratios = [row["T"] * fast_kernel_rate(row["rho_l2"], row["l"]) / row["kernel_seconds"]
              for row in measured]  # the rate is per unit of T: trapping is in it
    assert len(ratios) == 149
    # every condition's kernel within 3x but at most two where most rods trap early (the
    # smooth rate misses when: at (30, 23.2) the runs end at t ~ 600 of 5000 and cost 3.6x
    # the rate, at (10, 7.34) a third of it)
    outside = [row for row, ratio in zip(measured, ratios, strict=True)
               if not 1 / 3 < ratio < 3]
    assert len(outside) <= 2
    assert all(row["t_end"] < 0.5 * row["T"] for row in outside)
    assert min(ratios) > 1 / 4
    assert max(ratios) < 5
    assert abs(np.mean(np.log10(ratios))) < 0.05  # and no bias over the grid


def test_every_part_of_an_exact_grid_runs_its_presets_runs_and_the_fast_presets_seeds(tmp_path):
    """The exact grids run in parts (validation/*/campaigns/*-exact-*.toml, split by length,
    density or what was complete at a session's end) are compared with the fast presets condition by
    condition and exported together: each part's run must be one of its preset's (same
    state point, so the same run file) and start as the fast preset's run does: seeds
    depend only on the campaign seed, the condition and the realization
    (``test_seeds_depend_only_on_condition_and_realization``), so equal campaign seeds and
    conditions give the fast preset's seed map."""
    files = sorted(ROOT.glob("validation/*/campaigns/*-exact-*.toml"))
    assert any(f.name.startswith("friction-") for f in files)
    for preset in ("paper", "friction"):
        exact, fast = load_spec(preset), load_spec(f"{preset}-fast")
        assert fast.seed == exact.seed
        assert set(fast.conditions()) == set(exact.conditions())
        runs = {t.run_id for t in plan_tasks(exact, tmp_path)}
        for f in (f for f in files if f.name.startswith(f"{preset}-")):
            tasks = plan_tasks(load_spec(str(f)), tmp_path)
            assert tasks, f.name
            outside = [t.run_id for t in tasks if t.run_id not in runs]
            assert not outside, (f.name, len(outside))


def test_a_condition_whose_field_holds_no_obstacle_is_refused_at_load():
    with pytest.raises(SpecError, match=r"sweep\.rho_l2: .* = 0 obstacles: raise rho_l2 "
                       r"above 0.5 / box_factor\^2 = 5e-05 or box_factor \(condition"):
        parse_spec({"sweep": {**TINY, "rho_l2": [1.0, 1e-6]}})


def test_a_start_spread_too_fast_to_resolve_contacts_is_refused_at_load():
    """simulate refuses a start that moves 0.1 contact radii in a dt; a campaign whose
    spread would draw such starts is refused when it is read, not run by run."""
    for key, value in (("vx_std", 1e5), ("omega_std", 1e4), ("vx_std", [1.0, 1e5])):
        with pytest.raises(SpecError, match=rf"sweep\.{key}: a start six spreads"):
            parse_spec({"sweep": {**TINY, key: value}})
    assert parse_spec({"sweep": {**TINY, "vx_std": 100.0}}).vx_std == 100.0
