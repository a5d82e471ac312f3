"""Shared triangulation geometry: the :class:`Triangulation` record and exact-index helpers.

The qhull triangulation and its tie-break live in :mod:`alphashape3d_plugins.backends.scipy`;
this module keeps what several layers use (the scipy backend, ``AlphaSpectrum.from_tetrahedra``,
``measures``, ``open3d_ext``): signed volumes, flat cells, cell adjacency, and the connected
components of any graph given as links (:func:`label_components`: the kernel's union-find,
scipy.sparse only as the fallback, imported on use). It imports no scipy at import time.

How degenerate input is triangulated (the tie-break) is written down once, in
:mod:`alphashape3d_plugins.backends.scipy`.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from . import tables
from ._geometry import cross, dot
from .tolerances import TOL
from .util.arrays import kernel_indices, pair_key

__all__ = ["Triangulation", "signed_volumes6", "flat_cells", "cell_quality", "orient_cells",
           "orientation_conflicts",
           "pinched_edges", "cell_neighbors", "FACE",
           "label_components", "label_complex", "weighted_forest",
           "solid_forest", "min_per_node", "classify_faces", "edge_order", "argsort_weights"]

log = logging.getLogger(__name__)

#: |det| below this times the product of the three edge lengths at vertex 0 means "flat".
FLAT_TOL = TOL.flat
#: A cell's determinant sign is its orientation only above this quality (see orient_cells).
ORIENT_TRUST = TOL.orient_trust


@dataclass(frozen=True)
class Triangulation:
    """A 3D Delaunay tetrahedralization of unique points.

    Attributes
    ----------
    tetrahedra : ndarray of int64, shape (T, 4)
        Vertex indices of every cell, consistently oriented (:func:`orient_cells`): two cells
        sharing a face induce opposite orders on it, and ``det(p1-p0, p2-p0, p3-p0) > 0``
        for every cell whose volume is not within rounding of zero (a cell that qhull's
        float64 triangulation folds over, or a flat one, may have ``det <= 0``).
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
    # np.take: the same rows as fancy indexing (so the same bits), without its overhead.
    a = np.take(points, tets[:, 0], axis=0)
    return dot(cross(np.take(points, tets[:, 1], axis=0) - a,
                     np.take(points, tets[:, 2], axis=0) - a),
               np.take(points, tets[:, 3], axis=0) - a)


def _edge_scale(points: NDArray[np.float64], tets: NDArray[np.int64]) -> NDArray[np.float64]:
    """``|u| |v| |w|`` of every cell (its edge vectors at vertex 0)."""
    a = points[tets[:, 0]]
    scale2 = np.ones(len(tets))
    for k in (1, 2, 3):
        d = points[tets[:, k]] - a
        scale2 *= dot(d, d)
    return np.sqrt(scale2)


def flat_cells(points: NDArray[np.float64], tets: NDArray[np.int64],
               det6: NDArray[np.float64] | None = None) -> NDArray[np.bool_]:
    """True for cells whose volume is zero to rounding (scale-free test)."""
    if det6 is None:
        det6 = signed_volumes6(points, tets)
    return np.abs(det6) <= FLAT_TOL * _edge_scale(points, tets)


def cell_quality(points: NDArray[np.float64], tets: NDArray[np.int64],
                 det6: NDArray[np.float64] | None = None) -> NDArray[np.float64]:
    """``|det(u, v, w)| / (|u| |v| |w|)`` of every cell (edge vectors at vertex 0): 1 for
    three orthogonal edges, 0 for a flat cell (0 also for a cell with a repeated point)."""
    if det6 is None:
        det6 = signed_volumes6(points, tets)
    with np.errstate(divide="ignore", invalid="ignore"):
        q = np.abs(det6) / _edge_scale(points, tets)
    return np.where(np.isfinite(q), q, 0.0)


def _inversions_odd(rows: NDArray[np.integer]) -> NDArray[np.bool_]:
    """True where the rows of ``rows`` (k, c) have an odd number of inversions (pairs
    ``i < j`` with ``rows[:, i] > rows[:, j]``): the parity of the permutation that sorts
    them. Any integer dtype; column compares, no copies of the rows."""
    c = rows.shape[1]
    odd = np.zeros(len(rows), dtype=bool)
    for i in range(c):
        for j in range(i + 1, c):
            odd ^= rows[:, i] > rows[:, j]
    return odd


