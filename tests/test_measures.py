"""The fast measures against direct computations over the full tables (issue 14).

Every oracle here reads the public tables and the states of the shape at one alpha and does
the obvious thing (a mask over all simplices, one connected-components pass over the whole
masked graph); the library's paths (per-alpha passes, per-spectrum sorted arrays and spanning
forests, contraction at the floor of ``optimal_alpha``) must give the same numbers, on both
backends, on random, clustered, degenerate (grid, duplicates) and spherical clouds, at alphas
that are exactly critical values (ties: a simplex enters for ``alpha > entry alpha``), just
off them, tiny and huge.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components, minimum_spanning_tree

from alphashape3d_plugins import AlphaSpectrum, measures
from alphashape3d_plugins.tables import EXTERIOR, INTERIOR, REGULAR, SINGULAR


# ---------------------------------------------------------------------- oracles
def _graph_labels(n: int, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    g = coo_matrix((np.ones(len(a)), (a, b)), shape=(n, n))
    return connected_components(g, directed=False)[1]


def _present(spec: AlphaSpectrum) -> np.ndarray:
    """Input rows that are vertices of the triangulation (first copies of duplicates)."""
    mask = np.zeros(spec.n_points, dtype=bool)
    mask[spec.tetrahedra.vertices.ravel()] = True
    return mask


def oracle_volume(shape) -> float:  # type: ignore[no-untyped-def]
    spec = shape.spectrum
    cells = spec.points[spec.tetrahedra.vertices[shape.tetrahedra.state == INTERIOR]]
    if not len(cells):
        return 0.0
    return float(np.abs(np.linalg.det(cells[:, 1:] - cells[:, :1])).sum() / 6.0)


def oracle_area(shape, state) -> float:  # type: ignore[no-untyped-def]
    spec = shape.spectrum
    p = spec.points[spec.triangles.vertices]
    area = 0.5 * np.linalg.norm(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), axis=1)
    return float(area[shape.triangles.state == state].sum())


def oracle_components(shape) -> np.ndarray:  # type: ignore[no-untyped-def]
    """R's labels: 0 = most input points, ties by first index; -1 = no edge."""
    spec = shape.spectrum
    n = spec.n_points
    e = spec.edges.vertices[shape.edges.state != EXTERIOR]
    lab = _graph_labels(n, e[:, 0], e[:, 1])
    has_edge = np.zeros(n, dtype=bool)
    has_edge[e.ravel()] = True
    twin = spec.vertices.twin
    per_point = np.where(has_edge[twin], lab[twin], -1)
    out = np.full(n, -1)
    groups = [np.flatnonzero(per_point == g) for g in np.unique(per_point[per_point >= 0])]
    groups.sort(key=lambda rows: (-len(rows), rows[0]))
    for k, rows in enumerate(groups):
        out[rows] = k
    return out


def oracle_betti(shape) -> tuple[int, int, int, int]:  # type: ignore[no-untyped-def]
    """(b0, b1, b2, euler) from the states: b0 by the 1-skeleton, b2 by the complement."""
    spec = shape.spectrum
    present = _present(spec)
    e = spec.edges.vertices[shape.edges.state != EXTERIOR]
    lab = _graph_labels(spec.n_points, e[:, 0], e[:, 1])
    b0 = len(np.unique(lab[present]))
    n_tet = len(spec.tetrahedra)
    tt = spec.triangles.tetrahedra[shape.triangles.state == EXTERIOR]
    lab_c = _graph_labels(n_tet + 1, tt[:, 0], np.where(tt[:, 1] >= 0, tt[:, 1], n_tet))
    out_nodes = np.r_[np.flatnonzero(shape.tetrahedra.state == EXTERIOR), n_tet]
    b2 = len(np.unique(lab_c[out_nodes])) - 1
    chi = (int(present.sum()) - int((shape.edges.state != EXTERIOR).sum())
           + int((shape.triangles.state != EXTERIOR).sum())
           - int((shape.tetrahedra.state == INTERIOR).sum()))
    return b0, b0 + b2 - chi, b2, chi


