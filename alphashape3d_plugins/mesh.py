"""The neutral boundary mesh of an alpha shape, and the topology checks of any triangle mesh.

``boundary_mesh`` turns the regular (and, in general mode, the singular) triangles into a
:class:`TriangleMesh` with float64 vertices exactly as input and outward faces.

Manifold repair (``manifold=True``): where 2k > 2 boundary faces meet at an edge, the faces
are sorted by angle around it and each is paired with its neighbour across the *solid* wedge;
face corners linked by these pairings (and by ordinary shared edges) form the new vertices, so
a vertex where the solid pinches, or an edge where two parts of the solid touch, is split into
one copy per sheet. No face is added, moved or removed; only vertex indices change.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import breadth_first_order, connected_components

from .tables import REGULAR, SINGULAR

if TYPE_CHECKING:
    from .shape import AlphaShape

__all__ = ["TriangleMesh", "boundary_mesh", "half_edges", "mesh_topology"]


def _ro(a: Any, dtype: Any = None) -> Any:
    if a is None:
        return None
    arr = np.ascontiguousarray(a, dtype=dtype)
    arr.setflags(write=False)
    return arr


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
        v = _ro(self.vertices, np.float64).reshape(-1, 3)
        f = _ro(self.faces, np.int64).reshape(-1, 3)
        nv, nf = len(v), len(f)
        object.__setattr__(self, "vertices", v)
        object.__setattr__(self, "faces", f)
        if len(f) and (f.min() < 0 or f.max() >= nv):
            raise ValueError(f"faces index vertices outside 0..{nv - 1}")
        defaults = {
            "vertex_ids": (np.full(nv, -1), np.int64, nv),
            "face_class": (np.full(nf, REGULAR), np.uint8, nf),
            "face_alpha": (np.full(nf, np.nan), np.float64, nf),
            "face_component": (np.full(nf, -1), np.int64, nf),
            "vertex_component": (np.full(nv, -1), np.int64, nv),
        }
        for name, (default, dtype, size) in defaults.items():
            val = getattr(self, name)
            arr = _ro(default if val is None else val, dtype)
            if len(arr) != size:
                raise ValueError(f"{name} has {len(arr)} rows, expected {size}")
            object.__setattr__(self, name, arr)
        for name in ("vertex_normals", "vertex_colors"):
            val = getattr(self, name)
            if val is not None:
                arr = _ro(val, np.float64).reshape(-1, 3)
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


def half_edges(faces: NDArray[np.int64], n_vertices: int):  # type: ignore[no-untyped-def]
    """Half-edges grouped by undirected edge.

    Returns ``(order, starts, counts, src, dst)``: half-edge ``h = 3 f + k`` runs from
    ``faces[f, k]`` to ``faces[f, (k + 1) % 3]``; ``order`` sorts half-edges by undirected
    edge, ``starts``/``counts`` delimit the groups in that order.
    """
    src = faces.ravel()
    dst = faces[:, [1, 2, 0]].ravel()
    key = np.minimum(src, dst) * np.int64(max(n_vertices, 1)) + np.maximum(src, dst)
    order = np.argsort(key, kind="stable")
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
    g = coo_matrix((np.ones(len(a), dtype=np.int8), (a, b)), shape=(nc, nc))
    n_fans, fan = connected_components(g, directed=False)
    corner_vertex = faces.ravel()
    used = np.unique(corner_vertex)
    fans_per_vertex = np.bincount(corner_vertex[np.unique(fan, return_index=True)[1]],
                                  minlength=n_vertices)
    # Faces connected through shared vertices.
    fg = coo_matrix((np.ones(nc, dtype=np.int8),
                     (np.repeat(np.arange(nf), 3), corner_vertex)), shape=(nf, n_vertices))
    adj = (fg @ fg.T).tocoo()
    n_comp, _ = connected_components(adj, directed=False)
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


def _pairing(faces: NDArray[np.int64], coords: NDArray[np.float64]):  # type: ignore[no-untyped-def]
    """Half-edge pairings at every edge.

    Returns ``(h1, h2, h, candidates, group)``: manifold edges pair ``h1[i]`` with ``h2[i]``;
    at edges with 2k > 2 faces, half-edge ``h[j]`` (of edge ``group[j]``) pairs with
    ``h[candidates[c, j]]`` under matching ``c`` (0: across the solid wedges, 1: across the
    empty ones, 2-4: the mixed matchings of six faces).
    """
    order, starts, counts, src, dst = half_edges(faces, len(coords))
    two = starts[counts == 2]
    h1, h2 = order[two], order[two + 1]
    many = np.flatnonzero(counts > 2)
    cnt = counts[many]
    grp = np.repeat(np.arange(len(many)), cnt)
    first = np.cumsum(cnt) - cnt
    pos = np.arange(cnt.sum()) - np.repeat(first, cnt)
    h = order[np.repeat(starts[many], cnt) + pos]
    if not len(h):
        e = np.zeros(0, dtype=np.int64)
        return h1, h2, e, np.zeros((5, 0), dtype=np.int64), e
    f, k = np.divmod(h, 3)
    lo = np.minimum(src[h], dst[h])
    hi = np.maximum(src[h], dst[h])
    third = faces[f, (k + 2) % 3]
    axis = coords[hi] - coords[lo]
    axis /= np.linalg.norm(axis, axis=1, keepdims=True)
    r = coords[third] - coords[lo]
    r -= np.einsum("ij,ij->i", r, axis)[:, None] * axis
    u0 = r[np.repeat(first, cnt)]
    u0 /= np.linalg.norm(u0, axis=1, keepdims=True)
    w0 = np.cross(axis, u0)
    theta = np.arctan2(np.einsum("ij,ij->i", r, w0), np.einsum("ij,ij->i", r, u0))
    p = coords[faces[f]]
    normal = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    solid_ahead = np.einsum("ij,ij->i", normal, np.cross(axis, r)) < 0
    srt = np.lexsort((theta, grp))
    h, solid_ahead = h[srt], solid_ahead[srt]
    base = np.repeat(first, cnt)
    size = np.repeat(cnt, cnt)
    step = np.where(solid_ahead, 1, -1)
    # Candidate matchings (rows), all orientation-consistent and non-crossing around the
    # edge: across the solid wedges, across the empty ones, and for six faces the three
    # mixed ones (one pair across three wedges, j with j + 3).
    cands = [base + (pos + step) % size, base + (pos - step) % size]
    for j in range(3):
        rel = (pos - j) % size
        mixed = np.select([rel == 0, rel == 3, rel == 1, rel == 2, rel == 4],
                          [j + 3, j, j + 2, j + 1, j + 5], j + 4) % size
        cands.append(np.where(size == 6, base + mixed, cands[0]))
    # Where faces nearly coincide (slivers of no volume) the angular order need not alternate
    # in direction and the matchings above are not involutions: pair the k-th half-edge
    # running lo -> hi with the k-th running hi -> lo, in angular order (always consistent).
    forward = (src[h] < dst[h])
    rank = np.lexsort((np.arange(len(h)), ~forward, grp))  # per group: forward first
    half = np.repeat(cnt // 2, cnt)
    seq = np.empty(len(h), dtype=np.int64)
    seq[rank] = rank[np.where(forward[rank], np.arange(len(h)) + half[rank],
                              np.arange(len(h)) - half[rank])]
    valid0 = np.ones(len(many), dtype=bool)
    np.logical_and.at(valid0, grp, cands[0][cands[0]] == np.arange(len(h)))
    valid0 &= np.bincount(grp, weights=forward, minlength=len(many)) * 2 == cnt
    cands = [np.where(valid0[grp], c, seq) for c in cands]
    return h1, h2, h, np.stack(cands), grp


def split_nonmanifold(faces: NDArray[np.int64], coords: NDArray[np.float64]
                      ) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """New faces and, per new vertex, its old vertex: one copy per sheet at every edge and
    vertex where the oriented boundary of a solid touches itself.

    Faces around an edge of 2k > 2 faces are first paired across the solid wedges. Where a
    vertex's single fan still passes such an edge twice (the surface is glued to itself
    there), that edge is re-paired by its next non-crossing matching (across the empty
    wedges, then for six faces the mixed ones), which splits the fan; repeated until every
    edge has two faces (a few rounds in practice; ``is_manifold`` reports any leftover).

    The fan segments through ordinary (two-face) edges are found once; each round only joins
    segments through the pairings at the crowded edges, so a round costs in proportion to
    those edges, not to the mesh.
    """
    h1, h2, h, cands, grp = _pairing(faces, coords)
    nc = 3 * len(faces)
    a0, b0 = _corner_links(h1, h2)
    g = coo_matrix((np.ones(len(a0), dtype=np.int8), (a0, b0)), shape=(nc, nc))
    n_seg, seg = connected_components(g, directed=False)
    label = seg
    if len(h):
        f, k = np.divmod(h, 3)
        cu, cv = 3 * f + k, 3 * f + (k + 1) % 3  # corners at the half-edge's two ends
        n_groups = int(grp.max()) + 1
        choice = np.zeros(n_groups, dtype=np.int64)
        n_choices = np.where(np.bincount(grp, minlength=n_groups) == 6, len(cands), 2)
        idx = np.arange(len(h))
        for _ in range(12):
            partner = cands[choice[grp], idx]
            keep = (partner[partner] == idx) & (idx < partner)
            a, b = _corner_links(h[keep], h[partner[keep]])
            g2 = coo_matrix((np.ones(len(a), dtype=np.int8), (seg[a], seg[b])),
                            shape=(n_seg, n_seg))
            _, joined = connected_components(g2, directed=False)
            label = joined[seg]
            # An edge of the new mesh with more than two faces can only come from one group.
            lo = np.minimum(label[cu], label[cv])
            hi = np.maximum(label[cu], label[cv])
            key = np.lexsort((hi, lo, grp))
            kg, kl, kh = grp[key], lo[key], hi[key]
            new = np.r_[True, (kg[1:] != kg[:-1]) | (kl[1:] != kl[:-1]) | (kh[1:] != kh[:-1])]
            run = np.diff(np.r_[np.flatnonzero(new), len(key)])
            bad = np.unique(kg[new][run > 2])
            if not len(bad):
                break
            choice[bad] = (choice[bad] + 1) % n_choices[bad]
    # Number the copies by first appearance (stable, readable output).
    first = np.unique(label, return_index=True)[1]
    rank = np.empty(label.max() + 1 if nc else 0, dtype=np.int64)
    used = label[np.sort(first)]
    rank[used] = np.arange(len(used))
    new_faces = rank[label]
    old = np.empty(len(used), dtype=np.int64)
    old[new_faces] = faces.ravel()
    return new_faces.reshape(-1, 3), old


def orient_sheets(faces: NDArray[np.int64], coords: NDArray[np.float64]) -> NDArray[np.int64]:
    """Orient faces consistently across edges shared by exactly two of them, per connected
    sheet (a spanning tree from each sheet, parities by pointer jumping); each sheet is then
    turned so that its normals point away from its centroid on balance (outward when closed)."""
    nf = len(faces)
    if nf == 0:
        return faces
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
    out = faces.copy()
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


def boundary_mesh(shape: AlphaShape, *, mode: str = "regularized", manifold: bool = True
                  ) -> TriangleMesh:
    """The shape's boundary as a :class:`TriangleMesh` (see ``AlphaShape.mesh``)."""
    from .measures import outward_flip

    spec = shape.spectrum
    state = shape.triangles.state
    rows = np.flatnonzero(state == REGULAR)
    faces = spec.triangles.vertices[rows].copy()  # input point ids
    turn = outward_flip(shape, rows)
    faces[turn] = faces[turn][:, [0, 2, 1]]
    cls = np.full(len(rows), REGULAR, dtype=np.uint8)
    coords = spec.points
    if manifold and len(faces):
        local, inv = np.unique(faces, return_inverse=True)
        new_faces, old = split_nonmanifold(inv.reshape(-1, 3), coords[local])
        faces_ids = new_faces
        vertex_ids = local[old]
    else:
        vertex_ids, inv = np.unique(faces, return_inverse=True)
        faces_ids = inv.reshape(-1, 3)
    if mode == "general":
        srows = np.flatnonzero(state == SINGULAR)
        if len(srows):
            sfaces = orient_sheets(spec.triangles.vertices[srows], coords)
            # Singular faces reuse the regular part's vertex (its first copy) where shared.
            slot = np.full(spec.n_points, -1, dtype=np.int64)
            slot[vertex_ids[::-1]] = np.arange(len(vertex_ids))[::-1]
            new_ids = np.setdiff1d(np.unique(sfaces), vertex_ids)
            slot[new_ids] = len(vertex_ids) + np.arange(len(new_ids))
            faces_ids = np.r_[faces_ids, slot[sfaces]]
            vertex_ids = np.r_[vertex_ids, new_ids]
            rows = np.r_[rows, srows]
            cls = np.r_[cls, np.full(len(srows), SINGULAR, dtype=np.uint8)]
    comp = shape.components
    attrs = spec.__dict__.get("point_attributes") or {}
    normals = attrs.get("normals")
    colors = attrs.get("colors")
    return TriangleMesh(
        vertices=coords[vertex_ids],
        faces=faces_ids,
        vertex_ids=vertex_ids,
        face_class=cls,
        face_alpha=spec.triangles.low[rows],
        face_component=comp[spec.triangles.vertices[rows, 0]],
        vertex_component=comp[vertex_ids],
        vertex_normals=None if normals is None else normals[vertex_ids],
        vertex_colors=None if colors is None else colors[vertex_ids],
        alpha=shape.alpha,
    )
