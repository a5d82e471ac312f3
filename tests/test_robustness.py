"""Robustness matrix (issue 8): degenerate geometry and bad input, on every backend.

Families: integer grids (exact answers), anisotropic grids, jittered grids, exactly cospherical
points, coplanar subsets, all-coplanar / all-collinear input, exact and near duplicates, 4 and
5 points, clouds far from the origin, tiny and huge scales, float32 input, alpha at a critical
value, invalid alphas. Every valid case goes through :func:`assert_invariants`: finite tables,
a closed complex, monotone states, curves = shapes, Euler characteristic, a closed manifold
regularized mesh whose volume is the shape's, the convex hull at large alpha. Then permuted
input, determinism across runs and processes, and the memory estimate.

The larger sweep (grids up to 20^3, more hypothesis examples) runs with ASH3D_SLOW=1.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.spatial import ConvexHull

from alphashape3d_plugins import INTERIOR, AlphaSpectrum, State, alpha_shape
from alphashape3d_plugins.backends import kernel_available
from alphashape3d_plugins.memory import (
    InsufficientMemoryError,
    available_memory,
    check_memory,
    estimate_peak_memory,
    measure_peak_memory,
)

from .conftest import BACKENDS
from .helpers import fibonacci_sphere, row_index, states_by_vertices

SLOW = bool(os.environ.get("ASH3D_SLOW"))
ROOT = Path(__file__).resolve().parents[1]
TABLES = ("tetrahedra", "triangles", "edges", "vertices")
EXAMPLES = 60 if SLOW else 8
HYPO = {"deadline": None, "derandomize": True,
        "suppress_health_check": [HealthCheck.too_slow, HealthCheck.function_scoped_fixture]}


# ----------------------------------------------------------------------------- clouds
def grid(k: int, spacing: tuple[float, float, float] = (1.0, 1.0, 1.0)) -> np.ndarray:
    """The k^3 integer grid, times ``spacing`` per axis."""
    g = np.stack(np.meshgrid(*[np.arange(float(k))] * 3, indexing="ij"), -1).reshape(-1, 3)
    return g * np.asarray(spacing)


def dyadic(rng: np.random.Generator, n: int, bits: int = 20) -> np.ndarray:
    """Uniform points in [0, 1)^3 on a 2^-bits lattice: exact after adding 1e6."""
    return np.floor(rng.random((n, 3)) * 2.0**bits) / 2.0**bits


# ----------------------------------------------------------------------------- invariants
def probe_alphas(spec: AlphaSpectrum, k: int = 6) -> np.ndarray:
    """Below everything, a few critical values themselves, midpoints, above everything."""
    c = spec.critical_alphas
    idx = np.unique(np.linspace(0, len(c) - 1, min(k, len(c))).astype(int))
    mids = np.sqrt(c[:-1] * c[1:])[np.minimum(idx, len(c) - 2)] if len(c) > 1 else c
    return np.unique(np.r_[c[0] * 0.5, c[idx], mids, c[-1] * 2.0])


def safe_alphas(spec: AlphaSpectrum, k: int = 12) -> np.ndarray:
    """Midpoints (geometric) between critical values more than 1e-6 apart, relatively."""
    c = spec.critical_alphas
    ok = c[1:] / c[:-1] - 1 > 1e-6
    mids = np.sqrt(c[1:] * c[:-1])[ok]
    if not len(mids):
        return np.r_[c[-1] * 2.0]
    return mids[np.unique(np.linspace(0, len(mids) - 1, min(k, len(mids))).astype(int))]


def assert_tables_finite(spec: AlphaSpectrum) -> None:
    n = spec.n_points
    for name in TABLES:
        for field, arr in getattr(spec, name).as_dict().items():
            if arr.dtype.kind == "f":
                assert np.isfinite(arr).all(), f"{name}.{field} has NaN/inf"
            if arr.dtype.kind == "i" and field in ("vertices", "opposite", "twin"):
                assert arr.size == 0 or (arr.min() >= -1 and arr.max() < n), f"{name}.{field}"
    assert len(spec.vertices) == n


def _closure_maps(spec: AlphaSpectrum) -> tuple[np.ndarray, np.ndarray]:
    """Rows of the edge table for the three edges of every triangle, shape (F, 3)."""
    tv = spec.triangles.vertices
    pairs = np.stack([tv[:, [0, 1]], tv[:, [0, 2]], tv[:, [1, 2]]], axis=1).reshape(-1, 2)
    rows = row_index(spec.edges.vertices, pairs).reshape(-1, 3)
    assert (rows >= 0).all(), "a triangle's edge is missing from the edge table"
    return rows, spec.triangles.tetrahedra


def assert_invariants(spec: AlphaSpectrum, alphas: np.ndarray | None = None, *,
                      mesh: bool = True) -> None:
    """Every invariant of one spectrum, at ``alphas`` (default :func:`probe_alphas`)."""
    assert_tables_finite(spec)
    alphas = probe_alphas(spec) if alphas is None else np.sort(alphas)
    edge_rows, tri_tets = _closure_maps(spec)
    present = np.zeros(len(spec._centred), dtype=bool)
    present[spec._unique_tets.ravel()] = True
    extent = float(np.ptp(spec.points, axis=0).max())
    previous = None
    for a in alphas:
        s = spec.at(a)
        states = [getattr(s, t).state for t in TABLES]
        if previous is not None:
            for name, s0, s1 in zip(TABLES, previous, states, strict=True):
                assert (s1 >= s0).all(), f"{name} state decreased at alpha={a!r}"
        previous = states
        tet, tri, edge = (x.astype(int) for x in states[:3])
        # a closed complex: faces of a simplex in the complex are in the complex
        inside = tet == INTERIOR
        for col in (0, 1):
            t = tri_tets[:, col]
            has = t >= 0
            assert (tri[has][inside[t[has]]] > 0).all(), f"triangle missing under a tet, {a!r}"
        assert (edge[edge_rows[tri > 0]] > 0).all(), f"edge missing under a triangle, {a!r}"
        # Euler characteristic: from the sorted entry values = from the states
        chi = int(present.sum()) - np.count_nonzero(edge) + np.count_nonzero(tri) \
            - np.count_nonzero(tet)
        b0, b1, b2 = s.betti
        assert s.euler_characteristic == chi == b0 - b1 + b2, a
        # curves agree with the shape
        assert spec.volume([a])[0] == pytest.approx(s.volume, rel=1e-12, abs=1e-300)
        assert spec.n_components([a])[0] == s.n_components
        assert s.components.shape == (spec.n_points,)
        twin = spec.vertices.twin
        np.testing.assert_array_equal(s.components, s.components[twin])
        if mesh:
            m = s.mesh()
            if m.n_faces:
                assert m.is_watertight and m.is_manifold and m.is_winding_consistent, \
                    (a, m.topology)
                assert m.volume == pytest.approx(s.volume, rel=1e-9, abs=1e-12 * extent**3)
    # the convex hull at large alpha
    big = spec.at(spec.critical_alphas[-1] * 2.0)
    hull = ConvexHull(spec.points[np.unique(spec.vertices.twin)])
    assert big.volume == pytest.approx(hull.volume, rel=1e-9)
    assert big.betti == (1, 0, 0)
    assert (big.tetrahedra.state == INTERIOR).all()
    assert big.n_components == 1


def states_at(spec: AlphaSpectrum, alpha: float) -> np.ndarray:
    s = spec.at(alpha)
    return np.concatenate([getattr(s, t).state for t in TABLES])


def gudhi_betti(points: np.ndarray, alphas: np.ndarray) -> list[tuple[int, int, int]]:
    """Betti numbers of gudhi's exact alpha complex (squared radii) at ``alphas``."""
    gudhi = pytest.importorskip("gudhi")
    tree = gudhi.AlphaComplex(points=np.unique(points, axis=0),
                              precision="exact").create_simplex_tree()
    tree.compute_persistence()
    return [tuple((tree.persistent_betti_numbers(a * a, a * a) + [0, 0, 0])[:3])
            for a in alphas]


