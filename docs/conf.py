"""Sphinx configuration: the API reference (generated from the packages' ``__all__``), the
markdown pages (myst-parser) and a gallery of ``docs/img``. Built by ``make docs`` with
warnings as errors; ``tests/test_api_docs.py`` builds it too.

Nothing here lists modules or names by hand: ``api/reference.py`` walks the three packages
at build time, so a module added or renamed appears in the reference without an edit.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

from sphinx.pycode import ModuleAnalyzer

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))
sys.path.insert(0, str(HERE / "api"))
os.environ.setdefault("MPLBACKEND", "Agg")

import reference  # noqa: E402  (docs/api/reference.py)

from alphashape3d_plugins import __version__  # noqa: E402

project = "alphashape3d-plugins"
author = "alphashape3d-plugins developers"
copyright = "alphashape3d-plugins developers, GPL-3.0-or-later"  # noqa: A001
release = version = __version__

root_doc = "contents"
extensions = ["sphinx.ext.autodoc", "numpydoc", "myst_parser"]
source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
exclude_patterns = ["_build", "examples", "api/README.md"]
myst_heading_anchors = 3

# numpydoc: the docstrings' sections; no per-member autosummary tables (the members follow)
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False
autodoc_member_order = "bysource"
autodoc_typehints = "none"          # the numpydoc Parameters say the types
autodoc_default_options = {"show-inheritance": False}

html_theme = "alabaster"
html_title = f"alphashape3d-plugins {release}"
html_static_path: list[str] = []

# Links from the markdown pages to files of the repository outside docs/ (README, sources,
# benchmarks) are not documents of this site: myst reports them as missing references.
suppress_warnings = ["myst.xref_missing"]


def _data_docstring(app, what, name, obj, options, lines):  # type: ignore[no-untyped-def]
    """A module constant without a ``#:`` comment would show its type's docstring (an
    ndarray's, a dict's): show nothing instead."""
    if what != "data":
        return
    modname, _, attr = name.rpartition(".")
    try:
        docs = ModuleAnalyzer.for_module(modname).find_attr_docs()
    except Exception:  # noqa: BLE001  (no source: keep what autodoc found)
        return
    if ("", attr) not in docs:
        lines.clear()


def setup(app):  # type: ignore[no-untyped-def]
    app.connect("builder-inited", lambda app: reference.generate(HERE))
    app.connect("autodoc-process-docstring", _data_docstring)
