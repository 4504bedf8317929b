"""The installed package version (its own module, so submodules need not import the root)."""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("rodfall")
except PackageNotFoundError:  # running from a source tree that is not installed
    __version__ = "0.0.0+unknown"
