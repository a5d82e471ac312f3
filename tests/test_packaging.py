"""Packaging: one distribution (``alphashape3d-plugins``) with three top-level packages, built
by ``python -m build``; without CGAL the build stops and says how to get it, unless the
kernel is switched off on purpose (``-Ccmake.define.ASH3D_KERNEL=OFF``).

The full round trip (sdist and wheel with the compiled kernel, each installed into a clean
venv, then ``alphashape3d demo``) compiles the kernel twice, about 2 minutes each: slow.
"""

from __future__ import annotations

import json
import subprocess
import sys
import venv
import zipfile
from pathlib import Path

import pytest

from alphashape3d_plugins import __version__

from .helpers import ROOT, subprocess_env

pytest.importorskip("build")
pytest.importorskip("scikit_build_core")

PACKAGES = ("alphashape3d_plugins", "open3d_ext", "meshlab_filter")


def _build(out: Path, *args: str, timeout: float = 900) -> subprocess.CompletedProcess:
    # --skip-dependency-check: our interpreter has the build requirements (the dev extra);
    # scikit-build-core's probe of the cmake version can time out on a loaded machine and
    # would then ask for the PyPI cmake.
    return subprocess.run([sys.executable, "-m", "build", "--no-isolation",
                           "--skip-dependency-check", "--outdir",
                           str(out / "dist"), f"-Cbuild-dir={out / 'build'}", *args, str(ROOT)],
                          capture_output=True, text=True, env=subprocess_env(),
                          timeout=timeout)


def test_wheel_without_kernel_is_one_complete_distribution(tmp_path: Path) -> None:
    res = _build(tmp_path, "--wheel", "-Ccmake.define.ASH3D_KERNEL=OFF")
    assert res.returncode == 0, res.stdout[-3000:] + res.stderr[-3000:]
    assert "ASH3D_KERNEL=OFF" in res.stdout + res.stderr
    (wheel,) = (tmp_path / "dist").glob("*.whl")
    names = zipfile.ZipFile(wheel).namelist()
    tops = {n.split("/")[0] for n in names}
    assert set(PACKAGES) <= tops, tops
    assert f"alphashape3d_plugins-{__version__}.dist-info" in tops
    assert "alphashape3d_plugins/py.typed" in names
    assert not [n for n in names if n.endswith((".so", ".pyd"))], "no kernel was asked for"
    assert not [n for n in names if "__pycache__" in n or n.endswith(".pyc")]
    dist = f"alphashape3d_plugins-{__version__}.dist-info"
    meta = zipfile.ZipFile(wheel).read(f"{dist}/METADATA").decode()
    assert f"Version: {__version__}" in meta and "License" in meta
    entry = zipfile.ZipFile(wheel).read(f"{dist}/entry_points.txt").decode()
    assert "alphashape3d = alphashape3d_plugins.cli:main" in entry


def test_build_without_cgal_stops_and_says_how(tmp_path: Path) -> None:
    res = _build(tmp_path, "--wheel", "-Ccmake.define.CGAL_INCLUDE_DIR=/nonexistent",
                 timeout=600)
    out = res.stdout + res.stderr
    assert res.returncode != 0
    assert "CGAL, GMP or MPFR not found" in out
    assert "libcgal-dev" in out and "-Ccmake.define.ASH3D_KERNEL=OFF" in out
    assert not list((tmp_path / "dist").glob("*.whl"))


def _clean_venv(where: Path) -> Path:
    venv.EnvBuilder(with_pip=True, clear=True).create(where)
    return where / "bin" / "python"


def _install_and_run_demo(python: Path, target: Path, tmp: Path) -> dict:
    env = subprocess_env()
    env.pop("PYTHONPATH")                  # the installed distribution, not the tree
    res = subprocess.run([str(python), "-m", "pip", "install", "-q", str(target)],
                         capture_output=True, text=True, env=env, timeout=1800)
    assert res.returncode == 0, res.stderr[-4000:]
    # open3d_ext imports without open3d; meshlab_filter refuses to without pymeshlab, naming
    # the extra (the hosts are not in this clean venv)
    probe = ("import json, importlib.util, alphashape3d_plugins as a, open3d_ext\n"
             "try:\n    import meshlab_filter\nexcept ImportError as e:\n    ml = str(e)\n"
             "print(json.dumps({'kernel': a.kernel_available(), 'version': a.__version__, "
             "'file': a.__file__, 'meshlab': ml, "
             "'found': importlib.util.find_spec('meshlab_filter') is not None}))")
    res = subprocess.run([str(python), "-c", probe], capture_output=True, text=True, env=env,
                         cwd=tmp, timeout=300)
    assert res.returncode == 0, res.stderr[-4000:]
    info = json.loads(res.stdout)
    assert str(ROOT) not in info["file"]
    demo = python.parent / "alphashape3d"
    res = subprocess.run([str(demo), "demo", "-q", "--no-png", "--out", str(tmp / "demo")],
                         capture_output=True, text=True, env=env, cwd=tmp, timeout=900)
    assert res.returncode == 0, res.stderr[-4000:]
    assert (tmp / "demo" / "report.json").exists()
    return info


@pytest.mark.slow
def test_sdist_and_wheel_install_into_clean_venvs_and_run_the_demo(tmp_path: Path) -> None:
    res = _build(tmp_path, timeout=1800)          # the sdist, then the wheel from it
    assert res.returncode == 0, res.stdout[-3000:] + res.stderr[-3000:]
    (sdist,) = (tmp_path / "dist").glob("*.tar.gz")
    (wheel,) = (tmp_path / "dist").glob("*.whl")
    assert any(n.endswith(".so") for n in zipfile.ZipFile(wheel).namelist())
    for name, target in (("wheel", wheel), ("sdist", sdist)):
        work = tmp_path / name
        work.mkdir()
        info = _install_and_run_demo(_clean_venv(work / "venv"), target, work)
        assert info == {**info, "kernel": True, "version": __version__, "found": True}, info
        assert "alphashape3d-plugins[meshlab]" in info["meshlab"], info
