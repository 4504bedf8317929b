"""docs/scaling.md's tables are what the committed exports give: the page includes
validation/scaling/scaling-tables.md, written by validation/scaling/report.py; this test
regenerates it from the data and compares (no number on the page is typed by hand)."""


import pytest
from report_scripts import ROOT, load_report


@pytest.fixture(scope="module")
def report():
    return load_report("scaling")


def test_the_committed_tables_are_what_the_exports_give(report):
    if report.find("paper-exact2.h5") is None or report.find("paper-fast.h5") is None:
        pytest.fail("the paper exports are not committed where report.find looks")
    committed = report.TABLES.read_text(encoding="utf-8")
    fresh = report.render()
    assert committed == fresh, "run: python validation/scaling/report.py"


def test_the_page_includes_the_tables_and_its_figures_exist(report):
    page = (ROOT / "docs" / "scaling.md").read_text(encoding="utf-8")
    assert "{include} ../validation/scaling/scaling-tables.md" in page
    assert report.FIG_T.is_file()
    if report.find("paper-fast-3T.h5") is not None:
        assert report.FIG_3T.is_file()
    assert "## Rods ten times longer" in page
    assert "validation/long-rods/" in page


def test_the_tables_carry_the_claims_tables_numbers(report):
    # the rising branch's steepest local slope per l/d appears as the claims give it
    claims = report._claims("paper-exact2.h5")
    text = report.TABLES.read_text(encoding="utf-8")
    for l, d in claims["speed_intermediate_local"].detail["per_length"].items():
        assert f"{d['slope']:.2f} ± {d['se']:.2f} ({d['rho_l2_mid']:.3g})" in text, l
