"""Doctests of the three packages (``--doctest-modules`` in pyproject's pytest options).

- numpy scalars print as plain numbers inside doctests (``2``, not ``np.int64(2)``), as the
  docs show them;
- a doctest that imports an optional library that is not installed is skipped, not failed
  (modules that cannot even be imported without it are passed over by
  ``--doctest-ignore-import-errors``);
- doctests run in a temporary folder, so files they write do not land in the tree.
"""

from __future__ import annotations

import importlib.util
import re
from collections.abc import Iterator

import numpy as np
import pytest
from _pytest.doctest import DoctestItem

#: import name -> the library that must be installed for a doctest importing it.
OPTIONAL = {"open3d": "open3d", "open3d_ext": "open3d", "pymeshlab": "pymeshlab",
            "meshlab_filter": "pymeshlab", "trimesh": "trimesh", "matplotlib": "matplotlib",
            "pyvista": "pyvista", "gudhi": "gudhi", "laspy": "laspy", "dask": "dask"}
IMPORT = re.compile(r"^\s*(?:import|from)\s+(\w+)", re.M)


def _missing(item: DoctestItem) -> list[str]:
    source = "\n".join(ex.source for ex in item.dtest.examples)
    needed = {OPTIONAL[m] for m in IMPORT.findall(source) if m in OPTIONAL}
    top = item.dtest.name.split(".")[0]
    if top in OPTIONAL:
        needed.add(OPTIONAL[top])
    return sorted(m for m in needed if not _installed(m))


def _installed(module: str) -> bool:
    try:
        return importlib.util.find_spec(module) is not None
    except (ImportError, ValueError):  # an import hook refusing it counts as not installed
        return False


@pytest.fixture(autouse=True)
def _doctest_setup(request: pytest.FixtureRequest, tmp_path, monkeypatch) -> Iterator[None]:  # type: ignore[no-untyped-def]
    if not isinstance(request.node, DoctestItem):
        yield
        return
    missing = _missing(request.node)
    if missing:
        pytest.skip(f"doctest needs {', '.join(missing)} (not installed)")
    monkeypatch.chdir(tmp_path)
    request.node.dtest.globs.setdefault("np", np)
    saved = np.get_printoptions()
    np.set_printoptions(legacy="1.25")
    try:
        yield
    finally:
        np.set_printoptions(**saved)