def _odd(cells: NDArray[np.int64], seq: NDArray[np.int64]) -> NDArray[np.bool_]:
    """True where the rows of ``seq`` (k, 4) are odd permutations of the rows of ``cells``
    (each row of ``seq`` holds the same four distinct vertices as its cell's): the two rows'
    sorting permutations differ in parity."""
    return _inversions_odd(seq) ^ _inversions_odd(cells)


def _mismatch(cells: NDArray[np.int64], a: NDArray[np.int64], j: NDArray[np.int64],
           b: NDArray[np.int64]) -> NDArray[np.bool_]:
    """For cells ``b = neighbors[a, j]`` (sharing the face of ``a`` opposite its column
    ``j``): True where the two rows are *not* consistently oriented, i.e. they induce the same
    order on the shared face (one of them must swap two vertices). Exact: integers only.

    Consistent means: ``a``'s row with its vertex ``j`` replaced by ``b``'s vertex off the
    face is an odd permutation of ``b``'s row.
    """
    ra, rb = cells[a], cells[b]
    other = rb.sum(axis=1) - (ra.sum(axis=1) - ra[np.arange(len(a)), j])  # b's vertex off it
    seq = ra.copy()
    seq[np.arange(len(a)), j] = other
    return ~_odd(rb, seq)


def _spread(cells: NDArray[np.int64], neighbors: NDArray[np.int64], par: NDArray[np.int8],
            frontier: NDArray[np.int64]) -> None:
    """Breadth-first from the cells ``frontier`` (known ``par``): every cell reached across
    shared faces through cells of unknown parity (-1) takes the parity consistent with the
    cell it was reached from. In place; work in proportion to the cells reached."""
    while len(frontier):
        nb = neighbors[frontier]
        f, j = np.nonzero((nb >= 0) & (par[np.maximum(nb, 0)] < 0))
        if not len(f):
            return
        b, first = np.unique(nb[f, j], return_index=True)
        a, j = frontier[f[first]], j[first]
        par[b] = par[a] ^ _mismatch(cells, a, j, b)
        frontier = b


def _disagreements(cells: NDArray[np.int64], neighbors: NDArray[np.int64],
                   par: NDArray[np.int8], at: NDArray[np.int64]) -> int:
    """Faces of the cells ``at`` whose two cells' parities do not make them consistent."""
    nb = neighbors[at]
    f, j = np.nonzero(nb >= 0)
    a, b = at[f], nb[f, j]
    return int(np.count_nonzero(par[b] != (par[a] ^ _mismatch(cells, a, j, b))))


def _orientation_parity(cells: NDArray[np.int64], neighbors: NDArray[np.int64],
                        det6: NDArray[np.float64], quality: NDArray[np.float64],
                        trust: float) -> tuple[NDArray[np.int8], int]:
    """(parity of every row: 1 where it must swap two vertices, faces that disagree)."""
    par = np.where(quality > trust, (det6 < 0).astype(np.int8), np.int8(-1)).astype(np.int8)
    loose = np.flatnonzero(par < 0)
    if not len(loose):
        return par, 0
    nb = neighbors[loose]
    seeds = np.unique(nb[(nb >= 0) & (par[np.maximum(nb, 0)] >= 0)])
    _spread(cells, neighbors, par, seeds)
    while (par[loose] < 0).any():  # cells not reached: anchor the best of them, spread again
        left = loose[par[loose] < 0]
        best = left[np.argmax(quality[left])]
        par[best] = det6[best] < 0
        _spread(cells, neighbors, par, np.array([best]))
    return par, _disagreements(cells, neighbors, par, loose)


def orientation_conflicts(points: NDArray[np.float64], cells: NDArray[np.int64],
                          neighbors: NDArray[np.int64],
                          det6: NDArray[np.float64] | None = None) -> int:
    """Faces across which two cells' reliable determinant signs (quality above
    ``TOL.orient_trust``) cannot both hold in one consistent orientation: 0 for a valid
    triangulation; more where qhull's folds over by a whole cell (that cell then overlaps its
    neighbours, and volumes summed over cells count the overlap). What :func:`orient_cells`
    warns about; the scipy backend re-triangulates with the tie-break when it is not 0."""
    cells = np.asarray(cells, dtype=np.int64)
    if not len(cells):
        return 0
    if det6 is None:
        det6 = signed_volumes6(points, cells)
    quality = cell_quality(points, cells, det6)
    return _orientation_parity(cells, np.asarray(neighbors, dtype=np.int64), det6, quality,
                               ORIENT_TRUST)[1]


