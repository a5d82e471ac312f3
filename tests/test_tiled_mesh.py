"""The tiled manifold mesh is the monolithic one: same faces, same vertex split.

``TiledAlphaShape.mesh()`` runs the core's repair (``manifold.split_nonmanifold``) on the
merged faces and the solid cells; what the repair reads from the cells outside the solid (where
each empty wedge round a crowded edge ends) comes from the tile owning the edge
(``worker.empty_twins_tile``). Before that, the repair saw the outside of the solid as the
outside of the hull, and the split differed from ``AlphaShape.mesh()`` on most clouds with
crowded edges (jittered grids, clusters, random clouds at small alphas). The meshes are
compared as sets (the tiled faces come in another order): every face as its oriented triple of
input indices, each corner with the copy of its vertex it uses; plus the coordinates of every
vertex and the number of copies of every input point.
"""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("distributed")  # the tiled spectrum runs on Dask (the client fixture: conftest)
pytestmark = pytest.mark.filterwarnings("ignore:alpha_max = .* is not small:RuntimeWarning")

from alphashape3d_plugins import AlphaSpectrum, kernel_available  # noqa: E402

if not kernel_available():  # pragma: no cover
    pytest.skip("the tiled spectrum needs the compiled kernel", allow_module_level=True)

from alphashape3d_plugins.boundary import _outward_rows_kernel  # noqa: E402
from alphashape3d_plugins.manifold import _Faces, empty_twins, split_nonmanifold  # noqa: E402
from alphashape3d_plugins.tables import INTERIOR, REGULAR  # noqa: E402
from alphashape3d_plugins.tiled import TiledAlphaSpectrum, worker  # noqa: E402

from .test_tiled import (  # noqa: E402
    clustered_cloud,
    duplicates_cloud,
    grid_cloud,
    on_planes_cloud,
    random_cloud,
)

hypothesis = pytest.importorskip("hypothesis")
from hypothesis import given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402


def jittered_grid(k=6, seed=0, keep=0.8, jitter=0.3):
    """A grid with spacing 1, jittered and thinned: many edges of four and six faces."""
    rng = np.random.default_rng(seed)
    g = np.arange(float(k))
    p = np.stack(np.meshgrid(g, g, g, indexing="ij"), -1).reshape(-1, 3)
    p = p + jitter * rng.random(p.shape)
    return p[rng.random(len(p)) < keep]


def thinned_grid(k=6, seed=0, keep=0.8):
    """The integer grid 0..k-1 (cospherical everywhere) with a fifth of its points removed,
    its two extreme corners kept: with k-1 tiles along an axis the tile planes are grid
    planes."""
    p = grid_cloud(k)
    sel = np.random.default_rng(seed).random(len(p)) < keep
    sel[[0, -1]] = True
    return p[sel]


def split_form(vertex_ids, faces):
    """The mesh as a set: per face its oriented triple of input indices (rotated to start at
    the smallest) and, per corner, the copy of the vertex there, named by the first face (in
    the order of those triples) that uses the copy. Equal for two meshes exactly when their
    faces, orientations and vertex splits are."""
    vertex_ids = np.asarray(vertex_ids)
    faces = np.asarray(faces).reshape(-1, 3)
    g = vertex_ids[faces]
    idx = (np.argmin(g, axis=1)[:, None] + np.arange(3)) % 3
    g = np.take_along_axis(g, idx, axis=1)
    n = np.take_along_axis(faces, idx, axis=1)
    rank = np.empty(len(g), dtype=np.int64)
    rank[np.lexsort(g.T[::-1])] = np.arange(len(g))
    first = np.full(len(vertex_ids), len(g), dtype=np.int64)
    for j in range(3):
        np.minimum.at(first, n[:, j], rank)
    return np.unique(np.c_[g, first[n]], axis=0)


def assert_same_mesh(mt, mm, points):
    """Tiled mesh ``mt`` equals monolithic ``mm``: vertices, faces and the vertex split."""
    assert mt.n_faces == mm.n_faces and mt.n_vertices == mm.n_vertices
    for m in (mt, mm):  # every vertex sits at its input point
        np.testing.assert_array_equal(np.asarray(m.vertices), points[m.vertex_ids])
    # the number of copies of every input point
    n = len(points)
    np.testing.assert_array_equal(np.bincount(mt.vertex_ids, minlength=n),
                                  np.bincount(mm.vertex_ids, minlength=n))
    np.testing.assert_array_equal(split_form(mt.vertex_ids, mt.faces),
                                  split_form(mm.vertex_ids, mm.faces))
    assert mt.is_manifold == mm.is_manifold
    assert mt.volume == pytest.approx(mm.volume, rel=1e-9)


