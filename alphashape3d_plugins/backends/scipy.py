"""The scipy backend: qhull with a deterministic tie-break, then every alpha interval in numpy.

Triangulation
-------------
qhull's triangulated output (option ``Qt``, scipy's default) contains *flat* tetrahedra when
five or more points are cospherical and four of them coplanar (integer grids, voxel data, CAD
vertices). A flat cell has no circumsphere; it splits the solid with a spurious internal surface.
We first run qhull as is, so that input in general position gets exactly its Delaunay
triangulation. Only when flat cells come back, we triangulate the points seen through a fixed
linear map ``L = I - eps/2 * M`` (``eps`` = 1e-9, ``M`` a fixed symmetric positive matrix):
the Delaunay triangulation of ``L p`` is the triangulation of ``p`` that is Delaunay for the
slightly anisotropic metric ``|L x|``. That metric breaks every tie of the Euclidean one in the
same way everywhere (on the cubic grid it gives the Freudenthal split, six tetrahedra per cube
around the same diagonal) and changes no decision whose relative margin exceeds ~1e-9. All
geometry (radii, volumes) is then computed on the original points. Cells that are flat even then
are left to the spectrum, which gives them a radius that cannot create a surface.

qhull's output is then made to behave like a triangulation where its float64 decisions broke
that: the cells are put in one consistent orientation (``delaunay.orient_cells``: qhull folds
over at slivers it decides by rounding), flat chains that pinch an edge of the hull are
removed, and flat cycles that pinch an edge inside enter the complex at once
(:func:`_peel_pinching_chains`, :func:`_join_extra_cycles`; docs/robustness.md, steps 5-6).

qhull runs in a worker thread (it releases the GIL) that the caller waits for in short joins,
so that Ctrl-C (``KeyboardInterrupt``) reaches the caller within about 0.1 s instead of when
qhull returns (42 s at 1e6 points, minutes on cospherical input). The interrupted thread cannot
be stopped from Python: it finishes its qhull call in the background (holding its memory
until then) and its result is dropped; it is a daemon thread, so it never delays exit.

Intervals
---------

For a simplex T, ``rho`` is the radius of its smallest circumsphere (tetrahedron: circumsphere;
triangle: circumcircle; edge: half its length). T is *attached* when a vertex of a Delaunay
coface lies strictly inside that sphere. With ``low(T) = rho`` if unattached and ``mu``
otherwise (Edelsbrunner & Mücke 1994, Table I; R alphashape3d's ``rhoT``, ``muT``, ``MuT``):

- triangle: ``mu``/``Mu`` = min/max circumradius of its one or two tetrahedra;
- edge: ``mu`` = min over incident triangles of ``low``, ``Mu`` = max of their ``Mu``;
- vertex: ``mu`` = min over incident edges of ``low``, ``Mu`` = max of their ``Mu``.

Every function here works on whole arrays; nothing loops over simplices in Python.
The output is the backend contract shared with the compiled kernel
(:class:`~alphashape3d_plugins.backends.contract.SpectrumTables`).
"""

from __future__ import annotations

import logging
import threading
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .._geometry import cross as _cross
from .._geometry import dot as _dot
from ..delaunay import FACE as _FACE
from ..delaunay import (
    FLAT_TOL,
    ORIENT_TRUST,
    Triangulation,
    cell_quality,
    flat_cells,
    label_components,
    orient_cells,
    orientation_conflicts,
    pinched_edges,
    signed_volumes6,
)
from ..tolerances import TOL
from ..util.arrays import bounds, pair_key
from .contract import SpectrumTables, index_dtype

__all__ = ["build", "delaunay_scipy", "spectrum_from_triangulation", "group_reduce",
           "tetra_circumradius", "triangle_circle"]

log = logging.getLogger(__name__)

#: Strength of the metric tie-break, relative to the squared extent of the (scaled) cloud.
TIE_BREAK_EPS = TOL.tie_break_eps
_A = np.array([1.0, 1.0, 1.0]) / np.sqrt(3.0)
_B = np.array([0.31, -0.74, 0.597]) / np.linalg.norm([0.31, -0.74, 0.597])
_M = np.outer(_A, _A) + 0.13 * np.outer(_B, _B)