def our_betti(spec: AlphaSpectrum, alphas: np.ndarray) -> list[tuple[int, int, int]]:
    return [tuple(int(x) for x in b) for b in spec.betti(alphas)]


# ----------------------------------------------------------------------------- integer grids
def _grid_exact(k: int, backend: str) -> None:
    spec = AlphaSpectrum(grid(k), backend=backend)
    r = np.sqrt(3) / 2
    assert len(spec.tetrahedra) == 6 * (k - 1) ** 3
    np.testing.assert_allclose(spec.tetrahedra.rho, r, rtol=1e-12)
    for alpha in (r * (1 - 1e-9), r):  # strictly below, and exactly at the critical value
        assert spec.at(alpha).volume == 0.0
    above = spec.at(r * (1 + 1e-9))
    assert above.volume == pytest.approx((k - 1) ** 3, rel=1e-12)
    assert above.n_components == 1 and above.betti == (1, 0, 0)
    m = above.mesh()
    assert m.n_faces == 12 * (k - 1) ** 2
    assert m.is_watertight and m.is_manifold and m.is_winding_consistent
    assert m.euler_characteristic == 2
    assert m.volume == pytest.approx(above.volume, rel=1e-9)
    if k <= 9:
        assert_invariants(spec)


@pytest.mark.parametrize("k", [2, 3, 4, 6, 9])
def test_integer_grid_exact_answers(k, backend):  # type: ignore[no-untyped-def]
    _grid_exact(k, backend)


