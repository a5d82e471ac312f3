"""The compiled CGAL kernel (``alphashape3d_plugins._kernel``) against its contract.

Checked against R alphashape3d 1.3.2 (the reference tori), gudhi's exact alpha complex, the
integer grid (every Delaunay cell a unit-cube piece) and scipy's Delaunay for point location.
"""

from __future__ import annotations

import threading
import time

import numpy as np
import pytest

from alphashape3d_plugins.backends.contract import index_dtype

_kernel = pytest.importorskip("alphashape3d_plugins._kernel")

RHO_RTOL = 1e-7  # R's determinant formulas lose digits (README of the reference)

INDEX_KEYS = {
    "tetra_vertices": (4,), "tetra_neighbors": (4,), "triangle_vertices": (3,),
    "triangle_tetra": (2,), "triangle_opposite": (2,), "edge_vertices": (2,),
}
FLOAT_KEYS = [
    "tetra_rho", "triangle_rho", "triangle_mu", "triangle_Mu", "edge_rho", "edge_mu",
    "edge_Mu", "vertex_mu", "vertex_Mu",
]
BOOL_KEYS = [
    "triangle_on_hull", "triangle_attached", "edge_on_hull", "edge_attached", "vertex_on_hull",
]


def centred(points: np.ndarray) -> np.ndarray:
    points = np.asarray(points, dtype=np.float64)
    return np.ascontiguousarray(points - (points.min(axis=0) + points.max(axis=0)) / 2)


def match(ours: np.ndarray, theirs: np.ndarray) -> np.ndarray:
    """Row of ``ours`` holding each row of ``theirs`` as a set of vertices (-1: none)."""
    a = np.sort(np.asarray(ours, dtype=np.int64), axis=1)
    b = np.sort(np.asarray(theirs, dtype=np.int64), axis=1)
    base = int(max(a.max(initial=0), b.max(initial=0))) + 1
    assert base ** a.shape[1] < 2**62
    ka = np.zeros(len(a), np.int64)
    kb = np.zeros(len(b), np.int64)
    for j in range(a.shape[1]):
        ka = ka * base + a[:, j]
        kb = kb * base + b[:, j]
    order = np.argsort(ka)
    pos = np.minimum(np.searchsorted(ka[order], kb), len(a) - 1)
    return np.where(ka[order][pos] == kb, order[pos], -1)


def low(t: dict, kind: str) -> np.ndarray:
    """Where the simplex enters the alpha complex: rho, or mu when attached."""
    if kind == "tetra":
        return t["tetra_rho"]
    return np.where(t[f"{kind}_attached"], t[f"{kind}_mu"], t[f"{kind}_rho"])