#: Cells and triangles whose shape quality is below this are re-solved in extended precision.
ILL_CONDITIONED = TOL.ill_conditioned
_EXT = np.longdouble


def _tetra_radius(a, u, v, w, det6):
    num = (_dot(u, u)[:, None] * _cross(v, w) + _dot(v, v)[:, None] * _cross(w, u)
           + _dot(w, w)[:, None] * _cross(u, v))
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.sqrt(_dot(num, num)) / (2.0 * np.abs(det6))


def tetra_circumradius(points: NDArray[np.float64], tets: NDArray[np.int64]
                       ) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
    """Circumradius of every cell, solved in coordinates local to its vertex 0, and which
    cells are flat (volume zero to rounding: no circumsphere).

    Flat-ish cells (volume small against their edge lengths: huge circumspheres over tight
    clusters, hull slivers) lose digits in double; those are solved again in extended
    precision (``np.longdouble``) from the same local coordinates.
    """
    rho, flat, _ = _tetra_circumradius(points, tets)
    return rho, flat


def _tetra_circumradius(points: NDArray[np.float64], tets: NDArray[np.int64]
                        ) -> tuple[NDArray[np.float64], NDArray[np.bool_], NDArray[np.float64]]:
    """:func:`tetra_circumradius` and the quality of every cell (``delaunay.cell_quality``,
    from the same determinant)."""
    a = points[tets[:, 0]]
    u = points[tets[:, 1]] - a
    v = points[tets[:, 2]] - a
    w = points[tets[:, 3]] - a
    del a
    det6 = _dot(_cross(u, v), w)
    rho = _tetra_radius(None, u, v, w, det6)
    scale = np.sqrt(_dot(u, u) * _dot(v, v) * _dot(w, w))
    flat = np.abs(det6) <= FLAT_TOL * scale
    with np.errstate(divide="ignore", invalid="ignore"):
        quality = np.abs(det6) / scale
    ill = np.flatnonzero(~(quality >= ILL_CONDITIONED) & ~flat)
    if len(ill):
        pe = points[tets[ill]].astype(_EXT)
        ue, ve, we = (pe[:, k] - pe[:, 0] for k in (1, 2, 3))
        de = _dot(_cross(ue, ve), we)
        rho[ill] = _tetra_radius(None, ue, ve, we, de).astype(np.float64)
    return rho, flat, np.where(np.isfinite(quality), quality, 0.0)


def _fix_flat_radii(rho: NDArray[np.float64], flat: NDArray[np.bool_],
                    neighbors: NDArray[np.int64], face_rho_max: NDArray[np.float64]) -> None:
    """Give flat cells (no circumsphere) the smallest radius of a non-flat neighbour.

    A flat cell then enters the complex together with the first solid cell beside it, so it
    never bounds a surface of its own; a cluster of flat cells with no solid neighbour gets the
    largest circumradius of its faces. In place.
    """
    rho[flat] = np.inf
    idx = np.flatnonzero(flat)
    for _ in range(64):  # chains of flat cells: a few rounds suffice in practice
        nb = neighbors[idx]
        vals = np.where(nb >= 0, rho[np.maximum(nb, 0)], np.inf).min(axis=1)
        changed = vals < rho[idx]
        if not changed.any():
            break
        rho[idx[changed]] = vals[changed]
    still = idx[~np.isfinite(rho[idx])]
    rho[still] = face_rho_max[still]