@pytest.mark.slow
@pytest.mark.parametrize("k", range(2, 21))
def test_integer_grid_sweep_to_20_cubed(k, backend):  # type: ignore[no-untyped-def]
    _grid_exact(k, backend)


@pytest.mark.parametrize("spacing", [(1.0, 2.0, 3.0), (1.0, 1.0, 2.0), (0.5, 1.0, 1e-3),
                                     (1.0, 1.0 + 1e-7, 1.0)], ids=str)
def test_anisotropic_grid(spacing, backend):  # type: ignore[no-untyped-def]
    k = 5
    spec = AlphaSpectrum(grid(k, spacing), backend=backend)
    assert len(spec.tetrahedra) == 6 * (k - 1) ** 3
    box = 0.5 * float(np.linalg.norm(spacing))  # circumradius of every box
    np.testing.assert_allclose(spec.tetrahedra.rho, box, rtol=1e-9)
    assert spec.at(box * (1 + 1e-6)).volume == pytest.approx((k - 1) ** 3 * np.prod(spacing),
                                                             rel=1e-9)
    assert_invariants(spec)
    alphas = safe_alphas(spec)
    assert our_betti(spec, alphas) == gudhi_betti(spec.points, alphas)


# ----------------------------------------------------------------------------- jitter
JITTERS = [1e-12, 1e-10, 1e-8, 1e-6]


@pytest.mark.parametrize("jitter", JITTERS)
def test_jittered_grid_invariants(jitter, backend):  # type: ignore[no-untyped-def]
    rng = np.random.default_rng(11)
    pts = grid(5) + rng.normal(scale=jitter, size=(125, 3))
    spec = AlphaSpectrum(pts, backend=backend)
    assert_invariants(spec)


SCIPY_JITTER = ("scipy backend on a grid jittered by 1e-14..1e-7: ill-conditioned cells "
                "(near-flat, nearly cocircular faces) get radii / attachment decided by "
                "rounding; the complex differs from the exact one (spurious cavities and "
                "tunnels); the cgal backend is exact here")


@pytest.mark.parametrize("jitter, scipy_fails", [
    (0.0, False), (1e-14, False), (1e-12, True), (1e-10, True), (1e-8, True), (1e-6, False),
])
def test_jittered_grid_betti_match_exact_complex(jitter, scipy_fails, backend, request
                                                 ):  # type: ignore[no-untyped-def]
    if backend == "scipy" and scipy_fails:
        request.applymarker(pytest.mark.xfail(strict=True, reason=SCIPY_JITTER))
    rng = np.random.default_rng(1)
    pts = grid(5) + rng.normal(scale=jitter, size=(125, 3))
    spec = AlphaSpectrum(pts, backend=backend)
    alphas = safe_alphas(spec, 30)
    assert our_betti(spec, alphas) == gudhi_betti(pts, alphas)


@settings(max_examples=EXAMPLES, **HYPO)
@given(k=st.integers(2, 6), exponent=st.integers(-12, -6), seed=st.integers(0, 2**16))
def test_jittered_grid_property(k, exponent, seed, backend):  # type: ignore[no-untyped-def]
    rng = np.random.default_rng(seed)
    pts = grid(k) + rng.normal(scale=10.0**exponent, size=(k**3, 3))
    spec = AlphaSpectrum(pts, backend=backend)
    assert_invariants(spec, mesh=k <= 4)


# ----------------------------------------------------------------------------- cospherical
@pytest.mark.parametrize("n", [12, 60, 300])
def test_cospherical_points(n, backend):  # type: ignore[no-untyped-def]
    pts = fibonacci_sphere(n)
    spec = AlphaSpectrum(pts, backend=backend)
    np.testing.assert_allclose(spec.tetrahedra.rho, 1.0, rtol=1e-9)
    assert spec.at(1.0 - 1e-6).volume == 0.0
    assert spec.at(1.0 + 1e-6).volume == pytest.approx(ConvexHull(pts).volume, rel=1e-12)
    assert_invariants(spec)
    alphas = safe_alphas(spec)
    assert our_betti(spec, alphas) == gudhi_betti(pts, alphas)


