"""Runs that leave the soft contact's domain in a campaign: finished, summarized apart.

A run whose overlap passes half the contact distance ends as ``outcome ==
"left_domain"`` (the engine's contract): the campaign records it as a finished run, its
condition's summary reads the observables from the other runs and says how many left
(``n_left_domain``, ``frac_left_domain``) and how deep any contact went (``max_overlap``),
and ``sweep status`` and ``sweep export`` name those conditions.
"""

from __future__ import annotations

import json
import math

import pandas as pd
import pytest
from click.testing import CliRunner
from sweep_helpers import assert_same_runs

from rodfall.analysis import summarize_condition
from rodfall.cli import main
from rodfall.sweep import load_campaign, parse_spec, run_campaign
from rodfall.sweep.export import export_campaign
from rodfall.trajectory import Trajectory

#: A contact 1e7 times softer than the paper's (k = 30): a rod falling onto an obstacle
#: at ~1 sqrt(g d) overlaps it by ~v sqrt(m/k) = 0.2 d, so some runs pass d/4 and others
#: do not (12 runs: one batch in lanes, serially).
SOFT = {"l": [10], "rho_l2": [8.0], "realizations": 12, "T": 3.0, "sample_dt": 0.01,
        "store_dt": 0.1, "seed": 11, "k": 30.0}


@pytest.fixture(scope="module")
def soft(tmp_path_factory):
    out = tmp_path_factory.mktemp("soft")
    report = run_campaign(parse_spec({"sweep": dict(SOFT)}), out, workers=1)
    return out, report


def test_a_run_that_left_the_domain_is_finished_and_recorded(soft, tmp_path):
    out, report = soft
    assert report.complete
    assert report.n_failed == 0
    assert report.n_done == 12
    campaign = load_campaign(out)
    trajs = [Trajectory.load(campaign.path(r["run_id"])) for r in campaign.runs()]
    left = [t for t in trajs if t.outcome == "left_domain"]
    assert 0 < len(left) < 12
    for t in left:  # ended where the overlap passed d/4, before T
        assert t.stats["exit_overlap"] > 0.25 * t.params.d
        assert t.t_end < 3.0
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["sessions"][-1]["lanes"] is True
    # one by one: the same files, to the byte
    alone = run_campaign(parse_spec({"sweep": dict(SOFT)}), tmp_path / "alone", workers=1,
                         lanes=False)
    assert alone.complete
    assert assert_same_runs(out, tmp_path / "alone") == 12


def _same(a: float, b: float) -> bool:
    return (math.isnan(a) and math.isnan(b)) or a == pytest.approx(b, rel=1e-12)


def test_the_summary_reads_observables_from_the_other_runs_and_says_so(soft):
    out, _ = soft
    campaign = load_campaign(out)
    trajs = {r["run_id"]: Trajectory.load(campaign.path(r["run_id"])) for r in campaign.runs()}
    n_left = sum(t.outcome == "left_domain" for t in trajs.values())
    (c,) = campaign.conditions()
    records = campaign.records(c)
    assert sum(r["left_domain"] for r in records) == n_left
    inside = [r for r in records if not r["left_domain"]]
    expected = summarize_condition(inside)
    for row in (campaign.summary().iloc[0], pd.read_csv(out / "summary.csv").iloc[0]):
        assert (row["n_runs"], row["n_left_domain"]) == (12 - n_left, n_left)
        assert row["frac_left_domain"] == pytest.approx(n_left / 12)
        assert row["max_overlap"] == pytest.approx(
            max(t.stats["max_overlap"] for t in trajs.values()), rel=1e-12)
        for key in ("plateau_speed", "tau_rot", "y_trap_mean"):
            assert _same(row[key], expected[key]), key


def test_status_and_export_name_the_conditions(soft, tmp_path):
    out, _ = soft
    n_left = sum(r["left_domain"] for r in load_campaign(out).records(10, 8.0))
    line = f"l=10 rho_l2=8 mu=0: {n_left} of 12 finished runs, largest overlap"
    status = CliRunner().invoke(main, ["sweep", "status", str(out)])
    assert status.exit_code == 0
    assert f"{n_left} run(s) in 1 condition(s)" in status.output
    assert line in status.output
    assert "12 done, 0 failed, 0 missing of 12 planned" in status.output
    report = export_campaign(out, tmp_path / "soft.h5")
    assert any("1 condition(s) hold runs that left the contact's domain" in n
               for n in report.notes)
    exported = load_campaign(report.path)
    pd.testing.assert_frame_equal(exported.summary(), load_campaign(out).summary())
    status = CliRunner().invoke(main, ["sweep", "status", str(report.path)])
    assert line in status.output
    # a summary remade from the export's records (thinned) counts the same runs out
    again = exported.summary(fraction=0.7)
    assert int(again.iloc[0]["n_left_domain"]) == n_left
