"""Measures of a shape and of the whole spectrum: volume, area, components, Betti numbers.

Module functions on ``(spectrum, alphas)`` or on an ``AlphaShape``; the classes call these.

One name for one concept: the **entry alpha** of a simplex is the alpha from which it belongs
to the alpha-complex (``rho`` of a tetrahedron; the tables' ``low``, i.e. ``rho`` or ``mu``, of
a triangle or edge); a simplex is in the complex for ``alpha > entry_alpha``, the convention of
:mod:`~alphashape3d_plugins.tables` (ties stay out, so that states are nondecreasing). A point
joins the *solid* (the union of the shape's tetrahedra) at its :func:`solid_entry_alpha`; it
stops being isolated at ``VertexTable.mu``.

Where the work goes (profiles in docs/performance.md, section "Measures"):

- one alpha: passes over the spectrum's tables (a comparison per simplex), then work
  proportional to what the comparison selects: areas of the regular (singular) triangles only,
  components of the complex's edges, cavities from the components of the *complement* (the
  cells and triangles not in the complex: Alexander duality), so that no per-spectrum sort or
  spanning tree is built for a single alpha;
- many alphas (the curves): entry alphas sorted once per spectrum and spanning forests by entry
  alpha (Kruskal), cached on the spectrum: then any number of alphas is one ``searchsorted``.

Caches on the spectrum (``spec._measure_cache``), sizes at n = 1e6 uniform points (T = 6.5e6
cells, F = 13.4e6 triangles, E = 7.7e6 edges): unique edge rows int32 (E, 2) 62 MB (none when
the input has no duplicate points: the edge table is used as is); present
vertices bool (n,) 1 MB; triangle areas, filled for the rows some alpha selected, 8 F bytes =
107 MB; solid entry alphas float64 (n,) 8 MB; for the curves only: sorted
entry alphas of cells, triangles, edges 8 (T + F + E) bytes = 220 MB, the volume prefix sums
8 T bytes (104 MB with the sorted radii), the two forests 8 n and 8 T bytes at most; per alpha
(the last two alphas asked, shared by ``components``, ``n_components`` and ``betti``): vertex
labels int32 (n,) 4 MB.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Any, TypeVar

import numpy as np
from numpy.typing import NDArray

from . import orient
from ._geometry import cross
from .backends import cells_oriented
from .delaunay import (
    argsort_weights,
    label_complex,
    label_components,
    min_per_node,
    solid_forest,
    weighted_forest,
)
from .tables import State, classify_tetrahedra

if TYPE_CHECKING:
    from .shape import AlphaShape
    from .spectrum import AlphaSpectrum

__all__ = [
    "components", "solid_components", "volume_by_component", "triangle_area", "surface_normals",
    "volume", "betti", "euler_characteristic", "solid_entry_alpha",
    "volume_curve", "components_curve", "betti_curve", "euler_curve",
    "optimal_alpha", "alpha_enclosing_all",
]

_T = TypeVar("_T")

#: Up to this many alphas, the curves are computed alpha by alpha (two connected-component
#: passes each) instead of building the per-spectrum spanning forests (two Kruskal runs, about
#: ten such passes); beyond, or once the forests exist, every alpha is a ``searchsorted``.
DIRECT_MAX_ALPHAS = 4
#: Alphas whose per-alpha results (vertex labels, cavity count) are kept on the spectrum.
_AT_CACHE_SIZE = 2


def _cache(spec: AlphaSpectrum, name: str, make: Callable[[], _T]) -> _T:
    """Per-spectrum cache (what every alpha shares)."""
    store = spec.__dict__.setdefault("_measure_cache", {})
    if name not in store:
        store[name] = make()
    return store[name]


def _at_cache(spec: AlphaSpectrum, alpha: float) -> dict[str, Any]:
    """Per-alpha cache (what several measures of one shape share), last few alphas only."""
    store = spec.__dict__.setdefault("_measure_cache", {})
    at: dict[float, dict[str, Any]] = store.setdefault("at", {})
    if alpha not in at:
        while len(at) >= _AT_CACHE_SIZE:
            del at[next(iter(at))]
        at[alpha] = {}
    return at[alpha]


def _sparse() -> Any:
    # Imported on use: scipy.sparse costs ~0.3 s of import time that ``import
    # alphashape3d_plugins`` (issue 14's budget: 0.25 s) need not pay.
    from scipy import sparse
    from scipy.sparse import csgraph

    return sparse, csgraph


def _index_dtype(n: int) -> type:
    return np.int32 if n < 2**31 - 1 else np.int64


def _n_unique(spec: AlphaSpectrum) -> int:
    return len(spec._centred)


def _identity(spec: AlphaSpectrum) -> bool:
    """Unique points are the input rows (no duplicates, no merged points): the tables' vertex
    ids are then unique ids already, and no mapped copy of a table is needed."""
    def make() -> bool:
        u = spec._unique_of_input
        return bool(len(u) == _n_unique(spec) and np.array_equal(u, np.arange(len(u))))
    return _cache(spec, "identity", make)


def _unique_tets(spec: AlphaSpectrum) -> NDArray[np.integer]:
    """Cells as rows of the unique points: the table itself when :func:`_identity`."""
    return spec.tetrahedra.vertices if _identity(spec) else spec._unique_tets


def _unique_edges(spec: AlphaSpectrum) -> NDArray[np.integer]:
    """Edges as rows of the unique points, shape (E, 2) (int32 below 2**31 points; the table
    itself, no copy, when :func:`_identity`)."""
    if _identity(spec):
        return spec.edges.vertices
    return _cache(spec, "uedges", lambda: np.take(spec._unique_of_input, spec.edges.vertices)
                  .astype(_index_dtype(_n_unique(spec))))


def _present_vertices(spec: AlphaSpectrum) -> NDArray[np.bool_]:
    """Unique rows that are vertices of the triangulation (qhull-merged points are not)."""
    def make() -> NDArray[np.bool_]:
        # A vertex of a cell is an end of an edge, and the contract gives a point in no edge
        # mu = inf: O(n), not a scatter of the 4T cell corners (which int32 indices made
        # 1.2x slower: numpy converts them before fancy indexing).
        mask = np.zeros(_n_unique(spec), dtype=bool)
        mask[spec._unique_of_input] = np.isfinite(spec.vertices.mu)
        return mask
    return _cache(spec, "present", make)


def _n_vertices(spec: AlphaSpectrum) -> int:
    return _cache(spec, "n_present", lambda: int(np.count_nonzero(_present_vertices(spec))))


def solid_entry_alpha(spec: AlphaSpectrum) -> NDArray[np.float64]:
    """Per unique point, the smallest circumradius of its cells: the point is a vertex of a
    tetrahedron of the shape for alpha above it (inf for points in no cell), shape (m,)."""
    def make() -> NDArray[np.float64]:
        return min_per_node(_n_unique(spec), _unique_tets(spec), spec.tetrahedra.rho)
    return _cache(spec, "solid_entry_alpha", make)



def _face_in_complex(table: Any, alpha: float) -> NDArray[np.bool_]:
    """Triangles or edges in the complex at ``alpha`` (state not EXTERIOR): entry alpha
    (``rho`` if unattached, else ``mu``) below alpha, without building the entry array."""
    inside = table.mu < alpha
    inside |= (table.rho < alpha) & ~table.attached
    return inside


def _complex_labels(n_nodes: int, ends: NDArray[np.integer], table: Any, alpha: float, *,
                    complement: bool = False) -> tuple[int, NDArray[np.int32]]:
    """(count, label per node) of the graph whose links ``ends[i, 0] -- ends[i, 1]`` are the
    simplices of ``table`` in the complex at ``alpha`` (:func:`_face_in_complex`), or those
    not in it with ``complement``; an end of -1 is node ``n_nodes - 1`` (the outside).

    The kernel reads the tables once (:func:`delaunay.label_complex`: no mask, no masked
    copies of the links); without it, a mask and :func:`_connected`."""
    got = label_complex(n_nodes, ends, table.rho, table.mu, table.attached, alpha,
                        complement=complement)
    if got is not None:
        return got
    keep = _face_in_complex(table, alpha)
    if complement:
        keep = ~keep
    a, b = (np.where(e == -1, n_nodes - 1, e) for e in (ends[:, 0][keep], ends[:, 1][keep]))
    return _connected(n_nodes, a, b)


def _connected(n_nodes: int, a: NDArray[np.integer], b: NDArray[np.integer]
               ) -> tuple[int, NDArray[np.int32]]:
    """(count, label per node) of the undirected graph with links ``a[i] -- b[i]``: the
    kernel's union-find (scipy.sparse without the kernel), labels as scipy's."""
    count, labels, _ = label_components(n_nodes, a, b)
    return count, labels


def _spanning_forest(n_nodes: int, ends: NDArray[np.integer], w: NDArray[np.float64], *,
                     descending: bool = False
                     ) -> tuple[NDArray[np.float64], NDArray[np.integer], NDArray[np.integer]]:
    """A minimum (or maximum) spanning forest (Kruskal) of the links ``ends[i, 0] --
    ends[i, 1]``: its links ``(w, a, b)`` sorted by ascending weight.

    Every minimum spanning forest has the same sorted weights, so ties need no rule. Without
    the kernel the caller passes no repeated node pair (sparse matrices would add their
    weights).
    """
    if len(ends) == 0:
        return np.empty(0), ends[:0, 0], ends[:0, 1]
    got = weighted_forest(n_nodes, ends, w, descending=descending)
    if got is not None:
        # The kernel's Kruskal (the links sorted with their ends, one union-find pass): the
        # links it took, in the order it took them, are already sorted by weight.
        fw, fa, fb = got
        return (fw[::-1], fa[::-1], fb[::-1]) if descending else (fw, fa, fb)
    a, b = ends[:, 0], ends[:, 1]
    sign = -1.0 if descending else 1.0
    idx = _index_dtype(n_nodes)
    ranked = argsort_weights(w, descending=descending)
    sparse, csgraph = _sparse()  # without the kernel: scipy's minimum_spanning_tree
    exact = bool(np.isfinite(w).all() and (w > 0).all())
    if exact:
        data = sign * w  # exact; zero would be "no link" to scipy
    else:  # positive tie-free stand-ins in Kruskal order
        data = np.empty(len(w))
        data[ranked] = np.arange(1.0, len(w) + 1.0)
    g = sparse.csr_matrix((data, (a.astype(idx, copy=False), b.astype(idx, copy=False))),
                          shape=(n_nodes, n_nodes))
    tree = csgraph.minimum_spanning_tree(g).tocoo()
    picked = sign * tree.data if exact else w[ranked[tree.data.astype(np.int64) - 1]]
    order = np.argsort(picked, kind="stable")
    return picked[order], tree.row[order].astype(idx), tree.col[order].astype(idx)


def _forest_weights(n_nodes: int, ends: NDArray[np.integer], w: NDArray[np.float64], *,
                    descending: bool = False) -> NDArray[np.float64]:
    """Weights of a minimum (or maximum) spanning forest, sorted ascending."""
    return _spanning_forest(n_nodes, ends, w, descending=descending)[0]


def _best_per_node(nodes: NDArray[np.int64], w: NDArray[np.float64], *, largest: bool
                   ) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
    """Of parallel links ``nodes[i] -- outside``, the best-weighted one per node."""
    order = np.lexsort((w if largest else -w, nodes))
    n, ws = nodes[order], w[order]
    last = np.ones(len(n), dtype=bool)
    last[:-1] = n[1:] != n[:-1]
    return n[last], ws[last]


# ---------------------------------------------------------------------- one alpha
def _vertex_labels(spec: AlphaSpectrum, alpha: float) -> tuple[int, NDArray[np.int32]]:
    """(count, label per unique point) of the complex's 1-skeleton at ``alpha``; isolated and
    merged points are components of their own. Cached for the last alphas."""
    at = _at_cache(spec, alpha)
    if "labels" not in at:
        if "msf_vertex" in spec.__dict__.get("_measure_cache", {}):
            # The forest built for the curves has the same components: n links at most.
            w, a, b = _vertex_forest(spec)
            k = int(np.searchsorted(w, alpha, side="left"))
            at["labels"] = _connected(_n_unique(spec), a[:k], b[:k])
        else:
            at["labels"] = _complex_labels(_n_unique(spec), _unique_edges(spec), spec.edges,
                                           alpha)
    return at["labels"]


def _b0_at(spec: AlphaSpectrum, alpha: float) -> int:
    count, _ = _vertex_labels(spec, alpha)
    return count - (_n_unique(spec) - _n_vertices(spec))  # merged points are not vertices


def _n_components_at(spec: AlphaSpectrum, alpha: float) -> int:
    """Components with at least one edge (R's count: isolated points not counted)."""
    count, lab = _vertex_labels(spec, alpha)
    return int(np.count_nonzero(np.bincount(lab, minlength=count) > 1))


def _b2_at(spec: AlphaSpectrum, alpha: float) -> int:
    """Cavities at ``alpha``: components of the complement (cells not in the shape, linked
    through triangles not in the complex, plus the outside) minus the outside's one."""
    at = _at_cache(spec, alpha)
    if "b2" not in at:
        n_tet = len(spec.tetrahedra)
        # node n_tet = the outside (the -1 of a hull triangle's second cell)
        count, _ = _complex_labels(n_tet + 1, spec.triangles.tetrahedra, spec.triangles, alpha,
                                   complement=True)
        # Cells in the shape have every face in the complex: each is a node of its own.
        n_in = int(np.count_nonzero(alpha > spec.tetrahedra.rho))
        at["b2"] = count - n_in - 1
    return at["b2"]


def _euler_at(spec: AlphaSpectrum, alpha: float) -> int:
    e = int(np.count_nonzero(_face_in_complex(spec.edges, alpha)))
    f = int(np.count_nonzero(_face_in_complex(spec.triangles, alpha)))
    t = int(np.count_nonzero(alpha > spec.tetrahedra.rho))
    return _n_vertices(spec) - e + f - t


def volume(shape: AlphaShape) -> float:
    """Volume of the union of the shape's tetrahedra (one masked sum over existing arrays)."""
    spec = shape.spectrum
    inside = classify_tetrahedra(spec.tetrahedra.rho, shape.alpha) == State.INTERIOR
    return float(spec.tetra_volumes[inside].sum())


def betti(shape: AlphaShape) -> tuple[int, int, int]:
    """(b0, b1, b2) of the alpha-complex at the shape's alpha; b1 from the Euler characteristic."""
    b = betti_curve(shape.spectrum, np.array([shape.alpha]))[0]
    return int(b[0]), int(b[1]), int(b[2])


def euler_characteristic(shape: AlphaShape) -> int:
    """V - E + F - T of the alpha-complex at the shape's alpha."""
    return int(euler_curve(shape.spectrum, np.array([shape.alpha]))[0])


def components(shape: AlphaShape) -> NDArray[np.int64]:
    """Label per input point: 0 = largest component, -1 = isolated (R's convention, 0-based)."""
    spec = shape.spectrum
    count, lab = _vertex_labels(spec, shape.alpha)
    sizes = np.bincount(lab, minlength=count)
    per_input = lab[spec._unique_of_input].astype(np.int64)
    real = sizes[per_input] > 1  # in a component of two or more: has an edge
    if not real.any():
        out = np.full(spec.n_points, -1, dtype=np.int64)
        out.setflags(write=False)
        return out
    per_input[~real] = -1
    n_in = np.bincount(per_input[real], minlength=count)  # input points per component
    first = np.full(count, spec.n_points, dtype=np.int64)
    np.minimum.at(first, per_input[real], np.flatnonzero(real))
    used = np.flatnonzero(n_in)
    order = used[np.lexsort((first[used], -n_in[used]))]
    relabel = np.full(count, -1, dtype=np.int64)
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
    _, lab = _connected(n, tt[link, 0], tt[link, 1])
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


def _triangle_normals(spec: AlphaSpectrum, rows: NDArray[np.int64] | None = None
                      ) -> NDArray[np.float64]:
    """(b - a) x (c - a) for the ascending vertex order of triangles ``rows`` (all when None):
    length = twice the area. Not cached: a shape needs only its own few rows."""
    tri = spec.triangles.vertices if rows is None else np.take(spec.triangles.vertices, rows,
                                                               axis=0)
    v = np.take(spec._unique_of_input, tri)
    c = spec._centred
    # np.take and the row-wise cross: 2.4x and 1.6x faster than fancy indexing and np.cross
    # on 2e5 rows (measured), the same float operations, so the same bits.
    a = np.take(c, v[:, 0], axis=0)
    return cross(np.take(c, v[:, 1], axis=0) - a, np.take(c, v[:, 2], axis=0) - a)


def triangle_areas(spec: AlphaSpectrum, rows: NDArray[np.int64] | None = None
                   ) -> NDArray[np.float64]:
    """Area of the triangles ``rows`` of the spectrum (all when None), shape (len(rows),)."""
    return 0.5 * np.linalg.norm(_triangle_normals(spec, rows), axis=1)


def _cached_areas(spec: AlphaSpectrum, rows: NDArray[np.int64]) -> NDArray[np.float64]:
    """Areas of triangles ``rows``, each computed the first time some alpha asks for it and
    kept (8 F bytes; NaN = not computed yet): a sheet of 2e6 singular triangles (1e6 points
    on a sphere) is then one gather at the next alpha instead of 2e6 cross products."""
    store = _cache(spec, "tri_area", lambda: np.full(len(spec.triangles), np.nan))
    areas = np.take(store, rows)
    missing = np.isnan(areas)
    if missing.any():
        todo = rows[missing]
        areas[missing] = store[todo] = triangle_areas(spec, todo)
    return areas


def triangle_area(shape: AlphaShape, state: State) -> float:
    """Total area of the triangles in ``state``: areas of those rows only, in table order."""
    rows = np.flatnonzero(shape.triangles.state == state)
    return float(_cached_areas(shape.spectrum, rows).sum())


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
                               spec.tetrahedra.rho,
                               oriented=cells_oriented(getattr(spec, "backend", "")))


