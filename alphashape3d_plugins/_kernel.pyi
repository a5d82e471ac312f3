"""
CGAL kernel of alphashape3d_plugins: the 3D Delaunay triangulation and the Edelsbrunner-Muecke alpha spectrum tables in one call.
"""

from typing import Annotated, overload

import numpy
from numpy.typing import NDArray


def spectrum(points: Annotated[NDArray[numpy.float64], dict(shape=(None, 3), order='C', device='cpu', writable=False)], *, parallel: bool | None = None, timings: bool = False, wide: bool = False, core: Annotated[NDArray[numpy.bool_], dict(shape=(None,), order='C', device='cpu', writable=False)] | None = None) -> dict:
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
        Add a ``"timings"`` dict (seconds per phase, exact-predicate fallbacks, and
        ``arena_mib``: MiB of the sequential insertion's blocks taken from memory faulted in
        ahead of it, 0 without threaded tables or kept pages; ``arena_kept``: whether that
        memory was the range kept by ``keep_pages``).
    wide : bool, keyword-only
        int64 index columns even where int32 would do (the tests compare both).
    core : ndarray of bool, shape (n,), C-contiguous, optional, keyword-only
        Compute only the simplices with a vertex in ``core`` (a tile's core, for
        ``alphashape3d_plugins.tiled``): their rows are the same bits as without it. Every other
        row is still there (vertices, ``triangle_tetra``, ``triangle_opposite``, ``*_on_hull``,
        ``tetra_neighbors`` as without it), with ``rho``, ``mu``, ``Mu`` = inf, ``attached``
        False and ``tetra_volume`` 0; the vertices outside ``core`` get ``mu`` = ``Mu`` = inf.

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

