"""The index dtype of the tables (issue 14): int32 where every count fits, int64 beyond.

Two kinds of tests: (1) the int32 and the int64 (``wide_indices``) tables give identical
results for everything downstream, on several clouds and both backends; (2) the keys computed
from indices do not wrap: NumPy 2 (NEP 50) keeps ``int32_array * python_int`` in int32, so a
key like ``a * n + b`` must be widened first (``util.arrays.pair_key`` / ``flat_index``).
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from alphashape3d_plugins import AlphaSpectrum
from alphashape3d_plugins.backends import build_tables, kernel_available
from alphashape3d_plugins.backends.contract import (
    FIELDS,
    INDEX32_MAX_COUNT,
    ContractError,
    SpectrumTables,
    forced_wide,
    index_dtype,
    wide_indices,
)
from alphashape3d_plugins.rcompat import ashape3d, components_ashape3d, inashape3d
from alphashape3d_plugins.util.arrays import as_int64, flat_index, pair_key

from .conftest import BACKENDS

INDEX_FIELDS = [k for k, (kind, _) in FIELDS.items() if kind == "i"]


def _clouds() -> dict[str, np.ndarray]:
    rng = np.random.default_rng(14)
    random = rng.random((700, 3))
    g = np.arange(5.0)
    grid = np.stack(np.meshgrid(g, g, g, indexing="ij"), -1).reshape(-1, 3)  # degenerate
    dup = rng.normal(size=(400, 3))
    dup = np.r_[dup, dup[rng.integers(0, 400, 120)]]  # exact duplicates: mapped tables
    rng.shuffle(dup)
    return {"random": random, "grid": grid, "duplicates": dup}


CLOUDS = _clouds()


# ------------------------------------------------------------------------------ the rule
def test_index_dtype_rule() -> None:
    assert index_dtype(4, 10, 20, 12) is np.int32
    assert index_dtype(INDEX32_MAX_COUNT, 1) is np.int32
    assert index_dtype(INDEX32_MAX_COUNT + 1, 1) is np.int64
    assert index_dtype(10, 2**33) is np.int64
    assert not forced_wide()
    with wide_indices():
        assert forced_wide() and index_dtype(4, 10) is np.int64
        with wide_indices(False):
            assert index_dtype(4, 10) is np.int32
        assert index_dtype(4, 10) is np.int64
    assert index_dtype(4, 10) is np.int32 and not forced_wide()


@pytest.mark.parametrize("backend", BACKENDS)
def test_backends_follow_the_rule(backend: str) -> None:
    pts = CLOUDS["random"]
    narrow, _ = build_tables(pts, backend)
    with wide_indices():
        wide, _ = build_tables(pts, backend)
    for name in INDEX_FIELDS:
        assert getattr(narrow, name).dtype == np.int32, name
        assert getattr(wide, name).dtype == np.int64, name
    # the contract checks the rule: int64 tables of a small cloud are refused outside
    # wide_indices(), int32 ones inside it, and mixed dtypes always
    with pytest.raises(ContractError, match="expected int32"):
        wide.validate(len(pts))
    with wide_indices(), pytest.raises(ContractError, match="expected int64"):
        narrow.validate(len(pts))
    mixed = SpectrumTables(**dict(narrow.as_dict(), edge_vertices=wide.edge_vertices))
    with pytest.raises(ContractError, match="edge_vertices: expected int32"):
        mixed.validate(len(pts))


@pytest.mark.skipif(not kernel_available(), reason="compiled kernel not built")
@pytest.mark.parametrize("name", sorted(CLOUDS))
def test_kernel_wide_is_the_same_table(name: str) -> None:
    from alphashape3d_plugins import _kernel

    pts = np.unique(CLOUDS[name], axis=0)
    a = _kernel.spectrum(pts, parallel=False)
    b = _kernel.spectrum(pts, parallel=False, wide=True)
    assert set(a) == set(b)
    for k in a:
        if k in INDEX_FIELDS:
            assert a[k].dtype == np.int32 and b[k].dtype == np.int64, k
        np.testing.assert_array_equal(a[k], b[k], err_msg=k)


# ------------------------------------------------------- int32 and int64: same results
def _results(spec: AlphaSpectrum, queries: np.ndarray) -> dict[str, object]:
    """Every downstream result that reads the tables, as plain values."""
    out: dict[str, object] = {}
    for t in ("tetrahedra", "triangles", "edges", "vertices"):
        for k, v in getattr(spec, t).as_dict().items():
            out[f"{t}.{k}"] = np.asarray(v)
    crit = spec.critical_alphas
    alphas = np.unique(np.quantile(crit, [0.05, 0.2, 0.4, 0.6, 0.9]))
    curves = np.r_[alphas, crit[-1] * 2]
    out["volume_curve"] = spec.volume(curves)
    out["components_curve"] = spec.n_components(curves)
    out["betti_curve"] = spec.betti(curves)
    out["euler_curve"] = spec.euler_characteristic(curves)
    out["optimal_alpha"] = spec.optimal_alpha()
    out["alpha_enclosing_all"] = spec.alpha_enclosing_all()
    for a in alphas:
        s = spec.at(float(a))
        key = f"{a:.6g}"
        out[f"{key}.volume"] = s.volume
        out[f"{key}.area"] = s.area
        out[f"{key}.components"] = s.components
        out[f"{key}.n_solid_components"] = s.n_solid_components
        out[f"{key}.volume_by_component"] = s.volume_by_component()
        out[f"{key}.betti"] = s.betti
        out[f"{key}.contains"] = s.contains(queries)
        out[f"{key}.normals"] = s.surface_normals()
        out[f"{key}.euler"] = s.euler_characteristic
        out[f"{key}.singular_area"] = s.singular_area
        for mode in ("regularized", "general"):
            for manifold in (True, False):
                m = s.mesh(mode=mode, manifold=manifold)
                for f in ("vertices", "faces", "vertex_ids", "face_class", "face_alpha",
                          "face_component", "vertex_component"):
                    out[f"{key}.mesh.{mode}.{manifold}.{f}"] = np.asarray(getattr(m, f))
    return out


def _r_results(points: np.ndarray, backend: str, queries: np.ndarray) -> dict[str, object]:
    as3d = ashape3d(points, alpha=[0.3, 0.6, 1.2], backend=backend)
    out: dict[str, object] = {t: getattr(as3d, t) for t in ("tetra", "triang", "edge", "vertex")}
    for i in (1, 2, 3):
        out[f"components{i}"] = components_ashape3d(as3d, indexAlpha=i)
        out[f"in{i}"] = inashape3d(as3d, indexAlpha=i, points=queries)
    return out


def _assert_same(a: dict[str, object], b: dict[str, object]) -> None:
    assert a.keys() == b.keys()
    for k in a:
        x, y = a[k], b[k]
        if isinstance(x, tuple) and x and isinstance(x[0], np.ndarray):
            for xi, yi in zip(x, y, strict=True):  # type: ignore[arg-type]
                np.testing.assert_array_equal(xi, yi, err_msg=k)
        else:
            np.testing.assert_array_equal(np.asarray(x), np.asarray(y), err_msg=k)


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("name", sorted(CLOUDS))
def test_int32_and_int64_tables_give_the_same_results(name: str, backend: str) -> None:
    pts = CLOUDS[name]
    rng = np.random.default_rng(1)
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    queries = np.r_[rng.uniform(lo, hi, (300, 3)), pts[:50]]  # vertices: on the boundary
    narrow = AlphaSpectrum(pts, backend=backend)  # type: ignore[arg-type]
    with wide_indices():
        wide = AlphaSpectrum(pts, backend=backend)  # type: ignore[arg-type]
        r_wide = _r_results(pts, backend, queries)
    assert narrow.tetrahedra.vertices.dtype == np.int32
    assert wide.tetrahedra.vertices.dtype == np.int64
    for t in ("tetrahedra", "triangles", "edges"):
        for k, v in getattr(narrow, t).as_dict().items():
            if v.dtype.kind == "i":  # every index column of the public tables: one dtype
                assert v.dtype == np.int32 and getattr(wide, t).as_dict()[k].dtype == np.int64
    assert narrow.vertices.twin.dtype == np.int32
    _assert_same(_results(narrow, queries), _results(wide, queries))
    _assert_same(_r_results(pts, backend, queries), r_wide)


@pytest.mark.parametrize("backend", BACKENDS)
def test_public_dtypes(backend: str) -> None:
    """What users get: int32 table indices; meshes and per-point labels int64."""
    spec = AlphaSpectrum(CLOUDS["duplicates"], backend=backend)  # type: ignore[arg-type]
    s = spec.at(float(np.median(spec.critical_alphas)))
    assert spec.triangles.vertices.dtype == s.triangles.vertices.dtype == np.int32
    m = s.mesh()
    assert m.faces.dtype == np.int64 and m.vertex_ids is not None
    assert m.vertex_ids.dtype == np.int64
    assert s.components.dtype == np.int64


def test_from_tetrahedra_follows_the_rule() -> None:
    from scipy.spatial import Delaunay

    pts = CLOUDS["random"]
    cells = Delaunay(pts).simplices  # int32 from qhull
    given = AlphaSpectrum.from_tetrahedra(pts, cells.astype(np.int64))
    ref = AlphaSpectrum(pts, backend="scipy")
    assert given.tetrahedra.vertices.dtype == np.int32
    np.testing.assert_array_equal(given.at(0.2).mesh().faces.shape[1], 3)
    assert given.at(0.2).volume == pytest.approx(ref.at(0.2).volume, rel=1e-12)


# ------------------------------------------------------------------ keys do not wrap
_NEAR = st.integers(min_value=2**31 - 2**20, max_value=2**31 - 1)


def test_nep50_wraps_without_the_helpers() -> None:
    """The hazard the helpers exist for (if NumPy ever changes this, the test says so)."""
    a = np.array([2**30], dtype=np.int32)
    with np.errstate(over="ignore"):
        assert (a * 4).dtype == np.int32 and int((a * 4)[0]) != 2**32
    assert int(flat_index(a, np.array([3], np.int32), 4)[0]) == 2**32 + 3


@settings(max_examples=200, deadline=None)
@given(st.lists(st.tuples(_NEAR, _NEAR), min_size=1, max_size=20),
       st.integers(min_value=2**31 - 1, max_value=2**32))
def test_pair_key_is_exact_near_2_31(pairs: list[tuple[int, int]], n: int) -> None:
    a = np.array([p[0] for p in pairs], dtype=np.int32)
    b = np.array([p[1] for p in pairs], dtype=np.int32)
    key = pair_key(a, b, n)
    assert key.dtype == np.int64
    assert key.tolist() == [x * n + y for x, y in pairs]
    # ordered as the pairs (b < n): the keys sort pairs lexicographically
    order = np.argsort(key, kind="stable")
    assert [pairs[i] for i in order] == sorted(pairs, key=lambda p: (p[0], p[1]))


@settings(max_examples=100, deadline=None)
@given(st.lists(_NEAR, min_size=1, max_size=20), st.integers(0, 3))
def test_flat_index_is_exact(cells: list[int], col: int) -> None:
    c = np.array(cells, dtype=np.int32)
    got = flat_index(c, np.full(len(c), col, dtype=np.int32), 4)
    assert got.dtype == np.int64 and got.tolist() == [4 * x + col for x in cells]


def test_as_int64_copies_only_when_needed() -> None:
    x = np.arange(5, dtype=np.int64)
    assert as_int64(x) is x
    y = as_int64(x.astype(np.int32))
    assert y.dtype == np.int64 and y.tolist() == x.tolist()


def test_edge_membership_keys_near_2_31() -> None:
    """query._incident_inside keys the edges of the solid by ``pair_key(a, b, n)``: with
    int32 cells whose vertex ids are near 2**31 the answers are those of the int64 cells."""
    from alphashape3d_plugins.query import _incident_inside

    n = 2**31 - 1
    base = n - 64
    rng = np.random.default_rng(3)
    tets = base + np.array([rng.choice(64, 4, replace=False) for _ in range(40)])
    nbrs = np.full((40, 4), -1)
    inside = rng.random(40) < 0.5
    cell = rng.integers(0, 40, 200)
    zero = np.zeros((200, 4), dtype=bool)  # every query on an edge of its cell (two zeros)
    for i in range(200):
        zero[i, rng.choice(4, 2, replace=False)] = True
    wide = _incident_inside(tets.astype(np.int64), nbrs.astype(np.int64), inside, n, cell, zero)
    narrow = _incident_inside(tets.astype(np.int32), nbrs.astype(np.int32), inside, n, cell,
                              zero)
    np.testing.assert_array_equal(narrow, wide)
    # and the answer is the truth: the edge is an edge of some inside cell
    pairs = {tuple(sorted(e)) for t in tets[inside] for e in
             [(t[0], t[1]), (t[0], t[2]), (t[0], t[3]), (t[1], t[2]), (t[1], t[3]), (t[2], t[3])]}
    truth = [tuple(sorted(tets[c][~z])) in pairs for c, z in zip(cell, zero, strict=True)]
    np.testing.assert_array_equal(wide, truth)
