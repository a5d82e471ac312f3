"""The boundary of an alpha shape as a :class:`~alphashape3d_plugins.mesh.TriangleMesh`.

Regularized mode: the regular triangles, i.e. the faces between a cell of the shape and a cell
outside it (or the outside of the hull), each oriented out of its solid cell
(:func:`~alphashape3d_plugins.orient.outward_flip`); with ``manifold=True`` the vertices where
the solid touches itself are split (:func:`~alphashape3d_plugins.manifold.split_nonmanifold`),
which makes a closed, oriented 2-manifold of the same faces. General mode adds the singular
triangles (sheets of no thickness), oriented per sheet
(:func:`~alphashape3d_plugins.orient.orient_sheets`).

Work is in proportion to the faces meshed: the regular rows, their cells, and the cells around
their edges; no pass over the whole spectrum beyond the shape's cached states.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from .backends import cells_oriented
from .manifold import _kernel_repair, split_nonmanifold
from .mesh import TriangleMesh
from .orient import cell_parity, orient_sheets, outward_flip
from .tables import INTERIOR, REGULAR, SINGULAR

if TYPE_CHECKING:
    from .shape import AlphaShape

__all__ = ["cell_boundary", "boundary_faces", "boundary_mesh"]


def _compact(faces: NDArray[np.int64], n: int) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """(used ids ascending, faces renumbered into them): ``np.unique`` without the sort."""
    used = np.zeros(n, dtype=bool)
    used[faces.ravel()] = True
    ids = np.flatnonzero(used)
    slot = np.empty(n, dtype=np.int64)
    slot[ids] = np.arange(len(ids))
    return ids, slot[faces]


def cell_boundary(cells: NDArray[np.int64], neighbors: NDArray[np.int64],
                  solid: NDArray[np.bool_]
                  ) -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.int64]]:
    """The faces of a set of solid cells that bound it, from the cells alone.

    Parameters
    ----------
    cells, neighbors : ndarray of int, shape (T, 4)
        Tetrahedra and the cell across the face opposite each vertex (-1 on the hull).
    solid : ndarray of bool, shape (T,)

    Returns
    -------
    triangles : ndarray of int64, shape (F, 3)
        Every face between a solid cell and a non-solid one or the outside (as given by the
        cell's row, not oriented).
    triangle_cells, triangle_opposite : ndarray of int64, shape (F, 2)
        The solid cell first, then the other cell (-1: the outside); the vertex of each
        opposite the face (-1 for the outside).
    """
    sc = np.flatnonzero(solid)
    nb = neighbors[sc]
    out = (nb < 0) | ~solid[np.maximum(nb, 0)]
    c, j = np.nonzero(out)
    cell = sc[c]
    other = nb[c, j]
    rows = cells[cell]
    keep = np.array([[1, 2, 3], [0, 2, 3], [0, 1, 3], [0, 1, 2]])[j]
    tri = np.take_along_axis(rows, keep, axis=1)
    opp_other = np.full(len(cell), -1, dtype=np.int64)
    inner = other >= 0
    orow = cells[other[inner]]
    opp_other[inner] = orow.sum(axis=1) - tri[inner].sum(axis=1)
    return (tri.astype(np.int64), np.c_[cell, other].astype(np.int64),
            np.c_[rows[np.arange(len(cell)), j], opp_other].astype(np.int64))


def boundary_faces(triangles: NDArray[np.int64], triangle_cells: NDArray[np.int64],
                   triangle_opposite: NDArray[np.int64], cells: NDArray[np.int64],
                   neighbors: NDArray[np.int64], solid: NDArray[np.bool_],
                   points: NDArray[np.float64], rho: NDArray[np.float64] | None = None,
                   *, oriented: bool = False) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """Outward boundary faces of the solid cells, and the solid cell of each.

    Parameters
    ----------
    triangles : ndarray of int, shape (F, 3)
        Triangles separating a solid cell from a non-solid cell or from the outside.
    triangle_cells, triangle_opposite : ndarray of int, shape (F, 2)
        Their two cells (-1: the outside) and the vertex of each opposite the triangle.
    cells, neighbors : ndarray of int, shape (T, 4)
    solid : ndarray of bool, shape (T,)
    points : ndarray of float64, shape (n, 3)
    rho : ndarray of float64, shape (T,), optional
        Circumradii of the cells (a cheap screen for flat cells, see ``orient.cell_parity``).
    oriented : bool
        The cells' rows are in one consistent orientation (every backend's spectrum,
        ``backends.cells_oriented``): no flat-cell pass (``orient.outward_flip``).

    Returns
    -------
    faces : ndarray of int64, shape (F, 3)
        The triangles, reversed where needed so that their normals point out of the solid.
    face_cell : ndarray of int64, shape (F,)
    """
    t0 = triangle_cells[:, 0]
    side = (~solid[t0]).astype(np.int64)  # 0: the first cell is the solid one
    ar = np.arange(len(triangles))
    cell = triangle_cells[ar, side]
    opp = triangle_opposite[ar, side]
    faces = np.array(triangles, dtype=np.int64, copy=True)
    turn = outward_flip(faces, cell, opp, cells, neighbors, points, rho, oriented=oriented)
    faces[turn] = faces[turn][:, [0, 2, 1]]
    return faces, cell


def _outward_rows_kernel(rows: NDArray[np.int64], tri_vertices: NDArray[np.integer],
                         tri_tetra: NDArray[np.integer], tri_opposite: NDArray[np.integer],
                         cells: NDArray[np.integer], solid: NDArray[np.bool_]
                         ) -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.int64]] | None:
    """The triangles ``rows`` of the spectrum's tables as :func:`boundary_faces` makes them
    before the flat-cell pass (turned out of their solid cell by the cell's vertex order), and
    their solid cell and its opposite vertex, in one kernel pass (no gathers of the rows); None
    without the kernel or on tables of mixed index dtypes (then :func:`boundary_faces`)."""
    kernel = _kernel_repair()
    tables = (tri_vertices, tri_tetra, tri_opposite, cells)
    if kernel is None or not hasattr(kernel, "outward_faces") or len(
            {t.dtype for t in tables}) != 1 or tables[0].dtype not in (np.int32, np.int64):
        return None
    try:
        faces, cell, opp = kernel.outward_faces(
            np.ascontiguousarray(rows, dtype=np.int64),
            *(np.ascontiguousarray(t) for t in tables), np.ascontiguousarray(solid, dtype=bool))
    except ValueError:
        return None
    return np.asarray(faces), np.asarray(cell), np.asarray(opp)


def boundary_mesh(shape: AlphaShape, *, mode: str = "regularized", manifold: bool = True
                  ) -> TriangleMesh:
    """The shape's boundary as a :class:`TriangleMesh` (see ``AlphaShape.mesh``).

    Never raises on a valid shape: with ``manifold=True`` the regular part is a closed,
    oriented 2-manifold whose enclosed volume is the shape's volume.
    """
    spec = shape.spectrum
    tri = spec.triangles
    tet = spec.tetrahedra
    state = shape.triangles.state
    rows = np.flatnonzero(state == REGULAR)
    solid = shape.tetrahedra.state == INTERIOR
    oriented = cells_oriented(getattr(spec, "backend", ""))
    found = _outward_rows_kernel(rows, tri.vertices, tri.tetrahedra, tri.opposite, tet.vertices,
                                 solid)
    if found is None:
        faces, cell = boundary_faces(tri.vertices[rows], tri.tetrahedra[rows],
                                     tri.opposite[rows], tet.vertices, tet.neighbors, solid,
                                     spec.points, tet.rho, oriented=oriented)
    else:
        faces, cell, _ = found
        if not oriented:  # flat cells: the turn is (into the cell) ^ parity, as outward_flip
            turn = cell_parity(tet.vertices, tet.neighbors, spec.points, cell, tet.rho)
            faces[turn] = faces[turn][:, [0, 2, 1]]
    # a vertex of every face (the component of a face is that of each of its vertices; the
    # turned faces keep the table's first vertex, so this is tri.vertices[rows, 0])
    face_vertex = faces[:, 0]
    cls = np.full(len(rows), REGULAR, dtype=np.uint8)
    coords = spec.points
    if manifold and len(faces):
        faces_ids, vertex_ids = split_nonmanifold(faces, cell, tet.vertices, tet.neighbors,
                                                  solid)
    else:
        vertex_ids, faces_ids = _compact(faces, spec.n_points)
    if mode == "general":
        srows = np.flatnonzero(state == SINGULAR)
        if len(srows):
            sfaces = orient_sheets(tri.vertices[srows], coords)
            # Singular faces reuse the regular part's vertex (its first copy) where shared.
            slot = np.full(spec.n_points, -1, dtype=np.int64)
            slot[vertex_ids[::-1]] = np.arange(len(vertex_ids))[::-1]
            new_ids = np.setdiff1d(np.unique(sfaces), vertex_ids)
            slot[new_ids] = len(vertex_ids) + np.arange(len(new_ids))
            faces_ids = np.r_[faces_ids, slot[sfaces]]
            vertex_ids = np.r_[vertex_ids, new_ids]
            rows = np.r_[rows, srows]
            face_vertex = np.r_[face_vertex, tri.vertices[srows, 0]]
            cls = np.r_[cls, np.full(len(srows), SINGULAR, dtype=np.uint8)]
    comp = shape.components
    attrs = getattr(spec, "point_attributes", None) or {}
    normals = attrs.get("normals")
    colors = attrs.get("colors")
    return TriangleMesh(
        vertices=coords[vertex_ids],
        faces=faces_ids,
        vertex_ids=vertex_ids,
        face_class=cls,
        face_alpha=np.where(tri.attached[rows], tri.mu[rows], tri.rho[rows]),
        face_component=comp[face_vertex],
        vertex_component=comp[vertex_ids],
        vertex_normals=None if normals is None else normals[vertex_ids],
        vertex_colors=None if colors is None else colors[vertex_ids],
        alpha=shape.alpha,
    )
