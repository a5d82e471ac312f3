"""trimesh <-> neutral mesh. trimesh is imported on use only.

What is carried where (trimesh 4):

- ``trimesh.Trimesh`` (built with ``process=False, validate=False``: nothing merged or
  reordered): vertices float64 bit-exact, faces int64, ``vertex_normals`` (stored as given,
  float64), ``face_normals`` (unit), vertex colours as 8-bit RGBA (``visual.vertex_colors``,
  rounded to the nearest 1/255), ``vertex_attributes["input_index"]``,
  ``vertex_attributes["component"]``, ``face_attributes["alpha"]``, ``["em_class"]``,
  ``["component"]``, ``metadata["alpha"]`` (the alpha the mesh was extracted at) and
  ``metadata["alphashape3d"]``: our own verdicts ``is_watertight``, ``is_manifold``,
  ``is_winding_consistent`` and the vertex count they were computed on (see below);
- colours by component (``color_by="component"``): trimesh's visual holds one kind of
  colour, so they go in as vertex colours; a face's three vertices share its component, so
  the face colours trimesh derives from them are the component colours too.
- ``trimesh.PointCloud``: points, 8-bit colours; it has no normals attribute, so normals go to
  ``metadata["vertex_normals"]``.

trimesh's own checks: ``Trimesh.is_watertight`` on the mesh built here agrees with ours. But
``trimesh.load()`` (and ``Trimesh(...)`` with its default ``process=True``) merges vertices
with equal coordinates, which undoes the split that ``manifold=True`` makes where the solid
pinches: the merged mesh has non-manifold edges and ``is_watertight`` is False. Keep the
result with ``trimesh.load(path, process=False)``; :func:`agrees_with_metadata` tells whether
a Trimesh still has the vertices our verdicts were computed on (``docs/convert.md``).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..mesh import TriangleMesh
from ..util.optional import require
from .hosts import Host
from .neutral import (
    ColorBy,
    colored,
    colors_from_uint8,
    colors_to_uint8,
    host_attributes,
    make_mesh,
    type_name,
)

__all__ = ["to_trimesh", "cloud_to_trimesh", "from_trimesh", "points_from_trimesh",
           "agrees_with_metadata", "HOST"]

#: Key of our verdicts in ``Trimesh.metadata``.
METADATA_KEY = "alphashape3d"


def _trimesh() -> Any:
    # trimesh is imported on use: the core must import without it
    return require("trimesh", extra="trimesh")


def agrees_with_metadata(obj: Any) -> bool | None:
    """Whether a ``Trimesh``'s own ``is_watertight`` agrees with the verdict we shipped in its
    ``metadata["alphashape3d"]`` (None when it carries none). False typically means that
    trimesh merged the vertices that ``manifold=True`` split (``process=True``)."""
    meta = obj.metadata.get(METADATA_KEY) if isinstance(obj.metadata, dict) else None
    if not isinstance(meta, dict) or "is_watertight" not in meta:
        return None
    return bool(obj.is_watertight) == bool(meta["is_watertight"]) and \
        len(obj.vertices) == int(meta.get("n_vertices", len(obj.vertices)))


def _kind(obj: Any) -> str:
    return type_name(obj, ("Trimesh", "PointCloud"), "a trimesh.Trimesh or trimesh.PointCloud")


def points_from_trimesh(obj: Any) -> NDArray[np.float64]:
    """The vertices of a ``Trimesh`` or ``PointCloud``, shape (n, 3) float64."""
    _kind(obj)
    return np.array(obj.vertices, dtype=np.float64).reshape(-1, 3)


def _stored_vertex_normals(obj: Any) -> NDArray[np.float64] | None:
    """Normals the Trimesh holds (given or loaded), not ones trimesh would compute."""
    cache = getattr(obj, "_cache", None)
    try:
        stored = cache is not None and "vertex_normals" in cache
    except Exception:  # noqa: BLE001  a future trimesh without a mapping-like cache
        stored = False
    if not stored:
        return None
    normals = np.asarray(obj.vertex_normals, dtype=np.float64)
    return normals.copy() if normals.shape == obj.vertices.shape else None


def _vertex_colors(obj: Any) -> NDArray[np.float64] | None:
    visual = getattr(obj, "visual", None)
    if visual is None or getattr(visual, "kind", None) != "vertex":
        return None
    rgba = np.asarray(visual.vertex_colors)
    return colors_from_uint8(rgba) if len(rgba) == len(obj.vertices) else None


def from_trimesh(obj: Any) -> TriangleMesh:
    """A neutral mesh from a ``trimesh.Trimesh`` or a ``trimesh.PointCloud`` (no faces).

    Vertex colours are read only when the visual is per-vertex; normals only when the mesh
    holds them (given or loaded), not ones trimesh would compute from the faces.
    """
    kind = _kind(obj)
    points = points_from_trimesh(obj)
    colors = _vertex_colors(obj)
    if kind == "PointCloud":
        n = obj.metadata.get("vertex_normals") if isinstance(obj.metadata, dict) else None
        normals = None if n is None or np.shape(n) != points.shape else np.asarray(n, float)
        return make_mesh(points, np.empty((0, 3)), normals=normals, colors=colors,
                         point_cloud=True)
    alpha = obj.metadata.get("alpha") if isinstance(obj.metadata, dict) else None
    return make_mesh(points, np.asarray(obj.faces), vertex_attributes=dict(obj.vertex_attributes),
                     face_attributes=dict(obj.face_attributes),
                     normals=_stored_vertex_normals(obj), colors=colors, alpha=alpha)


def to_trimesh(mesh: TriangleMesh, *, color_by: ColorBy = None) -> Any:
    """The mesh as a ``trimesh.Trimesh`` (``process=False``: same vertices, faces, order).

    Parameters
    ----------
    mesh : TriangleMesh
    color_by : {None, "component"}
        Colour the vertices by component instead of the input cloud's colours.

    Returns
    -------
    trimesh.Trimesh
        Attributes as in the module docstring; an empty Trimesh for F = 0.

    Raises
    ------
    ImportError
        trimesh is not installed (``pip install "alphashape3d-plugins[trimesh]"``).
    """
    tm = _trimesh()
    mesh = colored(mesh, color_by)
    vattr, fattr = host_attributes(mesh)
    kwargs: dict[str, Any] = {}
    if mesh.vertex_colors is not None and mesh.n_vertices:
        kwargs["vertex_colors"] = colors_to_uint8(mesh.vertex_colors)
    metadata: dict[str, Any] = {} if mesh.alpha is None else {"alpha": float(mesh.alpha)}
    if mesh.n_faces:
        metadata[METADATA_KEY] = {
            "is_watertight": bool(mesh.is_watertight), "is_manifold": bool(mesh.is_manifold),
            "is_winding_consistent": bool(mesh.is_winding_consistent),
            "n_vertices": int(mesh.n_vertices)}
    out = tm.Trimesh(
        vertices=np.array(mesh.vertices), faces=np.array(mesh.faces),
        face_normals=np.array(mesh.face_normals) if mesh.n_faces else None,
        vertex_normals=(np.array(mesh.vertex_normals)  # trimesh fails on an empty array
                        if mesh.vertex_normals is not None and mesh.n_vertices else None),
        vertex_attributes={k: np.array(v) for k, v in vattr.items()},
        face_attributes={k: np.array(v) for k, v in fattr.items()},
        metadata=metadata, process=False, validate=False, **kwargs)
    return out


def cloud_to_trimesh(mesh: TriangleMesh, *, color_by: ColorBy = None) -> Any:
    """The vertices of ``mesh`` as a ``trimesh.PointCloud`` (normals in its metadata)."""
    tm = _trimesh()
    mesh = colored(mesh, color_by)
    colors = None if mesh.vertex_colors is None else colors_to_uint8(mesh.vertex_colors)
    metadata = {} if mesh.vertex_normals is None else {
        "vertex_normals": np.array(mesh.vertex_normals)}
    return tm.PointCloud(np.array(mesh.vertices), colors=colors, metadata=metadata)


HOST = Host(
    name="trimesh", extra="trimesh", modules=("trimesh",),
    types="a trimesh Trimesh / PointCloud",
    to_mesh=to_trimesh, to_cloud=cloud_to_trimesh, from_object=from_trimesh,
    points=points_from_trimesh)
