"""The neutral triangle mesh (:class:`TriangleMesh`) and the topology checks of any mesh.

The container holds arrays only; the boundary of a shape is made by
:mod:`alphashape3d_plugins.boundary`, oriented by :mod:`~alphashape3d_plugins.orient` and
repaired by :mod:`~alphashape3d_plugins.manifold`. :func:`mesh_topology` counts boundary,
non-manifold and inconsistently oriented edges, non-manifold vertices (more than one fan) and
components, vectorized.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .delaunay import edge_order, label_components
from .tables import REGULAR
from .util.arrays import readonly

__all__ = ["TriangleMesh", "half_edges", "mesh_topology"]


@dataclass(frozen=True, eq=False)
class TriangleMesh:
    """A triangle mesh with per-vertex and per-face attributes (the neutral exchange form).

    Attributes
    ----------
    vertices : ndarray of float64, shape (V, 3)
        Coordinates, bit-exact copies of the input points.
    faces : ndarray of int64, shape (F, 3)
        Vertex indices, counter-clockwise seen from outside (normals point out of the solid).
    vertex_ids : ndarray of int64, shape (V,)
        Row of each vertex in the input point cloud (-1 where unknown).
    face_class : ndarray of uint8, shape (F,)
        Edelsbrunner–Mücke class of each face (REGULAR = 2 or SINGULAR = 1).
    face_alpha : ndarray of float64, shape (F,)
        Entry alpha of each face (its ``low`` value: it is in the complex for alpha above it).
    face_component : ndarray of int64, shape (F,)
        Component label of each face (as ``AlphaShape.components``; -1 where unknown).
    vertex_component : ndarray of int64, shape (V,)
    vertex_normals, vertex_colors : ndarray of float64, shape (V, 3), or None
        Carried over from the input cloud when it had them (colours in [0, 1]).
    alpha : float or None
        The alpha the mesh was extracted at.
    """

    vertices: NDArray[np.float64]
    faces: NDArray[np.int64]
    vertex_ids: NDArray[np.int64] | None = None
    face_class: NDArray[np.uint8] | None = None
    face_alpha: NDArray[np.float64] | None = None
    face_component: NDArray[np.int64] | None = None
    vertex_component: NDArray[np.int64] | None = None
    vertex_normals: NDArray[np.float64] | None = None
    vertex_colors: NDArray[np.float64] | None = None
    alpha: float | None = None
    extra: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        v = readonly(self.vertices, np.float64).reshape(-1, 3)
        f = readonly(self.faces, np.int64).reshape(-1, 3)
        nv, nf = len(v), len(f)
        object.__setattr__(self, "vertices", v)
        object.__setattr__(self, "faces", f)
        if len(f) and (f.min() < 0 or f.max() >= nv):
            raise ValueError(f"faces index vertices outside 0..{nv - 1}")
        defaults = {  # (fill value, dtype, rows), made only for a field not given
            "vertex_ids": (-1, np.int64, nv),
            "face_class": (REGULAR, np.uint8, nf),
            "face_alpha": (np.nan, np.float64, nf),
            "face_component": (-1, np.int64, nf),
            "vertex_component": (-1, np.int64, nv),
        }
        for name, (fill, dtype, size) in defaults.items():
            val = getattr(self, name)
            arr = readonly(np.full(size, fill) if val is None else val, dtype)
            if len(arr) != size:
                raise ValueError(f"{name} has {len(arr)} rows, expected {size}")
            object.__setattr__(self, name, arr)
        for name in ("vertex_normals", "vertex_colors"):
            val = getattr(self, name)
            if val is not None:
                arr = readonly(val, np.float64).reshape(-1, 3)
                if len(arr) != nv:
                    raise ValueError(f"{name} has {len(arr)} rows, expected {nv}")
                object.__setattr__(self, name, arr)

    def __repr__(self) -> str:
        return (f"TriangleMesh(vertices={len(self.vertices)}, faces={len(self.faces)}, "
                f"watertight={self.is_watertight}, manifold={self.is_manifold})")

    @property
    def n_vertices(self) -> int:
        return len(self.vertices)

    @property
    def n_faces(self) -> int:
        return len(self.faces)

    @cached_property
    def _cross(self) -> NDArray[np.float64]:
        v = self.vertices - (self.vertices.mean(axis=0) if len(self.vertices) else 0.0)
        a = v[self.faces[:, 0]]
        return np.cross(v[self.faces[:, 1]] - a, v[self.faces[:, 2]] - a)

    @cached_property
    def face_normals(self) -> NDArray[np.float64]:
        """Unit normals, shape (F, 3) (zero for degenerate faces)."""
        n = self._cross.copy()
        length = np.linalg.norm(n, axis=1)
        n[length > 0] /= length[length > 0, None]
        n.setflags(write=False)
        return n

    @cached_property
    def area(self) -> float:
        """Total face area."""
        return float(0.5 * np.linalg.norm(self._cross, axis=1).sum())

    @cached_property
    def volume(self) -> float:
        """Signed enclosed volume (divergence theorem); positive for outward faces of a
        closed mesh. Meaningless for an open mesh."""
        if not len(self.faces):
            return 0.0
        v = self.vertices - self.vertices.mean(axis=0)
        return float(np.einsum("ij,ij->i", self._cross, v[self.faces[:, 0]]).sum() / 6.0)

    @cached_property
    def topology(self) -> dict[str, Any]:
        """Counts: edges, boundary / non-manifold edges, non-manifold vertices, components."""
        return mesh_topology(self.faces, len(self.vertices))

    @property
    def is_watertight(self) -> bool:
        """Every edge has exactly two faces (closed surface), as trimesh means it."""
        t = self.topology
        return t["boundary_edges"] == 0 and t["non_manifold_edges"] == 0

    @property
    def is_winding_consistent(self) -> bool:
        """Every edge with two faces is traversed in opposite directions by them."""
        return self.topology["inconsistent_edges"] == 0

    @property
    def is_manifold(self) -> bool:
        """Every edge has at most two faces and the faces at every vertex form one fan."""
        t = self.topology
        return t["non_manifold_edges"] == 0 and t["non_manifold_vertices"] == 0

    @property
    def euler_characteristic(self) -> int:
        """V - E + F of the surface (vertices that no face uses are not counted)."""
        t = self.topology
        return t["used_vertices"] - t["edges"] + len(self.faces)

    def to(self, library: str, **options: Any) -> Any:
        """As an object of the host ``library`` (``"open3d"``, ``"trimesh"``, ``"pymeshlab"``,
        ``"pyvista"``): ``convert.convert(self, to=library, **options)``, e.g.
        ``color_by="component"``. Every ``to_*`` method below is this call."""
        # upward on purpose (listed in tests/test_layers.py): the adapters build host objects
        from .convert import convert

        return convert(self, to=library, **options)  # type: ignore[arg-type]

    def to_open3d(self, *, tensor: bool = False, **options: Any) -> Any:
        """As an open3d ``TriangleMesh`` (``tensor=True``: ``open3d.t.geometry``)."""
        return self.to("open3d", tensor=tensor, **options)

    def to_trimesh(self, **options: Any) -> Any:
        """As a ``trimesh.Trimesh`` (process=False)."""
        return self.to("trimesh", **options)

    def to_pymeshlab(self, **options: Any) -> Any:
        """As a ``pymeshlab.Mesh`` (safe to ``MeshSet.add_mesh``; see ``convert.pymeshlab``)."""
        return self.to("pymeshlab", **options)

    def to_pyvista(self, **options: Any) -> Any:
        """As a ``pyvista.PolyData`` (attributes in ``point_data`` / ``cell_data``)."""
        return self.to("pyvista", **options)

    def to_meshset(self, **options: Any) -> Any:
        """As a ``pymeshlab.MeshSet`` holding this mesh (every attribute, on the layer)."""
        from .convert import to_meshset  # upward on purpose, as to()

        return to_meshset(self, **options)


def half_edges(faces: NDArray[np.int64], n_vertices: int):
    """Half-edges grouped by undirected edge.

    Returns ``(order, starts, counts, src, dst)``: half-edge ``h = 3 f + k`` runs from
    ``faces[f, k]`` to ``faces[f, (k + 1) % 3]``; ``order`` sorts half-edges by undirected
    edge, ``starts``/``counts`` delimit the groups in that order.
    """
    src = faces.ravel()
    dst = faces[:, [1, 2, 0]].ravel()
    key = np.minimum(src, dst) * np.int64(max(n_vertices, 1)) + np.maximum(src, dst)
    order = edge_order(src, dst, n_vertices)  # = np.argsort(key, kind="stable")
    ks = key[order]
    starts = np.flatnonzero(np.r_[True, ks[1:] != ks[:-1]]) if len(ks) else np.zeros(0, int)
    counts = np.diff(np.r_[starts, len(ks)])
    return order, starts, counts, src, dst


def _corner_links(h1: NDArray[np.int64], h2: NDArray[np.int64]
                  ) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """Corner pairs joined by pairing half-edge h1 (u -> v) with its opposite h2 (v -> u)."""
    f1, k1 = np.divmod(h1, 3)
    f2, k2 = np.divmod(h2, 3)
    a = np.r_[3 * f1 + k1, 3 * f1 + (k1 + 1) % 3]
    b = np.r_[3 * f2 + (k2 + 1) % 3, 3 * f2 + k2]
    return a, b


def mesh_topology(faces: NDArray[np.int64], n_vertices: int) -> dict[str, Any]:
    """Edge and vertex manifoldness counts of a triangle mesh (vectorized)."""
    nf = len(faces)
    if nf == 0:
        return {"edges": 0, "boundary_edges": 0, "non_manifold_edges": 0,
                "inconsistent_edges": 0, "non_manifold_vertices": 0, "used_vertices": 0,
                "connected_components": 0}
    order, starts, counts, src, dst = half_edges(faces, n_vertices)
    two = starts[counts == 2]
    h1, h2 = order[two], order[two + 1]
    inconsistent = int(np.count_nonzero(src[h1] == src[h2]))
    # Vertex fans: corners at the same vertex linked through manifold edges.
    a, b = _corner_links(h1, h2)
    same = faces.ravel()[a] == faces.ravel()[b]  # inconsistent pairs link the wrong corners
    a, b = a[same], b[same]
    if inconsistent:
        # u->v and u->v: corner k1 pairs with k2, k1+1 with k2+1
        bad = src[h1] == src[h2]
        f1, k1 = np.divmod(h1[bad], 3)
        f2, k2 = np.divmod(h2[bad], 3)
        a = np.r_[a, 3 * f1 + k1, 3 * f1 + (k1 + 1) % 3]
        b = np.r_[b, 3 * f2 + k2, 3 * f2 + (k2 + 1) % 3]
    nc = 3 * nf
    n_fans, fan, root = label_components(nc, a, b, roots=True)
    corner_vertex = faces.ravel()
    used = np.unique(corner_vertex)
    # one corner per fan (its smallest): the fans at every vertex
    fans_per_vertex = np.bincount(corner_vertex[root == np.arange(nc)], minlength=n_vertices)
    # Faces connected through shared vertices: the components of the graph of faces and
    # vertices (node nf + v) that hold a face.
    _, lab, _ = label_components(nf + n_vertices, np.repeat(np.arange(nf), 3),
                                 nf + corner_vertex)
    n_comp = len(np.unique(lab[:nf]))
    return {
        "edges": int(len(starts)),
        "boundary_edges": int(np.count_nonzero(counts == 1)),
        "non_manifold_edges": int(np.count_nonzero(counts > 2)),
        "inconsistent_edges": inconsistent,
        "non_manifold_vertices": int(np.count_nonzero(fans_per_vertex > 1)),
        "used_vertices": int(len(used)),
        "connected_components": int(n_comp),
        "fans": int(n_fans),
    }
