"""The rest of a campaign: its conditions not yet complete anywhere, as a campaign file.

A long grid runs in parts over several sessions or machines; what one part left undone
is worth a file of its own, so a fresh machine runs exactly those conditions (and the
others' runs are not repeated). :func:`rest_spec` takes a spec and the campaigns that
hold some of its runs (directories or exports) and returns the spec's conditions that
no source holds complete, as a ``points`` spec with the same seeds and run files;
:func:`spec_toml` writes it. A condition counts as complete only when every one of its
runs is done with the installed algorithm: same state point (so the same seed, method,
length and sampling) and no stale run (another algorithm version; runs kept with
``--keep-stale`` count), all in one source (an export keeps one source's runs of a
condition, so a condition split between two sources is not complete).
"""

from __future__ import annotations

import json
import math
import tomllib
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from .condition import Condition
from .plan import plan_tasks
from .spec import AXIS_DEFAULTS, CampaignSpec, SpecError, parse_spec

__all__ = ["RestReport", "rest_spec", "spec_toml"]


@dataclass(frozen=True)
class RestReport:
    """What :func:`rest_spec` found.

    Attributes
    ----------
    spec : CampaignSpec or None
        The conditions still to run, as a ``points`` spec (None when every condition is
        complete).
    complete : int
        Conditions of the whole campaign that one source holds complete.
    rest : int
        Conditions of the rest (``spec``), those not complete.
    runs : int
        Runs of the rest.
    """

    spec: CampaignSpec | None
    complete: int
    rest: int
    runs: int


def rest_spec(spec: CampaignSpec, sources: Sequence[Any], name: str | None = None
              ) -> RestReport:
    """The conditions of ``spec`` that no campaign of ``sources`` holds complete.

    Parameters
    ----------
    spec : CampaignSpec
        The whole campaign (a preset or part).
    sources : sequence of Campaign or ExportedCampaign
        Campaigns holding runs of ``spec`` (others' runs are ignored).
    name : str, optional
        Name of the rest (default: ``spec.name + "-rest"``).

    Returns
    -------
    RestReport
        The rest as a spec whose runs are ``spec``'s runs of those conditions, with the
        same run ids (checked).
    """
    done = [_done_ids(src) for src in sources]
    tasks = plan_tasks(spec, ".")  # only the run ids are used, not the paths
    by_condition: dict[Condition, list[str]] = {}
    for task in tasks:
        by_condition.setdefault(task.point.condition, []).append(task.run_id)
    # complete in one source: an export keeps one source's runs of a condition
    complete = {c for c, ids in by_condition.items()
                if any(all(i in ids_done for i in ids) for ids_done in done)}
    left = [c for c in spec.conditions() if c not in complete]
    if not left:
        return RestReport(None, len(complete), 0, 0)
    base = name or f"{spec.name or 'campaign'}-rest"
    where = ", ".join(str(src.out) for src in sources)
    description = (f"The {len(left)} condition(s) of {spec.name or 'the campaign'} not "
                   + (f"complete in {where} ({len(complete)} were)" if sources else "run")
                   + ": same seeds and run files. Export it together with the --complete-only "
                   "exports of those sources.")
    rest = parse_spec(_rest_data(spec, left, base, description), source=base)
    want = [t.run_id for t in tasks if t.point.condition not in complete]
    if [t.run_id for t in plan_tasks(rest, ".")] != want:  # a guard: seeds must not move
        raise SpecError(f"{base}: the rest would not plan the campaign's own runs")
    return RestReport(rest, len(complete), len(left), rest.n_runs)


def _done_ids(src: Any) -> set[str]:
    """Run ids ``src`` holds done with the installed algorithm (or kept stale)."""
    stale = {r["run_id"] for r in src.stale() if not r["kept"]}
    return {r["run_id"] for r in src.runs() if r["done"] and r["run_id"] not in stale}


def _rest_data(spec: CampaignSpec, conditions: list[Condition], name: str,
               description: str) -> dict[str, Any]:
    """The parsed-TOML form of ``spec`` restricted to ``conditions`` (as points)."""
    axes = set(spec.axes)
    sweep: dict[str, Any] = {"realizations": spec.realizations, "seed": spec.seed}
    for key in ("T", "sample_dt", "store_dt", "method", "vx_std", "omega_std", "coarse_dt",
                "max_lag"):
        value = getattr(spec, key)
        if key not in axes and value is not None:
            sweep[key] = value
    if spec.allow_dense:
        sweep["allow_dense"] = True
    if spec.extendable:
        sweep["extendable"] = True
    sweep.update({k: v for k, v in spec.physics.items() if k not in axes})
    points = []
    for c in conditions:
        point: dict[str, Any] = {"l": c.l, "rho_l2": c.rho_l2, "mu": c.mu}
        for key, value in c.axes:
            if value is None and AXIS_DEFAULTS[key] is not None:
                raise SpecError(f"{name}: {key} = None cannot be written as a point")
            if value is not None:
                point[key] = value
        points.append(point)
    sweep["points"] = points
    return {"name": name, "description": description, "sweep": sweep}


def spec_toml(spec: CampaignSpec) -> str:
    """A campaign file that parses back to ``spec`` (a ``points`` spec, as
    :func:`rest_spec` makes)."""
    if not spec.points:
        raise ValueError("spec_toml writes points specs only")
    data = _rest_data(spec, spec.conditions(), spec.name, spec.description)
    sweep = data["sweep"]
    lines = [f"name = {_value(spec.name)}", f"description = {_value(spec.description)}", "",
             "[sweep]"]
    lines += [f"{k} = {_value(v)}" for k, v in sweep.items() if k != "points"]
    lines.append("points = [")
    lines += ["    { " + ", ".join(f"{k} = {_value(v)}" for k, v in p.items()) + " },"
              for p in sweep["points"]]
    lines.append("]")
    text = "\n".join(lines) + "\n"
    back = parse_spec(tomllib.loads(text), source=spec.name)
    if back.to_dict() != spec.to_dict():  # a guard: the file must mean the spec
        raise ValueError(f"{spec.name}: the written campaign would not read back the same")
    return text


def _value(v: Any) -> str:
    """A TOML scalar."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        return repr(v) if math.isfinite(v) else ("inf" if v > 0 else "-inf")
    if isinstance(v, str):  # JSON escapes are TOML basic-string escapes; TOML bars DEL too
        return json.dumps(v, ensure_ascii=False).replace("\x7f", "\\u007f")
    raise TypeError(f"cannot write {v!r} as TOML")

