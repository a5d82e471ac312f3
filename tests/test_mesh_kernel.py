"""The compiled passes of mesh() (src/kernel/manifold.hpp) against the numpy code they replace.

manifold.py and boundary.py run the kernel's ``manifold_pairs``, ``manifold_empty_twins``,
``manifold_number_copies`` and ``outward_faces`` when the kernel has them, else their numpy
code, which stays the oracle: here every result of the kernel path must be *identical* (the
same faces in the same order, the same numbering of vertex copies, the same orientation) to
the numpy path's, on the hand-built complexes of test_mesh.py (edges of 4, 6, 8 faces, hull
edges, slivers, pinched vertices, C-shaped vertices, random cube and cell sets), with int32
and int64 index arrays, and on the meshes of alpha shapes over classes of clouds (random,
jittered and rotated grids, duplicates, sphere surfaces, flat cells of the scipy backend),
both backends, both modes, with and without repair.
"""

from __future__ import annotations

import contextlib
import itertools
from collections.abc import Iterator

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from alphashape3d_plugins import AlphaSpectrum, backends
from alphashape3d_plugins import boundary as boundary_mod
from alphashape3d_plugins import manifold as manifold_mod
from alphashape3d_plugins.boundary import boundary_faces, cell_boundary
from alphashape3d_plugins.delaunay import cell_neighbors
from alphashape3d_plugins.manifold import (
    _crowded,
    _Faces,
    _pairs_numpy,
    empty_twins,
    split_nonmanifold,
)

from .test_mesh import _ring, assert_closed_oriented_manifold, cube_grid, star

pytestmark = pytest.mark.skipif(
    not backends.kernel_available() or manifold_mod._kernel_repair() is None,
    reason="no compiled kernel with the repair passes")


@contextlib.contextmanager
def numpy_only(monkeypatch: pytest.MonkeyPatch) -> Iterator[None]:
    """Run the numpy fallback (as without the kernel's repair passes)."""
    with monkeypatch.context() as m:
        m.setattr(manifold_mod, "_kernel_repair", lambda: None)
        m.setattr(boundary_mod, "_kernel_repair", lambda: None)
        yield


def _complexes() -> Iterator[tuple[str, np.ndarray, np.ndarray, np.ndarray]]:
    """(name, points, cells, solid) of the hand-built cases of test_mesh.py."""
    for n in (4, 6, 8):
        pts, cells = star(_ring(n))
        yield f"edge of {n} faces", pts, cells, np.arange(len(cells)) % 2 == 0
    pts, cells = star(_ring(8))
    for pattern in [(0, 1, 3, 5, 6), (0, 1, 2, 4, 5), (0, 2, 3, 4, 6), (0, 2), (0, 3, 5)]:
        yield f"wedges {pattern}", pts, cells, np.isin(np.arange(8), pattern)
    pts, cells = star(list(np.linspace(0, np.pi, 7)), closed=False)
    for pattern in [(0, 2), (0, 2, 4), (1, 3), (0, 1, 3)]:
        yield f"hull edge {pattern}", pts, cells, np.isin(np.arange(len(cells)), pattern)
    pts, cells = star([0.0, 1e-9, 2e-9, 2.0, 2.0 + 1e-9, 4.0])
    for pattern in [(0, 2, 4), (1, 3, 5), (0, 1, 3)]:
        yield f"slivers {pattern}", pts, cells, np.isin(np.arange(len(cells)), pattern)
    pts, cells, cube = cube_grid(2, 2, 1)
    yield "cubes on an edge", pts, cells, (((cube == (0, 0, 0)).all(1))
                                           | ((cube == (1, 1, 0)).all(1)))
    pts, cells, cube = cube_grid(2, 2, 2)
    yield "cubes on a vertex", pts, cells, (((cube == (0, 0, 0)).all(1))
                                            | ((cube == (1, 1, 1)).all(1)))
    pts, cells, cube = cube_grid(2, 2, 3)
    quads = {(1, 1), (0, 1), (0, 0)}
    yield "C-shaped ends", pts, cells, np.array(
        [((i, j) in quads) if k != 1 else ((i, j) in {(1, 1), (0, 0)}) for i, j, k in cube])
    pts, cells, cube = cube_grid(3, 3, 3)
    for seed in range(6):
        chosen = np.random.default_rng(seed).random((3, 3, 3)) < 0.45
        yield f"cube set {seed}", pts, cells, chosen[cube[:, 0], cube[:, 1], cube[:, 2]]
    pts, cells, _ = cube_grid(3, 3, 2)
    for seed in range(6):
        yield f"cell set {seed}", pts, cells, np.random.default_rng(seed).random(len(cells)) < 0.5


