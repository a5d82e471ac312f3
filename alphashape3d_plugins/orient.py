"""Orientation of triangles against the cells of a tetrahedralization, arrays in, arrays out.

A boundary face of a union of tetrahedra points out of its solid cell. That is read off the
cell's vertex order (exact, no coordinates): :func:`faces_into` says whether a triangle with a
given opposite vertex faces into a positively oriented cell. Every spectrum's cells are in one
consistent orientation (the builders call :func:`~alphashape3d_plugins.delaunay.orient_cells`:
by the determinant's sign where it is reliable, by the neighbours across shared faces for
flat cells and for the slivers a float64 triangulation folds over). For rows oriented by their
signs alone, :func:`cell_parity` gives the cells below that trust level the orientation
consistent with their neighbours (the same rule, locally), so that every boundary face is
oriented consistently with every other.

:func:`orient_sheets` orients the faces of open sheets (the singular triangles of the general
mode), where there is no cell to read an orientation from.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from .delaunay import ORIENT_TRUST, _inversions_odd, _mismatch, cell_quality, signed_volumes6
from .mesh import half_edges

__all__ = ["faces_into", "cell_parity", "outward_flip", "orient_sheets"]


def faces_into(cells: NDArray[np.int64], tri: NDArray[np.int64], opposite: NDArray[np.int64]
               ) -> NDArray[np.bool_]:
    """True where the triangle ``(a, b, c)`` faces into its cell.

    Parameters
    ----------
    cells : ndarray of int, shape (k, 4)
        The cell of every triangle, positively oriented.
    tri : ndarray of int, shape (k, 3)
        Triangles, each a face of its cell.
    opposite : ndarray of int, shape (k,)
        The cell's vertex opposite the triangle.

    Returns
    -------
    ndarray of bool, shape (k,)
        True where ``(a, b, c, opposite)`` is an even permutation of the cell's row, i.e. the
        normal ``(b - a) x (c - a)`` points to ``opposite``. Exact (no coordinates).
    """
    # the parity of (a, b, c, opposite) is that of (a, b, c) and of the vertices after
    # the opposite one: no (k, 4) sequence is formed
    odd = _inversions_odd(cells) ^ _inversions_odd(tri)
    for j in range(3):
        odd ^= tri[:, j] > opposite
    return ~odd


def cell_parity(cells: NDArray[np.int64], neighbors: NDArray[np.int64],
                points: NDArray[np.float64], which: NDArray[np.int64],
                rho: NDArray[np.float64] | None = None) -> NDArray[np.bool_]:
    """For the cells ``which``: True where the row's order is *negatively* oriented in the
    triangulation's consistent orientation (only cells of quality below ``TOL.orient_trust``
    can be: flat cells and folded slivers, see ``delaunay.orient_cells``; all False for a
    spectrum's tables, which are consistently oriented already).

    Cells above the trust level are taken as positive (their determinant's sign is reliable).
    Any other cell takes the orientation consistent with an already known neighbour across a
    shared face:
    two cells sharing a face are consistently oriented when replacing the vertex opposite the
    face in one row by the other cell's opposite vertex gives an odd permutation of the other
    row. Rounds spread from non-flat cells into clusters of flat ones (a few rounds; work in
    proportion to the cells met below the trust level). A cluster with no trusted neighbour
    keeps its rows.

    Parameters
    ----------
    cells, neighbors : ndarray of int, shape (T, 4)
        The tetrahedra (rows of ``points``) and the cell across the face opposite each vertex
        (-1 on the hull).
    points : ndarray of float64, shape (n, 3)
    which : ndarray of int, shape (k,)
        Rows of ``cells`` to answer for.
    rho : ndarray of float64, shape (T,), optional
        Circumradius of every cell: screens out the cells that cannot be flat cheaply.
    """
    which = np.asarray(which, dtype=np.int64)
    if not len(which):
        return np.zeros(0, dtype=bool)
    # Cheap screen first: every edge of a cell is at most its circumdiameter, so a cell below
    # the trust level has |det| <= ORIENT_TRUST (2 rho)^3 with rho its circumradius (inf or
    # huge when flat), and the full scale-free test runs on the few cells that pass the screen.
    det6 = signed_volumes6(points, cells[which])
    if rho is not None:
        screen = ~(np.abs(det6) > ORIENT_TRUST * (2.0 * rho[which]) ** 3)
    else:
        screen = np.ones(len(which), dtype=bool)
    if not screen.any():
        return np.zeros(len(which), dtype=bool)
    todo = np.unique(which[screen])
    flat = ~(cell_quality(points, cells[todo]) > ORIENT_TRUST)  # "flat": not trusted
    if not flat.any():
        return np.zeros(len(which), dtype=bool)
    # state: -1 not looked at, 0 / 1 known parity, 2 flat with unknown parity
    known = np.full(len(cells), -1, dtype=np.int8)
    known[todo] = np.where(flat, 2, 0)
    unknown = todo[flat]
    for _ in range(64):
        if not len(unknown):
            break
        nb = neighbors[unknown]
        look = np.unique(nb[nb >= 0])
        look = look[known[look] == -1]
        if len(look):
            lf = ~(cell_quality(points, cells[look]) > ORIENT_TRUST)
            known[look] = np.where(lf, 2, 0)
            unknown = np.r_[unknown, look[lf]]
            nb = neighbors[unknown]
        ok = (nb >= 0) & np.isin(known[np.maximum(nb, 0)], (0, 1))
        has = ok.any(axis=1)
        if not has.any():
            if not len(look):
                break  # no progress: a cluster without trusted neighbours
            continue
        u = unknown[has]
        j = np.argmax(ok[has], axis=1)
        w = nb[has, j]
        known[u] = (known[w] ^ _mismatch(cells, u, j, w)).astype(np.int8)
        unknown = unknown[~has]
    return known[which] == 1


def outward_flip(faces: NDArray[np.int64], face_cell: NDArray[np.int64],
                 face_opposite: NDArray[np.int64], cells: NDArray[np.int64],
                 neighbors: NDArray[np.int64], points: NDArray[np.float64],
                 rho: NDArray[np.float64] | None = None, *, oriented: bool = False
                 ) -> NDArray[np.bool_]:
    """True where a boundary face, as given, points *into* its solid cell (so it must be
    reversed to point out of the solid).

    Parameters
    ----------
    faces : ndarray of int, shape (F, 3)
        Boundary triangles (rows of ``points``).
    face_cell : ndarray of int, shape (F,)
        The solid cell of each face (the one inside the shape).
    face_opposite : ndarray of int, shape (F,)
        That cell's vertex opposite the face.
    cells, neighbors : ndarray of int, shape (T, 4)
        All tetrahedra, positively oriented, and their neighbours (-1 on the hull).
    points : ndarray of float64, shape (n, 3)
        Coordinates (used only to find flat cells, see :func:`cell_parity`).
    rho : ndarray of float64, shape (T,), optional
        Circumradii, to screen the cells cheaply (see :func:`cell_parity`).
    oriented : bool
        The cells' rows are known to be in one consistent orientation (a spectrum of any
        backend: ``backends.cells_oriented``), so :func:`cell_parity` is all False and is
        skipped: the same result without the determinant of every solid cell.

    Returns
    -------
    ndarray of bool, shape (F,)
        Exact for every face whose solid cell is not flat; work in proportion to ``F``.
    """
    into = faces_into(cells[face_cell], faces, face_opposite)
    if oriented:
        return into
    return into ^ cell_parity(cells, neighbors, points, face_cell, rho)


def orient_sheets(faces: NDArray[np.int64], coords: NDArray[np.float64]) -> NDArray[np.int64]:
    """Orient faces consistently across edges shared by exactly two of them, per connected
    sheet (a spanning tree from each sheet, parities by pointer jumping); each sheet is then
    turned so that its normals point away from its centroid on balance (outward when closed).

    Parameters
    ----------
    faces : ndarray of int, shape (F, 3)
        Rows of ``coords``.
    coords : ndarray of float64, shape (n, 3)

    Returns
    -------
    ndarray of int64, shape (F, 3)
        The faces, some with two vertices swapped.
    """
    nf = len(faces)
    if nf == 0:
        return faces
    # scipy.sparse on use (the singular sheets of the general mode only): ``import
    # alphashape3d_plugins`` does not pay its 0.3 s (issue 14).
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import breadth_first_order, connected_components

    order, starts, counts, src, dst = half_edges(faces, len(coords))
    two = starts[counts == 2]
    h1, h2 = order[two], order[two + 1]
    f1, f2 = h1 // 3, h2 // 3
    flip = (src[h1] == src[h2]).astype(np.int8)  # same direction: one of them must turn
    g = coo_matrix((flip + 1, (f1, f2)), shape=(nf + 1, nf + 1)).tocsr()
    g = g + g.T
    n_sheets, sheet = connected_components(g[:nf, :nf], directed=False)
    reps = np.unique(sheet[:nf], return_index=True)[1]
    root = nf
    g = g.tolil()
    g[root, reps] = 1
    g[reps, root] = 1
    g = g.tocsr()
    _, pred = breadth_first_order(g, root, directed=False, return_predecessors=True)
    nodes = np.arange(nf)
    par = pred[:nf]
    rel = np.asarray(g[nodes, np.maximum(par, 0)]).ravel().astype(np.int8) - 1
    rel[par == root] = 0
    acc = rel.copy()
    anc = np.where(par == root, root, par)
    acc = np.r_[acc, 0]
    anc = np.r_[anc, root]
    while (anc[:nf] != root).any():
        acc = acc ^ acc[anc]
        anc = anc[anc]
    out = np.array(faces, dtype=np.int64, copy=True)
    turn = acc[:nf].astype(bool)
    out[turn] = out[turn][:, [0, 2, 1]]
    # Each sheet: normals away from its centroid on balance.
    p = coords[out]
    cen = np.zeros((n_sheets, 3))
    np.add.at(cen, sheet, p.mean(axis=1))
    cen /= np.bincount(sheet, minlength=n_sheets)[:, None]
    rel_p = p - cen[sheet][:, None, :]
    signed = np.einsum("ij,ij->i", np.cross(rel_p[:, 1], rel_p[:, 2]), rel_p[:, 0])
    sheet_sign = np.bincount(sheet, weights=signed, minlength=n_sheets)
    turn = sheet_sign[sheet] < 0
    out[turn] = out[turn][:, [0, 2, 1]]
    return out
