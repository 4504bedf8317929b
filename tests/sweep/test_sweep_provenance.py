"""Saved figures carry their campaign's provenance (PNG text chunks, PDF / SVG metadata)."""

from __future__ import annotations

import json
import re

import matplotlib
import pytest
from click.testing import CliRunner
from PIL import Image
from sweep_helpers import TINY

from rodfall import ALGORITHM_VERSIONS, __version__
from rodfall.cli import main
from rodfall.sweep import load_campaign, parse_spec, run_campaign

matplotlib.use("Agg")


@pytest.fixture(scope="module")
def campaign_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("prov") / "c"
    run_campaign(parse_spec({"name": "tiny", "sweep": dict(TINY)}), out, workers=1)
    return out


def _check(prov, c):
    assert prov["runs"] == 12
    assert prov["conditions"] == 4
    assert prov["rodfall_version"] == __version__
    assert prov["algorithm_versions"] == {"exact": ALGORITHM_VERSIONS["exact"]}
    assert prov["spec_hash"] == c.spec_hash
    assert prov["campaign"] == "tiny"


def test_png_figure_has_source_and_rodfall_text_chunks(campaign_dir, tmp_path):
    out = tmp_path / "f3.png"
    result = CliRunner().invoke(main, ["figure", "3", str(campaign_dir), "--out", str(out)])
    assert result.exit_code == 0, result.output
    c = load_campaign(campaign_dir)
    text = Image.open(out).text
    assert text["Source"] == f"rodfall campaign tiny (spec {c.spec_hash})"
    _check(json.loads(text["rodfall"]), c)
    line = next(s for s in result.output.splitlines() if s.startswith("provenance:"))
    assert c.spec_hash in line
    assert "12 runs, 4 conditions" in line
    assert f"exact v{ALGORITHM_VERSIONS['exact']}" in line


def test_pdf_and_svg_figures_carry_the_same_metadata(campaign_dir, tmp_path):
    c = load_campaign(campaign_dir)
    pdf, svg = tmp_path / "f1.pdf", tmp_path / "f1.svg"
    for path in (pdf, svg):
        result = CliRunner().invoke(main, ["figure", "1", str(campaign_dir), "--out", str(path)])
        assert result.exit_code == 0, result.output
    raw = pdf.read_bytes().decode("latin-1")

    def info(key):  # a PDF string of the info dictionary, unescaped
        value = re.search(rf"/{key} \((.*)\)\n", raw).group(1)
        return value.replace("\\(", "(").replace("\\)", ")")

    assert info("Subject") == f"rodfall campaign tiny (spec {c.spec_hash})"
    assert info("Keywords").startswith("rodfall {")
    _check(json.loads(info("Keywords").removeprefix("rodfall ")), c)
    text = svg.read_text()
    assert f"rodfall campaign tiny (spec {c.spec_hash})" in text
    blob = re.search(r"<dc:description>(.*?)</dc:description>", text, re.S).group(1)
    _check(json.loads(blob.replace("&quot;", '"')), c)


def test_a_figure_drawn_from_part_of_its_campaign_says_so_in_its_metadata(campaign_dir,
                                                                          tmp_path):
    out = tmp_path / "f3.png"
    result = CliRunner().invoke(main, ["figure", "3", str(campaign_dir), "--out", str(out)])
    assert result.exit_code == 0, result.output
    printed = [s.removeprefix("note: ") for s in result.output.splitlines()
               if s.startswith("note: ")]
    assert printed
    assert "missing" in printed[0]
    assert json.loads(Image.open(out).text["rodfall"])["notes"] == printed


def test_a_whole_campaign_figure_has_no_notes(campaign_dir, tmp_path):
    out = tmp_path / "f1.png"
    result = CliRunner().invoke(main, ["figure", "1", str(campaign_dir), "--out", str(out)])
    assert result.exit_code == 0, result.output
    assert "note:" not in result.output
    assert "notes" not in json.loads(Image.open(out).text["rodfall"])
