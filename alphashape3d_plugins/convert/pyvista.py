"""pyvista <-> neutral mesh. pyvista (and VTK) is imported on use only.

This module plus its entry in ``convert/__init__.py`` is all it took to add pyvista as a host
(issue 12's seam): the input door, ``convert()``, ``TriangleMesh.to_pyvista`` and the pictures
find it through the registry.

What is carried where (pyvista 0.43+):

- ``pyvista.PolyData``: ``points`` float64 bit-exact, triangle ``faces`` in the same order and
  winding (``regular_faces``); ``point_data``: ``"Normals"`` (the input cloud's normals,
  float64, made the active normals), ``"colors"`` (float64 RGB in [0, 1], exact),
  ``"input_index"`` (int64), ``"component"`` (int64); ``cell_data``: ``"Normals"`` (unit face
  normals), ``"alpha"`` (float64), ``"em_class"`` (uint8), ``"component"`` (int64),
  ``"colors"`` (face colours, with ``color_by="component"``); ``field_data``: ``"alpha"``
  (the alpha the mesh was extracted at) and our verdicts ``"is_watertight"``,
  ``"is_manifold"``, ``"is_winding_consistent"`` (VTK keeps field data in ``.vtk`` / ``.vtp``
  files; ``PolyData.clean()`` merges the vertices ``manifold=True`` split, see
  ``docs/pyvista.md``).
- a point cloud: a ``PolyData`` of vertex cells with the same point data.
- :func:`to_pyvista_grid`: the interior tetrahedra of an alpha shape as an
  ``UnstructuredGrid`` (cells ``VTK_TETRA``, positively oriented; ``cell_data["rho"]``,
  ``["component"]``; ``point_data["input_index"]``).

:func:`from_pyvista` reads a ``PolyData`` (polygons are triangulated first, which renumbers
nothing but splits each polygon into triangles) or the points of an ``UnstructuredGrid``.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..mesh import TriangleMesh
from ..tables import INTERIOR
from ..util.optional import require
from .hosts import Host
from .neutral import ColorBy, colored, face_colors, host_attributes, make_mesh, type_name

__all__ = ["to_pyvista", "cloud_to_pyvista", "to_pyvista_grid", "from_pyvista",
           "points_from_pyvista", "HOST"]

_VERDICTS = ("is_watertight", "is_manifold", "is_winding_consistent")


def _pv() -> Any:
    # pyvista is imported on use: the core must import without it (and VTK takes ~1 s)
    return require("pyvista", extra="pyvista")


def _kind(obj: Any) -> str:
    return type_name(obj, ("PolyData", "UnstructuredGrid"),
                     "a pyvista PolyData or UnstructuredGrid")


def points_from_pyvista(obj: Any) -> NDArray[np.float64]:
    """The points of a ``PolyData`` or ``UnstructuredGrid``, shape (n, 3) float64."""
    _kind(obj)
    if obj.n_points == 0:
        return np.empty((0, 3))
    return np.array(obj.points, dtype=np.float64).reshape(-1, 3)


def _point_data(out: Any, mesh: TriangleMesh, vattr: dict[str, NDArray]) -> None:
    if mesh.vertex_normals is not None:
        out.point_data["Normals"] = np.array(mesh.vertex_normals)
        out.point_data.active_normals_name = "Normals"
    if mesh.vertex_colors is not None:
        out.point_data["colors"] = np.array(mesh.vertex_colors)
    for key, arr in vattr.items():
        out.point_data[key] = np.array(arr)


def to_pyvista(mesh: TriangleMesh, *, color_by: ColorBy = None) -> Any:
    """The mesh as a ``pyvista.PolyData`` of triangles (attributes as in the module docstring).

    Parameters
    ----------
    mesh : TriangleMesh
    color_by : {None, "component"}
        Colour vertices (``point_data["colors"]``) and faces (``cell_data["colors"]``) by
        component.

    Returns
    -------
    pyvista.PolyData
        Points bit-exact, faces in the same order and winding; an empty PolyData for V = 0.

    Raises
    ------
    ImportError
        pyvista is not installed (``pip install "alphashape3d-plugins[pyvista]"``).
    """
    pv = _pv()
    mesh = colored(mesh, color_by)
    if mesh.n_vertices == 0:
        return pv.PolyData()
    if mesh.n_faces:
        out = pv.PolyData.from_regular_faces(np.array(mesh.vertices), np.array(mesh.faces))
    else:  # vertices only: one vertex cell each, as pyvista builds a cloud
        out = pv.PolyData(np.array(mesh.vertices))
    vattr, fattr = host_attributes(mesh)
    _point_data(out, mesh, vattr)
    if mesh.n_faces:
        out.cell_data["Normals"] = np.array(mesh.face_normals)
        fc = face_colors(mesh)
        if fc is not None:
            out.cell_data["colors"] = fc
        for key, arr in fattr.items():
            out.cell_data[key] = np.array(arr)
        for key in _VERDICTS:
            out.field_data[key] = np.array([bool(getattr(mesh, key))])
    if mesh.alpha is not None:
        out.field_data["alpha"] = np.array([float(mesh.alpha)])
    return out


def cloud_to_pyvista(mesh: TriangleMesh, *, color_by: ColorBy = None) -> Any:
    """The vertices of ``mesh`` (normals, colours) as a ``PolyData`` point cloud (one vertex
    cell per point, so that it renders as points)."""
    pv = _pv()
    mesh = colored(mesh, color_by)
    if mesh.n_vertices == 0:
        return pv.PolyData()
    out = pv.PolyData(np.array(mesh.vertices))
    _point_data(out, mesh, {})
    return out


def to_pyvista_grid(shape: Any) -> Any:
    """The interior (solid) tetrahedra of an alpha shape as a ``pyvista.UnstructuredGrid``.

    Parameters
    ----------
    shape : AlphaShape
        Any object with ``points`` (n, 3), ``tetrahedra.vertices`` (T, 4),
        ``tetrahedra.state``, ``tetrahedra.rho`` and ``components`` (n,).

    Returns
    -------
    pyvista.UnstructuredGrid
        The points that some interior tetrahedron uses (bit-exact, ``point_data
        ["input_index"]`` gives their rows in the input), cells ``VTK_TETRA`` in the
        spectrum's order, ``cell_data["rho"]`` (circumradius) and ``["component"]``. Its
        volume (``grid.volume``) is ``shape.volume``.
    """
    pv = _pv()
    tets = shape.tetrahedra
    keep = np.asarray(tets.state) == INTERIOR
    cells = np.asarray(tets.vertices)[keep]
    used, local = np.unique(cells.ravel(), return_inverse=True)
    local = local.reshape(-1, 4)
    conn = np.column_stack([np.full(len(local), 4, dtype=np.int64), local]).ravel()
    ctype = np.full(len(local), pv.CellType.TETRA, dtype=np.uint8)
    grid = pv.UnstructuredGrid(conn, ctype, np.array(shape.points)[used])
    grid.point_data["input_index"] = used.astype(np.int64)
    grid.cell_data["rho"] = np.asarray(tets.rho)[keep]
    comp = np.asarray(shape.components)
    grid.cell_data["component"] = comp[cells[:, 0]] if len(cells) else np.empty(0, np.int64)
    grid.field_data["alpha"] = np.array([float(shape.alpha)])
    return grid


def _n_polygons(poly: Any) -> int:
    # VTK's own count of polygons: pyvista's n_faces changed meaning across versions
    return int(poly.GetNumberOfPolys())


def from_pyvista(obj: Any) -> TriangleMesh:
    """A neutral mesh from a ``pyvista.PolyData`` (its triangles; polygons are triangulated,
    lines and strips ignored) or an ``UnstructuredGrid`` (its points: a cloud, as open3d's
    ``TetraMesh``). A PolyData without polygons is a point cloud (``extra["point_cloud"]``).

    Raises
    ------
    ValueError
        Another type.
    """
    kind = _kind(obj)
    points = points_from_pyvista(obj)
    pdata = obj.point_data
    normals = np.array(pdata["Normals"], dtype=np.float64) if "Normals" in pdata else None
    colors = None
    if "colors" in pdata:
        c = np.asarray(pdata["colors"])
        colors = (c[:, :3].astype(np.float64) / 255.0 if c.dtype.kind in "ui"
                  else c[:, :3].astype(np.float64))
    vattr = {k: np.asarray(pdata[k]) for k in ("input_index", "component") if k in pdata}
    if kind == "UnstructuredGrid" or _n_polygons(obj) == 0:
        return make_mesh(points, np.empty((0, 3)), normals=normals, colors=colors,
                         vertex_attributes=vattr if kind == "PolyData" else None,
                         point_cloud=True)
    poly = obj if obj.is_all_triangles else obj.triangulate()
    faces = np.asarray(poly.regular_faces, dtype=np.int64)
    cdata = poly.cell_data
    n_cells = poly.n_cells
    fattr = {k: np.asarray(cdata[k]) for k in ("alpha", "em_class", "component")
             if k in cdata and len(cdata[k]) == n_cells == len(faces)}
    alpha = None
    if "alpha" in obj.field_data and np.size(obj.field_data["alpha"]) == 1:
        alpha = float(np.asarray(obj.field_data["alpha"]).ravel()[0])
    return make_mesh(points, faces, vertex_attributes=vattr, face_attributes=fattr,
                     normals=normals, colors=colors, alpha=alpha)


HOST = Host(
    name="pyvista", extra="pyvista", modules=("pyvista",),
    types="a pyvista PolyData / UnstructuredGrid",
    to_mesh=to_pyvista, to_cloud=cloud_to_pyvista, from_object=from_pyvista,
    points=points_from_pyvista)
