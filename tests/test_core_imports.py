"""The core (and the converters' and front ends' modules) import and work without open3d,
pymeshlab or trimesh: proven in a subprocess where importing those libraries fails."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

SCRIPT = textwrap.dedent(r'''
    import sys

    BLOCKED = ("open3d", "pymeshlab", "trimesh")

    class Block:
        """A meta path finder that makes the optional libraries look not installed."""

        def find_spec(self, name, path=None, target=None):
            if name.split(".")[0] in BLOCKED:
                raise ImportError(f"{name} blocked by the test", name=name)
            return None

    sys.meta_path.insert(0, Block())

    import warnings
    warnings.simplefilter("ignore", RuntimeWarning)
    import numpy as np
    import alphashape3d_plugins as ash
    import alphashape3d_plugins.convert as conv
    import open3d_ext

    rng = np.random.default_rng(0)
    pts = rng.random((60, 3))
    shape = ash.AlphaSpectrum(pts, backend="scipy").at(0.5)
    mesh = shape.mesh()
    assert mesh.n_faces > 0 and shape.volume > 0
    assert conv.convert(mesh, to="neutral") is mesh

    for call, extra in [(mesh.to_open3d, "open3d"), (mesh.to_trimesh, "trimesh"),
                        (mesh.to_pymeshlab, "meshlab"), (shape.to_meshset, "meshlab")]:
        try:
            call()
        except ImportError as exc:
            msg = str(exc)
            assert "is not installed" in msg, msg
            assert f'pip install "alphashape3d-plugins[{extra}]"' in msg, msg
        else:
            raise AssertionError(f"{call} worked without its library")

    try:
        open3d_ext.AlphaShapes(pts)
    except ImportError as exc:
        assert "open3d is not installed" in str(exc), str(exc)
    else:
        raise AssertionError("open3d_ext worked without open3d")

    loaded = sorted(m for m in sys.modules if m.split(".")[0] in BLOCKED)
    assert not loaded, loaded
    print("OK")
''')


def test_core_imports_without_optional_libraries() -> None:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT), env.get("PYTHONPATH", "")])
    res = subprocess.run([sys.executable, "-c", SCRIPT], capture_output=True, text=True,
                         env=env, cwd=ROOT, timeout=120)
    assert res.returncode == 0, res.stderr
    assert res.stdout.strip().endswith("OK")


DOCTESTS = textwrap.dedent(r'''
    import sys

    class Block:
        def find_spec(self, name, path=None, target=None):
            if name.split(".")[0] in ("open3d", "pymeshlab", "trimesh", "pyvista"):
                raise ImportError(f"{name} blocked by the test", name=name)
            return None

    sys.meta_path.insert(0, Block())
    import pytest

    sys.exit(pytest.main(["-q", "-p", "no:cacheprovider", "alphashape3d_plugins", "open3d_ext",
                          "meshlab_filter"]))
''')


def test_doctests_collect_and_pass_without_optional_libraries() -> None:
    """``make test`` runs the packages' doctests; without the hosts they skip, never error."""
    env = dict(os.environ, PYTHONDONTWRITEBYTECODE="1", MPLBACKEND="Agg")
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT), env.get("PYTHONPATH", "")])
    res = subprocess.run([sys.executable, "-c", DOCTESTS], capture_output=True, text=True,
                         env=env, cwd=ROOT, timeout=600)
    assert res.returncode == 0, res.stdout[-4000:] + res.stderr[-2000:]
    assert " passed" in res.stdout and "error" not in res.stdout.lower(), res.stdout[-2000:]