def _extra_parts(quality: NDArray[np.float64], tets: NDArray[np.int64],
                 neighbors: NDArray[np.int64]
                 ) -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.bool_]]:
    """The cells of the *extra* cycles and chains around pinched edges
    (``delaunay.pinched_edges``): around every pinched edge, each cycle (chain) but the one of
    the largest summed quality, when all its cells are flat to within ``TOL.orient_trust``.
    Returns ``(cell, part, open)`` per (cell, extra part) pair: ``open`` where the part is a
    chain (it reaches the hull at the edge)."""
    loose = ~(quality > ORIENT_TRUST)
    eid, cell, part, ends = pinched_edges(tets, neighbors, np.flatnonzero(loose))
    if not len(eid):
        none = np.zeros(0, dtype=np.int64)
        return none, none, np.zeros(0, dtype=bool)
    n_parts = int(part.max()) + 1
    weight = np.zeros(n_parts)
    np.add.at(weight, part, quality[cell])
    all_loose = np.ones(n_parts, dtype=bool)
    np.logical_and.at(all_loose, part, loose[cell])
    # a part is open when a cell of it has no neighbour across a face holding the edge
    rows = tets[cell]
    off = (rows != ends[eid, 0][:, None]) & (rows != ends[eid, 1][:, None])
    at_hull = ((neighbors[cell] < 0) & off).any(axis=1)
    is_open = np.zeros(n_parts, dtype=bool)
    is_open[part[at_hull]] = True
    part_edge = np.zeros(n_parts, dtype=np.int64)
    part_edge[part] = eid
    by = np.lexsort((-weight, part_edge))  # per edge, its heaviest part first
    main = np.zeros(n_parts, dtype=bool)
    main[by[np.r_[True, part_edge[by][1:] != part_edge[by][:-1]]]] = True
    extra = (~main & all_loose)[part]
    return cell[extra], part[extra], is_open[part[extra]]


def _peel_pinching_chains(points: NDArray[np.float64], tets: NDArray[np.int64],
                          neighbors: NDArray[np.int64]
                          ) -> tuple[NDArray[np.int64], NDArray[np.int64], int]:
    """Remove the extra *chains* at pinched edges on the hull (:func:`_extra_parts`): flat
    cells lying on the hull beside the real cells of the edge, which make the hull surface
    pass the edge twice (measured: four hull faces on one edge of a 20^3 grid jittered by
    1e-13, at every alpha). They have no volume; without them the cells around the edge are
    one chain. A cell whose removal would leave a vertex in no cell is kept. A few rounds
    (a removal can expose another pinch). Returns the new tables and the cells removed."""
    removed = 0
    for _ in range(4):
        cell, _part, is_open = _extra_parts(cell_quality(points, tets), tets, neighbors)
        drop = np.unique(cell[is_open])
        if not len(drop):
            break
        gone = np.zeros(len(tets), dtype=bool)
        gone[drop] = True
        count = np.bincount(tets[~gone].ravel(), minlength=len(points))
        orphan = count[tets[drop]] == 0
        gone[drop[orphan.any(axis=1)]] = False
        if not gone.any():
            break
        new_id = np.cumsum(~gone) - 1
        keep = np.flatnonzero(~gone)
        nb = neighbors[keep]
        nb = np.where((nb >= 0) & ~gone[np.maximum(nb, 0)], new_id[np.maximum(nb, 0)], -1)
        tets, neighbors = tets[keep], nb
        removed += int(gone.sum())
    return tets, neighbors, removed


def _join_extra_cycles(rho: NDArray[np.float64], quality: NDArray[np.float64],
                       tets: NDArray[np.int64], neighbors: NDArray[np.int64]) -> int:
    """Give the cells of every extra *cycle* at a pinched edge (:func:`_extra_parts`) one
    radius, the smallest of theirs, so that the cycle enters the complex at once and never
    puts a boundary face on the edge (where a face from it and one from the real cycle gave
    the edge four faces that no pairing makes a 2-manifold: "1 edges keep more than two
    faces after the repair", rotated 6^3 grid jittered by 1e-13). The cells have no volume,
    so no measure changes. In place; returns the number of such cycles."""
    cell, part, is_open = _extra_parts(quality, tets, neighbors)
    cell, part = cell[~is_open], part[~is_open]
    if not len(cell):
        return 0
    # the cells of one cycle, and of cycles that share cells, are one group
    order = np.argsort(part, kind="stable")
    cell, part = cell[order], part[order]
    ids, local = np.unique(cell, return_inverse=True)
    same = np.flatnonzero(part[1:] == part[:-1])
    _, lab, _ = label_components(len(ids), local[same], local[same + 1])
    low = np.full(int(lab.max()) + 1, np.inf)
    np.minimum.at(low, lab, rho[ids])
    rho[ids] = low[lab]
    return len(np.unique(part))