def _monolithic_faces(spec, alpha):
    """(outward faces, their solid cells as vertex rows, the twin across the empty wedge of
    every half-edge) of the whole cloud at ``alpha``, the repair's own walk in all cells."""
    s = spec.at(alpha)
    tri, tet = spec.triangles, spec.tetrahedra
    rows = np.flatnonzero(s.triangles.state == REGULAR)
    solid = s.tetrahedra.state == INTERIOR
    faces, cell, _ = _outward_rows_kernel(rows, tri.vertices, tri.tetrahedra, tri.opposite,
                                          tet.vertices, solid)
    fc = _Faces(faces, cell, np.asarray(tet.vertices, dtype=np.int64),
                np.asarray(tet.neighbors, dtype=np.int64), solid)
    return faces, np.asarray(tet.vertices[cell]), empty_twins(fc, np.arange(3 * len(faces)))


def _crowded_pairs(faces, twin):
    """{(face, half-edge position as (src, dst)): twin's face} at edges of > 2 faces."""
    src, dst = faces.ravel(), faces[:, [1, 2, 0]].ravel()
    key = np.minimum(src, dst) * (int(faces.max()) + 1) + np.maximum(src, dst)
    _, inv, cnt = np.unique(key, return_inverse=True, return_counts=True)
    h = np.flatnonzero(cnt[inv] > 2)
    out = {}
    for i, t in zip(h.tolist(), twin[h].tolist(), strict=True):
        out[(tuple(faces[i // 3]), int(src[i]), int(dst[i]))] = (
            tuple(faces[t // 3]) if t >= 0 else None)
    return out


CASES = {  # cloud, alpha_max, alphas (each has edges of four or more faces at every alpha)
    "jittered_grid": (lambda: jittered_grid(6, seed=3), 0.9, (0.7, 0.9)),
    "clustered": (lambda: clustered_cloud(1), 0.2, (0.08, 0.13)),
    "random": (lambda: random_cloud(1500, seed=2), 0.09, (0.07, 0.09)),
    "duplicates": (duplicates_cloud, 0.08, (0.05, 0.08)),
    "thinned_grid": (lambda: thinned_grid(6, seed=0), 0.9, (0.87,)),
    # few holes: most tiles triangulate only their points near the crowded edges again
    "holed_grid": (lambda: thinned_grid(12, seed=1, keep=0.93), 0.9, (0.87,)),
    "on_planes": (on_planes_cloud, 0.07, (0.05,)),
}


@pytest.mark.parametrize("name, tiles", [
    ("jittered_grid", (1, 1, 1)), ("jittered_grid", (4, 4, 4)), ("clustered", (2, 3, 4)),
    ("random", (4, 2, 1)), ("duplicates", (2, 2, 2)), ("thinned_grid", (5, 1, 1)),
    ("on_planes", (3, 1, 2)), ("holed_grid", (11, 1, 1)),
])
def test_manifold_mesh_equals_monolithic(client, name, tiles):
    make, alpha_max, alphas = CASES[name]
    pts = make()
    if np.prod(tiles) > 20:  # many small tiles: the largest alpha only (the widest halos)
        alphas = alphas[-1:]
    spec = AlphaSpectrum(pts, backend="cgal")
    with TiledAlphaSpectrum(pts, alpha_max, tiles=tiles, client=client) as ts:
        for a in alphas:
            assert_same_mesh(ts.at(a).mesh(), spec.at(a).mesh(), pts)


@pytest.mark.parametrize("name", ["jittered_grid", "sparse"])
def test_empty_wedges_from_the_tiles_are_the_whole_clouds(client, name):
    """The mechanism itself: for every half-edge at an edge of more than two faces, the face
    that closes its empty wedge, walked in the owning tile's cells, is the one walked in the
    whole cloud's (hull edges included: there the outside counts as one empty wedge).

    The jittered grid has crowded edges everywhere: its tiles triangulate all their points
    again (and keep the cells); the uniform cloud at 1.3 mean spacings has a few dozen: its
    tiles triangulate only their points near them (``worker._cells_round``)."""
    if name == "sparse":
        pts, alpha_max, alphas, tiles = random_cloud(20000, seed=0), 0.048, (0.048,), (2, 1, 1)
    else:
        pts, alpha_max, alphas, tiles = jittered_grid(6, seed=5), 0.9, (0.75, 0.9), (3, 2, 2)
    spec = AlphaSpectrum(pts, backend="cgal")
    with TiledAlphaSpectrum(pts, alpha_max, tiles=tiles, client=client) as ts:
        for a in alphas:
            faces, cells, twin = _monolithic_faces(spec, a)
            ref = _crowded_pairs(faces, twin)
            assert len(ref) > 20  # crowded edges there are
            tf, _ = ts.at(a)._faces()
            # the same faces; the solid cell of each tiled face is the whole cloud's
            cell_of = dict(zip(map(tuple, faces.tolist()), cells.tolist(), strict=True))
            tcells = np.array([cell_of[t] for t in map(tuple, tf.tolist())])
            got = _crowded_pairs(tf, ts.at(a)._empty_twins(tf, tcells))
            assert got == ref
            # the tiles that walked them kept all their cells, or triangulated a few points
            owners = np.unique(ts.grid.core_tile(pts[[min(e[1], e[2]) for e in ref]]))
            kept = {(worker.tile_dir(ts.workdir, k) / "tv.npy").exists() for k in owners}
            assert kept == {name == "jittered_grid"}
        if name == "sparse":
            assert_same_mesh(ts.at(alphas[0]).mesh(), spec.at(alphas[0]).mesh(), pts)


def test_split_does_not_depend_on_the_order_of_the_faces():
    """The repair gives the same split for any order and rotation of the same faces (the tiled
    faces come sorted, the spectrum's in its table order). Clustered cloud 280 at 0.08 needs
    matchings past the two rotations at an edge of six faces, which are numbered from where
    the cycle round the edge starts; before the cycle started at its smallest third vertex
    the split there depended on the face order."""
    rng = np.random.default_rng(280)
    c = rng.random((5, 3)) * 3
    clouds = [(np.concatenate([x + 0.2 * rng.standard_normal((300, 3)) for x in c]), 0.08),
              (jittered_grid(6, seed=3), 0.8), (random_cloud(1500, seed=2), 0.07)]
    for pts, alpha in clouds:
        spec = AlphaSpectrum(pts, backend="cgal")
        s = spec.at(alpha)
        tri, tet = spec.triangles, spec.tetrahedra
        rows = np.flatnonzero(s.triangles.state == REGULAR)
        solid = s.tetrahedra.state == INTERIOR
        faces, cell, _ = _outward_rows_kernel(rows, tri.vertices, tri.tetrahedra,
                                              tri.opposite, tet.vertices, solid)
        nf, vid = split_nonmanifold(faces, cell, tet.vertices, tet.neighbors, solid)
        ref = split_form(vid, nf)
        for t in range(3):
            perm = np.random.default_rng(t).permutation(len(faces))
            turn = np.random.default_rng(t + 10).integers(0, 3, len(faces))
            f2 = np.take_along_axis(faces[perm], (turn[:, None] + np.arange(3)) % 3, axis=1)
            nf2, vid2 = split_nonmanifold(f2, cell[perm], tet.vertices, tet.neighbors, solid)
            np.testing.assert_array_equal(split_form(vid2, nf2), ref)


@settings(max_examples=4, deadline=None, derandomize=True)
@given(seed=st.integers(0, 10**6), tiles=st.tuples(*[st.integers(1, 4)] * 3),
       frac=st.floats(0.7, 1.0))
def test_random_jittered_grids(client, seed, tiles, frac):
    pts = jittered_grid(5, seed=seed)
    a = 0.9 * frac
    with TiledAlphaSpectrum(pts, 0.9, tiles=tiles, client=client) as ts:
        assert_same_mesh(ts.at(a).mesh(), AlphaSpectrum(pts, backend="cgal").at(a).mesh(), pts)


@pytest.mark.slow
@pytest.mark.parametrize("seed", range(12))
def test_sweep_seeds_tilings_alphas(client, seed):
    """Bigger sweep: clouds of three kinds, a random tiling each, three alphas."""
    rng = np.random.default_rng(seed)
    kind = seed % 3
    if kind == 0:
        pts, alphas = jittered_grid(7, seed=seed), (0.7, 0.8, 0.9)
    elif kind == 1:
        c = rng.random((5, 3)) * 3
        pts = np.concatenate([x + 0.2 * rng.standard_normal((300, 3)) for x in c])
        alphas = (0.08, 0.1, 0.13)
    else:
        pts, alphas = rng.random((3000, 3)), (0.05, 0.07, 0.09)
    tiles = tuple(int(t) for t in rng.integers(1, 5, 3))
    spec = AlphaSpectrum(pts, backend="cgal")
    with TiledAlphaSpectrum(pts, max(alphas), tiles=tiles, client=client) as ts:
        for a in alphas:
            assert_same_mesh(ts.at(a).mesh(), spec.at(a).mesh(), pts)
