"""
CGAL kernel of alphashape3d_plugins: the 3D Delaunay triangulation and the Edelsbrunner-Muecke alpha spectrum tables in one call.
"""

from typing import Annotated, overload

import numpy
from numpy.typing import NDArray


def spectrum(points: Annotated[NDArray[numpy.float64], dict(shape=(None, 3), order='C', device='cpu', writable=False)], *, parallel: bool | None = None, timings: bool = False, wide: bool = False) -> dict:
    """
    Delaunay tables and alpha intervals of the points.

    Parameters
    ----------
    points : ndarray of float64, shape (n, 3), C-contiguous
        n >= 4 finite points, free of exact duplicates, not all coplanar. The triangulation is
        decided exactly on these coordinates (pass the user's own points, not a rounded
        transform of them); radii are computed locally (on differences to a vertex of each
        simplex), so a translated cloud gets the same radii.
    parallel : bool or None, keyword-only
        True: CGAL's parallel (TBB) insertion and threaded table passes; False: one thread.
        None (auto): threaded tables from ``version()["parallel_tables_threshold"]`` points,
        sequential insertion (the parallel one loses when other processes load the machine).
        The tables are the same either way (up to row order and the rounding of radii
        computed from another first vertex). Ignored when built without TBB.
    timings : bool, keyword-only
        Add a ``"timings"`` dict (seconds per phase, exact-predicate fallbacks).
    wide : bool, keyword-only
        int64 index columns even where int32 would do (the tests compare both).

    Returns
    -------
    dict of ndarray
        Index columns (``tetra_vertices``, ``tetra_neighbors``, ``triangle_vertices``,
        ``triangle_tetra``, ``triangle_opposite``, ``edge_vertices``) are int32 when every count
        (n, T, F, E) is at most 2**31 - 1 and ``wide`` is False, else int64 (all the same dtype).
        ``tetra_vertices`` (T, 4) positively oriented, ``tetra_neighbors`` (T, 4)
        (face opposite vertex i, -1 on the hull), ``tetra_rho`` (T,), ``tetra_volume`` (T,)
        (``|det(p1 - p0, p2 - p0, p3 - p0)| / 6`` in double from the cell's local coordinates); ``triangle_vertices``
        (F, 3) sorted rows, ``triangle_tetra`` (F, 2), ``triangle_opposite`` (F, 2) (-1 on the
        hull), ``triangle_on_hull``, ``triangle_attached`` (F,) bool, ``triangle_rho``,
        ``triangle_mu``, ``triangle_Mu`` (F,); ``edge_vertices`` (E, 2) sorted rows,
        ``edge_on_hull``, ``edge_attached``, ``edge_rho``, ``edge_mu``, ``edge_Mu`` (E,);
        ``vertex_on_hull``, ``vertex_mu``, ``vertex_Mu`` (n,). rho: circumradius (edges: half
        length); mu, Mu: the ends of the interval where the simplex is on the boundary.
        Indices are rows of ``points``. The arrays own C++ buffers (no copies).

    Notes
    -----
    Releases the GIL while it works; checks for signals (Ctrl-C) about every 0.2 s of the
    insertion and between the table passes (raising KeyboardInterrupt). Radii in double from
    coordinates local to the simplex (slivers and needles again in long double or exactly); ``attached`` decided exactly
    (CGAL's side_of_bounded_sphere behind a floating-point filter).

    Raises
    ------
    ValueError
        Fewer than 4 points, non-finite coordinates, duplicates, or all points coplanar.
    """

@overload
def locate(points: Annotated[NDArray[numpy.float64], dict(shape=(None, 3), order='C', device='cpu', writable=False)], tetra_vertices: Annotated[NDArray[numpy.int64], dict(shape=(None, 4), order='C', device='cpu', writable=False)], tetra_neighbors: Annotated[NDArray[numpy.int64], dict(shape=(None, 4), order='C', device='cpu', writable=False)], queries: Annotated[NDArray[numpy.float64], dict(shape=(None, 3), order='C', device='cpu', writable=False)], start: Annotated[NDArray[numpy.int64], dict(shape=(None,), order='C', device='cpu', writable=False)] | None = None, *, parallel: bool | None = None) -> NDArray[numpy.int64]:
    """
    Row of a tetrahedron containing each query (closed cells), -1 outside the hull.

    A visibility walk with CGAL's exact orientation predicate. Without ``start`` the queries are
    sorted along a Morton curve and each walk starts from the previous query's cell (blocks of
    that order on TBB threads); with ``start`` (m,) int64, query i walks from ``start[i]``.

    Parameters
    ----------
    points : ndarray of float64, shape (n, 3), C-contiguous
        The coordinates the tables index (rows of ``tetra_vertices``).
    tetra_vertices, tetra_neighbors : ndarray of int64 or int32, shape (T, 4), C-contiguous
        Positively oriented cells and their neighbours (face opposite vertex i, -1 on the hull),
        as ``spectrum`` returns them (one dtype for both).
    queries : ndarray of float64, shape (m, 3), C-contiguous
    start : ndarray of int64, shape (m,), optional
    parallel : bool or None, keyword-only
        None: threads from ``version()["parallel_tables_threshold"]`` queries.

    Returns
    -------
    ndarray of int64, shape (m,)
        A query on a face, edge or vertex gets one of the cells around it.

    Notes
    -----
    Releases the GIL; reads the inputs in place. Queries outside the points' bounding box are
    outside without a walk. On tables that are not a Delaunay triangulation a walk that does
    not end within T steps falls back to testing every cell.

    Raises
    ------
    ValueError
        Mismatched lengths, a start outside [0, T), non-finite queries, or tables that are not
        consistent (a vertex or neighbour index out of range).
    """