def orient_cells(points: NDArray[np.float64], cells: NDArray[np.int64],
                 neighbors: NDArray[np.int64], det6: NDArray[np.float64] | None = None
                 ) -> tuple[NDArray[np.int64], NDArray[np.int64], int]:
    """The cells' rows (and neighbour columns) in one consistent orientation.

    A cell whose quality (:func:`cell_quality`) exceeds ``TOL.orient_trust`` is oriented by
    the sign of its determinant. Every other cell takes the orientation consistent with its
    neighbours across shared faces, spread from those cells (a combinatorial fact of the
    triangulation: integers only). This matters for a float64 triangulation (qhull): it is a
    consistent complex, but where it decides nearly degenerate configurations by rounding it
    may fold over, leaving a *reversed* sliver whose determinant is small and reliably of the
    wrong sign (measured on jittered grids: relative volumes up to 2e-12, above the flat
    tolerance ``TOL.flat``), besides flat cells whose sign is noise. Oriented by its sign,
    such a cell would turn every boundary face it bounds the wrong way. Work in proportion
    to the cells below the trust level (a screen over all cells, then breadth-first rounds).

    Parameters
    ----------
    points : ndarray of float64, shape (n, 3)
    cells, neighbors : ndarray of int, shape (T, 4)
        The tetrahedra and the cell across the face opposite each vertex (-1 on the hull).
    det6 : ndarray of float64, shape (T,), optional
        :func:`signed_volumes6` of the cells, when known.

    Returns
    -------
    cells, neighbors : ndarray of int64, shape (T, 4)
        New arrays: vertices 0 and 1 (and neighbours 0 and 1) swapped where needed.
    reversed : int
        Cells above the flat tolerance whose orientation is against their determinant's sign
        (the folds; 0 for an exact triangulation).

    Notes
    -----
    Should the trusted signs themselves disagree across some face (never measured), the
    orientation is spread from the best cell alone, with a warning; a table that is not
    orientable at all keeps its determinant signs, with a warning.
    """
    cells = np.array(cells, dtype=np.int64, copy=True)
    neighbors = np.array(neighbors, dtype=np.int64, copy=True)
    if not len(cells):
        return cells, neighbors, 0
    if det6 is None:
        det6 = signed_volumes6(points, cells)
    quality = cell_quality(points, cells, det6)
    par, bad = _orientation_parity(cells, neighbors, det6, quality, ORIENT_TRUST)
    if bad:
        log.warning("%d faces between cells whose determinant signs disagree: orienting "
                    "every cell from the best-shaped one", bad)
        par, bad = _orientation_parity(cells, neighbors, det6, quality, np.inf)
        if bad:
            log.warning("the cells are not an orientable complex (%d faces): each keeps the "
                        "orientation of its determinant's sign", bad)
            par = (det6 < 0).astype(np.int8)
    swap = par == 1
    cells[swap] = cells[swap][:, [1, 0, 2, 3]]
    neighbors[swap] = neighbors[swap][:, [1, 0, 2, 3]]
    reversed_ = int(np.count_nonzero((swap != (det6 < 0)) & (quality > FLAT_TOL)))
    return cells, neighbors, reversed_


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


#: The six edges of a cell (local vertex pairs), and for each the two local faces (opposite
#: the other two vertices) that hold it.
_EDGES = np.array([[0, 1], [0, 2], [0, 3], [1, 2], [1, 3], [2, 3]])
_EDGE_FACES = np.array([[2, 3], [1, 3], [1, 2], [0, 3], [0, 2], [0, 1]])


