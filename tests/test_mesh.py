"""The mesh layer on hand-built complexes: container, orientation, boundary and manifold repair.

Each complex is built by hand (cube grids split into six tetrahedra per cube, stars of cells
around one edge), a set of cells is declared solid, and the boundary is oriented and repaired
with the array functions alone (no spectrum). Every result must be a closed, oriented
2-manifold (every edge in exactly two faces, once in each direction; one fan per vertex) whose
enclosed volume is the volume of the solid cells.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from alphashape3d_plugins.boundary import boundary_faces, cell_boundary
from alphashape3d_plugins.delaunay import (
    cell_neighbors,
    orient_cells,
    pinched_edges,
    signed_volumes6,
)
from alphashape3d_plugins.manifold import fan_labels, split_nonmanifold
from alphashape3d_plugins.mesh import TriangleMesh, mesh_topology
from alphashape3d_plugins.orient import cell_parity, faces_into, outward_flip


# ----------------------------------------------------------------------------- complexes
def _orient(points: np.ndarray, cells: np.ndarray) -> np.ndarray:
    cells = np.array(cells, dtype=np.int64)
    neg = signed_volumes6(points, cells) < 0
    cells[neg] = cells[neg][:, [1, 0, 2, 3]]
    return cells


def cube_grid(nx: int, ny: int, nz: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Points of an (nx+1, ny+1, nz+1) grid, six cells per unit cube (Freudenthal: around
    the cube's diagonal (0,0,0)-(1,1,1)), and the cube (i, j, k) of every cell."""
    idx = np.arange((nx + 1) * (ny + 1) * (nz + 1)).reshape(nx + 1, ny + 1, nz + 1)
    pts = np.stack(np.meshgrid(np.arange(nx + 1.0), np.arange(ny + 1.0), np.arange(nz + 1.0),
                               indexing="ij"), -1).reshape(-1, 3)
    cells, cube = [], []
    for i, j, k in itertools.product(range(nx), range(ny), range(nz)):
        for perm in itertools.permutations(range(3)):
            p = np.array([i, j, k])
            path = [idx[tuple(p)]]
            for axis in perm:
                p = p.copy()
                p[axis] += 1
                path.append(idx[tuple(p)])
            cells.append(path)
            cube.append((i, j, k))
    return pts, _orient(pts, np.array(cells)), np.array(cube)


def star(angles: list[float], radii: list[float] | None = None, *, closed: bool = True
         ) -> tuple[np.ndarray, np.ndarray]:
    """Cells (a, b, r_i, r_i+1) around the edge a = (0, 0, -1), b = (0, 0, 1), with ring
    points r_i at the given angles (and radii); ``closed=False`` leaves the cycle open (the
    edge is then on the hull)."""
    radii = radii or [1.0] * len(angles)
    ring = [(r * np.cos(t), r * np.sin(t), 0.0) for t, r in zip(angles, radii, strict=True)]
    pts = np.array([(0, 0, -1.0), (0, 0, 1.0), *ring])
    m = len(angles)
    cells = [(0, 1, 2 + i, 2 + (i + 1) % m) for i in range(m if closed else m - 1)]
    return pts, _orient(pts, np.array(cells))


def repair(points: np.ndarray, cells: np.ndarray, solid: np.ndarray
           ) -> tuple[TriangleMesh, np.ndarray]:
    """The manifold boundary mesh of the solid cells, and the outward faces before repair."""
    nb = cell_neighbors(cells)
    tri, tc, to = cell_boundary(cells, nb, solid)
    faces, fcell = boundary_faces(tri, tc, to, cells, nb, solid, points)
    new, vert = split_nonmanifold(faces, fcell, cells, nb, solid)
    np.testing.assert_array_equal(vert[new], faces)  # same faces, only vertices copied
    return TriangleMesh(points[vert], new, vertex_ids=vert), faces


