"""The paper reproduced: its campaigns, Figs. 1-6 and the claims table, in one directory.

``rodfall reproduce --out DIR`` (:mod:`rodfall.cli.reproduce`) is a thin layer over
:func:`plan`, :func:`estimate_lines`, :func:`run_steps`, :func:`draw_figures` and
:func:`write_claims`. The layout of ``DIR``:

- ``campaigns/<name>/``: the campaign directories (``fig2``, ``paper`` or ``paper-fast``,
  ``friction``), resumable: a second call runs only what is missing;
- ``figures/figN.<fmt>``: the figures, each with its campaign's provenance in its
  metadata (:func:`rodfall.figures.save_figure`);
- ``claims.md`` and ``claims.json``: the paper's claims against the measured values
  (:mod:`rodfall.analysis.claims`), one column per campaign measured.

Each *role* (``fig2``, ``paper``, ``friction``) is a campaign the figures need; a role can
be given an existing campaign directory or export instead (``sources``), which is read
as it is and never run into, or another spec (``specs``, e.g. a smaller try-out).
"""

from __future__ import annotations

import json
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

__all__ = ["FIGURE_ROLES", "ROLES", "Step", "claims_markdown", "draw_figures",
           "estimate_lines", "measure_claims", "open_campaigns", "open_compared", "plan",
           "run_steps", "write_claims"]

#: Roles and their presets: (exact, fast). ``None``: no validated fast campaign.
ROLES: dict[str, tuple[str, str | None]] = {
    "fig2": ("fig2", None),
    "paper": ("paper", "paper-fast"),
    "friction": ("friction", "friction-fast"),
}
#: The role whose campaign each figure is drawn from (Fig. 1: any stored run; it uses
#: the first role of its tuple that the plan has).
FIGURE_ROLES: dict[int, tuple[str, ...]] = {
    1: ("fig2", "paper", "friction"), 2: ("fig2",), 3: ("paper",), 4: ("paper",),
    5: ("paper",), 6: ("friction",),
}

Log = Callable[[str], None]


@dataclass
class Step:
    """One campaign of the plan.

    ``spec`` is the campaign to run into ``path`` (None: ``path`` is an existing campaign
    directory or export, read as it is); ``note`` says why a choice was made (e.g. no
    validated fast method for friction).
    """

    role: str
    path: Path
    spec: Any = None
    note: str = ""
    figures: tuple[int, ...] = ()
    campaign: Any = field(default=None, repr=False)

    @property
    def runs(self) -> bool:
        return self.spec is not None

    @property
    def name(self) -> str:
        return self.spec.name if self.spec is not None else self.path.stem


def _figures_wanted(only: Iterable[int] | None) -> tuple[int, ...]:
    wanted = tuple(sorted(set(only))) if only else tuple(FIGURE_ROLES)
    bad = [n for n in wanted if n not in FIGURE_ROLES]
    if bad:
        raise ValueError(f"no figure {bad[0]}; the paper has figures 1-6")
    return wanted


def plan(out: str | Path, only: Iterable[int] | None = None, fast: bool = False,
         sources: Mapping[str, str | Path] | None = None,
         specs: Mapping[str, Any] | None = None) -> list[Step]:
    """The campaigns that figures ``only`` (default 1-6) need, in the order run.

    ``fast`` takes each role's validated fast preset where there is one; ``sources``
    maps roles to existing campaign directories or exports; ``specs`` maps roles to
    :class:`~rodfall.sweep.CampaignSpec` (or preset names, TOML paths) to run instead.
    """
    from .sweep import load_spec, presets

    sources, specs = dict(sources or {}), dict(specs or {})
    for key in (*sources, *specs):
        if key not in ROLES:
            raise ValueError(f"no campaign role {key!r} (roles: {', '.join(ROLES)})")
    wanted = _figures_wanted(only)
    roles: dict[str, list[int]] = {}
    for n in wanted:
        if n != 1:
            roles.setdefault(FIGURE_ROLES[n][0], []).append(n)
    if 1 in wanted:
        first = next((r for r in FIGURE_ROLES[1] if r in roles or r in sources),
                     FIGURE_ROLES[1][0])
        roles.setdefault(first, []).insert(0, 1)
    steps = []
    for role in ROLES:
        if role not in roles:
            continue
        figs = tuple(sorted(roles[role]))
        if role in sources:
            steps.append(Step(role, Path(sources[role]), None, "given, not run", figs))
            continue
        exact, fast_preset = ROLES[role]
        note = ""
        if role in specs:
            spec = specs[role] if not isinstance(specs[role], str | Path) \
                else load_spec(specs[role])
            note = "spec given"
        elif fast and fast_preset in presets.NAMES:
            spec = load_spec(fast_preset)
            note = "fast method (validated)"
        else:
            spec = load_spec(exact)
            if fast and role == "friction":
                note = ("no validated fast method with friction yet: exact method "
                        "(the 'friction' preset)")
            elif fast:
                note = "exact method (Fig. 2's short runs)"
        name = spec.name or role
        steps.append(Step(role, Path(out) / "campaigns" / name, spec, note, figs))
    return steps


