"""Measures of a shape and of the whole spectrum: volume, area, components, Betti numbers.

Module functions on (spectrum, alphas) or on an ``AlphaShape``; the classes call these.
Curves over many alphas use sorted entry values and spanning forests, computed once per
spectrum and cached on it: one alpha or a thousand cost the same ``searchsorted``.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components, minimum_spanning_tree

from . import orient
from .tables import State

if TYPE_CHECKING:
    from .shape import AlphaShape, AlphaSpectrum

__all__ = [
    "components", "solid_components", "volume_by_component", "triangle_area", "surface_normals",
    "volume_curve", "components_curve", "betti_curve", "euler_curve",
    "optimal_alpha", "alpha_enclosing_all",
]


def _cache(spec: AlphaSpectrum, name: str, make):  # type: ignore[no-untyped-def]
    store = spec.__dict__.setdefault("_measure_cache", {})
    if name not in store:
        store[name] = make()
    return store[name]


def _unique_edges(spec: AlphaSpectrum) -> NDArray[np.int64]:
    return _cache(spec, "uedges", lambda: spec._unique_of_input[spec.edges.vertices])


def _n_unique(spec: AlphaSpectrum) -> int:
    return len(spec._centred)


def _present_vertices(spec: AlphaSpectrum) -> NDArray[np.bool_]:
    """Unique rows that are vertices of the triangulation (qhull-merged points are not)."""
    def make() -> NDArray[np.bool_]:
        mask = np.zeros(_n_unique(spec), dtype=bool)
        mask[spec._unique_tets.ravel()] = True
        return mask
    return _cache(spec, "present", make)


def vertex_entry(spec: AlphaSpectrum) -> NDArray[np.float64]:
    """Smallest circumradius of the cells around each unique point: the point joins the solid
    for alpha above it (inf for points in no cell)."""
    def make() -> NDArray[np.float64]:
        entry = np.full(_n_unique(spec), np.inf)
        for k in range(4):
            np.minimum.at(entry, spec._unique_tets[:, k], spec.tetrahedra.rho)
        return entry
    return _cache(spec, "vertex_entry", make)


def _forest_weights(n_nodes: int, a: NDArray[np.int64], b: NDArray[np.int64],
                    w: NDArray[np.float64], *, descending: bool = False) -> NDArray[np.float64]:
    """Weights of a minimum (or maximum) spanning forest, sorted ascending (Kruskal)."""
    if len(a) == 0:
        return np.empty(0)
    order = np.argsort(w, kind="stable")
    if descending:
        order = order[::-1]
    lo = np.minimum(a, b)[order]
    hi = np.maximum(a, b)[order]
    # Parallel links (a cell with several hull faces): keep the best-ranked one of each pair;
    # the sparse matrix would otherwise add their weights.
    _, first = np.unique(lo * np.int64(n_nodes) + hi, return_index=True)
    rank = first.astype(np.float64) + 1.0  # positive, tie-free weights in Kruskal order
    g = coo_matrix((rank, (lo[first], hi[first])), shape=(n_nodes, n_nodes)).tocsr()
    t = minimum_spanning_tree(g).tocoo()
    picked = order[(t.data - 1).astype(np.int64)]
    return np.sort(w[picked])


# ---------------------------------------------------------------------- one alpha
def components(shape: AlphaShape) -> NDArray[np.int64]:
    """Label per input point: 0 = largest component, -1 = isolated (R's convention, 0-based)."""
    spec = shape.spectrum
    m = _n_unique(spec)
    ue = _unique_edges(spec)
    inside = shape.edges.state != State.EXTERIOR
    e = ue[inside]
    g = coo_matrix((np.ones(len(e), dtype=np.int8), (e[:, 0], e[:, 1])), shape=(m, m))
    _, lab = connected_components(g, directed=False)
    deg = np.bincount(e.ravel(), minlength=m)
    lab = np.where(deg > 0, lab, -1)
    per_input = lab[spec._unique_of_input]
    real = per_input >= 0
    if not real.any():
        out = np.full(spec.n_points, -1, dtype=np.int64)
        out.setflags(write=False)
        return out
    sizes = np.bincount(per_input[real])
    first = np.full(len(sizes), spec.n_points, dtype=np.int64)
    np.minimum.at(first, per_input[real], np.flatnonzero(real))
    used = np.flatnonzero(sizes)
    order = used[np.lexsort((first[used], -sizes[used]))]
    relabel = np.full(len(sizes), -1, dtype=np.int64)
    relabel[order] = np.arange(len(order))
    out = np.where(real, relabel[np.maximum(per_input, 0)], -1).astype(np.int64)
    out.setflags(write=False)
    return out


def solid_components(shape: AlphaShape) -> tuple[int, NDArray[np.int64]]:
    """(count, label per tetrahedron): the shape's cells connected through shared triangles
    (CGAL's solid components); -1 for cells not in the shape."""
    spec = shape.spectrum
    inside = shape.tetrahedra.state == State.INTERIOR
    tt = spec.triangles.tetrahedra
    link = (tt[:, 1] >= 0) & inside[tt[:, 0]] & inside[np.maximum(tt[:, 1], 0)]
    n = len(inside)
    g = coo_matrix((np.ones(int(link.sum()), dtype=np.int8), (tt[link, 0], tt[link, 1])),
                   shape=(n, n))
    _, lab = connected_components(g, directed=False)
    lab = np.where(inside, lab, -1)
    used, lab_c = np.unique(lab[inside], return_inverse=True)
    out = np.full(n, -1, dtype=np.int64)
    out[inside] = lab_c
    return len(used), out


def volume_by_component(shape: AlphaShape) -> NDArray[np.float64]:
    """Volume per component label; each tetrahedron is credited to its vertices' component."""
    spec = shape.spectrum
    inside = shape.tetrahedra.state == State.INTERIOR
    lab = shape.components[spec.tetrahedra.vertices[inside].min(axis=1)]
    vol = np.bincount(lab, weights=spec.tetra_volumes[inside], minlength=shape.n_components)
    return vol.astype(np.float64)


def _triangle_normals(spec: AlphaSpectrum) -> NDArray[np.float64]:
    """(b - a) x (c - a) for the ascending vertex order: length = twice the area."""
    def make() -> NDArray[np.float64]:
        v = spec._unique_of_input[spec.triangles.vertices]
        c = spec._centred
        return np.cross(c[v[:, 1]] - c[v[:, 0]], c[v[:, 2]] - c[v[:, 0]])
    return _cache(spec, "tri_normals", make)


def triangle_areas(spec: AlphaSpectrum) -> NDArray[np.float64]:
    """Area of every triangle of the spectrum, shape (F,)."""
    return _cache(spec, "tri_area",
                  lambda: 0.5 * np.linalg.norm(_triangle_normals(spec), axis=1))


def triangle_area(shape: AlphaShape, state: State) -> float:
    """Total area of the triangles in ``state``."""
    return float(triangle_areas(shape.spectrum)[shape.triangles.state == state].sum())


def outward_flip(shape: AlphaShape, rows: NDArray[np.int64]) -> NDArray[np.bool_]:
    """For regular triangles ``rows``: True where the ascending vertex order faces *into*
    the solid (so the face must be reversed to point outward); see :mod:`.orient`."""
    spec, t = shape.spectrum, shape.spectrum.triangles
    solid = shape.tetrahedra.state == State.INTERIOR
    side = (~solid[t.tetrahedra[rows, 0]]).astype(np.int64)
    ar = np.arange(len(rows))
    return orient.outward_flip(t.vertices[rows], t.tetrahedra[rows][ar, side],
                               t.opposite[rows][ar, side], spec.tetrahedra.vertices,
                               spec.tetrahedra.neighbors, spec.points,
                               spec.tetrahedra.rho)


def surface_normals(shape: AlphaShape) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """(normals, centers) of the regular triangles, in table order; |normal| = area."""
    spec = shape.spectrum
    rows = np.flatnonzero(shape.triangles.state == State.REGULAR)
    nrm = 0.5 * _triangle_normals(spec)[rows]
    nrm[outward_flip(shape, rows)] *= -1.0
    centers = spec.points[spec.triangles.vertices[rows]].mean(axis=1)
    return nrm, centers


# ---------------------------------------------------------------------- curves
def _sorted(spec: AlphaSpectrum, name: str, values) -> NDArray[np.float64]:  # type: ignore[no-untyped-def]
    return _cache(spec, "sorted_" + name, lambda: np.sort(values()))


def _count_below(sorted_vals: NDArray[np.float64], alphas: NDArray[np.float64]
                 ) -> NDArray[np.int64]:
    """How many values are < each alpha (strict, as the classification)."""
    return np.searchsorted(sorted_vals, alphas, side="left").astype(np.int64)


def volume_curve(spec: AlphaSpectrum, alphas: NDArray[np.float64]) -> NDArray[np.float64]:
    """Volume at every alpha: tetrahedra sorted by radius, cumulative volume."""
    def make() -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        order = np.argsort(spec.tetrahedra.rho, kind="stable")
        return spec.tetrahedra.rho[order], np.r_[0.0, np.cumsum(spec.tetra_volumes[order])]
    rho, cum = _cache(spec, "volume_curve", make)
    return cum[_count_below(rho, alphas)]


def _msf_vertex(spec: AlphaSpectrum) -> NDArray[np.float64]:
    """Entry alphas of the edges of a minimum spanning forest of the 1-skeleton."""
    ue = _unique_edges(spec)
    return _cache(spec, "msf_vertex", lambda: _forest_weights(
        _n_unique(spec), ue[:, 0], ue[:, 1], spec.edges.low))


def _n_vertices(spec: AlphaSpectrum) -> int:
    return int(_present_vertices(spec).sum())


def components_curve(spec: AlphaSpectrum, alphas: NDArray[np.float64]) -> NDArray[np.int64]:
    """Components (isolated points not counted) at every alpha."""
    b0 = _b0(spec, alphas)
    vmu = _sorted(spec, "vertex_mu",
                  lambda: _unique_vertex_mu(spec))
    isolated = len(vmu) - _count_below(vmu, alphas)
    return b0 - isolated


def _unique_vertex_mu(spec: AlphaSpectrum) -> NDArray[np.float64]:
    mu = np.full(_n_unique(spec), np.inf)
    mu[spec._unique_of_input] = spec.vertices.mu
    return mu[_present_vertices(spec)]


def _b0(spec: AlphaSpectrum, alphas: NDArray[np.float64]) -> NDArray[np.int64]:
    return _n_vertices(spec) - _count_below(_msf_vertex(spec), alphas)


def _b2(spec: AlphaSpectrum, alphas: NDArray[np.float64]) -> NDArray[np.int64]:
    """Cavities: components of the complement (Alexander duality) minus the outside."""
    def make() -> NDArray[np.float64]:
        tt = spec.triangles.tetrahedra
        n_tet = len(spec.tetrahedra)
        other = np.where(tt[:, 1] >= 0, tt[:, 1], n_tet)  # node n_tet = the outside
        return _forest_weights(n_tet + 1, tt[:, 0], other, spec.triangles.low, descending=True)
    forest = _cache(spec, "msf_complement", make)
    rho = _sorted(spec, "tetra_rho", lambda: spec.tetrahedra.rho)
    present_tets = len(rho) - _count_below(rho, alphas)  # rho >= alpha: not in the shape
    present_edges = len(forest) - _count_below(forest, alphas)  # low >= alpha
    return present_tets + 1 - present_edges - 1


def euler_curve(spec: AlphaSpectrum, alphas: NDArray[np.float64]) -> NDArray[np.int64]:
    """V - E + F - T of the complex at every alpha."""
    e = _count_below(_sorted(spec, "edge_low", lambda: spec.edges.low), alphas)
    f = _count_below(_sorted(spec, "tri_low", lambda: spec.triangles.low), alphas)
    t = _count_below(_sorted(spec, "tetra_rho", lambda: spec.tetrahedra.rho), alphas)
    return _n_vertices(spec) - e + f - t


def betti_curve(spec: AlphaSpectrum, alphas: NDArray[np.float64]) -> NDArray[np.int64]:
    """(b0, b1, b2) at every alpha, shape (k, 3); b1 from the Euler characteristic."""
    b0 = _b0(spec, alphas)
    b2 = _b2(spec, alphas)
    b1 = b0 + b2 - euler_curve(spec, alphas)
    return np.stack([b0, b1, b2], axis=1)


# ---------------------------------------------------------------------- choosing alpha
def alpha_enclosing_all(spec: AlphaSpectrum) -> float:
    """Smallest float alpha at which no vertex is singular (isolated)."""
    return float(np.nextafter(np.max(spec.vertices.mu), np.inf))


def optimal_alpha(spec: AlphaSpectrum, n_components: int = 1) -> float:
    """Smallest float alpha with every point in a tetrahedron of the shape and at most
    ``n_components`` solid components (cells connected through shared triangles)."""
    if n_components < 1:
        raise ValueError(f"n_components must be >= 1, got {n_components}")
    rho = spec.tetrahedra.rho
    floor = float(vertex_entry(spec)[_present_vertices(spec)].max())

    def make() -> NDArray[np.float64]:
        tt = spec.triangles.tetrahedra
        inner = tt[:, 1] >= 0
        a, b = tt[inner, 0], tt[inner, 1]
        return _forest_weights(len(rho), a, b, np.maximum(rho[a], rho[b]))
    forest = _cache(spec, "msf_solid", make)
    cand = _sorted(spec, "tetra_rho", lambda: rho)
    cand = np.unique(cand[cand >= floor])
    # Just above candidate c: cells with rho <= c, forest edges with weight <= c.
    n_cells = np.searchsorted(_sorted(spec, "tetra_rho", lambda: rho), cand, side="right")
    n_links = np.searchsorted(forest, cand, side="right")
    ok = np.flatnonzero(n_cells - n_links <= n_components)
    if not len(ok):
        return float(np.nextafter(cand[-1], np.inf))
    return float(np.nextafter(cand[ok[0]], np.inf))