def test_cospherical_with_centre_and_two_shells(backend):  # type: ignore[no-untyped-def]
    pts = np.r_[fibonacci_sphere(80), 0.5 * fibonacci_sphere(40), [[0.0, 0.0, 0.0]]]
    spec = AlphaSpectrum(pts, backend=backend)
    assert_invariants(spec)
    alphas = safe_alphas(spec)
    assert our_betti(spec, alphas) == gudhi_betti(pts, alphas)


# ----------------------------------------------------------------------------- coplanar
@pytest.mark.parametrize("layout", ["plane-through", "cube-face", "two-planes"])
def test_coplanar_subsets_in_a_cloud(layout, backend):  # type: ignore[no-untyped-def]
    rng = np.random.default_rng(4)
    pts = rng.random((200, 3))
    if layout == "plane-through":
        pts[:80, 2] = 0.5
    elif layout == "cube-face":
        pts[:60, 2] = 0.0
    else:
        pts[:50, 0] = 0.25
        pts[50:100, 1] = 0.75
    spec = AlphaSpectrum(pts, backend=backend)
    assert_invariants(spec)
    alphas = safe_alphas(spec)
    assert our_betti(spec, alphas) == gudhi_betti(pts, alphas)


def _rotation(seed: int) -> np.ndarray:
    q, _ = np.linalg.qr(np.random.default_rng(seed).normal(size=(3, 3)))
    return q


@pytest.mark.parametrize("points, kind", [
    (np.c_[np.random.default_rng(0).random((50, 2)), np.zeros(50)], "coplanar"),
    (np.c_[np.random.default_rng(0).random((50, 2)), np.zeros(50)] @ _rotation(1) + 5.0,
     "coplanar"),
    (np.c_[np.random.default_rng(0).random((50, 2)), 1e-13 * np.random.default_rng(1)
           .random(50)], "coplanar"),
    (np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0.0]]), "coplanar"),
    (np.outer(np.random.default_rng(0).random(30), [1.0, 2.0, 3.0]) + 1.0, "collinear"),
    (np.r_[np.outer(np.arange(10.0), [0.3, -1.0, 2.0]), np.zeros((5, 3))], "collinear"),
    (grid(4)[grid(4)[:, 2] == 0] @ _rotation(2) + 10.0, "coplanar"),
])
def test_flat_input_raises_a_clear_value_error(points, kind, backend):  # type: ignore[no-untyped-def]
    # Exactly flat clouds are refused on every backend (an exact rank test); clouds flat only
    # to within rounding (rotated, offset, a 1e-13 slab) span three dimensions exactly: the
    # scipy backend refuses them (qhull cannot triangulate them), the exact one takes them.
    if backend == "cgal" and not _exactly_flat(points):
        spec = AlphaSpectrum(points, backend=backend)
        assert len(spec.tetrahedra) > 0 and np.isfinite(spec.tetrahedra.rho).all()
        return
    with pytest.raises(ValueError, match=f"all points are {kind}.*span three dimensions"):
        AlphaSpectrum(points, backend=backend)


def _exactly_flat(points: np.ndarray) -> bool:
    """Every 4 points exactly coplanar (rational arithmetic on the float64 values)."""
    from fractions import Fraction

    p = [[Fraction(float(x)) for x in row] for row in np.unique(points, axis=0)]
    a = p[0]
    vecs = [[x - y for x, y in zip(q, a, strict=True)] for q in p[1:]]
    rows: list[list[Fraction]] = []  # exact row echelon form of the difference vectors
    for v in vecs:
        v = list(v)
        for r in rows:
            piv = next(i for i, x in enumerate(r) if x != 0)
            if v[piv] != 0:
                f = v[piv] / r[piv]
                v = [x - f * y for x, y in zip(v, r, strict=True)]
        if any(x != 0 for x in v):
            rows.append(v)
    return len(rows) < 3


def test_thin_but_solid_slab_is_accepted(backend):  # type: ignore[no-untyped-def]
    rng = np.random.default_rng(5)
    pts = np.c_[rng.random((150, 2)), 1e-10 * rng.random(150)]
    spec = AlphaSpectrum(pts, backend=backend)
    assert_invariants(spec, mesh=False)


def test_one_point_off_a_plane(backend):  # type: ignore[no-untyped-def]
    rng = np.random.default_rng(6)
    pts = np.r_[np.c_[rng.random((60, 2)), np.zeros(60)], [[0.5, 0.5, 1e-6]]]
    spec = AlphaSpectrum(pts, backend=backend)
    assert_invariants(spec, mesh=False)


