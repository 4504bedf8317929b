"""Bad input anywhere (Params fields, `rodfall run` options, campaign keys) gives one line
naming the field, never a traceback; nothing is simulated before the input is checked."""

from __future__ import annotations

import dataclasses
import math

import pytest
from click.testing import CliRunner
from sweep_helpers import TINY

import rodfall.engine
from rodfall import ParameterError, Params
from rodfall.cli import main
from rodfall.params import check_run_size
from rodfall.sweep import SpecError, parse_spec

BAD = [math.nan, math.inf, -math.inf, -3.0, 0.0, 1e308, -1e308, "abc", True, None, [1.0]]
FIELDS = [f.name for f in dataclasses.fields(Params) if f.name not in ("allow_dense", "force_dt")]


class WouldSimulate(Exception):
    pass


@pytest.fixture
def no_simulation(monkeypatch):
    """`simulate` raises: what the checks let through is reported, not run."""
    def refuse(*args, **kwargs):
        raise WouldSimulate
    monkeypatch.setattr(rodfall.engine, "simulate", refuse)


@pytest.mark.parametrize("name", FIELDS)
@pytest.mark.parametrize("value", BAD, ids=repr)
def test_params_field_refused_with_its_name_or_accepted(name, value):
    kwargs = {"l": 30.0, "rho_l2": 5.0, name: value}
    try:
        p = Params(**kwargs)
    except ParameterError as exc:
        text = str(exc)
        assert "\n" not in text, text
        assert text.split(" ", 1)[0] == name, text
        return
    assert name in ("g", "mu", "T") or (name == "eps" and value is True) or (
        name in ("obstacle_radius", "field_angle", "field_disorder") and value == 0.0), (
        name, value)
    try:  # an accepted Params: its run fits in memory, or check_run_size names T
        check_run_size(p)
    except ParameterError as exc:
        refused = str(exc)
    else:
        return
    assert name == "T", refused
    assert refused.startswith("T = "), refused


def _run(*args):
    return CliRunner().invoke(main, ["run", *map(str, args), "--quiet"])


@pytest.mark.parametrize("option", ["--l", "--rho-l2", "--d", "--m", "--g", "--k", "--eps",
                                    "--dt", "--mu", "--box-factor", "--obstacle-radius",
                                    "--T", "--sample-dt",
                                    "--seed", "--method", "--out"])
@pytest.mark.parametrize("value", ["nan", "inf", "-inf", "-3", "0", "1e308", "-1e308", "abc",
                                   "1e12", ""], ids=repr)
def test_run_option_gives_one_line_naming_it(no_simulation, tmp_path, option, value):
    base = {"--l": "30", "--rho-l2": "5", "--T": "1"}
    args = [a for k, v in {**base, option: value}.items() for a in (k, v)]
    if option == "--out":
        args[-1] = str(tmp_path / "nodir" / value) if value else str(tmp_path)
    result = _run(*args)
    if isinstance(result.exception, WouldSimulate):  # accepted: the run would start
        return
    assert result.exit_code in (1, 2), (args, result.output)
    assert not isinstance(result.exception, Exception) or isinstance(
        result.exception, SystemExit), repr(result.exception)
    lines = [s for s in result.output.splitlines() if s.startswith("Error")]
    assert len(lines) == 1, result.output
    assert "Traceback" not in result.output, result.output
    named = option.lstrip("-").replace("-", "_")
    # the field, or a constraint that involves it (``k`` in "dt must be <= 0.05 sqrt(m/k)")
    assert option in lines[0] or named in lines[0], lines[0]


@pytest.mark.parametrize("args", [("--l", "1e308", "--rho-l2", "5"),
                                  ("--l", "30", "--rho-l2", "5", "--seed", "-3"),
                                  ("--l", "30", "--rho-l2", "5", "--T", "1e12"),
                                  ("--l", "30", "--rho-l2", "5", "--out", "/proc/x.h5")])
def test_reported_cli_tracebacks_are_now_messages(no_simulation, args):
    result = _run(*args)
    assert result.exit_code in (1, 2), result.output
    assert result.output.startswith(("Error", "Usage")), result.output
    if "1e12" in args:
        assert "PiB of memory" in result.output
        assert "raise sample_dt" in result.output


def test_run_keeps_an_existing_out_file_unless_forced(no_simulation, tmp_path):
    kept = tmp_path / "kept.h5"
    kept.write_bytes(b"an export")
    result = _run("--l", "30", "--rho-l2", "5", "--T", "1", "--out", kept)
    assert result.exit_code == 1
    assert "--force" in result.output
    assert kept.read_bytes() == b"an export"
    forced = _run("--l", "30", "--rho-l2", "5", "--T", "1", "--out", kept, "--force")
    assert isinstance(forced.exception, WouldSimulate)
    text = _run("--l", "30", "--rho-l2", "5", "--T", "1", "--out", tmp_path / "run.txt")
    assert text.exit_code == 2
    assert ".h5" in text.output


KEYS = ["l", "rho_l2", "mu", "realizations", "seed", "T", "sample_dt", "store_dt", "method",
        "vx_std", "omega_std", "coarse_dt", "max_lag", "allow_dense", "d", "m", "g", "k",
        "eps", "dt", "box_factor", "obstacle_radius"]


@pytest.mark.parametrize("key", KEYS)
@pytest.mark.parametrize("value", [*BAD[:-2], [], [1.0, -1.0], {"x": 1}, "missing"], ids=repr)
def test_campaign_key_refused_naming_it_or_accepted(key, value):
    sweep = dict(TINY)
    if value == "missing":
        sweep.pop(key, None)
    else:
        sweep[key] = value
    try:
        parse_spec({"sweep": sweep})
    except SpecError as exc:
        text = str(exc)
        # the key, or the cut rho (d + 2a) l <= 1 that a huge d or a applies to every condition
        assert "\n" not in text, text
        assert f"sweep.{key}" in text or (
            key in ("d", "obstacle_radius") and "cut by rho d l" in text), text
        return
    assert value == "missing" or key in ("mu", "g", "vx_std", "omega_std") or (
        key == "obstacle_radius" and value == 0.0) or (
        key == "allow_dense" and value is True) or (key == "rho_l2" and value == [])