def _exact_ints(vertices: np.ndarray) -> np.ndarray:
    """The coordinates as exact Python integers, all scaled by one power of two."""
    m, e = np.frexp(np.asarray(vertices, dtype=np.float64))
    mant = (m * 2.0**53).astype(np.int64)  # exact: 53-bit mantissas
    e = e.astype(np.int64) - 53
    shift = e - e[mant != 0].min() if (mant != 0).any() else np.zeros_like(e)
    shift = np.where(mant != 0, shift, 0)
    out = np.empty(mant.shape, dtype=object)
    flat_m, flat_s = mant.ravel().tolist(), shift.ravel().tolist()
    out.ravel()[:] = [mi << si for mi, si in zip(flat_m, flat_s, strict=True)]
    return out


def exact_volume(vertices: np.ndarray, faces: np.ndarray) -> int:
    """Six times the enclosed volume (divergence theorem) in exact integer arithmetic, in the
    units of :func:`_exact_ints` (compare only results on the same ``vertices``)."""
    x = _exact_ints(vertices)
    a, b, c = x[faces[:, 0]], x[faces[:, 1]], x[faces[:, 2]]
    det = (a[:, 0] * (b[:, 1] * c[:, 2] - b[:, 2] * c[:, 1])
           - a[:, 1] * (b[:, 0] * c[:, 2] - b[:, 2] * c[:, 0])
           + a[:, 2] * (b[:, 0] * c[:, 1] - b[:, 1] * c[:, 0]))
    return int(det.sum()) if len(det) else 0


def exact_cell_volume(points: np.ndarray, cells: np.ndarray) -> int:
    """Six times the signed volume of the cells, exactly, in the units of exact_volume."""
    return exact_volume(points, np.concatenate([cells[:, [1, 2, 3]], cells[:, [0, 3, 2]],
                                                cells[:, [0, 1, 3]], cells[:, [0, 2, 1]]]))


def assert_closed_oriented_manifold(mesh: TriangleMesh) -> None:
    t = mesh.topology
    assert t["boundary_edges"] == 0 and t["non_manifold_edges"] == 0, t   # closed
    assert t["inconsistent_edges"] == 0, t                                # oriented
    assert t["non_manifold_vertices"] == 0, t                             # one fan each
    f = np.sort(mesh.faces, axis=1)
    assert (f[:, 1:] != f[:, :-1]).all()                                  # no repeated vertex
    ids = np.sort(mesh.vertex_ids[mesh.faces], axis=1)
    assert len(np.unique(ids, axis=0)) == len(ids)                        # no duplicated face
    assert mesh.euler_characteristic % 2 == 0
    assert mesh.euler_characteristic <= 2 * t["connected_components"]


# ----------------------------------------------------------------------------- container
def test_trianglemesh_freezes_a_view_not_the_callers_arrays():
    v = np.eye(4)[:, :3].copy()
    f = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]], dtype=np.int64)
    mesh = TriangleMesh(v, f)
    assert v.flags.writeable and f.flags.writeable
    assert not mesh.vertices.flags.writeable and not mesh.faces.flags.writeable
    assert np.shares_memory(mesh.vertices, v)  # zero-copy where the array already fits
    with pytest.raises(ValueError):
        mesh.vertices[0, 0] = 1.0
    v[0, 0] = 0.0  # the caller's array stays theirs


def test_topology_counts_on_hand_meshes():
    tet = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])
    t = mesh_topology(tet, 4)
    assert (t["edges"], t["boundary_edges"], t["non_manifold_edges"]) == (6, 0, 0)
    assert t["inconsistent_edges"] == 0 and t["non_manifold_vertices"] == 0
    flipped = tet.copy()
    flipped[0] = flipped[0, [0, 2, 1]]
    assert mesh_topology(flipped, 4)["inconsistent_edges"] == 3
    # two tetrahedra sharing vertex 0 only: one vertex with two fans
    two = np.r_[tet, np.where(tet == 0, 0, tet + 3)]
    t = mesh_topology(two, 7)
    assert t["non_manifold_vertices"] == 1 and t["connected_components"] == 1
    # three triangles on one edge
    fan = np.array([[0, 1, 2], [1, 0, 3], [0, 1, 4]])
    t = mesh_topology(fan, 5)
    assert t["non_manifold_edges"] == 1 and t["boundary_edges"] == 6