def surface_normals(shape: AlphaShape) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """(normals, centers) of the regular triangles, in table order; normal length = area."""
    spec = shape.spectrum
    rows = np.flatnonzero(shape.triangles.state == State.REGULAR)
    nrm = 0.5 * _triangle_normals(spec, rows)
    nrm[outward_flip(shape, rows)] *= -1.0
    centers = spec.points[spec.triangles.vertices[rows]].mean(axis=1)
    return nrm, centers


# ---------------------------------------------------------------------- curves
def _sorted(spec: AlphaSpectrum, name: str, values: Callable[[], NDArray[np.float64]]
            ) -> NDArray[np.float64]:
    return _cache(spec, "sorted_" + name, lambda: np.sort(values()))


def _sorted_entry_alpha(spec: AlphaSpectrum, which: str) -> NDArray[np.float64]:
    """Entry alphas of ``"tetrahedra"``, ``"triangles"`` or ``"edges"``, sorted (cached)."""
    table = getattr(spec, which)
    return _sorted(spec, "entry_alpha_" + which,
                   lambda: table.rho if which == "tetrahedra" else table.low)


def _count_entered(sorted_vals: NDArray[np.float64], alphas: NDArray[np.float64]
                   ) -> NDArray[np.int64]:
    """How many entry alphas are < each alpha (strict, as the classification)."""
    return np.searchsorted(sorted_vals, alphas, side="left").astype(np.int64)