@overload
def locate(points: Annotated[NDArray[numpy.float64], dict(shape=(None, 3), order='C', device='cpu', writable=False)], tetra_vertices: Annotated[NDArray[numpy.int32], dict(shape=(None, 4), order='C', device='cpu', writable=False)], tetra_neighbors: Annotated[NDArray[numpy.int32], dict(shape=(None, 4), order='C', device='cpu', writable=False)], queries: Annotated[NDArray[numpy.float64], dict(shape=(None, 3), order='C', device='cpu', writable=False)], start: Annotated[NDArray[numpy.int64], dict(shape=(None,), order='C', device='cpu', writable=False)] | None = None, *, parallel: bool | None = None) -> NDArray[numpy.int64]: ...

@overload
def locate_simplex(points: Annotated[NDArray[numpy.float64], dict(shape=(None, 3), order='C', device='cpu', writable=False)], tetra_vertices: Annotated[NDArray[numpy.int64], dict(shape=(None, 4), order='C', device='cpu', writable=False)], tetra_neighbors: Annotated[NDArray[numpy.int64], dict(shape=(None, 4), order='C', device='cpu', writable=False)], queries: Annotated[NDArray[numpy.float64], dict(shape=(None, 3), order='C', device='cpu', writable=False)], *, parallel: bool | None = None) -> tuple[NDArray[numpy.int64], NDArray[numpy.int8], NDArray[numpy.int8], NDArray[numpy.int8]]:
    """
    Where each query lies, as CGAL's ``locate``: (cell, type, li, lj).

    ``cell`` (m,) int64: a cell containing the query, -1 outside the hull; ``type`` (m,) int8:
    0 VERTEX, 1 EDGE, 2 FACET, 3 CELL, 4 OUTSIDE_CONVEX_HULL (CGAL's Locate_type numbering);
    ``li``, ``lj`` (m,) int8: local vertex indices in ``cell`` (vertex: li; edge: li, lj;
    facet: li = the vertex opposite the facet; -1 otherwise). Arguments as ``locate``.
    """

@overload
def locate_simplex(points: Annotated[NDArray[numpy.float64], dict(shape=(None, 3), order='C', device='cpu', writable=False)], tetra_vertices: Annotated[NDArray[numpy.int32], dict(shape=(None, 4), order='C', device='cpu', writable=False)], tetra_neighbors: Annotated[NDArray[numpy.int32], dict(shape=(None, 4), order='C', device='cpu', writable=False)], queries: Annotated[NDArray[numpy.float64], dict(shape=(None, 3), order='C', device='cpu', writable=False)], *, parallel: bool | None = None) -> tuple[NDArray[numpy.int64], NDArray[numpy.int8], NDArray[numpy.int8], NDArray[numpy.int8]]: ...

@overload
def contains(points: Annotated[NDArray[numpy.float64], dict(shape=(None, 3), order='C', device='cpu', writable=False)], tetra_vertices: Annotated[NDArray[numpy.int64], dict(shape=(None, 4), order='C', device='cpu', writable=False)], tetra_neighbors: Annotated[NDArray[numpy.int64], dict(shape=(None, 4), order='C', device='cpu', writable=False)], cell_inside: Annotated[NDArray[numpy.bool_], dict(shape=(None,), order='C', device='cpu', writable=False)], queries: Annotated[NDArray[numpy.float64], dict(shape=(None, 3), order='C', device='cpu', writable=False)], *, parallel: bool | None = None) -> NDArray[numpy.bool_]:
    """
    Exact membership in the closed union of the cells where ``cell_inside`` is True.

    ``cell_inside`` (T,) bool, C-contiguous (e.g. ``state == INTERIOR`` at one alpha); other
    arguments as ``locate``. A query on a face, edge or vertex of the solid is inside: the query
    is located exactly (``locate_simplex``) and is inside iff some cell incident to its simplex is
    marked (the two cells of a facet, the ring of cells around an edge, every cell of a vertex).
    Returns (m,) bool. Releases the GIL; reads the inputs in place.

    Raises
    ------
    ValueError
        Mismatched lengths, non-finite queries, or inconsistent tables.
    """