def _circle(u, v):
    """(uu, vv, uv, nn, rho) of triangles (0, u, v); nn = |u x v|^2 from the cross product."""
    uu, vv, uv = _dot(u, u), _dot(v, v), _dot(u, v)
    n = _cross(u, v)
    nn = _dot(n, n)
    d = u - v
    with np.errstate(divide="ignore", invalid="ignore"):
        rho = 0.5 * np.sqrt(uu * vv * _dot(d, d) / nn)  # abc / (4 area)
    return uu, vv, uv, nn, rho


def triangle_circle(u: NDArray[np.float64], v: NDArray[np.float64]):
    """Circumcircle of triangles (a, a + u, a + v): ``(uu, vv, uv, nn, rho)``.

    With ``n = u x v`` the centre is ``a + (A u + B v) / (2 nn)``, ``A = vv (uu - uv)`` and
    ``B = uu (vv - uv)`` (vector triple products), so attachment is decided from dot products
    without a division (exact on integer data). Needle-like triangles get their radius again
    in extended precision.
    """
    uu, vv, uv, nn, rho = _circle(u, v)
    with np.errstate(divide="ignore", invalid="ignore"):
        quality = np.sqrt(nn / (uu * vv))
    ill = np.flatnonzero((quality < ILL_CONDITIONED) & (nn > 0))
    if len(ill):
        rho[ill] = _circle(u[ill].astype(_EXT), v[ill].astype(_EXT))[4].astype(np.float64)
    degenerate = ~(nn > 0)
    if degenerate.any():  # collinear: only inside flat cells; the circle is the longest edge's
        lens = np.stack([np.sqrt(uu), np.sqrt(vv), np.linalg.norm(v - u, axis=1)], axis=1)
        rho[degenerate] = 0.5 * lens[degenerate].max(axis=1)
    return uu, vv, uv, nn, rho


def _in_diametral_sphere(points, opp, a, u, v, nn, coef_u, coef_v):
    """Points ``opp`` strictly inside the smallest sphere through triangles (a, a+u, a+v):
    ``|w - x|^2 < |x|^2`` with ``x = (A u + B v) / (2 nn)``, multiplied by ``nn > 0``."""
    w = points[opp] - a
    return (_dot(w, w) * nn - coef_u * _dot(w, u) - coef_v * _dot(w, v)) < 0


def group_reduce(keys_sorted_starts: NDArray[np.intp], values: NDArray, op: str) -> NDArray:
    """Reduce ``values`` (already in group order) over groups starting at the given offsets."""
    ufunc = {"min": np.minimum, "max": np.maximum, "any": np.logical_or}[op]
    return ufunc.reduceat(values, keys_sorted_starts)


