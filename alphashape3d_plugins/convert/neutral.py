"""The neutral side of the converters: which attributes travel, under which names, how colours
are stored, how meshes are coloured by component. No foreign library is imported here (which
host an object belongs to is decided in ``convert/hosts.py``).

Attribute names in the host libraries (the same wherever a library has named attributes):

- ``vertex_ids`` -> vertex ``input_index``: row of the vertex in the input cloud (-1: none)
- ``vertex_component`` -> vertex ``component``: component label (0 = largest, -1 isolated)
- ``face_alpha`` -> face ``alpha``: entry alpha of the face (a radius)
- ``face_class`` -> face ``em_class``: Edelsbrunner–Mücke state (2 regular, 1 singular)
- ``face_component`` -> face ``component``: component label of the face
"""

from __future__ import annotations

import dataclasses
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from ..mesh import TriangleMesh
from ..tables import REGULAR

__all__ = [
    "ATTRIBUTES", "carried", "host_attributes", "make_mesh", "is_point_cloud",
    "colors_to_uint8", "colors_from_uint8", "check_int32", "ColorBy", "COLOR_BY",
    "component_colors", "colored", "face_colors",
]

#: What a mesh output can be coloured by (``None``: the input cloud's colours, if any).
ColorBy = Literal["component"] | None
COLOR_BY = (None, "component")

#: neutral field -> (element, host attribute name, dtype)
ATTRIBUTES: dict[str, tuple[str, str, Any]] = {
    "vertex_ids": ("vertex", "input_index", np.int64),
    "vertex_component": ("vertex", "component", np.int64),
    "face_alpha": ("face", "alpha", np.float64),
    "face_class": ("face", "em_class", np.uint8),
    "face_component": ("face", "component", np.int64),
}


def is_point_cloud(mesh: TriangleMesh) -> bool:
    """True when the neutral mesh was read from a point cloud object (it has no faces)."""
    return bool(mesh.extra.get("point_cloud", False)) and mesh.n_faces == 0


def carried(mesh: TriangleMesh) -> tuple[str, ...]:
    """Neutral fields of ``mesh`` that converters write into the target object.

    A mesh read from a foreign object lists the attributes it found (``extra["attributes"]``);
    a mesh of an alpha shape (``alpha`` set) carries all of them; any other mesh carries the
    fields that are not all at their "unknown" default (-1, NaN; ``face_class`` when it is
    not all REGULAR or ``face_alpha`` is known).
    """
    listed = mesh.extra.get("attributes")
    if listed is not None:
        return tuple(name for name in ATTRIBUTES if name in listed)
    if mesh.alpha is not None:
        return tuple(ATTRIBUTES)
    def arr(name: str) -> NDArray:
        return np.asarray(getattr(mesh, name))

    known = {
        "vertex_ids": bool(np.any(arr("vertex_ids") >= 0)),
        "vertex_component": bool(np.any(arr("vertex_component") >= 0)),
        "face_alpha": bool(np.any(~np.isnan(arr("face_alpha")))),
        "face_component": bool(np.any(arr("face_component") >= 0)),
    }
    known["face_class"] = known["face_alpha"] or bool(np.any(arr("face_class") != REGULAR))
    return tuple(name for name in ATTRIBUTES if known[name])


def host_attributes(mesh: TriangleMesh) -> tuple[dict[str, NDArray], dict[str, NDArray]]:
    """(vertex attributes, face attributes) of ``mesh`` by host name, only those carried."""
    vertex: dict[str, NDArray] = {}
    face: dict[str, NDArray] = {}
    for name in carried(mesh):
        element, host, _ = ATTRIBUTES[name]
        (vertex if element == "vertex" else face)[host] = np.asarray(getattr(mesh, name))
    return vertex, face


