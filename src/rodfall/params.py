"""Model parameters, the rod's state, and the quantities derived from them.

Units follow the paper: mass ``m``, diameter ``d`` and gravity ``g`` set the scales
(all default to 1), so lengths are in ``d``, times in ``sqrt(d/g)``.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import asdict, dataclass, fields
from typing import Any, TypeGuard

import numpy as np

#: Largest time step accepted without ``force_dt``, in units of ``sqrt(m/k)``.
DT_LIMIT = 0.05
#: Trapping rule of the paper: speed threshold and the time it must hold.
TRAP_SPEED = 1e-5
TRAP_TIME = 0.5
#: Largest box side ``L = box_factor l`` (in ``d``): positions keep a resolution of
#: ~1e-4 d in float64 (and ``l**2`` cannot overflow).
MAX_BOX = 2.0**40
#: Largest distance, in contact radii, the rod's fastest point may move in its first
#: ``dt``: near one a step can pass an obstacle unseen, and the contact law's overlap
#: (~ v sqrt(m/k)) is too deep to resolve long before (:func:`rodfall.simulate` refuses
#: faster starts, campaign files a spread that could draw one).
MAX_MOVE_PER_DT = 0.1
#: Most obstacles in a field (``N = rho_l2 box_factor^2``); 1e8 take ~5 GB with the grid.
MAX_OBSTACLES = 10**8
#: Kinds of obstacle field (:attr:`Params.field`): Poisson points and two lattices.
FIELDS = ("poisson", "square", "triangular")
#: Bytes of memory one sample of a run takes (the trajectory's 8 columns and the
#: engine's sample buffer).
SAMPLE_BYTES = 112


class ParameterError(ValueError):
    """A parameter outside its allowed range; the message names the field."""


@dataclass(frozen=True)
class Params:
    """Physical and numerical parameters of one run.

    Parameters
    ----------
    l : float
        Center-line length of the spherocylinder (units of ``d``), > 0.
    rho_l2 : float
        Dimensionless obstacle density ``rho l^2``, > 0.
    d, m, g : float
        Rod diameter, mass and gravitational acceleration (``g = 0`` allowed).
    k : float
        Normal spring constant.
    eps : float
        Nominal coefficient of restitution in (0, 1]; sets the dashpot ``eta``.
    dt : float
        Velocity-Verlet time step; must be ``<= 0.05 sqrt(m/k)`` unless ``force_dt``.
    mu : float
        Coulomb friction coefficient (End Matter), ``>= 0``; 0 is frictionless.
    box_factor : float
        Box side ``L = box_factor * l``.
    T : float or None
        Run length; ``None`` applies the paper's rule (5000 for ``l <= 3000``, else 10000).
    allow_dense : bool
        Accept ``rho d l > 1`` (excluded by the paper).
    force_dt : bool
        Accept a time step larger than the contact-resolution limit.
    obstacle_radius : float
        Radius ``a >= 0`` of the obstacles (fixed disks; 0, the paper's, for points). The
        contact distance becomes ``d/2 + a`` (:attr:`contact_radius`) and the cut
        ``rho (d + 2a) l <= 1``; nothing else changes.
    field : {"poisson", "square", "triangular"}
        Kind of obstacle field (:func:`rodfall.obstacles.field_obstacles`): independent
        uniform points (the paper's), or a square or triangular lattice of the same number
        density ``rho`` (spacing ``1/sqrt(rho)``, ``sqrt(2 / (sqrt(3) rho))``), made
        commensurate with the periodic box.
    field_angle : float
        Angle (radians, counterclockwise) of the lattice's first row against the box's
        x axis, i.e. against the normal to gravity; 0 puts rows along both x and gravity
        (square) or along x (triangular). Must be 0 for a Poisson field.
    field_disorder : float
        Standard deviation ``sigma >= 0`` of the Gaussian displacement of each lattice
        point, in units of the lattice spacing (``sigma -> inf`` tends to Poisson). Must
        be 0 for a Poisson field.
    """

    l: float
    rho_l2: float
    d: float = 1.0
    m: float = 1.0
    g: float = 1.0
    k: float = 5e8
    eps: float = 0.7
    dt: float = 1e-6
    mu: float = 0.0
    box_factor: float = 100.0
    T: float | None = None
    allow_dense: bool = False
    force_dt: bool = False
    obstacle_radius: float = 0.0
    field: str = "poisson"
    field_angle: float = 0.0
    field_disorder: float = 0.0

    def __post_init__(self) -> None:
        for name in ("l", "rho_l2", "d", "m", "g", "k", "eps", "dt", "mu", "box_factor",
                     "obstacle_radius", "field_angle", "field_disorder"):
            value = getattr(self, name)
            if not is_real(value):
                raise ParameterError(f"{name} must be a real number, got {value!r}")
            if not math.isfinite(value):
                raise ParameterError(f"{name} must be finite, got {value!r}")
            object.__setattr__(self, name, _as_float(value))
        for name in ("l", "rho_l2", "d", "m", "k", "dt", "box_factor"):
            if getattr(self, name) <= 0:
                raise ParameterError(f"{name} must be > 0, got {getattr(self, name)!r}")
        if self.g < 0:
            raise ParameterError(f"g must be >= 0 (gravity points along -y), got {self.g!r}")
        if not 0.0 < self.eps <= 1.0:
            raise ParameterError(f"eps must be in (0, 1], got {self.eps!r}")
        if self.mu < 0:
            raise ParameterError(f"mu must be >= 0, got {self.mu!r}")
        if self.obstacle_radius < 0:
            raise ParameterError(f"obstacle_radius must be >= 0, got {self.obstacle_radius!r}")
        self._check_field()
        blame = "box_factor" if self.box_factor > 1e4 else None  # the paper's is 100
        if self.box_factor * self.l > MAX_BOX:
            name = blame or "l"
            raise ParameterError(
                f"{name} must keep the box side L = box_factor l <= 2^40 = {MAX_BOX:.3g} d, "
                f"got {name} = {getattr(self, name):g} (L = {self.box_factor * self.l:.3g})")
        if self.d > self.l * 1e6 or self.m > 1e150 or self.k > 1e150:
            name = "d" if self.d > self.l * 1e6 else ("m" if self.m > 1e150 else "k")
            raise ParameterError(f"{name} is out of range, got {getattr(self, name)!r}")
        if self.rho_l2 * self.box_factor**2 > MAX_OBSTACLES:
            raise ParameterError(
                f"{blame or 'rho_l2'} must give at most {MAX_OBSTACLES:.0e} obstacles (N = rho_l2 "
                f"box_factor^2), got N = {self.rho_l2 * self.box_factor**2:.3g}")
        if self.box_factor * self.l < 4.0 * (self.l + self.d + 2.0 * self.obstacle_radius):
            if self.box_factor * self.l >= 4.0 * (self.l + self.d):
                raise ParameterError(
                    f"obstacle_radius must keep the box side L >= 4 (l + d + 2a) = "
                    f"{4 * (self.l + self.d + 2 * self.obstacle_radius):g}, got "
                    f"obstacle_radius = {self.obstacle_radius:g} (L = {self.box:g})")
            raise ParameterError(
                f"box_factor must give a box side L >= 4 (l + d) = {4 * (self.l + self.d):g}, "
                f"got L = {self.box_factor * self.l:g}"
            )
        if self.T is not None:
            if not is_real(self.T):
                raise ParameterError(f"T must be a number or None, got {self.T!r}")
            if not (math.isfinite(self.T) and self.T > 0):
                raise ParameterError(f"T must be > 0 and finite, got {self.T!r}")
            object.__setattr__(self, "T", float(self.T))
        dt_max = DT_LIMIT * math.sqrt(self.m / self.k)
        if self.dt > dt_max and not self.force_dt:
            raise ParameterError(
                f"dt must be <= {DT_LIMIT} sqrt(m/k) = {dt_max:.3g} to resolve a contact, "
                f"got {self.dt!r} (pass force_dt=True to override)"
            )
        if self.rho * self.excluded_width * self.l > 1.0 and not self.allow_dense:
            a = self.obstacle_radius
            width, name = (self.d, "d") if a == 0 else (self.excluded_width, "(d + 2a)")
            raise ParameterError(
                f"rho_l2 must keep rho {name} l <= 1 (the paper's cut), i.e. rho_l2 <= "
                f"{self.l / width:g} for l = {self.l:g}; got rho {name} l = "
                f"{self.rho * width * self.l:.3g} (pass allow_dense=True to override)"
            )

    def _check_field(self) -> None:
        if not isinstance(self.field, str) or self.field not in FIELDS:
            raise ParameterError(f"field must be one of {', '.join(map(repr, FIELDS))}, "
                                 f"got {self.field!r}")
        if self.field_disorder < 0:
            raise ParameterError(f"field_disorder must be >= 0 (a standard deviation in "
                                 f"lattice spacings), got {self.field_disorder!r}")
        if abs(self.field_angle) > 1e3:
            raise ParameterError(f"field_angle must be an angle in radians with "
                                 f"|field_angle| <= 1000, got {self.field_angle!r}")
        if self.field == "poisson":
            for name in ("field_angle", "field_disorder"):
                if getattr(self, name) != 0.0:
                    raise ParameterError(
                        f"{name} must be 0 for field = 'poisson' (it turns or displaces a "
                        f"lattice; Poisson points are isotropic and stay Poisson when "
                        f"displaced), got {name} = {getattr(self, name)!r}")

    # -- derived quantities ---------------------------------------------------------
    @property
    def rho(self) -> float:
        """Obstacle number density ``rho = rho_l2 / l^2``."""
        return self.rho_l2 / self.l**2

    @property
    def contact_radius(self) -> float:
        """Contact distance ``d/2 + a`` between the center line and an obstacle's center."""
        return 0.5 * self.d + self.obstacle_radius

    @property
    def excluded_width(self) -> float:
        """Width ``d + 2a`` of the strip an obstacle center cannot enter; the cut is
        ``rho (d + 2a) l <= 1``."""
        return self.d + 2.0 * self.obstacle_radius

    @property
    def box(self) -> float:
        """Side ``L`` of the periodic square box."""
        return self.box_factor * self.l

    @property
    def n_obstacles(self) -> int:
        """Number of obstacles ``N = round(rho L^2)``."""
        return round(self.rho * self.box**2)

    @property
    def eta(self) -> float:
        """Normal dashpot coefficient, ``-2 ln(eps) sqrt(k m) / sqrt(pi^2 + ln(eps)^2)``."""
        return dashpot_coefficient(self.eps, self.k, self.m)

    @property
    def k_t(self) -> float:
        """Tangential spring constant of the Cundall-Strack law, ``2 k / 7``."""
        return 2.0 * self.k / 7.0

    @property
    def eta_t(self) -> float:
        """Tangential dashpot coefficient, ``2 eta / 7``."""
        return 2.0 * self.eta / 7.0

    @property
    def inertia(self) -> float:
        """Moment of inertia about the center of a uniform 2D spherocylinder."""
        return moment_of_inertia(self.l, self.d, self.m)

    @property
    def run_time(self) -> float:
        """Run length: ``T`` if given, else :func:`paper_run_time`."""
        if self.T is not None:
            return self.T
        return paper_run_time(self.l)

    def to_dict(self) -> dict[str, Any]:
        """Plain dict of the fields (JSON/HDF5 friendly).

        ``obstacle_radius``, ``field``, ``field_angle`` and ``field_disorder`` are left out
        at their defaults (0, ``"poisson"``, 0, 0), so point-obstacle Poisson runs keep the
        form (and the campaign run ids, which hash it) they had before those fields existed;
        a dict without ``field`` is a Poisson field.
        """
        out = asdict(self)
        for name, default in _OMITTED_AT_DEFAULT.items():
            if out[name] == default and type(out[name]) is type(default):
                del out[name]
        return out

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> Params:
        """Inverse of :meth:`to_dict`; unknown keys are refused."""
        names = {f.name for f in fields(cls)}
        unknown = set(data) - names
        if unknown:
            raise ParameterError(f"unknown Params field(s): {sorted(unknown)}")
        return cls(**data)


#: Fields :meth:`Params.to_dict` leaves out at these defaults (added after campaigns
#: had hashed the rest).
_OMITTED_AT_DEFAULT: dict[str, Any] = {"obstacle_radius": 0.0, "field": "poisson",
                                       "field_angle": 0.0, "field_disorder": 0.0}


def paper_run_time(l: float) -> float:
    """The paper's run length for rods of length ``l`` (units of d): 5000 for ``l <= 3000``,
    10000 above."""
    return 5000.0 if l <= 3000.0 else 10000.0


def check_run_size(params: Params, T: float | None = None, sample_dt: float = 0.01,
                   memory: int | None = None) -> int:
    """Refuse a run whose samples would not fit in memory, before anything is allocated.

    ``T`` defaults to ``params.run_time``; ``memory`` (bytes) to half of this machine's
    physical memory. Returns the bytes the samples need; raises :class:`ParameterError`
    naming ``T`` with the memory needed and how to lower it.
    """
    T = params.run_time if T is None else T
    for name, value in (("T", T), ("sample_dt", sample_dt)):
        if isinstance(value, bool) or not isinstance(value, int | float) or not (
                math.isfinite(value) and value > 0):
            raise ParameterError(f"{name} must be > 0 and finite, got {value!r}")
    n = T / sample_dt + 1
    need = n * SAMPLE_BYTES
    if memory is None:
        memory = _physical_memory() // 2
    if need > memory:
        fit = T * SAMPLE_BYTES / memory
        raise ParameterError(
            f"T = {T:g} with sample_dt = {sample_dt:g} needs {n:.3g} samples, "
            f"{_human(need)} of memory (limit {_human(memory)}, half of this machine's): "
            + (f"lower T or raise sample_dt to >= {fit:.3g}" if math.isfinite(fit) and
               fit < T / 2 else "lower T"))
    return int(need)


def check_random_field(params: Params) -> None:
    """Refuse a random field that would hold no obstacle (``N = round(rho L^2) = 0``):
    the rod would fall freely, not through the density asked for. A field given
    explicitly may be empty."""
    if params.n_obstacles == 0:
        n = params.rho * params.box**2
        raise ParameterError(
            f"rho_l2 = {params.rho_l2:g} with box_factor = {params.box_factor:g} gives "
            f"N = round(rho_l2 box_factor^2) = round({n:.3g}) = 0 obstacles: raise rho_l2 "
            f"above 0.5 / box_factor^2 = {0.5 / params.box_factor**2:.4g} or box_factor, or "
            f"pass the obstacles")


def _physical_memory() -> int:
    import os

    try:
        return int(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))
    except (AttributeError, ValueError, OSError):  # not POSIX: assume 8 GiB
        return 8 * 2**30


def _human(b: float) -> str:
    for unit in ("B", "KiB", "MiB", "GiB", "TiB", "PiB", "EiB"):
        if b < 1024 or unit == "EiB":
            return f"{b:.3g} {unit}"
        b /= 1024
    return f"{b:.3g} EiB"


@dataclass(frozen=True)
class State:
    """Rod state: center ``(x, y)``, orientation ``theta`` (rad), velocities.

    Positions and ``theta`` are unwrapped (continuous across the periodic box).
    """

    x: float
    y: float
    theta: float
    vx: float
    vy: float
    omega: float

    def __post_init__(self) -> None:
        for f in fields(self):
            raw = getattr(self, f.name)
            if isinstance(raw, np.ndarray) and raw.ndim == 0:  # e.g. np.asarray(x)
                raw = raw[()]
            if not is_real(raw):
                raise ParameterError(f"State.{f.name} must be a real number, got {raw!r}")
            value = _as_float(raw)
            if not math.isfinite(value):
                raise ParameterError(f"State.{f.name} must be finite, got {value!r}")
            if f.name in ("x", "y") and abs(value) > MAX_BOX:
                raise ParameterError(f"State.{f.name} must lie within 2^40 = {MAX_BOX:.3g} d "
                                     f"of the origin (double precision), got {value!r}")
            object.__setattr__(self, f.name, value)

    def as_tuple(self) -> tuple[float, float, float, float, float, float]:
        return (self.x, self.y, self.theta, self.vx, self.vy, self.omega)


def is_real(value: object) -> TypeGuard[float]:  # numbers.Real: mypy cannot compare it
    """A real number (numpy scalars included), not a bool."""
    return isinstance(value, numbers.Real) and not isinstance(value, bool | np.bool_)


def _as_float(value: float) -> float:
    """A float; a float32 through its shortest decimal (``np.float32(1e-6)`` is
    ``1e-06``, not ``9.99999997e-07``, so that durations stay multiples of ``dt``)."""
    if isinstance(value, np.floating) and value.dtype.itemsize < 8:
        return float(str(value))
    return float(value)


def start_speed(params: Params, vx: float, vy: float, omega: float) -> float:
    """Speed ``|v| + (l/2)|omega|`` (d per time unit) of the rod's fastest point."""
    return math.hypot(vx, vy) + 0.5 * params.l * abs(omega)


def moment_of_inertia(l: float, d: float, m: float) -> float:
    """``I = m (d l^3/12 + pi d^2 l^2/16 + d^3 l/4 + pi d^4/32) / (d l + pi d^2/4)``."""
    pi = math.pi
    num = d * l**3 / 12 + pi * d**2 * l**2 / 16 + d**3 * l / 4 + pi * d**4 / 32
    return m * num / (d * l + pi * d**2 / 4)


def dashpot_coefficient(eps: float, k: float, m: float) -> float:
    """Dashpot ``eta`` whose unclamped linear oscillator of mass ``m`` restitutes ``eps``."""
    log_eps = math.log(eps)
    return -2.0 * log_eps * math.sqrt(k * m) / math.sqrt(math.pi**2 + log_eps**2)


def clamped_restitution(k: float, m_eff: float, eta: float) -> float:
    """Restitution of the clamped linear spring-dashpot (force kept repulsive).

    With ``beta = eta / (2 m_eff)`` and ``w = sqrt(k/m_eff - beta^2)``, the contact ends
    when the force ``k delta + eta ddelta/dt`` reaches zero, giving
    ``e = exp(-(beta/w) (pi - 2 arctan(beta/w)))`` (Schwager & Poeschel 2007).
    """
    beta = eta / (2.0 * m_eff)
    w = math.sqrt(k / m_eff - beta**2)
    return math.exp(-(beta / w) * (math.pi - 2.0 * math.atan(beta / w)))