# ----------------------------------------------------------------------------- orientation
def test_faces_into_reads_the_cell_order():
    cell = np.array([[0, 1, 2, 3]])
    pts = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]])
    assert signed_volumes6(pts, cell)[0] > 0
    # (1, 2, 3) with opposite 0: the normal (p2-p1)x(p3-p1) points away from p0
    assert not faces_into(cell, np.array([[1, 2, 3]]), np.array([0]))[0]
    assert faces_into(cell, np.array([[1, 3, 2]]), np.array([0]))[0]
    assert not faces_into(cell, np.array([[0, 2, 1]]), np.array([3]))[0]


@pytest.mark.parametrize("dtype", [np.int32, np.int64])
def test_faces_into_is_the_sign_of_the_orientation_on_every_ordering(dtype):
    # every ordering of the cell's row and of the triangle's against the determinant's sign,
    # with vertex ids in every relative order (the inversion-parity identity behind it)
    rng = np.random.default_rng(5)
    pts = rng.random((40, 3))
    cells, tri, opp, want = [], [], [], []
    for _ in range(60):
        v = rng.choice(len(pts), 4, replace=False)
        for perm in itertools.permutations(range(4)):
            c = v[list(perm)]
            pos = signed_volumes6(pts, c[None])[0] > 0
            for k in range(4):
                face = np.delete(c, k)
                for fperm in itertools.permutations(range(3)):
                    f = face[list(fperm)]
                    # (b - a) x (c - a) points to the opposite vertex in a positive cell
                    d = np.dot(np.cross(pts[f[1]] - pts[f[0]], pts[f[2]] - pts[f[0]]),
                               pts[c[k]] - pts[f[0]])
                    cells.append(c if pos else c[[1, 0, 2, 3]])
                    tri.append(f)
                    opp.append(c[k])
                    want.append(d > 0)
    cells_a = np.array(cells, dtype=dtype)
    got = faces_into(cells_a, np.array(tri, dtype=dtype), np.array(opp, dtype=dtype))
    np.testing.assert_array_equal(got, np.array(want))
    assert 0.3 < np.mean(want) < 0.7


def test_cell_parity_follows_neighbours_into_flat_cells():
    # a flat cell (two ring points on one ray from the edge) between two proper cells
    pts, cells = star([0.0, 1.0, 1.0, 2.5, 4.0], [1.0, 1.0, 2.0, 1.0, 1.0])
    flat = np.flatnonzero(np.abs(signed_volumes6(pts, cells)) < 1e-12)
    assert len(flat) == 1
    nb = cell_neighbors(cells)
    for swap in (False, True):
        c = cells.copy()
        if swap:
            c[flat] = c[flat][:, [1, 0, 2, 3]]
        par = cell_parity(c, nb, pts, np.arange(len(c)))
        assert not par[np.setdiff1d(np.arange(len(c)), flat)].any()
        # the flat row, corrected by its parity, is consistent with its neighbours: the
        # boundary of all cells is then oriented even through the flat one
        solid = np.ones(len(c), dtype=bool)
        tri, tc, to = cell_boundary(c, nb, solid)
        faces, _ = boundary_faces(tri, tc, to, c, nb, solid, pts)
        assert mesh_topology(faces, len(pts))["inconsistent_edges"] == 0