@overload
def contains(points: Annotated[NDArray[numpy.float64], dict(shape=(None, 3), order='C', device='cpu', writable=False)], tetra_vertices: Annotated[NDArray[numpy.int32], dict(shape=(None, 4), order='C', device='cpu', writable=False)], tetra_neighbors: Annotated[NDArray[numpy.int32], dict(shape=(None, 4), order='C', device='cpu', writable=False)], cell_inside: Annotated[NDArray[numpy.bool_], dict(shape=(None,), order='C', device='cpu', writable=False)], queries: Annotated[NDArray[numpy.float64], dict(shape=(None, 3), order='C', device='cpu', writable=False)], *, parallel: bool | None = None) -> NDArray[numpy.bool_]: ...

def version() -> dict:
    """
    dict: CGAL version, whether TBB is used, and the thresholds of parallel=None.
    """

@overload
def label_components(n_nodes: int, a: Annotated[NDArray[numpy.int64], dict(shape=(None,), order='C', device='cpu', writable=False)], b: Annotated[NDArray[numpy.int64], dict(shape=(None,), order='C', device='cpu', writable=False)], *, roots: bool = False) -> tuple:
    """
    Connected components of the undirected graph on ``n_nodes`` nodes
    with links ``a[i] -- b[i]`` (1-D, C-contiguous, both int32 or both int64), by union-find.

    Returns ``(count, labels, roots)``: labels (n_nodes,) int32, the components ranked by their
    smallest node (the labels of ``scipy.sparse.csgraph.connected_components``); roots (n_nodes,)
    int32, the smallest node of each node's component, when ``roots=True``, else None. Releases
    the GIL.

    Raises
    ------
    ValueError
        A link with an end outside [0, n_nodes), mismatched lengths, n_nodes >= 2**31 - 1.
    """

@overload
def label_components(n_nodes: int, a: Annotated[NDArray[numpy.int32], dict(shape=(None,), order='C', device='cpu', writable=False)], b: Annotated[NDArray[numpy.int32], dict(shape=(None,), order='C', device='cpu', writable=False)], *, roots: bool = False) -> tuple: ...

@overload
def spanning_forest(n_nodes: int, a: Annotated[NDArray[numpy.int64], dict(shape=(None,), order='C', device='cpu', writable=False)], b: Annotated[NDArray[numpy.int64], dict(shape=(None,), order='C', device='cpu', writable=False)], order: Annotated[NDArray[numpy.int64], dict(shape=(None,), order='C', device='cpu', writable=False)]) -> NDArray[numpy.bool_]:
    """
    Kruskal's spanning forest: the links ``a[i] -- b[i]`` taken in
    the sequence ``order`` (int64, a permutation of the link indices, e.g. an argsort by weight),
    each kept when it joins two components. Returns keep (m,) bool, indexed like ``a``: a minimum
    spanning forest for weights that ``order`` sorts ascending. Releases the GIL.

    Raises
    ------
    ValueError
        Mismatched lengths, an order entry or link end out of range, n_nodes >= 2**31 - 1.
    """

@overload
def spanning_forest(n_nodes: int, a: Annotated[NDArray[numpy.int32], dict(shape=(None,), order='C', device='cpu', writable=False)], b: Annotated[NDArray[numpy.int32], dict(shape=(None,), order='C', device='cpu', writable=False)], order: Annotated[NDArray[numpy.int64], dict(shape=(None,), order='C', device='cpu', writable=False)]) -> NDArray[numpy.bool_]: ...

@overload
def edge_order(n_vertices: int, src: Annotated[NDArray[numpy.int64], dict(shape=(None,), order='C', device='cpu', writable=False)], dst: Annotated[NDArray[numpy.int64], dict(shape=(None,), order='C', device='cpu', writable=False)]) -> NDArray[numpy.int64]:
    """
    The half-edges ``src[h] -> dst[h]`` grouped by undirected edge: the permutation
    that sorts the keys ``(min(src, dst), max(src, dst))`` stably, i.e. numpy's
    ``argsort(min * n_vertices + max, kind="stable")``, by a counting sort (int64, (m,)).
    Releases the GIL.

    Raises
    ------
    ValueError
        A vertex outside [0, n_vertices), mismatched lengths.
    """

@overload
def edge_order(n_vertices: int, src: Annotated[NDArray[numpy.int32], dict(shape=(None,), order='C', device='cpu', writable=False)], dst: Annotated[NDArray[numpy.int32], dict(shape=(None,), order='C', device='cpu', writable=False)]) -> NDArray[numpy.int64]: ...