def check_structure(points: np.ndarray, t: dict) -> None:
    """Every invariant of the contract that needs no reference."""
    n = len(points)
    T, F, E = len(t["tetra_vertices"]), len(t["triangle_vertices"]), len(t["edge_vertices"])
    want = index_dtype(n, T, F, E)  # int32 here; int64 with wide=True
    for key, cols in INDEX_KEYS.items():
        assert t[key].dtype in (want, np.int64) and t[key].shape[1:] == cols, key
        assert t[key].dtype == t["tetra_vertices"].dtype, key
        assert t[key].flags.c_contiguous
    for key in FLOAT_KEYS:
        assert t[key].dtype == np.float64 and np.isfinite(t[key]).all(), key
    for key in BOOL_KEYS:
        assert t[key].dtype == np.bool_, key
    assert len(t["vertex_mu"]) == n and len(t["tetra_rho"]) == T
    assert n - E + F - T == 1  # Euler characteristic of a ball
    tv, tn = t["tetra_vertices"], t["tetra_neighbors"]
    p = points[tv]
    assert (np.linalg.det(p[:, 1:] - p[:, :1]) > 0).all()  # positively oriented
    # neighbour i shares the face opposite vertex i, and points back
    rows, cols = np.nonzero(tn >= 0)
    keep = np.ones((len(rows), 4), bool)
    keep[np.arange(len(rows)), cols] = False
    face = tv[rows][keep].reshape(-1, 3)
    other = tv[tn[rows, cols]]
    for k in range(3):
        assert ((other == face[:, k : k + 1]).any(axis=1)).all()
    assert ((tn[tn[rows, cols]] == rows[:, None]).any(axis=1)).all()
    # triangles
    tri, tt, to = t["triangle_vertices"], t["triangle_tetra"], t["triangle_opposite"]
    assert (np.diff(tri, axis=1) > 0).all() and (tt[:, 0] >= 0).all()
    hull = t["triangle_on_hull"]
    assert (hull == (tt[:, 1] == -1)).all() and (hull == (to[:, 1] == -1)).all()
    assert hull.sum() == (tn == -1).sum() and 2 * F == 4 * T + hull.sum()
    assert len(np.unique(tri, axis=0)) == F
    for k in range(2):
        ok = tt[:, k] >= 0
        cell = tv[tt[ok, k]]
        assert (np.sort(np.concatenate([tri[ok], to[ok, k : k + 1]], axis=1), axis=1)
                == np.sort(cell, axis=1)).all()
    rho_t = t["tetra_rho"]
    mu2 = np.where(hull, rho_t[tt[:, 0]], np.minimum(rho_t[tt[:, 0]], rho_t[tt[:, 1]]))
    Mu2 = np.where(hull, rho_t[tt[:, 0]], np.maximum(rho_t[tt[:, 0]], rho_t[tt[:, 1]]))
    assert (t["triangle_mu"] == mu2).all() and (t["triangle_Mu"] == Mu2).all()
    # edges
    ev = t["edge_vertices"]
    assert (ev[:, 0] < ev[:, 1]).all() and len(np.unique(ev, axis=0)) == E
    assert np.allclose(t["edge_rho"], np.linalg.norm(points[ev[:, 1]] - points[ev[:, 0]],
                                                     axis=1) / 2, rtol=1e-14, atol=0)
    hull_edges = np.sort(tri[hull][:, [[0, 1], [0, 2], [1, 2]]].reshape(-1, 2), axis=1)
    assert (t["edge_on_hull"] == (match(hull_edges, ev) >= 0)).all()
    assert (t["vertex_on_hull"] == np.isin(np.arange(n), tri[hull])).all()
    # vertex_mu / vertex_Mu from the edges
    low_e = low(t, "edge")
    vmu = np.full(n, np.inf)
    vMu = np.full(n, -np.inf)
    for k in range(2):
        np.minimum.at(vmu, ev[:, k], low_e)
        np.maximum.at(vMu, ev[:, k], t["edge_Mu"])
    assert (vmu == t["vertex_mu"]).all() and (vMu == t["vertex_Mu"]).all()
    # the attached flags are CGAL's exact side_of_bounded_sphere
    exact = _kernel._attached(points, tri, to[:, 0]) | (
        (to[:, 1] >= 0) & _kernel._attached(points, tri, np.maximum(to[:, 1], 0)))
    assert (exact == t["triangle_attached"]).all()


# ----------------------------------------------------------------------------- R reference


@pytest.fixture(scope="module")
def tori(rref):  # type: ignore[no-untyped-def]
    points = centred(rref.points)
    return points, _kernel.spectrum(points)


def test_structure_on_tori(tori) -> None:  # type: ignore[no-untyped-def]
    check_structure(*tori)


@pytest.mark.parametrize("kind, r_name, cols", [
    ("tetra", "tetra", 4), ("triangle", "triang", 3), ("edge", "edge", 2)])
def test_matches_r(rref, tori, kind: str, r_name: str, cols: int) -> None:  # type: ignore[no-untyped-def]
    _, t = tori
    r = rref[r_name]
    names = rref.meta["columns"][r_name]
    ours = t[f"{kind}_vertices"]
    rows = match(ours, r[:, :cols].astype(np.int64) - 1)
    assert len(ours) == len(r) and (rows >= 0).all()  # same sets of simplices
    col = {c: r[:, names.index(c)] for c in names}
    if kind != "tetra":
        assert (t[f"{kind}_on_hull"][rows] == (col["on.ch"] == 1)).all()
        assert (t[f"{kind}_attached"][rows] == (col["attached"] == 1)).all()
        np.testing.assert_allclose(t[f"{kind}_mu"][rows], col["muT"], rtol=RHO_RTOL)
        np.testing.assert_allclose(t[f"{kind}_Mu"][rows], col["MuT"], rtol=RHO_RTOL)
    np.testing.assert_allclose(t[f"{kind}_rho"][rows], col["rhoT"], rtol=RHO_RTOL)