def pinched_edges(cells: NDArray[np.int64], neighbors: NDArray[np.int64],
                  near: NDArray[np.int64]
                  ) -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.int64],
                             NDArray[np.int64]]:
    """Edges of the cells ``near`` around which the cells do not form one cycle (or, on the
    hull, one open chain), and the cells around each.

    In a triangulation of a 3-ball the cells around an edge, linked across the triangles
    that hold the edge, are one cycle (one chain on the hull). qhull's triangulated output
    (``Qt``) of merged facets can break that in clusters of flat cells: an edge held by two
    separate cycles of cells (a *pinched* edge, qhull's "dupridge"), which no pairing of the
    boundary faces around it can make a 2-manifold. Work in proportion to the cells that share
    two vertices with the cells ``near`` (one pass over the cells to find them).

    Parameters
    ----------
    cells, neighbors : ndarray of int, shape (T, 4)
    near : ndarray of int, shape (k,)
        The cells whose edges are examined.

    Returns
    -------
    edge : ndarray of int64, shape (m,)
        For every (pinched edge, cell around it) pair, an id of the edge (0, 1, ...).
    cell : ndarray of int64, shape (m,)
        The cell.
    part : ndarray of int64, shape (m,)
        The cycle (or chain) of cells around the edge that the cell is in: an id shared by
        the cells of that cycle only (0, 1, ...).
    ends : ndarray of int64, shape (edges, 2)
        The two vertices of every pinched edge.
    """
    none = np.zeros(0, dtype=np.int64)
    near = np.asarray(near, dtype=np.int64)
    if not len(near):
        return none, none, none, none.reshape(0, 2)
    n = int(cells.max()) + 1
    mark = np.zeros(n, dtype=bool)
    mark[cells[near]] = True
    cand = np.flatnonzero(np.count_nonzero(mark[cells], axis=1) >= 2)
    rows = cells[cand]
    lo = np.minimum(rows[:, _EDGES[:, 0]], rows[:, _EDGES[:, 1]])
    hi = np.maximum(rows[:, _EDGES[:, 0]], rows[:, _EDGES[:, 1]])
    key = pair_key(lo, hi, n)  # (c, 6)
    near_edges = np.sort(cells[near][:, _EDGES].reshape(-1, 2), axis=1)
    wanted = np.unique(pair_key(near_edges[:, 0], near_edges[:, 1], n))
    pos = np.minimum(np.searchsorted(wanted, key), len(wanted) - 1)
    hit = wanted[pos] == key
    ci, e = np.nonzero(hit)  # incidences (candidate cell, local edge)
    eid = pos[ci, e]
    cell = cand[ci]
    # node of every incidence, found by (edge id, cell)
    node_key = eid * np.int64(len(cells)) + cell
    order = np.argsort(node_key)
    sorted_key = node_key[order]
    a_list, b_list = [], []
    for side in (0, 1):
        other = neighbors[cell, _EDGE_FACES[e, side]]
        ok = other >= 0
        k = eid[ok] * np.int64(len(cells)) + other[ok]
        at = np.minimum(np.searchsorted(sorted_key, k), len(sorted_key) - 1)
        found = sorted_key[at] == k
        a_list.append(np.flatnonzero(ok)[found])
        b_list.append(order[at[found]])
    _, lab, _ = label_components(len(cell), np.concatenate(a_list), np.concatenate(b_list))
    pairs = np.unique(np.c_[eid, lab], axis=0)
    eids, count = np.unique(pairs[:, 0], return_counts=True)
    bad = eids[count > 1]
    sel = np.isin(eid, bad)
    part = np.unique(lab[sel], return_inverse=True)[1].reshape(-1)
    ends = np.stack(np.divmod(wanted[bad], n), axis=1).astype(np.int64)
    return (np.searchsorted(bad, eid[sel]).astype(np.int64), cell[sel].astype(np.int64),
            part.astype(np.int64), ends)


def _kernel_graph() -> Any:
    """The compiled kernel if it has ``label_components`` (an older build may not), else
    None."""
    from .backends.cgal import load_kernel  # on use: backends imports this module

    mod = load_kernel()
    return mod if hasattr(mod, "label_components") else None


def _kernel_fn(name: str) -> Any:
    """The kernel's function ``name``, or None when the kernel is not built or predates it
    (every wrapper below then takes its numpy / scipy path)."""
    return getattr(_kernel_graph(), name, None)


