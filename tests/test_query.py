"""Exact point membership (``AlphaShape.contains``) and location (``query.locate``).

The oracle: on integer clouds, a query q (a dyadic rational: vertices, edge midpoints, points
of faces, half-integer grid points) is in the solid iff some INTERIOR tetrahedron contains it,
closed, decided by integer orientation determinants (coordinates scaled by 4 are integers, so
int64 arithmetic is exact). Both implementations (the compiled kernel and numpy) are checked
against it, on both backends, several seeds and alphas.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import Phase, given, settings
from hypothesis import strategies as st

from alphashape3d_plugins import AlphaSpectrum, query
from alphashape3d_plugins.tables import State

METHODS = ["numpy"] + (["kernel"] if query._has_kernel() else [])
BACKENDS = ["scipy"] + (["cgal"] if query._has_kernel() else [])


def det3(u: np.ndarray, v: np.ndarray, w: np.ndarray) -> np.ndarray:
    return (u[..., 0] * (v[..., 1] * w[..., 2] - v[..., 2] * w[..., 1])
            - u[..., 1] * (v[..., 0] * w[..., 2] - v[..., 2] * w[..., 0])
            + u[..., 2] * (v[..., 0] * w[..., 1] - v[..., 1] * w[..., 0]))


def oracle(points: np.ndarray, tets: np.ndarray, queries: np.ndarray) -> np.ndarray:
    """In the closed union of ``tets`` (exact: integer arithmetic on 4 x the coordinates)."""
    p = np.rint(points * 4).astype(np.int64)
    q = np.rint(queries * 4).astype(np.int64)
    assert (p == points * 4).all() and (q == queries * 4).all(), "not dyadic /4"
    c = p[tets]  # (T, 4, 3)
    vol = det3(c[:, 1] - c[:, 0], c[:, 2] - c[:, 0], c[:, 3] - c[:, 0])
    c = c[vol != 0]
    sgn = np.sign(det3(c[:, 1] - c[:, 0], c[:, 2] - c[:, 0], c[:, 3] - c[:, 0]))
    out = np.zeros(len(q), dtype=bool)
    for lo in range(0, len(q), 256):
        qq = q[lo:lo + 256, None, :]  # (k, 1, 3) against (T, ...)
        ok = np.ones((len(qq), len(c)), dtype=bool)
        for f in range(4):
            r = [np.broadcast_to(c[None, :, s], (len(qq), len(c), 3)) if s != f else
                 np.broadcast_to(qq, (len(qq), len(c), 3)) for s in range(4)]
            ok &= det3(r[1] - r[0], r[2] - r[0], r[3] - r[0]) * sgn >= 0
        out[lo:lo + 256] = ok.any(axis=1)
    return out


def probe_points(spec: AlphaSpectrum, rng: np.random.Generator) -> np.ndarray:
    """Vertices, edge midpoints, points on faces ((a + b + 2c) / 4), half-integer points."""
    p = spec.points
    e = spec.edges.vertices
    t = spec.triangles.vertices
    lo, hi = p.min(axis=0) - 1, p.max(axis=0) + 1
    half = rng.integers(2 * lo, 2 * hi + 1, (600, 3)) / 2.0
    return np.unique(np.concatenate([
        p, (p[e[:, 0]] + p[e[:, 1]]) / 2,
        (p[t[:, 0]] + p[t[:, 1]] + 2 * p[t[:, 2]]) / 4, half]), axis=0)


def check_exact(points: np.ndarray, backend: str, alphas: list[float], seed: int) -> int:
    spec = AlphaSpectrum(points, backend=backend)
    q = probe_points(spec, np.random.default_rng(seed))
    checked = 0
    for alpha in alphas:
        shape = spec.at(alpha)
        tv = spec.tetrahedra.vertices[shape.tetrahedra.state == State.INTERIOR]
        want = oracle(spec.points, tv, q)
        for method in METHODS:
            got = query.contains(shape, q, method=method)
            bad = np.flatnonzero(got != want)
            assert not len(bad), (backend, method, alpha, q[bad[:5]], want[bad[:5]])
        checked += len(q)
    return checked


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_exact_membership_on_integer_clouds(backend: str, seed: int) -> None:
    rng = np.random.default_rng(seed)
    points = rng.integers(0, 12, (150, 3)).astype(float)
    spec = AlphaSpectrum(points, backend=backend)
    rho = np.sort(spec.tetrahedra.rho)
    alphas = [float(rho[len(rho) // 3]), 1.9748672990620688]
    assert check_exact(points, backend, alphas, seed) > 5_000


def test_issue_reproducer_edge_of_two_interior_cells() -> None:
    points = np.random.default_rng(0).integers(0, 12, (150, 3)).astype(float)
    for backend in BACKENDS:
        shape = AlphaSpectrum(points, backend=backend).at(1.9748672990620688)
        for method in METHODS:
            assert query.contains(shape, np.array([[0.5, 0.5, 5.0]]), method=method)[0]
        assert shape.contains([0.5, 0.5, 5.0])[0]


@pytest.mark.parametrize("backend", BACKENDS)
def test_grid_boundary_is_inside(backend: str) -> None:
    """A 4^3 grid at alpha 1: the solid is the cube [0, 3]^3, boundary included."""
    g = np.indices((4, 4, 4)).reshape(3, -1).T.astype(float)
    shape = AlphaSpectrum(g, backend=backend).at(1.0)
    q = np.indices((13, 13, 13)).reshape(3, -1).T / 4.0 - 0.0  # [0, 3] in steps of 1/4
    q = np.concatenate([q, q + [3.25, 0, 0], q - [0, 0, 0.25]])
    want = ((q >= 0) & (q <= 3)).all(axis=1)
    for method in METHODS:
        np.testing.assert_array_equal(query.contains(shape, q, method=method), want)


@settings(max_examples=8, deadline=None, phases=[Phase.explicit, Phase.reuse, Phase.generate])
@given(seed=st.integers(0, 10_000), n=st.integers(8, 60), size=st.integers(2, 6),
       which=st.floats(0.05, 1.0))
def test_exact_membership_hypothesis(seed: int, n: int, size: int, which: float) -> None:
    rng = np.random.default_rng(seed)
    points = rng.integers(0, size + 1, (n, 3)).astype(float)
    if len(np.unique(points, axis=0)) < 5 or np.linalg.matrix_rank(points - points[0]) < 3:
        return
    for backend in BACKENDS:
        try:
            spec = AlphaSpectrum(points, backend=backend)
        except ValueError:  # e.g. coplanar after dedupe
            return
        rho = np.sort(spec.tetrahedra.rho)
        check_exact(points, backend, [float(rho[int(which * (len(rho) - 1))]) * 1.0000001],
                    seed)


@pytest.mark.parametrize("method", METHODS)
def test_far_and_odd_queries_are_outside(method: str) -> None:
    points = np.random.default_rng(3).random((200, 3))
    shape = AlphaSpectrum(points).at(10.0)
    far = np.array([[1e155, 0, 0], [-1e308, 1e308, 0], [0.5, 0.5, 1e-300 + 2.0],
                    [5e-324, 0.5, 0.5], [0.5, 1e300, 0.5]])
    got = query.contains(shape, far, method=method)
    np.testing.assert_array_equal(got, [False, False, False, False, False])
    assert shape.contains([[1e155, 0, 0]]).tolist() == [False]


@pytest.mark.parametrize("method", METHODS)
def test_translated_and_far_clouds(method: str) -> None:
    """Membership decided on the user's coordinates, at offsets up to 1e12."""
    base = np.random.default_rng(4).integers(0, 8, (80, 3)).astype(float)
    for offset in [1e6, 1e9, 1e12]:
        points = base + offset
        shape = AlphaSpectrum(points).at(1.5)
        q = probe_points(shape.spectrum, np.random.default_rng(5))
        tv = shape.spectrum.tetrahedra.vertices[shape.tetrahedra.state == State.INTERIOR]
        want = oracle(points - offset, tv, q - offset)  # exact: every value is an integer/4
        np.testing.assert_array_equal(query.contains(shape, q, method=method), want)


