"""The cgal backend: the compiled kernel (``alphashape3d_plugins._kernel``, CGAL's
``Delaunay_triangulation_3`` with exact predicates) seen from Python."""

from __future__ import annotations

import importlib
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .contract import SpectrumTables, forced_wide

__all__ = ["build", "load_kernel"]

_UNSET: Any = object()
_kernel_module: Any = _UNSET


def load_kernel() -> Any:
    """The compiled kernel module, or None when it is not built (cached)."""
    global _kernel_module
    if _kernel_module is _UNSET:
        try:
            mod = importlib.import_module("alphashape3d_plugins._kernel")
        except ImportError:
            mod = None
        _kernel_module = mod
    return _kernel_module


def build(points: NDArray[np.float64]) -> tuple[SpectrumTables, dict[str, Any]]:
    """The cgal backend's build function.

    Parameters
    ----------
    points : ndarray of float64, shape (u, 3)
        Unique points *as given* (not centred): the kernel's predicates are exact on exactly
        these coordinates, and its radii are computed from differences to a vertex of each
        simplex, so far offsets keep their precision (issue 13, item 2).

    The kernel returns int32 index columns when every count fits (int64 otherwise, or inside
    :func:`~alphashape3d_plugins.backends.contract.wide_indices`), as numpy arrays that own
    its buffers: no copy.
    """
    kernel = load_kernel()
    if kernel is None:  # resolve() refuses this before; kept for direct calls
        raise ValueError("backend='cgal' needs the compiled kernel, which is not built")
    tables = SpectrumTables.from_mapping(kernel.spectrum(points, wide=forced_wide()))
    return tables, {"tie_break": "symbolic (CGAL)", "coplanar": np.empty((0, 2), np.int64)}
