"""The validation report scripts (validation/<name>/report.py), loaded as modules."""

import importlib.util
from pathlib import Path
from types import ModuleType

ROOT = Path(__file__).resolve().parents[2]


def load_report(name: str) -> ModuleType:
    """validation/<name>/report.py as a module (the scripts are not a package)."""
    spec = importlib.util.spec_from_file_location(f"{name.replace('-', '_')}_report",
                                                  ROOT / "validation" / name / "report.py")
    assert spec is not None
    assert spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module