@pytest.mark.parametrize("swap", [False, True])
def test_outward_flip_with_a_flat_solid_cell(swap):
    pts, cells = star([0.0, 1.0, 1.0, 2.5, 4.0], [1.0, 1.0, 2.0, 1.0, 1.0])
    nb = cell_neighbors(cells)
    flat = np.flatnonzero(np.abs(signed_volumes6(pts, cells)) < 1e-12)
    if swap:
        cells[flat] = cells[flat][:, [1, 0, 2, 3]]
    solid = np.zeros(len(cells), dtype=bool)
    solid[[0, 1, 2]] = True  # the flat cell and its two neighbours
    solid[flat] = True
    mesh, _ = repair(pts, cells, solid)
    assert_closed_oriented_manifold(mesh)
    assert mesh.volume == pytest.approx(np.abs(signed_volumes6(pts, cells[solid])).sum() / 6,
                                        rel=1e-12)
    tri, tc, to = cell_boundary(cells, nb, solid)
    flips = outward_flip(tri, tc[:, 0], to[:, 0], cells, nb, pts)
    assert flips.dtype == bool and len(flips) == len(tri)


def _folded_star(delta: float) -> tuple[np.ndarray, np.ndarray]:
    """A star whose ring steps back by ``delta`` radians once: the cell (a, b, r1, r2) is a
    sliver folded over its neighbours (a consistent complex whose realization covers the
    wedge between 1 - delta and 1 three times), as qhull's float64 triangulation leaves on
    jittered grids. Its determinant is small and reliably of the sign against the complex."""
    pts, cells = star([0.0, 1.0, 1.0 - delta, 2.5, 4.0])
    return pts, cells


@pytest.mark.parametrize("delta", [2e-12, 2e-11, 1e-10])
def test_orient_cells_turns_a_folded_sliver_against_its_sign(delta):
    pts, by_sign = _folded_star(delta)  # rows oriented by their determinant's sign
    nb = cell_neighbors(by_sign)
    det = signed_volumes6(pts, by_sign)
    assert (det > 0).all() and 1e-13 < det[1] / 4 < 1e-9  # trusted by sign: all but cell 1
    solid = np.ones(len(by_sign), dtype=bool)
    tri, tc, to = cell_boundary(by_sign, nb, solid)
    into = faces_into(by_sign[tc[:, 0]], tri, to[:, 0])
    faces = np.where(into[:, None], tri[:, [0, 2, 1]], tri)
    assert mesh_topology(faces, len(pts))["inconsistent_edges"] > 0  # the bug: read by sign
    cells, nbrs, folds = orient_cells(pts, by_sign, nb)
    assert folds == 1
    assert (signed_volumes6(pts, cells) < 0).tolist() == [False, True, False, False, False]
    np.testing.assert_array_equal(nbrs, cell_neighbors(cells))  # columns moved with the rows
    mesh, _ = repair(pts, cells, solid)
    assert_closed_oriented_manifold(mesh)
    # the fold counts negatively: the mesh encloses the signed sum, the union's volume
    np.testing.assert_allclose(mesh.volume, signed_volumes6(pts, cells).sum() / 6, rtol=1e-12)
    # cell_parity applies the same rule to rows oriented by sign: only the fold is reversed
    par = cell_parity(by_sign, nb, pts, np.arange(len(by_sign)))
    assert par.tolist() == [False, True, False, False, False]


def test_orient_cells_keeps_a_consistent_triangulation():
    pts, cells, _ = cube_grid(2, 2, 1)
    nb = cell_neighbors(cells)
    got, gnb, folds = orient_cells(pts, cells, nb)
    assert folds == 0
    np.testing.assert_array_equal(got, cells)
    np.testing.assert_array_equal(gnb, nb)
    # rows given in the wrong order are turned back by their (reliable) signs
    bad = cells.copy()
    bad[::3] = bad[::3][:, [1, 0, 2, 3]]
    np.testing.assert_array_equal(orient_cells(pts, bad, cell_neighbors(bad))[0], cells)


