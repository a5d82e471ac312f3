"""Every spectrum's cells are consistently oriented, and its meshes are oriented manifolds.

The class: integer grids (3^3 .. 6^3) jittered by 0, 1e-15, 1e-13, 1e-10, rotated or not, with
exact duplicates or not, on both backends. qhull's float64 triangulation of such clouds is a
consistent complex, but it folds over at slivers it decides by rounding: a *reversed* sliver
has a small determinant, reliably of the sign against its neighbours (relative volume up to
2e-12 measured, above the flat tolerance 1e-13). Oriented by that sign, it turned every
boundary face it bounds the wrong way (inconsistent edges) and the repair then paired the
wrong corners ("vertices left unsplit"): the seed-394 cloud below. The backends now orient
such cells from their neighbours (``delaunay.orient_cells``). In flat clusters qhull also
leaves edges held by two cycles (chains) of cells, "pinched"; the extra flat ones enter the
complex at once (inside) or are removed (on the hull): the 6^3 and 20^3 reproducers below.
Larger flat clusters (25^3 grids at 1e-13) can still hold vertices whose link is no sphere,
where the repair warns (docs/limits.md); they are outside this class.

Invariants checked on every cloud: two cells sharing a triangle induce opposite orders on it;
the manifold mesh is closed, consistently oriented and a 2-manifold, made of exactly the
regular triangles, with the shape's volume (``tests/test_mesh.check_shape_mesh``); and where the
scipy backend's cells are CGAL's, so are its mesh's faces. The larger sweep runs with
``ASH3D_SLOW=1``.
"""

from __future__ import annotations

import itertools
import logging

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from alphashape3d_plugins import AlphaSpectrum, backends
from alphashape3d_plugins.delaunay import cell_quality, orientation_conflicts, pinched_edges
from alphashape3d_plugins.orient import faces_into

from .test_mesh import GRID5, check_shape_mesh

JITTERS = [0.0, 1e-15, 1e-13, 1e-10]
ALPHAS = [0.7, 0.87, 1.0, 1.5]


def cloud(k: int, jitter: float, rotate: bool, duplicates: bool, seed: int) -> np.ndarray:
    """The k^3 grid (as ``tests/test_mesh.GRID5``: meshgrid's xy order), jittered by normal
    noise of scale ``jitter``, rotated, with 7 exact duplicates appended."""
    g = np.stack(np.meshgrid(*[np.arange(float(k))] * 3), -1).reshape(-1, 3)
    rng = np.random.default_rng(seed)
    pts = g + rng.normal(scale=jitter, size=g.shape)
    if rotate:
        pts = Rotation.random(random_state=seed % 2**32).apply(pts)
    if duplicates:
        pts = np.r_[pts, pts[rng.integers(0, len(pts), 7)]]
    return pts


def assert_rows_consistent(spec: AlphaSpectrum) -> None:
    """Every inner triangle faces into exactly one of its two cells as their rows say."""
    tri = spec.triangles
    inner = np.flatnonzero(tri.tetrahedra[:, 1] >= 0)
    cells = np.asarray(spec.tetrahedra.vertices, dtype=np.int64)
    v = np.asarray(tri.vertices[inner], dtype=np.int64)
    t = np.asarray(tri.tetrahedra[inner], dtype=np.int64)
    o = np.asarray(tri.opposite[inner], dtype=np.int64)
    into0 = faces_into(cells[t[:, 0]], v, o[:, 0])
    into1 = faces_into(cells[t[:, 1]], v, o[:, 1])
    assert (into0 != into1).all(), f"{int((into0 == into1).sum())} inconsistent triangles"


def same_faces(a: AlphaSpectrum, b: AlphaSpectrum, alpha: float) -> bool:
    """Where the two spectra have the same cells, their manifold meshes have the same faces
    (as sets of input rows, each with its orientation); False when the cells differ."""
    ca = np.sort(np.asarray(a.tetrahedra.vertices), axis=1)
    cb = np.sort(np.asarray(b.tetrahedra.vertices), axis=1)
    if len(ca) != len(cb) or not np.array_equal(np.unique(ca, axis=0), np.unique(cb, axis=0)):
        return False
    faces = []
    for spec in (a, b):
        m = spec.at(alpha).mesh()
        faces.append(_canonical(m.vertex_ids[m.faces]))
    np.testing.assert_array_equal(faces[0], faces[1])
    return True


