"""open3d <-> neutral mesh. open3d is imported on use only.

What is carried where (open3d 0.17+):

- legacy ``open3d.geometry.TriangleMesh``: vertices (float64, bit-exact), triangles (int32),
  vertex normals and colours (float64, exact), triangle normals (unit, computed). The legacy
  mesh has no slot for named per-face or per-vertex scalars: the E–M attributes (input index,
  components, class, entry alpha) are **not** carried; use ``tensor=True``.
- ``open3d.t.geometry.TriangleMesh``, in open3d's tensor conventions: ``vertex.positions``,
  ``vertex.normals``, ``vertex.colors``, ``triangle.normals`` and ``triangle.colors`` in the
  float dtype asked for (``dtype=``: Float64 by default, so that float64 coordinates stay
  bit-exact; the open3d front end passes the input cloud's dtype, so a Float32 cloud gives a
  Float32 mesh that ``RaycastingScene.add_triangles`` takes), ``triangle.indices`` Int64
  (``index_dtype="int32"`` on request: both are what open3d's tensor filters accept), and
  the named attributes as (N, 1) columns, as open3d's own per-element scalars:
  ``vertex.input_index`` Int64, ``vertex.component`` Int64, ``triangle.alpha`` Float64,
  ``triangle.em_class`` UInt8, ``triangle.component`` Int64.
- point clouds (legacy and tensor): points, normals, colours.

Face colours (``color_by="component"``): ``triangle.colors`` on the tensor mesh; the legacy
mesh has no per-triangle colour, so only its vertex colours show the components.

open3d's own checks on a manifold mesh: where the solid pinches, ``manifold=True`` splits a
vertex into coincident copies. ``is_watertight()`` then reports False because
``is_self_intersecting()`` counts two triangles that touch only at coincident copies as
intersecting, and ``get_volume()`` raises. open3d meshes have no metadata slot to carry our
verdict: ask :func:`alphashape3d_plugins.convert.watertight_report` (which reads the open3d
mesh's own triangles) instead (see ``docs/open3d.md``).
"""

from __future__ import annotations

import logging
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..mesh import TriangleMesh
from ..util.optional import require
from .hosts import Host
from .neutral import (
    ColorBy,
    check_int32,
    colored,
    face_colors,
    host_attributes,
    make_mesh,
    type_name,
)

__all__ = ["to_open3d", "cloud_to_open3d", "from_open3d", "points_from_open3d", "is_tensor",
           "tensor_dtype", "HOST"]

_FLOATS = {"float64": np.float64, "float32": np.float32}
_INDICES = {"int64": np.int64, "int32": np.int32}

log = logging.getLogger(__name__)


def _o3d() -> Any:
    # open3d is imported on use: the core must import without it
    return require("open3d", extra="open3d")


def tensor_dtype(obj: Any) -> str | None:
    """``"float32"`` or ``"float64"``: the position dtype of an ``open3d.t.geometry`` cloud or
    mesh (None for anything else, or another dtype)."""
    if not is_tensor(obj):
        return None
    attrs = obj.point if type(obj).__name__ == "PointCloud" else obj.vertex
    if "positions" not in attrs:
        return None
    name = str(attrs["positions"].dtype).lower()
    return name if name in _FLOATS else None


def _pick(value: Any, table: dict[str, Any], what: str) -> Any:
    key = np.dtype(value).name if not isinstance(value, str) else value.lower()
    if key not in table:
        raise ValueError(f"{what} must be one of {tuple(table)}, got {value!r}")
    return table[key]


def is_tensor(obj: Any) -> bool:
    """True for ``open3d.t.geometry`` objects."""
    return ".t." in (type(obj).__module__ or "") + "."


def _kind(obj: Any) -> str:
    expected = ("an open3d PointCloud or TriangleMesh (legacy or open3d.t.geometry) or a "
                "legacy TetraMesh")
    names = ("PointCloud", "TriangleMesh") if is_tensor(obj) else (
        "PointCloud", "TriangleMesh", "TetraMesh")
    return type_name(obj, names, expected)


def _w(arr: Any, dtype: Any = np.float64) -> NDArray:
    """A writeable C-contiguous copy (open3d refuses read-only buffers)."""
    return np.array(arr, dtype=dtype, order="C", copy=True)


