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

import math
import tomllib
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from ..params import ParameterError, Params

__all__ = ["PHYSICS_KEYS", "CampaignSpec", "Condition", "RunPoint", "SpecError", "load_spec",
           "parse_spec"]

#: Params fields a campaign may override (everything else keeps the paper's default).
PHYSICS_KEYS = ("d", "m", "g", "k", "eps", "dt", "box_factor")
#: Significant digits kept from a ``logspace`` rule, so that every platform gets the
#: same grid values (and hence the same run hashes and seeds).
LOGSPACE_DIGITS = 12


class SpecError(ValueError):
    """A campaign file that cannot be run; the message names the key."""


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
def _number(value: Any, key: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise SpecError(f"{key}: must be a number, got {value!r}")
    if not math.isfinite(value):
        raise SpecError(f"{key}: must be finite, got {value!r}")
    return float(value)


def _positive(value: Any, key: str) -> float:
    x = _number(value, key)
    if x <= 0:
        raise SpecError(f"{key}: must be > 0, got {value!r}")
    return x


def _axis(value: Any, key: str, check: Any) -> tuple[float, ...]:
    """A number, a non-empty list, or ``{logspace = [start, stop, n]}``."""
    if isinstance(value, dict):
        if set(value) != {"logspace"}:
            raise SpecError(f"{key}: a table must be {{logspace = [start, stop, n]}}, "
                            f"got keys {sorted(value)}")
        spec = value["logspace"]
        if not isinstance(spec, list) or len(spec) != 3:
            raise SpecError(f"{key}.logspace: must be [start, stop, n], got {spec!r}")
        start = _positive(spec[0], f"{key}.logspace[0]")
        stop = _positive(spec[1], f"{key}.logspace[1]")
        n = spec[2]
        if isinstance(n, bool) or not isinstance(n, int) or n < 1:
            raise SpecError(f"{key}.logspace[2]: must be an integer >= 1, got {n!r}")
        grid = np.logspace(math.log10(start), math.log10(stop), n)
        values = [float(f"{v:.{LOGSPACE_DIGITS}g}") for v in grid]
    elif isinstance(value, list):
        if not value:
            raise SpecError(f"{key}: must not be empty")
        values = [check(v, f"{key}[{i}]") for i, v in enumerate(value)]
    else:
        values = [check(value, key)]
    if len(set(values)) != len(values):
        raise SpecError(f"{key}: duplicate values in {values}")
    return tuple(values)


def _non_negative(value: Any, key: str) -> float:
    x = _number(value, key)
    if x < 0:
        raise SpecError(f"{key}: must be >= 0, got {value!r}")
    return x


def _integer(value: Any, key: str, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise SpecError(f"{key}: must be an integer, got {value!r}")
    if value < minimum:
        raise SpecError(f"{key}: must be >= {minimum}, got {value!r}")
    return value


def _multiple(x: float, step: float, key: str, step_name: str) -> None:
    n = round(x / step)
    if n < 1 or abs(n * step - x) > 1e-9 * max(x, step):
        raise SpecError(f"{key}: must be a positive multiple of {step_name} = {step:g}, "
                        f"got {x!r}")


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
    from ..engine import METHODS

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
        "l": _axis(sweep["l"], "sweep.l", _positive),
        "rho_l2": _axis(sweep["rho_l2"], "sweep.rho_l2", _positive),
        "mu": _axis(sweep.get("mu", 0.0), "sweep.mu", _non_negative),
        "realizations": _integer(sweep["realizations"], "sweep.realizations", 1),
        "seed": _integer(sweep["seed"], "sweep.seed", 0),
        "name": data.get("name", ""),
        "description": data.get("description", ""),
    }
    for key in ("sample_dt", "store_dt", "coarse_dt", "vx_std"):
        if key in sweep:
            kw[key] = (_non_negative if key == "vx_std" else _positive)(sweep[key],
                                                                        f"sweep.{key}")
    for key in ("T", "omega_std", "max_lag"):
        if key in sweep:
            kw[key] = (_non_negative if key == "omega_std" else _positive)(sweep[key],
                                                                           f"sweep.{key}")
    if "method" in sweep:
        if sweep["method"] not in METHODS:
            raise SpecError(f"sweep.method: must be one of {METHODS}, got {sweep['method']!r}")
        kw["method"] = sweep["method"]
    if "allow_dense" in sweep:
        if not isinstance(sweep["allow_dense"], bool):
            raise SpecError(f"sweep.allow_dense: must be true or false, "
                            f"got {sweep['allow_dense']!r}")
        kw["allow_dense"] = sweep["allow_dense"]
    kw["physics"] = {k: _number(sweep[k], f"sweep.{k}") for k in PHYSICS_KEYS if k in sweep}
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
        except ParameterError as exc:
            field_name = str(exc).split(" ", 1)[0]
            key = field_name if field_name in _SWEEP_KEYS else "parameters"
            raise SpecError(f"sweep.{key}: {exc} (condition l={c.l:g}, rho_l2={c.rho_l2:g}, "
                            f"mu={c.mu:g})") from None
        _multiple(spec.sample_dt, p.dt, "sweep.sample_dt", "dt")
        _multiple(p.run_time, p.dt, "sweep.T", "dt")
        if p.run_time < 2 * spec.sample_dt:
            raise SpecError(f"sweep.T: must cover at least two samples, got {p.run_time!r}")
    _multiple(spec.store_dt, spec.sample_dt, "sweep.store_dt", "sample_dt")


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
