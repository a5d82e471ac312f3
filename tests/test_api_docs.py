"""The Sphinx site (``make docs``) builds with warnings as errors and documents every public
name: each name of each public module's ``__all__``, the markdown pages and the gallery.

Measured: about 20 s of CPU for the whole build (numpydoc + myst-parser), so it stays in
``make test``.
"""

from __future__ import annotations

import importlib
import subprocess
import sys
import zlib
from pathlib import Path

import pytest

from .helpers import ROOT, subprocess_env

pytest.importorskip("sphinx")
pytest.importorskip("numpydoc")
pytest.importorskip("myst_parser")

sys.path.insert(0, str(ROOT / "docs" / "api"))
import reference  # noqa: E402  (docs/api/reference.py)


def _inventory(path: Path) -> set[str]:
    """Names in a Sphinx ``objects.inv`` (four header lines, then zlib-compressed rows)."""
    raw = path.read_bytes()
    body = raw.split(b"\n", 4)[4]
    return {line.split(" ", 1)[0] for line in zlib.decompress(body).decode().splitlines()}


@pytest.fixture(scope="module")
def site(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("site")
    res = subprocess.run([sys.executable, "-m", "sphinx", "-W", "--keep-going", "-q", "-b",
                          "html", str(ROOT / "docs"), str(out)], capture_output=True, text=True,
                         env=subprocess_env(MPLBACKEND="Agg"), timeout=600)
    assert res.returncode == 0, res.stderr[-6000:]
    return out


def test_every_public_name_is_documented(site: Path) -> None:
    """Each name of each ``__all__`` is on its module's page, and each object is indexed
    under one of the names it is listed under (once: re-exports point to it)."""
    names = _inventory(site / "objects.inv")
    generated = ROOT / "docs" / "api" / "generated"
    missing: list[str] = []
    listed: dict[int | str, set[str]] = {}
    for package in reference.PACKAGES:
        for modname in reference.public_modules(package):
            try:
                mod = importlib.import_module(modname)
            except ImportError:
                continue
            if not hasattr(mod, "__all__"):
                continue
            page = (generated / f"{modname}.rst").read_text()
            for item in mod.__all__:
                if item.startswith("__"):
                    continue
                full = f"{modname}.{item}"
                if f":: {full}\n" not in page:
                    missing.append(full)
                obj = getattr(mod, item)
                if reference._directive(obj) == "autodata":
                    listed.setdefault(full, set()).add(full)
                else:
                    listed.setdefault(id(obj), set()).add(full)
    assert not missing, missing
    unindexed = sorted(min(full) for full in listed.values() if not full & names)
    assert not unindexed, unindexed
    assert {"alphashape3d_plugins.rcompat.volume_ashape3d", "alphashape3d_plugins.REGULAR",
            "alphashape3d_plugins.AlphaSpectrum.at"} <= names


def test_pages_and_gallery_are_in_the_site(site: Path) -> None:
    for page in sorted((ROOT / "docs").glob("*.md")):
        assert (site / f"{page.stem}.html").exists(), page.name
    gallery = (site / "api" / "generated" / "gallery.html").read_text()
    for pic in sorted((ROOT / "docs" / "img").glob("*.png")):
        assert pic.name in gallery and (site / "_images" / pic.name).exists(), pic.name


def test_reference_walks_the_packages_not_a_list() -> None:
    mods = reference.public_modules("alphashape3d_plugins")
    assert "alphashape3d_plugins" in mods and "alphashape3d_plugins.rcompat" in mods
    assert not any(part.startswith("_") for m in mods for part in m.split("."))
