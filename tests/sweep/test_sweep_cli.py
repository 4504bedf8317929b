"""`rodfall sweep show|run|status|presets` and `rodfall analyze` through click."""

from __future__ import annotations

import pandas as pd
import pytest
from click.testing import CliRunner
from sweep_helpers import TINY, toml_text

from rodfall.cli.sweep import analyze, sweep


def _invoke(command, *args):
    return CliRunner().invoke(command, [str(a) for a in args])


def test_show_prints_runs_cpu_disk_and_cut_conditions():
    result = _invoke(sweep, "show", "paper", "--workers", 64)
    assert result.exit_code == 0, result.output
    assert "runs: 4768 (32 realizations per condition)" in result.output
    assert "estimated CPU time:" in result.output
    assert "on 64 worker(s)" in result.output
    assert "estimated disk:" in result.output
    assert "26 cut by rho d l <= 1" in result.output
    assert "l = 10: rho_l2 = 10.7722, 15.8114" in result.output


def test_presets_are_listed():
    result = _invoke(sweep, "presets")
    assert result.exit_code == 0
    from rodfall.sweep import presets

    listed = [line.split()[0] for line in result.output.splitlines()]
    assert listed == list(presets.NAMES)  # every preset, in order (more get added)
    assert listed[:7] == ["paper", "paper-fast", "fig2", "friction", "friction-fast", "demo",
                          "convergence"]


@pytest.mark.parametrize(("text", "message"), [
    (toml_text({**TINY, "colour": 1}), "sweep.colour: unknown key"),
    (toml_text({**TINY, "l": [30, -10]}), "sweep.l[1]: must be > 0"),
    (toml_text({**TINY, "realizations": 0}), "sweep.realizations: must be >= 1"),
    ("[sweep]\nl = [30, 300\n", "malformed TOML"),
])
def test_bad_campaign_files_exit_nonzero_and_write_nothing(tmp_path, text, message):
    spec = tmp_path / "campaign.toml"
    spec.write_text(text)
    out = tmp_path / "out"
    for args in (("run", spec, "--out", out), ("show", spec)):
        result = _invoke(sweep, *args)
        assert result.exit_code != 0
        assert message in result.output
        assert str(spec) in result.output
    assert not out.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["campaign.toml"]


def test_run_status_analyze_round_trip(tmp_path):
    spec = tmp_path / "campaign.toml"
    spec.write_text(toml_text(TINY))
    out = tmp_path / "out"
    result = _invoke(sweep, "run", spec, "--out", out, "--workers", 1, "--no-progress")
    assert result.exit_code == 0, result.output
    assert "12 run, 0 already done, 0 failed, of 12" in result.output
    again = _invoke(sweep, "run", spec, "--out", out, "--workers", 1, "--no-progress")
    assert "0 run, 12 already done" in again.output
    assert "note:" not in again.output
    status = _invoke(sweep, "status", out, "--missing")
    assert status.exit_code == 0
    assert "12 done, 0 failed, 0 missing of 12 planned" in status.output
    (out / "summary.csv").unlink()
    result = _invoke(analyze, out)
    assert result.exit_code == 0, result.output
    assert "summary of 4 conditions" in result.output
    table = pd.read_csv(out / "summary.csv")
    assert list(table[["l", "rho_l2"]].itertuples(index=False, name=None)) == [
        (10, 2), (10, 8), (30, 2), (30, 8)]
    assert _invoke(sweep, "status", tmp_path).exit_code != 0  # not a campaign directory


def test_status_says_what_the_done_runs_took_and_the_missing_ones_should(tmp_path):
    from rodfall.sweep import load_campaign
    from rodfall.sweep.estimate import run_seconds
    from rodfall.sweep.storage import run_info
    from rodfall.sweep.text import human_seconds

    spec = tmp_path / "campaign.toml"
    spec.write_text(toml_text(TINY))
    out = tmp_path / "out"
    assert _invoke(sweep, "run", spec, "--out", out, "--workers", 1, "--no-progress"
                   ).exit_code == 0
    campaign = load_campaign(out)
    runs = campaign.runs()
    gone = runs[-2:]  # both at (30, 8): two runs missing
    est = {c: run_seconds(campaign.spec, c) for c in campaign.spec.conditions()}
    done = [(est[(r["l"], r["rho_l2"], 0.0)], run_info(campaign.path(r["run_id"]))["cpu_seconds"])
            for r in runs[:-2]]
    for r in gone:
        campaign.path(r["run_id"]).unlink()
    status = _invoke(sweep, "status", out, "-j", 4)
    assert status.exit_code == 0, status.output
    line = next(x for x in status.output.splitlines() if x.startswith("  time:"))
    cpu, left_est = sum(c for _, c in done), 2 * est[(30.0, 8.0, 0.0)]
    assert f"the 10 done runs' kernels took {human_seconds(cpu)} of CPU" in line
    assert f"{cpu / sum(e for e, _ in done):.2f}x their whole-run estimate" in line
    assert f"the 2 missing: {human_seconds(left_est)} estimated" in line
    ratio = cpu / sum(e for e, _ in done)
    assert f"~{human_seconds(left_est * ratio)} at the done runs' ratio" in line
    # two runs keep two of the four workers busy: half their CPU time, not a quarter
    assert f"~{human_seconds(left_est * ratio / 2)} wall on 4 worker(s)" in line
