"""Converters: the neutral :class:`~alphashape3d_plugins.mesh.TriangleMesh` <-> open3d, trimesh,
pymeshlab and pyvista objects, and meshes or point clouds between those libraries.

No geometry is computed here, and no host library is imported until a converter that needs
it is called (:func:`~alphashape3d_plugins.util.optional.require` gives an error naming the
extra to install).

The adapters are registered by host in :data:`REGISTRY` (one :class:`~.hosts.Host` entry per
adapter module, split by direction: ``to_mesh`` / ``to_cloud`` to the host, ``from_object`` /
``points`` from it); :func:`~.hosts.host_of` is the one place that decides which host an
object comes from. Adding a host: write ``convert/<host>.py`` ending in a ``HOST = Host(...)``
entry and add the module to the ``register(...)`` line below.

Public API
----------
to_open3d, to_trimesh, to_pymeshlab, to_meshset, to_pyvista, to_pyvista_grid
    Neutral mesh -> host object (float64 vertices bit-exact, faces in order and winding).
from_open3d, from_trimesh, from_pymeshlab, from_pyvista
    Host point cloud or mesh -> neutral mesh (a point cloud gives a mesh with no faces).
convert
    Any supported object -> ``"open3d"``, ``"trimesh"``, ``"pymeshlab"``, ``"pyvista"`` or
    ``"neutral"``.
points_from_object, attributes_from_object, from_object
    The input door of :class:`~alphashape3d_plugins.AlphaSpectrum` for host objects.
host_of, REGISTRY
    Which host an object comes from; the registered adapters.
watertight_report
    Our own verdicts (watertight, manifold, oriented, volume) on any host mesh, where the
    host's checks disagree (coincident vertex copies, docs/defaults.md).
require
    The optional-import helper (re-exported from :mod:`alphashape3d_plugins.util.optional`).

What each library stores is listed in the docstrings of the adapter modules and in
``docs/convert.md``.
"""

from __future__ import annotations

from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from ..mesh import TriangleMesh
from ..util.optional import require
from . import open3d, pymeshlab, pyvista, trimesh
from .hosts import Host, get, host_of, register, supported_types
from .neutral import ATTRIBUTES, ColorBy, colored, component_colors, is_point_cloud
from .open3d import cloud_to_open3d, from_open3d, points_from_open3d, to_open3d
from .pymeshlab import (
    add_to_meshset,
    cloud_to_pymeshlab,
    from_pymeshlab,
    points_from_pymeshlab,
    to_meshset,
    to_pymeshlab,
)
from .pyvista import cloud_to_pyvista, from_pyvista, to_pyvista, to_pyvista_grid
from .trimesh import cloud_to_trimesh, from_trimesh, points_from_trimesh, to_trimesh

__all__ = [
    "to_open3d", "to_trimesh", "to_pymeshlab", "to_meshset", "add_to_meshset", "to_pyvista",
    "to_pyvista_grid", "from_open3d", "from_trimesh", "from_pymeshlab", "from_pyvista",
    "from_object", "convert", "points_from_object", "attributes_from_object", "require",
    "ATTRIBUTES", "Target", "REGISTRY", "Host", "host_of", "colored", "component_colors",
    "ColorBy", "cloud_to_open3d", "cloud_to_trimesh", "cloud_to_pymeshlab", "cloud_to_pyvista",
    "points_from_open3d", "points_from_trimesh", "points_from_pymeshlab", "watertight_report",
]

#: The adapters by host name: the one registry line (see the module docstring).
REGISTRY: dict[str, Host] = register(open3d.HOST, trimesh.HOST, pymeshlab.HOST, pyvista.HOST)

Target = Literal["open3d", "trimesh", "pymeshlab", "pyvista", "neutral"]


def _unsupported(obj: Any) -> ValueError:
    return ValueError(f"expected {supported_types()}, got "
                      f"{type(obj).__module__}.{type(obj).__qualname__}")


def points_from_object(obj: Any) -> NDArray[np.float64]:
    """The points of a host object, shape (n, 3) float64 (a mesh's vertices are the cloud).

    Parameters
    ----------
    obj : open3d ``PointCloud`` / ``TriangleMesh`` (legacy or ``open3d.t.geometry``) or
        legacy ``TetraMesh``; ``trimesh.Trimesh`` / ``trimesh.PointCloud``;
        ``pymeshlab.Mesh`` / ``pymeshlab.MeshSet`` (its current mesh); ``pyvista.PolyData`` /
        ``UnstructuredGrid``; or a neutral ``TriangleMesh``.

    Raises
    ------
    ValueError
        An unsupported type, or a ``MeshSet`` with no mesh.
    """
    if isinstance(obj, TriangleMesh):
        return np.array(obj.vertices)
    host = host_of(obj)
    if host is None:
        raise _unsupported(obj)
    return host.points(obj)


