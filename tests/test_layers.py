"""The layer map of docs/architecture.md, checked on the imports themselves.

Every module of the three top-level packages sits on one layer; an import may only go to the
same layer (a sibling, never in a cycle) or down. The imports are read with ``ast`` from the
source (module level, inside functions and under ``TYPE_CHECKING`` alike), so a hidden
function-level import that goes up is caught too. The deliberate exceptions are listed in
``ALLOWED_UP`` with their reason; anything else going up fails, and so does a module that is
not placed on a layer (a new module must be given its place here and in the docs).
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("alphashape3d_plugins", "open3d_ext", "meshlab_filter")

#: (layer, module prefixes), bottom first. A module's layer is that of its longest prefix.
LAYERS: list[tuple[str, tuple[str, ...]]] = [
    ("data", ("alphashape3d_plugins._version", "alphashape3d_plugins.util",
              "alphashape3d_plugins.tolerances", "alphashape3d_plugins._validate",
              "alphashape3d_plugins.tables", "alphashape3d_plugins._geometry")),
    ("backends", ("alphashape3d_plugins.backends", "alphashape3d_plugins.preprocess",
                  "alphashape3d_plugins.delaunay", "alphashape3d_plugins.memory",
                  "alphashape3d_plugins._kernel")),
    ("mesh", ("alphashape3d_plugins.mesh", "alphashape3d_plugins.manifold",
              "alphashape3d_plugins.orient")),
    ("topics", ("alphashape3d_plugins.measures", "alphashape3d_plugins.query",
                "alphashape3d_plugins.boundary")),
    ("facade", ("alphashape3d_plugins.spectrum", "alphashape3d_plugins.shape")),
    ("adapters", ("alphashape3d_plugins.convert", "alphashape3d_plugins.io")),
    ("convenience", ("alphashape3d_plugins.rcompat", "alphashape3d_plugins.plot",
                     "alphashape3d_plugins.choose")),
    ("front ends", ("alphashape3d_plugins.cli", "alphashape3d_plugins.demo",
                    "alphashape3d_plugins.__main__", "alphashape3d_plugins.tiled",
                    "open3d_ext", "meshlab_filter")),
]
#: The package root is the API index: it may import from every layer, and nothing imports it.
API_INDEX = "alphashape3d_plugins"

#: Deliberate imports that go up, (importer prefix, imported prefix): the reason is the comment.
ALLOWED_UP: dict[tuple[str, str], str] = {
    # Convenience methods, as trimesh's Trimesh.export calls exchange/: the neutral mesh
    # forwards to the adapters (AlphaShape.to_* call mesh().to_*), the shape to the writers,
    # imported inside the method.
    ("alphashape3d_plugins.mesh", "alphashape3d_plugins.convert"):
        "TriangleMesh.to_* forward to the adapter registry",
    ("alphashape3d_plugins.shape", "alphashape3d_plugins.io"):
        "AlphaShape.write_* forward to the writers",
    ("alphashape3d_plugins.spectrum", "alphashape3d_plugins.convert"):
        "AlphaSpectrum keeps a host cloud's normals and colours, read by the adapters",
    ("alphashape3d_plugins._validate", "alphashape3d_plugins.convert"):
        "the input door reads host objects through the adapters' readers",
}


def _rank(module: str) -> int:
    best, rank = -1, -1
    for i, (_, prefixes) in enumerate(LAYERS):
        for p in prefixes:
            if (module == p or module.startswith(p + ".")) and len(p) > best:
                best, rank = len(p), i
    return rank


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _imports(path: Path, module: str) -> set[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    # Imports under `if TYPE_CHECKING:` are annotations only: a topic module may name the
    # facade's classes in its signatures without importing them at run time.
    typing_only = {id(n) for node in ast.walk(tree) if isinstance(node, ast.If)
                   and "TYPE_CHECKING" in ast.unparse(node.test)
                   for stmt in node.body for n in ast.walk(stmt)}
    found: set[str] = set()
    for node in ast.walk(tree):
        if id(node) in typing_only:
            continue
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            if node.module:  # `from . import measures` imports the module, not the package
                found.add(target)
            found.update(f"{target}.{alias.name}" for alias in node.names)
    return {m for m in found if m.split(".")[0] in PACKAGES}


def _sources() -> list[tuple[str, Path]]:
    out = []
    for pkg in PACKAGES:
        for path in sorted((ROOT / pkg).rglob("*.py")):
            out.append((_module_name(path), path))
    return out


def _known(module: str) -> bool:
    """True for names that are modules or packages of ours (not names inside a module)."""
    rel = Path(*module.split("."))
    return ((ROOT / rel).with_suffix(".py").exists() or (ROOT / rel / "__init__.py").exists()
            or module.endswith("._kernel"))


SOURCES = _sources()


def test_every_module_has_a_layer() -> None:
    unplaced = [m for m, _ in SOURCES if m != API_INDEX and _rank(m) < 0]
    assert not unplaced, f"place these modules on a layer (tests/test_layers.py): {unplaced}"


@pytest.mark.parametrize("module,path", SOURCES, ids=[m for m, _ in SOURCES])
def test_imports_go_down(module: str, path: Path) -> None:
    if module == API_INDEX:
        return
    mine = _rank(module)
    up = []
    for target in sorted(_imports(path, module)):
        if not _known(target):
            continue  # a name imported from a module: the module itself is checked
        if target == API_INDEX:
            if module.split(".")[0] != API_INDEX:
                continue  # the front-end packages use the public API index, as users do
            up.append(f"{target} (the API index: import the defining module instead)")
            continue
        theirs = _rank(target)
        if theirs > mine and not any(
                module.startswith(a) and target.startswith(b) for a, b in ALLOWED_UP):
            up.append(f"{target} ({LAYERS[theirs][0]})")
    assert not up, f"{module} ({LAYERS[mine][0]}) imports up the layers: {up}"


def test_front_ends_use_public_core_modules_only() -> None:
    bad = []
    for module, path in SOURCES:
        if module.split(".")[0] == "alphashape3d_plugins":
            continue
        for target in _imports(path, module):
            parts = target.split(".")
            if parts[0] == "alphashape3d_plugins" and any(p.startswith("_") for p in parts[1:]):
                bad.append((module, target))
    assert not bad, f"front ends import private core modules: {bad}"


def test_allowed_exceptions_are_still_needed() -> None:
    """An exception nobody uses any more is removed from the list (and from the docs)."""
    used = set()
    for module, path in SOURCES:
        for target in _imports(path, module):
            for a, b in ALLOWED_UP:
                if module.startswith(a) and target.startswith(b):
                    used.add((a, b))
    assert used == set(ALLOWED_UP), f"unused exceptions: {set(ALLOWED_UP) - used}"
