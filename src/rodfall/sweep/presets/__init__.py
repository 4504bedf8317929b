"""Built-in campaigns (TOML files here): ``paper``, ``paper-fast``, ``fig2``, ``friction``,
``friction-fast``,
``demo``, ``convergence`` (dt and box size at three conditions), ``needle-gas`` (rod
diffusion without gravity, beyond the paper), ``long-rods``, ``lattice`` (square and
triangular obstacle lattices) and ``obstacle-size`` (obstacles of finite radius)."""

from __future__ import annotations

from importlib.resources import files
from pathlib import Path

NAMES = ("paper", "paper-fast", "fig2", "friction", "friction-fast", "demo", "convergence",
         "long-rods",
         "needle-gas", "lattice", "obstacle-size")


def path(name: str) -> Path:
    """Path of the preset's TOML file."""
    if name not in NAMES:
        raise KeyError(f"no preset {name!r} (presets: {', '.join(NAMES)})")
    return Path(str(files(__package__).joinpath(f"{name}.toml")))