def _np(tensor: Any) -> NDArray:
    """A tensor of any device as a numpy array (a copy)."""
    if not tensor.is_cpu:
        tensor = tensor.cpu()
    return np.array(tensor.numpy())


def _tensor_colors(tensor: Any) -> NDArray[np.float64]:
    arr = _np(tensor)
    if arr.dtype.kind in "ui":  # 8- or 16-bit colours
        return arr.astype(np.float64) / float(np.iinfo(arr.dtype).max)
    return arr.astype(np.float64)


def points_from_open3d(obj: Any) -> NDArray[np.float64]:
    """The points of a cloud, or the vertices of a mesh, shape (n, 3) float64."""
    kind = _kind(obj)
    if is_tensor(obj):
        attrs = obj.point if kind == "PointCloud" else obj.vertex
        if "positions" not in attrs:
            return np.empty((0, 3))
        return _np(attrs["positions"]).astype(np.float64).reshape(-1, 3)
    data = obj.points if kind == "PointCloud" else obj.vertices
    return np.asarray(data, dtype=np.float64).reshape(-1, 3).copy()


def _legacy_normals_colors(obj: Any, kind: str) -> tuple[Any, Any]:
    if kind == "PointCloud":
        has_n, has_c, n, c = obj.has_normals(), obj.has_colors(), obj.normals, obj.colors
    elif kind == "TriangleMesh":
        has_n, has_c = obj.has_vertex_normals(), obj.has_vertex_colors()
        n, c = obj.vertex_normals, obj.vertex_colors
    else:
        return None, None
    return (np.asarray(n, dtype=np.float64).copy() if has_n else None,
            np.asarray(c, dtype=np.float64).copy() if has_c else None)


def from_open3d(obj: Any) -> TriangleMesh:
    """A neutral mesh from an open3d point cloud or triangle mesh (legacy or tensor).

    A point cloud (or a ``TetraMesh``) gives a mesh with no faces and
    ``extra["point_cloud"] = True``. Named tensor attributes (``input_index``, ``component``,
    ``alpha``, ``em_class``) are read back into the neutral fields.

    Raises
    ------
    ValueError
        For another open3d type.
    """
    kind = _kind(obj)
    points = points_from_open3d(obj)
    if not is_tensor(obj):
        normals, colors = _legacy_normals_colors(obj, kind)
        faces = (np.asarray(obj.triangles, dtype=np.int64) if kind == "TriangleMesh"
                 else np.empty((0, 3), dtype=np.int64))
        return make_mesh(points, faces, normals=normals, colors=colors,
                         point_cloud=kind != "TriangleMesh")
    attrs = obj.point if kind == "PointCloud" else obj.vertex
    normals = _np(attrs["normals"]).astype(np.float64) if "normals" in attrs else None
    colors = _tensor_colors(attrs["colors"]) if "colors" in attrs else None
    if kind == "PointCloud":
        return make_mesh(points, np.empty((0, 3)), normals=normals, colors=colors,
                         point_cloud=True)
    tri = obj.triangle
    faces = _np(tri["indices"]) if "indices" in tri else np.empty((0, 3), dtype=np.int64)
    vattr = {k: _np(attrs[k]) for k in ("input_index", "component") if k in attrs}
    fattr = {k: _np(tri[k]) for k in ("alpha", "em_class", "component") if k in tri}
    return make_mesh(points, faces, vertex_attributes=vattr, face_attributes=fattr,
                     normals=normals, colors=colors)


