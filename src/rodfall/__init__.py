"""rodfall: a dissipative spherocylinder falling through random fixed point obstacles."""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("rodfall")
except PackageNotFoundError:  # running from a source tree that is not installed
    __version__ = "0.0.0+unknown"

from .engine import SimulationError, simulate
from .obstacles import ObstacleField, random_obstacles
from .params import ParameterError, Params, State
from .trajectory import Trajectory

__all__ = [
    "ObstacleField",
    "ParameterError",
    "Params",
    "SimulationError",
    "State",
    "Trajectory",
    "__version__",
    "random_obstacles",
    "simulate",
]
