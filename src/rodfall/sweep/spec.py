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
    eps = [0.5, 0.7, 0.9]               # any other axis: Params fields, method, vx_std,
                                         # omega_std, T as a list, logspace or linspace

A key given as a number is a setting of every run; given as a list or a
``{ logspace = [...] }`` / ``{ linspace = [...] }`` table it is an axis of the grid
(``l``, ``rho_l2`` and ``mu`` are always axes). Instead of the product of ``l`` and
``rho_l2`` (and of other axes), ``points = [{ l = 30, rho_l2 = 5, dt = 2e-6 }, ...]``
lists the conditions one by one; keys a point leaves out take the ``[sweep]`` value (or
the default), and list axes given besides multiply the points. Every key is checked
before any run starts; an error names the key. Conditions with ``rho d l > 1`` are cut
(the paper's rule) and listed by :meth:`CampaignSpec.cut`, unless ``allow_dense = true``.
"""

from __future__ import annotations

import itertools
import tomllib
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path
from typing import Any, NamedTuple

from ..methods import METHODS
from ..params import (
    FIELDS,
    MAX_BOX,
    MAX_MOVE_PER_DT,
    ParameterError,
    Params,
    check_random_field,
    check_run_size,
    start_speed,
)
from ._checks import (
    SpecError,
    axis,
    integer,
    multiple,
    non_negative,
    number,
    positive,
)
from .condition import Condition

__all__ = ["AXIS_DEFAULTS", "AXIS_KEYS", "PHYSICS_KEYS", "CampaignSpec", "Condition",
           "RunPoint", "SpecError", "load_spec", "parse_spec"]

#: Params fields a campaign may set or take as an axis (numbers with a default, and the
#: string ``field``; ``l``, ``rho_l2``, ``mu`` are the core axes, ``T`` a run setting).
PHYSICS_KEYS = tuple(f.name for f in fields(Params)
                     if f.name not in ("l", "rho_l2", "mu", "T")
                     and isinstance(f.default, float | str))
#: Run settings that may also be axes.
RUN_KEYS = ("method", "vx_std", "omega_std", "T")
#: Keys that may be an axis besides ``l``, ``rho_l2``, ``mu``.
AXIS_KEYS = (*PHYSICS_KEYS, *RUN_KEYS)
#: The value each of :data:`AXIS_KEYS` takes when a campaign does not set it. An axis
#: value equal to it does not enter the run seed (see :mod:`.seeding`), so adding an axis
#: that includes the default keeps the runs already done at the default.
AXIS_DEFAULTS: dict[str, Any] = {
    **{f.name: f.default for f in fields(Params) if f.name in PHYSICS_KEYS},
    "method": "exact", "vx_std": 1.0, "omega_std": None, "T": None,
}


class RunPoint(NamedTuple):
    """One run: a condition and its realization index (0-based)."""

    l: float
    rho_l2: float
    mu: float
    realization: int
    axes: tuple[tuple[str, Any], ...] = ()

    @property
    def condition(self) -> Condition:
        return Condition(self.l, self.rho_l2, self.mu, self.axes)


@dataclass(frozen=True)
class CampaignSpec:
    """A validated campaign. Build it with :func:`load_spec` or :func:`parse_spec`.

    Attributes
    ----------
    l, rho_l2, mu : tuple of float
        Grid axes (rod length in ``d``, ``rho l^2``, friction coefficient).
    axes : dict
        The other axes, name -> tuple of values, by name (keys of :data:`AXIS_KEYS`); a
        key that is an axis keeps its setting below at the default.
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
    extendable : bool
        Keep in each run file what continuing it to a longer ``T`` exactly needs besides
        its checkpoint: every sample of ``theta`` and the record's samples of ``y``
        (:mod:`.extend`; 8 bytes a sample before compression). Not needed where
        ``store_dt = sample_dt``.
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
    physics: dict[str, float | str] = field(default_factory=dict)
    allow_dense: bool = False
    extendable: bool = False
    name: str = ""
    description: str = ""
    axes: dict[str, tuple[Any, ...]] = field(default_factory=dict)
    points: tuple[dict[str, Any], ...] = ()

    # -- the grid -----------------------------------------------------------------------
    @property
    def axis_names(self) -> tuple[str, ...]:
        """Every axis: ``l, rho_l2, mu`` and the others by name."""
        return ("l", "rho_l2", "mu", *self.axes)

    def axis_values(self, name: str) -> tuple[Any, ...]:
        """The values of one axis."""
        if name in ("l", "rho_l2", "mu"):
            return tuple(getattr(self, name))
        return self.axes[name]

    def all_conditions(self) -> list[Condition]:
        """Every grid point, cut or not: the other axes outermost (by name), then
        ``mu, l, rho_l2`` (or the points in the file's order)."""
        names = list(self.axes)
        if not self.points:
            return [Condition(l, r, mu, tuple(zip(names, extra, strict=True)))
                    for extra in itertools.product(*self.axes.values())
                    for mu in self.mu for l in self.l for r in self.rho_l2]
        listed = [k for k in names if k not in self.points[0]]
        out = []
        for extra in itertools.product(*(self.axes[k] for k in listed)):
            values = dict(zip(listed, extra, strict=True))
            for point in self.points:
                both = {**point, **values}
                out.append(Condition(point["l"], point["rho_l2"], point["mu"],
                                     tuple((k, both[k]) for k in names)))
        return out

    def setting(self, c: Condition, key: str) -> Any:
        """The value of ``key`` (a key of :data:`AXIS_KEYS`) at condition ``c``."""
        if key in self.axes:
            return c.get(key)
        if key in PHYSICS_KEYS:
            return self.physics.get(key, AXIS_DEFAULTS[key])
        return getattr(self, key)

    def seed_axes(self, c: Condition) -> tuple[tuple[str, Any], ...]:
        """The other axes that enter the run seeds of ``c``: those not at their default."""
        return tuple((k, v) for k, v in c.axes if v != AXIS_DEFAULTS[k])

    def is_cut(self, c: Condition) -> bool:
        """The paper's cut ``rho d l > 1``, ``rho (d + 2a) l > 1`` for obstacles of radius
        ``a`` (same arithmetic as :class:`~rodfall.Params`)."""
        width = self.setting(c, "d") + 2.0 * self.setting(c, "obstacle_radius")
        if c.l > MAX_BOX:  # l**2 would overflow; Params refuses such an l, naming it
            return False
        return not self.allow_dense and (c.rho_l2 / c.l**2) * width * c.l > 1.0

    def conditions(self) -> list[Condition]:
        """Grid points that are run."""
        return [c for c in self.all_conditions() if not self.is_cut(c)]

    def cut(self) -> list[Condition]:
        """Grid points removed by ``rho d l > 1``."""
        return [c for c in self.all_conditions() if self.is_cut(c)]

    def runs(self) -> list[RunPoint]:
        """All runs, condition by condition, realizations in order."""
        return [RunPoint(c.l, c.rho_l2, c.mu, r, c.axes) for c in self.conditions()
                for r in range(self.realizations)]

    @property
    def n_runs(self) -> int:
        return len(self.conditions()) * self.realizations

    def params(self, c: Condition) -> Params:
        """The :class:`~rodfall.Params` of one condition."""
        physics: dict[str, Any] = {**self.physics,
                                   **{k: v for k, v in c.axes if k in PHYSICS_KEYS}}
        return Params(l=c.l, rho_l2=c.rho_l2, mu=c.mu, T=self.setting(c, "T"),
                      allow_dense=self.allow_dense, **physics)

    def to_dict(self) -> dict[str, Any]:
        """Resolved, JSON-able form (``rho_l2`` as its list of values; ``axes`` only when
        there are other axes, so a three-axis spec keeps its form and hash)."""
        out = asdict(self)
        if not self.extendable:  # (a key added later: the specs before keep their hash)
            del out["extendable"]
        for key in ("l", "rho_l2", "mu"):
            out[key] = list(out[key])
        if self.axes:
            out["axes"] = {k: list(v) for k, v in self.axes.items()}
        else:
            del out["axes"]
        if self.points:
            out["points"] = [dict(p) for p in self.points]
            for key in ("l", "rho_l2", "mu"):
                del out[key]
            if "axes" in out:  # points without other axes have none
                out["axes"] = {k: v for k, v in out["axes"].items() if k not in self.points[0]}
        else:
            del out["points"]
        return out

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> CampaignSpec:
        """Inverse of :meth:`to_dict` (validated like a file)."""
        data = dict(data)
        top = {k: data.pop(k) for k in ("name", "description") if k in data}
        physics = data.pop("physics", {}) or {}
        axes = data.pop("axes", {}) or {}
        for key in data.get("points", [{}])[0] if data.get("points") else ():
            physics.pop(key, None)
            if key in ("method", "vx_std", "omega_std", "T"):
                data.pop(key, None)
        sweep = {k: v for k, v in {**data, **physics}.items() if v is not None}
        sweep.update({k: list(v) for k, v in axes.items()})
        return parse_spec({**top, "sweep": sweep})


# -- parsing ------------------------------------------------------------------------------
_SWEEP_KEYS = {
    "l", "rho_l2", "mu", "realizations", "seed", "T", "sample_dt", "store_dt", "method",
    "vx_std", "omega_std", "coarse_dt", "max_lag", "allow_dense", "extendable", "points",
    *PHYSICS_KEYS,
}


def _method(value: Any, key: str) -> str:
    if value not in METHODS:
        raise SpecError(f"{key}: must be one of {METHODS}, got {value!r}")
    return str(value)


def _field(value: Any, key: str) -> str:
    if value not in FIELDS:
        raise SpecError(f"{key}: must be one of {FIELDS}, got {value!r}")
    return str(value)


#: Check of each key that may be an axis.
_AXIS_CHECKS: dict[str, Any] = {
    **dict.fromkeys(PHYSICS_KEYS, number), "method": _method, "vx_std": non_negative,
    "omega_std": non_negative, "T": positive, "field": _field,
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
    points = _points(sweep)
    for key in ("l", "rho_l2", "realizations", "seed") if not points else (
            "realizations", "seed"):
        if key not in sweep:
            raise SpecError(f"sweep.{key}: required")
    core = {key: tuple(dict.fromkeys(p[key] for p in points)) for key in ("l", "rho_l2", "mu")}
    kw: dict[str, Any] = {
        "l": core["l"] if points else axis(sweep["l"], "sweep.l", positive),
        "rho_l2": core["rho_l2"] if points else axis(sweep["rho_l2"], "sweep.rho_l2", positive),
        "mu": core["mu"] if points else axis(sweep.get("mu", 0.0), "sweep.mu", non_negative),
        "points": points,
        "realizations": integer(sweep["realizations"], "sweep.realizations", 1),
        "seed": integer(sweep["seed"], "sweep.seed", 0),
        "name": data.get("name", ""),
        "description": data.get("description", ""),
    }
    axes: dict[str, Any] = {key: sweep[key] for key in AXIS_KEYS
                            if isinstance(sweep.get(key), list | dict)}
    kw["axes"] = {key: axis(value, f"sweep.{key}", _AXIS_CHECKS[key])
                  for key, value in axes.items()}
    point_axes = [k for k in points[0] if k not in ("l", "rho_l2", "mu")] if points else []
    for key in point_axes:
        if key in axes:
            raise SpecError(f"sweep.{key}: an axis of the points; give it in the points only")
        kw["axes"][key] = tuple(dict.fromkeys(p[key] for p in points))
        axes[key] = None
    kw["axes"] = dict(sorted(kw["axes"].items()))  # one order, however the file lists them
    checks = {"sample_dt": positive, "store_dt": positive, "coarse_dt": positive,
              "T": positive, "max_lag": positive, "vx_std": non_negative,
              "omega_std": non_negative, "method": _method}
    kw.update({key: check(sweep[key], f"sweep.{key}") for key, check in checks.items()
               if key in sweep and key not in axes})
    for key in ("allow_dense", "extendable"):
        if key in sweep:
            if not isinstance(sweep[key], bool):
                raise SpecError(f"sweep.{key}: must be true or false, got {sweep[key]!r}")
            kw[key] = sweep[key]
    kw["physics"] = {k: _AXIS_CHECKS[k](sweep[k], f"sweep.{k}") for k in PHYSICS_KEYS
                     if k in sweep and k not in axes}
    spec = CampaignSpec(**kw)
    _check_runs(spec, frozenset(sweep))
    return spec


def _points(sweep: dict[str, Any]) -> tuple[dict[str, Any], ...]:
    """The ``points`` list, each point with every key any point has (missing ones from
    the ``[sweep]`` value or the default), in a common key order."""
    raw = sweep.get("points")
    if raw is None:
        return ()
    if not isinstance(raw, list) or not raw or not all(isinstance(p, dict) for p in raw):
        raise SpecError("sweep.points: must be a non-empty list of tables "
                        "({ l = ..., rho_l2 = ..., ... })")
    for key in ("l", "rho_l2", "mu"):
        if key in sweep:
            raise SpecError(f"sweep.{key}: give it in the points, not besides them")
    names = ["l", "rho_l2", "mu", *sorted({k for p in raw for k in p} - {"l", "rho_l2", "mu"})]
    checks = {"l": positive, "rho_l2": positive, "mu": non_negative, **_AXIS_CHECKS}
    points = []
    for i, p in enumerate(raw):
        key = f"sweep.points[{i}]"
        for name in names:
            if name not in checks:
                raise SpecError(f"{key}.{name}: unknown key (known: l, rho_l2, mu, "
                                f"{', '.join(AXIS_KEYS)})")
        for name in ("l", "rho_l2"):
            if name not in p:
                raise SpecError(f"{key}.{name}: required")
        point: dict[str, Any] = {
            "l": positive(p["l"], f"{key}.l"),
            "rho_l2": positive(p["rho_l2"], f"{key}.rho_l2"),
            "mu": non_negative(p.get("mu", sweep.get("mu", 0.0)), f"{key}.mu")}
        for name in names:
            if name in point:
                continue
            value = p.get(name, sweep.get(name, AXIS_DEFAULTS[name]))
            if isinstance(value, list | dict):
                raise SpecError(f"sweep.{name}: an axis of the points; give it in the "
                                f"points only")
            point[name] = None if value is None else checks[name](value, f"{key}.{name}")
        points.append(point)
    if len({tuple(p.items()) for p in points}) != len(points):
        raise SpecError("sweep.points: duplicate points")
    return tuple(points)


def _unset(key: str, given: frozenset[str]) -> str:
    """A note for an error about a key the file did not set."""
    return "" if key in given else f" (the default; set {key} in [sweep])"


def _check_runs(spec: CampaignSpec, given: frozenset[str] = frozenset()) -> None:
    """Refuse what would fail at run time: Params checks, time grid, empty grid.
    ``given``: the keys the file set, so that an error about a default says so."""
    if spec.seed >= 2**63:
        raise SpecError(f"sweep.seed: must be < 2**63, got {spec.seed}")
    if not spec.conditions():
        raise SpecError("sweep.rho_l2: every condition is cut by rho d l <= 1 "
                        "(use smaller rho_l2, longer l, or allow_dense = true)")
    for c in spec.conditions():
        try:
            p = spec.params(c)
            check_run_size(p, p.run_time, spec.sample_dt)
            check_random_field(p)
        except ParameterError as exc:
            field_name = str(exc).split(" ", 1)[0]
            key = field_name if field_name in _SWEEP_KEYS else "parameters"
            text = str(exc).replace("(pass force_dt=True to override)",
                                    "(a campaign keeps dt within it)").replace(
                "(pass allow_dense=True to override)", "(allow_dense = true overrides)").replace(
                ", or pass the obstacles", "")
            raise SpecError(f"sweep.{key}: {text} (condition {c.label()})") from None
        # a start drawn six spreads out must still resolve its first contacts
        vx_std, omega_std = spec.setting(c, "vx_std"), spec.setting(c, "omega_std")
        omega_std = 1.0 / c.l if omega_std is None else omega_std
        fastest = start_speed(p, 6.0 * vx_std, 0.0, 6.0 * omega_std)
        if fastest * p.dt / p.contact_radius > MAX_MOVE_PER_DT:
            key = "vx_std" if vx_std >= 0.5 * c.l * omega_std else "omega_std"
            raise SpecError(f"sweep.{key}: a start six spreads out would move "
                            f"{fastest * p.dt / p.contact_radius:.3g} contact radii in its "
                            f"first dt, more than the {MAX_MOVE_PER_DT:g} that resolves a "
                            f"contact (condition {c.label()})")
        multiple(spec.sample_dt, p.dt, "sweep.sample_dt", "dt")
        multiple(p.run_time, p.dt, "sweep.T", "dt")
        if p.run_time < 2 * spec.sample_dt:
            raise SpecError(f"sweep.T: must cover at least two samples, got {p.run_time!r}")
        for key in ("coarse_dt", "max_lag"):
            value = getattr(spec, key)
            if value is not None and value > p.run_time:
                raise SpecError(f"sweep.{key}: must be <= T = {p.run_time:g}, got "
                                f"{value!r}{_unset(key, given)}")
    try:
        multiple(spec.store_dt, spec.sample_dt, "sweep.store_dt", "sample_dt")
    except SpecError as exc:
        raise SpecError(f"{exc}{_unset('store_dt', given)}") from None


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