# ----------------------------------------------------------------------------- duplicates
@settings(max_examples=EXAMPLES, **HYPO)
@given(copies=st.integers(2, 1000), which=st.integers(0, 99), seed=st.integers(0, 2**16))
def test_exact_duplicates(copies, which, seed, backend):  # type: ignore[no-untyped-def]
    rng = np.random.default_rng(seed)
    base = rng.random((100, 3))
    pts = np.r_[base, np.repeat(base[which:which + 1], copies - 1, axis=0)]
    pts = pts[rng.permutation(len(pts))]
    spec = AlphaSpectrum(pts, backend=backend)
    ref = AlphaSpectrum(base, backend=backend)
    assert spec.n_points == len(pts) and len(spec.vertices) == len(pts)
    assert len(spec.tetrahedra) == len(ref.tetrahedra)
    same = (pts == base[which]).all(axis=1)
    twin = spec.vertices.twin
    assert len(np.unique(twin[same])) == 1 and same[twin[same][0]]
    for a in safe_alphas(ref, 4):
        s, r = spec.at(a), ref.at(a)
        assert s.volume == pytest.approx(r.volume, rel=1e-12)
        assert s.betti == r.betti and s.n_components == r.n_components
        assert len(np.unique(s.components[same])) == 1
        np.testing.assert_array_equal(s.contains(pts[same]), s.contains(base[which:which + 1])[0])
    assert_invariants(spec, safe_alphas(spec, 4), mesh=False)


@pytest.mark.parametrize("eps", [1e-6, 1e-9, 1e-12, 1e-15, 1e-16])
@pytest.mark.parametrize("copies", [2, 50, 1000])
def test_near_duplicates(eps, copies, backend):  # type: ignore[no-untyped-def]
    rng = np.random.default_rng(7)
    base = rng.random((100, 3))
    pts = np.r_[base, base[:1] + rng.normal(scale=eps, size=(copies - 1, 3))]
    if backend == "scipy" and copies == 1000:
        # Most points in one cluster eps wide: the bulk of the cloud is at a scale float64 qhull
        # cannot resolve against its extent (its Betti numbers were wrong: issue 13, item 3).
        with pytest.raises(ValueError, match="mix scales.*backend='cgal'"):
            AlphaSpectrum(pts, backend=backend)
        return
    spec = AlphaSpectrum(pts, backend=backend)
    assert len(spec.vertices) == len(pts)
    twin = spec.vertices.twin
    assert (twin[twin] == twin).all()  # a twin is its own twin
    moved = np.linalg.norm(pts - pts[twin], axis=1)
    assert moved.max() <= 1e3 * max(eps, 1e-16) * 10, "a point merged into a far one"
    s = spec.at(0.2)
    np.testing.assert_array_equal(s.components, s.components[twin])
    assert (s.components[100:] == s.components[0]).all()  # the copies stay with their point
    assert_invariants(spec, probe_alphas(spec, 4), mesh=copies <= 50)


def test_fewer_than_four_distinct_points_raise(backend):  # type: ignore[no-untyped-def]
    with pytest.raises(ValueError, match="4 distinct points, got 3 distinct among 9"):
        AlphaSpectrum(np.repeat(np.eye(3), 3, axis=0), backend=backend)


# ----------------------------------------------------------------------------- 4 and 5 points
FEW = {
    "regular tetrahedron": np.array([[1, 1, 1], [1, -1, -1], [-1, 1, -1], [-1, -1, 1.0]]),
    "corner": np.r_[np.zeros((1, 3)), np.eye(3)],
    "4 nearly coplanar": np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 1e-9]]),
    "4 + a duplicate": np.r_[np.zeros((2, 3)), np.eye(3)],
    "5 random": np.random.default_rng(8).random((5, 3)),
    "5 cospherical (bipyramid)": np.r_[np.zeros((1, 3)), np.eye(3), np.ones((1, 3))],
    "5 cospherical (square pyramid)": np.array(
        [[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1.0]]),
    "octahedron": np.r_[np.eye(3), -np.eye(3)],
}


@pytest.mark.parametrize("name", list(FEW))
def test_four_and_five_points(name, backend):  # type: ignore[no-untyped-def]
    pts = FEW[name]
    spec = AlphaSpectrum(pts, backend=backend)
    n_unique = len(np.unique(pts, axis=0))
    if n_unique == 4:
        assert len(spec.tetrahedra) == 1
    assert_invariants(spec)
    s = spec.at(spec.critical_alphas[-1] * 2)
    assert s.contains(pts).all()


