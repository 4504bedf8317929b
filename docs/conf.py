"""Sphinx configuration: MyST pages, numpydoc docstrings, autosummary API reference.

Build with ``bash scripts/docs.sh`` (warnings are errors); the HTML lands in
``docs/_build/html``.
"""

import sys
from pathlib import Path

HERE = Path(__file__).parent
sys.path.insert(0, str(HERE / "_ext"))

import rodfall  # noqa: E402

project = "rodfall"
author = "rodfall developers"
copyright = "rodfall developers; model after Nakai & Katsuragi"
version = release = rodfall.__version__

extensions = [
    "myst_parser",
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.mathjax",
    "sphinx.ext.intersphinx",
    "numpydoc",
    "percent_tutorials",
    "generated",  # refuses to build when a generated table no longer matches its data
]

source_suffix = {".md": "markdown", ".rst": "restructuredtext"}  # .rst: autosummary stubs
# (".py" tutorials are added by the percent_tutorials extension)
root_doc = "index"
templates_path = ["_templates"]
exclude_patterns = ["_build", "_ext", "conf.py", "tutorials/_*", "**/__pycache__"]
tutorial_output_dir = str(HERE / "_build" / "tutorial-output")

myst_enable_extensions = ["dollarmath", "colon_fence", "deflist"]
myst_heading_anchors = 3

autosummary_generate = True
autosummary_imported_members = False  # modules with __all__: exactly its names
autosummary_ignore_module_all = False
autodoc_default_options = {"members": True, "show-inheritance": False}
autodoc_typehints = "none"          # numpydoc's Parameters sections say the types
autodoc_member_order = "bysource"
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False

intersphinx_mapping = {}            # no network in CI: plain names, no external links
suppress_warnings = ["config.cache"]

html_theme = "pydata_sphinx_theme"
html_title = f"rodfall {release}"
html_theme_options = {
    "navigation_depth": 2,
    "show_toc_level": 2,
    "secondary_sidebar_items": ["page-toc"],
}
html_static_path = []
