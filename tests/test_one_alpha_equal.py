"""Issue 14 (mesh and measures at one alpha): the faster code gives the old results, bit for bit.

The old modules are kept verbatim in ``tests/_baseline`` (commit 0c7f060). Each cloud is
triangulated twice (the measures cache per spectrum, so old and new must not share one) on
both backends; meshes are compared array by array (faces, vertex order, classes, alphas,
components), measures value by value, and the manifold and volume invariants are checked on
the new meshes. The compiled union-find and its scipy fallback are compared as well.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from alphashape3d_plugins import AlphaSpectrum, delaunay, manifold, measures
from alphashape3d_plugins.mesh import mesh_topology

from ._baseline import boundary as old_boundary
from ._baseline import delaunay as old_delaunay
from ._baseline import manifold as old_manifold
from ._baseline import measures as old_measures
from ._baseline import mesh as old_mesh
from .conftest import BACKENDS
from .helpers import fibonacci_sphere


def _two_blobs(n: int) -> np.ndarray:
    """Two clusters that touch: many pinched vertices and crowded edges at small alphas."""
    rng = np.random.default_rng(3)
    a = rng.normal(size=(n // 2, 3)) * 0.3
    b = rng.normal(size=(n - n // 2, 3)) * 0.3 + np.array([0.9, 0.0, 0.0])
    return np.r_[a, b]


def _grid(k: int) -> np.ndarray:
    """A regular grid: cospherical everywhere (flat cells for qhull's tie-break)."""
    g = np.arange(k, dtype=float)
    return np.stack(np.meshgrid(g, g, g, indexing="ij"), axis=-1).reshape(-1, 3)


CLOUDS = {
    "cube": lambda: np.random.default_rng(0).random((2500, 3)),
    "sphere": lambda: fibonacci_sphere(1500) + 1e-3 * np.random.default_rng(1).random((1500, 3)),
    "blobs": lambda: _two_blobs(2000),
    "grid": lambda: _grid(7),
    # repeated rows: unique ids are not input rows (the mapped-table path of the measures)
    "dups": lambda: np.random.default_rng(4).random((1500, 3))[
        np.random.default_rng(5).integers(0, 1500, 1900)],
}
QUANTILES = (0.15, 0.4, 0.6, 0.85)


def _pair(kind: str, backend: str) -> tuple[AlphaSpectrum, AlphaSpectrum, list[float]]:
    pts = CLOUDS[kind]()
    new, old = AlphaSpectrum(pts, backend=backend), AlphaSpectrum(pts, backend=backend)
    rho = new.tetrahedra.rho[np.isfinite(new.tetrahedra.rho)]
    alphas = sorted({float(np.quantile(rho, q)) for q in QUANTILES})
    return new, old, alphas


FIELDS = ("vertices", "faces", "vertex_ids", "face_class", "face_alpha", "face_component",
          "vertex_component")


@pytest.mark.parametrize("kind", sorted(CLOUDS))
@pytest.mark.parametrize("backend", BACKENDS)
def test_meshes_equal_old(kind: str, backend: str) -> None:
    new, old, alphas = _pair(kind, backend)
    for alpha in alphas:
        for mode in ("regularized", "general"):
            for mf in (True, False):
                a = new.at(alpha).mesh(mode=mode, manifold=mf)
                b = old_boundary.boundary_mesh(old.at(alpha), mode=mode, manifold=mf)
                for name in FIELDS:
                    np.testing.assert_array_equal(getattr(a, name), getattr(b, name),
                                                  err_msg=f"{name} at {alpha} {mode} {mf}")
                assert a.topology == old_mesh.mesh_topology(b.faces, b.n_vertices)
                # faces as sets and orientation: the same rows, so the same set and the
                # same cyclic order; the invariants on the manifold regular mesh:
                if mode == "regularized" and mf and a.n_faces:
                    assert a.is_watertight and a.is_manifold and a.is_winding_consistent, kind
                    shape = new.at(alpha)
                    assert a.volume == pytest.approx(shape.volume, rel=1e-9, abs=1e-12)


@pytest.mark.parametrize("kind", ["cube", "blobs", "grid", "dups"])
@pytest.mark.parametrize("backend", BACKENDS)
def test_measures_equal_old(kind: str, backend: str) -> None:
    new, old, alphas = _pair(kind, backend)
    for alpha in alphas:
        s, t = new.at(alpha), old.at(alpha)
        np.testing.assert_array_equal(measures.components(s), old_measures.components(t))
        assert measures.betti(s) == old_measures.betti(t)
        assert measures.euler_characteristic(s) == old_measures.euler_characteristic(t)
        c1, l1 = measures.solid_components(s)
        c2, l2 = old_measures.solid_components(t)
        assert c1 == c2
        np.testing.assert_array_equal(l1, l2)
        assert measures.triangle_area(s, 2) == old_measures.triangle_area(t, 2)
        n1, m1 = measures.surface_normals(s)
        n2, m2 = old_measures.surface_normals(t)
        np.testing.assert_array_equal(n1, n2)
        np.testing.assert_array_equal(m1, m2)
    assert measures.optimal_alpha(new) == old_measures.optimal_alpha(old)
    grid = np.linspace(min(alphas) / 2, max(alphas) * 2, 25)
    np.testing.assert_array_equal(measures.betti_curve(new, grid),
                                  old_measures.betti_curve(old, grid))
    np.testing.assert_array_equal(measures.components_curve(new, grid),
                                  old_measures.components_curve(old, grid))


def test_fallback_without_kernel_equal(monkeypatch: pytest.MonkeyPatch) -> None:
    """Without the compiled union-find (scipy.sparse and pointer doubling): the same meshes."""
    new, old, alphas = _pair("blobs", "scipy")
    monkeypatch.setattr(delaunay, "_kernel_graph", lambda: None)
    for alpha in alphas:
        a = new.at(alpha).mesh()
        b = old_boundary.boundary_mesh(old.at(alpha))
        for name in FIELDS:
            np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
        np.testing.assert_array_equal(new.at(alpha).components, old.at(alpha).components)
    grid = np.linspace(min(alphas) / 2, max(alphas) * 2, 12)
    np.testing.assert_array_equal(measures.betti_curve(new, grid),
                                  old_measures.betti_curve(old, grid))
    assert measures.optimal_alpha(new) == old_measures.optimal_alpha(old)


@pytest.mark.skipif(delaunay._kernel_graph() is None, reason="kernel without label_components")
@pytest.mark.parametrize("dtype", [np.int32, np.int64])
def test_label_components_kernel_is_scipy(monkeypatch: pytest.MonkeyPatch, dtype: type) -> None:
    rng = np.random.default_rng(7)
    n = 5000
    a = rng.integers(0, n, 4000).astype(dtype)
    b = rng.integers(0, n, 4000).astype(dtype)
    got = delaunay.label_components(n, a, b, roots=True)
    kernel = delaunay._kernel_graph()
    monkeypatch.setattr(delaunay, "_kernel_graph", lambda: None)
    want = delaunay.label_components(n, a, b, roots=True)
    assert got[0] == want[0]
    np.testing.assert_array_equal(got[1], want[1])
    np.testing.assert_array_equal(got[2], want[2])
    assert got[1].dtype == np.int32
    # empty graph, no links
    c, lab, _ = delaunay.label_components(3, a[:0], b[:0])
    assert c == 3 and list(lab) == [0, 1, 2]
    with pytest.raises(ValueError):
        kernel.label_components(3, np.array([0, 5]), np.array([1, 2]))



@pytest.mark.skipif(delaunay._kernel_graph() is None
                    or not hasattr(delaunay._kernel_graph(), "label_complex"),
                    reason="kernel without label_complex")
@pytest.mark.parametrize("dtype", [np.int32, np.int64])
@pytest.mark.parametrize("complement", [False, True])
def test_label_complex_is_masked_union_find(dtype: type, complement: bool) -> None:
    """The kernel's one-pass labels of the complex's links = the mask of tables.py's rule and
    the union-find on the masked links, at alphas between, below, above and exactly at the
    interval ends; -1 ends are the last node."""
    rng = np.random.default_rng(19)
    n, m = 3000, 5000
    ends = rng.integers(0, n - 1, (m, 2)).astype(dtype)
    ends[rng.random(m) < 0.1, 1] = -1
    rho = rng.integers(0, 20, m) / 4.0  # ties with the alphas below
    mu = rho + rng.integers(0, 8, m) / 4.0
    attached = rng.random(m) < 0.3
    for alpha in (0.1, 1.0, 2.25, 4.0, 100.0):
        got = delaunay.label_complex(n, ends, rho, mu, attached, alpha, complement=complement)
        keep = (mu < alpha) | ((rho < alpha) & ~attached)
        if complement:
            keep = ~keep
        a, b = (np.where(c == -1, n - 1, c) for c in (ends[keep, 0], ends[keep, 1]))
        want = delaunay.label_components(n, a, b)
        assert got is not None and got[0] == want[0]
        np.testing.assert_array_equal(got[1], want[1])
    bad = ends.copy()
    bad[3, 0] = -2
    with pytest.raises(ValueError):
        delaunay.label_complex(n, bad, rho, mu, np.zeros(m, dtype=bool), 100.0)

@pytest.mark.parametrize("descending", [False, True])
def test_spanning_forest_kernel_is_scipy(monkeypatch: pytest.MonkeyPatch,
                                         descending: bool) -> None:
    """Kruskal in the kernel and scipy's minimum_spanning_tree: the same sorted weights and
    the same components below every weight (ties, infinities and zeros included)."""
    rng = np.random.default_rng(11)
    n = 400
    pairs = np.unique(np.sort(rng.integers(0, n, (1500, 2)), axis=1), axis=0)
    pairs = pairs[pairs[:, 0] != pairs[:, 1]]
    w = rng.integers(0, 50, len(pairs)).astype(float)  # many ties, zeros
    w[::37] = np.inf
    got = measures._spanning_forest(n, pairs, w, descending=descending)
    monkeypatch.setattr(delaunay, "_kernel_graph", lambda: None)
    want = measures._spanning_forest(n, pairs, w, descending=descending)
    np.testing.assert_array_equal(got[0], want[0])
    for cut in np.unique(w):
        # a minimum forest spans the links below each weight, a maximum one those above
        k1 = int(np.searchsorted(got[0], cut))
        k2 = int(np.searchsorted(want[0], cut))
        s1 = slice(k1, None) if descending else slice(0, k1)
        s2 = slice(k2, None) if descending else slice(0, k2)
        np.testing.assert_array_equal(delaunay.label_components(n, got[1][s1], got[2][s1])[1],
                                      delaunay.label_components(n, want[1][s2],
                                                                want[2][s2])[1])


def _kruskal(n: int, a: np.ndarray, b: np.ndarray, order: np.ndarray) -> np.ndarray:
    """The oracle: Kruskal written out (union-find with path halving) over the links in the
    given order; the indices of the links it takes, in the order taken."""
    parent = list(range(n))

    def find(x: int) -> int:
        while parent[x] != x:
            parent[x] = parent[parent[x]]
            x = parent[x]
        return x

    taken = []
    for i in order.tolist():
        x, y = find(int(a[i])), find(int(b[i]))
        if x != y:
            parent[x] = y
            taken.append(i)
    return np.array(taken, dtype=np.int64)


@pytest.mark.skipif(delaunay._kernel_graph() is None
                    or not hasattr(delaunay._kernel_graph(), "weighted_forest"),
                    reason="kernel without weighted_forest")
@pytest.mark.parametrize("seed", [0, 1, 2])
@pytest.mark.parametrize("descending", [False, True])
@pytest.mark.parametrize("dtype", [np.int32, np.int64])
def test_weighted_forest_is_kruskal(seed: int, descending: bool, dtype: type) -> None:
    """The kernel's forest of a multigraph (parallel links, -1 ends = the last node, ties,
    zeros, infinities) = Kruskal over numpy's stable argsort: the same links in the same
    order, so the same sorted weights as scipy's forest of the pruned simple graph."""
    rng = np.random.default_rng(seed)
    n = 300
    ends = rng.integers(0, n - 1, (2000, 2)).astype(dtype)
    ends[rng.random(len(ends)) < 0.15, 1] = -1
    ends = np.r_[ends, ends[:200]]  # parallel links
    w = rng.integers(0, 40, len(ends)).astype(float)
    w[::29] = np.inf
    got = delaunay.weighted_forest(n, ends, w, descending=descending)
    assert got is not None
    a = np.where(ends[:, 0] == -1, n - 1, ends[:, 0])
    b = np.where(ends[:, 1] == -1, n - 1, ends[:, 1])
    order = np.argsort(-w if descending else w, kind="stable")
    sel = _kruskal(n, a, b, order)
    np.testing.assert_array_equal(got[0], w[sel])
    np.testing.assert_array_equal(got[1], a[sel])
    np.testing.assert_array_equal(got[2], b[sel])
    # against scipy on the simple graph: the best of each set of parallel links
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    simple = (lo != hi)
    srt = np.lexsort((w if descending else -w, hi, lo))
    srt = srt[simple[srt]]
    last = np.r_[(lo[srt][1:] != lo[srt][:-1]) | (hi[srt][1:] != hi[srt][:-1]), True]
    pick = srt[last]
    want = measures._spanning_forest(n, np.column_stack((lo[pick], hi[pick])), w[pick],
                                     descending=descending)
    np.testing.assert_array_equal(np.sort(got[0]), want[0])
    with pytest.raises(ValueError):
        delaunay.weighted_forest(n, np.array([[0, n]], dtype=dtype), np.ones(1))


@pytest.mark.skipif(delaunay._kernel_graph() is None
                    or not hasattr(delaunay._kernel_graph(), "solid_forest"),
                    reason="kernel without solid_forest")
@pytest.mark.parametrize("cloud", ["blobs", "grid"])
def test_solid_forest_and_min_per_node_are_numpy(monkeypatch: pytest.MonkeyPatch,
                                                  cloud: str) -> None:
    """optimal_alpha's two kernel passes (the contracted solid forest, the smallest radius
    per vertex) = their numpy fallbacks, on real tables at several floors (none, some and all
    links contracted) and for several component counts."""
    new, _, _ = _pair(cloud, "cgal")
    rho, tt = new.tetrahedra.rho, new.triangles.tetrahedra
    tets = new.tetrahedra.vertices
    n = int(tets.max()) + 1
    got_min = delaunay.min_per_node(n, tets, rho)
    floors = [float(rho.min()) / 2, float(np.median(rho)), float(rho.max()) * 2]
    got = [measures._solid_above(new, f) for f in floors]
    got_opt = [measures.optimal_alpha(new, k) for k in (1, 2, 5)]
    with pytest.raises(ValueError):
        delaunay.solid_forest(3, np.array([[0, 5]]), np.zeros(3), 0.0)
    with pytest.raises(ValueError):
        delaunay.min_per_node(3, np.array([[0, 3]]), np.array([1.5]))
    monkeypatch.setattr(delaunay, "_kernel_graph", lambda: None)
    np.testing.assert_array_equal(got_min, delaunay.min_per_node(n, tets, rho))
    for f, g in zip(floors, got, strict=True):
        want = measures._solid_above(new, f)
        assert g[:2] == want[:2]
        np.testing.assert_array_equal(g[2], want[2])
    new.__dict__.pop("_measure_cache", None)
    assert got_opt == [measures.optimal_alpha(new, k) for k in (1, 2, 5)]
    assert delaunay.min_per_node(3, np.array([[0, 2]]), np.array([1.5]))[1] == np.inf
    assert tt.shape[1] == 2


@given(data=st.data(), m=st.integers(0, 60))
@settings(max_examples=100, deadline=None)
def test_classify_faces_kernel_is_numpy(data: st.DataObject, m: int) -> None:
    """The kernel's one-pass states = tables.classify_faces, alpha at and between the
    interval ends (ties are where the strict and non-strict comparisons differ)."""
    from alphashape3d_plugins import tables

    ends = st.sampled_from([0.0, 0.5, 1.0, 1.5, 2.0, np.inf])
    rho = np.array(data.draw(st.lists(ends, min_size=m, max_size=m)), dtype=float)
    rho[~np.isfinite(rho)] = 2.0
    mu = rho + np.array(data.draw(st.lists(ends, min_size=m, max_size=m)), dtype=float)
    Mu = mu + np.array(data.draw(st.lists(ends, min_size=m, max_size=m)), dtype=float)
    flags = st.lists(st.booleans(), min_size=m, max_size=m)
    on_hull, attached = (np.array(data.draw(flags), dtype=bool) for _ in range(2))
    for alpha in (0.25, 0.5, 1.0, 2.0, 3.5, 10.0):
        want = tables.classify_faces(on_hull, attached, rho, mu, Mu, alpha)
        got = delaunay.classify_faces(on_hull, attached, rho, mu, Mu, alpha)
        assert got.dtype == np.uint8
        np.testing.assert_array_equal(got, want)

def test_edge_order_is_stable_argsort(monkeypatch: pytest.MonkeyPatch) -> None:
    rng = np.random.default_rng(13)
    faces = rng.integers(0, 60, (2000, 3))
    src, dst = faces.ravel(), faces[:, [1, 2, 0]].ravel()
    key = np.minimum(src, dst) * 60 + np.maximum(src, dst)
    np.testing.assert_array_equal(delaunay.edge_order(src, dst, 60),
                                  np.argsort(key, kind="stable"))
    monkeypatch.setattr(delaunay, "_kernel_graph", lambda: None)
    np.testing.assert_array_equal(delaunay.edge_order(src, dst, 60),
                                  np.argsort(key, kind="stable"))



_SPECIAL = st.sampled_from([0.0, -0.0, np.inf, -np.inf, np.nan, -np.nan, 1.0, -1.0, 5e-324,
                            np.finfo(float).max, 0.1])


@pytest.mark.skipif(delaunay._kernel_graph() is None
                    or not hasattr(delaunay._kernel_graph(), "argsort_weights"),
                    reason="kernel without argsort_weights")
@given(w=st.lists(st.one_of(st.floats(allow_nan=True, allow_infinity=True), _SPECIAL),
                  max_size=300),
       descending=st.booleans())
@settings(max_examples=200, deadline=None)
def test_argsort_weights_is_numpy_stable(w: list[float], descending: bool) -> None:
    """The kernel's radix sort = numpy's stable argsort: ties (few distinct values), signed
    zeros, NaNs of either sign, infinities, subnormals."""
    arr = np.array(w, dtype=np.float64)
    want = np.argsort(-arr if descending else arr, kind="stable")
    np.testing.assert_array_equal(delaunay.argsort_weights(arr, descending=descending), want)


@pytest.mark.skipif(delaunay._kernel_graph() is None
                    or not hasattr(delaunay._kernel_graph(), "argsort_weights"),
                    reason="kernel without argsort_weights")
@pytest.mark.parametrize("values", ["random", "ties", "narrow"])
def test_argsort_weights_large_is_numpy_stable(monkeypatch: pytest.MonkeyPatch,
                                               values: str) -> None:
    """Past the size where the sort runs in chunks on threads (2**16), with the numpy
    fallback as well."""
    rng = np.random.default_rng(17)
    n = 300_001
    w = {"random": rng.standard_normal(n) * 10.0 ** rng.integers(-300, 300, n),
         "ties": rng.integers(0, 7, n).astype(float),
         "narrow": 0.25 + rng.random(n) * 1e-9}[values]
    for descending in (False, True):
        want = np.argsort(-w if descending else w, kind="stable")
        np.testing.assert_array_equal(delaunay.argsort_weights(w, descending=descending), want)
    monkeypatch.setattr(delaunay, "_kernel_graph", lambda: None)
    np.testing.assert_array_equal(delaunay.argsort_weights(w, descending=True),
                                  np.argsort(-w, kind="stable"))

def test_fan_labels_union_find_is_pointer_doubling() -> None:
    """Orbits by union-find (a permutation) = the old pointer doubling, full and partial."""
    rng = np.random.default_rng(5)
    nf = 300
    faces = rng.integers(0, 50, (nf, 3))
    h = rng.permutation(3 * nf)
    twin = np.empty(3 * nf, dtype=np.int64)
    twin[h[0::2]], twin[h[1::2]] = h[1::2], h[0::2]  # an involution
    np.testing.assert_array_equal(manifold.fan_labels(faces, twin),
                                  old_manifold.fan_labels(faces, twin))
    lab = manifold.fan_labels(faces, twin)
    corners = np.flatnonzero(np.isin(lab, lab[:40]))  # whole orbits: a closed set
    twin2 = twin.copy()
    np.testing.assert_array_equal(manifold.fan_labels(faces, twin2, lab, corners),
                                  old_manifold.fan_labels(faces, twin2, lab, corners))
    broken = twin.copy()
    broken[:10] = 0  # not a permutation: the pointer-doubling path, as before
    np.testing.assert_array_equal(manifold.fan_labels(faces, broken),
                                  old_manifold.fan_labels(faces, broken))


@pytest.mark.parametrize("backend", BACKENDS)
def test_mesh_topology_equal_old(backend: str) -> None:
    spec = AlphaSpectrum(_two_blobs(1500), backend=backend)
    for q in (0.2, 0.5):
        m = spec.at(float(np.quantile(spec.tetrahedra.rho, q))).mesh(manifold=False)
        assert mesh_topology(m.faces, m.n_vertices) == old_mesh.mesh_topology(m.faces,
                                                                            m.n_vertices)


def test_signed_volumes6_bits_unchanged() -> None:
    rng = np.random.default_rng(17)
    pts = rng.random((500, 3)) * 1e3 + 1e6  # far offsets: rounding shows
    tets = rng.integers(0, 500, (4000, 4))
    np.testing.assert_array_equal(delaunay.signed_volumes6(pts, tets),
                                  old_delaunay.signed_volumes6(pts, tets))
