"""Point membership, decided exactly: locate each query in the Delaunay triangulation.

The solid of an alpha shape is the closed union of its INTERIOR tetrahedra, so a query exactly
on a face, edge or vertex of the solid is inside. Each query is located exactly, as CGAL's
``locate`` does: in a cell, on a facet, an edge or a vertex of the triangulation, or outside
its convex hull; it is inside iff some cell incident to that simplex is INTERIOR.

Two implementations, with the same answers:

- the compiled kernel (``_kernel.contains``): a visibility walk with CGAL's exact orientation
  predicate over the spectrum's tables, queries sorted along a Morton curve so that each walk
  starts from the previous query's cell, blocks on TBB threads, the GIL released;
- numpy, when the kernel is not built: the same walk vectorized over all queries (each round
  moves every unfinished query across one face), started from the cell whose centroid is
  nearest (a KD-tree). The orientation signs come from a floating-point filter with a proven
  error bound (Shewchuk 1997, orient3d's ``errboundA``); the few signs it cannot certify are
  recomputed exactly in integer arithmetic (Python ints on the doubles' exact mantissas).

Cells of zero volume (qhull's flat cells; CGAL makes none) add no point of their own: the solid
is the closed union of the INTERIOR cells of positive volume; a walk that would decide from a
flat cell scans the cells instead.

Both first send queries outside the points' bounding box to "outside" (exact comparisons), so a
far query such as ``[1e155, 0, 0]`` never reaches a computation that could overflow.

References
----------
Edelsbrunner, H. and Mücke, E. P. (1994). Three-dimensional alpha shapes. ACM TOG 13(1).
Shewchuk, J. R. (1997). Adaptive precision floating-point arithmetic and fast robust geometric
predicates. Discrete & Computational Geometry 18(3), 305-363. doi:10.1007/PL00009321
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Literal

import numpy as np
from numpy.typing import NDArray

from .tables import State
from .util.arrays import bounds, pair_key

try:  # the compiled kernel is optional (pure-Python installs use numpy below)
    from . import _kernel
except ImportError:  # pragma: no cover - depends on the build
    _kernel = None  # type: ignore[assignment]

if TYPE_CHECKING:
    from .shape import AlphaShape
    from .spectrum import AlphaSpectrum

__all__ = ["locate", "contains"]

Method = Literal["auto", "kernel", "numpy"]

#: Shewchuk's orient3d error bound for the floating-point determinant: (7 + 56 eps) eps.
_ERRBOUND = (7.0 + 56.0 * 2.0**-53) * 2.0**-53
#: The bound holds without over/underflow: decide in floating point only when every difference
#: is at most this large (no product overflows) and |det| exceeds the bound by _UNDERFLOW_SLACK
#: (what gradual underflow can add: < 6 * 2^-1074 * 1e90).
_MAX_DIFF = 1e90
_UNDERFLOW_SLACK = 1e-200
#: Rounds of the vectorized walk before the queries still walking are located by a scan (a
#: walk on a Delaunay triangulation ends; this guards tables that are not one).
_MAX_ROUNDS = 1000


def _has_kernel() -> bool:
    return _kernel is not None and hasattr(_kernel, "contains")


def _geometry(spec: AlphaSpectrum) -> tuple[NDArray[np.float64], NDArray[Any], NDArray[Any]]:
    """Coordinates and cells of the triangulation (input rows), C-contiguous, no copies."""
    pts = spec.points_perturbed if spec.points_perturbed is not None else spec.points
    return (np.ascontiguousarray(pts, dtype=np.float64),
            np.ascontiguousarray(spec.tetrahedra.vertices),
            np.ascontiguousarray(spec.tetrahedra.neighbors))


def _pick(method: Method) -> str:
    if method == "auto":
        return "kernel" if _has_kernel() else "numpy"
    if method == "kernel" and not _has_kernel():
        raise ValueError("method='kernel' needs the compiled kernel, which is not built")
    if method not in ("kernel", "numpy"):
        raise ValueError(f"method must be one of ('auto', 'kernel', 'numpy'), got {method!r}")
    return method


def locate(spec: AlphaSpectrum, queries: NDArray[np.float64], *, method: Method = "auto"
           ) -> NDArray[np.int64]:
    """Row of a tetrahedron containing each query (closed cells), -1 outside the hull.

    Parameters
    ----------
    spec : AlphaSpectrum
    queries : ndarray of float64, shape (m, 3)
        Finite, validated coordinates (``_validate.as_queries``), in the input's frame.
    method : {"auto", "kernel", "numpy"}, keyword-only
        "auto": the compiled kernel when built.

    Returns
    -------
    ndarray of int64, shape (m,)
        A query on a face, edge or vertex gets one of the cells around it.
    """
    q = np.ascontiguousarray(queries, dtype=np.float64).reshape(-1, 3)
    pts, tets, nbrs = _geometry(spec)
    if _pick(method) == "kernel":
        return np.asarray(_kernel.locate(pts, tets, nbrs, q))
    cell, _ = _locate_numpy(spec, pts, tets, nbrs, q)
    return cell


def contains(shape: AlphaShape, queries: NDArray[np.float64], *, method: Method = "auto"
             ) -> NDArray[np.bool_]:
    """True for every query in the closed union of the shape's INTERIOR tetrahedra.

    Parameters
    ----------
    shape : AlphaShape
    queries : ndarray of float64, shape (m, 3)
        Finite, validated coordinates (``_validate.as_queries``).
    method : {"auto", "kernel", "numpy"}, keyword-only
        "auto": the compiled kernel when built (either way the answer is exact).

    Returns
    -------
    ndarray of bool, shape (m,)
        Points exactly on a face, edge or vertex of the solid are inside; outside the convex
        hull (and outside the points' bounding box) is outside.
    """
    q = np.ascontiguousarray(queries, dtype=np.float64).reshape(-1, 3)
    if len(q) == 0:
        return np.zeros(0, dtype=bool)
    spec = shape.spectrum
    pts, tets, nbrs = _geometry(spec)
    inside = np.ascontiguousarray(shape.tetrahedra.state == State.INTERIOR)
    if _pick(method) == "kernel":
        return np.asarray(_kernel.contains(pts, tets, nbrs, inside, q))
    cell, zero = _locate_numpy(spec, pts, tets, nbrs, q)
    return _incident_inside(tets, nbrs, inside, len(pts), cell, zero)


# ---------------------------------------------------------------------------------- numpy path
def _orient_filter(a: NDArray[np.float64], b: NDArray[np.float64], c: NDArray[np.float64],
                   d: NDArray[np.float64]) -> tuple[NDArray[np.int8], NDArray[np.float64]]:
    """Sign of det[b - a, c - a, d - a] (CGAL's orientation), 0 where not certain, shape (k,),
    and the rounded determinant itself (to choose among faces, never to decide).

    Shewchuk's orient3d on differences to ``d``: his determinant D = det[a-d, b-d, c-d] =
    -det[b-a, c-a, d-a], |fl(D) - D| <= errboundA * permanent without over/underflow.
    """
    ad, bd, cd = a - d, b - d, c - d
    bxcy, cxby = bd[:, 0] * cd[:, 1], cd[:, 0] * bd[:, 1]
    cxay, axcy = cd[:, 0] * ad[:, 1], ad[:, 0] * cd[:, 1]
    axby, bxay = ad[:, 0] * bd[:, 1], bd[:, 0] * ad[:, 1]
    det = ad[:, 2] * (bxcy - cxby) + bd[:, 2] * (cxay - axcy) + cd[:, 2] * (axby - bxay)
    perm = ((np.abs(bxcy) + np.abs(cxby)) * np.abs(ad[:, 2])
            + (np.abs(cxay) + np.abs(axcy)) * np.abs(bd[:, 2])
            + (np.abs(axby) + np.abs(bxay)) * np.abs(cd[:, 2]))
    big = np.max(np.abs(np.concatenate([ad, bd, cd], axis=1)), axis=1)
    bound = _ERRBOUND * perm + _UNDERFLOW_SLACK
    ok = np.isfinite(det) & (big <= _MAX_DIFF)
    sign = np.zeros(len(det), dtype=np.int8)
    sign[ok & (det > bound)] = -1  # D > 0: negative orientation
    sign[ok & (-det > bound)] = 1
    return sign, -det


def _exact_ints(x: NDArray[np.float64]) -> NDArray[np.object_]:
    """Exact integers X (Python ints, object array) with x = X * 2**e for one common e."""
    m, e = np.frexp(x)
    mant = (m * 2.0**53).astype(np.int64)  # exact: |m| in [0.5, 1) has 53 bits
    e = e.astype(np.int64) - 53
    e_min = int(e[mant != 0].min()) if (mant != 0).any() else 0
    shift = np.where(mant != 0, e - e_min, 0)
    return mant.astype(object) * (np.ones_like(shift).astype(object) << shift.astype(object))


def _orient_exact(a: NDArray[np.float64], b: NDArray[np.float64], c: NDArray[np.float64],
                  d: NDArray[np.float64]) -> NDArray[np.int8]:
    """Exact sign of det[b - a, c - a, d - a], shape (k,): integer arithmetic on the doubles."""
    k = len(a)
    ints = _exact_ints(np.concatenate([a, b, c, d]).ravel()).reshape(4, k, 3)
    u, v, w = ints[1] - ints[0], ints[2] - ints[0], ints[3] - ints[0]
    det = (u[:, 0] * (v[:, 1] * w[:, 2] - v[:, 2] * w[:, 1])
           - u[:, 1] * (v[:, 0] * w[:, 2] - v[:, 2] * w[:, 0])
           + u[:, 2] * (v[:, 0] * w[:, 1] - v[:, 1] * w[:, 0]))
    return (det > 0).astype(np.int8) - (det < 0).astype(np.int8)


def _face_signs(pts: NDArray[np.float64], cells: NDArray[Any], q: NDArray[np.float64],
                exact_rows: NDArray[np.bool_] | None = None, values: bool = False) -> Any:
    """Orientation of each cell with vertex f replaced by its query, shape (k, 4).

    Filtered; 0 where uncertain, except on ``exact_rows``, where every uncertain sign is
    recomputed exactly (then 0 means exactly zero). ``values``: also the rounded
    determinants (k, 4).
    """
    p = pts[cells]  # (k, 4, 3)
    signs = np.empty((len(q), 4), dtype=np.int8)
    dets = np.empty((len(q), 4))
    for f in range(4):  # the four faces of every cell at once
        r = [p[:, s] if s != f else q for s in range(4)]
        signs[:, f], dets[:, f] = _orient_filter(*r)
    if exact_rows is not None:
        _settle(pts, cells, q, signs, np.flatnonzero(exact_rows))
    return (signs, dets) if values else signs


def _settle(pts: NDArray[np.float64], cells: NDArray[Any], q: NDArray[np.float64],
            signs: NDArray[np.int8], rows: NDArray[np.intp]) -> None:
    """Replace the uncertain (0) signs of the given rows by exact ones, in place."""
    sub = signs[rows]
    r_idx, faces = np.nonzero(sub == 0)
    for f in range(4):
        sel = rows[r_idx[faces == f]]
        if len(sel):
            c = pts[cells[sel]]
            r = [c[:, s] if s != f else q[sel] for s in range(4)]
            signs[sel, f] = _orient_exact(*r)


def _start_cells(spec: AlphaSpectrum, pts: NDArray[np.float64], tets: NDArray[Any],
                 q: NDArray[np.float64]) -> NDArray[np.int64]:
    """A cell of the nearest vertex (a KD-tree over the points, built once per spectrum):
    walks of a few steps."""
    from scipy.spatial import cKDTree  # only here: the kernel path never needs scipy

    store = spec.__dict__.setdefault("_query_cache", {})
    if "tree" not in store:
        used = np.zeros(len(pts), dtype=bool)
        used[tets.ravel()] = True
        rows = np.flatnonzero(used)  # vertices of some cell (not duplicates, not isolated)
        cell_of = np.empty(len(pts), dtype=np.int64)
        cell_of[tets.ravel()] = np.repeat(np.arange(len(tets), dtype=np.int64), 4)
        store["tree"] = (cKDTree(pts[rows], balanced_tree=False), cell_of[rows])
    tree, cell_of_row = store["tree"]
    idx = np.asarray(tree.query(q)[1], dtype=np.int64)
    # cKDTree answers len(data) when the distance overflows: any start cell will do
    return cell_of_row[np.minimum(idx, len(cell_of_row) - 1)]


def _locate_numpy(spec: AlphaSpectrum, pts: NDArray[np.float64], tets: NDArray[Any],
                  nbrs: NDArray[Any], q: NDArray[np.float64]
                  ) -> tuple[NDArray[np.int64], NDArray[np.bool_]]:
    """Exact location: (cell, zero) with zero[i, f] True where query i is on the plane of
    face f of its cell (so 0, 1, 2, 3 zeros: cell, facet, edge, vertex); cell -1 outside."""
    m = len(q)
    cell = np.full(m, -1, dtype=np.int64)
    zero = np.zeros((m, 4), dtype=bool)
    if m == 0 or len(tets) == 0:
        return cell, zero
    lo, hi = bounds(pts)
    in_box = np.flatnonzero(((q >= lo) & (q <= hi)).all(axis=1))
    cur = _start_cells(spec, pts, tets, q[in_box])
    active = in_box
    for _ in range(_MAX_ROUNDS):
        if not len(active):
            break
        qa = q[active]
        signs, dets = _face_signs(pts, tets[cur], qa, values=True)
        certain_neg = (signs < 0).any(axis=1)
        need = ~certain_neg
        if need.any():  # no certified exit: settle the uncertain signs of these rows exactly
            _settle(pts, tets[cur], qa, signs, np.flatnonzero(need))
        neg = signs < 0
        moving = neg.any(axis=1)
        flat = ~moving & (signs == 0).all(axis=1)  # a flat cell: the scan decides
        done = ~moving & ~flat
        cell[active[done]] = cur[done]
        zero[active[done]] = signs[done] == 0
        # exit through the most negative face (any negative face would do: a visibility walk
        # on a Delaunay triangulation ends whatever the choice)
        face = np.argmin(np.where(neg[moving], np.nan_to_num(dets[moving], nan=0.0), np.inf),
                         axis=1)
        nxt = nbrs[cur[moving], face].astype(np.int64)
        keep = nxt >= 0  # -1: beyond a hull face, so outside the convex hull ...
        hull_exit = np.flatnonzero(~keep)
        if len(hull_exit):  # ... unless the cell is flat: its faces bound nothing
            cells_out = cur[moving][hull_exit]
            own = _face_signs(pts, tets[cells_out][:, [0, 1, 2, 0]], pts[tets[cells_out, 3]],
                              exact_rows=np.ones(len(cells_out), dtype=bool))[:, 3]
            flat_exit = active[moving][hull_exit[own <= 0]]
        else:
            flat_exit = active[:0]
        stuck = np.concatenate([active[flat], flat_exit])
        if len(stuck):
            _scan(pts, tets, q, stuck, cell, zero)
        active, cur = active[moving][keep], nxt[keep]
    else:  # pragma: no cover - only on tables that are not a Delaunay triangulation
        _scan(pts, tets, q, active, cell, zero)
    return cell, zero


def _scan(pts: NDArray[np.float64], tets: NDArray[Any], q: NDArray[np.float64],
          rows: NDArray[np.intp], cell: NDArray[np.int64], zero: NDArray[np.bool_]) -> None:
    """Locate the given queries by testing every positively oriented cell (a fallback)."""
    orient = _face_signs(pts, tets[:, [0, 1, 2, 0]], pts[tets[:, 3]],
                         exact_rows=np.ones(len(tets), dtype=bool))[:, 3]
    good = np.flatnonzero(orient > 0)
    for i in rows:  # few queries (a walk that did not end): vectorized over the cells
        qi = np.broadcast_to(q[i], (len(good), 3))
        signs = _face_signs(pts, tets[good], np.ascontiguousarray(qi),
                            exact_rows=np.ones(len(good), dtype=bool))
        hit = np.flatnonzero((signs >= 0).all(axis=1))
        if len(hit):
            cell[i] = good[hit[0]]
            zero[i] = signs[hit[0]] == 0


def _incident_inside(tets: NDArray[Any], nbrs: NDArray[Any], inside: NDArray[np.bool_],
                     n: int, cell: NDArray[np.int64], zero: NDArray[np.bool_]
                     ) -> NDArray[np.bool_]:
    """Inside iff some cell incident to the located simplex is INTERIOR."""
    result = np.zeros(len(cell), dtype=bool)
    found = cell >= 0
    nz = zero.sum(axis=1)
    c = np.maximum(cell, 0)
    # in the cell
    sel = found & (nz == 0)
    result[sel] = inside[c[sel]]
    # on a facet: the cell or its neighbour across that face
    sel = np.flatnonzero(found & (nz == 1))
    if len(sel):
        f = np.argmax(zero[sel], axis=1)
        nb = nbrs[c[sel], f].astype(np.int64)
        result[sel] = inside[c[sel]] | ((nb >= 0) & inside[np.maximum(nb, 0)])
    # on a vertex: the vertex is in some INTERIOR cell
    sel = np.flatnonzero(found & (nz == 3))
    if len(sel):
        vertex_in = np.zeros(n, dtype=bool)
        vertex_in[tets[inside].ravel()] = True
        v = tets[c[sel], np.argmin(zero[sel], axis=1)]
        result[sel] = vertex_in[v]
    # on an edge: the edge (its two vertices with nonzero signs) is an edge of an INTERIOR cell
    sel = np.flatnonzero(found & (nz == 2))
    if len(sel):
        ends = np.sort(tets[c[sel]][~zero[sel]].reshape(-1, 2), axis=1)
        inner = tets[inside]
        pairs = np.sort(inner[:, [[0, 1], [0, 2], [0, 3], [1, 2], [1, 3], [2, 3]]].reshape(-1, 2),
                        axis=1)
        keys = np.unique(pair_key(pairs[:, 0], pairs[:, 1], n))
        want = pair_key(ends[:, 0], ends[:, 1], n)
        pos = np.minimum(np.searchsorted(keys, want), max(len(keys) - 1, 0))
        result[sel] = (len(keys) > 0) & (keys[pos] == want) if len(keys) else False
    return result