def _direct(spec: AlphaSpectrum, alphas: NDArray[np.float64], forest: str) -> bool:
    """Alpha by alpha (few alphas, forest not built yet) rather than through the forest."""
    store = spec.__dict__.get("_measure_cache", {})
    return len(alphas) <= DIRECT_MAX_ALPHAS and forest not in store


def volume_curve(spec: AlphaSpectrum, alphas: NDArray[np.float64]) -> NDArray[np.float64]:
    """Volume at every alpha: tetrahedra sorted by radius, cumulative volume."""
    def make() -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        order = argsort_weights(spec.tetrahedra.rho)
        return spec.tetrahedra.rho[order], np.r_[0.0, np.cumsum(spec.tetra_volumes[order])]
    rho, cum = _cache(spec, "volume_curve", make)
    return cum[_count_entered(rho, alphas)]


def _vertex_forest(spec: AlphaSpectrum
                   ) -> tuple[NDArray[np.float64], NDArray[np.integer], NDArray[np.integer]]:
    """A minimum spanning forest of the 1-skeleton by entry alpha, links sorted: the alphas at
    which two components of the complex merge, and which unique points each link joins."""
    def make() -> tuple[NDArray[np.float64], NDArray[np.integer], NDArray[np.integer]]:
        return _spanning_forest(_n_unique(spec), _unique_edges(spec), spec.edges.low)
    return _cache(spec, "msf_vertex", make)


