"""What a figure needs from a campaign, and the notes on what is missing."""

from __future__ import annotations

import pytest
from synthetic import FakeCampaign

from rodfall import figures
from rodfall.figures import data


def test_requirement_splits_present_and_missing_conditions_within_tolerance():
    req = data.Requirement("Fig. X", "fig2", ((30.0, 0.1, 0.0), (30.0, 0.7, 0.0)))
    present, missing = req.split([(30.0, 0.1 * (1 + 1e-10), 0.0), (300.0, 0.7, 0.0)])
    assert present == [(30.0, 0.1, 0.0)]
    assert missing == [(30.0, 0.7, 0.0)]
    with pytest.raises(data.MissingDataError, match=r"needs l/d=30 at rho l\^2 = 0.1, 0.7"):
        data.check(req, [])


def test_preset_conditions_are_the_sweep_presets():
    assert data.preset_conditions("fig2") == tuple(
        (l, r, 0.0) for l in (30.0, 300.0) for r in (0.1, 0.7, 5.0, 30.0))
    paper = data.preset_conditions("paper")
    assert len(paper) == len(data.paper_grid())
    assert {mu for *_, mu in data.preset_conditions("friction")} == {0.1, 0.3, 1.0}


def test_long_lists_of_conditions_are_summarised_per_friction_coefficient():
    text = data.describe_conditions(data.paper_grid(mus=(0.1,)))
    assert text.startswith("149 conditions with l/d = 10, 30, 100, 300, 1000, 3000, 10000")
    assert text.endswith("at mu=0.1")


class _Unfinished(FakeCampaign):
    def missing(self):
        return [{"l": 30.0, "rho_l2": 5.0, "mu": 0.0, "failed": True},
                {"l": 30.0, "rho_l2": 30.0, "mu": 0.0, "failed": False}]


def test_render_notes_the_planned_runs_without_a_result():
    camp = _Unfinished([(30.0, 5.0, 0.0), (30.0, 30.0, 0.0)])
    _, notes = figures.render(3, camp)
    assert "2 planned run(s) of this campaign have no result (1 failed" in notes[-1]
    assert "l/d=30 at rho l^2 = 5, 30" in notes[-1]
    with pytest.raises(ValueError, match="figures 1-6"):
        figures.render(7, camp)