COMPLEXES = list(_complexes())


def _outward(pts: np.ndarray, cells: np.ndarray, solid: np.ndarray
             ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    nb = cell_neighbors(cells)
    tri, tc, to = cell_boundary(cells, nb, solid)
    faces, fcell = boundary_faces(tri, tc, to, cells, nb, solid, pts)
    return nb, faces, fcell


@pytest.mark.parametrize("case", COMPLEXES, ids=[c[0] for c in COMPLEXES])
@pytest.mark.parametrize("dtype", [np.int64, np.int32])
def test_split_nonmanifold_kernel_equals_numpy(case, dtype, monkeypatch):  # type: ignore[no-untyped-def]
    _, pts, cells, solid = case
    if not solid.any():
        return
    nb, faces, fcell = _outward(pts, cells, solid)
    with numpy_only(monkeypatch):
        want = split_nonmanifold(faces, fcell, cells, nb, solid)
    args = (faces.astype(dtype), fcell.astype(dtype), cells.astype(dtype), nb.astype(dtype), solid)
    got = split_nonmanifold(*args)
    for g, w in zip(got, want, strict=True):
        assert g.dtype == np.int64
        np.testing.assert_array_equal(g, w)


@pytest.mark.parametrize("case", COMPLEXES, ids=[c[0] for c in COMPLEXES])
def test_kernel_passes_equal_numpy_passes(case):  # type: ignore[no-untyped-def]
    """Each kernel function against its numpy code: the pairing, the fans, the groups of
    crowded edges, every half-edge's empty-wedge partner, the numbering of copies."""
    _, pts, cells, solid = case
    if not solid.any():
        return
    kernel = manifold_mod._kernel_repair()
    nb, faces, fcell = _outward(pts, cells, solid)
    fc = _Faces(faces, fcell, cells, nb, solid)
    twin, lab, (gh, gid), lost = _pairs_numpy(fc, faces, int(faces.max()) + 1)
    k_twin, k_lab, k_gh, k_gid, k_crowded, k_lost, k_local, k_map = kernel.manifold_pairs(
        faces, fcell, cells, nb, solid)
    np.testing.assert_array_equal(k_crowded, _crowded(faces, twin, lab, (gh, gid)))
    np.testing.assert_array_equal(k_local, fc.local)
    written = 4 * fcell + fc.local
    np.testing.assert_array_equal(np.asarray(k_map)[written], fc.map[written])
    np.testing.assert_array_equal(k_twin, twin)
    np.testing.assert_array_equal(k_lab, lab)
    np.testing.assert_array_equal(k_gh, gh)
    np.testing.assert_array_equal(k_gid, gid)
    assert k_lost == lost == 0
    every = np.arange(3 * len(faces), dtype=np.int64)
    np.testing.assert_array_equal(
        kernel.manifold_empty_twins(faces, fcell, cells, nb, solid, k_local, k_map, every),
        empty_twins(fc, every))
    roots = np.flatnonzero(lab == np.arange(len(lab)))
    vert = faces.ravel()[roots]
    order = np.argsort(vert, kind="stable")
    rank = np.empty(len(lab), dtype=np.int64)
    rank[roots[order]] = np.arange(len(roots))
    new, vertex = kernel.manifold_number_copies(faces, lab)
    np.testing.assert_array_equal(new, rank[lab].reshape(-1, 3))
    np.testing.assert_array_equal(vertex, vert[order])


@pytest.mark.parametrize("case", COMPLEXES[:8], ids=[c[0] for c in COMPLEXES[:8]])
@pytest.mark.parametrize("dtype", [np.int64, np.int32])
def test_outward_faces_kernel_equals_boundary_faces(case, dtype):  # type: ignore[no-untyped-def]
    _, pts, cells, solid = case
    nb = cell_neighbors(cells)
    tri, tc, to = cell_boundary(cells, nb, solid)
    # both cell orders of every triangle (the solid one first, and second)
    swap = np.arange(len(tri)) % 2 == 1
    tc[swap], to[swap] = tc[swap][:, ::-1], to[swap][:, ::-1]
    faces, fcell = boundary_faces(tri, tc, to, cells, nb, solid, pts, oriented=True)
    rows = np.random.default_rng(0).permutation(len(tri))
    kernel = manifold_mod._kernel_repair()
    got = kernel.outward_faces(rows, *(a.astype(dtype) for a in (tri, tc, to, cells)), solid)
    np.testing.assert_array_equal(got[0], faces[rows])
    np.testing.assert_array_equal(got[1], fcell[rows])
    np.testing.assert_array_equal(got[2], to[rows, np.where(solid[tc[rows, 0]], 0, 1)])


def test_kernel_refuses_bad_tables_and_the_numpy_code_runs(monkeypatch):  # type: ignore[no-untyped-def]
    _, pts, cells, solid = COMPLEXES[0]
    nb, faces, fcell = _outward(pts, cells, solid)
    kernel = manifold_mod._kernel_repair()
    with pytest.raises(ValueError, match="face_cell"):
        kernel.manifold_pairs(faces, np.full_like(fcell, len(cells)), cells, nb, solid)
    with pytest.raises(ValueError, match="different lengths"):
        kernel.manifold_pairs(faces, fcell[:-1], cells, nb, solid)
    local, fmap = kernel.manifold_pairs(faces, fcell, cells, nb, solid)[6:]
    with pytest.raises(ValueError, match="h out of range"):
        kernel.manifold_empty_twins(faces, fcell, cells, nb, solid, local, fmap,
                                    np.array([3 * len(faces)]))
    with pytest.raises(ValueError, match="local and map"):
        kernel.manifold_empty_twins(faces, fcell, cells, nb, solid, local, fmap[:-1],
                                    np.array([0]))
    mixed = np.arange(3 * len(faces))
    mixed[1] = 0  # a root at another vertex (faces[0, 0] != faces[0, 1])
    assert kernel.manifold_number_copies(faces, mixed) is None
    with pytest.raises(ValueError, match="orbit roots"):
        kernel.manifold_number_copies(faces, (np.arange(3 * len(faces)) + 1) % (3 * len(faces)))
    # a neighbour beyond the table: the kernel refuses it, the numpy code decides (as before)
    hull = next(c for c in COMPLEXES if c[0].startswith("hull edge"))
    _, pts, cells, solid = hull
    nb, faces, fcell = _outward(pts, cells, solid)
    bad = nb.copy()
    bad[bad < 0] = len(cells) + 5
    with pytest.raises(ValueError, match="neighbors"):
        kernel.manifold_pairs(faces, fcell, cells, bad, solid)
    with numpy_only(monkeypatch), pytest.raises(IndexError):
        split_nonmanifold(faces, fcell, cells, bad, solid)
    with pytest.raises(IndexError):
        split_nonmanifold(faces, fcell, cells, bad, solid)


# ----------------------------------------------------------------------------- shapes
def _meshes_equal(shape, monkeypatch) -> None:  # type: ignore[no-untyped-def]
    for mode, manifold in itertools.product(("regularized", "general"), (True, False)):
        got = shape.mesh(mode=mode, manifold=manifold)
        with numpy_only(monkeypatch):
            want = shape.mesh(mode=mode, manifold=manifold)
        np.testing.assert_array_equal(got.faces, want.faces)
        np.testing.assert_array_equal(got.vertex_ids, want.vertex_ids)
        np.testing.assert_array_equal(got.face_class, want.face_class)
        if manifold and mode == "regularized" and got.n_faces and got.is_manifold:
            assert_closed_oriented_manifold(got)


GRID5 = np.stack(np.meshgrid(*[np.arange(5.0)] * 3), -1).reshape(-1, 3)


def _cloud(kind: str, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    if kind == "random":
        return rng.random((400, 3))
    if kind == "grid":
        return Rotation.random(random_state=seed).apply(
            GRID5 + rng.normal(scale=1e-13, size=GRID5.shape))
    if kind == "duplicates":
        p = rng.random((200, 3))
        return np.r_[p, p[:50]]
    p = rng.normal(size=(600, 3))
    return p / np.linalg.norm(p, axis=1, keepdims=True)


@pytest.mark.parametrize("kind", ["random", "grid", "duplicates", "sphere"])
@pytest.mark.parametrize("seed", range(3))
def test_shape_meshes_kernel_equal_numpy(backend, kind, seed, monkeypatch):  # type: ignore[no-untyped-def]
    spec = AlphaSpectrum(_cloud(kind, seed), backend=backend)
    rho = spec.tetrahedra.rho[np.isfinite(spec.tetrahedra.rho)]
    for q in (0.2, 0.5, 0.8):
        _meshes_equal(spec.at(float(np.quantile(rho, q))), monkeypatch)


@pytest.mark.parametrize("alpha", [0.5, 1.5])
def test_flat_cells_kernel_equal_numpy(backend, alpha, monkeypatch):  # type: ignore[no-untyped-def]
    from .test_shape import _float32_torus_grid

    spec = AlphaSpectrum(_float32_torus_grid(), backend=backend)
    _meshes_equal(spec.at(alpha), monkeypatch)


@settings(max_examples=15, deadline=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
@given(seed=st.integers(0, 2**31 - 1), n=st.integers(20, 300), q=st.floats(0.02, 0.98),
       grid=st.booleans())
def test_random_shapes_kernel_equal_numpy(backend, seed, n, q, grid, monkeypatch):  # type: ignore[no-untyped-def]
    rng = np.random.default_rng(seed)
    pts = rng.random((n, 3)) if not grid else np.round(rng.random((n, 3)) * 4)
    pts = np.unique(pts, axis=0)
    if len(pts) < 5 or np.linalg.matrix_rank(pts - pts[0]) < 3:
        return
    spec = AlphaSpectrum(pts, backend=backend)
    rho = spec.tetrahedra.rho[np.isfinite(spec.tetrahedra.rho)]
    _meshes_equal(spec.at(float(np.quantile(rho, q))), monkeypatch)


@pytest.mark.parametrize("seed", range(12))
def test_broken_neighbour_tables_kernel_equal_numpy(seed, monkeypatch, caplog):  # type: ignore[no-untyped-def]
    """Neighbour tables that are not a consistent complex (entries replaced by other cells):
    the walks end at unrelated faces, twin is not an involution (the pointer-doubling fans),
    fans leave their vertex (left unsplit). The kernel path must still give numpy's result,
    or the same exception."""
    rng = np.random.default_rng(seed)
    _, pts, cells, solid = COMPLEXES[-1 - seed % 6]
    nb, faces, fcell = _outward(pts, cells, solid)
    bad = nb.copy()
    hit = rng.random(bad.shape) < 0.15
    bad[hit] = rng.integers(-1, len(cells), int(hit.sum()))

    def run() -> tuple[object, ...]:
        try:
            return tuple(split_nonmanifold(faces, fcell, cells, bad, solid))
        except (RuntimeError, IndexError) as e:
            return (type(e),)

    with numpy_only(monkeypatch):
        want = run()
    got = run()
    assert len(got) == len(want)
    for g, w in zip(got, want, strict=True):
        if isinstance(w, np.ndarray):
            np.testing.assert_array_equal(g, w)
        else:
            assert g is w


# ----------------------------------------------------------------------------- the rounds
@contextlib.contextmanager
def pairs_only(monkeypatch: pytest.MonkeyPatch) -> Iterator[None]:
    """The kernel's passes one by one (``manifold_pairs``, then numpy's rounds), as with a
    kernel without ``manifold_repair`` or on a table it declines."""
    kernel = manifold_mod._kernel_repair()

    class Without:
        def __getattr__(self, name: str) -> object:
            if name == "manifold_repair":
                raise AttributeError(name)
            return getattr(kernel, name)

    with monkeypatch.context() as m:
        m.setattr(manifold_mod, "_kernel_repair", lambda: Without())
        yield


def test_splitmix64_reference_and_round_step_rule():
    # splitmix64 seeded with 0: its first outputs (Vigna's reference implementation)
    got = manifold_mod._splitmix64(np.array([0, 0x9E3779B97F4A7C15], dtype=np.uint64))
    assert [int(x) for x in got] == [0xE220A8397B1DCDAF, 0x6E789E6AA1B965F4]
    rng = np.random.default_rng(1)
    lo = rng.integers(0, 2**31, 500)
    hi = lo + rng.integers(1, 2**20, 500)
    for rnd in (0, 1):
        np.testing.assert_array_equal(manifold_mod.round_step(rnd, lo, hi), 1)
    steps = np.array([manifold_mod.round_step(rnd, lo, hi) for rnd in range(2, 40)])
    assert steps.dtype == np.int64 and steps.min() >= 1 and steps.max() < 2**20
    # a function of (round, edge) alone: any order, any subset of the edges
    perm = rng.permutation(500)
    np.testing.assert_array_equal(manifold_mod.round_step(7, lo[perm], hi[perm]), steps[5][perm])
    # and not constant: the edges do not step in lockstep
    assert len(np.unique(steps[5])) > 450 and len(np.unique(steps[:, 0])) > 30


#: Random cell sets of Freudenthal grids whose repair takes several rounds (the later rounds
#: step by round_step's hash): (cubes per side, solid fraction, seed) and the rounds taken.
MULTI_ROUND = [((4, 0.5, 13), 15), ((4, 0.6, 36), 8), ((6, 0.6, 41), 12), ((6, 0.6, 25), 21)]


def _cell_set(n: int, p: float, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    pts, cells, _ = cube_grid(n, n, n)
    return pts, cells, np.random.default_rng(seed).random(len(cells)) < p


def _solid_volume(pts: np.ndarray, cells: np.ndarray, solid: np.ndarray) -> float:
    t = pts[cells[solid]]
    return float(np.abs(np.einsum("ij,ij->i", np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0]),
                                  t[:, 3] - t[:, 0])).sum() / 6.0)


def _assert_repaired(pts, cells, solid, faces, new, vertex) -> None:  # type: ignore[no-untyped-def]
    from alphashape3d_plugins.mesh import TriangleMesh

    np.testing.assert_array_equal(vertex[new], faces)  # the same faces, vertices copied only
    assert (np.diff(vertex) >= 0).all()                 # copies by input vertex
    mesh = TriangleMesh(pts[vertex], new, vertex_ids=vertex)
    assert_closed_oriented_manifold(mesh)
    assert mesh.volume == pytest.approx(_solid_volume(pts, cells, solid), rel=1e-12)


@pytest.mark.parametrize(("case", "rounds"), MULTI_ROUND, ids=[str(c) for c, _ in MULTI_ROUND])
@pytest.mark.parametrize("dtype", [np.int64, np.int32])
def test_multi_round_repair_kernel_equals_numpy(case, rounds, dtype, monkeypatch):  # type: ignore[no-untyped-def]
    """Crowded edges that need many rounds: the kernel's rounds (manifold_repair), the kernel's
    pairing with numpy's rounds, and numpy alone give the same mesh, closed, oriented and
    manifold, with the solid's volume."""
    pts, cells, solid = _cell_set(*case)
    nb, faces, fcell = _outward(pts, cells, solid)
    args = tuple(a.astype(dtype) for a in (faces, fcell, cells, nb)) + (solid,)
    done = manifold_mod._kernel_repair().manifold_repair(*args)
    assert done is not None
    new, vertex, k_rounds, left = done
    assert k_rounds == rounds and left == 0
    with pairs_only(monkeypatch):
        mixed = split_nonmanifold(*args)
    with numpy_only(monkeypatch):
        want = split_nonmanifold(faces, fcell, cells, nb, solid)
    for got in ((np.asarray(new), np.asarray(vertex)), split_nonmanifold(*args), mixed):
        for g, w in zip(got, want, strict=True):
            assert g.dtype == np.int64
            np.testing.assert_array_equal(g, w)
    _assert_repaired(pts, cells, solid, faces, *want)


@pytest.mark.parametrize("case", COMPLEXES, ids=[c[0] for c in COMPLEXES])
def test_manifold_repair_runs_on_consistent_complexes(case):  # type: ignore[no-untyped-def]
    """The one-call kernel path does not decline a consistent complex (the hand-built cases:
    edges of 4-8 faces, hull edges, slivers, pinched and C-shaped vertices)."""
    _, pts, cells, solid = case
    if not solid.any():
        return
    nb, faces, fcell = _outward(pts, cells, solid)
    done = manifold_mod._kernel_repair().manifold_repair(faces, fcell, cells, nb, solid)
    assert done is not None and done[3] == 0
    _assert_repaired(pts, cells, solid, faces, np.asarray(done[0]), np.asarray(done[1]))


@settings(max_examples=25, deadline=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
@given(n=st.integers(2, 4), p=st.floats(0.3, 0.7), seed=st.integers(0, 2**31 - 1),
       rotate=st.booleans())
def test_random_cell_sets_kernel_rounds_equal_numpy(n, p, seed, rotate, monkeypatch):  # type: ignore[no-untyped-def]
    """Random solid cells of a grid (rotated or not): the three paths agree and the mesh is a
    closed oriented manifold of the same faces with the solid's volume."""
    pts, cells, solid = _cell_set(n, p, seed)
    if rotate:
        pts = Rotation.random(random_state=seed % 2**32).apply(pts)
    if not solid.any():
        return
    nb, faces, fcell = _outward(pts, cells, solid)
    got = split_nonmanifold(faces, fcell, cells, nb, solid)
    with pairs_only(monkeypatch):
        mixed = split_nonmanifold(faces, fcell, cells, nb, solid)
    with numpy_only(monkeypatch):
        want = split_nonmanifold(faces, fcell, cells, nb, solid)
    for g, m, w in zip(got, mixed, want, strict=True):
        np.testing.assert_array_equal(g, w)
        np.testing.assert_array_equal(m, w)
    assert manifold_mod._kernel_repair().manifold_repair(faces, fcell, cells, nb,
                                                         solid) is not None
    _assert_repaired(pts, cells, solid, faces, *want)