def test_vertices_match_r(rref, tori) -> None:  # type: ignore[no-untyped-def]
    _, t = tori
    r = rref["vertex"]
    v = r[:, 0].astype(np.int64) - 1
    assert (t["vertex_on_hull"][v] == (r[:, 1] == 1)).all()
    np.testing.assert_allclose(t["vertex_mu"][v], r[:, 2], rtol=RHO_RTOL)
    np.testing.assert_allclose(t["vertex_Mu"][v], r[:, 3], rtol=RHO_RTOL)


# ----------------------------------------------------------------------------- gudhi exact


def clouds() -> dict[str, np.ndarray]:
    rng = np.random.default_rng(20240611)
    centres = rng.random((12, 3)) * 10
    return {
        "cube": rng.random((1500, 3)),
        "clustered": centres[rng.integers(0, 12, 1500)] + rng.normal(scale=0.05, size=(1500, 3)),
        "offset": rng.random((1500, 3)) * 1e-3 + 1e5,
    }


@pytest.mark.parametrize("name", ["cube", "clustered", "offset"])
def test_matches_gudhi_exact(name: str) -> None:
    gudhi = pytest.importorskip("gudhi")
    raw = clouds()[name]
    points = centred(raw)
    t = _kernel.spectrum(points)
    check_structure(points, t)
    st = gudhi.AlphaComplex(points=raw, precision="exact").create_simplex_tree()
    ref = {tuple(sorted(s)): f for s, f in st.get_filtration() if len(s) > 1}
    ours, theirs = [], []
    for kind in ("tetra", "triangle", "edge"):
        for row, value in zip(np.sort(t[f"{kind}_vertices"], axis=1), low(t, kind),
                              strict=True):
            theirs.append(ref.pop(tuple(row.tolist())))
            ours.append(value * value)  # gudhi's filtration is the squared radius
    assert not ref  # the same simplices
    rel = np.abs(np.array(ours) - np.array(theirs)) / np.array(theirs)
    assert (rel < 1e-6).all()
    assert np.mean(rel < 1e-11) >= 0.999


# ----------------------------------------------------------------------------- filters