def _canonical(f: np.ndarray) -> np.ndarray:
    """Each oriented face rotated to start at its smallest vertex, rows sorted."""
    k = np.argmin(f, axis=1)
    idx = (k[:, None] + np.arange(3)[None]) % 3
    g = np.take_along_axis(f, idx, axis=1)
    return g[np.lexsort(g.T[::-1])]


def check_cloud(pts: np.ndarray, backend: str, alphas=ALPHAS) -> AlphaSpectrum:  # type: ignore[no-untyped-def]
    spec = AlphaSpectrum(pts, backend=backend)
    assert_rows_consistent(spec)
    for alpha in alphas:
        check_shape_mesh(spec.at(alpha), exact=backend == "cgal")
    return spec


def test_reversed_sliver_reproducer(backend, caplog):  # type: ignore[no-untyped-def]
    # tests/test_mesh.py::test_jittered_grids[scipy] found it: seed=394, jitter=1e-13,
    # rotate=False, alpha=0.87 gave 4 inconsistently oriented edges, "4 vertices left
    # unsplit"; qhull's triangulation has 24 faces between rows oriented against each other
    # by their signs (one reversed sliver, quality 1.2e-13, with all four neighbours)
    rng = np.random.default_rng(394)
    pts = GRID5 + rng.normal(scale=1e-13, size=GRID5.shape)
    with caplog.at_level(logging.WARNING, logger="alphashape3d_plugins.manifold"):
        spec = check_cloud(pts, backend, alphas=[0.87])
    assert not [r for r in caplog.records if r.name == "alphashape3d_plugins.manifold"]
    mesh = spec.at(0.87).mesh()
    assert mesh.is_winding_consistent and mesh.is_manifold and mesh.is_watertight
    assert mesh.volume == pytest.approx(64.0, rel=1e-12)


def test_folded_cell_reproducer(backend, caplog):  # type: ignore[no-untyped-def]
    # tests/test_mesh.py::test_jittered_grids[scipy] found it: seed=190522, jitter=1e-13,
    # rotate=True, alpha=0.87: qhull's triangulation folds over by a whole cell (volume 1/6,
    # its reliable sign against its neighbours'), so the cells' volumes summed to 64 1/3 for
    # the 4 x 4 x 4 block while the mesh enclosed 64. The scipy backend now takes the
    # tie-break's triangulation, which has no fold.
    seed = 190522
    rng = np.random.default_rng(seed)
    pts = GRID5 + rng.normal(scale=1e-13, size=GRID5.shape)
    pts = Rotation.random(random_state=seed % 2**32).apply(pts)
    if backend == "scipy":  # the fold is qhull's, on these coordinates
        from alphashape3d_plugins.backends.scipy import _qhull
        from alphashape3d_plugins.util.arrays import bounds
        lo, hi = bounds(pts)
        seen = pts - 0.5 * (lo + hi)
        raw = _qhull(seen / 2.0 ** np.ceil(np.log2(np.abs(seen).max())))
        assert orientation_conflicts(pts, raw.simplices.astype(np.int64), raw.neighbors) > 0
    with caplog.at_level(logging.WARNING, logger="alphashape3d_plugins.delaunay"):
        spec = check_cloud(pts, backend, alphas=[0.87, 1.0])
    assert not [r for r in caplog.records if "disagree" in r.getMessage()]
    tv = np.asarray(spec.tetrahedra.vertices, dtype=np.int64)
    assert orientation_conflicts(spec.points, tv, spec.tetrahedra.neighbors) == 0
    shape = spec.at(0.87)
    assert shape.volume == pytest.approx(64.0, rel=1e-12)
    assert shape.mesh().volume == pytest.approx(64.0, rel=1e-12)


