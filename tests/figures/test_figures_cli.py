"""`rodfall figure`, `rodfall demo`, `rodfall animate` on small real campaigns."""

from __future__ import annotations

from pathlib import Path

import pytest
from click.testing import CliRunner

from rodfall.cli.figures import animate, demo, figure
from rodfall.sweep import CampaignSpec, load_campaign, run_campaign


@pytest.fixture(scope="module")
def tiny_campaign(tmp_path_factory) -> Path:
    """l/d = 10 at two densities, two short runs each: not any figure's full data."""
    out = tmp_path_factory.mktemp("tiny")
    spec = CampaignSpec.from_dict(dict(l=[10], rho_l2=[1.0, 5.0], realizations=2, seed=3,
                                       T=5.0, sample_dt=0.01, store_dt=0.1))
    report = run_campaign(spec, out, workers=1)
    assert report.n_done == 4
    return out


@pytest.fixture(scope="module")
def demo_dir(tmp_path_factory) -> tuple[Path, object]:
    out = tmp_path_factory.mktemp("demo") / "campaign"
    result = CliRunner().invoke(demo, ["--out", str(out), "--realizations", "2", "--T", "5",
                                       "--workers", "1", "--quiet"])
    return out, result


def test_figure_on_a_campaign_without_its_data_names_what_is_missing(tiny_campaign):
    result = CliRunner().invoke(figure, ["6", str(tiny_campaign), "--out",
                                         str(tiny_campaign / "f6.png")])
    assert result.exit_code != 0
    assert "Fig. 6 has no data" in result.output
    assert "'friction'" in result.output
    assert "mu=0.1" in result.output
    assert "mu=1" in result.output
    result = CliRunner().invoke(figure, ["2", str(tiny_campaign), "--out",
                                         str(tiny_campaign / "f2.png")])
    assert result.exit_code != 0
    assert "l/d=30 at rho l^2 = 0.1, 0.7, 5, 30" in result.output
    assert "'fig2'" in result.output
    assert not (tiny_campaign / "f2.png").exists()


@pytest.mark.parametrize(("number", "suffix"), [(1, "svg"), (3, "pdf"), (4, "png"), (5, "svg")])
def test_figure_draws_partial_data_and_says_what_is_missing(tiny_campaign, number, suffix):
    out = tiny_campaign / f"fig{number}.{suffix}"
    result = CliRunner().invoke(figure, [str(number), str(tiny_campaign), "--out", str(out)])
    assert result.exit_code == 0, result.output
    assert out.stat().st_size > 1000
    assert f"wrote {out}" in result.output
    if number > 1:
        assert f"Fig. {number}: drawn from 2 condition(s); missing" in result.output
        assert "'paper' preset" in result.output


def test_figure_refuses_bad_arguments(tiny_campaign, tmp_path):
    runner = CliRunner()
    assert runner.invoke(figure, ["7", str(tiny_campaign)]).exit_code == 2
    result = runner.invoke(figure, ["3", str(tiny_campaign), "--out", "x.jpg"])
    assert result.exit_code == 2
    assert ".pdf, .png or .svg" in result.output
    result = runner.invoke(figure, ["3", str(tmp_path)])
    assert result.exit_code == 1
    assert "not a campaign directory" in result.output


def test_demo_runs_end_to_end_and_its_directory_is_a_campaign(demo_dir):
    out, result = demo_dir
    assert result.exit_code == 0, result.output
    for name in ("fig2.png", "speed.png"):
        path = out / "figures" / name
        assert path.stat().st_size > 10_000
        assert f"wrote {path}" in result.output
    assert len(load_campaign(out).conditions()) >= 7
    runner = CliRunner()
    for number in (2, 3):
        target = out / f"redrawn{number}.pdf"
        redo = runner.invoke(figure, [str(number), str(out), "--out", str(target)])
        assert redo.exit_code == 0, redo.output
        assert target.stat().st_size > 1000


def test_animate_writes_a_movie_of_one_run(demo_dir, tmp_path):
    out, _ = demo_dir
    run_file = sorted((out / "runs").glob("*.h5"))[0]
    result = CliRunner().invoke(animate, [str(run_file), "--out", str(tmp_path / "run.mp4"),
                                          "--frames", "4", "--fps", "5"])
    assert result.exit_code == 0, result.output
    written = Path(result.output.strip().splitlines()[-1].removeprefix("wrote "))
    assert written.stat().st_size > 1000
    if written.suffix == ".gif":
        assert "ffmpeg is not installed" in result.output
    result = CliRunner().invoke(animate, [str(run_file), "--out", str(tmp_path / "a.avi")])
    assert result.exit_code == 2
    assert ".mp4 or .gif" in result.output
