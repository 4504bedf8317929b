"""`rodfall reproduce` on tiny stand-ins for the paper's campaigns (short T, 2 runs per
condition, given with --spec): plan, estimate, dry run, runs, resume, figures, claims,
and claims from an export given with --from."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from click.testing import CliRunner

from rodfall import reproduce as rep
from rodfall.cli.reproduce import reproduce
from rodfall.figures import export_needs
from rodfall.sweep import presets
from rodfall.sweep.export import export_campaign

TINY = {
    "fig2": dict(name="tiny-fig2", l=[30], rho_l2=[0.7, 5.0], T=2.0),
    "paper": dict(name="tiny-paper", l=[10, 30], rho_l2=[0.1, 1.0, 5.0], T=3.0),
    "friction": dict(name="tiny-friction", l=[30], rho_l2=[0.7, 5.0], mu=[0.1, 0.3, 1.0],
                     T=2.0),
}


def _toml(folder: Path, role: str) -> Path:
    spec = TINY[role]
    text = "\n".join(f"{k} = {v!r}".replace("'", '"') for k, v in spec.items()
                     if k != "name")
    path = folder / f"{role}.toml"
    path.write_text(f'name = "{spec["name"]}"\n[sweep]\n{text}\nrealizations = 2\n'
                    f"seed = 5\nsample_dt = 0.01\nstore_dt = 0.1\n", encoding="utf-8")
    return path


@pytest.fixture(scope="module")
def tiny_specs(tmp_path_factory) -> list[str]:
    folder = tmp_path_factory.mktemp("specs")
    return [a for role in TINY for a in ("--spec", f"{role}={_toml(folder, role)}")]


@pytest.fixture(scope="module")
def reproduced(tmp_path_factory, tiny_specs):
    out = tmp_path_factory.mktemp("reproduce") / "out"
    args = ["--out", str(out), *tiny_specs, "--workers", "1", "--format", "png",
            "--no-progress"]
    first = CliRunner().invoke(reproduce, args)
    second = CliRunner().invoke(reproduce, args)
    return out, first, second


def test_plan_takes_each_figures_campaign_fast_only_where_validated(tmp_path):
    steps = rep.plan(tmp_path, fast=True)
    validated = "friction-fast" in presets.NAMES  # the preset of the fast friction grid
    assert [(s.role, s.name, s.figures) for s in steps] == [
        ("fig2", "fig2", (1, 2)), ("paper", "paper-fast", (3, 4, 5)),
        ("friction", "friction-fast" if validated else "friction", (6,))]
    assert steps[0].spec.method == "exact"
    assert steps[1].spec.method == "fast"
    if validated:
        assert steps[2].spec.method == "fast"
        assert "validated" in steps[2].note
    else:
        assert steps[2].spec.method == "exact"
        assert "no validated fast method with friction" in steps[2].note
    assert [s.spec.name for s in rep.plan(tmp_path)] == ["fig2", "paper", "friction"]
    only = rep.plan(tmp_path, only=[3, 6])
    assert [s.role for s in only] == ["paper", "friction"]
    assert [s.role for s in rep.plan(tmp_path, only=[1])] == ["fig2"]
    with pytest.raises(ValueError, match="no figure 7"):
        rep.plan(tmp_path, only=[7])
    with pytest.raises(ValueError, match="no campaign role"):
        rep.plan(tmp_path, sources={"fig9": "x"})


def test_dry_run_prints_the_estimate_and_runs_nothing(tmp_path):
    out = tmp_path / "dry"
    result = CliRunner().invoke(reproduce, ["--out", str(out), "--dry-run", "--only", "2,3"])
    assert result.exit_code == 0, result.output
    assert "fig2: campaign fig2 (method exact; Fig. 2)" in result.output
    assert "paper: campaign paper (method exact; Fig. 3)" in result.output
    assert "4768 runs, 0 already done" in result.output
    assert "total still to run" in result.output
    assert "friction" not in result.output
    assert not out.exists()


def test_reproduce_runs_draws_every_figure_and_writes_the_claims(reproduced):
    out, first, _ = reproduced
    assert first.exit_code == 0, first.output
    for n in range(1, 7):
        assert (out / "figures" / f"fig{n}.png").stat().st_size > 1000, first.output
    for name in ("tiny-fig2", "tiny-paper", "tiny-friction"):
        assert (out / "campaigns" / name / "manifest.json").is_file()
    text = (out / "claims.md").read_text()
    assert "| 3(b) | dilute" in text
    assert "tiny-paper: measured ± SE" in text
    assert "friction_moderate" not in text  # keys stay in the JSON, claims in words here
    assert "nonmonotonic drift remains pronounced" in text
    data = json.loads((out / "claims.json").read_text())
    assert data[0]["label"] == "tiny-paper"
    assert data[0]["friction_source"] == "tiny-friction"
    keys = {c["key"] for c in data[0]["claims"]}
    assert {"speed_dilute", "speed_dense", "tau_rot_dilute", "trap_distance",
            "friction_moderate", "friction_strong"} <= keys
    assert data[0]["provenance"]["campaign"] == "tiny-paper"


def test_a_second_call_resumes_and_runs_nothing(reproduced):
    _, first, second = reproduced
    assert "paper: 12 run, 0 already done" in first.output
    assert second.exit_code == 0, second.output
    assert "12 runs, 12 already done; estimated 0 s CPU" in second.output
    assert "paper: 0 run, 12 already done" in second.output


def test_claims_and_figures_from_an_export_without_running(reproduced, tmp_path):
    out, _, _ = reproduced
    export = tmp_path / "paper.h5"
    export_campaign([out / "campaigns" / "tiny-paper"], export, needs=export_needs)
    new = tmp_path / "again"
    result = CliRunner().invoke(reproduce, [
        "--out", str(new), "--only", "3,4", "--from", f"paper={export}",
        "--compare", f"copy={out / 'campaigns' / 'tiny-paper'}", "--format", "png"])
    assert result.exit_code == 0, result.output
    assert f"paper: read from {export} (Figs. 3, 4); nothing to run" in result.output
    assert not (new / "campaigns").exists()
    assert (new / "figures" / "fig3.png").is_file()
    assert (new / "figures" / "fig4.png").is_file()
    data = json.loads((new / "claims.json").read_text())
    assert [c["label"] for c in data] == ["paper", "copy"]
    same = [{k: c[k] for k in ("key", "value", "verdict")} for c in data[0]["claims"]]
    assert same == [{k: c[k] for k in ("key", "value", "verdict")} for c in data[1]["claims"]]


def test_bad_options_are_refused(tmp_path):
    runner = CliRunner()
    result = runner.invoke(reproduce, ["--out", str(tmp_path), "--from", "paper"])
    assert result.exit_code != 0
    assert "ROLE=PATH" in result.output
    result = runner.invoke(reproduce, ["--out", str(tmp_path), "--from", "paper=/no/such"])
    assert result.exit_code != 0
    assert "no such campaign" in result.output
    result = runner.invoke(reproduce, ["--out", str(tmp_path), "--only", "2,x"])
    assert result.exit_code != 0
    assert "figure numbers" in result.output
    result = runner.invoke(reproduce, ["--out", str(tmp_path), "--only", "9", "--dry-run"])
    assert result.exit_code != 0
    assert "no figure 9" in result.output


def test_reproduce_with_lanes_runs_the_same_exact_campaign(reproduced, tiny_specs, tmp_path):
    """``--lanes``: the paper stand-in runs in batches (the manifest says so) and its run
    files hold the same samples as those run one by one."""
    import h5py

    out0, first, _ = reproduced
    assert first.exit_code == 0, first.output
    out = tmp_path / "lanes"
    result = CliRunner().invoke(reproduce, ["--out", str(out), *tiny_specs, "--only", "3",
                                            "--workers", "1", "--format", "png",
                                            "--no-progress", "--lanes"])
    assert result.exit_code == 0, result.output
    lanes_dir, alone_dir = out / "campaigns" / "tiny-paper", out0 / "campaigns" / "tiny-paper"
    manifest = json.loads((lanes_dir / "manifest.json").read_text())
    assert manifest["sessions"][-1]["lanes"] is True
    files = sorted(p.name for p in (alone_dir / "runs").glob("*.h5"))
    assert files == sorted(p.name for p in (lanes_dir / "runs").glob("*.h5"))
    assert files
    for name in files:
        with h5py.File(alone_dir / "runs" / name) as a, h5py.File(lanes_dir / "runs" / name) as b:
            for key in ("x", "y", "theta", "vx", "vy", "omega"):
                assert a["samples"][key][()].tobytes() == b["samples"][key][()].tobytes()
