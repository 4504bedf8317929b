"""docs/scaling.md's long-rods tables are what the committed runs give: the page includes
validation/long-rods/report.md, written by validation/long-rods/report.py from runs.json;
this test renders it again and compares, and checks the report's numbers on a small
hand-made runs table (no number on the page is typed by hand)."""

import math

import pytest
from report_scripts import ROOT, load_report


@pytest.fixture(scope="module")
def report():
    return load_report("long-rods")


def test_the_committed_report_is_what_runs_json_gives(report):
    assert report.RUNS.is_file(), "validation/long-rods/runs.json is not committed"
    assert report.main(["--check"]) == 0, "run: python validation/long-rods/report.py"
    page = (ROOT / "docs" / "scaling.md").read_text(encoding="utf-8")
    assert "{include} ../validation/long-rods/report.md" in page
    assert report.FIGURE.is_file()


def _run(method, rho, seed, outcome="ran_to_T", v=(1.0, 2.0, 3.0, 4.0), k=5e8, **kw):
    row = {"method": method, "l": 1e5, "rho_l2": rho, "k": k, "dt": 1e-6, "seed": seed,
           "outcome": outcome, "t_end": 100.0, "max_overlap": 0.1,
           "max_normal_speed": 1000.0, "exit_normal_speed": None, "cpu_seconds": 1.0,
           "speed_at": list(v), "sin_mean": [0.5, 0.6, 0.7, 0.9],
           "upright": [0.0, 0.1, 0.5, 0.8]}
    return row | kw


def test_speeds_and_left_runs_per_condition(report):
    runs = [_run("fast", 500.0, s, v=(1, 2, 3, 4 + s)) for s in range(3)]
    runs += [_run("fast", 500.0, 9, outcome="left_domain", v=(1, 2, math.nan, math.nan),
                  t_end=50.0, max_overlap=0.26, exit_normal_speed=6000.0)]
    runs += [_run("exact", 500.0, s, v=(1, 2, 3, 5 + s)) for s in range(2)]
    runs += [_run("fast", 500.0, s, k=8e9) for s in range(2)]
    text = report.render({"runs": runs})
    # fast: three runs ran to T with v(T) = 4, 5, 6 (mean 5, SE 1/sqrt(3)); one left
    assert f"| fast | 100000 | 500 | 4 | 1 | 2 ± 0 | 5 ± {1 / math.sqrt(3):.2g} |" in text
    assert "| fast | 100000 | 500 | 1 / 4 | 50 | 6000 | 5590 |" in text
    # the stiffer contact is its own condition, with its own d/4 speed: 0.25 sqrt(8e9)
    assert f"| fast, k = 8e+09 | 100000 | 500 | 0 / 2 | - | - | {0.25 * math.sqrt(8e9):.4g} |" \
        in text
    # exact 5.5 +- 0.5 against fast (same seeds 0, 1: 4.5 +- 0.5): z = 1 / sqrt(0.5)
    assert f"| {1 / math.sqrt(0.5):+.2f} |" in text
    assert "| fast, k = 8e+09 | 100000 | 2 | 2 |" in text  # cost per contact too