def test_methods_agree_on_random_clouds() -> None:
    if len(METHODS) < 2:
        pytest.skip("the compiled kernel is not built")
    rng = np.random.default_rng(6)
    for backend in BACKENDS:
        points = rng.normal(size=(2000, 3))
        spec = AlphaSpectrum(points, backend=backend)
        q = np.concatenate([rng.normal(size=(5000, 3)) * 1.2, points[:500],
                            (points[spec.edges.vertices[:500, 0]]
                             + points[spec.edges.vertices[:500, 1]]) / 2])
        for alpha in [0.2, 0.5, 2.0]:
            shape = spec.at(alpha)
            np.testing.assert_array_equal(query.contains(shape, q, method="kernel"),
                                          query.contains(shape, q, method="numpy"))
        for method in METHODS:  # a located cell contains its query (closed)
            cell = query.locate(spec, q, method=method)
            found = cell >= 0
            c = spec.points[spec.tetrahedra.vertices[cell[found]]]  # (k, 4, 3)
            for f in range(4):
                r = c.copy()
                r[:, f] = q[found]
                assert (det3(r[:, 1] - r[:, 0], r[:, 2] - r[:, 0], r[:, 3] - r[:, 0])
                        >= -1e-12).all()


@pytest.mark.skipif(not query._has_kernel(), reason="the compiled kernel is not built")
def test_kernel_locate_simplex_and_int32_tables() -> None:
    from alphashape3d_plugins import _kernel

    g = np.ascontiguousarray(np.indices((3, 3, 3)).reshape(3, -1).T.astype(float))
    t = _kernel.spectrum(g)
    tv, tn = t["tetra_vertices"], t["tetra_neighbors"]
    q = np.array([[1.0, 1.0, 1.0], [0.5, 0.0, 0.0], [0.5, 0.5, 0.0], [5.0, 5.0, 5.0]])
    cell, kind, li, lj = _kernel.locate_simplex(g, tv, tn, q)
    assert kind.tolist()[0] == 0 and kind.tolist()[3] == 4 and cell[3] == -1
    assert g[tv[cell[0], li[0]]].tolist() == [1.0, 1.0, 1.0]
    assert kind[1] == 1 and sorted(g[tv[cell[1], [li[1], lj[1]]]].tolist()) == [
        [0.0, 0.0, 0.0], [1.0, 0.0, 0.0]]
    assert kind[2] in (1, 2)  # a face diagonal may be an edge of the triangulation
    c32 = _kernel.locate(g, tv.astype(np.int32), tn.astype(np.int32), q)
    np.testing.assert_array_equal(c32 >= 0, cell >= 0)
    inside = np.ones(len(tv), dtype=bool)
    assert _kernel.contains(g, tv.astype(np.int32), tn.astype(np.int32), inside, q).tolist() == [
        True, True, True, False]
    with pytest.raises(ValueError, match="finite"):
        _kernel.contains(g, tv, tn, inside, np.array([[np.nan, 0, 0]]))
    with pytest.raises(ValueError, match="cell_inside"):
        _kernel.contains(g, tv, tn, inside[:-1].copy(), q)
