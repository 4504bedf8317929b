"""Built-in campaigns: ``paper``, ``fig2``, ``friction``, ``demo`` (TOML files here)."""

from __future__ import annotations

from importlib.resources import files
from pathlib import Path

NAMES = ("paper", "fig2", "friction", "demo")


def path(name: str) -> Path:
    """Path of the preset's TOML file."""
    if name not in NAMES:
        raise KeyError(f"no preset {name!r} (presets: {', '.join(NAMES)})")
    return Path(str(files(__package__).joinpath(f"{name}.toml")))
