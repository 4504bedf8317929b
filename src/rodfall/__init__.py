"""rodfall: a dissipative spherocylinder falling through random fixed point obstacles."""

from importlib.metadata import PackageNotFoundError, version

from .params import ParameterError, Params, State

try:
    __version__ = version("rodfall")
except PackageNotFoundError:  # running from a source tree that is not installed
    __version__ = "0.0.0+unknown"

__all__ = ["ParameterError", "Params", "State", "__version__"]
