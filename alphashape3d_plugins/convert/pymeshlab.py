"""pymeshlab <-> neutral mesh. pymeshlab is imported on use only.

What is carried where (pymeshlab 2023.12+, built with double precision scalars):

- vertices float64 bit-exact, faces int32 in the same order and winding;
- face quality (``face_scalar_array``) = entry alpha; vertex quality (``vertex_scalar_array``)
  = component label: the slots MeshLab's filters and colour maps read;
- custom attributes, face ``alpha``, ``em_class``, ``component`` and vertex ``input_index``,
  ``component`` (scalars, float64, exact for integers below 2**53) and ``input_normal``
  (point: MeshLab recomputes per-vertex normals from the faces when a mesh is built, so the
  input cloud's normals go there, exact), **attached to a MeshSet layer after ``add_mesh``**
  (:func:`to_meshset`, :func:`add_to_meshset`, ``meshlab_filter.generate_alphashape3d``);
  these are what :func:`from_pymeshlab` reads back. A bare ``Mesh`` from
  :func:`to_pymeshlab` has none (``custom_attributes=True`` to ask, for Python use only).
  The reason, measured with pymeshlab 2025.7 (``tests/test_convert.py`` runs the idioms in
  subprocesses): ``MeshSet.add_mesh(m)`` keeps referring to the custom attributes of ``m``;
  once ``m`` is freed (``ms.add_mesh(shape.to_pymeshlab(), "x")``), the next per-vertex or
  per-face formula filter (``compute_scalar_by_function_per_vertex``) reads freed memory and
  kills the interpreter (segmentation fault, exit 139), with vertex and face attributes
  alike. Attributes attached to the layer itself belong to the MeshSet and are safe. For
  the same reason, ``ms2.add_mesh(layer)`` of a layer with custom attributes is safe only
  while ``ms`` lives. A point cloud keeps its normals as its vertex normals;
- vertex colours as MeshLab's 8-bit colours (rounded to the nearest 1/255); face colours
  (``color_by="component"``) as MeshLab's face colours.

MeshLab always has vertex normals and colours: :func:`from_pymeshlab` reports normals unless
they are all zero (a point cloud without normals), and colours unless all are opaque white
(MeshLab's default).
"""

from __future__ import annotations

import logging
import weakref
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..mesh import TriangleMesh
from ..util.optional import require
from .hosts import Host
from .neutral import (
    ATTRIBUTES,
    ColorBy,
    check_int32,
    colored,
    face_colors,
    host_attributes,
    is_point_cloud,
    make_mesh,
)

__all__ = ["to_pymeshlab", "to_meshset", "add_to_meshset", "cloud_to_pymeshlab",
           "from_pymeshlab", "points_from_pymeshlab", "HOST"]

log = logging.getLogger(__name__)

_NORMAL_ATTRIBUTE = "input_normal"


def _pml() -> Any:
    # pymeshlab is imported on use: the core must import without it
    return require("pymeshlab", extra="meshlab")


def _mesh_of(obj: Any) -> Any:
    name = type(obj).__name__
    if name == "MeshSet":
        if obj.mesh_number() == 0:
            raise ValueError("the pymeshlab MeshSet holds no mesh: load or add one first")
        return obj.current_mesh()
    if name != "Mesh":
        raise ValueError(
            "expected a pymeshlab Mesh or MeshSet, got "
            f"{type(obj).__module__}.{type(obj).__qualname__}")
    return obj


def points_from_pymeshlab(obj: Any) -> NDArray[np.float64]:
    """The vertices of a ``Mesh`` (or of a ``MeshSet``'s current mesh), shape (n, 3)."""
    m = _mesh_of(obj)
    if m.vertex_number() == 0:
        return np.empty((0, 3))
    return np.array(m.vertex_matrix(), dtype=np.float64).reshape(-1, 3)


def _try(getter: Any, name: str) -> NDArray | None:
    try:
        return np.array(getter(name))
    except Exception:  # noqa: BLE001  PyMeshLabException: no attribute of that name
        return None