def keep_pages(on: bool) -> bool:
    """
    Keep the memory of one call's triangulation and tables for the next call.

    Off by default. When on, a ``spectrum`` call takes its insertion's memory and then its large
    table buffers from one range that stays mapped, faulted in, after the call, for the next
    call (the sequential insertion then always uses it, with or without threaded tables). A
    process that computes one spectrum after another (a worker of
    ``alphashape3d_plugins.tiled``, one tile after the other) then neither faults in nor zeroes
    fresh pages each time. The range is lent to one call at a time and is free again when that
    call's arrays are all freed; a call that finds it held uses fresh memory as when off.

    Parameters
    ----------
    on : bool
        Keep (True) or not (False: the range is unmapped once no call and no array holds it).

    Returns
    -------
    bool
        The previous setting.

    Notes
    -----
    The kept range stays in the process's resident set between calls: about the largest call's
    peak (1.3 kB per point of int32 tables, 2.2 kB with int64), reserved up to 3 kB per point as
    address space (``MAP_NORESERVE``).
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

@overload
def label_complex(n_nodes: int, ends: Annotated[NDArray[numpy.int64], dict(shape=(None, 2), order='C', device='cpu', writable=False)], rho: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C', device='cpu', writable=False)], mu: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C', device='cpu', writable=False)], attached: Annotated[NDArray[numpy.bool_], dict(shape=(None,), order='C', device='cpu', writable=False)], alpha: float, *, complement: bool = False, roots: bool = False) -> tuple:
    """
    Connected components of the links ``ends[i, 0] -- ends[i, 1]``
    ((m, 2), C-contiguous, int32 or int64) of the simplices in the alpha-complex at ``alpha``
    (``mu < alpha``, or ``rho < alpha`` when not ``attached``), or of those not in it when
    ``complement=True``; an end of -1 is node ``n_nodes - 1``. One pass over the tables, no mask
    and no copy of the links. Returns ``(count, labels, roots)`` as ``label_components``. Releases
    the GIL.

    Raises
    ------
    ValueError
        A link end outside [-1, n_nodes), mismatched lengths, n_nodes < 1 or >= 2**31 - 1.
    """

@overload
def label_complex(n_nodes: int, ends: Annotated[NDArray[numpy.int32], dict(shape=(None, 2), order='C', device='cpu', writable=False)], rho: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C', device='cpu', writable=False)], mu: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C', device='cpu', writable=False)], attached: Annotated[NDArray[numpy.bool_], dict(shape=(None,), order='C', device='cpu', writable=False)], alpha: float, *, complement: bool = False, roots: bool = False) -> tuple: ...

@overload
def weighted_forest(n_nodes: int, ends: Annotated[NDArray[numpy.int64], dict(shape=(None, 2), order='C', device='cpu', writable=False)], w: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C', device='cpu', writable=False)], *, descending: bool = False) -> tuple:
    """
    Kruskal's minimum spanning forest (maximum with
    ``descending=True``) of the links ``ends[i, 0] -- ends[i, 1]`` ((m, 2), C-contiguous, int32 or
    int64; an end of -1 is node ``n_nodes - 1``; parallel links allowed) with float64 weights
    ``w``: the links are sorted with their ends by a radix sort and taken in the order of numpy's
    ``argsort(w, kind="stable")`` (of ``-w`` when descending). Returns ``(weights, a, b)`` of the
    forest's links in the order taken (float64, int32, int32; a weight -0.0 comes back as 0.0).
    Releases the GIL.

    Raises
    ------
    ValueError
        A link end outside [-1, n_nodes), mismatched lengths, n_nodes < 1 or >= 2**31 - 1.
    """

@overload
def weighted_forest(n_nodes: int, ends: Annotated[NDArray[numpy.int32], dict(shape=(None, 2), order='C', device='cpu', writable=False)], w: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C', device='cpu', writable=False)], *, descending: bool = False) -> tuple: ...

@overload
def solid_forest(n_cells: int, tt: Annotated[NDArray[numpy.int64], dict(shape=(None, 2), order='C', device='cpu', writable=False)], rho: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C', device='cpu', writable=False)], floor: float) -> tuple:
    """
    The solid graph of the cells: the cells ``tt[i, 0]`` and
    ``tt[i, 1]`` of every triangle ((F, 2), C-contiguous, int32 or int64; -1 on the hull: no link)
    linked with weight ``max(rho[a], rho[b])``. The links up to ``floor`` are contracted, then a
    minimum spanning forest (Kruskal) of the rest. Returns ``(count, weights)``: the components
    after the contraction (every cell a node) and the forest's weights, ascending (float64).
    Releases the GIL.

    Raises
    ------
    ValueError
        A cell outside [0, n_cells), len(rho) != n_cells, n_cells < 1 or >= 2**31 - 1.
    """

@overload
def solid_forest(n_cells: int, tt: Annotated[NDArray[numpy.int32], dict(shape=(None, 2), order='C', device='cpu', writable=False)], rho: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C', device='cpu', writable=False)], floor: float) -> tuple: ...

@overload
def min_per_node(n_nodes: int, cells: Annotated[NDArray[numpy.int64], dict(shape=(None, None), order='C', device='cpu', writable=False)], values: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C', device='cpu', writable=False)]) -> NDArray[numpy.float64]:
    """
    Per node, the smallest ``values[r]`` over the rows ``cells[r, :]``
    ((rows, k), C-contiguous, int32 or int64) that hold it; inf for a node in no row (float64,
    (n_nodes,)). Releases the GIL.

    Raises
    ------
    ValueError
        A node outside [0, n_nodes), mismatched lengths.
    """

@overload
def min_per_node(n_nodes: int, cells: Annotated[NDArray[numpy.int32], dict(shape=(None, None), order='C', device='cpu', writable=False)], values: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C', device='cpu', writable=False)]) -> NDArray[numpy.float64]: ...

def classify_faces(on_hull: Annotated[NDArray[numpy.bool_], dict(shape=(None,), order='C', device='cpu', writable=False)], attached: Annotated[NDArray[numpy.bool_], dict(shape=(None,), order='C', device='cpu', writable=False)], rho: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C', device='cpu', writable=False)], mu: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C', device='cpu', writable=False)], Mu: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C', device='cpu', writable=False)], alpha: float) -> NDArray[numpy.uint8]:
    """
    States of triangles or edges at ``alpha`` (uint8, (m,)) in one pass: tables.py's
    ``classify_faces`` (1-D C-contiguous columns; bool flags, float64 interval ends). Releases the
    GIL.
    """

def argsort_weights(w: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C', device='cpu', writable=False)], *, descending: bool = False) -> NDArray[numpy.int64]:
    """
    The stable argsort of the float64 weights ``w`` (1-D, C-contiguous), ascending, or
    descending when ``descending=True``: exactly numpy's ``argsort(w, kind="stable")`` (or of
    ``-w``), -0.0 equal to 0.0 and NaNs last in input order, by a radix sort of the weights' bits
    (int64, (m,)). Releases the GIL.
    """

@overload
def manifold_pairs(faces: Annotated[NDArray[numpy.int64], dict(shape=(None, 3), order='C', device='cpu', writable=False)], face_cell: Annotated[NDArray[numpy.int64], dict(shape=(None,), order='C', device='cpu', writable=False)], cells: Annotated[NDArray[numpy.int64], dict(shape=(None, 4), order='C', device='cpu', writable=False)], neighbors: Annotated[NDArray[numpy.int64], dict(shape=(None, 4), order='C', device='cpu', writable=False)], solid: Annotated[NDArray[numpy.bool_], dict(shape=(None,), order='C', device='cpu', writable=False)]) -> tuple:
    """
    The pairing of manifold.split_nonmanifold before its rounds.

    ``faces`` (F, 3) outward boundary faces and ``face_cell`` (F,) their solid cells (both int32
    or both int64); ``cells``, ``neighbors`` (T, 4) (both int32 or both int64) and ``solid`` (T,)
    bool; all C-contiguous. Returns ``(twin, lab, group_h, group_id, crowded, lost, local,
    map)``: ``twin`` (3 F,)
    int64 the partner of every half-edge ``3 f + k`` (its edge's other half-edge when the edge
    has two faces, else the one across its solid wedge); ``lab`` (3 F,) int64 the smallest corner
    of every corner's fan, or None when "next corner around the vertex" is not a permutation;
    ``group_h``, ``group_id`` int64 the half-edges of the edges of more than two faces, grouped by
    edge, and the edge's rank among all edges; ``crowded`` int64 (None without ``lab``) the ranks
    of those edges whose pairs still join the same two vertex copies (ascending); ``lost`` the
    half-edges without a consistent partner; ``local`` (F,) int8 and ``map`` (4 T,) int32 the face map that
    ``manifold_empty_twins`` reads (the column of each face's cell opposite it; 4 cell + column
    -> face, checked on use). The same arrays as the numpy code in manifold.py. Releases the GIL.

    Raises
    ------
    ValueError
        Mismatched lengths or an index out of range (the caller then runs the numpy code).
    RuntimeError
        A walk around an edge that does not close (an inconsistent neighbour table).
    """

@overload
def manifold_pairs(faces: Annotated[NDArray[numpy.int32], dict(shape=(None, 3), order='C', device='cpu', writable=False)], face_cell: Annotated[NDArray[numpy.int32], dict(shape=(None,), order='C', device='cpu', writable=False)], cells: Annotated[NDArray[numpy.int64], dict(shape=(None, 4), order='C', device='cpu', writable=False)], neighbors: Annotated[NDArray[numpy.int64], dict(shape=(None, 4), order='C', device='cpu', writable=False)], solid: Annotated[NDArray[numpy.bool_], dict(shape=(None,), order='C', device='cpu', writable=False)]) -> tuple: ...

@overload
def manifold_pairs(faces: Annotated[NDArray[numpy.int64], dict(shape=(None, 3), order='C', device='cpu', writable=False)], face_cell: Annotated[NDArray[numpy.int64], dict(shape=(None,), order='C', device='cpu', writable=False)], cells: Annotated[NDArray[numpy.int32], dict(shape=(None, 4), order='C', device='cpu', writable=False)], neighbors: Annotated[NDArray[numpy.int32], dict(shape=(None, 4), order='C', device='cpu', writable=False)], solid: Annotated[NDArray[numpy.bool_], dict(shape=(None,), order='C', device='cpu', writable=False)]) -> tuple: ...

@overload
def manifold_pairs(faces: Annotated[NDArray[numpy.int32], dict(shape=(None, 3), order='C', device='cpu', writable=False)], face_cell: Annotated[NDArray[numpy.int32], dict(shape=(None,), order='C', device='cpu', writable=False)], cells: Annotated[NDArray[numpy.int32], dict(shape=(None, 4), order='C', device='cpu', writable=False)], neighbors: Annotated[NDArray[numpy.int32], dict(shape=(None, 4), order='C', device='cpu', writable=False)], solid: Annotated[NDArray[numpy.bool_], dict(shape=(None,), order='C', device='cpu', writable=False)]) -> tuple: ...

@overload
def manifold_empty_twins(faces: Annotated[NDArray[numpy.int64], dict(shape=(None, 3), order='C', device='cpu', writable=False)], face_cell: Annotated[NDArray[numpy.int64], dict(shape=(None,), order='C', device='cpu', writable=False)], cells: Annotated[NDArray[numpy.int64], dict(shape=(None, 4), order='C', device='cpu', writable=False)], neighbors: Annotated[NDArray[numpy.int64], dict(shape=(None, 4), order='C', device='cpu', writable=False)], solid: Annotated[NDArray[numpy.bool_], dict(shape=(None,), order='C', device='cpu', writable=False)], local: Annotated[NDArray[numpy.int8], dict(shape=(None,), order='C', device='cpu', writable=False)], map: Annotated[NDArray[numpy.int32], dict(shape=(None,), order='C', device='cpu', writable=False)], h: Annotated[NDArray[numpy.int64], dict(shape=(None,), order='C', device='cpu', writable=False)]) -> NDArray[numpy.int64]:
    """
    manifold.empty_twins: the partner of each half-edge ``h``
    ((m,) int64) across its empty wedge, -1 where none; ``local`` and ``map`` as
    ``manifold_pairs`` returned them for these tables, other arguments as ``manifold_pairs``.
    Releases the GIL.
    """

@overload
def manifold_empty_twins(faces: Annotated[NDArray[numpy.int32], dict(shape=(None, 3), order='C', device='cpu', writable=False)], face_cell: Annotated[NDArray[numpy.int32], dict(shape=(None,), order='C', device='cpu', writable=False)], cells: Annotated[NDArray[numpy.int64], dict(shape=(None, 4), order='C', device='cpu', writable=False)], neighbors: Annotated[NDArray[numpy.int64], dict(shape=(None, 4), order='C', device='cpu', writable=False)], solid: Annotated[NDArray[numpy.bool_], dict(shape=(None,), order='C', device='cpu', writable=False)], local: Annotated[NDArray[numpy.int8], dict(shape=(None,), order='C', device='cpu', writable=False)], map: Annotated[NDArray[numpy.int32], dict(shape=(None,), order='C', device='cpu', writable=False)], h: Annotated[NDArray[numpy.int64], dict(shape=(None,), order='C', device='cpu', writable=False)]) -> NDArray[numpy.int64]: ...

@overload
def manifold_empty_twins(faces: Annotated[NDArray[numpy.int64], dict(shape=(None, 3), order='C', device='cpu', writable=False)], face_cell: Annotated[NDArray[numpy.int64], dict(shape=(None,), order='C', device='cpu', writable=False)], cells: Annotated[NDArray[numpy.int32], dict(shape=(None, 4), order='C', device='cpu', writable=False)], neighbors: Annotated[NDArray[numpy.int32], dict(shape=(None, 4), order='C', device='cpu', writable=False)], solid: Annotated[NDArray[numpy.bool_], dict(shape=(None,), order='C', device='cpu', writable=False)], local: Annotated[NDArray[numpy.int8], dict(shape=(None,), order='C', device='cpu', writable=False)], map: Annotated[NDArray[numpy.int32], dict(shape=(None,), order='C', device='cpu', writable=False)], h: Annotated[NDArray[numpy.int64], dict(shape=(None,), order='C', device='cpu', writable=False)]) -> NDArray[numpy.int64]: ...

@overload
def manifold_empty_twins(faces: Annotated[NDArray[numpy.int32], dict(shape=(None, 3), order='C', device='cpu', writable=False)], face_cell: Annotated[NDArray[numpy.int32], dict(shape=(None,), order='C', device='cpu', writable=False)], cells: Annotated[NDArray[numpy.int32], dict(shape=(None, 4), order='C', device='cpu', writable=False)], neighbors: Annotated[NDArray[numpy.int32], dict(shape=(None, 4), order='C', device='cpu', writable=False)], solid: Annotated[NDArray[numpy.bool_], dict(shape=(None,), order='C', device='cpu', writable=False)], local: Annotated[NDArray[numpy.int8], dict(shape=(None,), order='C', device='cpu', writable=False)], map: Annotated[NDArray[numpy.int32], dict(shape=(None,), order='C', device='cpu', writable=False)], h: Annotated[NDArray[numpy.int64], dict(shape=(None,), order='C', device='cpu', writable=False)]) -> NDArray[numpy.int64]: ...

@overload
def manifold_repair(faces: Annotated[NDArray[numpy.int64], dict(shape=(None, 3), order='C', device='cpu', writable=False)], face_cell: Annotated[NDArray[numpy.int64], dict(shape=(None,), order='C', device='cpu', writable=False)], cells: Annotated[NDArray[numpy.int64], dict(shape=(None, 4), order='C', device='cpu', writable=False)], neighbors: Annotated[NDArray[numpy.int64], dict(shape=(None, 4), order='C', device='cpu', writable=False)], solid: Annotated[NDArray[numpy.bool_], dict(shape=(None,), order='C', device='cpu', writable=False)]) -> object:
    """
    manifold.split_nonmanifold in one pass: the pairing of
    ``manifold_pairs``, the repair rounds (with manifold.round_step, as the numpy rounds) and the
    numbering of ``manifold_number_copies``. Arguments as ``manifold_pairs``. Returns
    ``(new_faces, vertex, rounds, left)``: (F, 3) int64 the faces on the vertex copies, (V,)
    int64 the input vertex of each copy, the rounds run, the edges still crowded after them; or
    None on a table that is not a consistent complex around every edge and vertex (a half-edge
    without its reverse partner, fans that leave their vertex, walks that leave their edge): then
    the passes one by one with numpy's rounds decide. Releases the GIL.

    Raises
    ------
    ValueError
        Mismatched lengths or an index out of range (the caller then runs the numpy code).
    RuntimeError
        A walk around an edge that does not close (an inconsistent neighbour table).
    """

@overload
def manifold_repair(faces: Annotated[NDArray[numpy.int32], dict(shape=(None, 3), order='C', device='cpu', writable=False)], face_cell: Annotated[NDArray[numpy.int32], dict(shape=(None,), order='C', device='cpu', writable=False)], cells: Annotated[NDArray[numpy.int64], dict(shape=(None, 4), order='C', device='cpu', writable=False)], neighbors: Annotated[NDArray[numpy.int64], dict(shape=(None, 4), order='C', device='cpu', writable=False)], solid: Annotated[NDArray[numpy.bool_], dict(shape=(None,), order='C', device='cpu', writable=False)]) -> object: ...

@overload
def manifold_repair(faces: Annotated[NDArray[numpy.int64], dict(shape=(None, 3), order='C', device='cpu', writable=False)], face_cell: Annotated[NDArray[numpy.int64], dict(shape=(None,), order='C', device='cpu', writable=False)], cells: Annotated[NDArray[numpy.int32], dict(shape=(None, 4), order='C', device='cpu', writable=False)], neighbors: Annotated[NDArray[numpy.int32], dict(shape=(None, 4), order='C', device='cpu', writable=False)], solid: Annotated[NDArray[numpy.bool_], dict(shape=(None,), order='C', device='cpu', writable=False)]) -> object: ...

@overload
def manifold_repair(faces: Annotated[NDArray[numpy.int32], dict(shape=(None, 3), order='C', device='cpu', writable=False)], face_cell: Annotated[NDArray[numpy.int32], dict(shape=(None,), order='C', device='cpu', writable=False)], cells: Annotated[NDArray[numpy.int32], dict(shape=(None, 4), order='C', device='cpu', writable=False)], neighbors: Annotated[NDArray[numpy.int32], dict(shape=(None, 4), order='C', device='cpu', writable=False)], solid: Annotated[NDArray[numpy.bool_], dict(shape=(None,), order='C', device='cpu', writable=False)]) -> object: ...

@overload
def manifold_number_copies(faces: Annotated[NDArray[numpy.int64], dict(shape=(None, 3), order='C', device='cpu', writable=False)], lab: Annotated[NDArray[numpy.int64], dict(shape=(None,), order='C', device='cpu', writable=False)]) -> object:
    """
    The end of manifold.split_nonmanifold: one new vertex per fan (``lab`` (3 F,)
    int64, every corner's fan root), numbered by input vertex, then by first corner. Returns
    ``(new_faces, vertex)``: (F, 3) int64 and (V,) int64, the input vertex of each new vertex;
    None when some corner's root lies at another vertex (manifold._keep_fans_at_their_vertex
    first). Releases the GIL.

    Raises
    ------
    ValueError
        ``lab`` of the wrong length or not orbit roots, a negative vertex.
    """

@overload
def manifold_number_copies(faces: Annotated[NDArray[numpy.int32], dict(shape=(None, 3), order='C', device='cpu', writable=False)], lab: Annotated[NDArray[numpy.int64], dict(shape=(None,), order='C', device='cpu', writable=False)]) -> object: ...

@overload
def outward_faces(rows: Annotated[NDArray[numpy.int64], dict(shape=(None,), order='C', device='cpu', writable=False)], tri_vertices: Annotated[NDArray[numpy.int64], dict(shape=(None, 3), order='C', device='cpu', writable=False)], tri_tetra: Annotated[NDArray[numpy.int64], dict(shape=(None, 2), order='C', device='cpu', writable=False)], tri_opposite: Annotated[NDArray[numpy.int64], dict(shape=(None, 2), order='C', device='cpu', writable=False)], cells: Annotated[NDArray[numpy.int64], dict(shape=(None, 4), order='C', device='cpu', writable=False)], solid: Annotated[NDArray[numpy.bool_], dict(shape=(None,), order='C', device='cpu', writable=False)]) -> tuple:
    """
    boundary.boundary_faces on an exactly oriented triangulation.

    For the triangles ``rows`` ((m,) int64) of the tables ``tri_vertices`` (F, 3),
    ``tri_tetra``, ``tri_opposite`` (F, 2) over ``cells`` (T, 4) (one dtype, int32 or int64) with
    ``solid`` (T,) bool: ``(faces, face_cell, face_opposite)``, (m, 3), (m,), (m,) int64, the
    triangles turned to face out of their solid cell (read off the cell's vertex order, as
    orient.faces_into), the cell and its vertex opposite the triangle. Releases the GIL.

    Raises
    ------
    ValueError
        Mismatched lengths or an index out of range.
    """

@overload
def outward_faces(rows: Annotated[NDArray[numpy.int64], dict(shape=(None,), order='C', device='cpu', writable=False)], tri_vertices: Annotated[NDArray[numpy.int32], dict(shape=(None, 3), order='C', device='cpu', writable=False)], tri_tetra: Annotated[NDArray[numpy.int32], dict(shape=(None, 2), order='C', device='cpu', writable=False)], tri_opposite: Annotated[NDArray[numpy.int32], dict(shape=(None, 2), order='C', device='cpu', writable=False)], cells: Annotated[NDArray[numpy.int32], dict(shape=(None, 4), order='C', device='cpu', writable=False)], solid: Annotated[NDArray[numpy.bool_], dict(shape=(None,), order='C', device='cpu', writable=False)]) -> tuple: ...

@overload
def keep_triangles(vertices: Annotated[NDArray[numpy.int64], dict(shape=(None, 3), order='C', device='cpu', writable=False)], tetra: Annotated[NDArray[numpy.int64], dict(shape=(None, 2), order='C', device='cpu', writable=False)], opposite: Annotated[NDArray[numpy.int64], dict(shape=(None, 2), order='C', device='cpu', writable=False)], attached: Annotated[NDArray[numpy.bool_], dict(shape=(None,), order='C', device='cpu', writable=False)], rho: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C', device='cpu', writable=False)], mu: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C', device='cpu', writable=False)], Mu: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C', device='cpu', writable=False)], on_hull: Annotated[NDArray[numpy.bool_], dict(shape=(None,), order='C', device='cpu', writable=False)], tetra_vertices: Annotated[NDArray[numpy.int64], dict(shape=(None, 4), order='C', device='cpu', writable=False)], tetra_rho: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C', device='cpu', writable=False)], core: Annotated[NDArray[numpy.bool_], dict(shape=(None,), order='C', device='cpu', writable=False)], alpha_max: float) -> tuple:
    """
    The triangles a tile keeps, from a spectrum's table in one pass.

    The rows whose lowest vertex is in ``core`` and whose entry value (``rho`` if not attached,
    else ``mu``) is <= ``alpha_max``, in row order. Arguments: ``spectrum``'s
    ``triangle_vertices``, ``triangle_tetra``, ``triangle_opposite``, ``triangle_attached``,
    ``triangle_rho``, ``triangle_mu``, ``triangle_Mu``, ``triangle_on_hull``,
    ``tetra_vertices``, ``tetra_rho`` (index columns all int32 or all int64), and ``core`` (n,)
    bool over the points.

    Returns
    -------
    tuple
        ``(vertices (k, 3), flag (k,) uint8, attached (k,) bool, low, mu, Mu (k,) float64, k)``:
        flag bit 0 says the row ``(a, b, c)`` faces into its first cell (as
        ``orient.faces_into``), bit 1 that this cell's radius equals the triangle's ``mu``;
        ``low`` the entry value; ``mu`` inf above ``alpha_max``, ``Mu`` inf above it and on the
        hull. Releases the GIL.

    Raises
    ------
    ValueError
        Mismatched lengths, or a vertex or cell index out of range.
    """

@overload
def keep_triangles(vertices: Annotated[NDArray[numpy.int32], dict(shape=(None, 3), order='C', device='cpu', writable=False)], tetra: Annotated[NDArray[numpy.int32], dict(shape=(None, 2), order='C', device='cpu', writable=False)], opposite: Annotated[NDArray[numpy.int32], dict(shape=(None, 2), order='C', device='cpu', writable=False)], attached: Annotated[NDArray[numpy.bool_], dict(shape=(None,), order='C', device='cpu', writable=False)], rho: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C', device='cpu', writable=False)], mu: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C', device='cpu', writable=False)], Mu: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C', device='cpu', writable=False)], on_hull: Annotated[NDArray[numpy.bool_], dict(shape=(None,), order='C', device='cpu', writable=False)], tetra_vertices: Annotated[NDArray[numpy.int32], dict(shape=(None, 4), order='C', device='cpu', writable=False)], tetra_rho: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C', device='cpu', writable=False)], core: Annotated[NDArray[numpy.bool_], dict(shape=(None,), order='C', device='cpu', writable=False)], alpha_max: float) -> tuple: ...

@overload
def keep_edges(vertices: Annotated[NDArray[numpy.int64], dict(shape=(None, 2), order='C', device='cpu', writable=False)], attached: Annotated[NDArray[numpy.bool_], dict(shape=(None,), order='C', device='cpu', writable=False)], rho: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C', device='cpu', writable=False)], mu: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C', device='cpu', writable=False)], Mu: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C', device='cpu', writable=False)], on_hull: Annotated[NDArray[numpy.bool_], dict(shape=(None,), order='C', device='cpu', writable=False)], core: Annotated[NDArray[numpy.bool_], dict(shape=(None,), order='C', device='cpu', writable=False)], alpha_max: float) -> tuple:
    """
    The edges a tile keeps, from a spectrum's table in one pass.

    The rows with a vertex in ``core`` whose entry value is <= ``alpha_max``, in row order.
    Arguments: ``spectrum``'s ``edge_vertices``, ``edge_attached``, ``edge_rho``, ``edge_mu``,
    ``edge_Mu``, ``edge_on_hull``, and ``core`` (n,) bool over the points. Returns ``(vertices
    (k, 2), None, attached, low, mu, Mu, owned)`` as ``keep_triangles``, ``owned`` the number of
    kept rows whose lowest vertex is in ``core``. Releases the GIL.
    """

@overload
def keep_edges(vertices: Annotated[NDArray[numpy.int32], dict(shape=(None, 2), order='C', device='cpu', writable=False)], attached: Annotated[NDArray[numpy.bool_], dict(shape=(None,), order='C', device='cpu', writable=False)], rho: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C', device='cpu', writable=False)], mu: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C', device='cpu', writable=False)], Mu: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C', device='cpu', writable=False)], on_hull: Annotated[NDArray[numpy.bool_], dict(shape=(None,), order='C', device='cpu', writable=False)], core: Annotated[NDArray[numpy.bool_], dict(shape=(None,), order='C', device='cpu', writable=False)], alpha_max: float) -> tuple: ...