@pytest.mark.parametrize("scale", [1e-40, 1e-3, 1.0, 1e6, 1e25])
def test_attached_filter_is_exact(scale: float) -> None:
    """The kernel's floating-point filter agrees with CGAL's exact predicate where it decides,
    on points within a few ulps of the sphere (and needle triangles) at every scale."""
    rng = np.random.default_rng(int(np.log10(scale)) + 50)
    m = 4000
    tri = rng.normal(size=(m, 3, 3))
    k = m // 4  # needles: the third vertex 1e-6 off the line of the first two
    tri[:k, 2] = (tri[:k, 0] + rng.uniform(-1, 2, (k, 1)) * (tri[:k, 1] - tri[:k, 0])
                  + 1e-6 * rng.normal(size=(k, 3)))
    a, u, v = tri[:, 0], tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]
    n = np.cross(u, v)
    centre = a + (np.sum(u * u, 1)[:, None] * np.cross(v, n)
                  + np.sum(v * v, 1)[:, None] * np.cross(n, u)) / (2 * np.sum(n * n, 1))[:, None]
    radius = np.linalg.norm(centre - a, axis=1)[:, None]
    d = rng.normal(size=(m, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    near = 1 + rng.choice([-1, 1], (m, 1)) * 10.0 ** rng.uniform(-16, -8, (m, 1))
    t = centre + radius * near * d
    pts = np.ascontiguousarray(np.concatenate([tri.reshape(-1, 3), t]) * scale)
    simplices = np.arange(3 * m).reshape(m, 3)
    others = np.arange(3 * m, 4 * m)
    exact = _kernel._attached(pts, simplices, others)
    assert 0.2 < exact.mean() < 0.8
    assert (_kernel._attached(pts, simplices, others, filtered=True) == exact).all()
    # edges: t near the diametral sphere of (a, b)
    mid, half = (tri[:, 0] + tri[:, 1]) / 2, np.linalg.norm(tri[:, 1] - tri[:, 0], axis=1) / 2
    t2 = mid + half[:, None] * (1 + 10.0 ** rng.uniform(-16, -8, (m, 1))
                                * rng.choice([-1, 1], (m, 1))) * d
    pts = np.ascontiguousarray(np.concatenate([tri[:, :2].reshape(-1, 3), t2]) * scale)
    simplices, others = np.arange(2 * m).reshape(m, 2), np.arange(2 * m, 3 * m)
    exact = _kernel._attached(pts, simplices, others)
    assert 0.2 < exact.mean() < 0.8
    assert (_kernel._attached(pts, simplices, others, filtered=True) == exact).all()


# ----------------------------------------------------------------------------- grid


@pytest.mark.parametrize("k", [4, 10])
def test_integer_grid(k: int) -> None:
    axis = np.arange(k, dtype=np.float64)
    points = centred(np.stack(np.meshgrid(axis, axis, axis, indexing="ij"), -1).reshape(-1, 3))
    t = _kernel.spectrum(points)
    for key in FLOAT_KEYS:
        assert np.isfinite(t[key]).all(), key
    assert len(t["tetra_vertices"]) == 6 * (k - 1) ** 3
    np.testing.assert_allclose(t["tetra_rho"], np.sqrt(3) / 2, rtol=1e-12)
    check_structure(points, t)
    # cospherical everywhere: nothing lies strictly inside a sphere of a cube's vertices
    assert not t["triangle_attached"][t["triangle_rho"] == np.sqrt(3) / 2].any()


# ----------------------------------------------------------------------------- locate


def test_locate_matches_scipy() -> None:
    spatial = pytest.importorskip("scipy.spatial")
    rng = np.random.default_rng(7)
    points = centred(rng.random((3000, 3)))
    t = _kernel.spectrum(points)
    tv, tn = t["tetra_vertices"], t["tetra_neighbors"]
    # mostly inside the cube (a few outside the hull), some beyond it (scipy's find_simplex
    # is slow for points inside the bounding box but outside the hull: keep those few)
    far = rng.normal(size=(500, 3))
    far *= rng.uniform(0.9, 1.5, (500, 1)) / np.abs(far).max(axis=1, keepdims=True)
    queries = np.ascontiguousarray(np.r_[rng.uniform(-0.5, 0.5, (2500, 3)), far])
    # a tet incident to the nearest vertex, as the caller provides
    incident = np.empty(len(points), np.int64)
    incident[tv.ravel()] = np.repeat(np.arange(len(tv)), 4)
    nearest = spatial.cKDTree(points).query(queries)[1]
    inside = spatial.Delaunay(points).find_simplex(queries) >= 0
    assert 0 < inside.mean() < 1
    for start in (incident[nearest], np.zeros(len(queries), np.int64)):
        found = _kernel.locate(points, tv, tn, queries, np.ascontiguousarray(start))
        assert found.dtype == np.int64 and found.shape == (len(queries),)
        assert ((found >= 0) == inside).all()
        # barycentric coordinates of each query in its returned tet
        p = points[tv[found[inside]]]
        lam = np.linalg.solve((p[:, 1:] - p[:, :1]).transpose(0, 2, 1),
                              (queries[inside] - p[:, 0])[..., None])[..., 0]
        lam = np.concatenate([1 - lam.sum(1, keepdims=True), lam], axis=1)
        assert (lam >= -1e-12).all()


def test_locate_vertices_and_errors() -> None:
    rng = np.random.default_rng(8)
    points = centred(rng.random((200, 3)))
    t = _kernel.spectrum(points)
    tv, tn = t["tetra_vertices"], t["tetra_neighbors"]
    # data points lie on the closed hull: each gets a tet having it as a vertex
    found = _kernel.locate(points, tv, tn, points, np.zeros(len(points), np.int64))
    assert (found >= 0).all() and (tv[found] == np.arange(len(points))[:, None]).any(1).all()
    with pytest.raises(ValueError, match="start"):
        _kernel.locate(points, tv, tn, points[:3].copy(), np.array([0, 1, len(tv)]))
    with pytest.raises(ValueError, match="start"):
        _kernel.locate(points, tv, tn, points[:3].copy(), np.zeros(2, np.int64))


# ----------------------------------------------------------------------------- contract


def test_zero_copy_and_version() -> None:
    points = centred(np.random.default_rng(1).random((500, 3)))
    t = _kernel.spectrum(points)
    for key, value in t.items():
        assert isinstance(value, np.ndarray), key
        assert not value.flags.owndata and value.base is not None, key  # wraps the C++ buffer
    info = _kernel.version()
    assert info["cgal"].startswith("5.") and isinstance(info["tbb"], bool)
    assert info["parallel_tables_threshold"] > 0


def test_tetra_volume_column_is_the_numpy_volume() -> None:
    """``tetra_volume`` (computed with the radii) equals |signed_volumes6| / 6 to rounding,
    sums to the hull's volume, and is the same with threads."""
    from alphashape3d_plugins.delaunay import signed_volumes6

    points = centred(np.random.default_rng(5).random((3000, 3))) + 10.0
    t = _kernel.spectrum(points, parallel=False)
    want = np.abs(signed_volumes6(points, t["tetra_vertices"])) / 6.0
    np.testing.assert_allclose(t["tetra_volume"], want, rtol=1e-10, atol=1e-18)
    assert (t["tetra_volume"] >= 0).all()
    from scipy.spatial import ConvexHull

    np.testing.assert_allclose(t["tetra_volume"].sum(), ConvexHull(points).volume, rtol=1e-12)
    if _kernel.version()["tbb"]:
        b = _kernel.spectrum(points, parallel=True)
        rows = match(b["tetra_vertices"], t["tetra_vertices"])
        np.testing.assert_array_equal(b["tetra_volume"][rows], t["tetra_volume"])


def test_parallel_same_tables() -> None:
    if not _kernel.version()["tbb"]:
        pytest.skip("built without TBB")
    points = centred(np.random.default_rng(2).random((20000, 3)))
    a = _kernel.spectrum(points, parallel=False)
    b = _kernel.spectrum(points, parallel=True, timings=True)
    assert b["timings"]["parallel_triangulation"] and b["timings"]["parallel_tables"]
    for kind in ("tetra", "triangle", "edge"):
        rows = match(b[f"{kind}_vertices"], a[f"{kind}_vertices"])
        assert len(rows) == len(b[f"{kind}_vertices"]) and (rows >= 0).all()
        for key in a:
            if key.startswith(kind + "_") and a[key].ndim == 1:
                np.testing.assert_allclose(b[key][rows], a[key], rtol=1e-12, atol=0)
    for key in ("vertex_on_hull", "vertex_mu", "vertex_Mu"):
        np.testing.assert_allclose(b[key], a[key], rtol=1e-12, atol=0)


@pytest.mark.parametrize("kind", ["cube", "sphere", "grid"])
def test_threaded_tables_are_the_sequential_ones(kind: str) -> None:
    """The default (threaded table passes, sequential insertion) gives the very arrays of
    ``parallel=False``, row for row, run after run: the threaded edge pass used to emit its
    edges in the order its blocks finished; the cells' ids come from a counting sort in chunks
    (one per thread), which must number them as the one-chunk sort does."""
    if not _kernel.version()["tbb"]:
        pytest.skip("built without TBB")
    rng = np.random.default_rng(7)
    if kind == "cube":
        points = rng.random((60000, 3))  # ~395k tets: 25 blocks of 16,384, two waves
    elif kind == "sphere":
        points = rng.normal(size=(40000, 3))
        points /= np.linalg.norm(points, axis=1, keepdims=True)
    else:  # cospherical and coplanar everywhere, with a rotation
        g = np.arange(28.0)  # 21,952 points: above the threaded-tables threshold
        points = np.stack(np.meshgrid(g, g, g, indexing="ij"), -1).reshape(-1, 3)
        q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
        points = points @ q
    points = np.ascontiguousarray(points)
    seq = _kernel.spectrum(points, parallel=False, timings=True)
    assert seq.pop("timings")["arena_mib"] == 0  # (only beside threaded tables)
    # the edge pass runs in blocks, the cells' counting sort in chunks of >= 16,384 cells
    assert len(seq["tetra_vertices"]) > 4 * 16384
    for _ in range(1 if kind == "grid" else 2):  # (CGAL takes ~3 s for this grid)
        auto = _kernel.spectrum(points, timings=True)
        tm = auto.pop("timings")
        assert tm["parallel_tables"]
        assert tm["arena_mib"] > 0  # the insertion's blocks came from the arena
        assert auto.keys() == seq.keys()
        for key, value in seq.items():
            np.testing.assert_array_equal(auto[key], value, err_msg=key)


@pytest.mark.parametrize("parallel", [False, None])
def test_kept_pages_are_reused_and_give_the_same_tables(parallel) -> None:
    """keep_pages: the next call reuses the kept range once the last call's arrays are
    freed, not while they live (nor while another call holds it, nor after a failed call
    has given it back); the tables are the same bits either way."""
    rng = np.random.default_rng(8)
    points = centred(rng.random((30000, 3)))
    ref = _kernel.spectrum(points, parallel=parallel, timings=True)
    assert not ref.pop("timings")["arena_kept"]

    def call(pts: np.ndarray = points) -> tuple[dict, bool]:
        t = _kernel.spectrum(pts, parallel=parallel, timings=True)
        kept = t.pop("timings")["arena_kept"]
        for key, value in ref.items():
            np.testing.assert_array_equal(t[key], value, err_msg=key)
        return t, kept

    assert _kernel.keep_pages(True) is False
    try:
        held, kept = call()
        assert kept  # a new range, lent to this call
        assert not call()[1]  # its arrays are alive: fresh memory
        del held
        assert call()[1] and call()[1]  # free again: reused, call after call
        flat = np.ascontiguousarray(np.c_[points[:, :2], np.zeros(len(points))])
        with pytest.raises(ValueError, match="coplanar"):
            _kernel.spectrum(flat, parallel=parallel)
        assert call()[1]  # the failed call gave it back
        results: list[bool] = []
        threads = [threading.Thread(target=lambda: results.append(call()[1]))
                   for _ in range(3)]
        for th in threads:
            th.start()
        for th in threads:
            th.join()
        assert len(results) == 3  # (each thread compared its tables with ref)
    finally:
        assert _kernel.keep_pages(False) is True
    assert not call()[1]


def _core_clouds() -> dict[str, np.ndarray]:
    rng = np.random.default_rng(12)
    g = np.arange(14.0)
    grid = np.stack(np.meshgrid(g, g, g, indexing="ij"), -1).reshape(-1, 3)
    q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    sphere = rng.normal(size=(6000, 3))
    return {"cube": centred(rng.random((30000, 3))), "grid": np.ascontiguousarray(grid),
            "rotated grid": np.ascontiguousarray(grid @ q + 1e6),
            "sphere": np.ascontiguousarray(sphere / np.linalg.norm(sphere, axis=1)[:, None])}


@pytest.mark.parametrize("cloud", ["cube", "grid", "rotated grid", "sphere"])
@pytest.mark.parametrize("parallel, wide", [(False, False), (None, True)])
def test_core_computes_the_simplices_at_core_vertices_bit_for_bit(cloud, parallel, wide):
    """spectrum(core=mask): every row with a vertex in the core is the row of the call
    without it; the other rows keep their vertices, cells and hull flags, with placeholder
    values; an all-True core is no core at all."""
    points = _core_clouds()[cloud]
    full = _kernel.spectrum(points, parallel=parallel, wide=wide)
    x = points[:, 0]
    masks = {"half space": x < np.quantile(x, 0.6),
             "random": np.random.default_rng(1).random(len(points)) < 0.3,
             "none": np.zeros(len(points), dtype=bool), "all": np.ones(len(points), dtype=bool)}
    for name, core in masks.items():
        got = _kernel.spectrum(points, parallel=parallel, wide=wide, core=core)
        assert got.keys() == full.keys()
        for kind, vkey in (("tetra", "tetra_vertices"), ("triangle", "triangle_vertices"),
                           ("edge", "edge_vertices")):
            np.testing.assert_array_equal(got[vkey], full[vkey], err_msg=f"{name} {vkey}")
            at_core = core[full[vkey]].any(axis=1)
            cols = [k for k in full if k.startswith(kind + "_") and k != vkey]
            for col in cols:
                a, b = got[col], full[col]
                np.testing.assert_array_equal(a[at_core], b[at_core], err_msg=f"{name} {col}")
                rest = a[~at_core]
                if col.endswith(("_rho", "_mu", "_Mu")):
                    assert np.isposinf(rest).all(), f"{name} {col}"
                elif col.endswith("_attached"):
                    assert not rest.any(), f"{name} {col}"
                elif col == "tetra_volume":
                    assert (rest == 0).all(), name
                else:  # neighbours, cells, opposite vertices, hull flags: as without a core
                    np.testing.assert_array_equal(rest, b[~at_core], err_msg=f"{name} {col}")
        np.testing.assert_array_equal(got["vertex_on_hull"], full["vertex_on_hull"])
        for col in ("vertex_mu", "vertex_Mu"):
            np.testing.assert_array_equal(got[col][core], full[col][core], err_msg=name)
            assert np.isposinf(got[col][~core]).all(), f"{name} {col}"
    with pytest.raises(ValueError, match="one flag per point"):
        _kernel.spectrum(points, core=np.ones(len(points) - 1, dtype=bool))


def test_bad_input() -> None:
    rng = np.random.default_rng(3)
    good = centred(rng.random((50, 3)))
    with pytest.raises(ValueError, match="at least 4"):
        _kernel.spectrum(good[:3].copy())
    with pytest.raises(ValueError, match="coplanar"):
        _kernel.spectrum(np.ascontiguousarray(np.c_[good[:, :2], np.zeros(50)]))
    with pytest.raises(ValueError, match="duplicate"):
        _kernel.spectrum(np.ascontiguousarray(np.r_[good, good[:2]]))
    bad = good.copy()
    bad[4, 1] = np.nan
    with pytest.raises(ValueError, match="finite"):
        _kernel.spectrum(bad)
    with pytest.raises(TypeError):
        _kernel.spectrum(good[:, :2].copy())


def test_releases_the_gil() -> None:
    points = centred(np.random.default_rng(4).random((40000, 3)))
    done = threading.Event()
    worker = threading.Thread(target=lambda: (_kernel.spectrum(points), done.set()))
    ticks = 0
    worker.start()
    time.sleep(0.01)
    while not done.is_set():
        ticks += 1
    worker.join()
    assert ticks > 1000  # the main thread ran while the kernel worked


def test_committed_stub_is_the_generated_one(tmp_path) -> None:  # type: ignore[no-untyped-def]
    """alphashape3d_plugins/_kernel.pyi is what nanobind.stubgen makes of the built module."""
    import subprocess
    import sys
    from pathlib import Path

    pytest.importorskip("nanobind.stubgen")
    out = tmp_path / "_kernel.pyi"
    subprocess.run([sys.executable, "-m", "nanobind.stubgen", "-q", "-m",
                    "alphashape3d_plugins._kernel", "-o", str(out)], check=True)
    committed = Path(__file__).resolve().parents[1] / "alphashape3d_plugins" / "_kernel.pyi"
    assert out.read_text() == committed.read_text(), (
        "the kernel's API changed: copy build/<dir>/_kernel.pyi to alphashape3d_plugins/")


# ------------------------------------------------------------------ far coordinates (issue 13)
@pytest.mark.parametrize("offset", [1e6, 1e9, 1e12])
def test_translated_cloud_same_radii(offset: float) -> None:
    """Radii and attached tests are local: the cloud at +offset gets the tables of the same
    cloud at the origin. (P + offset) - offset is exact, so the two clouds are translates of
    each other exactly and every radius must agree to a few ulps of the local scale."""
    rng = np.random.default_rng(7)
    far = np.ascontiguousarray(rng.random((2000, 3)) + offset)
    near = np.ascontiguousarray(far - offset)  # exact (Sterbenz)
    a, b = _kernel.spectrum(far), _kernel.spectrum(near)
    for key, kind in [("tetra_vertices", "tetra"), ("triangle_vertices", "triangle"),
                      ("edge_vertices", "edge")]:
        rows = match(a[key], b[key])
        assert (rows >= 0).all() and len(a[key]) == len(b[key])
        for col in ([f"{kind}_rho"] if kind == "tetra" else
                    [f"{kind}_rho", f"{kind}_mu", f"{kind}_Mu"]):
            np.testing.assert_allclose(a[col][rows], b[col], rtol=1e-13, atol=0)
        if kind != "tetra":
            np.testing.assert_array_equal(a[f"{kind}_attached"][rows], b[f"{kind}_attached"])


def test_unit_cloud_plus_far_point() -> None:
    """A point at 1e12 leaves the small cells (and so the volume at a small alpha) as they are
    without it, to rounding."""
    rng = np.random.default_rng(8)
    unit = rng.random((400, 3))
    alone = _kernel.spectrum(np.ascontiguousarray(unit))
    withfar = _kernel.spectrum(np.ascontiguousarray(np.r_[unit, [[1e12, 1e12, 1e12]]]))

    def volume(t: dict, pts: np.ndarray, alpha: float) -> float:
        c = pts[t["tetra_vertices"][t["tetra_rho"] < alpha]]
        u, v, w = c[:, 1] - c[:, 0], c[:, 2] - c[:, 0], c[:, 3] - c[:, 0]
        return float(np.abs(np.einsum("ij,ij->i", u, np.cross(v, w))).sum() / 6)

    far = np.r_[unit, [[1e12, 1e12, 1e12]]]
    for alpha in [0.1, 0.2, 0.4]:
        v0, v1 = volume(alone, unit, alpha), volume(withfar, far, alpha)
        assert v0 > 0
        assert abs(v1 - v0) <= 1e-13 * v0


def test_sphere_matches_gudhi_exact_on_raw_points() -> None:
    """300 normalised Gaussian points on the unit sphere (seed 0): gudhi's exact alpha complex
    and the kernel on the raw points give the same 887 tetrahedra and filtration values."""
    gudhi = pytest.importorskip("gudhi")
    g = np.random.default_rng(0).normal(size=(300, 3))
    s = np.ascontiguousarray(g / np.linalg.norm(g, axis=1)[:, None])
    t = _kernel.spectrum(s)
    assert len(t["tetra_vertices"]) == 887
    st = gudhi.AlphaComplex(points=s, precision="exact").create_simplex_tree()
    tets = [(sx, f) for sx, f in st.get_simplices() if len(sx) == 4]
    theirs = np.array([sx for sx, _ in tets])
    rows = match(t["tetra_vertices"], theirs)
    assert (rows >= 0).all() and len(theirs) == 887
    np.testing.assert_allclose(t["tetra_rho"][rows] ** 2, [f for _, f in tets], rtol=1e-12)


@pytest.mark.parametrize("parallel", [False, None])
def test_ctrl_c_interrupts_the_insertion(parallel: bool | None) -> None:
    """SIGINT during a long insertion raises KeyboardInterrupt in the Python API promptly (the
    kernel checks signals about every 0.2 s; here it must stop long before it would finish).
    In the default mode the insertion's blocks come from the prefaulted arena (arena.hpp):
    the unwinding destroys the triangulation, stops the helper thread and unmaps the chunks,
    and the next call in the same process gives the tables of an uninterrupted one."""
    import subprocess
    import sys

    code = (
        "import os, signal, threading, time, numpy as np\n"
        # Python's handler even when started with SIGINT ignored (a background job)
        "signal.signal(signal.SIGINT, signal.default_int_handler)\n"
        "from alphashape3d_plugins import _kernel\n"
        "p = np.random.default_rng(0).random((600_000, 3))\n"
        "threading.Timer(0.3, os.kill, (os.getpid(), signal.SIGINT)).start()\n"
        "t0 = time.perf_counter()\n"
        "try:\n"
        f"    _kernel.spectrum(p, parallel={parallel})\n"
        "    print('finished')\n"
        "except KeyboardInterrupt:\n"
        "    print('interrupted', time.perf_counter() - t0)\n"
        "q = np.random.default_rng(1).random((30_000, 3))\n"
        f"a = _kernel.spectrum(q, parallel={parallel})\n"
        "b = _kernel.spectrum(q, parallel=False)\n"
        "print('again', all(np.array_equal(a[k], b[k]) for k in b))\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=300)
    assert out.stdout.startswith("interrupted"), (out.stdout, out.stderr)
    assert "again True" in out.stdout, (out.stdout, out.stderr)