def oracle_optimal_alpha(spec: AlphaSpectrum, k: int) -> float:
    """The definition, through one minimum spanning forest over all cells."""
    rho = spec.tetrahedra.rho
    entry = np.full(spec.n_points, np.inf)
    for j in range(4):
        np.minimum.at(entry, spec.tetrahedra.vertices[:, j], rho)
    floor = entry[_present(spec)].max()
    tt = spec.triangles.tetrahedra
    inner = tt[:, 1] >= 0
    a, b = tt[inner, 0], tt[inner, 1]
    w = np.maximum(rho[a], rho[b])
    order = np.argsort(w, kind="stable")
    rank = np.empty(len(w))
    rank[order] = np.arange(1.0, len(w) + 1.0)
    t = minimum_spanning_tree(coo_matrix((rank, (a, b)), shape=(len(rho),) * 2).tocsr())
    forest = np.sort(w[order[t.data.astype(np.int64) - 1]])
    srt = np.sort(rho)
    cand = np.unique(srt[srt >= floor])
    n_solid = np.searchsorted(srt, cand, side="right") - np.searchsorted(forest, cand, "right")
    ok = np.flatnonzero(n_solid <= k)
    return float(np.nextafter(cand[ok[0]] if len(ok) else cand[-1], np.inf))


# ---------------------------------------------------------------------- clouds
def _grid(m: int) -> np.ndarray:
    return np.stack(np.meshgrid(*[np.arange(float(m))] * 3), -1).reshape(-1, 3)


