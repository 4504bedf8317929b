"""rodfall: a dissipative spherocylinder falling through random fixed point obstacles."""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("rodfall")
except PackageNotFoundError:  # running from a source tree that is not installed
    __version__ = "0.0.0+unknown"

from .engine import SimulationError, simulate  # noqa: E402
from .obstacles import ObstacleField, random_obstacles  # noqa: E402
from .params import ParameterError, Params, State  # noqa: E402
from .trajectory import Trajectory  # noqa: E402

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