def _msf_vertex(spec: AlphaSpectrum) -> NDArray[np.float64]:
    return _vertex_forest(spec)[0]


def _b0(spec: AlphaSpectrum, alphas: NDArray[np.float64]) -> NDArray[np.int64]:
    if _direct(spec, alphas, "msf_vertex"):
        return np.array([_b0_at(spec, float(a)) for a in alphas], dtype=np.int64)
    return _n_vertices(spec) - _count_entered(_msf_vertex(spec), alphas)


def components_curve(spec: AlphaSpectrum, alphas: NDArray[np.float64]) -> NDArray[np.int64]:
    """Components (isolated points not counted) at every alpha."""
    if _direct(spec, alphas, "msf_vertex"):
        return np.array([_n_components_at(spec, float(a)) for a in alphas], dtype=np.int64)
    vmu = _sorted(spec, "vertex_mu", lambda: _unique_vertex_mu(spec))
    isolated = len(vmu) - _count_entered(vmu, alphas)
    return _b0(spec, alphas) - isolated


def _unique_vertex_mu(spec: AlphaSpectrum) -> NDArray[np.float64]:
    mu = np.full(_n_unique(spec), np.inf)
    mu[spec._unique_of_input] = spec.vertices.mu
    return mu[_present_vertices(spec)]


