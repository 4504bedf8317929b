"""Every figure legible at full data: no legend over data or insets, no inset over data or
across its panel's frame, no two texts overlapping (:mod:`legibility`). Figs. 3-6 are
drawn from a synthetic summary on the paper's grid (7 lengths x 25 densities, obeying
the paper's scaling laws, :mod:`paper_like`), Fig. 5(a) with 32 runs per condition;
Figs. 1 and 2 from the synthetic campaign of Fig. 2's conditions."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest
from legibility import problems

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "analysis"))
from paper_like import paper_like_records, paper_like_summary

from rodfall.figures import (
    fig1_model,
    fig2_dynamics,
    fig3_speed,
    fig4_rotation,
    fig5_trapping,
    fig6_friction,
)


@pytest.fixture(scope="module")
def full_summary():
    return paper_like_summary(seed=0)


def _draw(number, full_summary, campaign):
    if number == 1:
        return fig1_model.from_campaign(campaign)[0]
    if number == 2:
        return fig2_dynamics.from_campaign(campaign)[0]
    if number == 3:
        return fig3_speed.draw(full_summary)[0]
    if number == 4:
        return fig4_rotation.draw(full_summary)[0]
    if number == 5:
        return fig5_trapping.draw(paper_like_records(full_summary), full_summary)[0]
    friction = paper_like_summary(seed=1, mus=(0.1, 0.3, 1.0), a_by_mu={1.0: 0.1})
    return fig6_friction.draw(friction)[0]


@pytest.mark.parametrize("number", [1, 2, 3, 4, 5, 6])
def test_figure_is_legible_at_full_data(number, full_summary, campaign):
    fig = _draw(number, full_summary, campaign)
    assert problems(fig) == []


def test_the_checker_sees_a_legend_over_data_and_colliding_labels(full_summary):
    fig, ax = fig4_rotation.draw(full_summary)
    ax.legend(loc="center")  # over the collapse
    ax.text(0.1, -0.02, "a note on the tick labels", transform=ax.transAxes, va="top")
    ax.child_axes[0].yaxis.labelpad = 40  # the Fig. 4 problem: into the main axis label
    found = problems(fig)
    assert any("legend covers" in p for p in found)
    assert any("inset's labels reach the panel's frame" in p for p in found)
    assert any(p.startswith("text overlap") for p in found)


def test_the_agreement_figure_is_legible_at_full_data(full_summary):
    """Fast vs exact over the whole grid (two independent synthetic campaigns)."""
    from rodfall.analysis.agreement import compare_summaries
    from rodfall.figures import agreement

    other = paper_like_summary(seed=5)
    fig, axes = agreement.draw(compare_summaries(full_summary, other))
    assert problems(fig) == []
    gids = {str(artist.get_gid()) for ax in axes.flat for artist in ax.get_children()}
    assert len({g for g in gids if g.startswith("plateau_speed l=")}) == 7  # one per length


def test_the_agreement_figure_says_so_where_an_observable_has_no_values(full_summary):
    """tau_rot is NaN where the ensemble C(t) never reaches 1/e (the densest frictional
    conditions): its panel says so instead of staying blank, and the z panel skips it."""
    import warnings

    from rodfall.analysis.agreement import compare_summaries
    from rodfall.figures import agreement

    dense = full_summary.assign(tau_rot=float("nan"), tau_rot_err=float("nan"))
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # an empty density histogram divides by zero
        fig, axes = agreement.draw(compare_summaries(dense, paper_like_summary(seed=5)))
    assert problems(fig) == []
    gids = {str(a.get_gid()) for ax in axes.flat for a in ax.get_children()}
    assert "no values" in gids and "z tau_rot" not in gids
    assert "z plateau_speed" in gids


def test_the_agreement_figure_marks_each_friction_coefficient():
    """A frictional comparison (three mu) keeps the mu apart: a marker each, a legend of
    them beside that of the lengths, and still nothing over the data."""
    from rodfall.analysis.agreement import compare_summaries
    from rodfall.figures import agreement

    mus = (0.1, 0.3, 1.0)
    exact = paper_like_summary(seed=1, mus=mus, a_by_mu={1.0: 0.1})
    fast = paper_like_summary(seed=2, mus=mus, a_by_mu={1.0: 0.1})
    fig, axes = agreement.draw(compare_summaries(exact, fast))
    assert problems(fig) == []
    assert _markers_by_mu(axes) == {"0.1": "o", "0.3": "s", "1": "^"}
    legends = [c for c in axes.flat[5].get_children() if c.__class__.__name__ == "Legend"]
    assert sorted(leg.get_title().get_text() for leg in legends) == ["$\\mu$", "$l/d$"]
    # beyond five mu the markers repeat: no condition left undrawn
    many = [0.05, 0.1, 0.2, 0.3, 0.5, 1.0]
    six = paper_like_summary(seed=3, mus=tuple(many)).query("l == 100")
    _, axes = agreement.draw(compare_summaries(six, six))
    assert len(_markers_by_mu(axes)) == 6


def _markers_by_mu(axes):
    """``mu`` -> marker of the plateau panel's points (not their error bars' caps)."""
    lines = [line for line in axes.flat[0].get_lines()
             if str(line.get_gid()).startswith("plateau_speed l=")
             and line.get_marker() not in "_|"]
    return {str(line.get_gid()).split(" mu=")[1]: line.get_marker() for line in lines}