def label_components(n_nodes: int, a: NDArray[np.integer], b: NDArray[np.integer], *,
                     roots: bool = False
                     ) -> tuple[int, NDArray[np.int32], NDArray[np.integer] | None]:
    """Connected components of the undirected graph on ``n_nodes`` nodes, links ``a[i] -- b[i]``.

    Parameters
    ----------
    n_nodes : int
    a, b : ndarray of int, shape (m,)
        Link ends in ``[0, n_nodes)`` (repeats and self-links allowed).
    roots : bool
        Also return the smallest node of each node's component.

    Returns
    -------
    count : int
    labels : ndarray of int32, shape (n_nodes,)
        Components ranked by their smallest node: the labels of
        ``scipy.sparse.csgraph.connected_components(directed=False)``, bit for bit.
    roots : ndarray of int, shape (n_nodes,), or None

    Notes
    -----
    The compiled kernel's union-find (one pass over the links, one over the nodes, no sort,
    GIL released) when it is built and ``n_nodes < 2**31 - 1``; else scipy.sparse (a CSR
    matrix and its transpose: about 5x slower at 1e6 nodes, measured).
    """
    k = _kernel_graph()
    if k is not None and n_nodes < 2**31 - 1:
        count, lab, root = k.label_components(int(n_nodes), *kernel_indices(a, b), roots=roots)
        return int(count), lab, root
    from scipy import sparse
    from scipy.sparse import csgraph

    idx = np.int32 if n_nodes < 2**31 - 1 else np.int64
    g = sparse.csr_matrix((np.ones(len(a), dtype=np.int8), (a.astype(idx, copy=False),
                                                            b.astype(idx, copy=False))),
                          shape=(n_nodes, n_nodes))
    count, labels = csgraph.connected_components(g, directed=False)
    if not roots:
        return int(count), labels, None
    first = np.unique(labels, return_index=True)[1]  # labels rank components by smallest node
    return int(count), labels, first[labels]


def label_complex(n_nodes: int, ends: NDArray[np.integer], rho: NDArray[np.float64],
                  mu: NDArray[np.float64], attached: NDArray[np.bool_], alpha: float, *,
                  complement: bool = False) -> tuple[int, NDArray[np.int32]] | None:
    """(count, label per node) of the links ``ends[i, 0] -- ends[i, 1]`` of the simplices in
    the alpha-complex at ``alpha`` (``mu < alpha``, or ``rho < alpha`` when not ``attached``),
    or of those not in it with ``complement``; an end of -1 is node ``n_nodes - 1``. By the
    kernel in one pass over the tables (no mask, no masked copies of the links); None when the
    kernel is not built (or predates ``label_complex``): the caller then masks the links and
    calls :func:`label_components`."""
    f = _kernel_fn("label_complex")
    if f is None or not 0 < n_nodes < 2**31 - 1:
        return None
    count, lab, _ = f(int(n_nodes), _index_table(ends),
                      np.ascontiguousarray(rho, dtype=np.float64),
                      np.ascontiguousarray(mu, dtype=np.float64),
                      np.ascontiguousarray(attached, dtype=np.bool_), float(alpha),
                      complement=complement)
    return int(count), lab


def weighted_forest(n_nodes: int, ends: NDArray[np.integer], w: NDArray[np.float64], *,
                    descending: bool = False
                    ) -> tuple[NDArray[np.float64], NDArray[np.int32], NDArray[np.int32]] | None:
    """Kruskal's minimum (or maximum) spanning forest of the links ``ends[i, 0] -- ends[i, 1]``
    (an end of -1 is node ``n_nodes - 1``; parallel links allowed) weighted by ``w``, by the
    kernel: the links sorted with their ends by a radix sort, taken in the order of
    ``np.argsort(w (or -w), kind="stable")``. Returns ``(weights, a, b)`` of the forest's links
    in the order taken, or None when the kernel is not built (or predates ``weighted_forest``):
    the caller then uses scipy's ``minimum_spanning_tree``."""
    f = _kernel_fn("weighted_forest")
    if f is None or not 0 < n_nodes < 2**31 - 1:
        return None
    fw, fa, fb = f(int(n_nodes), _index_table(ends), np.ascontiguousarray(w, dtype=np.float64),
                   descending=descending)
    return fw, fa, fb


def _index_table(t: NDArray[np.integer]) -> NDArray[np.integer]:
    """An index table as the kernel takes it: int32 or int64, C-contiguous (no copy when it
    is)."""
    if t.dtype not in (np.int32, np.int64):
        t = t.astype(np.int64)
    return np.ascontiguousarray(t)