def test_pinched_edges_finds_an_edge_held_by_two_cycles():
    pts, one = star(_ring(4))
    assert not len(pinched_edges(one, cell_neighbors(one), np.arange(len(one)))[0])
    # a second cycle of cells around the same edge (0, 1), on ring points of its own
    ring2 = [(1.5 * np.cos(t + 0.3), 1.5 * np.sin(t + 0.3), 0.2) for t in _ring(4)]
    pts = np.r_[pts, ring2]
    two = np.r_[one, _orient(pts, np.array([(0, 1, 6 + i, 6 + (i + 1) % 4) for i in range(4)]))]
    nb = cell_neighbors(two)
    eid, cell, part, ends = pinched_edges(two, nb, np.array([5]))  # found from any cell of it
    assert eid.tolist() == [0] * 8 and sorted(cell.tolist()) == list(range(8))
    assert ends.tolist() == [[0, 1]]
    first, second = set(part[cell < 4].tolist()), set(part[cell >= 4].tolist())
    assert len(first) == len(second) == 1 and first != second  # one id per cycle
    # an open chain on the hull is one component too
    pts3, chain = star(_ring(6)[:4], closed=False)
    assert not len(pinched_edges(chain, cell_neighbors(chain), np.arange(len(chain)))[0])


# ----------------------------------------------------------------------------- repair
def _ring(m: int) -> list[float]:
    return list(2 * np.pi * np.arange(m) / m)


@pytest.mark.parametrize("n_faces", [4, 6, 8])
def test_edge_of_2k_faces_alternating_cells(n_faces):
    pts, cells = star(_ring(n_faces))
    solid = np.arange(len(cells)) % 2 == 0  # k tetrahedra sharing only the edge (a, b)
    mesh, faces = repair(pts, cells, solid)
    assert mesh_topology(faces, len(pts))["non_manifold_edges"] == 1  # before: 2k faces
    assert_closed_oriented_manifold(mesh)
    k = n_faces // 2
    assert mesh.topology["connected_components"] == k
    assert mesh.euler_characteristic == 2 * k
    assert np.bincount(mesh.vertex_ids)[[0, 1]].tolist() == [k, k]  # a and b: k copies each
    assert exact_volume(pts, mesh.vertex_ids[mesh.faces]) == exact_cell_volume(pts, cells[solid])


def test_two_tetrahedra_sharing_an_edge():
    pts, cells = star(_ring(5))
    solid = np.isin(np.arange(5), [0, 2])
    mesh, _ = repair(pts, cells, solid)
    assert_closed_oriented_manifold(mesh)
    assert mesh.n_vertices == 8 and mesh.euler_characteristic == 4
    assert exact_volume(pts, mesh.vertex_ids[mesh.faces]) == exact_cell_volume(pts, cells[solid])


@pytest.mark.parametrize("pattern", [(0, 1, 3, 5, 6), (0, 1, 2, 4, 5), (0, 2, 3, 4, 6)])
def test_edge_with_wedges_of_several_cells(pattern):
    pts, cells = star(_ring(8))
    solid = np.isin(np.arange(8), pattern)
    mesh, faces = repair(pts, cells, solid)
    assert_closed_oriented_manifold(mesh)
    assert exact_volume(pts, mesh.vertex_ids[mesh.faces]) == exact_cell_volume(pts, cells[solid])


@pytest.mark.parametrize("pattern", [(0, 2), (0, 2, 4), (1, 3), (0, 1, 3)])
def test_hull_edge_open_cycle(pattern):
    # cells on a half turn only: the edge is on the hull, the outside is one empty wedge
    pts, cells = star(list(np.linspace(0, np.pi, 7)), closed=False)
    solid = np.isin(np.arange(len(cells)), pattern)
    mesh, _ = repair(pts, cells, solid)
    assert_closed_oriented_manifold(mesh)
    assert exact_volume(pts, mesh.vertex_ids[mesh.faces]) == exact_cell_volume(pts, cells[solid])


def test_slivers_around_an_edge():
    # ring points 1e-9 rad apart: cells of almost no volume, solid and empty alternating
    ang = [0.0, 1e-9, 2e-9, 2.0, 2.0 + 1e-9, 4.0]
    pts, cells = star(ang)
    for pattern in [(0, 2, 4), (1, 3, 5), (0, 1, 3)]:
        solid = np.isin(np.arange(len(cells)), pattern)
        mesh, _ = repair(pts, cells, solid)
        assert_closed_oriented_manifold(mesh)
        assert (exact_volume(pts, mesh.vertex_ids[mesh.faces])
                == exact_cell_volume(pts, cells[solid]))


