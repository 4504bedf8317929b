"""Campaign specification: the grid of conditions and every run setting, from TOML.

A campaign file has one table, ``[sweep]`` (plus optional top-level ``name`` and
``description`` strings)::

    [sweep]
    l = [30, 300]
    rho_l2 = [0.1, 0.7, 5, 30]          # or rho_l2 = { logspace = [0.05, 500, 25] }
    realizations = 8
    T = 600                              # optional: the paper's T rule when absent
    mu = 0.0                             # a number or a list
    sample_dt = 0.01
    store_dt = 0.1                       # decimation of the stored trajectory
    seed = 2026

Every key is checked before any run starts; an error names the key. Conditions with
``rho d l > 1`` are cut (the paper's rule) and listed by :meth:`CampaignSpec.cut`,
unless ``allow_dense = true``.
"""

from __future__ import annotations

import tomllib
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, NamedTuple

from ..methods import METHODS
from ..params import MAX_BOX, ParameterError, Params, check_run_size
from ._checks import (
    SpecError,
    axis,
    integer,
    multiple,
    non_negative,
    number,
    positive,
)

__all__ = ["PHYSICS_KEYS", "CampaignSpec", "Condition", "RunPoint", "SpecError", "load_spec",
           "parse_spec"]

#: Params fields a campaign may override (everything else keeps the paper's default).
PHYSICS_KEYS = ("d", "m", "g", "k", "eps", "dt", "box_factor")
class Condition(NamedTuple):
    """One point of the grid."""

    l: float
    rho_l2: float
    mu: float


class RunPoint(NamedTuple):
    """One run: a condition and its realization index (0-based)."""

    l: float
    rho_l2: float
    mu: float
    realization: int


@dataclass(frozen=True)
class CampaignSpec:
    """A validated campaign. Build it with :func:`load_spec` or :func:`parse_spec`.

    Attributes
    ----------
    l, rho_l2, mu : tuple of float
        Grid axes (rod length in ``d``, ``rho l^2``, friction coefficient).
    realizations : int
        Runs per condition.
    seed : int
        Campaign seed; every run's seed derives from it (see :mod:`.seeding`).
    T : float or None
        Run length; None applies the paper's rule per rod length.
    sample_dt : float
        Sampling interval of the simulation (the record is computed at this resolution).
    store_dt : float
        Interval of the trajectory kept in each run file, a multiple of ``sample_dt``.
    method : str
        Engine method (``"exact"``, ``"verlet"``, ...).
    vx_std, omega_std : float, float or None
        Spreads of the initial ``v_x`` and ``omega`` (``omega_std = 1/l`` when None).
    coarse_dt, max_lag : float, float or None
        Record settings (:func:`rodfall.analysis.run_record`).
    physics : dict
        Overrides of :class:`~rodfall.Params` fields (keys :data:`PHYSICS_KEYS`).
    allow_dense : bool
        Keep conditions with ``rho d l > 1`` instead of cutting them.
    """

    l: tuple[float, ...]
    rho_l2: tuple[float, ...]
    realizations: int
    seed: int
    mu: tuple[float, ...] = (0.0,)
    T: float | None = None
    sample_dt: float = 0.01
    store_dt: float = 1.0
    method: str = "exact"
    vx_std: float = 1.0
    omega_std: float | None = None
    coarse_dt: float = 1.0
    max_lag: float | None = None
    physics: dict[str, float] = field(default_factory=dict)
    allow_dense: bool = False
    name: str = ""
    description: str = ""

    # -- the grid -----------------------------------------------------------------------
    def all_conditions(self) -> list[Condition]:
        """Every grid point, cut or not, in the order ``mu, l, rho_l2``."""
        return [Condition(l, r, mu) for mu in self.mu for l in self.l for r in self.rho_l2]

    def is_cut(self, c: Condition) -> bool:
        """The paper's cut ``rho d l > 1`` (same arithmetic as :class:`~rodfall.Params`)."""
        d = self.physics.get("d", 1.0)
        if c.l > MAX_BOX:  # l**2 would overflow; Params refuses such an l, naming it
            return False
        return not self.allow_dense and (c.rho_l2 / c.l**2) * d * c.l > 1.0

    def conditions(self) -> list[Condition]:
        """Grid points that are run."""
        return [c for c in self.all_conditions() if not self.is_cut(c)]

    def cut(self) -> list[Condition]:
        """Grid points removed by ``rho d l > 1``."""
        return [c for c in self.all_conditions() if self.is_cut(c)]

    def runs(self) -> list[RunPoint]:
        """All runs, condition by condition, realizations in order."""
        return [RunPoint(*c, r) for c in self.conditions() for r in range(self.realizations)]

    @property
    def n_runs(self) -> int:
        return len(self.conditions()) * self.realizations

    def params(self, c: Condition) -> Params:
        """The :class:`~rodfall.Params` of one condition."""
        return Params(l=c.l, rho_l2=c.rho_l2, mu=c.mu, T=self.T, allow_dense=self.allow_dense,
                      **self.physics)

    def to_dict(self) -> dict[str, Any]:
        """Resolved, JSON-able form (``rho_l2`` as its list of values)."""
        out = asdict(self)
        for key in ("l", "rho_l2", "mu"):
            out[key] = list(out[key])
        return out

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> CampaignSpec:
        """Inverse of :meth:`to_dict` (validated like a file)."""
        data = dict(data)
        top = {k: data.pop(k) for k in ("name", "description") if k in data}
        physics = data.pop("physics", {}) or {}
        sweep = {k: v for k, v in {**data, **physics}.items() if v is not None}
        return parse_spec({**top, "sweep": sweep})