def _msf_complement(spec: AlphaSpectrum) -> NDArray[np.float64]:
    """Entry alphas of the links of a *maximum* spanning forest of the complement's dual
    graph (cells and the outside, linked through triangles): the alphas at which a cavity
    closes, read downward."""
    def make() -> NDArray[np.float64]:
        tt = spec.triangles.tetrahedra
        low = spec.triangles.low
        n_tet = len(spec.tetrahedra)
        # The kernel takes the table as it is: a hull triangle's -1 is the outside (node
        # n_tet), and parallel links to it need no pruning in a union-find.
        got = weighted_forest(n_tet + 1, tt, low, descending=True)
        if got is not None:
            return got[0][::-1]
        inner = tt[:, 1] >= 0
        # A cell with several hull faces has parallel links to the outside: keep the one that
        # leaves the complex last (the only one a maximum forest can use).
        hull_cell, hull_low = _best_per_node(tt[~inner, 0], low[~inner], largest=True)
        a = np.r_[tt[inner, 0], hull_cell]
        b = np.r_[tt[inner, 1], np.full(len(hull_cell), n_tet, dtype=tt.dtype)]
        return _forest_weights(n_tet + 1, np.column_stack((a, b)), np.r_[low[inner], hull_low],
                               descending=True)
    return _cache(spec, "msf_complement", make)


