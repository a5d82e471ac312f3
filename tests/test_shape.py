"""The shape at one alpha and the spectrum curves: R's measures, gudhi's Betti numbers and the
invariants tying tetrahedra, mesh and topology together."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from alphashape3d_plugins import INTERIOR, REGULAR, SINGULAR, AlphaSpectrum
from alphashape3d_plugins.rcompat import ashape3d, rtorus


@pytest.fixture(scope="module")
def tori(rref):  # type: ignore[no-untyped-def]
    return ashape3d(rref.points, alpha=rref.alphas)


# R's volumes, components, inashape3d and surfaceNormals: tests/test_rcompat.py
def test_betti_of_the_tori(tori):  # type: ignore[no-untyped-def]
    spec = tori.spectrum
    assert spec.at(0.3).betti == (2, 2, 0)
    assert spec.at(0.35).betti == (1, 4, 0)


# ----------------------------------------------------------------------------- mesh invariants
@pytest.mark.parametrize("alpha", [0.15, 0.3, 0.5, 1.0])
def test_manifold_mesh_of_the_tori(tori, alpha):  # type: ignore[no-untyped-def]
    shape = tori.spectrum.at(alpha)
    mesh = shape.mesh()
    assert mesh.is_watertight and mesh.is_manifold and mesh.is_winding_consistent
    assert mesh.volume == pytest.approx(shape.volume, rel=1e-9)
    assert mesh.area == pytest.approx(shape.area, rel=1e-12)
    np.testing.assert_array_equal(mesh.vertices, tori.x[mesh.vertex_ids])  # bit-exact
    assert (mesh.face_class == REGULAR).all()
    raw = shape.mesh(manifold=False)
    assert raw.n_faces == mesh.n_faces and raw.volume == pytest.approx(shape.volume, rel=1e-9)
    # every connected piece of the surface lies in one component of the shape
    n = raw.n_vertices
    ncc, lab = connected_components(coo_matrix(
        (np.ones(3 * raw.n_faces), (np.repeat(raw.faces[:, 0], 3), raw.faces.ravel())),
        shape=(n, n)), directed=False)
    for piece in range(ncc):
        assert len(np.unique(raw.face_component[lab[raw.faces[:, 0]] == piece])) == 1
    if alpha >= 0.3:  # solid parts only, touching nowhere: pieces = components
        assert mesh.topology["connected_components"] == shape.n_components
    # a closed orientable surface: chi = 2 (#components) - 2 genus, genus = b1 of the solid
    b0, b1, b2 = shape.betti
    if b2 == 0 and shape.n_isolated == 0:
        assert mesh.euler_characteristic == 2 * b0 - 2 * b1


def _gudhi_betti(pts: np.ndarray, alphas: np.ndarray) -> list[tuple[int, int, int]]:
    gudhi = pytest.importorskip("gudhi")
    st_ = gudhi.AlphaComplex(points=pts, precision="exact").create_simplex_tree()
    st_.compute_persistence()
    out = []
    for a in alphas:
        b = st_.persistent_betti_numbers(a * a, a * a) + [0, 0, 0]
        out.append((b[0], b[1], b[2]))
    return out


def _safe_alphas(spec: AlphaSpectrum, k: int, seed: int) -> np.ndarray:
    ca = spec.critical_alphas
    mids = np.sqrt(ca[1:] * ca[:-1])
    ok = (ca[1:] / ca[:-1] - 1) > 1e-6
    rng = np.random.default_rng(seed)
    return np.sort(rng.choice(mids[ok], size=min(k, int(ok.sum())), replace=False))


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_betti_match_gudhi(seed):  # type: ignore[no-untyped-def]
    rng = np.random.default_rng(seed)
    pts = [rng.random((600, 3)), rtorus(800, 0.4, 1.5, seed=seed),
           rng.normal(size=(500, 3))][seed]
    spec = AlphaSpectrum(pts)
    alphas = _safe_alphas(spec, 25, seed)
    ours = [tuple(int(x) for x in b) for b in spec.betti(alphas)]
    assert ours == _gudhi_betti(pts, alphas)
    chi = spec.euler_characteristic(alphas)
    b = spec.betti(alphas)
    np.testing.assert_array_equal(chi, b[:, 0] - b[:, 1] + b[:, 2])


def test_hollow_shell_has_a_cavity():  # type: ignore[no-untyped-def]
    rng = np.random.default_rng(4)
    d = rng.normal(size=(6000, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    shell = d * rng.uniform(0.8, 1.0, size=(6000, 1)) ** (1 / 3)  # denser inside than out
    shell = d * np.cbrt(rng.uniform(0.8**3, 1.0, size=(6000, 1)))
    spec = AlphaSpectrum(shell)
    bettis = [spec.at(a).betti for a in (0.2, 0.25, 0.3, 0.35)]
    assert all(b == (1, 0, 1) for b in bettis), bettis
    shape = spec.at(0.25)
    mesh = shape.mesh()
    assert mesh.is_watertight and mesh.topology["connected_components"] == 2  # outer + inner
    assert mesh.volume == pytest.approx(shape.volume, rel=1e-9)
    assert not shape.contains([[0.0, 0.0, 0.0]])[0]
    assert shape.contains([[0.9, 0.0, 0.0]])[0]


clouds = st.builds(lambda seed, n: np.random.default_rng(seed).random((n, 3)),
                   st.integers(0, 10_000), st.integers(30, 400))


@settings(max_examples=20, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(pts=clouds, seed=st.integers(0, 100))
def test_shape_invariants(pts, seed):  # type: ignore[no-untyped-def]
    spec = AlphaSpectrum(pts, backend="scipy")
    for alpha in _safe_alphas(spec, 3, seed):
        shape = spec.at(alpha)
        mesh = shape.mesh()
        assert mesh.is_watertight and mesh.is_manifold
        assert mesh.volume == pytest.approx(shape.volume, rel=1e-9, abs=1e-15)
        b0, b1, b2 = shape.betti
        assert shape.euler_characteristic == b0 - b1 + b2
        assert b0 == shape.n_components + shape.n_isolated
        # the curves agree with the shape at one alpha
        assert spec.volume([alpha])[0] == pytest.approx(shape.volume, rel=1e-12, abs=1e-15)
        assert spec.n_components([alpha])[0] == shape.n_components
        # components = connected components through the complex's edges
        e = shape.edges.vertices[shape.edges.state > 0]
        n = len(pts)
        ncc, lab = connected_components(coo_matrix(
            (np.ones(len(e)), (e[:, 0], e[:, 1])), shape=(n, n)), directed=False)
        c = shape.components
        for comp in range(shape.n_components):
            assert len(np.unique(lab[c == comp])) == 1
        assert sum(shape.volume_by_component()) == pytest.approx(shape.volume, rel=1e-12,
                                                                 abs=1e-15)


def test_contains_agrees_with_tetra_classes():  # type: ignore[no-untyped-def]
    rng = np.random.default_rng(11)
    pts = rng.random((2000, 3))
    spec = AlphaSpectrum(pts)
    shape = spec.at(0.12)
    # random points inside random tetrahedra: the answer is that cell's class
    t = spec.tetrahedra.vertices
    pick = rng.integers(0, len(t), 3000)
    w = rng.dirichlet(np.ones(4), size=3000)
    q = np.einsum("ij,ijk->ik", w, pts[t[pick]])
    np.testing.assert_array_equal(shape.contains(q), shape.tetrahedra.state[pick] == INTERIOR)
    # outside the hull
    far = rng.random((100, 3)) + [2.0, 0.0, 0.0]
    assert not shape.contains(far).any()
    # vertices of interior cells are on the shape
    inside_cell_vertices = t[shape.tetrahedra.state == INTERIOR].ravel()[:500]
    assert shape.contains(pts[inside_cell_vertices]).all()
    assert shape.contains(np.empty((0, 3))).shape == (0,)
    assert spec.at(10.0).contains(pts).all()


# ----------------------------------------------------------------------------- edge cases
def test_alpha_below_every_radius_is_empty():  # type: ignore[no-untyped-def]
    pts = np.random.default_rng(1).random((200, 3))
    spec = AlphaSpectrum(pts)
    shape = spec.at(spec.critical_alphas[0] * 0.5)
    assert shape.volume == 0 and shape.area == 0
    assert (shape.components == -1).all() and shape.n_components == 0
    assert shape.betti == (200, 0, 0)
    mesh = shape.mesh()
    assert mesh.n_faces == 0 and mesh.n_vertices == 0 and mesh.volume == 0
    assert shape.mesh(mode="general").n_faces == 0
    normals, centers = shape.surface_normals()
    assert normals.shape == (0, 3) and centers.shape == (0, 3)
    assert len(shape.volume_by_component()) == 0


def test_sphere_sample_general_mode_is_a_closed_surface():  # type: ignore[no-untyped-def]
    n = 2000
    i = np.arange(n) + 0.5
    phi, theta = np.arccos(1 - 2 * i / n), np.pi * (1 + 5**0.5) * i
    pts = np.c_[np.cos(theta) * np.sin(phi), np.sin(theta) * np.sin(phi), np.cos(phi)]
    spec = AlphaSpectrum(pts)
    shape = spec.at(0.2)
    assert shape.volume == 0.0  # every cell has circumradius 1
    assert shape.mesh().n_faces == 0
    mesh = shape.mesh(mode="general", manifold=False)
    assert (mesh.face_class == SINGULAR).all()
    assert mesh.is_watertight and mesh.is_manifold and mesh.is_winding_consistent
    assert mesh.volume == pytest.approx(4 / 3 * np.pi, rel=5e-3)  # outward, closed
    assert mesh.euler_characteristic == 2
    assert shape.singular_area == pytest.approx(4 * np.pi, rel=5e-3)
    assert shape.betti == (1, 0, 1)


def test_singular_only_shape():  # type: ignore[no-untyped-def]
    # a thin triangle far from a fourth point: at small alpha only edges/triangles are in
    pts = np.array([[0, 0, 0], [1, 0, 0], [0.5, 0.8, 0], [0.5, 0.3, 5.0]])
    spec = AlphaSpectrum(pts)
    shape = spec.at(0.6)
    assert shape.volume == 0
    assert shape.triangles.count(SINGULAR) == 1
    assert shape.mesh(mode="general").n_faces == 1
    assert shape.n_components == 1 and shape.n_isolated == 1
    assert shape.betti == (2, 0, 0)


def test_optimal_alpha_guarantees():  # type: ignore[no-untyped-def]
    x = np.r_[rtorus(1500, 0.5, 2.0, seed=1),
              rtorus(1500, 0.5, 2.0, ct=(2, 0, 0), rotx=np.pi / 3, seed=2)]
    spec = AlphaSpectrum(x)
    for k in (1, 2):
        a = spec.optimal_alpha(n_components=k)
        shape = spec.at(a)
        inside = shape.tetrahedra.state == INTERIOR
        assert np.isin(np.arange(len(x)), shape.tetrahedra.vertices[inside]).all()
        assert shape.n_solid_components <= k
        below = spec.at(np.nextafter(np.nextafter(a, 0), 0))
        ins = below.tetrahedra.state == INTERIOR
        covered = np.isin(np.arange(len(x)), below.tetrahedra.vertices[ins]).all()
        assert not (covered and below.n_solid_components <= k)
    assert spec.optimal_alpha(2) <= spec.optimal_alpha(1)
    a = spec.alpha_enclosing_all()
    assert (spec.at(a).vertices.state > SINGULAR).all()
    assert (spec.at(np.nextafter(np.nextafter(a, 0), 0)).vertices.state == SINGULAR).any()
    with pytest.raises(ValueError):
        spec.optimal_alpha(0)


def test_curves_vectorized_over_alphas(tori):  # type: ignore[no-untyped-def]
    spec = tori.spectrum
    alphas = np.linspace(0.05, 2.0, 100)
    vols = spec.volume(alphas)
    assert (np.diff(vols) >= 0).all()
    for a in alphas[::20]:
        assert spec.volume([a])[0] == pytest.approx(spec.at(a).volume, rel=1e-12, abs=1e-15)
        assert spec.n_components([a])[0] == spec.at(a).n_components
    assert spec.betti(alphas).shape == (100, 3)


def _float32_torus_grid() -> np.ndarray:
    """MeshLab's ``create_torus`` vertices: 24 x 12 points on exactly planar rings, float32."""
    u, v = np.meshgrid(np.arange(24) * 2 * np.pi / 24, np.arange(12) * 2 * np.pi / 12)
    r = 3.0 + np.cos(v)
    pts = np.c_[(r * np.cos(u)).ravel(), (r * np.sin(u)).ravel(), np.sin(v).ravel()]
    return pts.astype(np.float32).astype(np.float64)


@pytest.mark.parametrize("alpha", [0.8, 1.5, 3.0])
def test_torus_grid_mesh_closed_on_exact_backend(alpha):  # type: ignore[no-untyped-def]
    from alphashape3d_plugins.backends import kernel_available

    pts = _float32_torus_grid()
    if kernel_available():
        shape = AlphaSpectrum(pts, backend="cgal").at(alpha)
        mesh = shape.mesh()
        assert mesh.is_watertight and mesh.is_manifold and mesh.is_winding_consistent
        assert mesh.volume == pytest.approx(shape.volume, rel=1e-9, abs=1e-12)
        # the scipy backend's cells may include flat ones here, but its volume is the same
        assert AlphaSpectrum(pts, backend="scipy").at(alpha).volume == pytest.approx(
            shape.volume, rel=1e-9, abs=1e-12)
    else:
        shape = AlphaSpectrum(pts, backend="scipy").at(alpha)
        assert np.isfinite(shape.volume)