def spectrum_from_triangulation(points: NDArray[np.float64], tri: Triangulation
                                ) -> SpectrumTables:
    """Compute every table of the spectrum from unique, centred points and their triangulation.

    Returns
    -------
    SpectrumTables
        The backend contract (not yet validated: the caller hands it over).
    """
    n = len(points)
    tets = tri.tetrahedra
    nbrs = tri.neighbors
    n_tet = len(tets)

    # --- triangles: each face once, from the cell adjacency (no sort needed) ---------------
    t_ids = np.repeat(np.arange(n_tet, dtype=np.int64), 4)
    f_loc = np.tile(np.arange(4), n_tet)
    nb = nbrs.ravel()
    keep = (nb < 0) | (t_ids < nb)
    t0 = t_ids[keep]
    i0 = f_loc[keep]
    t1 = nb[keep]
    del t_ids, f_loc, nb, keep
    tri_v = np.sort(tets[t0[:, None], _FACE[i0]], axis=1)
    opp0 = tets[t0, i0]
    del i0
    inner = t1 >= 0
    t1s = t1[inner]
    # The vertex of t1 off the triangle: its vertex sum minus the triangle's (exact ints).
    opp1 = np.full(len(t0), -1, dtype=np.int64)
    opp1[inner] = tets[t1s].sum(axis=1) - tri_v[inner].sum(axis=1)

    a = points[tri_v[:, 0]]
    u = points[tri_v[:, 1]] - a
    v = points[tri_v[:, 2]] - a
    uu, vv, uv, nn, tri_rho = triangle_circle(u, v)
    # Obtuse angles: the vertex opposite an edge lies strictly inside the edge's diametral
    # sphere iff its angle is obtuse (dot products of local edge vectors: exact on integers).
    obtuse = (vv - uv < 0, uu - uv < 0, uv < 0)  # at vertex 2, 1, 0 (edges 01, 02, 12)
    coef_u = vv * (uu - uv)
    coef_v = uu * (vv - uv)
    del uu, vv, uv

    # (on the hull the second test repeats the first: cheaper than masking every array)
    circle = (a, u, v, nn, coef_u, coef_v)
    attached = (_in_diametral_sphere(points, opp0, *circle)
                | _in_diametral_sphere(points, np.where(inner, opp1, opp0), *circle))
    del circle
    attached &= nn > 0
    del a, u, v, coef_u, coef_v

    # --- tetrahedra: circumradius (flat cells get a safe radius) ----------------------------
    tet_rho, flat, quality = _tetra_circumradius(points, tets)
    if flat.any():
        face_max = np.zeros(n_tet)
        np.maximum.at(face_max, t0, tri_rho)
        np.maximum.at(face_max, t1s, tri_rho[inner])
        _fix_flat_radii(tet_rho, flat, nbrs, face_max)
    if not (quality > ORIENT_TRUST).all():
        joined = _join_extra_cycles(tet_rho, quality, tets, nbrs)
        if joined:
            log.info("%d extra cycles of flat cells at pinched edges: each enters at once",
                     joined)

    r0 = tet_rho[t0]
    r1 = np.where(inner, tet_rho[np.maximum(t1, 0)], r0)
    tri_mu = np.minimum(r0, r1)
    tri_Mu = np.maximum(r0, r1)
    tri_hull = ~inner
    # rho <= mu holds exactly (a circumsphere of a tetrahedron passes through the triangle's
    # circle); rounding breaks it by an ulp where the circle is a great circle of the sphere
    # (boxes, cospherical points) or for the safe radius of a flat cell. Clamp, so that a
    # triangle never enters the complex after its tetrahedron.
    np.minimum(tri_rho, tri_mu, out=tri_rho)
    tri_low = np.where(attached, tri_mu, tri_rho)
    del r0, r1

    # --- edges: three per triangle, grouped by a sorted key ---------------------------------
    n_tri = len(tri_v)
    ea = np.concatenate([tri_v[:, 0], tri_v[:, 0], tri_v[:, 1]])
    eb = np.concatenate([tri_v[:, 1], tri_v[:, 2], tri_v[:, 2]])
    key = pair_key(ea, eb, n)
    del ea, eb
    order = np.argsort(key)
    key_s = key[order]
    del key
    starts = np.flatnonzero(np.r_[True, key_s[1:] != key_s[:-1]])
    edge_v = np.stack([key_s[starts] // n, key_s[starts] % n], axis=1)
    del key_s
    inc_tri = order % n_tri
    edge_att = group_reduce(starts, np.concatenate(obtuse)[order], "any")
    del order, obtuse
    d = points[edge_v[:, 1]] - points[edge_v[:, 0]]
    edge_rho = 0.5 * np.sqrt(_dot(d, d))
    del d
    edge_mu = group_reduce(starts, tri_low[inc_tri], "min")
    edge_Mu = group_reduce(starts, tri_Mu[inc_tri], "max")
    edge_hull = group_reduce(starts, tri_hull[inc_tri], "any")
    del inc_tri, starts
    # Same for edges: half the length <= every incident triangle's entry (right triangles
    # round either way); an edge never enters after its triangles.
    np.minimum(edge_rho, edge_mu, out=edge_rho)
    edge_low = np.where(edge_att, edge_mu, edge_rho)

    # --- vertices ----------------------------------------------------------------------------
    v_mu = np.full(n, np.inf)
    v_Mu = np.zeros(n)
    for col in (0, 1):
        np.minimum.at(v_mu, edge_v[:, col], edge_low)
        np.maximum.at(v_Mu, edge_v[:, col], edge_Mu)
    v_hull = np.zeros(n, dtype=bool)
    v_hull[tri_v[tri_hull].ravel()] = True

    tet_vol = np.abs(signed_volumes6(points, tets))
    tet_vol /= 6.0
    # Computed in int64 (the keys above), stored in the contract's index dtype.
    idx = index_dtype(n, n_tet, n_tri, len(edge_v))
    tets, nbrs, tri_v, edge_v = (x.astype(idx, copy=False) for x in (tets, nbrs, tri_v, edge_v))
    return SpectrumTables(
        tetra_vertices=tets, tetra_neighbors=nbrs, tetra_rho=tet_rho, tetra_volume=tet_vol,
        triangle_vertices=tri_v, triangle_tetra=np.stack([t0, t1], axis=1).astype(idx),
        triangle_opposite=np.stack([opp0, opp1], axis=1).astype(idx), triangle_on_hull=tri_hull,
        triangle_attached=attached, triangle_rho=tri_rho, triangle_mu=tri_mu,
        triangle_Mu=tri_Mu,
        edge_vertices=edge_v, edge_on_hull=edge_hull, edge_attached=edge_att,
        edge_rho=edge_rho, edge_mu=edge_mu, edge_Mu=edge_Mu,
        vertex_on_hull=v_hull, vertex_mu=v_mu, vertex_Mu=v_Mu,
    )


def _run_interruptibly(func: Any, *args: Any) -> Any:
    """``func(*args)`` in a daemon worker thread, waited for in short joins so that a
    ``KeyboardInterrupt`` in the caller's (main) thread is raised within ~0.1 s. An
    interrupted worker runs to its end in the background; its result is dropped."""
    box: dict[str, Any] = {}

    def work() -> None:
        try:
            box["value"] = func(*args)
        except BaseException as exc:  # noqa: BLE001 - handed to the caller below
            box["error"] = exc

    worker = threading.Thread(target=work, name="alphashape3d-qhull", daemon=True)
    worker.start()
    while worker.is_alive():
        worker.join(0.1)
    if "error" in box:
        raise box["error"]
    return box["value"]


def _qhull(points: NDArray[np.float64]) -> Any:
    # scipy.spatial is imported on first use, not at module level: it is most of the
    # package's import time (0.6 of 0.69 s, issue 14), and the cgal path and
    # from_tetrahedra (which use this module's interval code) never need qhull.
    from scipy.spatial import Delaunay, QhullError

    try:
        if threading.current_thread() is threading.main_thread():
            return _run_interruptibly(Delaunay, points)
        return Delaunay(points)  # signals only reach the main thread: nothing to gain
    except QhullError as exc:
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else "qhull failed"
        raise ValueError(
            "the points cannot be tetrahedralized (qhull: " + first + "); "
            "they are probably (nearly) coplanar or collinear"
        ) from None


def delaunay_scipy(points: NDArray[np.float64]) -> Triangulation:
    """Tetrahedralize unique points with qhull and the metric tie-break.

    qhull sees the points centred on their bounding box and divided by a power of two (its
    float64 arithmetic works best near the origin); flat cells, orientations and every later
    radius are decided on ``points`` as given, from differences local to each simplex.

    Parameters
    ----------
    points : ndarray of float64, shape (n, 3)
        Unique points (no exact duplicates), not all coplanar.

    Raises
    ------
    ValueError
        When qhull cannot triangulate the points (coplanar or collinear input).
    """
    # qhull sees the points divided by a power of two (exact): its output, including the order
    # of cells, is then the same for a cloud and any power-of-two scaling of it.
    lo, hi = bounds(points)
    centre = 0.5 * (lo + hi)
    seen = points - centre
    scale = 2.0 ** np.ceil(np.log2(float(np.abs(seen).max()) or 1.0))
    seen /= scale

    def run(eps: float) -> tuple[Any, NDArray[np.int64], NDArray[np.float64], NDArray[np.bool_]]:
        """qhull on the points under the tie-break's linear map of ``eps`` (0: as they are):
        the triangulation, its cells, their ``signed_volumes6`` and flat cells."""
        t = _qhull(seen @ (np.eye(3) - 0.5 * eps * _M).T) if eps else _qhull(seen)
        c = t.simplices.astype(np.int64)
        d = signed_volumes6(points, c)
        return t, c, d, flat_cells(points, c, d)

    tri, tets, det6, flat = run(0.0)
    used_eps = 0.0
    if flat.any():
        for eps in TIE_BREAK_EPS:
            log.info("%d flat cells from qhull: re-triangulating with metric tie-break %g",
                     int(flat.sum()), eps)
            cand = run(eps)
            if cand[3].sum() < flat.sum():
                (tri, tets, det6, flat), used_eps = cand, eps
            del cand  # not alive while the next one is made (the peak of the pass)
            if not flat.any():
                break
        if orientation_conflicts(points, tets, tri.neighbors, det6):
            # qhull can also fold over by a whole cell here: a cell whose reliable sign is
            # against its neighbours' overlaps them (measured on a jittered grid at 1e-13:
            # the cells' volumes summed to 64 1/3 for a 4 x 4 x 4 block). Then the
            # triangulation without a fold and with the fewest flat cells, of qhull's own and
            # the tie-break's, wins (re-run only here: folds are rare).
            best: tuple[tuple[int, float], Any] | None = None
            for eps in (0.0, *TIE_BREAK_EPS):
                if eps == used_eps:  # the triangulation just found folded
                    continue
                cand = run(eps)
                if not orientation_conflicts(points, cand[1], cand[0].neighbors, cand[2]):
                    key = (int(cand[3].sum()), eps)
                    if best is None or key < best[0]:
                        best = (key, cand)
                del cand
            if best is not None:
                (_, used_eps), (tri, tets, det6, flat) = best
                log.info("qhull's triangulation folds over by a whole cell: taking the "
                         "tie-break %g, which does not", used_eps)
        if flat.any():
            log.warning("%d flat cells remain after the tie-break; they get safe radii",
                        int(flat.sum()))
    # One consistent orientation: by the determinant's sign where it is reliable, by the
    # neighbours elsewhere (qhull folds over at near-degenerate slivers: their reliable sign
    # is the wrong one for the complex; see delaunay.orient_cells).
    tets, neighbors, folds = orient_cells(points, tets, tri.neighbors, det6)
    if folds:
        log.info("%d cells of qhull's triangulation are folded over (reversed slivers); "
                 "oriented from their neighbours", folds)
    if flat.any():
        tets, neighbors, peeled = _peel_pinching_chains(points, tets, neighbors)
        if peeled:
            log.info("%d flat hull cells removed: they pinched an edge of the hull", peeled)
    cop = np.asarray(tri.coplanar, dtype=np.int64).reshape(-1, 3)[:, [0, 2]]
    return Triangulation(tets, neighbors, used_eps, cop)


def build(points: NDArray[np.float64]) -> tuple[SpectrumTables, dict[str, Any]]:
    """The scipy backend's build function (see :class:`~alphashape3d_plugins.backends.BackendSpec`).

    Parameters
    ----------
    points : ndarray of float64, shape (u, 3)
        Unique points as given (qhull gets them centred; radii use local differences).

    Returns
    -------
    tables : SpectrumTables
    info : dict
        ``tie_break`` (the metric tie-break's eps, 0 if unused) and ``coplanar`` ((k, 2)
        points qhull merged into a vertex, and that vertex).
    """
    tri = delaunay_scipy(points)
    return spectrum_from_triangulation(points, tri), {"tie_break": tri.tie_break,
                                                      "coplanar": tri.coplanar}