def test_two_cubes_sharing_an_edge():
    pts, cells, cube = cube_grid(2, 2, 1)
    solid = ((cube == (0, 0, 0)).all(1)) | ((cube == (1, 1, 0)).all(1))
    mesh, _ = repair(pts, cells, solid)
    assert_closed_oriented_manifold(mesh)
    assert mesh.volume == pytest.approx(2.0, rel=1e-14)
    assert mesh.euler_characteristic == 4 and mesh.topology["connected_components"] == 2
    assert mesh.n_vertices == 16  # 14 corners, the two of the shared edge twice


def test_two_cubes_sharing_a_vertex():
    pts, cells, cube = cube_grid(2, 2, 2)
    solid = ((cube == (0, 0, 0)).all(1)) | ((cube == (1, 1, 1)).all(1))
    mesh, faces = repair(pts, cells, solid)
    assert mesh_topology(faces, len(pts))["non_manifold_vertices"] == 1  # pinched before
    assert_closed_oriented_manifold(mesh)
    assert mesh.volume == pytest.approx(2.0, rel=1e-14)
    assert mesh.n_vertices == 16 and mesh.euler_characteristic == 4


def test_c_shaped_vertices_on_both_ends_of_an_edge():
    # Two cubes meet along a vertical edge (a, b); below a and above b three of the four
    # cubes around the edge's line are solid, so near a (and near b) the solid is one piece
    # whose two ends touch along the edge: pairing across the solid wedges leaves a single
    # fan at each end that passes the edge twice, and the edge would keep four faces.
    pts, cells, cube = cube_grid(2, 2, 3)
    quads = {(1, 1), (0, 1), (0, 0)}
    solid = np.array([((i, j) in quads) if k != 1 else ((i, j) in {(1, 1), (0, 0)})
                      for i, j, k in cube])
    mesh, faces = repair(pts, cells, solid)
    assert mesh_topology(faces, len(pts))["non_manifold_edges"] == 1
    assert_closed_oriented_manifold(mesh)
    assert mesh.volume == pytest.approx(8.0, rel=1e-14)


@pytest.mark.parametrize("seed", range(6))
def test_random_cube_sets(seed):
    # random unions of unit cubes in a 3^3 block: many touching edges and vertices
    pts, cells, cube = cube_grid(3, 3, 3)
    rng = np.random.default_rng(seed)
    chosen = rng.random((3, 3, 3)) < 0.45
    solid = chosen[cube[:, 0], cube[:, 1], cube[:, 2]]
    if not solid.any():
        return
    mesh, _ = repair(pts, cells, solid)
    assert_closed_oriented_manifold(mesh)
    assert mesh.volume == pytest.approx(float(chosen.sum()), rel=1e-13)


@pytest.mark.parametrize("seed", range(4))
def test_random_tetrahedra_sets_of_a_cube_grid(seed):
    # random *cells* (not whole cubes): edges with up to 6 faces, wedges of any size
    pts, cells, _ = cube_grid(3, 3, 2)
    rng = np.random.default_rng(seed)
    solid = rng.random(len(cells)) < 0.5
    mesh, _ = repair(pts, cells, solid)
    assert_closed_oriented_manifold(mesh)
    assert exact_volume(pts, mesh.vertex_ids[mesh.faces]) == exact_cell_volume(pts, cells[solid])


def test_fan_labels_are_orbits():
    # one tetrahedron: every vertex is one fan of three corners
    tet = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])
    src, dst = tet.ravel(), tet[:, [1, 2, 0]].ravel()
    key = {(int(s), int(d)): h for h, (s, d) in enumerate(zip(src, dst, strict=True))}
    twin = np.array([key[(int(d), int(s))] for s, d in zip(src, dst, strict=True)])
    lab = fan_labels(tet, twin)
    assert len(np.unique(lab)) == 4
    for v in range(4):
        assert len(np.unique(lab[tet.ravel() == v])) == 1