def estimate_lines(steps: Sequence[Step], workers: int) -> list[str]:
    """The cost estimate (:func:`rodfall.sweep.estimate`) of each step still to run,
    pro rata of the runs already done in its directory, and the total."""
    from .sweep import estimate, load_campaign
    from .sweep.text import human_bytes, human_seconds

    lines, cpu_total, disk_total = [], 0.0, 0.0
    for step in steps:
        figs = ("Figs. " if len(step.figures) > 1 else "Fig. ") + ", ".join(
            map(str, step.figures))
        if not step.runs:
            lines.append(f"{step.role}: read from {step.path} ({figs}); nothing to run")
            continue
        est = estimate(step.spec)
        done = 0
        if (step.path / "manifest.json").is_file():
            try:
                done = int(load_campaign(step.path).status()["done"])
            except (OSError, ValueError, KeyError):
                done = 0
        left = max(0.0, 1.0 - done / max(est.n_runs, 1))
        cpu_total += est.cpu_seconds * left
        disk_total += est.disk_bytes * left
        lines.append(
            f"{step.role}: campaign {step.name} (method {step.spec.method}; {figs}) "
            f"into {step.path}: {est.n_runs} runs, {done} already done; estimated "
            f"{human_seconds(est.cpu_seconds * left)} CPU, "
            f"{human_bytes(est.disk_bytes * left)} disk still to go"
            + (f" [{step.note}]" if step.note else ""))
    lines.append(f"total still to run: {human_seconds(cpu_total)} CPU (about "
                 f"{human_seconds(cpu_total / max(workers, 1))} on {workers} worker(s); "
                 f"calibrated on measured runs), {human_bytes(disk_total)} disk")
    return lines


def run_steps(steps: Sequence[Step], *, workers: int | None = None, progress: bool = False,
              stale: str = "refuse", log: Log = print, lanes: bool = True,
              stop_starting: Any = None) -> list[Any]:
    """Run (resume) the campaigns of the steps that run; returns their reports. ``lanes``
    and ``stop_starting`` (a ``threading.Event``: start no more runs): as
    ``run_campaign``'s (the campaigns lanes apply to run in batches)."""
    from .sweep import run_campaign

    reports = []
    for step in steps:
        if not step.runs:
            continue
        log(f"{step.role}: running {step.name} into {step.path}")
        report = run_campaign(step.spec, step.path, workers=workers, progress=progress,
                              stale=stale, lanes=lanes, stop_starting=stop_starting)
        log(f"{step.role}: {report.n_done} run, {report.n_skipped} already done, "
            f"{report.n_failed} failed, of {report.n_planned} ({report.wall_seconds:.1f} s)")
        reports.append(report)
    return reports


class _CachedSummary:
    """A campaign whose ``summary()`` is computed once (the figures and claims share it)."""

    def __init__(self, campaign: Any) -> None:
        self._campaign = campaign
        self._summary: Any = None

    def summary(self, **options: Any) -> Any:
        if options:
            return self._campaign.summary(**options)
        if self._summary is None:
            self._summary = self._campaign.summary()
        return self._summary

    def __getattr__(self, name: str) -> Any:
        return getattr(self._campaign, name)


def open_campaigns(steps: Sequence[Step]) -> None:
    """Load each step's campaign (:func:`rodfall.sweep.load_campaign`) into ``step.campaign``."""
    from .sweep import load_campaign

    for step in steps:
        if step.campaign is None:
            step.campaign = _CachedSummary(load_campaign(step.path))


def open_compared(compare: Mapping[str, str | Path] | None) -> dict[str, Any]:
    """Label -> loaded campaign of each ``compare`` path (directories or exports)."""
    from .sweep import load_campaign

    return {label: _CachedSummary(load_campaign(path)) for label, path in
            (compare or {}).items()}


def draw_figures(steps: Sequence[Step], folder: str | Path, fmt: str = "pdf",
                 log: Log = print) -> list[Path]:
    """Draw each step's figures into ``folder/figN.fmt``; returns the files written.

    A figure with no data is reported through ``log`` and skipped.
    """
    from . import figures

    open_campaigns(steps)
    written = []
    for step in steps:
        for n in step.figures:
            try:
                fig, notes = figures.render(n, step.campaign)
            except figures.MissingDataError as exc:
                log(f"Fig. {n}: not drawn: {exc}")
                continue
            for note in notes:
                log(f"note: {note}")
            path = Path(folder) / f"fig{n}.{fmt}"
            figures.save_figure(fig, path, provenance=step.campaign.provenance(),
                                notes=notes)
            written.append(path)
            log(f"wrote {path}")
    return written


