"""Every figure legible at full data (:mod:`legibility`): every text at least 8 pt where
the figure is printed at the journal's column width, no legend, inset or text over data,
no inset's label on its panel's frame or ticks, no text on another axes' area, no two
texts overlapping, every guide line with its slope written next to it; Fig. 5(a) with a
symbol and colour of its own per series, Fig. 3 with lines and markers read on a slide.
Figs. 3-6 are drawn from a synthetic summary on the paper's grid (7 lengths x 25
densities, obeying the paper's scaling laws, :mod:`paper_like`), Fig. 5(a) with 32 runs
per condition; Figs. 1 and 2 from the synthetic campaign of Fig. 2's conditions. Each
check is also shown to catch the fault it names."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest
from legibility import (
    draw,
    duplicate_symbols,
    printed_scale,
    problems,
    saved_width,
    small_fonts,
    stated_slope,
    symbols,
    talk_problems,
    text_artists,
    texts_on_other_axes,
    thin_series,
    unlabelled_guides,
)

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "analysis"))
from paper_like import paper_like_records, paper_like_summary

from rodfall.figures import (
    fig1_model,
    fig2_dynamics,
    fig3_speed,
    fig4_rotation,
    fig5_trapping,
    fig6_friction,
    style,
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
    assert talk_problems(fig) == []
    # drawn at a column's width, and saved within it: printed at its nominal size
    assert fig.get_figwidth() in (style.SINGLE_COLUMN, style.DOUBLE_COLUMN)
    assert saved_width(fig) <= fig.get_figwidth()
    assert printed_scale(fig) == 1.0
    sizes = [t.get_fontsize() for _, _, t in text_artists(fig)]
    assert len(sizes) > 10
    assert min(sizes) >= style.MIN_FONT_PT


@pytest.mark.parametrize("number", [3, 4, 5])
def test_every_guide_has_its_slope_written_next_to_it(number, full_summary, campaign):
    fig = _draw(number, full_summary, campaign)
    draw(fig)
    guides = [(ax, line) for ax in fig.axes for line in ax.get_lines()
              if line.get_gid() == "guide"]
    assert len(guides) == {3: 4, 4: 2, 5: 1}[number]
    for ax, line in guides:
        said = [stated_slope(t.get_text()) for t in ax.texts if t.get_gid() == "guide label"]
        assert style.line_slope(line) in [pytest.approx(v, abs=1e-12) for v in said]
    assert unlabelled_guides(fig) == []


def test_the_checker_sees_a_guide_without_its_slope(full_summary):
    fig, axes = fig3_speed.draw(full_summary)
    labels = [t for t in axes[1].texts if t.get_gid() == "guide label"]
    assert [t.get_text() for t in labels] == [r"$\propto x^{-1/2}$", r"$\propto x^{1}$"]
    labels[0].remove()  # the dilute guide unlabelled
    labels[1].set_text(r"$\propto x^{2}$")  # the wrong slope
    style.guide(axes[2], 1.0, (1.0, 0.3), (0.5, 2.0), text=None)  # no text at all
    draw(fig)
    found = unlabelled_guides(fig)
    assert sum("slope -0.5 has no label" in p for p in found) == 1
    assert sum("slope 1 has no label" in p for p in found) == 2  # (b) and the new one
    # a label far from its line does not count either
    fig, axes = fig3_speed.draw(full_summary)
    label = next(t for t in axes[2].texts if stated_slope(t.get_text()) == -0.5)
    label.set_position((0.0, 200.0))  # points away
    draw(fig)
    assert any("slope -0.5" in p for p in unlabelled_guides(fig))


def test_slope_text_writes_fractions_and_decimals():
    assert style.slope_text(-0.5) == r"$\propto x^{-1/2}$"
    assert style.slope_text(1.0) == r"$\propto x^{1}$"
    assert style.slope_text(5 / 3, r"\rho") == r"$\propto \rho^{5/3}$"
    assert style.slope_text(0.8) == r"$\propto x^{0.8}$"
    for slope in (-3.0, -2.0, -0.5, 0.5, 0.8, 1.0, 5 / 3):
        assert stated_slope(style.slope_text(slope)) == pytest.approx(slope, abs=1e-15)


def test_the_checker_sees_small_fonts_and_a_figure_printed_shrunk(full_summary):
    fig, ax = fig4_rotation.draw(full_summary)
    ax.child_axes[0].tick_params(labelsize=6)  # the old inset ticks
    found = small_fonts(_drawn(fig))
    assert found
    assert all("inset" in p and "6.00 pt" in p for p in found)
    fig, _ = fig4_rotation.draw(full_summary)
    fig.set_figwidth(5.0)  # wider than a column: printed at 3.375 / 5 (well, two columns)
    assert small_fonts(_drawn(fig)) == []  # a double-column figure, 5 in wide
    fig.set_figwidth(9.0)
    draw(fig)
    assert printed_scale(fig) < 0.8
    found = small_fonts(fig)
    assert found[0].startswith("figure 9.00 in wide")
    assert len(found) > 10


def _drawn(fig):
    draw(fig)
    return fig


def test_fig4_inset_stays_clear_of_the_main_axis_and_the_checker_sees_it(full_summary):
    fig, ax = fig4_rotation.draw(full_summary)
    draw(fig)
    assert texts_on_other_axes(fig) == []
    main = ax.get_window_extent()
    inset = ax.child_axes[0].get_tightbbox()
    ticks = ax.yaxis.get_major_ticks()[0].tick1line.get_markersize() * fig.dpi / 72
    assert inset.x0 > main.x0 + ticks  # its y label right of the main axis' ticks
    fig, ax = fig4_rotation.draw(full_summary)
    ax.child_axes[0].set_position([0.1, 0.6, 0.3, 0.35])  # the old bounds, roughly
    ax.child_axes[0].set_axes_locator(None)
    ax.child_axes[0].yaxis.labelpad = 12
    draw(fig)
    assert any(p.startswith("axes1(inset) ylabel reaches the frame of axes0")
               for p in texts_on_other_axes(fig))


def test_the_checker_sees_a_legend_on_the_next_panel(full_summary):
    fig, axes = fig5_trapping.draw(paper_like_records(full_summary), full_summary)
    draw(fig)
    assert texts_on_other_axes(fig) == []
    fig.set_layout_engine("none")  # the panels stay where they are
    axes[1].legend(handles=axes[1].get_legend().legend_handles, loc="center",
                   bbox_to_anchor=(0.2, 0.5), bbox_transform=fig.transFigure)  # (b)'s on (a)
    draw(fig)
    assert any("legend" in p and "lies on the area of axes0" in p
               for p in texts_on_other_axes(fig))


def _many_density_records(ls=(100.0, 1000.0), n_rho=25):
    """Every run trapped at each of ``n_rho`` densities: all drawn in Fig. 5(a). The
    distances are exponential of mean ``10 / (rho^3 l^2)`` (the paper's collapse)."""
    rng = np.random.default_rng(3)
    rhos = np.geomspace(0.05, 500.0, n_rho)
    return {(l, float(r)): [{"fall": float(f), "trapped": True}
                            for f in rng.exponential(10.0 / ((r / l**2) ** 3 * l**2), 32)]
            for l in ls for r in rhos}


def test_fig5a_gives_every_series_its_own_symbol_and_colour(full_summary):
    """25 densities at two lengths: 50 curves, no two alike in marker, fill and colour;
    each density one symbol (the legend's) across the lengths, each length one colour."""
    records = _many_density_records()
    fig, axes = fig5_trapping.draw(records, full_summary)
    assert talk_problems(fig) == []
    ax = axes[0]
    drawn = symbols(ax, "survival l=")
    assert len(drawn) == 50
    assert duplicate_symbols(ax, "survival l=") == []
    by_rho, by_l = {}, {}
    for gid, (marker, filled, colour) in drawn.items():
        l, rho = (part.split("=")[1] for part in gid.split()[1:])
        by_rho.setdefault(rho, set()).add((marker, filled))
        by_l.setdefault(l, set()).add(colour)
    assert all(len(v) == 1 for v in by_rho.values())
    assert len(by_rho) == 25
    assert len({next(iter(v)) for v in by_rho.values()}) == 25  # 13 open, 12 filled
    assert all(len(v) == 1 for v in by_l.values())
    assert len(by_l) == 2
    legend = ax.get_legend()  # the densities' symbols
    entries = {t.get_text(): (h.get_marker(), h.get_markerfacecolor() != "none")
               for t, h in zip(legend.get_texts(), legend.legend_handles, strict=True)}
    assert len(set(entries.values())) == 25
    for rho, (sym,) in by_rho.items():
        assert entries[f"{float(rho):.3g}"] == sym
    # the lengths' legend shows colours only: the symbols are the densities'
    lengths = next(a for a in ax.artists if a is not legend)
    assert {h.get_marker() for h in lengths.legend_handles} == {""}


def test_the_checker_sees_series_told_apart_by_nothing():
    """The old scheme (13 markers cycled, all open): 1.58 and 232 shared a circle."""
    fig = style.new_figure((3, 3))
    ax = fig.subplots()
    for i, rho in enumerate((1.58, 2.32, 232.0)):
        marker = "os"[i % 2] if i < 2 else "o"
        ax.plot([1, 2], [i, i], marker=marker, mfc="none", color="tab:blue",
                gid=f"survival l=100 rho_l2={rho:g}")
    (problem,) = duplicate_symbols(ax, "survival l=")
    assert "rho_l2=1.58 and survival l=100 rho_l2=232" in problem


def test_fig3_reads_on_a_slide(full_summary):
    """Lines 1 pt and markers 4.5 pt, the legend above the panels off every axes."""
    fig, axes = fig3_speed.draw(full_summary)
    draw(fig)
    assert thin_series(fig, "speed l=") == []
    (legend,) = fig.legends
    box = legend.get_window_extent()
    assert all(box.y0 >= ax.get_tightbbox().y1 - 1 for ax in axes)
    assert len(legend.get_texts()) == 7
    for ax in axes:
        ax.get_lines()[0].set_linewidth(0.6)  # the old width
    found = thin_series(fig, "speed l=")
    assert len(found) == 3
    assert all("line 0.60 pt" in p for p in found)


def test_the_checker_sees_a_legend_over_data_and_colliding_labels(full_summary):
    fig, ax = fig4_rotation.draw(full_summary)
    ax.legend(loc="center")  # over the collapse
    ax.text(0.1, -0.02, "a note on the tick labels", transform=ax.transAxes, va="top")
    ax.child_axes[0].yaxis.labelpad = 40  # the Fig. 4 problem: into the main axis label
    found = talk_problems(fig)
    assert any("legend covers" in p for p in found)
    assert any("inset's labels reach the panel's frame" in p for p in found)
    assert any(p.startswith("text overlap") for p in found)
    # the layout part alone sees the same, and nothing of the print checks
    layout = problems(fig)
    assert layout
    assert set(layout) <= set(found)
    ax.child_axes[0].tick_params(labelsize=5)
    assert not any("small font" in p for p in problems(fig))
    assert any("small font" in p for p in talk_problems(fig))


def test_the_agreement_figure_is_legible_at_full_data(full_summary):
    """Fast vs exact over the whole grid (two independent synthetic campaigns)."""
    from rodfall.analysis.agreement import compare_summaries
    from rodfall.figures import agreement

    other = paper_like_summary(seed=5)
    fig, axes = agreement.draw(compare_summaries(full_summary, other))
    assert talk_problems(fig) == []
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
    assert talk_problems(fig) == []
    gids = {str(a.get_gid()) for ax in axes.flat for a in ax.get_children()}
    assert "no values" in gids
    assert "z tau_rot" not in gids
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
    assert talk_problems(fig) == []
    assert _markers_by_mu(axes) == {"0.1": "o", "0.3": "s", "1": "^"}
    legends = [c for c in axes.flat[5].get_children() if c.__class__.__name__ == "Legend"]
    assert sorted(leg.get_title().get_text() for leg in legends) == ["$\\mu$", "$l/d$",
                                                                      "z of"]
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
