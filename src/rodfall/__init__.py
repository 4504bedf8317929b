"""rodfall: a dissipative spherocylinder falling through random fixed point obstacles."""

from types import ModuleType as _ModuleType  # private: dir(rodfall) lists globals

from ._version import __version__
from .batch import simulate_batch, simulate_many
from .engine import SimulationError, simulate
from .methods import ALGORITHM_VERSIONS, METHODS
from .obstacles import ObstacleField, random_obstacles
from .params import ParameterError, Params, State
from .resume import ResumeError, resume
from .trajectory import Trajectory

#: Subpackages loaded on first attribute access (``rodfall.sweep`` ...), so that
#: ``import rodfall`` does not pay for pandas, matplotlib or dask.
_LAZY = ("analysis", "cli", "figures", "sweep")

__all__ = [
    "ALGORITHM_VERSIONS",
    "METHODS",
    "ObstacleField",
    "ParameterError",
    "Params",
    "ResumeError",
    "SimulationError",
    "State",
    "Trajectory",
    "__version__",
    "random_obstacles",
    "resume",
    "simulate",
    "simulate_batch",
    "simulate_many",
]


def __getattr__(name: str) -> _ModuleType:
    if name in _LAZY:
        import importlib

        module = importlib.import_module(f".{name}", __name__)
        globals()[name] = module
        return module
    raise AttributeError(f"module 'rodfall' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted({*globals(), *_LAZY})
