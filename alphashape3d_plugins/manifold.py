"""Manifold repair of the boundary of a union of tetrahedra, by the order of cells around edges.

The boundary faces of a set of *solid* cells of a tetrahedralization form a closed surface, but
not always a 2-manifold: where two parts of the solid touch along an edge, 2k > 2 faces meet
there, and where they touch at a vertex, its faces form several fans. The triangulation knows
how to resolve both exactly. Around an edge ``(a, b)`` the cells are in a cyclic order (the
neighbour of a cell across its face ``(a, b, x)`` is the next one; on the hull the cycle is
open and the outside counts as empty), so the boundary faces at the edge alternate between
solid and empty *wedges*. Each half-edge ``a -> b`` of a boundary face is paired with the
boundary face that closes the same solid wedge: :func:`solid_twins` walks from the face's
solid cell around the edge, through solid cells, to the first boundary face. Then the corners
of the faces at each vertex are linked through those pairings; every orbit (a closed fan) is
one copy of the vertex (the connected components of the vertex's link). Flat cells and slivers
need no special case: the walk reads only the neighbour table.

One configuration is left after that: a vertex whose resolved link is a single fan that passes
one edge twice (the solid near the vertex is C-shaped, its ends touching along the edge); when
both ends of an edge are so, the new edge still has four faces. Those edges only are re-paired
across their *empty* wedges (the other orientation-consistent, non-crossing matching), which
splits the fans (:func:`empty_twins`). No face is added, moved or removed; only vertex
indices change, so the enclosed volume is that of the solid.

References
----------
H. Edelsbrunner and E. P. Mücke, Three-dimensional alpha shapes, ACM Trans. Graph. 13(1),
1994, https://doi.org/10.1145/174462.156635 (the boundary of the union of the solid cells).
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .delaunay import label_components
from .mesh import half_edges
from .util.arrays import flat_index, kernel_indices

__all__ = ["solid_twins", "empty_twins", "fan_labels", "round_step", "split_nonmanifold"]

log = logging.getLogger(__name__)

#: Safety bound on the number of cells around one edge (a walk of more steps is a broken table).
MAX_CYCLE = 1 << 16

#: Repair rounds at most (manifold.hpp kMaxRounds).
MAX_ROUNDS = 96


def _kernel_repair() -> Any:
    """The compiled kernel if it has the repair passes (``manifold_pairs``; an older build may
    not), else None: then the numpy code below runs (the oracle the kernel is tested against,
    tests/test_mesh.py)."""
    from .backends.cgal import load_kernel  # on use: backends imports delaunay

    mod = load_kernel()
    return mod if mod is not None and hasattr(mod, "manifold_pairs") else None


def _local(rows: NDArray[np.int64], v: NDArray[np.int64]) -> NDArray[np.int64]:
    """Column of ``v`` in each row of ``rows`` (k, 4) (0 where absent, as ``argmax`` of the
    comparison, which it replaces: three column compares, 2.6x faster than ``argmax`` along
    a short axis on 2.5e6 rows, measured)."""
    v = np.asarray(v)
    out = (rows[:, 1] == v).astype(np.int64)
    out += 2 * (rows[:, 2] == v)
    out += 3 * (rows[:, 3] == v)
    return out


class _Faces:
    """Boundary faces and their solid cells, with the map (cell, local face) -> face."""

    def __init__(self, faces: NDArray[np.int64], face_cell: NDArray[np.int64],
                 cells: NDArray[np.int64], neighbors: NDArray[np.int64],
                 solid: NDArray[np.bool_]) -> None:
        self.faces = faces
        self.face_cell = face_cell
        self.cells = cells
        self.neighbors = neighbors
        self.solid = solid
        rows = cells[face_cell]
        opp = rows.sum(axis=1) - faces.sum(axis=1)
        self.local = _local(rows, opp)  # the face is opposite this column of its cell
        n = len(faces)
        # Dense map 4 * cell + column -> face, uninitialised outside the boundary faces: every
        # lookup is checked against the face it returns.
        self.map = np.empty(4 * len(cells), dtype=np.int32 if n < 2**31 else np.int64)
        self.map[flat_index(face_cell, self.local, 4)] = np.arange(n)

    def half_edge(self, cell: NDArray[np.int64], col: NDArray[np.int64],
                  q: NDArray[np.int64]) -> NDArray[np.int64]:
        """The half-edge of boundary face (cell, col) whose edge is opposite its vertex ``q``
        (-1 where (cell, col) is not a boundary face)."""
        f = self.map[flat_index(cell, col, 4)].astype(np.int64)
        ok = (f >= 0) & (f < len(self.faces))
        f = np.where(ok, f, 0)
        ok &= (self.face_cell[f] == cell) & (self.local[f] == col)
        kq = np.argmax(self.faces[f] == q[:, None], axis=1)
        return np.where(ok, 3 * f + (kq + 1) % 3, -1)

    def ends(self, h: NDArray[np.int64]) -> tuple[NDArray[np.int64], ...]:
        f, k = np.divmod(h, 3)
        return self.faces[f, k], self.faces[f, (k + 1) % 3], self.faces[f, (k + 2) % 3], f


def _walk(fc: _Faces, c: NDArray[np.int64], p: NDArray[np.int64], a: NDArray[np.int64],
          b: NDArray[np.int64], stop_solid: bool
          ) -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.int64], NDArray[np.int64]]:
    """Walk around edges (a, b) from cells ``c`` entered through their face (a, b, p).

    With ``stop_solid=False`` it moves through solid cells and stops before a non-solid cell or the
    outside; with ``stop_solid=True`` it moves through non-solid cells and stops before a
    solid cell or the outside. Returns, per walk, ``(last, p, q, nxt)``: the last cell, the
    vertex of the face it was entered through, the vertex of the face it is left through,
    and the cell beyond that face (-1: the outside).
    """
    m = len(c)
    out_c = np.empty(m, dtype=np.int64)
    out_p = np.empty(m, dtype=np.int64)
    out_q = np.empty(m, dtype=np.int64)
    out_n = np.empty(m, dtype=np.int64)
    idx = np.arange(m)
    for _ in range(MAX_CYCLE):
        if not len(idx):
            break
        rows = fc.cells[c]
        jp = _local(rows, p)
        nxt = fc.neighbors[c, jp]
        q = rows.sum(axis=1) - a - b - p
        inside = nxt >= 0
        sol = np.zeros(len(c), dtype=bool)
        sol[inside] = fc.solid[nxt[inside]]
        go = inside & (sol != stop_solid)
        done = ~go
        di = idx[done]
        out_c[di], out_p[di], out_q[di], out_n[di] = c[done], p[done], q[done], nxt[done]
        idx, c, p, a, b = idx[go], nxt[go], q[go], a[go], b[go]
    else:
        raise RuntimeError("a walk around an edge did not close: inconsistent neighbour table")
    return out_c, out_p, out_q, out_n


def solid_twins(faces: NDArray[np.int64], face_cell: NDArray[np.int64],
                cells: NDArray[np.int64], neighbors: NDArray[np.int64],
                solid: NDArray[np.bool_]) -> NDArray[np.int64]:
    """The half-edge paired with every half-edge across its solid wedge.

    Parameters
    ----------
    faces : ndarray of int, shape (F, 3)
        The boundary faces of the solid cells, oriented outward (vertex ids as in ``cells``).
    face_cell : ndarray of int, shape (F,)
        The solid cell of each face.
    cells, neighbors : ndarray of int, shape (T, 4)
        All cells and the cell across the face opposite each vertex (-1 on the hull).
    solid : ndarray of bool, shape (T,)

    Returns
    -------
    ndarray of int64, shape (3 F,)
        ``twin[3 f + k]`` for the half-edge ``faces[f, k] -> faces[f, (k + 1) % 3]``: the
        half-edge of the face that closes the same solid wedge around that edge (it runs the
        other way when the faces are oriented outward). ``twin`` is an involution.
    """
    fc = _Faces(faces, face_cell, cells, neighbors, solid)
    return _solid(fc)


def _solid(fc: _Faces, h: NDArray[np.int64] | None = None) -> NDArray[np.int64]:
    """Solid-wedge partners of half-edges ``h`` (default: all)."""
    if h is None:
        h = np.arange(3 * len(fc.faces), dtype=np.int64)
    a, b, x, f = fc.ends(h)
    last, p, q, _ = _walk(fc, fc.face_cell[f], x, a, b, stop_solid=False)
    # Left through (a, b, q) into a non-solid cell: that face is the partner, opposite p.
    return fc.half_edge(last, _local(fc.cells[last], p), q)


def empty_twins(fc: _Faces, h: NDArray[np.int64]) -> NDArray[np.int64]:
    """The half-edge paired with each half-edge ``h`` across its *empty* wedge (the wedge on
    the face's outer side; on the hull, through the outside to the other end of the open
    cycle of cells)."""
    a, b, x, f = fc.ends(h)
    s = fc.face_cell[f]
    e = fc.neighbors[s, fc.local[f]]  # the cell beyond the face
    out = np.full(len(h), -1, dtype=np.int64)
    start = np.where(e >= 0, e, s)
    last, p, q, nxt = _walk(fc, start, x, a, b, stop_solid=True)
    last = np.where(e >= 0, last, s)
    hit = (e >= 0) & (nxt >= 0)  # reached a solid cell: its face (a, b, q) is the partner
    if hit.any():
        n = nxt[hit]
        opp = fc.cells[n].sum(axis=1) - a[hit] - b[hit] - q[hit]
        out[hit] = fc.half_edge(n, _local(fc.cells[n], opp), q[hit])
    outside = ~hit
    if outside.any():
        # The open cycle: the other end is reached from the face's solid cell the other way
        # round, through every cell; from there, come back in through non-solid cells.
        oi = np.flatnonzero(outside)
        tmp = fc.solid
        fc.solid = np.zeros(len(tmp), dtype=bool)  # walk through everything
        end, pe, qe, _ = _walk(fc, s[oi], x[oi], a[oi], b[oi], stop_solid=True)
        fc.solid = tmp
        at_end = fc.solid[end]
        res = np.full(len(oi), -1, dtype=np.int64)
        if at_end.any():  # the end cell is solid: its hull face (a, b, qe) is the partner
            ei = np.flatnonzero(at_end)
            res[ei] = fc.half_edge(end[ei], _local(fc.cells[end[ei]], pe[ei]), qe[ei])
        rest = np.flatnonzero(~at_end)
        if len(rest):
            ai, bi = a[oi][rest], b[oi][rest]
            l2, p2, q2, n2 = _walk(fc, end[rest], qe[rest], ai, bi, stop_solid=True)
            ok = n2 >= 0
            opp = fc.cells[np.maximum(n2, 0)].sum(axis=1) - ai - bi - q2
            got = fc.half_edge(np.maximum(n2, 0), _local(fc.cells[np.maximum(n2, 0)], opp), q2)
            res[rest] = np.where(ok, got, -1)
        out[oi] = res
    return out


def fan_labels(faces: NDArray[np.int64], twin: NDArray[np.int64],
               lab: NDArray[np.int64] | None = None,
               corners: NDArray[np.int64] | None = None) -> NDArray[np.int64]:
    """Orbit label (its smallest corner) of every corner ``3 f + k`` under "next corner
    around the vertex": corner ``c`` -> the corner at the same vertex in the face of
    ``twin[c]``. Each orbit is one closed fan, i.e. one copy of its vertex.

    With ``lab`` and ``corners`` (sorted, every corner at some set of vertices), only those
    corners are relabelled (orbits never leave their vertex).

    When the map is a permutation of the corners (``twin`` an involution: always, for a
    consistent table) the orbits are the connected components of the links ``c -- next(c)``,
    labelled by their smallest corner in one union-find pass
    (:func:`~alphashape3d_plugins.delaunay.label_components`); otherwise (a broken table)
    pointer doubling: ``log2`` of the largest fan rounds of two gathers, the minimum over the
    corners reachable forward, as before.
    """
    out = np.arange(len(twin), dtype=np.int64) if corners is None else np.array(lab, copy=True)
    _relabel_fans(twin, out, corners)
    return out


def _relabel_fans(twin: NDArray[np.int64], lab: NDArray[np.int64],
                  corners: NDArray[np.int64] | None,
                  local: NDArray[np.int64] | None = None) -> None:
    """:func:`fan_labels` in place: ``lab[corners]`` (all corners when None) get their orbit's
    smallest corner. ``local`` (optional, shape (3 F,)): the position of every corner in
    ``corners``, -1 elsewhere (saves a search when the same corners are relabelled often)."""
    t = twin if corners is None else twin[corners]
    nxt = 3 * (t // 3) + (t % 3 + 1) % 3
    m = len(t)
    if corners is None:
        cur = np.arange(m, dtype=np.int64)
        closed = True
    else:
        cur = corners.copy()
        pos = None if local is None else local[nxt]
        closed = pos is not None and bool((pos >= 0).all())
        if not closed:  # local positions by search (the set is closed for a consistent table)
            pos = np.searchsorted(corners, nxt)
            hit = pos < m
            closed = bool(hit.all()) and bool(np.array_equal(corners[pos], nxt))
        assert pos is not None
        nxt = np.minimum(pos, max(m - 1, 0))
    if closed and m and np.bincount(nxt, minlength=m).max() == 1:  # a permutation: orbits
        _, _, root = label_components(m, np.arange(m, dtype=nxt.dtype), nxt, roots=True)
        assert root is not None
        lab[slice(None) if corners is None else corners] = cur[root]
        return
    while True:
        new = np.minimum(cur, cur[nxt])
        if np.array_equal(new, cur):
            break
        cur = new
        nxt = nxt[nxt]
    lab[slice(None) if corners is None else corners] = cur


def _ranges(lo: NDArray[np.int64], hi: NDArray[np.int64]) -> NDArray[np.int64]:
    """``np.r_[lo[0]:hi[0], lo[1]:hi[1], ...]`` without a loop."""
    n = hi - lo
    total = int(n.sum())
    if not total:
        return np.zeros(0, dtype=np.int64)
    starts = np.repeat(lo - np.r_[0, np.cumsum(n)[:-1]], n)
    return starts + np.arange(total, dtype=np.int64)


def _relabel_closed(twin: NDArray[np.int64], lab: NDArray[np.int64],
                    corners: NDArray[np.int64], fallback: NDArray[np.int64]) -> None:
    """Relabel the fans of ``corners`` (sorted, all corners at some vertices) when the set is
    closed under "next corner around the vertex" (always, for a consistent table: the orbits
    are then the same as within any larger closed set); else the whole ``fallback`` set
    (sorted)."""
    t = twin[corners]
    nxt = 3 * (t // 3) + (t % 3 + 1) % 3
    pos = np.minimum(np.searchsorted(corners, nxt), max(len(corners) - 1, 0))
    if len(corners) and np.array_equal(corners[pos], nxt):
        _relabel_fans(twin, lab, corners)
    else:  # the position of every corner in ``fallback`` (made here: never, for a consistent table)
        local = np.full(len(twin), -1, dtype=np.int64)
        local[fallback] = np.arange(len(fallback))
        _relabel_fans(twin, lab, fallback, local)


def _keep_fans_at_their_vertex(corner_vertex: NDArray[np.int64], lab: NDArray[np.int64],
                               n_vertices: int) -> NDArray[np.int64]:
    """Fans must not leave their vertex. A table that is not a consistent complex around a
    vertex (flat cells the scipy backend could not avoid pair half-edges of different edges)
    would chain corners of several vertices into one "fan" and so build faces on the wrong
    vertex. Such vertices are left unsplit (one copy: every corner at it in one fan), with a
    warning; every face then keeps its own vertices and ``is_manifold`` reports the vertex."""
    mixed = corner_vertex[lab] != corner_vertex
    if not mixed.any():
        return lab
    bad = np.zeros(n_vertices, dtype=bool)
    bad[corner_vertex[mixed]] = True
    bad[corner_vertex[lab[mixed]]] = True
    at_bad = np.flatnonzero(bad[corner_vertex])
    first = np.full(n_vertices, len(lab), dtype=np.int64)
    np.minimum.at(first, corner_vertex[at_bad], at_bad)
    out = lab.copy()
    out[at_bad] = first[corner_vertex[at_bad]]
    log.warning("%d vertices left unsplit: the cells around them are not a consistent complex "
                "(flat cells of the scipy backend); the mesh is not a 2-manifold there",
                int(bad.sum()))
    return out


def _crowded(faces: NDArray[np.int64], twin: NDArray[np.int64], lab: NDArray[np.int64],
             groups: tuple[NDArray[np.int64], NDArray[np.int64]]) -> NDArray[np.int64]:
    """Ids of the non-manifold input edges whose pairs still share both vertex copies."""
    hs, grp = groups
    one = hs < twin[hs]  # one half-edge per pair
    hs, grp = hs[one], grp[one]
    if not len(hs):
        return np.zeros(0, dtype=np.int64)
    f, k = np.divmod(hs, 3)
    u = lab[hs]
    v = lab[3 * f + (k + 1) % 3]
    lo, hi = np.minimum(u, v), np.maximum(u, v)
    key = np.lexsort((hi, lo, grp))
    g, lo, hi = grp[key], lo[key], hi[key]
    same = (g[1:] == g[:-1]) & (lo[1:] == lo[:-1]) & (hi[1:] == hi[:-1])
    return np.unique(g[1:][same])


def _all_in(values: NDArray[np.int64], sorted_set: NDArray[np.int64]) -> bool:
    """``np.isin(values, sorted_set).all()`` for a sorted ``sorted_set`` (a search, no sort)."""
    if not len(sorted_set):
        return not len(values)
    pos = np.minimum(np.searchsorted(sorted_set, values), len(sorted_set) - 1)
    return bool(np.array_equal(sorted_set[pos], values))


def _matchings(n: int) -> list[tuple[int, ...]]:
    """Every non-crossing perfect matching of ``n`` points on a circle, as a partner table;
    the two rotations (pairs (0, 1), (2, 3)... and (1, 2), (3, 4)...) first."""
    def rec(pts: tuple[int, ...]) -> list[list[tuple[int, int]]]:
        if not pts:
            return [[]]
        out = []
        for j in range(1, len(pts), 2):
            for inner in rec(pts[1:j]):
                for outer in rec(pts[j + 1:]):
                    out.append([(pts[0], pts[j]), *inner, *outer])
        return out
    tables = []
    for m in rec(tuple(range(n))):
        t = [0] * n
        for i, j in m:
            t[i], t[j] = j, i
        tables.append(tuple(t))
    first = [tuple((i + 1 if i % 2 == 0 else i - 1) for i in range(n)),
             tuple(((i - 1) % n if i % 2 == 0 else (i + 1) % n) for i in range(n))]
    return first + [t for t in tables if t not in first]


#: Matchings tried per edge size (beyond the largest, the two rotations only).
_MATCHINGS = {n: np.array(_matchings(n), dtype=np.int64) for n in (4, 6, 8, 10, 12)}


def _cyclic(hs: NDArray[np.int64], gs: NDArray[np.int64], solid: NDArray[np.int64],
            empty: NDArray[np.int64], third: NDArray[np.int64] | None = None
            ) -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.int64]]:
    """The faces around each edge in cyclic order: from the edge's first half-edge,
    alternately across the solid and the empty wedge (a loop over the cycle length).

    ``third`` (optional, per half-edge of ``hs``): the vertex of its face off the edge; the
    cycle then starts at the half-edge of the smallest one, which does not depend on the
    order or rotation of the faces (the matchings past the two rotations are numbered from
    the start, so the repair is then the same for any order of the same faces: the tiled
    mesh, whose faces come in another order than the spectrum's table, relies on it).

    Returns ``(order, start, size)``: ``hs[order[start[g] + i]]`` is the i-th half-edge
    around edge ``g`` (0..len(start)-1 in ``np.unique(gs)`` order); even i enter a solid
    wedge, odd i leave it. Edges whose cycle did not close keep ``size`` 0.
    """
    ug, first, size = np.unique(gs, return_index=True, return_counts=True)
    if third is not None and len(hs):
        by = np.lexsort((third, gs))  # groups in ``ug`` order, each by its third vertices
        first = by[np.r_[0, np.cumsum(size)[:-1]]]
    srt = np.argsort(hs)
    hsort = hs[srt]

    def index(h: NDArray[np.int64]) -> NDArray[np.int64]:
        i = np.minimum(np.searchsorted(hsort, h), len(hsort) - 1)
        return np.where(hsort[i] == h, srt[i], -1)

    start = np.r_[0, np.cumsum(size)[:-1]]
    order = np.full(len(hs), -1, dtype=np.int64)
    closed = np.ones(len(ug), dtype=bool)
    cur = first.copy()
    for step in range(int(size.max())):
        live = np.flatnonzero((step < size) & closed & (cur >= 0))
        order[start[live] + step] = cur[live]
        h = hs[np.maximum(cur, 0)]
        nxt = index(solid[h] if step % 2 == 0 else np.maximum(empty[np.maximum(cur, 0)], 0))
        if step % 2 == 1:
            nxt = np.where(empty[np.maximum(cur, 0)] >= 0, nxt, -1)
        cur = np.where(step < size, np.where(cur >= 0, nxt, -1), cur)
    back = np.where(cur >= 0, cur, -2)
    closed &= back == first  # the walk came back to where it started
    size = np.where(closed, size, 0)
    return order, start, size


def _match(order: NDArray[np.int64], start: NDArray[np.int64], size: NDArray[np.int64],
           choice: NDArray[np.int64]) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """(positions in ``hs``, their partners' positions) under matching ``choice`` of each
    edge: the two rotations alternate for edges larger than the tabulated ones."""
    g = np.repeat(np.arange(len(size)), size)
    i = np.arange(int(size.sum())) - np.repeat(np.r_[0, np.cumsum(size)[:-1]], size)
    n = size[g]
    c = choice[g]
    even = i % 2 == 0
    partner = np.where(even == (c % 2 == 0), (i + 1) % np.maximum(n, 1), (i - 1) % np.maximum(n, 1))
    for m, tab in _MATCHINGS.items():
        sel = n == m
        if sel.any():
            partner[sel] = tab[c[sel] % len(tab), i[sel]]
    return order[start[g] + i], order[start[g] + partner]


def _edges(faces: NDArray[np.int64], n_vertices: int
           ) -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.int64]]:
    """Half-edges sorted by undirected edge: ``(order, start, count)`` per edge."""
    order, start, count, _, _ = half_edges(faces, n_vertices)
    return order, start, count


def _pairs_numpy(fc: _Faces, faces: NDArray[np.int64], n_vertices: int
                 ) -> tuple[NDArray[np.int64], NDArray[np.int64],
                            tuple[NDArray[np.int64], NDArray[np.int64]], int]:
    """The pairing before the rounds, in numpy: ``(twin, lab, groups, lost)`` (see
    :func:`split_nonmanifold`; the kernel's ``manifold_pairs`` computes the same)."""
    order, start, count = _edges(faces, n_vertices)
    twin = np.arange(3 * len(faces), dtype=np.int64)
    # Edges of two faces: the two half-edges pair (the one cycle has one solid wedge).
    two = start[count == 2]
    twin[order[two]], twin[order[two + 1]] = order[two + 1], order[two]
    # Edges of 2k > 2 faces: walk each solid wedge once, from its half-edge with src < dst.
    many = count > 2
    gid = np.repeat(np.arange(len(count)), count)
    sel = many[gid]
    groups = (order[sel], gid[sel])
    hs = groups[0]
    hf, hk = np.divmod(hs, 3)
    fwd = hs[faces[hf, hk] < faces[hf, (hk + 1) % 3]]
    part = _solid(fc, fwd)
    ok = part >= 0
    twin[fwd[ok]] = part[ok]
    twin[part[ok]] = fwd[ok]
    lost = np.count_nonzero(twin[twin] != np.arange(len(twin))) + np.count_nonzero(
        (count != 2) & ~many) + np.count_nonzero(~ok)
    return twin, fan_labels(faces, twin), groups, int(lost)


def _repair_kernel(kernel: Any, faces: NDArray[np.int64], face_cell: NDArray[np.integer],
                   cells: NDArray[np.integer], neighbors: NDArray[np.integer],
                   solid: NDArray[np.bool_]) -> tuple[NDArray[np.int64], NDArray[np.int64]] | None:
    """:func:`split_nonmanifold` by the kernel's one call (``manifold_repair``: the pairing,
    the rounds, the numbering); None without it, when it refuses the tables (an index out of
    range) or when they are not a consistent complex (then the passes one by one, with the
    numpy rounds, decide: the same result where both run, tests/test_mesh_kernel.py)."""
    if kernel is None or not hasattr(kernel, "manifold_repair"):
        return None
    fs, fcell = kernel_indices(faces, np.asarray(face_cell))
    cs, nb = kernel_indices(np.asarray(cells), np.asarray(neighbors))
    try:
        done = kernel.manifold_repair(fs, fcell, cs, nb, np.ascontiguousarray(solid, dtype=bool))
    except ValueError:
        return None
    if done is None:
        return None
    new_faces, vertex, rounds, left = done
    if left:
        log.warning("%d edges keep more than two faces after the repair", left)
    log.debug("manifold repair: %d rounds", rounds)
    return np.asarray(new_faces), np.asarray(vertex)


def _splitmix64(x: NDArray[np.uint64]) -> NDArray[np.uint64]:
    """splitmix64's output function (Steele, Lea and Flood 2014), elementwise, wrapping."""
    with np.errstate(over="ignore"):
        z = x + np.uint64(0x9E3779B97F4A7C15)
        z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
        z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    return z ^ (z >> np.uint64(31))


def round_step(rnd: int, lo: NDArray[np.int64], hi: NDArray[np.int64]) -> NDArray[np.int64]:
    """How far the matching choice of each crowded edge ``(lo, hi)`` (its two vertex ids,
    ``lo < hi``) moves in repair round ``rnd``.

    Rounds 0 and 1 step every edge by 1 (the empty-wedge rotation, which settles nearly all);
    later rounds by ``1 + z % (2**20 - 1)`` with ``z = s(s(s(rnd) ^ lo) ^ hi)``, ``s`` the
    splitmix64 hash: a counter-based rule. Edges whose re-pairings interact no longer step
    in lockstep (stepping all by 1 cycled at 1e6 points: two edges of six faces and two of
    four, period five), and the step depends only on the round and the edge, so the kernel's
    rounds (``manifold.hpp`` ``round_step``) draw the same steps however they number or visit
    the edges. (It replaced draws from numpy's seeded generator, which only numpy could
    reproduce.)

    Parameters
    ----------
    rnd : int
        The round, from 0.
    lo, hi : ndarray of int, shape (m,)
        The smaller and the larger vertex id of each edge.

    Returns
    -------
    ndarray of int64, shape (m,)
        The steps, in ``[1, 2**20 - 1]``.

    References
    ----------
    G. L. Steele, D. Lea and C. H. Flood, Fast splittable pseudorandom number generators,
    OOPSLA 2014, https://doi.org/10.1145/2660193.2660195 (splitmix64).
    """
    lo = np.asarray(lo, dtype=np.int64)
    if rnd < 2:
        return np.ones(len(lo), dtype=np.int64)
    z = _splitmix64(np.full(len(lo), rnd, dtype=np.uint64)) ^ lo.astype(np.uint64)
    z = _splitmix64(_splitmix64(z) ^ np.asarray(hi, dtype=np.int64).astype(np.uint64))
    return 1 + (z % np.uint64((1 << 20) - 1)).astype(np.int64)


def _pairs_kernel(kernel: Any, faces: NDArray[np.int64], face_cell: NDArray[np.integer],
                  cells: NDArray[np.integer], neighbors: NDArray[np.integer],
                  solid: NDArray[np.bool_]
                  ) -> tuple[NDArray[np.int64], NDArray[np.int64] | None,
                             tuple[NDArray[np.int64], NDArray[np.int64]], int,
                             Callable[[NDArray[np.int64]], NDArray[np.int64]],
                             NDArray[np.int64] | None] | None:
    """:func:`_pairs_numpy` by the kernel's one pass (``lab`` None when the fans are not a
    permutation: the caller runs :func:`fan_labels`), :func:`empty_twins` of half-edges on the
    same face map, and the first round's ``_crowded(faces, twin, lab, groups)`` (None without
    ``lab``); None without the kernel or when it refuses the tables (an index out
    of range: the numpy code then runs, as before)."""
    if kernel is None:
        return None
    fs, fcell = kernel_indices(faces, np.asarray(face_cell))
    cs, nb = kernel_indices(np.asarray(cells), np.asarray(neighbors))
    sol = np.ascontiguousarray(solid, dtype=bool)
    try:
        twin, lab, gh, gid, crowded, lost, local, fmap = kernel.manifold_pairs(fs, fcell, cs,
                                                                               nb, sol)
    except ValueError:
        return None

    def empty(h: NDArray[np.int64]) -> NDArray[np.int64]:
        """:func:`empty_twins` by the kernel, on the face map of the pairing."""
        try:
            return np.asarray(kernel.manifold_empty_twins(
                fs, fcell, cs, nb, sol, local, fmap, np.ascontiguousarray(h, dtype=np.int64)))
        except ValueError:  # cannot happen after the pairing passed: numpy's, as before
            fc = _Faces(faces, np.asarray(face_cell, dtype=np.int64),
                        np.asarray(cells, dtype=np.int64), np.asarray(neighbors, dtype=np.int64),
                        solid)
            return empty_twins(fc, h)
    return (np.asarray(twin), None if lab is None else np.asarray(lab),
            (np.asarray(gh), np.asarray(gid)), int(lost), empty,
            None if crowded is None else np.asarray(crowded))


def split_nonmanifold(faces: NDArray[np.int64], face_cell: NDArray[np.int64],
                      cells: NDArray[np.int64], neighbors: NDArray[np.int64],
                      solid: NDArray[np.bool_], *,
                      empty_twin: NDArray[np.int64] | None = None
                      ) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """A closed, oriented 2-manifold from the outward boundary faces of solid cells.

    Parameters
    ----------
    faces : ndarray of int, shape (F, 3)
        Every boundary face of the solid cells (each separates a solid cell from a non-solid
        one or from the outside), oriented outward; vertex ids as in ``cells``.
    face_cell : ndarray of int, shape (F,)
        The solid cell of each face.
    cells, neighbors : ndarray of int, shape (T, 4)
        The tetrahedralization: cells and the cell across the face opposite each vertex.
    solid : ndarray of bool, shape (T,)
    empty_twin : ndarray of int, shape (3 F,), optional
        The partner of every half-edge across its empty wedge (:func:`empty_twins`), at least
        at the edges of more than two faces, when the caller knows it without the non-solid
        cells: then ``cells`` may be the solid cells alone (their walks need nothing else).
        The tiled mesh passes it, from each tile's own triangulation (docs/scale.md).

    Returns
    -------
    new_faces : ndarray of int64, shape (F, 3)
        The same faces on new vertices (one per copy).
    vertex : ndarray of int64, shape (V,)
        The input vertex of each new vertex; copies of one vertex are consecutive, ordered
        by vertex id (so a mesh that needs no repair keeps the order of ``np.unique(faces)``).
    """
    faces = np.ascontiguousarray(faces, dtype=np.int64)
    if not len(faces):
        return faces.reshape(0, 3), np.zeros(0, dtype=np.int64)
    kernel = _kernel_repair()
    if empty_twin is None:  # (the one call walks the empty wedges in the given cells)
        whole = _repair_kernel(kernel, faces, face_cell, cells, neighbors, solid)
        if whole is not None:
            return whole
    n_vertices = int(faces.max()) + 1
    paired = _pairs_kernel(kernel, faces, face_cell, cells, neighbors, solid)
    empty: Callable[[NDArray[np.int64]], NDArray[np.int64]]
    first_bad: NDArray[np.int64] | None = None
    if paired is None:
        fc = _Faces(faces, np.asarray(face_cell, dtype=np.int64), cells, neighbors, solid)
        twin, lab, groups, lost = _pairs_numpy(fc, faces, n_vertices)

        def empty(h: NDArray[np.int64]) -> NDArray[np.int64]:
            return empty_twins(fc, h)
    else:
        twin, klab, groups, lost, empty, first_bad = paired
        # without the kernel's labels (a broken table), numpy's pointer doubling
        lab = fan_labels(faces, twin) if klab is None else klab
    if empty_twin is not None:
        given = np.asarray(empty_twin, dtype=np.int64)

        def empty(h: NDArray[np.int64]) -> NDArray[np.int64]:
            return given[h]
    if lost:  # cannot happen for a consistent table; never let it crash the mesh
        log.warning("%d half-edges found no consistent partner around their edge", lost)
    solid_pair = twin.copy()
    n_groups = int(groups[1].max()) + 1 if len(groups[1]) else 0
    choice = np.zeros(n_groups, dtype=np.int64)
    seen = np.zeros(0, dtype=np.int64)
    cyc = None
    check = groups
    src_of = faces.ravel()
    group_ends: tuple[NDArray[np.int64], NDArray[np.int64]] | None = None
    # Re-pairings at nearby edges interact (they share vertices): a stepping of every bad
    # edge's matching by the same amount can cycle in lockstep, so after the first step (the
    # empty-wedge rotation, which settles nearly all) the step is a hash of round and edge
    # (round_step; the kernel's rounds use the same).
    for rnd in range(MAX_ROUNDS):
        if rnd == 0 and first_bad is not None:
            bad = first_bad  # the kernel's, on the same twin, lab and groups
        else:
            bad = _crowded(faces, twin, lab, check)
        if not len(bad):
            break
        if cyc is None or not _all_in(bad, seen):
            # the cyclic order of the faces at every crowded edge seen so far
            seen = np.union1d(seen, bad)
            sel = np.isin(groups[1], seen)
            hs, gs = groups[0][sel], groups[1][sel]
            third = src_of[3 * (hs // 3) + (hs % 3 + 2) % 3]
            cyc = (hs, np.unique(gs), *_cyclic(hs, gs, solid_pair, empty(hs), third))
            cyc_gs = gs
            # What the rounds touch lies at the vertices of ``seen``: its corners (grouped by
            # vertex, to pick those of a few vertices) and the edges near them are passes over
            # all corners, made once per growth of ``seen``, not per round.
            vm = np.zeros(n_vertices, dtype=bool)
            vm[src_of[hs]] = True
            at_seen = np.flatnonzero(vm[src_of])
            by_vertex = at_seen[np.argsort(src_of[at_seen], kind="stable")]
            by_vertex_v = src_of[by_vertex]
            if group_ends is None:
                f0, k0 = np.divmod(groups[0], 3)
                group_ends = (src_of[groups[0]], faces[f0, (k0 + 1) % 3])
            near = vm[group_ends[0]] | vm[group_ends[1]]
            check_near = (groups[0][near], groups[1][near])
            nf0, nk0 = np.divmod(check_near[0], 3)
            near_ends = (src_of[check_near[0]], faces[nf0, (nk0 + 1) % 3])
        h0 = groups[0][np.searchsorted(groups[1], bad)]  # a half-edge of every bad edge
        a0, b0 = src_of[h0], faces[h0 // 3, (h0 % 3 + 1) % 3]
        choice[bad] += round_step(rnd, np.minimum(a0, b0), np.maximum(a0, b0))
        hs, ug, order, start, size = cyc
        # Re-match the bad edges only: every other edge of ``seen`` keeps the matching of its
        # choice, which it has already (the solid pairing is choice 0; an edge's half-edges
        # pair only among themselves), so matching all of ``seen`` would rewrite the same twins.
        pos = np.searchsorted(ug, bad)
        at, partner = _match(order, start[pos], size[pos], choice[bad])
        twin[hs[at]] = hs[partner]
        # Only the bad edges changed their pairing (every other edge of ``seen`` is matched
        # as before): relabel the fans at their vertices only, and check the edges there
        # (the others keep their labels, so their verdict; lab is this function's own array,
        # relabelled in place). The same labels and verdicts as relabelling all of ``seen``.
        moved = np.unique(src_of[hs[np.isin(cyc_gs, bad)]])
        lo = np.searchsorted(by_vertex_v, moved, side="left")
        hi = np.searchsorted(by_vertex_v, moved, side="right")
        corners = np.sort(by_vertex[_ranges(lo, hi)])
        _relabel_closed(twin, lab, corners, at_seen)
        vmoved = np.zeros(n_vertices, dtype=bool)
        vmoved[moved] = True
        pick = vmoved[near_ends[0]] | vmoved[near_ends[1]]
        check = (check_near[0][pick], check_near[1][pick])
    left = _crowded(faces, twin, lab, check)
    if len(left):
        log.warning("%d edges keep more than two faces after the repair", len(left))
    # Number the copies: by input vertex, then by first corner (the kernel checks that every
    # fan stays at its vertex; where one does not, _keep_fans_at_their_vertex first).
    if kernel is not None:
        try:
            numbered = kernel.manifold_number_copies(faces, lab)
            if numbered is None:
                lab = _keep_fans_at_their_vertex(faces.ravel(), lab, n_vertices)
                numbered = kernel.manifold_number_copies(faces, lab)
            if numbered is not None:
                return np.asarray(numbered[0]), np.asarray(numbered[1])
        except ValueError:
            pass  # labels that are not orbit roots (cannot happen): numpy's numbering
    lab = _keep_fans_at_their_vertex(faces.ravel(), lab, n_vertices)
    roots = np.flatnonzero(lab == np.arange(len(lab)))
    vert = faces.ravel()[roots]
    order = np.argsort(vert, kind="stable")
    rank = np.empty(len(lab), dtype=np.int64)
    rank[roots[order]] = np.arange(len(roots))
    return rank[lab].reshape(-1, 3), vert[order]