def from_pymeshlab(obj: Any) -> TriangleMesh:
    """A neutral mesh from a ``pymeshlab.Mesh`` or a ``MeshSet`` (its current mesh).

    A mesh with vertices and no faces is a point cloud (``extra["point_cloud"] = True``).

    Raises
    ------
    ValueError
        A ``MeshSet`` with no mesh, or another type.
    """
    m = _mesh_of(obj)
    nv = m.vertex_number()
    if nv == 0:
        return make_mesh(np.empty((0, 3)), np.empty((0, 3)))
    vertices = np.array(m.vertex_matrix(), dtype=np.float64)
    faces = (np.array(m.face_matrix(), dtype=np.int64) if m.face_number()
             else np.empty((0, 3), dtype=np.int64))
    normals = None
    if hasattr(m, "vertex_custom_point_attribute_matrix"):
        normals = _try(m.vertex_custom_point_attribute_matrix, _NORMAL_ATTRIBUTE)
    if normals is None:
        normals = np.array(m.vertex_normal_matrix(), dtype=np.float64)
        if not normals.any():
            normals = None
    colors = None
    if m.has_vertex_color():
        rgba = np.array(m.vertex_color_matrix(), dtype=np.float64)
        if not (rgba == 1.0).all():
            colors = rgba[:, :3]
    vattr: dict[str, Any] = {}
    fattr: dict[str, Any] = {}
    if hasattr(m, "vertex_custom_scalar_attribute_array"):
        for element, host, _ in ATTRIBUTES.values():
            getter = (m.vertex_custom_scalar_attribute_array if element == "vertex"
                      else m.face_custom_scalar_attribute_array)
            arr = _try(getter, host)
            if arr is not None:
                (vattr if element == "vertex" else fattr)[host] = arr
    else:  # old pymeshlab: only the quality slots
        if m.has_vertex_scalar():
            vattr["component"] = np.array(m.vertex_scalar_array())
        if m.face_number() and m.has_face_scalar():
            fattr["alpha"] = np.array(m.face_scalar_array())
    return make_mesh(vertices, faces, vertex_attributes=vattr, face_attributes=fattr,
                     normals=normals, colors=colors, point_cloud=m.face_number() == 0)


def _meshlab_colors(colors: NDArray[np.float64]) -> NDArray[np.float64]:
    """RGBA floats that MeshLab's 8-bit storage (which truncates) rounds to the nearest."""
    k = np.rint(np.clip(colors, 0.0, 1.0) * 255.0)
    rgb = np.minimum(k + 0.25, 255.0) / 255.0
    return np.concatenate([rgb, np.ones((len(rgb), 1))], axis=1)


def _empty_mesh(pml: Any) -> Any:
    """A valid pymeshlab Mesh with no vertices (its constructor refuses an empty matrix)."""
    ms = pml.MeshSet()
    ms.add_mesh(pml.Mesh(np.zeros((1, 3))), "empty")
    ms.meshing_remove_unreferenced_vertices()
    mesh = ms.current_mesh()
    mesh.compact()
    # current_mesh() is a view into ms: keep ms alive as long as the mesh is referenced.
    weakref.finalize(mesh, _release, ms)
    return mesh


def _release(*_: Any) -> None:
    return None


def _build(mesh: TriangleMesh, *, cloud: bool, custom: bool) -> Any:
    pml = _pml()
    check_int32(mesh, "pymeshlab")
    vattr, fattr = ({}, {}) if cloud else host_attributes(mesh)
    if mesh.n_vertices == 0:
        out = _empty_mesh(pml)
    else:
        kwargs: dict[str, Any] = {"vertex_matrix": np.ascontiguousarray(mesh.vertices)}
        if not cloud and mesh.n_faces:
            kwargs["face_matrix"] = np.ascontiguousarray(mesh.faces, dtype=np.int32)
        if mesh.vertex_normals is not None:
            kwargs["v_normals_matrix"] = np.ascontiguousarray(mesh.vertex_normals)
        if mesh.vertex_colors is not None:
            kwargs["v_color_matrix"] = _meshlab_colors(mesh.vertex_colors)
        if "component" in vattr:
            kwargs["v_scalar_array"] = vattr["component"].astype(np.float64)
        if "alpha" in fattr and mesh.n_faces:
            kwargs["f_scalar_array"] = fattr["alpha"].astype(np.float64)
        fcolors = face_colors(mesh)
        if fcolors is not None and not cloud and mesh.n_faces:
            kwargs["f_color_matrix"] = _meshlab_colors(fcolors)
        out = pml.Mesh(**kwargs)
    if custom:
        _add_custom(out, mesh, cloud=cloud)
    return out