def to_open3d(mesh: TriangleMesh, *, tensor: bool = False, dtype: Any = "float64",
              index_dtype: Any = "int64", color_by: ColorBy = None) -> Any:
    """The mesh as ``open3d.geometry.TriangleMesh`` (``tensor=True``: ``open3d.t.geometry``).

    Parameters
    ----------
    mesh : TriangleMesh
        Neutral mesh; vertices (V, 3) float64, faces (F, 3).
    tensor : bool
        Return the tensor mesh, which also carries the named attributes (module docstring).
    dtype : {"float64", "float32"}
        Tensor mesh only: dtype of positions, normals and colours (float32 rounds).
    index_dtype : {"int64", "int32"}
        Tensor mesh only: dtype of ``triangle.indices``.
    color_by : {None, "component"}
        Colour vertices (and, on the tensor mesh, triangles) by component.

    Returns
    -------
    open3d.geometry.TriangleMesh or open3d.t.geometry.TriangleMesh
        Vertices bit-exact, faces in the same order and winding; an empty mesh for F = 0.

    Raises
    ------
    ImportError
        open3d is not installed (``pip install "alphashape3d-plugins[open3d]"``).
    ValueError
        An unknown ``dtype`` or ``index_dtype``.
    """
    o3d = _o3d()
    mesh = colored(mesh, color_by)
    fcolors = face_colors(mesh)
    if tensor:
        fl = _pick(dtype, _FLOATS, "dtype")
        ix = _pick(index_dtype, _INDICES, "index_dtype")
        if ix is np.int32:
            check_int32(mesh, "index_dtype='int32'")
        t = o3d.t.geometry.TriangleMesh()
        t.vertex.positions = o3d.core.Tensor(_w(mesh.vertices, fl))
        t.triangle.indices = o3d.core.Tensor(_w(mesh.faces, ix))
        if mesh.vertex_normals is not None:
            t.vertex.normals = o3d.core.Tensor(_w(mesh.vertex_normals, fl))
        if mesh.vertex_colors is not None:
            t.vertex.colors = o3d.core.Tensor(_w(mesh.vertex_colors, fl))
        if mesh.n_faces:
            t.triangle.normals = o3d.core.Tensor(_w(mesh.face_normals, fl))
        if fcolors is not None:
            t.triangle.colors = o3d.core.Tensor(_w(fcolors, fl))
        vattr, fattr = host_attributes(mesh)
        # (N, 1) columns: open3d's tensor ops (fill_holes, select_*) warn on 1-D attributes
        for key, arr in vattr.items():
            t.vertex[key] = o3d.core.Tensor(_w(arr, arr.dtype).reshape(-1, 1))
        for key, arr in fattr.items():
            t.triangle[key] = o3d.core.Tensor(_w(arr, arr.dtype).reshape(-1, 1))
        return t
    check_int32(mesh, "open3d's legacy TriangleMesh")
    out = o3d.geometry.TriangleMesh(
        o3d.utility.Vector3dVector(_w(mesh.vertices)),
        o3d.utility.Vector3iVector(_w(mesh.faces, np.int32)))
    if mesh.vertex_normals is not None:
        out.vertex_normals = o3d.utility.Vector3dVector(_w(mesh.vertex_normals))
    if mesh.vertex_colors is not None:
        out.vertex_colors = o3d.utility.Vector3dVector(_w(mesh.vertex_colors))
    if mesh.n_faces:
        out.triangle_normals = o3d.utility.Vector3dVector(_w(mesh.face_normals))
    return out


def cloud_to_open3d(mesh: TriangleMesh, *, tensor: bool = False, dtype: Any = "float64",
                    color_by: ColorBy = None) -> Any:
    """The vertices of ``mesh`` (with normals and colours) as an open3d ``PointCloud``
    (``tensor=True``: ``open3d.t.geometry.PointCloud`` with ``dtype`` positions)."""
    o3d = _o3d()
    mesh = colored(mesh, color_by)
    if tensor:
        fl = _pick(dtype, _FLOATS, "dtype")
        pc = o3d.t.geometry.PointCloud(o3d.core.Tensor(_w(mesh.vertices, fl)))
        if mesh.vertex_normals is not None:
            pc.point.normals = o3d.core.Tensor(_w(mesh.vertex_normals, fl))
        if mesh.vertex_colors is not None:
            pc.point.colors = o3d.core.Tensor(_w(mesh.vertex_colors, fl))
        return pc
    pc = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(_w(mesh.vertices)))
    if mesh.vertex_normals is not None:
        pc.normals = o3d.utility.Vector3dVector(_w(mesh.vertex_normals))
    if mesh.vertex_colors is not None:
        pc.colors = o3d.utility.Vector3dVector(_w(mesh.vertex_colors))
    return pc


HOST = Host(
    name="open3d", extra="open3d", modules=("open3d",),
    types="an open3d PointCloud / TriangleMesh (legacy or open3d.t.geometry) / legacy TetraMesh",
    to_mesh=to_open3d, to_cloud=cloud_to_open3d, from_object=from_open3d,
    points=points_from_open3d)