# ----------------------------------------------------------------------------- shapes
# The same guarantee on the meshes of alpha shapes, over classes of hard inputs: integer grids
# under random rotations (hull slivers), grids jittered by 1e-14 .. 1e-12 (near-flat cells,
# qhull's flat cells on the scipy backend), exactly cospherical groups, random clouds.
from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402
from scipy.spatial.transform import Rotation  # noqa: E402

from alphashape3d_plugins import AlphaSpectrum, backends  # noqa: E402
from alphashape3d_plugins.tables import INTERIOR, REGULAR  # noqa: E402

SETTINGS = settings(max_examples=12, deadline=None,
                    suppress_health_check=[HealthCheck.too_slow,
                                           HealthCheck.function_scoped_fixture])
GRID6 = np.stack(np.meshgrid(*[np.arange(6.0)] * 3), -1).reshape(-1, 3)
GRID5 = np.stack(np.meshgrid(*[np.arange(5.0)] * 3), -1).reshape(-1, 3)
needs_kernel = pytest.mark.skipif(not backends.kernel_available(), reason="no compiled kernel")


def check_shape_mesh(shape, *, exact: bool = False) -> None:  # type: ignore[no-untyped-def]
    """The manifold mesh of ``shape`` is closed, oriented, manifold, of the shape's volume,
    and made of exactly the regular triangles (as the mesh without repair)."""
    mesh = shape.mesh()
    raw = shape.mesh(manifold=False)
    spec = shape.spectrum
    regular = np.sort(spec.triangles.vertices[shape.triangles.state == REGULAR], axis=1)
    for m in (mesh, raw):
        got = np.sort(m.vertex_ids[m.faces], axis=1)
        np.testing.assert_array_equal(got, regular)  # same faces, table order
    if not mesh.n_faces:
        return
    assert not (np.sort(mesh.faces, axis=1)[:, 1:] == np.sort(mesh.faces, axis=1)[:, :-1]).any()
    assert_closed_oriented_manifold(mesh)
    np.testing.assert_array_equal(mesh.vertices, spec.points[mesh.vertex_ids])
    inside = shape.tetrahedra.state == INTERIOR
    if exact:  # exact backend: exact volume of the mesh == exact volume of the cells
        cells = spec.tetrahedra.vertices[inside]
        assert exact_volume(spec.points, mesh.vertex_ids[mesh.faces]) == \
            exact_cell_volume(spec.points, cells)
    extent = float(np.ptp(spec.points, axis=0).max())
    # float volumes: the cells' sum and the divergence sum round differently, by about
    # eps * extent^3 per face (all that is left of a sliver-only shape's volume)
    tol = 1e-9 * shape.volume + 1e-15 * extent**3 * mesh.n_faces
    assert abs(mesh.volume - shape.volume) <= tol


@needs_kernel
def test_rotated_integer_grid_cgal_reproducers():
    # issue 13: 16 of these 18 (seed, alpha) pairs were not manifold
    for seed in range(6):
        spec = AlphaSpectrum(Rotation.random(random_state=seed).apply(GRID6), backend="cgal")
        for alpha in (0.75, 0.8, 0.9):
            check_shape_mesh(spec.at(alpha), exact=True)


@needs_kernel
@SETTINGS
@given(seed=st.integers(0, 2**31 - 1),
       alpha=st.sampled_from([0.55, 0.71, 0.75, 0.8, 0.87, 0.9, 1.0, 1.2, 1.5]))
def test_rotated_integer_grids_cgal(seed, alpha):  # type: ignore[no-untyped-def]
    spec = AlphaSpectrum(Rotation.random(random_state=seed).apply(GRID6), backend="cgal")
    check_shape_mesh(spec.at(alpha), exact=True)