def _b2(spec: AlphaSpectrum, alphas: NDArray[np.float64]) -> NDArray[np.int64]:
    """Cavities: components of the complement (Alexander duality) minus the outside."""
    if _direct(spec, alphas, "msf_complement"):
        return np.array([_b2_at(spec, float(a)) for a in alphas], dtype=np.int64)
    forest = _msf_complement(spec)
    rho = _sorted_entry_alpha(spec, "tetrahedra")
    out_tets = len(rho) - _count_entered(rho, alphas)  # rho >= alpha: not in the shape
    out_links = len(forest) - _count_entered(forest, alphas)  # entry >= alpha
    return out_tets + 1 - out_links - 1


def euler_curve(spec: AlphaSpectrum, alphas: NDArray[np.float64]) -> NDArray[np.int64]:
    """V - E + F - T of the complex at every alpha."""
    if len(alphas) <= DIRECT_MAX_ALPHAS and "sorted_entry_alpha_triangles" not in \
            spec.__dict__.get("_measure_cache", {}):
        return np.array([_euler_at(spec, float(a)) for a in alphas], dtype=np.int64)
    e = _count_entered(_sorted_entry_alpha(spec, "edges"), alphas)
    f = _count_entered(_sorted_entry_alpha(spec, "triangles"), alphas)
    t = _count_entered(_sorted_entry_alpha(spec, "tetrahedra"), alphas)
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