def make_mesh(vertices: Any, faces: Any, *, vertex_attributes: dict[str, Any] | None = None,
              face_attributes: dict[str, Any] | None = None, normals: Any = None,
              colors: Any = None, alpha: float | None = None, point_cloud: bool = False
              ) -> TriangleMesh:
    """A neutral :class:`TriangleMesh` from host arrays; host attribute names are mapped back.

    Parameters
    ----------
    vertices : array_like, shape (V, 3)
    faces : array_like, shape (F, 3)
    vertex_attributes, face_attributes : dict of array_like
        By host name (``input_index``, ``component``, ``alpha``, ``em_class``); others ignored.
    normals, colors : array_like, shape (V, 3), or None
        Colours as floats in [0, 1].
    point_cloud : bool
        The object was a point cloud (recorded in ``extra["point_cloud"]``).
    """
    v = np.ascontiguousarray(vertices, dtype=np.float64).reshape(-1, 3)
    f = np.ascontiguousarray(faces, dtype=np.int64).reshape(-1, 3)
    fields: dict[str, Any] = {}
    found = []
    for name, (element, host, dtype) in ATTRIBUTES.items():
        source = vertex_attributes if element == "vertex" else face_attributes
        if source and host in source and source[host] is not None:
            arr = np.asarray(source[host])
            if name == "face_alpha":
                fields[name] = arr.astype(np.float64, copy=False).ravel()
            else:  # stored as floats by some hosts (MeshLab): exact for |x| < 2**53
                fields[name] = np.rint(arr).astype(dtype).ravel() if arr.dtype.kind == "f" \
                    else arr.astype(dtype, copy=False).ravel()
            found.append(name)
    return TriangleMesh(
        vertices=v, faces=f, vertex_normals=normals, vertex_colors=colors,
        alpha=None if alpha is None else float(alpha),
        extra={"attributes": tuple(found), "point_cloud": bool(point_cloud)}, **fields)


def type_name(obj: Any, names: tuple[str, ...], expected: str) -> str:
    """The class name of a host object, one of ``names``, else a ValueError saying what was
    ``expected`` and what came (the adapters' one type check)."""
    name = type(obj).__name__
    if name not in names:
        raise ValueError(f"expected {expected}, got "
                         f"{type(obj).__module__}.{type(obj).__qualname__}")
    return name


def colors_to_uint8(colors: NDArray[np.float64]) -> NDArray[np.uint8]:
    """Float colours in [0, 1], shape (V, 3), as 8-bit RGBA, shape (V, 4) (rounded, opaque)."""
    rgb = np.rint(np.clip(colors, 0.0, 1.0) * 255.0).astype(np.uint8)
    return np.concatenate([rgb, np.full((len(rgb), 1), 255, dtype=np.uint8)], axis=1)


def colors_from_uint8(rgba: Any) -> NDArray[np.float64]:
    """8-bit RGB(A) colours, shape (V, 3 or 4), as floats in [0, 1], shape (V, 3)."""
    arr = np.asarray(rgba)
    return arr[:, :3].astype(np.float64) / 255.0


def check_int32(mesh: TriangleMesh, library: str) -> None:
    """Raise ``ValueError`` when ``library`` (32-bit face indices) cannot index the vertices."""
    if mesh.n_vertices > np.iinfo(np.int32).max:
        raise ValueError(
            f"{library} stores face indices as int32; this mesh has {mesh.n_vertices} vertices")


_PALETTE = np.array([
    [0.12, 0.47, 0.71], [1.00, 0.50, 0.05], [0.17, 0.63, 0.17], [0.84, 0.15, 0.16],
    [0.58, 0.40, 0.74], [0.55, 0.34, 0.29], [0.89, 0.47, 0.76], [0.50, 0.50, 0.50],
    [0.74, 0.74, 0.13], [0.09, 0.75, 0.81]])
_GREY = np.array([0.6, 0.6, 0.6])


def component_colors(labels: Any) -> NDArray[np.float64]:
    """RGB in [0, 1] per component label, shape (n, 3): a 10-colour cycle, grey for -1."""
    lab = np.asarray(labels, dtype=np.int64).ravel()
    out = _PALETTE[np.maximum(lab, 0) % len(_PALETTE)]
    out[lab < 0] = _GREY
    return out


def colored(mesh: TriangleMesh, color_by: ColorBy) -> TriangleMesh:
    """``mesh`` with colours for an output: unchanged for ``None``; for ``"component"``,
    vertex colours from ``vertex_component`` and face colours (``extra["face_colors"]``,
    (F, 3) float64) from ``face_component``, both with :func:`component_colors`.

    Raises
    ------
    ValueError
        ``color_by`` is not one of :data:`COLOR_BY`.
    """
    if color_by is None:
        return mesh
    if color_by != "component":
        raise ValueError(f"color_by must be one of {COLOR_BY}, got {color_by!r}")
    extra = dict(mesh.extra, face_colors=component_colors(mesh.face_component))
    return dataclasses.replace(mesh, vertex_colors=component_colors(mesh.vertex_component),
                               extra=extra)


def face_colors(mesh: TriangleMesh) -> NDArray[np.float64] | None:
    """Per-face colours (F, 3) float64 in [0, 1] that an output should carry, or None."""
    fc = mesh.extra.get("face_colors")
    if fc is None:
        return None
    arr = np.asarray(fc, dtype=np.float64).reshape(-1, 3)
    return arr if len(arr) == mesh.n_faces else None
