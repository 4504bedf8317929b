"""rodfall: a dissipative spherocylinder falling through random fixed point obstacles."""

from ._version import __version__
from .engine import SimulationError, simulate
from .methods import ALGORITHM_VERSIONS, METHODS
from .obstacles import ObstacleField, random_obstacles
from .params import ParameterError, Params, State
from .trajectory import Trajectory

__all__ = [
    "ALGORITHM_VERSIONS",
    "METHODS",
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
