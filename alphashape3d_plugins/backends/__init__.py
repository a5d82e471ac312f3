"""The backend registry: who builds the spectrum tables, and what each backend can do.

Every backend is one :class:`BackendSpec` in :data:`REGISTRY`: its name, whether its
predicates are exact, its capabilities, its peak-memory model and its build function (a
module path, imported on first use so that ``import alphashape3d_plugins`` does not load qhull
or the compiled kernel). A build function takes unique points ``(u, 3)`` and returns a
:class:`~alphashape3d_plugins.backends.contract.SpectrumTables` and an info dict. Code outside
this package asks the registry (``spec(name).exact``, ``spec(name).capabilities``), never
compares backend names. Adding a backend: one module here with a ``build`` function and one
:func:`register` line below.
"""

from __future__ import annotations

import importlib
import warnings
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from ..memory import MODELS, MemoryModel
from .cgal import load_kernel
from .contract import ContractError, SpectrumTables

__all__ = [
    "Backend", "BackendSpec", "REGISTRY", "BACKENDS", "register", "spec", "resolve",
    "available", "is_exact", "cells_oriented", "kernel_available", "build_tables",
    "SpectrumTables", "ContractError",
]

Backend = Literal["auto", "scipy", "cgal"]


@dataclass(frozen=True)
class BackendSpec:
    """One backend.

    Attributes
    ----------
    name : str
    exact : bool
        Exact predicates: the triangulation is the Delaunay triangulation of the input
        coordinates themselves (symbolic perturbation for ties), and the geometry needs no
        flat-cell handling downstream.
    capabilities : frozenset of str
        Of ``"locate"`` (exact point location), ``"threads"`` (parallel build), ``"tiles"``
        (builds per tile for out-of-core use), ``"oriented"`` (the cells' rows come in one
        consistent orientation, so the mesh needs no flat-cell orientation pass).
    memory : MemoryModel
        Peak memory of a build, bytes as a function of the number of unique points.
    build_module : str
        Module (relative to this package) whose ``build(points)`` builds the tables.
    is_built : callable
        True when the backend can run here (e.g. the compiled kernel is importable).
    """

    name: str
    exact: bool
    capabilities: frozenset[str]
    memory: MemoryModel
    build_module: str
    is_built: Any = field(default=lambda: True, repr=False)

    def build(self, points: NDArray[np.float64]) -> tuple[SpectrumTables, dict[str, Any]]:
        """Build and validate the tables of unique ``points`` (the one hand-over check)."""
        module = importlib.import_module(self.build_module, __name__)
        tables, info = module.build(points)
        return tables.validate(len(points)), dict(info, backend=self.name)


REGISTRY: dict[str, BackendSpec] = {}


def register(backend: BackendSpec) -> None:
    """Add (or replace) a backend in the registry."""
    REGISTRY[backend.name] = backend


register(BackendSpec("cgal", exact=True,
                     capabilities=frozenset({"locate", "threads", "tiles", "oriented"}),
                     memory=MODELS["cgal"], build_module=".cgal",
                     is_built=lambda: load_kernel() is not None))
register(BackendSpec("scipy", exact=False, capabilities=frozenset({"oriented"}),
                     memory=MODELS["scipy"], build_module=".scipy"))

#: Accepted backend names (``"auto"`` first, then the registry in preference order).
BACKENDS = ("auto", *REGISTRY)
_warned = False


def kernel_available() -> bool:
    """True when the compiled CGAL kernel is built and importable."""
    return REGISTRY["cgal"].is_built()


def is_exact(name: str) -> bool:
    """Whether the backend that built a spectrum has exact predicates (False for names
    outside the registry, e.g. ``"given"`` cells of ``AlphaSpectrum.from_tetrahedra``)."""
    found = REGISTRY.get(name)
    return bool(found is not None and found.exact)


def cells_oriented(name: str) -> bool:
    """Whether the spectra of this backend have their cells in one consistent orientation
    (the ``"oriented"`` capability: the cgal backend exactly, the scipy backend through
    ``delaunay.orient_cells``; also ``"given"``, the cells of ``from_tetrahedra``, oriented
    the same way). The mesh then skips ``orient.cell_parity``, all False on such tables."""
    found = REGISTRY.get(name)
    return name == "given" or bool(found is not None and "oriented" in found.capabilities)


def available() -> tuple[str, ...]:
    """Names of the backends that can run here, in preference order."""
    return tuple(name for name, b in REGISTRY.items() if b.is_built())


def spec(name: str) -> BackendSpec:
    """The registered backend ``name`` (resolved, not ``"auto"``)."""
    try:
        return REGISTRY[name]
    except KeyError:
        raise ValueError(f"backend must be one of {tuple(REGISTRY)}, got {name!r}") from None


def resolve(backend: str) -> BackendSpec:
    """Map ``"auto"`` to the first available backend (the kernel when built); check the name;
    warn once when ``"auto"`` falls back to a slower backend."""
    global _warned
    if not isinstance(backend, str) or backend not in BACKENDS:
        raise ValueError(f"backend must be one of {BACKENDS}, got {backend!r}")
    if backend != "auto":
        chosen = REGISTRY[backend]
        if not chosen.is_built():
            raise ValueError(
                f"backend={backend!r} needs the compiled kernel, which is not built: install "
                "Debian's libcgal-dev libgmp-dev libmpfr-dev libboost-dev and reinstall the "
                "package (pip install --no-build-isolation -e .)")
        return chosen
    first = next(iter(REGISTRY.values()))
    names = available()
    if names and names[0] == first.name:
        return first
    if not _warned:
        warnings.warn(
            "alphashape3d_plugins: the compiled CGAL kernel is not built; using the slower "
            "scipy backend. Install libcgal-dev libgmp-dev libmpfr-dev libboost-dev and "
            "reinstall the package for the fast one.", RuntimeWarning, stacklevel=3)
        _warned = True
    return REGISTRY[names[0]]


def resolve_backend(backend: str) -> str:
    """The name :func:`resolve` picks (kept for callers that want a string)."""
    return resolve(backend).name


def build_tables(points: NDArray[np.float64], backend: str
                 ) -> tuple[SpectrumTables, dict[str, Any]]:
    """Validated tables of unique ``points`` from the (resolved) backend, and its info."""
    return spec(backend).build(points)
