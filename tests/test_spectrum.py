"""The spectrum tables against R alphashape3d 1.3.2, gudhi's exact alpha complex, and invariants."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.spatial import ConvexHull

from alphashape3d_plugins import EXTERIOR, INTERIOR, AlphaSpectrum, State, alpha_shape
from alphashape3d_plugins.rcompat import ashape3d

from .helpers import row_index, states_by_vertices

RHO_RTOL = 1e-7  # R's determinant formulas lose digits (README of the reference)


# ----------------------------------------------------------------------------- R reference
@pytest.fixture(scope="module")
def rspec(rref):  # type: ignore[no-untyped-def]
    return AlphaSpectrum(rref.points, backend="scipy")


@pytest.mark.parametrize("table, k, flags, radii", [
    ("tetra", 4, [], ["rhoT"]),
    ("triang", 3, ["on.ch", "attached"], ["rhoT", "muT", "MuT"]),
    ("edge", 2, ["on.ch", "attached"], ["rhoT", "muT", "MuT"]),
])
def test_tables_match_r(rref, table, k, flags, radii):  # type: ignore[no-untyped-def]
    ours = ashape3d(rref.points, alpha=rref.alphas, backend="scipy")
    cols = rref.meta["columns"][table]
    r = rref[table]
    mine = getattr(ours, table)
    assert ours.columns[table] == cols
    assert len(mine) == len(r)
    idx = row_index(mine[:, :k], r[:, :k])  # rcompat's tables are R's: 1-based
    assert (idx >= 0).all(), "simplex sets differ from R's"
    assert len(np.unique(idx)) == len(idx)
    mine = mine[idx]
    for name in flags + [c for c in cols if c.startswith("fc:")]:
        j = cols.index(name)
        np.testing.assert_array_equal(mine[:, j], r[:, j], err_msg=name)
    for name in radii:
        j = cols.index(name)
        np.testing.assert_allclose(mine[:, j], r[:, j], rtol=RHO_RTOL, err_msg=name)


def test_vertex_table_matches_r(rref):  # type: ignore[no-untyped-def]
    ours = ashape3d(rref.points, alpha=rref.alphas, backend="scipy")
    r = rref["vertex"]
    np.testing.assert_array_equal(ours.vertex[:, 0], r[:, 0])
    np.testing.assert_array_equal(ours.vertex[:, 1], r[:, 1])
    np.testing.assert_allclose(ours.vertex[:, 2:4], r[:, 2:4], rtol=RHO_RTOL)
    np.testing.assert_array_equal(ours.vertex[:, 4:], r[:, 4:])


def test_named_fields_and_readonly(rspec):  # type: ignore[no-untyped-def]
    t = rspec.triangles
    assert t.vertices.shape == (len(t), 3) and t.vertices.dtype == np.int32  # contract: int32
    assert t.tetrahedra.dtype == t.opposite.dtype == rspec.tetrahedra.vertices.dtype == np.int32
    assert (np.diff(t.vertices, axis=1) > 0).all()
    assert t.on_hull.dtype == bool and t.attached.dtype == bool
    assert ((t.tetrahedra[:, 1] < 0) == t.on_hull).all()
    with pytest.raises(ValueError):
        t.rho[0] = 1.0
    with pytest.raises(ValueError):
        rspec.points[0, 0] = 1.0
    # positively oriented cells
    p = rspec.points[rspec.tetrahedra.vertices]
    det = np.einsum("ij,ij->i", np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), p[:, 3] - p[:, 0])
    assert (det > 0).all()
    ca = rspec.critical_alphas
    assert (np.diff(ca) > 0).all() and np.isfinite(ca).all()


def test_ashape3d_reuses_triangulation(rref):  # type: ignore[no-untyped-def]
    a = ashape3d(rref.points, alpha=[0.3], backend="scipy")
    with pytest.warns(UserWarning, match="already been computed"):  # as R warns
        b = ashape3d(a, alpha=[0.5, 0.3])
    assert b.spectrum is a.spectrum
    assert b.columns["triang"][-2:] == ["fc:0.3", "fc:0.5"]
    full = ashape3d(rref.points, alpha=[0.3, 0.5], backend="scipy")
    np.testing.assert_array_equal(b.triang, full.triang)
    assert b.xpert is None


# ----------------------------------------------------------------------------- gudhi oracle
def _clouds() -> dict[str, np.ndarray]:
    rng = np.random.default_rng(7)
    cube = rng.random((1500, 3))
    normal = rng.normal(size=(1200, 3)) * [3.0, 1.0, 0.2]
    clusters = np.vstack([rng.normal(size=(400, 3)) * 0.05 + c
                          for c in ([0, 0, 0], [50, 0, 0], [0, 80, 3])])
    far = rng.random((1000, 3)) * [1.0, 2.0, 0.5] + [1e5, -3e4, 7e4]
    sphere = rng.normal(size=(800, 3))
    sphere /= np.linalg.norm(sphere, axis=1, keepdims=True)
    return {"cube": cube, "anisotropic normal": normal, "clusters far apart": clusters,
            "far from origin": far, "noisy sphere": sphere + rng.normal(size=sphere.shape) * 0.01}


@pytest.mark.parametrize("name", list(_clouds()))
def test_intervals_match_gudhi_exact(name, backend):  # type: ignore[no-untyped-def]
    gudhi = pytest.importorskip("gudhi")
    pts = _clouds()[name]
    spec = AlphaSpectrum(pts, backend=backend)
    st_ = gudhi.AlphaComplex(points=pts, precision="exact").create_simplex_tree()
    by_dim: dict[int, tuple[list, list]] = {1: ([], []), 2: ([], []), 3: ([], [])}
    for simplex, filt in st_.get_simplices():
        if len(simplex) > 1:
            by_dim[len(simplex) - 1][0].append(simplex)
            by_dim[len(simplex) - 1][1].append(filt)
    tables = {1: spec.edges, 2: spec.triangles, 3: spec.tetrahedra}
    for dim, (simp, filt) in by_dim.items():
        table = tables[dim]
        assert len(simp) == len(table), f"dimension {dim}: {len(simp)} vs {len(table)}"
        idx = row_index(table.vertices, np.array(simp))
        assert (idx >= 0).all()
        ours = table.low[idx] ** 2
        rel = np.abs(ours - np.array(filt)) / np.array(filt)
        assert np.quantile(rel, 0.999) <= 1e-11, (dim, np.quantile(rel, 0.999))
        assert rel.max() <= 1e-6, (dim, rel.max())


# ----------------------------------------------------------------------------- invariants
def _cloud(seed: int, n: int, kind: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    if kind == 0:
        return rng.random((n, 3))
    if kind == 1:
        return rng.normal(size=(n, 3)) * [1.0, 0.3, 2.0]
    pts = rng.normal(size=(n, 3))
    return pts / np.linalg.norm(pts, axis=1, keepdims=True) * (1 + 0.2 * rng.random((n, 1)))


clouds = st.builds(_cloud, st.integers(0, 10_000), st.integers(20, 300), st.integers(0, 2))


def _safe_alphas(spec: AlphaSpectrum, k: int, rng: np.random.Generator) -> np.ndarray:
    """Alphas midway (geometrically) between well-separated consecutive critical values."""
    ca = spec.critical_alphas
    mids = np.sqrt(ca[1:] * ca[:-1])
    ok = (ca[1:] / ca[:-1] - 1) > 1e-6
    return np.sort(rng.choice(mids[ok], size=min(k, ok.sum()), replace=False))


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(pts=clouds)
def test_states_nondecreasing_in_alpha(pts):  # type: ignore[no-untyped-def]
    spec = AlphaSpectrum(pts, backend="scipy")
    alphas = np.r_[spec.critical_alphas[::7], spec.critical_alphas[-1] * 2]
    for table in ("tetrahedra", "triangles", "edges", "vertices"):
        states = np.stack([getattr(spec.at(a), table).state for a in alphas])
        assert (np.diff(states.astype(int), axis=0) >= 0).all(), table


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(pts=clouds)
def test_convex_hull_at_large_alpha(pts):  # type: ignore[no-untyped-def]
    spec = AlphaSpectrum(pts, backend="scipy")
    shape = spec.at(spec.critical_alphas[-1] * 1.01)
    assert shape.volume == pytest.approx(ConvexHull(pts).volume, rel=1e-9)
    assert (shape.tetrahedra.state == INTERIOR).all()
    assert shape.betti == (1, 0, 0)
    hull = spec.triangles.on_hull
    assert (shape.triangles.state[hull] == State.REGULAR).all()
    assert (shape.triangles.state[~hull] == INTERIOR).all()


@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(pts=clouds, seed=st.integers(0, 1000), scale=st.sampled_from([1e-3, 1.0, 7.5, 1e4]))
def test_rigid_motion_and_scaling_invariance(pts, seed, scale):  # type: ignore[no-untyped-def]
    rng = np.random.default_rng(seed)
    q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    moved = scale * (pts @ q.T) + rng.normal(size=3) * 10
    a = AlphaSpectrum(pts, backend="scipy")
    b = AlphaSpectrum(moved, backend="scipy")
    for alpha in _safe_alphas(a, 4, rng):
        assert states_by_vertices(a, alpha) == states_by_vertices(b, alpha * scale)


def test_backends_identical_on_general_position():  # type: ignore[no-untyped-def]
    from alphashape3d_plugins.backends import kernel_available

    if not kernel_available():
        pytest.skip("compiled kernel not built")
    for seed in range(6):
        pts = _cloud(seed, 2000, seed % 3)
        a = AlphaSpectrum(pts, backend="scipy")
        b = AlphaSpectrum(pts, backend="cgal")
        for name in ("tetrahedra", "triangles", "edges"):
            ta, tb = getattr(a, name), getattr(b, name)
            assert len(ta) == len(tb), name
            idx = row_index(tb.vertices, ta.vertices)
            assert (idx >= 0).all()
            if name == "tetrahedra":  # the backends' volume columns (no numpy pass for cgal)
                np.testing.assert_allclose(a.tetra_volumes, b.tetra_volumes[idx], rtol=1e-9,
                                           atol=1e-16, err_msg="tetra_volumes")
            for field in ta.as_dict():
                if field in ("vertices", "neighbors", "tetrahedra", "opposite"):
                    continue
                x, y = getattr(ta, field), getattr(tb, field)[idx]
                if x.dtype == bool:
                    np.testing.assert_array_equal(x, y, err_msg=f"{name}.{field}")
                else:
                    np.testing.assert_allclose(x, y, rtol=1e-12, err_msg=f"{name}.{field}")
        np.testing.assert_array_equal(a.vertices.on_hull, b.vertices.on_hull)
        np.testing.assert_allclose(a.vertices.mu, b.vertices.mu, rtol=1e-12)
        np.testing.assert_allclose(a.vertices.Mu, b.vertices.Mu, rtol=1e-12)


# ----------------------------------------------------------------------------- degenerate input
@pytest.mark.parametrize("k", [2, 4, 10])
def test_integer_grid_exact(k, backend):  # type: ignore[no-untyped-def]
    g = np.stack(np.meshgrid(*[np.arange(float(k))] * 3, indexing="ij"), -1).reshape(-1, 3)
    spec = AlphaSpectrum(g, backend=backend)
    assert len(spec.tetrahedra) == 6 * (k - 1) ** 3
    np.testing.assert_allclose(spec.tetrahedra.rho, np.sqrt(3) / 2, rtol=1e-12)
    for table in (spec.tetrahedra, spec.triangles, spec.edges, spec.vertices):
        for name, arr in table.as_dict().items():
            assert np.isfinite(arr).all(), name
    below, above = spec.at(np.sqrt(3) / 2 * (1 - 1e-9)), spec.at(np.sqrt(3) / 2 * (1 + 1e-9))
    assert below.volume == 0.0
    assert above.volume == pytest.approx((k - 1) ** 3, rel=1e-12)
    assert above.n_components == 1
    mesh = above.mesh()
    assert mesh.n_faces == 12 * (k - 1) ** 2
    assert mesh.is_watertight and mesh.is_manifold
    assert mesh.volume == pytest.approx(above.volume, rel=1e-9)


def test_duplicates_are_merged_and_reported(backend):  # type: ignore[no-untyped-def]
    rng = np.random.default_rng(3)
    pts = rng.random((300, 3))
    dup = np.vstack([pts, pts[:10], np.repeat(pts[:1], 12, axis=0)])
    spec = AlphaSpectrum(dup, backend=backend)
    base = AlphaSpectrum(pts, backend=backend)
    assert len(spec.tetrahedra) == len(base.tetrahedra)
    assert spec.tetrahedra.vertices.max() < 300
    np.testing.assert_array_equal(spec.vertices.twin[300:310], np.arange(10))
    np.testing.assert_array_equal(spec.vertices.twin[310:], 0)
    np.testing.assert_array_equal(spec.vertices.mu[300:310], spec.vertices.mu[:10])
    s = spec.at(0.2)
    np.testing.assert_array_equal(s.components[300:310], s.components[:10])
    assert s.volume == base.at(0.2).volume


@pytest.mark.parametrize("bad, message", [
    (np.zeros((3, 3)), "at least 4"),
    (np.zeros((10, 2)), "shape"),
    (np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [np.nan, 0, 1]]), "NaN"),
    (np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [np.inf, 0, 1]]), "NaN or infinite"),
    (np.c_[np.random.default_rng(0).random((50, 2)), np.zeros(50)], "coplanar"),
    (np.outer(np.arange(20.0), [1, 2, 3]), "collinear"),
    (np.repeat([[1.0, 2.0, 3.0]], 8, axis=0), "distinct"),
    ([[1, 2, 3], [4, 5]], "array"),
    (np.array([["a", "b", "c"]] * 5), "numeric"),
])
def test_bad_input_raises_value_error(bad, message):  # type: ignore[no-untyped-def]
    with pytest.raises(ValueError, match=message):
        AlphaSpectrum(bad, backend="scipy")


@pytest.mark.parametrize("alpha", [0, -1.0, np.inf, np.nan, "x", None])
def test_bad_alpha_raises_value_error(alpha):  # type: ignore[no-untyped-def]
    spec = AlphaSpectrum(np.random.default_rng(0).random((20, 3)), backend="scipy")
    with pytest.raises(ValueError, match="alpha"):
        spec.at(alpha)
    with pytest.raises(ValueError, match="alpha"):
        spec.volume([0.1, alpha])


def test_unknown_backend():  # type: ignore[no-untyped-def]
    with pytest.raises(ValueError, match="backend"):
        alpha_shape(np.random.default_rng(0).random((20, 3)), 0.5, backend="qhull")


def test_perturb_is_seeded_and_reproducible():  # type: ignore[no-untyped-def]
    g = np.stack(np.meshgrid(*[np.arange(4.0)] * 3, indexing="ij"), -1).reshape(-1, 3)
    a = AlphaSpectrum(g, backend="scipy", perturb=True, seed=5)
    b = AlphaSpectrum(g, backend="scipy", perturb=True, seed=5)
    assert a.points_perturbed is not None
    np.testing.assert_array_equal(a.points_perturbed, b.points_perturbed)
    assert np.abs(a.points_perturbed - g).max() < 1e-6
    np.testing.assert_array_equal(a.tetrahedra.rho, b.tetrahedra.rho)
    rng = np.random.default_rng(0)
    general = AlphaSpectrum(rng.random((50, 3)), perturb=True, backend="scipy")
    assert general.points_perturbed is None
    assert (a.at(0.5).tetrahedra.state == EXTERIOR).all()


def test_memory_check_refuses_what_cannot_fit(monkeypatch):  # type: ignore[no-untyped-def]
    from alphashape3d_plugins import memory

    pts = np.random.default_rng(0).random((500, 3))
    monkeypatch.setattr(memory, "available_memory", lambda: 1_000_000)
    with pytest.raises(ValueError, match="memory") as info:
        AlphaSpectrum(pts, backend="scipy")
    assert isinstance(info.value, MemoryError)
    assert len(AlphaSpectrum(pts, backend="scipy", memory_check=False).tetrahedra) > 0


def test_callers_array_stays_writable():  # type: ignore[no-untyped-def]
    pts = np.random.default_rng(0).random((100, 3))
    spec = AlphaSpectrum(pts, backend="scipy")
    pts[0, 0] = 5.0  # the caller's array is not frozen, and the spectrum kept its own copy
    assert spec.points[0, 0] != 5.0
    assert not spec.points.flags.writeable


def test_from_tetrahedra_equals_own_triangulation():  # type: ignore[no-untyped-def]
    pts = np.random.default_rng(5).random((400, 3))
    own = AlphaSpectrum(pts, backend="scipy")
    given = AlphaSpectrum.from_tetrahedra(pts, own.tetrahedra.vertices[:, ::-1])
    assert given.backend == "given"
    idx = row_index(given.triangles.vertices, own.triangles.vertices)
    assert (idx >= 0).all()
    np.testing.assert_array_equal(given.triangles.attached[idx], own.triangles.attached)
    np.testing.assert_allclose(given.triangles.low[idx], own.triangles.low, rtol=1e-12)
    for a in (0.05, 0.1, 0.3):
        assert given.at(a).volume == pytest.approx(own.at(a).volume, rel=1e-12, abs=1e-15)
    with pytest.raises(ValueError, match="tetrahedra"):
        AlphaSpectrum.from_tetrahedra(pts, np.zeros((0, 4), dtype=int))
    with pytest.raises(ValueError, match="repeated"):
        AlphaSpectrum.from_tetrahedra(pts, [[0, 0, 1, 2]])


def test_progress_callback_reports_every_step(backend):  # type: ignore[no-untyped-def]
    """issue 16: the Python API takes a progress callback; each step starts and ends."""
    seen: list[tuple[str, float, float | None]] = []
    pts = np.random.default_rng(3).random((300, 3))
    spec = AlphaSpectrum(pts, backend=backend,
                         progress=lambda label, done, total: seen.append((label, done, total)))
    labels = list(dict.fromkeys(label for label, _, _ in seen))
    assert labels[0] == "prepare points" and labels[1].startswith("triangulate 300 points")
    for label in labels:
        mine = [(d, t) for lab, d, t in seen if lab == label]
        assert mine[0][0] == 0 and mine[-1][0] == mine[-1][1]
    quiet = AlphaSpectrum(pts, backend=backend, progress="auto")  # not a terminal: quiet
    assert len(quiet.tetrahedra) == len(spec.tetrahedra)