# ----------------------------------------------------------------------------- far & scaled
@pytest.mark.parametrize("offset", [1e6, -1e6, [1e6, -2e6, 3e6]])
def test_offset_cloud_equals_the_cloud_at_the_origin(offset, backend):  # type: ignore[no-untyped-def]
    """Exactly representable points: every table and every state bit-identical."""
    rng = np.random.default_rng(9)
    for pts in (dyadic(rng, 300), grid(5) + np.floor(rng.normal(size=(125, 3)) * 2**10) / 2**30):
        moved = pts + np.asarray(offset)
        assert np.array_equal(moved - np.asarray(offset), pts)  # exact
        a, b = AlphaSpectrum(pts, backend=backend), AlphaSpectrum(moved, backend=backend)
        for name in TABLES:
            for field, x in getattr(a, name).as_dict().items():
                np.testing.assert_array_equal(x, getattr(b, name).as_dict()[field],
                                              err_msg=f"{name}.{field}")
        for alpha in probe_alphas(a):
            np.testing.assert_array_equal(states_at(a, alpha), states_at(b, alpha))
            assert a.at(alpha).volume == pytest.approx(b.at(alpha).volume, rel=1e-12)


def test_offset_cloud_inexact_coordinates(backend):  # type: ignore[no-untyped-def]
    """1e6 + x rounds x to 1.2e-10: states equal wherever the margin exceeds that."""
    rng = np.random.default_rng(10)
    pts = rng.random((300, 3))
    a, b = AlphaSpectrum(pts, backend=backend), AlphaSpectrum(pts + 1e6, backend=backend)
    for alpha in safe_alphas(a):
        assert states_by_vertices(a, alpha) == states_by_vertices(b, alpha)
    assert_invariants(b, mesh=False)


@pytest.mark.parametrize("scale", [2.0**-27, 2.0**27, 1e-8, 1e8])
@pytest.mark.parametrize("cloud", ["uniform", "grid"])
def test_tiny_and_huge_scales(scale, cloud, backend):  # type: ignore[no-untyped-def]
    rng = np.random.default_rng(12)
    pts = rng.random((300, 3)) if cloud == "uniform" else grid(5)
    a, b = AlphaSpectrum(pts, backend=backend), AlphaSpectrum(pts * scale, backend=backend)
    exact = np.log2(scale) == round(np.log2(scale))
    if exact:  # a power of two: the same computation, every radius scaled exactly
        np.testing.assert_array_equal(a.tetrahedra.vertices, b.tetrahedra.vertices)
        np.testing.assert_array_equal(a.tetrahedra.rho * scale, b.tetrahedra.rho)
        alphas = probe_alphas(a)
    else:
        alphas = safe_alphas(a)
    for alpha in alphas:
        sa, sb = a.at(alpha), b.at(alpha * scale)
        if exact or cloud == "uniform":
            assert states_by_vertices(a, alpha) == states_by_vertices(b, alpha * scale), alpha
        else:  # rounding decides the grid's ties anew: the same shape, maybe other cells
            assert sa.betti == sb.betti and sa.n_components == sb.n_components
        assert sb.volume == pytest.approx(sa.volume * scale**3, rel=1e-9)
    assert_invariants(b, mesh=False)


@pytest.mark.parametrize("span", [1e-300, 1e-40, 1e40, 1e300])
def test_spans_beyond_float64_raise(span, backend):  # type: ignore[no-untyped-def]
    pts = np.random.default_rng(13).random((50, 3)) * span
    with pytest.raises(ValueError, match="span .* rescale the points"):
        AlphaSpectrum(pts, backend=backend)


def test_float32_and_mixed_input(backend):  # type: ignore[no-untyped-def]
    rng = np.random.default_rng(14)
    f32 = rng.random((200, 3)).astype(np.float32)
    a = AlphaSpectrum(f32, backend=backend)
    b = AlphaSpectrum(f32.astype(np.float64), backend=backend)
    assert a.points.dtype == np.float64
    for name in TABLES:
        for field, x in getattr(a, name).as_dict().items():
            np.testing.assert_array_equal(x, getattr(b, name).as_dict()[field])
    mixed = [list(map(float, f32[0]))] + list(f32[1:]) + [np.float16(0.5) * np.ones(3)]
    c = AlphaSpectrum(mixed, backend=backend)
    assert c.points.dtype == np.float64 and c.n_points == 201
    assert_invariants(c, mesh=False)
    ints = AlphaSpectrum(grid(3).astype(np.int32), backend=backend)
    assert ints.at(0.9).volume == pytest.approx(8.0)