def from_object(obj: Any) -> TriangleMesh:
    """Any supported host object (or a neutral mesh, returned as is) as a neutral mesh.

    Raises
    ------
    ValueError
        An unsupported type (the message lists the supported ones).
    """
    if isinstance(obj, TriangleMesh):
        return obj
    host = host_of(obj)
    if host is None:
        raise _unsupported(obj)
    return host.from_object(obj)


def attributes_from_object(obj: Any) -> dict[str, NDArray[np.float64]]:
    """Per-point ``"normals"`` and ``"colors"`` (n, 3) float64 of a host object, when it has
    them (colours in [0, 1]); rows match :func:`points_from_object`."""
    mesh = from_object(obj)
    out: dict[str, NDArray[np.float64]] = {}
    if mesh.vertex_normals is not None:
        out["normals"] = np.array(mesh.vertex_normals)
    if mesh.vertex_colors is not None:
        out["colors"] = np.array(mesh.vertex_colors)
    return out


def convert(obj: Any, to: Target, *, color_by: ColorBy = None, **options: Any) -> Any:
    """Convert a mesh or point cloud between open3d, trimesh, pymeshlab, pyvista and the
    neutral mesh.

    Parameters
    ----------
    obj : a neutral ``TriangleMesh`` or any object :func:`points_from_object` accepts
    to : {"open3d", "trimesh", "pymeshlab", "pyvista", "neutral"}
        Target library. A mesh becomes a mesh (``pymeshlab``: a ``Mesh``; use
        :func:`to_meshset` for a ``MeshSet``); a point cloud becomes the target's point cloud
        (open3d ``PointCloud``, ``trimesh.PointCloud``, a pymeshlab ``Mesh`` without faces,
        a pyvista ``PolyData`` of vertices).
    color_by : {None, "component"}
        ``"component"``: colour vertices and faces by component label (wherever the target
        stores vertex / face colours), instead of the input cloud's colours.
    **options
        Passed to the target's adapter, e.g. ``tensor=True`` (open3d: an ``open3d.t.geometry``
        object) or ``dtype="float32"`` (open3d tensor positions).

    Returns
    -------
    object
        Float64 coordinates bit-exact, faces in the same order and winding, normals, colours
        and the named attributes wherever the target can store them.

    Raises
    ------
    ValueError
        Unknown target or unsupported object.
    TypeError
        An option the target's adapter does not take.
    ImportError
        The source or target library is not installed.

    Examples
    --------
    >>> import numpy as np
    >>> from alphashape3d_plugins import TriangleMesh
    >>> tet = TriangleMesh(np.eye(4)[:, :3], [[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])
    >>> convert(tet, to="neutral") is tet
    True
    """
    if to == "neutral":
        return colored(from_object(obj), color_by)
    host = get(to)
    mesh = colored(from_object(obj), color_by)
    fn = host.to_cloud if is_point_cloud(mesh) else host.to_mesh
    return fn(mesh, **options)


def watertight_report(obj: Any) -> dict[str, Any]:
    """Our topology checks on the triangles of any supported mesh object.

    Where ``manifold=True`` split a vertex into coincident copies (the solid pinches there),
    the hosts' own checks disagree with the mesh's topology: open3d's ``is_watertight()``
    calls the copies self-intersecting, ``trimesh.load`` and pyvista's ``clean()`` merge
    them. This reads the object's own vertices and faces (nothing merged) and reports what
    they are.

    Returns
    -------
    dict
        ``is_watertight``, ``is_manifold``, ``is_winding_consistent`` (bool),
        ``volume`` (float: the enclosed volume, by the divergence theorem),
        ``coincident_vertices`` (int: vertices sharing their coordinates with another one).

    Examples
    --------
    >>> import numpy as np
    >>> from alphashape3d_plugins import TriangleMesh
    >>> tet = TriangleMesh(np.eye(4)[:, :3], [[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])
    >>> r = watertight_report(tet)
    >>> r["is_watertight"], r["coincident_vertices"]
    (True, 0)
    """
    mesh = from_object(obj)
    v = np.asarray(mesh.vertices)
    _, inverse, counts = np.unique(v, axis=0, return_inverse=True, return_counts=True)
    return {
        "is_watertight": bool(mesh.is_watertight),
        "is_manifold": bool(mesh.is_manifold),
        "is_winding_consistent": bool(mesh.is_winding_consistent),
        "volume": float(mesh.volume),
        "coincident_vertices": int(np.count_nonzero(counts[inverse.ravel()] > 1)),
    }