@pytest.mark.parametrize("jitter", [1e-14, 1e-13, 1e-12])
def test_jittered_grid_reproducers(jitter, backend):  # type: ignore[no-untyped-def]
    # issue 13: IndexError at 1e-14, non-manifold meshes at 1e-13 and 1e-12 (scipy)
    for seed in range(4):
        pts = GRID5 + np.random.default_rng(seed).normal(scale=jitter, size=GRID5.shape)
        check_shape_mesh(AlphaSpectrum(pts, backend=backend).at(1.0),
                         exact=backend == "cgal")


@SETTINGS
@given(seed=st.integers(0, 2**31 - 1), jitter=st.sampled_from([1e-14, 1e-13, 1e-12, 1e-9]),
       rotate=st.booleans(), alpha=st.sampled_from([0.7, 0.87, 1.0, 1.1, 1.5]))
def test_jittered_grids(backend, seed, jitter, rotate, alpha):  # type: ignore[no-untyped-def]
    rng = np.random.default_rng(seed)
    pts = GRID5 + rng.normal(scale=jitter, size=GRID5.shape)
    if rotate:
        pts = Rotation.random(random_state=seed % 2**32).apply(pts)
    check_shape_mesh(AlphaSpectrum(pts, backend=backend).at(alpha), exact=backend == "cgal")


def _cospherical_cloud(seed: int) -> np.ndarray:
    """Corners of unit cubes at random integer places: many exactly cospherical groups of 8
    (as the flat, regular patches of real scans), plus a few random points."""
    rng = np.random.default_rng(seed)
    corners = np.array(list(itertools.product([0.0, 1.0], repeat=3)))
    at = rng.integers(0, 5, (12, 3)).astype(float)
    pts = (at[:, None, :] + corners[None]).reshape(-1, 3)
    return np.r_[pts, rng.random((20, 3)) * 5]


@pytest.mark.parametrize("seed", range(3))
@pytest.mark.parametrize("alpha", [0.87, 1.0, 1.3])
def test_cospherical_groups(backend, seed, alpha):  # type: ignore[no-untyped-def]
    spec = AlphaSpectrum(_cospherical_cloud(seed), backend=backend)
    check_shape_mesh(spec.at(alpha), exact=backend == "cgal")


def test_cow_scan_vertices(backend):  # type: ignore[no-untyped-def]
    # issue 13: the vertices of pymeshlab's sample cow.obj (exactly cospherical groups) at
    # alpha 0.1345 gave faces with a repeated vertex, a duplicated face, a non-manifold edge
    pymeshlab = pytest.importorskip("pymeshlab")
    import os

    path = os.path.join(os.path.dirname(pymeshlab.__file__), "tests", "sample_meshes",
                        "cow.obj")
    if not os.path.exists(path):
        pytest.skip("pymeshlab's sample meshes are not installed")
    ms = pymeshlab.MeshSet()
    ms.load_new_mesh(path)
    spec = AlphaSpectrum(ms.current_mesh().vertex_matrix(), backend=backend)
    for alpha in (0.1345, 0.2, 0.5):
        check_shape_mesh(spec.at(alpha), exact=False)


@SETTINGS
@given(seed=st.integers(0, 2**31 - 1), n=st.integers(30, 300),
       q=st.floats(0.05, 0.95))
def test_random_clouds(backend, seed, n, q):  # type: ignore[no-untyped-def]
    pts = np.random.default_rng(seed).random((n, 3))
    spec = AlphaSpectrum(pts, backend=backend)
    alpha = float(np.quantile(spec.tetrahedra.rho[np.isfinite(spec.tetrahedra.rho)], q))
    check_shape_mesh(spec.at(alpha), exact=backend == "cgal")


@pytest.mark.parametrize("alpha", [0.5, 0.8, 1.5, 3.0])
def test_float32_torus_grid_with_flat_cells(backend, alpha):  # type: ignore[no-untyped-def]
    # on the scipy backend qhull leaves flat cells here (no tie-break removes them): they
    # get their orientation from their neighbours and the mesh stays closed and oriented
    from .test_shape import _float32_torus_grid

    spec = AlphaSpectrum(_float32_torus_grid(), backend=backend)
    check_shape_mesh(spec.at(alpha), exact=backend == "cgal")