# ----------------------------------------------------------------------------- alpha values
@pytest.mark.parametrize("cloud", ["grid", "sphere", "uniform"])
def test_alpha_exactly_at_critical_values(cloud, backend):  # type: ignore[no-untyped-def]
    rng = np.random.default_rng(15)
    pts = {"grid": grid(4), "sphere": fibonacci_sphere(60), "uniform": rng.random((150, 3))}[
        cloud]
    spec = AlphaSpectrum(pts, backend=backend)
    crit = spec.critical_alphas
    picks = crit[np.unique(np.linspace(0, len(crit) - 1, 10).astype(int))]
    for c in picks:
        at, below, above = states_at(spec, c), states_at(spec, np.nextafter(c, 0)), \
            states_at(spec, np.nextafter(c, np.inf))
        # Every interval is open on the left: the state at c is the state on (previous
        # critical value, c). When the previous critical value is the float just below c
        # (cospherical points: radii one ulp apart) that open interval holds no float.
        if not np.isin(np.nextafter(c, 0), crit):
            np.testing.assert_array_equal(at, below)
        assert (above >= at).all()
        s = spec.at(c)
        assert spec.volume([c])[0] == pytest.approx(s.volume, rel=1e-12)
        assert spec.n_components([c])[0] == s.n_components
        assert tuple(spec.betti([c])[0]) == s.betti
    assert_invariants(spec, picks)


BAD_ALPHAS = [0, 0.0, -0.0, -1.0, -1e-300, np.inf, -np.inf, np.nan, None, "x", [0.1, 0.2]]


@pytest.mark.parametrize("alpha", BAD_ALPHAS, ids=repr)
def test_invalid_alpha_raises_value_error(alpha, backend):  # type: ignore[no-untyped-def]
    pts = np.random.default_rng(16).random((30, 3))
    spec = AlphaSpectrum(pts, backend=backend)
    with pytest.raises(ValueError, match="alpha"):
        spec.at(alpha)
    with pytest.raises(ValueError, match="alpha"):
        alpha_shape(pts, alpha, backend=backend)
    if not isinstance(alpha, list):
        for curve in (spec.volume, spec.n_components, spec.betti, spec.euler_characteristic):
            with pytest.raises(ValueError, match="alpha"):
                curve([0.5, alpha])


def test_tiny_and_huge_valid_alphas(backend):  # type: ignore[no-untyped-def]
    pts = np.random.default_rng(17).random((30, 3))
    spec = AlphaSpectrum(pts, backend=backend)
    assert spec.at(5e-324).volume == 0.0
    assert spec.at(1e300).volume == pytest.approx(ConvexHull(pts).volume, rel=1e-9)