def _cloud(kind: str, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    if kind == "uniform":
        return rng.random((700, 3))
    if kind == "clustered":
        centres = rng.normal(size=(5, 3)) * 4.0
        return np.repeat(centres, 120, axis=0) + rng.normal(size=(600, 3)) * 0.3
    if kind == "grid":
        return _grid(6)
    if kind == "duplicates":
        g = _grid(5) + 0.01 * rng.random((125, 3))
        return np.r_[g, g[rng.integers(0, 125, 40)]]
    if kind == "sphere":
        p = rng.normal(size=(500, 3))
        return p / np.linalg.norm(p, axis=1, keepdims=True)
    if kind == "shells":  # two nested spheres: cavities at middle alphas
        p = rng.normal(size=(900, 3))
        p /= np.linalg.norm(p, axis=1, keepdims=True)
        return np.r_[p[:600] * 2.0, p[600:] * 0.5]
    raise AssertionError(kind)


KINDS = ["uniform", "clustered", "grid", "duplicates", "sphere", "shells"]


def _test_alphas(spec: AlphaSpectrum, k: int = 9) -> np.ndarray:
    """Critical values exactly (ties), just above and below them, midpoints, tiny, huge."""
    ca = spec.critical_alphas
    pick = ca[np.linspace(0, len(ca) - 1, k).astype(int)]
    return np.unique(np.r_[pick, np.nextafter(pick, np.inf), np.nextafter(pick, 0),
                           np.sqrt(pick[1:] * pick[:-1]), 1e-12 * ca[0], 1e6 * ca[-1]])


def _check_shape(shape) -> None:  # type: ignore[no-untyped-def]
    assert shape.volume == pytest.approx(oracle_volume(shape), rel=1e-12, abs=1e-300)
    # the library computes on centred coordinates: equal to rounding only
    assert shape.area == pytest.approx(oracle_area(shape, REGULAR), rel=1e-12, abs=1e-300)
    assert shape.singular_area == pytest.approx(oracle_area(shape, SINGULAR), rel=1e-12,
                                                abs=1e-300)
    np.testing.assert_array_equal(shape.components, oracle_components(shape))
    b0, b1, b2, chi = oracle_betti(shape)
    assert shape.betti == (b0, b1, b2)
    assert shape.euler_characteristic == chi


# ---------------------------------------------------------------------- tests
@pytest.mark.parametrize("kind", KINDS)
def test_measures_equal_the_direct_computation(kind, backend):  # type: ignore[no-untyped-def]
    spec = AlphaSpectrum(_cloud(kind, 0), backend=backend)
    alphas = _test_alphas(spec)
    for a in alphas:
        _check_shape(spec.at(float(a)))
    # the curves (sorted entry alphas and forests, cached) against each shape
    expected = np.array([oracle_betti(spec.at(float(a))) for a in alphas])
    np.testing.assert_array_equal(spec.betti(alphas), expected[:, :3])
    np.testing.assert_array_equal(spec.euler_characteristic(alphas), expected[:, 3])
    np.testing.assert_array_equal(
        spec.n_components(alphas), [oracle_components(spec.at(float(a))).max() + 1
                                    for a in alphas])
    vols = spec.volume(alphas)
    for a, v in zip(alphas, vols, strict=True):
        assert v == pytest.approx(oracle_volume(spec.at(float(a))), rel=1e-12, abs=1e-300)


@pytest.mark.parametrize("kind", KINDS)
def test_optimal_alpha_equals_the_full_forest(kind, backend):  # type: ignore[no-untyped-def]
    spec = AlphaSpectrum(_cloud(kind, 1), backend=backend)
    for k in (1, 2, 3, 10):
        assert spec.optimal_alpha(k) == oracle_optimal_alpha(spec, k)


@pytest.mark.parametrize("seed", [3, 4])
def test_direct_and_forest_paths_agree(seed, backend):  # type: ignore[no-untyped-def]
    """Few alphas go alpha by alpha; many (or once the forests exist) through the forests."""
    pts = _cloud("shells", seed)
    alphas = _test_alphas(AlphaSpectrum(pts, backend=backend), 20)
    few = AlphaSpectrum(pts, backend=backend)
    direct = np.array([few.betti([a])[0] for a in alphas])
    comps = np.array([few.n_components([a])[0] for a in alphas])
    chi = np.array([few.euler_characteristic([a])[0] for a in alphas])
    assert "msf_vertex" not in few._measure_cache  # never built for single alphas
    many = AlphaSpectrum(pts, backend=backend)
    np.testing.assert_array_equal(many.betti(alphas), direct)
    np.testing.assert_array_equal(many.n_components(alphas), comps)
    np.testing.assert_array_equal(many.euler_characteristic(alphas), chi)
    assert (direct[:, 2] > 0).any()  # the case has cavities
    for a, b in zip(alphas, direct, strict=True):  # single alphas, forests built
        assert many.at(float(a)).betti == tuple(int(x) for x in b)
        # components from the forest's prefix, not from every edge of the complex
        np.testing.assert_array_equal(many.at(float(a)).components,
                                      oracle_components(few.at(float(a))))


def test_empty_and_full_shapes(backend):  # type: ignore[no-untyped-def]
    from scipy.spatial import ConvexHull

    pts = _cloud("uniform", 5)
    spec = AlphaSpectrum(pts, backend=backend)
    empty = spec.at(1e-9)
    assert empty.volume == 0 and empty.area == 0 and empty.singular_area == 0
    assert empty.n_components == 0 and (empty.components == -1).all()
    assert empty.betti == (len(pts), 0, 0) and empty.euler_characteristic == len(pts)
    full = spec.at(1e9)
    assert full.betti == (1, 0, 0) and full.euler_characteristic == 1
    assert full.volume == pytest.approx(ConvexHull(pts).volume, rel=1e-12)
    assert full.area == pytest.approx(ConvexHull(pts).area, rel=1e-12)
    assert full.n_components == 1 and (full.components == 0).all()


def test_measures_of_the_r_reference(rref, backend):  # type: ignore[no-untyped-def]
    spec = AlphaSpectrum(rref.points, backend=backend)
    for a in rref.alphas:
        _check_shape(spec.at(float(a)))
    for k in (1, 2):
        assert spec.optimal_alpha(k) == oracle_optimal_alpha(spec, k)


def test_per_alpha_cache_is_bounded_and_shared(backend):  # type: ignore[no-untyped-def]
    spec = AlphaSpectrum(_cloud("uniform", 6), backend=backend)
    for a in np.linspace(0.05, 0.3, 6):
        shape = spec.at(float(a))
        _ = shape.components, shape.betti
    assert len(spec._measure_cache["at"]) <= 2
    assert "msf_vertex" not in spec._measure_cache


def test_solid_entry_alpha_is_the_smallest_cell_radius(backend):  # type: ignore[no-untyped-def]
    spec = AlphaSpectrum(_cloud("clustered", 7), backend=backend)
    entry = measures.solid_entry_alpha(spec)
    rows = spec._unique_of_input
    for a in _test_alphas(spec, 5):
        shape = spec.at(float(a))
        in_solid = np.zeros(spec.n_points, dtype=bool)
        in_solid[spec.tetrahedra.vertices[shape.tetrahedra.state == INTERIOR].ravel()] = True
        np.testing.assert_array_equal(entry[rows] < a, in_solid[spec.vertices.twin])