def _solid_above(spec: AlphaSpectrum, floor: float
                 ) -> tuple[int, int, NDArray[np.float64]]:
    """Solid components for alphas just above ``floor`` and up, without a forest over all
    cells: (cells with rho <= floor, their solid components, sorted weights of a minimum
    spanning forest of the rest, the components at ``floor`` contracted to nodes).

    A link between adjacent cells exists from ``max(rho_a, rho_b)``; the links up to
    ``floor`` are contracted by one connected-components pass, and Kruskal runs only on the
    links above ``floor`` (few: ``floor`` is where the last point joins the solid).
    """
    rho = spec.tetrahedra.rho
    tt = spec.triangles.tetrahedra
    n_tet = len(rho)
    n_cells = int(np.count_nonzero(rho <= floor))
    got = solid_forest(n_tet, tt, rho, floor)
    if got is not None:  # the kernel: one pass over the table, no masked copies
        count, forest = got
        return n_cells, count - (n_tet - n_cells), forest
    inner = tt[:, 1] >= 0
    a, b = tt[inner, 0], tt[inner, 1]
    w = np.maximum(rho[a], rho[b])
    early = w <= floor
    count, lab = _connected(n_tet, a[early], b[early])
    base = count - (n_tet - n_cells)  # cells with rho > floor are nodes of their own
    late = ~early
    la, lb, wl = lab[a[late]], lab[b[late]], w[late]
    keep = la != lb
    la, lb, wl = la[keep], lb[keep], wl[keep]
    lo, hi = np.minimum(la, lb).astype(np.int64), np.maximum(la, lb).astype(np.int64)
    # Contraction leaves parallel links: keep the lightest of each pair.
    order = np.lexsort((wl, hi, lo))
    lo, hi, wl = lo[order], hi[order], wl[order]
    first = np.ones(len(lo), dtype=bool)
    first[1:] = (lo[1:] != lo[:-1]) | (hi[1:] != hi[:-1])
    forest = _forest_weights(count, np.column_stack((lo[first], hi[first])), wl[first])
    return n_cells, base, forest


def optimal_alpha(spec: AlphaSpectrum, n_components: int = 1) -> float:
    """Smallest float alpha with every point in a tetrahedron of the shape and at most
    ``n_components`` solid components (cells connected through shared triangles)."""
    if n_components < 1:
        raise ValueError(f"n_components must be >= 1, got {n_components}")
    floor = float(solid_entry_alpha(spec)[_present_vertices(spec)].max())
    n_floor, base, forest = _cache(spec, "solid_above_floor", lambda: _solid_above(spec, floor))
    rho = _sorted_entry_alpha(spec, "tetrahedra")
    cand = np.unique(rho[np.searchsorted(rho, floor, side="left"):])
    # Just above candidate c: cells with rho <= c, forest links with weight <= c.
    n_cells = np.searchsorted(rho, cand, side="right")
    n_links = np.searchsorted(forest, cand, side="right")
    n_solid = base + (n_cells - n_floor) - n_links
    ok = np.flatnonzero(n_solid <= n_components)
    if not len(ok):
        return float(np.nextafter(cand[-1], np.inf))
    return float(np.nextafter(cand[ok[0]], np.inf))
