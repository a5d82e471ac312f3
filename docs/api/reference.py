"""Write the API reference and the gallery pages, from the code as it is at build time.

- one page per public module of ``alphashape3d_plugins``, ``open3d_ext`` and
  ``meshlab_filter`` (a module or package whose name has no leading underscore and that
  defines ``__all__``), documenting every name of its ``__all__``;
- each object is documented once, at its first appearance (the packages' roots first), and
  cross-referenced (``:no-index:``) where it is re-exported;
- a module that cannot be imported here (its optional host library is missing) gets a page
  that says so, instead of a build warning;
- ``gallery.md``: every picture in ``docs/img``.
"""

from __future__ import annotations

import importlib
import inspect
import pkgutil
from pathlib import Path
from types import ModuleType

PACKAGES = ("alphashape3d_plugins", "open3d_ext", "meshlab_filter")


def public_modules(package: str) -> list[str]:
    """The package and its submodules whose dotted names have no part starting with ``_``."""
    root = importlib.import_module(package)
    names = [package]
    for info in pkgutil.walk_packages(root.__path__, prefix=package + "."):
        if not any(part.startswith("_") for part in info.name.split(".")):
            names.append(info.name)
    return names


def _directive(obj: object) -> str:
    if inspect.isclass(obj):
        return "autoclass"
    if inspect.isfunction(obj) or inspect.isbuiltin(obj) or callable(obj):
        return "autofunction"
    return "autodata"


def _page(mod: ModuleType, seen: set[int]) -> str:
    name = mod.__name__
    lines = [name, "=" * len(name), "", f".. automodule:: {name}", "   :no-members:", ""]
    for item in getattr(mod, "__all__", []):
        if item.startswith("__"):
            continue
        obj = getattr(mod, item)
        kind = _directive(obj)
        lines.append(f".. {kind}:: {name}.{item}")
        if kind == "autoclass":
            lines.append("   :members:")
        if kind != "autodata":  # constants are documented where each module lists them
            if id(obj) in seen:
                lines.append("   :no-index:")
            seen.add(id(obj))
        lines.append("")
    return "\n".join(lines)


def generate(docs: Path) -> None:
    out = docs / "api" / "generated"
    out.mkdir(parents=True, exist_ok=True)
    for old in out.glob("*"):
        old.unlink()
    seen: set[int] = set()
    entries = []
    for package in PACKAGES:
        for modname in public_modules(package):
            try:
                mod = importlib.import_module(modname)
            except ImportError as exc:
                text = (f"{modname}\n{'=' * len(modname)}\n\n"
                        f"Not importable where these docs were built: ``{exc}``.\n")
            else:
                if not hasattr(mod, "__all__"):
                    continue
                text = _page(mod, seen)
            (out / f"{modname}.rst").write_text(text, encoding="utf-8")
            entries.append(modname)
    toc = ["API reference", "=============", "",
           "Every public name of the three packages of the distribution "
           "``alphashape3d-plugins``, generated from their ``__all__`` and numpydoc "
           "docstrings.", "", ".. toctree::", "   :maxdepth: 1", ""]
    toc += [f"   {e}" for e in entries]
    (out / "index.rst").write_text("\n".join(toc) + "\n", encoding="utf-8")
    pictures = sorted((docs / "img").glob("*.png"))
    gallery = ["# Gallery", "", "The pictures of these docs (`docs/img`), drawn by the "
               "library itself (`alphashape3d demo`, `alphashape3d_plugins.plot`).", ""]
    for pic in pictures:
        title = pic.stem.replace("_", " ")
        gallery += [f"## {title}", "", f"![{title}](../../img/{pic.name})", ""]
    (out / "gallery.md").write_text("\n".join(gallery), encoding="utf-8")