def solid_forest(n_cells: int, tt: NDArray[np.integer], rho: NDArray[np.float64], floor: float
                 ) -> tuple[int, NDArray[np.float64]] | None:
    """The cells linked through their inner triangles (``tt``: a triangle's two cells, -1 on
    the hull), a link weighted ``max(rho_a, rho_b)``: the links up to ``floor`` contracted,
    then Kruskal on the rest. ``(components after the contraction, the forest's weights
    ascending)`` by the kernel in one pass over the table, or None without it (the caller then
    masks, contracts and sorts in numpy)."""
    f = _kernel_fn("solid_forest")
    if f is None or not 0 < n_cells < 2**31 - 1:
        return None
    count, weights = f(int(n_cells), _index_table(tt), np.ascontiguousarray(rho, dtype=np.float64),
                       float(floor))
    return int(count), weights


def min_per_node(n_nodes: int, cells: NDArray[np.integer], values: NDArray[np.float64]
                 ) -> NDArray[np.float64]:
    """Per node, the smallest ``values[r]`` over the rows ``cells[r, :]`` that hold it (inf for
    a node in no row): the kernel's one pass, else ``np.minimum.at`` per column."""
    f = _kernel_fn("min_per_node")
    if f is not None:
        return np.asarray(f(int(n_nodes), _index_table(cells),
                            np.ascontiguousarray(values, dtype=np.float64)))
    out = np.full(n_nodes, np.inf)
    for col in range(cells.shape[1]):
        np.minimum.at(out, cells[:, col], values)
    return out


def classify_faces(on_hull: NDArray[np.bool_], attached: NDArray[np.bool_],
                   rho: NDArray[np.float64], mu: NDArray[np.float64], Mu: NDArray[np.float64],
                   alpha: float) -> NDArray[np.uint8]:
    """:func:`tables.classify_faces` (the states of triangles or edges at ``alpha``), by the
    kernel's one pass when it is built (the numpy rule takes four masked passes: 0.1-0.2 s of a
    fresh shape's first measure or mesh at 1e6 points), else by numpy."""
    f = _kernel_fn("classify_faces")
    if f is not None:
        c = np.ascontiguousarray
        return np.asarray(f(c(on_hull, dtype=np.bool_), c(attached, dtype=np.bool_),
                            c(rho, dtype=np.float64), c(mu, dtype=np.float64),
                            c(Mu, dtype=np.float64), float(alpha)))
    return tables.classify_faces(on_hull, attached, rho, mu, Mu, alpha)


def edge_order(src: NDArray[np.int64], dst: NDArray[np.int64], n_vertices: int
               ) -> NDArray[np.int64]:
    """The permutation grouping half-edges ``src[h] -> dst[h]`` by undirected edge:
    ``np.argsort(min(src, dst) * n_vertices + max(src, dst), kind="stable")``, by the
    kernel's counting sort when it is built (1.2x faster than numpy's timsort on the 7.5e6
    half-edges of a 1e6-point shape, measured on the loaded machine), else by that argsort."""
    f = _kernel_fn("edge_order")
    if f is not None and len(src):
        try:
            return np.asarray(f(int(n_vertices), np.ascontiguousarray(src, dtype=np.int64),
                                np.ascontiguousarray(dst, dtype=np.int64)))
        except ValueError:
            pass  # a vertex id beyond n_vertices: numpy's keys, as before
    key = pair_key(np.minimum(src, dst), np.maximum(src, dst), max(n_vertices, 1))
    return np.argsort(key, kind="stable")


def argsort_weights(w: NDArray[np.float64], *, descending: bool = False) -> NDArray[np.int64]:
    """The stable argsort of float weights: ``np.argsort(w, kind="stable")``, or of ``-w`` when
    ``descending``, bit for bit (-0.0 equal to 0.0, NaNs last in input order), by the kernel's
    radix sort (on TBB threads) when it is built, else by numpy."""
    f = _kernel_fn("argsort_weights")
    w = np.ascontiguousarray(w, dtype=np.float64)
    if f is not None:
        return np.asarray(f(w, descending=descending))
    return np.argsort(-w if descending else w, kind="stable")