def test_pinched_edge_reproducer(backend, caplog):  # type: ignore[no-untyped-def]
    # found by the sweep below: qhull's cells around five edges of this cloud form two
    # cycles (flat clusters); at alpha 0.87 .. 3e12 one edge kept four faces after the repair
    pts = cloud(6, 1e-13, True, False, 1)
    spec = AlphaSpectrum(pts, backend=backend)
    if backend == "scipy":
        cells = np.asarray(spec.tetrahedra.vertices, dtype=np.int64)
        nb = np.asarray(spec.tetrahedra.neighbors, dtype=np.int64)
        near = np.flatnonzero(cell_quality(spec.points, cells) <= 1e-9)
        # qhull pinched five edges; three on the hull are gone with their flat chains, the two
        # inside keep their extra cycles (which enter at once)
        assert len(np.unique(pinched_edges(cells, nb, near)[0])) == 2
    with caplog.at_level(logging.WARNING, logger="alphashape3d_plugins.manifold"):
        for alpha in (0.87, 1.0, 1.5, 10.0, 1e12):
            check_shape_mesh(spec.at(alpha), exact=backend == "cgal")
    assert not [r for r in caplog.records if r.name == "alphashape3d_plugins.manifold"]


@pytest.mark.parametrize("seed", [1, 2])
def test_pinched_hull_and_mixed_cycles_reproducer(seed, backend, caplog):  # type: ignore[no-untyped-def]
    # 20^3 grid (ij order) jittered by 1e-13: seed 1 had an edge of the hull held by two
    # chains of flat hull cells (four hull faces at every alpha, the convex hull included);
    # seed 2 two edges whose extra cycle of flat cells was partly in the shape
    g = np.stack(np.meshgrid(*[np.arange(20.0)] * 3, indexing="ij"), -1).reshape(-1, 3)
    pts = g + np.random.default_rng(seed).normal(scale=1e-13, size=g.shape)
    spec = AlphaSpectrum(pts, backend=backend)
    with caplog.at_level(logging.WARNING, logger="alphashape3d_plugins.manifold"):
        for alpha in (0.9, 1.5, 1e20):
            check_shape_mesh(spec.at(alpha), exact=backend == "cgal")
    assert not [r for r in caplog.records if r.name == "alphashape3d_plugins.manifold"]


@settings(max_examples=10, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
@given(k=st.integers(3, 6), jitter=st.sampled_from(JITTERS), rotate=st.booleans(),
       duplicates=st.booleans(), seed=st.integers(0, 2**31 - 1))
def test_jittered_grid_class(backend, k, jitter, rotate, duplicates, seed):  # type: ignore[no-untyped-def]
    check_cloud(cloud(k, jitter, rotate, duplicates, seed), backend)


@pytest.mark.skipif(not backends.kernel_available(), reason="no compiled kernel")
@pytest.mark.parametrize("jitter", [0.0, 1e-13, 1e-10, 1e-6])
@pytest.mark.parametrize("rotate", [False, True])
def test_scipy_meshes_are_cgal_where_the_cells_are(jitter, rotate):  # type: ignore[no-untyped-def]
    compared = 0
    for seed in range(2):
        pts = cloud(4, jitter, rotate, False, seed)
        a = AlphaSpectrum(pts, backend="scipy")
        b = AlphaSpectrum(pts, backend="cgal")
        for alpha in ALPHAS:
            compared += same_faces(a, b, alpha)
    if jitter >= 1e-10:  # measured: qhull's cells are CGAL's there (4^3 grids)
        assert compared == 2 * len(ALPHAS)


@pytest.mark.slow
@pytest.mark.parametrize("k", [3, 4, 5, 6, 8])
@pytest.mark.parametrize("jitter", JITTERS + [1e-12])
def test_jittered_grid_sweep(k, jitter, backend):  # type: ignore[no-untyped-def]
    for rotate, duplicates, seed in itertools.product([False, True], [False, True], range(8)):
        check_cloud(cloud(k, jitter, rotate, duplicates, seed), backend)