def _add_custom(out: Any, mesh: TriangleMesh, *, cloud: bool) -> None:
    """Attach the custom attributes to ``out`` (a MeshSet layer, or a bare Mesh on request)."""
    if not mesh.n_vertices:
        return
    if not hasattr(out, "add_vertex_custom_scalar_attribute"):
        log.info("this pymeshlab has no custom attributes: only face quality (alpha) and "
                 "vertex quality (component) are carried")
        return
    vattr, fattr = ({}, {}) if cloud else host_attributes(mesh)
    for key, arr in fattr.items():
        out.add_face_custom_scalar_attribute(np.array(arr, dtype=np.float64), key)
    for key, arr in vattr.items():
        out.add_vertex_custom_scalar_attribute(np.array(arr, dtype=np.float64), key)
    if mesh.vertex_normals is not None and not cloud:
        out.add_vertex_custom_point_attribute(
            np.ascontiguousarray(mesh.vertex_normals), _NORMAL_ATTRIBUTE)


def add_to_meshset(ms: Any, mesh: TriangleMesh, name: str, *, set_as_current: bool = True,
                   color_by: ColorBy = None) -> Any:
    """Add ``mesh`` to the MeshSet ``ms`` as a new layer and return that layer.

    The custom attributes (module docstring) are attached to the layer once it is in the
    MeshSet, the one place where pymeshlab 2025.7 keeps them safely; every attribute
    travels. ``ms.add_mesh(to_pymeshlab(mesh), name)`` is safe too but carries only the
    quality slots (face alpha, vertex component).
    """
    mesh = colored(mesh, color_by)
    cloud = is_point_cloud(mesh)
    previous = ms.current_mesh_id() if ms.mesh_number() else None
    ms.add_mesh(_build(mesh, cloud=cloud, custom=False), name, set_as_current=True)
    layer = ms.current_mesh()
    _add_custom(layer, mesh, cloud=cloud)
    if not set_as_current and previous is not None:
        ms.set_current_mesh(previous)
    return layer


def to_pymeshlab(mesh: TriangleMesh, *, custom_attributes: bool = False,
                 color_by: ColorBy = None) -> Any:
    """The mesh as a ``pymeshlab.Mesh`` (attributes as in the module docstring).

    Parameters
    ----------
    mesh : TriangleMesh
    custom_attributes : bool
        Also attach the custom attributes (``alpha``, ``em_class``, ``component``,
        ``input_index``, ``input_normal``). Only for reading the Mesh itself in Python: do
        **not** pass such a Mesh to ``MeshSet.add_mesh`` (pymeshlab then crashes in formula
        filters once the Mesh is freed); use :func:`add_to_meshset` or :func:`to_meshset`.
    color_by : {None, "component"}
        Colour vertices and faces by component.

    Returns
    -------
    pymeshlab.Mesh
        Vertices bit-exact, faces in the same order and winding; a valid mesh with no
        vertices for an empty input.

    Raises
    ------
    ImportError
        pymeshlab is not installed (``pip install "alphashape3d-plugins[meshlab]"``).

    Notes
    -----
    ``ms.add_mesh(to_pymeshlab(mesh), "x")`` followed by any filter is safe: the default Mesh
    has no custom attributes (module docstring).
    """
    mesh = colored(mesh, color_by)
    return _build(mesh, cloud=is_point_cloud(mesh), custom=bool(custom_attributes))


def cloud_to_pymeshlab(mesh: TriangleMesh, *, color_by: ColorBy = None) -> Any:
    """The vertices of ``mesh`` (normals, colours) as a pymeshlab point cloud (a Mesh)."""
    return _build(colored(mesh, color_by), cloud=True, custom=False)


def to_meshset(mesh: TriangleMesh, *, name: str | None = None, color_by: ColorBy = None
               ) -> Any:
    """A ``pymeshlab.MeshSet`` holding the mesh as its current mesh.

    Parameters
    ----------
    name : str, optional
        Layer name; default ``"alpha shape"`` (with the alpha when the mesh has one).
    color_by : {None, "component"}
        Colour vertices and faces by component.
    """
    pml = _pml()
    ms = pml.MeshSet()
    if name is None:
        name = "alpha shape" if mesh.alpha is None else f"alpha shape (alpha={mesh.alpha:g})"
    add_to_meshset(ms, mesh, name, color_by=color_by)
    return ms


HOST = Host(
    name="pymeshlab", extra="meshlab", modules=("pymeshlab",),
    types="a pymeshlab Mesh / MeshSet",
    to_mesh=to_pymeshlab, to_cloud=cloud_to_pymeshlab, from_object=from_pymeshlab,
    points=points_from_pymeshlab)