# -- parsing ------------------------------------------------------------------------------
_SWEEP_KEYS = {
    "l", "rho_l2", "mu", "realizations", "seed", "T", "sample_dt", "store_dt", "method",
    "vx_std", "omega_std", "coarse_dt", "max_lag", "allow_dense", *PHYSICS_KEYS,
}


def parse_spec(data: dict[str, Any], source: str = "campaign") -> CampaignSpec:
    """Validate the parsed TOML of a campaign file; :class:`SpecError` names the key."""
    try:
        return _parse(data)
    except SpecError as exc:
        raise SpecError(f"{source}: {exc}") from None


def _parse(data: dict[str, Any]) -> CampaignSpec:

    unknown = set(data) - {"sweep", "name", "description"}
    if unknown:
        raise SpecError(f"unknown top-level key(s) {sorted(unknown)}; expected a [sweep] table")
    for key in ("name", "description"):
        if not isinstance(data.get(key, ""), str):
            raise SpecError(f"{key}: must be a string")
    sweep = data.get("sweep")
    if not isinstance(sweep, dict):
        raise SpecError("sweep: missing [sweep] table")
    unknown = set(sweep) - _SWEEP_KEYS
    if unknown:
        raise SpecError(f"sweep.{sorted(unknown)[0]}: unknown key "
                        f"(known: {', '.join(sorted(_SWEEP_KEYS))})")
    for key in ("l", "rho_l2", "realizations", "seed"):
        if key not in sweep:
            raise SpecError(f"sweep.{key}: required")
    kw: dict[str, Any] = {
        "l": axis(sweep["l"], "sweep.l", positive),
        "rho_l2": axis(sweep["rho_l2"], "sweep.rho_l2", positive),
        "mu": axis(sweep.get("mu", 0.0), "sweep.mu", non_negative),
        "realizations": integer(sweep["realizations"], "sweep.realizations", 1),
        "seed": integer(sweep["seed"], "sweep.seed", 0),
        "name": data.get("name", ""),
        "description": data.get("description", ""),
    }
    checks = {"sample_dt": positive, "store_dt": positive, "coarse_dt": positive,
              "T": positive, "max_lag": positive, "vx_std": non_negative,
              "omega_std": non_negative}
    kw.update({key: check(sweep[key], f"sweep.{key}") for key, check in checks.items()
               if key in sweep})
    if "method" in sweep:
        if sweep["method"] not in METHODS:
            raise SpecError(f"sweep.method: must be one of {METHODS}, got {sweep['method']!r}")
        kw["method"] = sweep["method"]
    if "allow_dense" in sweep:
        if not isinstance(sweep["allow_dense"], bool):
            raise SpecError(f"sweep.allow_dense: must be true or false, "
                            f"got {sweep['allow_dense']!r}")
        kw["allow_dense"] = sweep["allow_dense"]
    kw["physics"] = {k: number(sweep[k], f"sweep.{k}") for k in PHYSICS_KEYS if k in sweep}
    spec = CampaignSpec(**kw)
    _check_runs(spec)
    return spec


def _check_runs(spec: CampaignSpec) -> None:
    """Refuse what would fail at run time: Params checks, time grid, empty grid."""
    if spec.seed >= 2**63:
        raise SpecError(f"sweep.seed: must be < 2**63, got {spec.seed}")
    if not spec.conditions():
        raise SpecError("sweep.rho_l2: every condition is cut by rho d l <= 1 "
                        "(use smaller rho_l2, longer l, or allow_dense = true)")
    for c in spec.conditions():
        try:
            p = spec.params(c)
            check_run_size(p, p.run_time, spec.sample_dt)
        except ParameterError as exc:
            field_name = str(exc).split(" ", 1)[0]
            key = field_name if field_name in _SWEEP_KEYS else "parameters"
            raise SpecError(f"sweep.{key}: {exc} (condition l={c.l:g}, rho_l2={c.rho_l2:g}, "
                            f"mu={c.mu:g})") from None
        multiple(spec.sample_dt, p.dt, "sweep.sample_dt", "dt")
        multiple(p.run_time, p.dt, "sweep.T", "dt")
        if p.run_time < 2 * spec.sample_dt:
            raise SpecError(f"sweep.T: must cover at least two samples, got {p.run_time!r}")
        for key in ("coarse_dt", "max_lag"):
            value = getattr(spec, key)
            if value is not None and value > p.run_time:
                raise SpecError(f"sweep.{key}: must be <= T = {p.run_time:g}, got {value!r}")
    multiple(spec.store_dt, spec.sample_dt, "sweep.store_dt", "sample_dt")


def load_spec(source: str | Path) -> CampaignSpec:
    """A campaign from a TOML file, or a built-in preset by name (see :mod:`.presets`)."""
    from . import presets

    path = Path(source)
    if not path.is_file():
        if str(source) in presets.NAMES:
            path = presets.path(str(source))
        else:
            raise SpecError(f"{source}: no such campaign file or preset "
                            f"(presets: {', '.join(presets.NAMES)})")
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as exc:
        raise SpecError(f"{path}: malformed TOML: {exc}") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise SpecError(f"{path}: cannot read: {exc}") from None
    return parse_spec(data, source=str(path))