# ----------------------------------------------------------------------------- permutation
def _canonical(spec: AlphaSpectrum, ids: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Tetrahedra as sorted id tuples in lexicographic order, and their radii."""
    v = np.sort(ids[spec.tetrahedra.vertices], axis=1)
    order = np.lexsort(v.T[::-1])
    return v[order], spec.tetrahedra.rho[order]


def _family(kind: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    if kind == 0:
        return grid(4)
    if kind == 1:
        return grid(4, (1.0, 2.0, 3.0))
    if kind == 2:
        return grid(4) + rng.normal(scale=1e-9, size=(64, 3))
    if kind == 3:
        return fibonacci_sphere(80)
    if kind == 4:
        pts = rng.random((150, 3))
        pts[:60, 2] = 0.5
        return pts
    base = rng.random((100, 3))
    return np.r_[base, np.repeat(base[:3], 20, axis=0)]


@settings(max_examples=EXAMPLES, **HYPO)
@given(kind=st.integers(0, 5), seed=st.integers(0, 2**16))
def test_permuted_input_gives_the_same_results(kind, seed, backend):  # type: ignore[no-untyped-def]
    pts = _family(kind, seed)
    perm = np.random.default_rng(seed + 1).permutation(len(pts))
    a, b = AlphaSpectrum(pts, backend=backend), AlphaSpectrum(pts[perm], backend=backend)
    _, coord_id = np.unique(pts, axis=0, return_inverse=True)
    coord_id = coord_id.ravel()
    ta, ra = _canonical(a, coord_id)
    tb, rb = _canonical(b, coord_id[perm])
    np.testing.assert_array_equal(ta, tb)  # the same triangulation, ties included
    np.testing.assert_allclose(ra, rb, rtol=1e-12)
    inv = np.argsort(perm)
    for alpha in safe_alphas(a, 6):
        sa, sb = a.at(alpha), b.at(alpha)
        assert sa.betti == sb.betti and sa.n_components == sb.n_components
        assert sa.volume == pytest.approx(sb.volume, rel=1e-12)
        np.testing.assert_array_equal(sa.vertices.state, sb.vertices.state[inv])
        ca, cb = sa.components, sb.components[inv]
        pairs = set(zip(ca.tolist(), cb.tolist(), strict=True))  # the same partition, labels aside
        assert len(pairs) == len(set(ca.tolist())) == len(set(cb.tolist()))


# ----------------------------------------------------------------------------- determinism
_DIGEST = r"""
import hashlib, sys, warnings
import numpy as np
warnings.simplefilter("ignore")
from alphashape3d_plugins import AlphaSpectrum
def digest(spec, alphas):
    h = hashlib.sha256()
    for name in ("tetrahedra", "triangles", "edges", "vertices"):
        for field, arr in sorted(getattr(spec, name).as_dict().items()):
            h.update(f"{name}.{field}{arr.dtype}{arr.shape}".encode())
            h.update(np.ascontiguousarray(arr).tobytes())
    for a in alphas:
        s = spec.at(a)
        m = s.mesh()
        for arr in (s.components, m.faces, m.vertices, np.array([s.volume, *s.betti])):
            h.update(np.ascontiguousarray(arr).tobytes())
    return h.hexdigest()
def cloud(kind):
    rng = np.random.default_rng(21)
    g = np.stack(np.meshgrid(*[np.arange(5.0)] * 3, indexing="ij"), -1).reshape(-1, 3)
    if kind == "grid":
        return g
    if kind == "jittered":
        return g + rng.normal(scale=1e-12, size=g.shape)
    if kind == "duplicates":
        p = rng.random((200, 3))
        return np.r_[p, p[:20], p[:1] + 1e-15 * rng.normal(size=(30, 3))]
    return rng.random((300, 3))
if __name__ == "__main__":
    kind, backend = sys.argv[1], sys.argv[2]
    spec = AlphaSpectrum(cloud(kind), backend=backend)
    print(digest(spec, spec.critical_alphas[:: max(1, len(spec.critical_alphas) // 5)]))
"""


def _digest_here(kind: str, backend: str) -> str:
    ns: dict = {"__name__": "digest"}
    exec(compile(_DIGEST, "<digest>", "exec"), ns)
    spec = AlphaSpectrum(ns["cloud"](kind), backend=backend)
    return ns["digest"](spec, spec.critical_alphas[:: max(1, len(spec.critical_alphas) // 5)])


@pytest.mark.parametrize("kind", ["grid", "jittered", "duplicates", "uniform"])
def test_identical_across_runs_and_processes(kind, backend):  # type: ignore[no-untyped-def]
    first, second = _digest_here(kind, backend), _digest_here(kind, backend)
    assert first == second
    env = dict(os.environ, PYTHONHASHSEED="12345",
               PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    out = subprocess.run([sys.executable, "-c", _DIGEST, kind, backend], capture_output=True,
                         text=True, env=env, timeout=120, check=True)
    assert out.stdout.strip() == first


# ----------------------------------------------------------------------------- memory
def test_memory_estimate_is_linear_and_documented():  # type: ignore[no-untyped-def]
    for backend in ("scipy", "cgal"):
        e5, e6 = estimate_peak_memory(10**5, backend=backend), \
            estimate_peak_memory(10**6, backend=backend)
        assert 0 < e5 < e6 < 12 * e5
        assert estimate_peak_memory(0, backend=backend) >= 0
    with pytest.raises(ValueError, match="backend"):
        estimate_peak_memory(10, backend="qhull")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="non-negative"):
        estimate_peak_memory(-1)


def test_check_memory_raises_before_a_computation_that_cannot_fit():  # type: ignore[no-untyped-def]
    need = estimate_peak_memory(10**7)
    with pytest.raises(InsufficientMemoryError, match=r"10000000 points.*GiB.*available"):
        check_memory(10**7, "scipy", available=need // 2)
    with pytest.raises(MemoryError):
        check_memory(10**7, "scipy", available=need // 2)
    with pytest.raises(ValueError):
        check_memory(10**7, "scipy", available=need // 2)
    assert check_memory(10**3, "scipy", available=need) == estimate_peak_memory(10**3)
    avail = available_memory()
    if sys.platform.startswith("linux"):
        assert avail is not None and avail > 0
        assert check_memory(10**3, "scipy") > 0


@pytest.mark.parametrize("kind", ["uniform", "grid"])
def test_memory_model_bounds_a_measured_run(kind, backend):  # type: ignore[no-untyped-def]
    n = 8000
    r = measure_peak_memory(n, backend=backend, kind=kind)
    assert r["peak"] is not None and r["tetrahedra"] > 5 * int(r["n"])
    assert int(r["peak"]) <= estimate_peak_memory(int(r["n"]), backend=backend)
    json.dumps(r)  # plain data


def test_backends_listed():  # type: ignore[no-untyped-def]
    assert BACKENDS[0] == "scipy"
    assert ("cgal" in BACKENDS) == kernel_available()
    assert State.INTERIOR == INTERIOR
