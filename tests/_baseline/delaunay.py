"""Shared triangulation geometry: the :class:`Triangulation` record and exact-index helpers.

The qhull triangulation and its tie-break live in :mod:`alphashape3d_plugins.backends.scipy`;
this module keeps what several layers use (the scipy backend, ``AlphaSpectrum.from_tetrahedra``,
``measures``, ``open3d_ext``): signed volumes, flat cells, cell adjacency. It imports no scipy.

How degenerate input is triangulated (the tie-break) is written down once, in
:mod:`alphashape3d_plugins.backends.scipy`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from alphashape3d_plugins._geometry import cross, dot
from alphashape3d_plugins.tolerances import TOL

__all__ = ["Triangulation", "signed_volumes6", "flat_cells", "cell_neighbors", "FACE"]

#: |det| below this times the product of the three edge lengths at vertex 0 means "flat".
FLAT_TOL = TOL.flat


@dataclass(frozen=True)
class Triangulation:
    """A 3D Delaunay tetrahedralization of unique points.

    Attributes
    ----------
    tetrahedra : ndarray of int64, shape (T, 4)
        Vertex indices of every cell, positively oriented: ``det(p1-p0, p2-p0, p3-p0) > 0``.
    neighbors : ndarray of int64, shape (T, 4)
        ``neighbors[t, i]`` is the cell across the face opposite vertex ``i``, -1 on the hull.
    tie_break : float
        0 if qhull's plain output was used, else the ``eps`` of the metric tie-break.
    coplanar : ndarray of int64, shape (k, 2)
        Points qhull did not use as vertices (closer than its precision to another), with the
        vertex each is merged into.
    """

    tetrahedra: NDArray[np.int64]
    neighbors: NDArray[np.int64]
    tie_break: float
    coplanar: NDArray[np.int64]


def signed_volumes6(points: NDArray[np.float64], tets: NDArray[np.int64]) -> NDArray[np.float64]:
    """Six times the signed volume of every tetrahedron, from coordinates local to vertex 0."""
    a = points[tets[:, 0]]
    return dot(cross(points[tets[:, 1]] - a, points[tets[:, 2]] - a), points[tets[:, 3]] - a)


def flat_cells(points: NDArray[np.float64], tets: NDArray[np.int64],
               det6: NDArray[np.float64] | None = None) -> NDArray[np.bool_]:
    """True for cells whose volume is zero to rounding (scale-free test)."""
    if det6 is None:
        det6 = signed_volumes6(points, tets)
    a = points[tets[:, 0]]
    scale2 = np.ones(len(tets))
    for k in (1, 2, 3):
        d = points[tets[:, k]] - a
        scale2 *= dot(d, d)
    return np.abs(det6) <= FLAT_TOL * np.sqrt(scale2)


#: Face i of a cell is opposite vertex i; its vertices in increasing local order.
FACE = np.array([[1, 2, 3], [0, 2, 3], [0, 1, 3], [0, 1, 2]])


def cell_neighbors(tets: NDArray[np.int64]) -> NDArray[np.int64]:
    """``neighbors[t, i]``: the cell sharing the face opposite vertex ``i`` of ``t``, or -1.

    Raises
    ------
    ValueError
        A face shared by more than two cells (not a tetrahedral complex).
    """
    n_tet = len(tets)
    faces = np.sort(tets[:, FACE].reshape(-1, 3), axis=1)  # row 4 t + i
    order = np.lexsort((faces[:, 2], faces[:, 1], faces[:, 0]))
    srt = faces[order]
    same = (srt[1:] == srt[:-1]).all(axis=1)
    if len(same) > 1 and (same[1:] & same[:-1]).any():
        raise ValueError("a triangle is shared by more than two tetrahedra: the cells do not "
                         "form a tetrahedral complex")
    out = np.full(4 * n_tet, -1, dtype=np.int64)
    a, b = order[:-1][same], order[1:][same]
    out[a] = b // 4
    out[b] = a // 4
    return out.reshape(n_tet, 4)