def measure_claims(steps: Sequence[Step], compare: Mapping[str, Any] | None = None,
                   ) -> list[dict[str, Any]]:
    """The claims columns: one per paper campaign measured (the plan's, then ``compare``'s:
    label -> campaign path or loaded campaign).

    Each column is ``{"label", "provenance", "claims": [Claim, ...]}``; the friction
    claims come from the plan's ``friction`` campaign (or a compared campaign with
    friction rows).
    """
    from .analysis.claims import friction_claims, paper_claims
    from .analysis.stationarity import stationarity_table

    open_campaigns(steps)
    by_role = {s.role: s for s in steps}
    columns = []
    friction = by_role.get("friction")
    fric_claims = friction_claims(friction.campaign.summary()) if friction else None
    sources = []
    if "paper" in by_role:
        sources.append((by_role["paper"].name, by_role["paper"].campaign))
    elif friction is not None:
        sources.append((friction.name, None))
    for label, source in (compare or {}).items():
        loaded = open_compared({label: source})[label] if isinstance(source, str | Path) \
            else source
        sources.append((label, loaded))
    for label, campaign in sources:
        claims, prov = [], {}
        if campaign is not None:
            table = campaign.summary()
            stat = stationarity_table(({"l": c.l, "rho_l2": c.rho_l2, "mu": c.mu},
                                       campaign.records(c)) for c in campaign.conditions())
            claims = paper_claims(table, stationarity=stat)
            prov = campaign.provenance()
            own = friction_claims(table)
            if any(c.verdict != "not measured" for c in own):
                claims += own
            elif fric_claims is not None:
                claims += fric_claims
        elif fric_claims is not None and friction is not None:  # fric_claims needs friction
            claims, prov = fric_claims, friction.campaign.provenance()
        columns.append({"label": label, "provenance": prov, "claims": claims,
                        "friction_source": friction.name if friction else None})
    return columns


def _cell(text: str) -> str:
    return text.replace("|", "\\|")


def claims_markdown(columns: Sequence[Mapping[str, Any]]) -> str:
    """The claims table in Markdown: the paper's statement, the fit range and why, and
    per column the measured value ± SE and the verdict; the notes after it."""
    from .analysis.claims import CROSSOVER_FACTOR, Z_AGREE
    from .analysis.fits import MIN_RUNS, UPTURN_Z

    lines = ["# The paper's claims, measured", ""]
    for col in columns:
        prov = col["provenance"]
        src = prov.get("source", "(no campaign)")
        lines.append(f"- **{col['label']}**: {src}, {prov.get('runs', 0)} runs in "
                     f"{prov.get('conditions', 0)} conditions, algorithms "
                     f"{prov.get('algorithm_versions', {})}, rodfall "
                     f"{prov.get('rodfall_version', '?')}"
                     + (f"; friction rows from {col['friction_source']}"
                        if col.get("friction_source") else ""))
    lines += ["", f"Slopes: weighted least squares of ln y on ln x, one amplitude per l/d, "
              f"weights from the per-condition standard errors (errors scaled by "
              f"sqrt(chi2/dof) when above 1); *agrees* = within {Z_AGREE:g} SE of the "
              f"paper's slope. Crossovers \"near 1\" agree within a factor "
              f"{CROSSOVER_FACTOR:g}. An upturn is a rise of more than {UPTURN_Z:g} "
              f"combined SE from a dip to a later peak. Conditions with no value, no "
              f"standard error or fewer than {MIN_RUNS} untrapped runs at the plateau are "
              f"left out (counted in the notes). Units d = g = 1.", ""]
    keys = list(dict.fromkeys(c.key for col in columns for c in col["claims"]))
    first = {c.key: c for col in reversed(columns) for c in col["claims"]}
    head = ["Fig.", "Paper's claim", "Paper", "Fit range (why)"]
    for col in columns:
        head += [f"{col['label']}: measured ± SE", "verdict"]
    lines += ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for key in keys:
        ref = first[key]
        row = [ref.figure, ref.claim, ref.paper, ref.fit_range]
        for col in columns:
            claim = next((c for c in col["claims"] if c.key == key), None)
            if claim is None:
                row += ["-", "-"]
                continue
            z = claim.z
            verdict = claim.verdict + (f" ({z:+.1f} SE)" if z == z else "")
            row += [claim.measured, verdict]
        lines.append("| " + " | ".join(_cell(x) for x in row) + " |")
    notes = [(col["label"], c) for col in columns for c in col["claims"] if c.notes]
    if notes:
        lines += ["", "Notes (conditions left out of each row):", ""]
        lines += [f"- {label}, {c.key}: " + "; ".join(c.notes) for label, c in notes]
    return "\n".join(lines) + "\n"


def write_claims(out: str | Path, columns: Sequence[Mapping[str, Any]]) -> tuple[Path, Path]:
    """Write ``out/claims.md`` and ``out/claims.json``; returns both paths."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    md, js = out / "claims.md", out / "claims.json"
    md.write_text(claims_markdown(columns), encoding="utf-8")
    data = [{"label": col["label"], "provenance": col["provenance"],
             "friction_source": col.get("friction_source"),
             "claims": [c.to_dict() for c in col["claims"]]} for col in columns]
    js.write_text(json.dumps(data, indent=1, allow_nan=False, default=str) + "\n",
                  encoding="utf-8")
    return md, js
