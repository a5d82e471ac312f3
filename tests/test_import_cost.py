"""Issue 14: what ``import`` costs. ``import alphashape3d_plugins`` pulls in no scipy (the
kernel path never needs it; scipy.spatial / scipy.sparse load on use), and ``import
meshlab_filter`` does not import pymeshlab before a filter needs it. Checked in fresh
interpreters, by ``sys.modules`` (never by timing)."""

from __future__ import annotations

import importlib.util
import json
import subprocess
import sys

import pytest

from .helpers import subprocess_env


def _modules_after(statement: str) -> list[str]:
    code = f"import sys, json\n{statement}\nprint(json.dumps(sorted(sys.modules)))"
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         env=subprocess_env(), timeout=120)
    assert res.returncode == 0, res.stderr[-2000:]
    return json.loads(res.stdout.strip().splitlines()[-1])


def test_core_import_has_no_scipy() -> None:
    mods = _modules_after("import alphashape3d_plugins")
    assert not [m for m in mods if m == "scipy" or m.startswith("scipy.")]


@pytest.mark.skipif(importlib.util.find_spec("pymeshlab") is None, reason="needs pymeshlab")
def test_meshlab_filter_imports_pymeshlab_on_use() -> None:
    mods = _modules_after("import meshlab_filter")
    assert "pymeshlab" not in mods
    mods = _modules_after("import meshlab_filter\nmeshlab_filter.DEFAULT_ALPHA")
    assert "pymeshlab" in mods


@pytest.mark.skipif(importlib.util.find_spec("alphashape3d_plugins._kernel") is None,
                    reason="needs the compiled kernel")
def test_a_spectrum_of_an_array_loads_no_adapters() -> None:
    """The first ``AlphaSpectrum`` of a plain array loads neither the host adapters
    (``alphashape3d_plugins.convert``: a plain array comes from no host) nor ``numpy.ma`` (an
    array cannot be masked before numpy.ma is loaded): ~22 ms of the first call before."""
    mods = _modules_after(
        "import numpy as np\n"
        "from alphashape3d_plugins import AlphaSpectrum\n"
        "AlphaSpectrum(np.random.default_rng(0).random((200, 3)), backend='cgal').at(0.5).volume")
    assert "alphashape3d_plugins.convert" not in mods
    assert "numpy.ma" not in mods
