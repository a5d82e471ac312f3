"""Point membership: locate each query in the Delaunay triangulation, then read its cell's state.

A visibility walk, vectorized over all queries at once: every round moves each unfinished
query to the neighbour across the face it lies beyond. It starts from the cell whose centroid
is nearest (a KD-tree), so walks are one or two steps long: O(log n) per query in practice.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import cKDTree

from ._geometry import cross, dot
from .measures import vertex_entry
from .tables import State

if TYPE_CHECKING:
    from .shape import AlphaShape
    from .spectrum import AlphaSpectrum

__all__ = ["locate", "contains"]

#: Barycentric slack: a query this close (relative) to a face also tests the cell beyond it.
ON_FACE_TOL = 1e-12
_MAX_ROUNDS = 100_000


def _walk_data(spec: AlphaSpectrum):  # type: ignore[no-untyped-def]
    """A KD-tree over the cell centroids (built once, cached)."""
    store = spec.__dict__.setdefault("_measure_cache", {})
    if "walk" not in store:
        centroids = spec._centred[spec._unique_tets].mean(axis=1)
        store["walk"] = cKDTree(centroids, balanced_tree=False)
    return store["walk"]


def _barycentric(c: NDArray[np.float64], tv: NDArray[np.int64], q: NDArray[np.float64]
                 ) -> NDArray[np.float64]:
    """Unnormalised barycentric coordinates: 6 x the signed volume of each positively oriented
    cell with vertex i replaced by the query; all >= 0 inside, shape (k, 4)."""
    p0 = c[tv[:, 0]]
    e1, e2, e3 = c[tv[:, 1]] - p0, c[tv[:, 2]] - p0, c[tv[:, 3]] - p0
    d = q - p0
    out = np.empty((len(q), 4))
    n23 = cross(e2, e3)
    out[:, 1] = dot(d, n23)
    out[:, 2] = dot(d, cross(e3, e1))
    out[:, 3] = dot(d, cross(e1, e2))
    out[:, 0] = dot(e1, n23) - out[:, 1] - out[:, 2] - out[:, 3]
    return out


def locate(spec: AlphaSpectrum, queries: NDArray[np.float64]) -> NDArray[np.int64]:
    """Row of the tetrahedron containing each query (input coordinates), -1 outside the hull.

    A query on a face shared by two cells may get either of them.
    """
    return _locate(spec, queries)


def _locate(spec: AlphaSpectrum, queries: NDArray[np.float64]) -> NDArray[np.int64]:
    c = spec._centred
    q = queries - spec._centre
    cell = _walk_data(spec).query(q)[1].astype(np.int64)  # nearest centroid's cell: ~1 step
    tets = spec._unique_tets
    nbrs = spec.tetrahedra.neighbors
    active = np.arange(len(q))
    for _ in range(_MAX_ROUNDS):
        if not len(active):
            break
        lam = _barycentric(c, tets[cell[active]], q[active])
        worst = np.argmin(lam, axis=1)
        scale = np.abs(lam).sum(axis=1)
        done = lam[np.arange(len(active)), worst] >= -ON_FACE_TOL * scale
        moving = active[~done]
        nxt = nbrs[cell[moving], worst[~done]]
        cell[moving] = nxt
        active = moving[nxt >= 0]
    else:  # pragma: no cover - the walk terminates on Delaunay triangulations
        raise RuntimeError("point location did not terminate")
    return cell


def contains(shape: AlphaShape, queries: NDArray[np.float64]) -> NDArray[np.bool_]:
    """True for queries inside or on the union of the shape's tetrahedra."""
    spec = shape.spectrum
    if len(queries) == 0:
        return np.zeros(0, dtype=bool)
    cell = _locate(spec, queries)
    inside_cell = shape.tetrahedra.state == State.INTERIOR
    found = cell >= 0
    result = np.zeros(len(queries), dtype=bool)
    result[found] = inside_cell[cell[found]]
    # On a face between an outside and an inside cell: the face belongs to the shape.
    check = np.flatnonzero(found & ~result)
    if len(check):
        c = spec._centred
        q = queries[check] - spec._centre
        lam = _barycentric(c, spec._unique_tets[cell[check]], q)
        near = lam <= ON_FACE_TOL * np.abs(lam).sum(axis=1, keepdims=True)
        nb = spec.tetrahedra.neighbors[cell[check]]
        hit = near & (nb >= 0) & inside_cell[np.maximum(nb, 0)]
        result[check] = hit.any(axis=1)
    # A query at a data point is on the shape when any cell around that point is.
    check = np.flatnonzero(found & ~result)
    if len(check):
        corners = spec._unique_tets[cell[check]]
        q = queries[check] - spec._centre
        same = (spec._centred[corners] == q[:, None, :]).all(axis=2)
        hit = same.any(axis=1)
        vertex = corners[np.arange(len(check)), np.argmax(same, axis=1)]
        result[check[hit]] = vertex_entry(spec)[vertex[hit]] < shape.alpha
    return result
