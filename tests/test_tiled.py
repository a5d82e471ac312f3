"""TiledAlphaSpectrum equals the monolithic spectrum exactly for alpha <= alpha_max.

One LocalCluster of 2 single-threaded workers for the whole module. The monolithic reference is
``AlphaSpectrum(points, backend="cgal")`` on clouds whose coordinates survive its centring
exactly (dyadic or integer data, or random floats in general position), and the kernel on the
raw coordinates for the interval test.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("distributed")  # the tiled spectrum runs on Dask (the client fixture: conftest)

from alphashape3d_plugins import AlphaSpectrum, kernel_available  # noqa: E402

if not kernel_available():  # pragma: no cover
    pytest.skip("the tiled spectrum needs the compiled kernel", allow_module_level=True)

from alphashape3d_plugins import tiled  # noqa: E402
from alphashape3d_plugins.tiled import TiledAlphaSpectrum, TileError, worker  # noqa: E402

hypothesis = pytest.importorskip("hypothesis")
from hypothesis import given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402


# ---------------------------------------------------------------------------------- clouds
def random_cloud(n=3000, seed=0):
    return np.random.default_rng(seed).random((n, 3))


def clustered_cloud(seed=1):
    rng = np.random.default_rng(seed)
    centres = rng.random((6, 3)) * 4
    return np.concatenate([c + 0.15 * rng.standard_normal((400, 3)) for c in centres])


def grid_cloud(k=8):
    """Integer grid 0..k-1; with k-1 tiles per axis every tile plane is a grid plane."""
    g = np.arange(float(k))
    return np.stack(np.meshgrid(g, g, g, indexing="ij"), -1).reshape(-1, 3)


def on_planes_cloud(seed=2):
    """Dyadic points, a third of them exactly on the planes x, y, z in {0.25, 0.5, 0.75}."""
    rng = np.random.default_rng(seed)
    p = np.round(rng.random((2500, 3)) * 1024) / 1024
    sel = rng.random((2500, 3)) < 0.12
    p[sel] = rng.choice([0.25, 0.5, 0.75], size=int(sel.sum()))
    p[0], p[1] = 0.0, 1.0  # bounding box [0, 1]: tiles (4, 4, 4) have planes at the quarters
    return p


def duplicates_cloud(seed=3):
    """Copies of points near tile planes (halos hold them in several tiles), shuffled."""
    rng = np.random.default_rng(seed)
    p = np.round(rng.random((2000, 3)) * 512) / 512
    p[0], p[1] = 0.0, 1.0
    near = np.flatnonzero((np.abs(p - 0.5) < 0.05).any(axis=1))[:150]
    p = np.concatenate([p, p[near], p[near[:40]]])
    return p[rng.permutation(len(p))]


# ---------------------------------------------------------------------------------- compare
def _rot(f):
    """Oriented face as a tuple starting at its smallest vertex (same cycle, same tuple)."""
    f = list(f)
    i = f.index(min(f))
    return tuple(f[i:] + f[:i])


def assert_same(tiled, mono, points, rng):
    def simplex_set(vertices, state):
        keep = np.asarray(state) != 0
        v = np.sort(np.asarray(vertices)[keep], axis=1)
        return np.unique(np.c_[v, np.asarray(state)[keep]], axis=0)

    for name in ("tetrahedra", "triangles", "edges"):
        a, b = getattr(tiled, name), getattr(mono, name)
        np.testing.assert_array_equal(simplex_set(a.vertices, a.state),
                                      simplex_set(b.vertices, b.state), err_msg=name)
    np.testing.assert_array_equal(tiled.vertices.state, mono.vertices.state)
    assert tiled.volume == pytest.approx(mono.volume, rel=1e-12, abs=1e-300)
    assert tiled.area == pytest.approx(mono.area, rel=1e-12, abs=1e-300)
    np.testing.assert_array_equal(tiled.components, mono.components)
    assert tiled.n_components == mono.n_components
    np.testing.assert_allclose(tiled.volume_by_component(), mono.volume_by_component(),
                               rtol=1e-12, atol=1e-300)
    assert tiled.euler_characteristic == mono.euler_characteristic
    lo, hi = points.min(axis=0), points.max(axis=0)
    q = np.concatenate([lo + (hi - lo) * rng.random((400, 3)) * 1.1 - 0.05 * (hi - lo),
                        points[rng.choice(len(points), 100)]])
    np.testing.assert_array_equal(tiled.contains(q), mono.contains(q))
    mt = tiled.mesh(manifold=False)
    mm = mono.mesh(manifold=False)
    np.testing.assert_array_equal(_face_set(mt.vertex_ids[mt.faces]),
                                  _face_set(mm.vertex_ids[mm.faces]))


def _face_set(f):
    """Oriented faces, each rotated to start at its smallest vertex, sorted."""
    f = np.asarray(f).reshape(-1, 3)
    shift = np.argmin(f, axis=1)
    idx = (shift[:, None] + np.arange(3)) % 3
    return np.unique(np.take_along_axis(f, idx, axis=1), axis=0)


CLOUDS = {
    "random": (random_cloud, 0.08, (0.03, 0.08)),
    "clustered": (clustered_cloud, 0.2, (0.05, 0.2)),
    "grid": (lambda: grid_cloud(5), 0.9, (0.8, 0.87)),
    "on_planes": (on_planes_cloud, 0.07, (0.02, 0.07)),
    "duplicates": (duplicates_cloud, 0.08, (0.03, 0.08)),
}


@pytest.mark.parametrize("name, tiles", [
    ("random", (1, 1, 1)), ("random", (4, 4, 4)), ("clustered", (3, 3, 2)),
    ("grid", (4, 4, 4)), ("on_planes", (4, 4, 4)), ("duplicates", (2, 2, 2)),
])
def test_equals_monolithic(client, name, tiles):
    make, alpha_max, alphas = CLOUDS[name]
    pts = make()
    rng = np.random.default_rng(7)
    spec = AlphaSpectrum(pts, backend="cgal")
    if np.prod(tiles) > 20:  # many small tiles: one alpha (the largest: the widest halos used)
        alphas = alphas[-1:]
    with TiledAlphaSpectrum(pts, alpha_max, tiles=tiles, client=client) as ts:
        assert ts.grid.shape == tiles
        for a in alphas:
            assert_same(ts.at(a), spec.at(a), pts, rng)


def test_grid_has_the_known_cells(client):
    pts = grid_cloud(6)
    with TiledAlphaSpectrum(pts, 0.9, tiles=(5, 5, 1), client=client) as ts:
        s = ts.at(0.9)
        assert len(s.tetrahedra) == 6 * 5**3
        assert s.volume == pytest.approx(125.0, rel=1e-12)
        assert s.n_components == 1
        assert s.euler_characteristic == 1


@pytest.mark.parametrize("name", ["random", "duplicates", "grid"])
def test_volume_asked_first_reads_only_the_cells(client, name):
    """A volume asked before anything else comes from the light per-tile pass; it is the
    summaries' volume bit for bit, and the whole cloud's to rounding."""
    make, alpha_max, alphas = CLOUDS[name]
    pts = make()
    spec = AlphaSpectrum(pts, backend="cgal")
    with TiledAlphaSpectrum(pts, alpha_max, tiles=(3, 2, 2), client=client) as ts:
        for a in alphas:
            light = ts.at(a)
            v = light.volume
            assert "_summaries" not in light.__dict__  # the shape pass did not run
            full = ts.at(a)
            assert full.area == light.area  # (this one runs the shape pass first)
            assert full.volume == v
            assert v == pytest.approx(spec.at(a).volume, rel=1e-12, abs=1e-300)


_HYP_CLOUD = random_cloud(1500, seed=11)
_HYP_SPEC = None


@settings(max_examples=4, deadline=None, derandomize=True)
@given(tiles=st.tuples(*[st.integers(1, 4)] * 3), frac=st.floats(0.2, 1.0))
def test_random_tilings(client, tiles, frac):
    global _HYP_SPEC
    if _HYP_SPEC is None:
        _HYP_SPEC = AlphaSpectrum(_HYP_CLOUD, backend="cgal")
    alpha_max = 0.12
    with TiledAlphaSpectrum(_HYP_CLOUD, alpha_max, tiles=tiles, client=client) as ts:
        a = frac * alpha_max
        assert_same(ts.at(a), _HYP_SPEC.at(a), _HYP_CLOUD, np.random.default_rng(0))


def _kept_numpy(t, kind, core, amax):
    """What build_tile kept before _kernel.keep_triangles / keep_edges, in numpy: the rows at
    the core (triangles: lowest vertex; edges: either) with entry value <= alpha_max."""
    from alphashape3d_plugins.orient import faces_into

    v = t[f"{kind}_vertices"]
    at = core[v[:, 0]] if kind == "triangle" else core[v].any(axis=1)
    att, mu, rho = t[f"{kind}_attached"], t[f"{kind}_mu"], t[f"{kind}_rho"]
    low = np.where(att, mu, rho)
    rows = np.flatnonzero(at & (low <= amax))
    big = t[f"{kind}_Mu"][rows].copy()
    big[t[f"{kind}_on_hull"][rows] | (big > amax)] = np.inf
    flag = None
    if kind == "triangle":
        f0 = t["triangle_tetra"][rows, 0]
        into = faces_into(t["tetra_vertices"][f0], v[rows], t["triangle_opposite"][rows, 0])
        flag = into.astype(np.uint8) | ((t["tetra_rho"][f0] == mu[rows]).astype(np.uint8) << 1)
    return (v[rows], flag, att[rows], low[rows], np.where(mu[rows] > amax, np.inf, mu[rows]),
            big, int(np.count_nonzero(core[v[rows, 0]])))


@pytest.mark.parametrize("name", ["random", "grid", "on_planes", "duplicates"])
@pytest.mark.parametrize("wide, with_core", [(False, True), (True, False)])
def test_kernel_keeps_what_the_numpy_build_kept(name, wide, with_core):
    """_kernel.keep_triangles / keep_edges against the numpy selection they replaced, on a
    tile-like call (a core box, sentinels, the core mask given to the spectrum or not)."""
    from alphashape3d_plugins import _kernel

    make, alpha_max, alphas = CLOUDS[name]
    pts = np.unique(make(), axis=0)
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    core = np.all((pts >= lo + 0.3 * (hi - lo)) & (pts < lo + 0.8 * (hi - lo)), axis=1)
    allp = np.ascontiguousarray(np.r_[pts, worker.sentinels(pts, alpha_max)])
    core_pad = np.r_[core, np.zeros(8, dtype=bool)]
    t = _kernel.spectrum(allp, parallel=False, wide=wide,
                         core=core_pad if with_core else None)
    for amax in (alpha_max, alphas[0]):
        got_t = _kernel.keep_triangles(
            *(t[f"triangle_{c}"] for c in ("vertices", "tetra", "opposite", "attached", "rho",
                                           "mu", "Mu", "on_hull")),
            t["tetra_vertices"], t["tetra_rho"], core_pad, amax)
        got_e = _kernel.keep_edges(
            *(t[f"edge_{c}"] for c in ("vertices", "attached", "rho", "mu", "Mu", "on_hull")),
            core_pad, amax)
        for kind, got in (("triangle", got_t), ("edge", got_e)):
            want = _kept_numpy(t, kind, core_pad, amax)
            assert len(want[0]) > 0, kind
            for i, (g, w) in enumerate(zip(got, want, strict=True)):
                if w is None:
                    assert g is None
                elif isinstance(w, int):
                    assert g == w, (kind, i)
                else:
                    np.testing.assert_array_equal(g, w, err_msg=f"{kind} column {i}")
                    assert g.dtype == w.dtype, (kind, i)
    with pytest.raises(ValueError, match="not in"):
        _kernel.keep_edges(
            *(t[f"edge_{c}"] for c in ("vertices", "attached", "rho", "mu", "Mu", "on_hull")),
            core_pad[:10], alpha_max)


def test_intervals_bitwise(client):
    """The stored triangles are exactly the owned ones with entry value <= alpha_max, once
    each over the tiles, and their intervals (entry value, mu, Mu; ends above alpha_max as
    inf) and attachment equal the whole cloud's, bit for bit."""
    from alphashape3d_plugins import _kernel

    pts = random_cloud(4000, seed=5)
    am = 0.07
    t = _kernel.spectrum(pts)
    low = np.where(t["triangle_attached"], t["triangle_mu"], t["triangle_rho"])
    top = np.where(t["triangle_on_hull"] | (t["triangle_Mu"] > am), np.inf, t["triangle_Mu"])
    keep = low <= am
    ref = {tuple(v): (r, m, x, bool(a)) for v, r, m, x, a in zip(
        t["triangle_vertices"][keep].tolist(), low[keep].tolist(),
        np.where(t["triangle_mu"] > am, np.inf, t["triangle_mu"])[keep].tolist(),
        top[keep].tolist(), t["triangle_attached"][keep], strict=True)}
    got = {}
    with TiledAlphaSpectrum(pts, am, tiles=(2, 2, 2), client=client) as ts:
        for k in range(ts.n_tiles):
            d = worker.tile_dir(ts.workdir, k)
            ids, core, fv = (np.load(d / f"{n}.npy") for n in ("ids", "core", "fv"))
            att, lo, mu, big = worker.intervals(d, "f")
            assert core[fv[:, 0]].all()  # every stored triangle is owned
            for v, r, m, x, a in zip(ids[fv].tolist(), lo.tolist(), mu.tolist(), big.tolist(),
                                     att, strict=True):
                assert tuple(v) not in got  # owned by one tile only
                got[tuple(v)] = (r, m, x, bool(a))
    assert got.keys() == ref.keys()
    assert got == ref


@pytest.mark.parametrize("seed", [5, 6])
def test_stored_tables_are_the_owned_ones_up_to_alpha_max(client, seed):
    """What a tile stores, over all tiles: the cells owned (lowest vertex in the core) with
    radius <= alpha_max, once each, radii bit for bit; the edges with a core vertex and entry
    value <= alpha_max, intervals bit for bit; nothing else (no cell table for point
    location, no part files: both gone once the tile is built)."""
    from alphashape3d_plugins import _kernel

    pts = random_cloud(3000, seed=seed)
    am = 0.075
    t = _kernel.spectrum(pts)
    keep_t = t["tetra_rho"] <= am
    ref_t = dict(zip(map(tuple, np.sort(t["tetra_vertices"][keep_t], axis=1).tolist()),
                     t["tetra_rho"][keep_t].tolist(), strict=True))
    elow = np.where(t["edge_attached"], t["edge_mu"], t["edge_rho"])
    etop = np.where(t["edge_on_hull"] | (t["edge_Mu"] > am), np.inf, t["edge_Mu"])
    keep_e = elow <= am
    ref_e = dict(zip(map(tuple, t["edge_vertices"][keep_e].tolist()), zip(
        elow[keep_e].tolist(), np.where(t["edge_mu"] > am, np.inf, t["edge_mu"])[keep_e].tolist(),
        etop[keep_e].tolist(), t["edge_attached"][keep_e].tolist(), strict=True), strict=True))
    got_t: dict = {}
    got_e: dict = {}
    with TiledAlphaSpectrum(pts, am, tiles=(2, 3, 2), client=client) as ts:
        assert not (ts.workdir / "part").exists() or not any((ts.workdir / "part").iterdir())
        for k in range(ts.n_tiles):
            d = worker.tile_dir(ts.workdir, k)
            assert not (d / "tv.npy").exists()
            ids, core, ct, crho, ev = (np.load(d / f"{n}.npy")
                                       for n in ("ids", "core", "ct", "crho", "ev"))
            assert core[ct.min(axis=1)].all()
            for v, r in zip(np.sort(ids[ct], axis=1).tolist(), crho.tolist(), strict=True):
                assert tuple(v) not in got_t
                got_t[tuple(v)] = r
            assert core[ev].any(axis=1).all()
            att, lo, mu, big = worker.intervals(d, "e")
            for v, *iv in zip(ids[ev].tolist(), lo.tolist(), mu.tolist(), big.tolist(),
                              att.tolist(), strict=True):
                assert got_e.get(tuple(v), tuple(iv)) == tuple(iv)  # a halo edge: the same
                got_e[tuple(v)] = tuple(iv)
        # contains() triangulates a tile again (all its cells), then keeps them
        s = ts.at(am)
        q = np.random.default_rng(seed).random((300, 3))
        np.testing.assert_array_equal(s.contains(q), AlphaSpectrum(pts, backend="cgal").at(
            am).contains(q))
        assert all((worker.tile_dir(ts.workdir, k) / "tv.npy").exists()
                   for k in np.unique(ts.grid.core_tile(q)))
        np.testing.assert_array_equal(s.contains(q), ts.at(am).contains(q))
    assert got_t == ref_t
    assert got_e == ref_e


def test_at_alpha_max_and_just_below(client):
    """alpha_max the double just above a cell's radius r: at alpha_max the cell (and every
    simplex entering at r) is in the shape, at the double just below (r itself) it is not;
    values equal to r are at most alpha_max, so the tiles store them."""
    pts = random_cloud(2500, seed=21)
    spec = AlphaSpectrum(pts, backend="cgal")
    from alphashape3d_plugins import _kernel

    rho = np.sort(_kernel.spectrum(pts)["tetra_rho"])
    am = float(np.nextafter(rho[np.searchsorted(rho, 0.07)], np.inf))
    with TiledAlphaSpectrum(pts, am, tiles=(2, 2, 1), client=client) as ts:
        for a in (am, float(np.nextafter(am, 0.0))):
            assert_same(ts.at(a), spec.at(a), pts, np.random.default_rng(4))


def test_build_retry_and_workdir_reuse(client, tmp_path):
    """A tile built once (part files gone) is not built again: a retry returns its summary;
    a second spectrum in the same work directory starts afresh (the first one's tiles and
    shapes are not reused)."""
    a, b = random_cloud(1500, seed=31), random_cloud(1800, seed=32)
    with TiledAlphaSpectrum(a, 0.09, tiles=(2, 1, 1), client=client, workdir=tmp_path) as ts:
        grid = ts.grid.to_dict()
        before = dict(ts.tile_summaries)
        assert not any((tmp_path / "part").iterdir())
        again = worker.build_tile(str(tmp_path), 1, grid, 0.09)
        assert again == json.loads(json.dumps(before[1]))
        assert_same(ts.at(0.09), AlphaSpectrum(a, backend="cgal").at(0.09), a,
                    np.random.default_rng(5))
    with TiledAlphaSpectrum(b, 0.09, tiles=(2, 1, 1), client=client, workdir=tmp_path) as ts:
        assert_same(ts.at(0.09), AlphaSpectrum(b, backend="cgal").at(0.09), b,
                    np.random.default_rng(5))


# ---------------------------------------------------------------------------------- sources
def _write_las(laspy, pts, paths):
    """``pts`` split over LAS/LAZ ``paths`` (0.1 mm scale); returns the points as decoded."""
    for part, path in zip(np.array_split(pts, len(paths)), paths, strict=True):
        header = laspy.LasHeader(point_format=3, version="1.2")
        header.scales = np.array([1e-4, 1e-4, 1e-4])
        header.offsets = np.array([0.0, 0.0, 0.0])
        las = laspy.LasData(header)
        las.x, las.y, las.z = part[:, 0], part[:, 1], part[:, 2]
        las.write(path)
    return np.concatenate([np.stack([np.asarray(f.x), np.asarray(f.y), np.asarray(f.z)], 1)
                           for f in (laspy.read(p) for p in paths)])


def test_las_and_laz(client, tmp_path):
    laspy = pytest.importorskip("laspy")
    pts = clustered_cloud(4)
    paths = [tmp_path / "part0.las", tmp_path / "part1.laz"]
    decoded = _write_las(laspy, pts, paths)
    spec = AlphaSpectrum(decoded, backend="cgal")
    with TiledAlphaSpectrum(paths, 0.15, tiles=(2, 2, 1), client=client) as ts:
        assert ts.n_points == len(decoded)
        assert_same(ts.at(0.1), spec.at(0.1), decoded, np.random.default_rng(1))


@pytest.mark.parametrize("header", ["loose", "too_small"])
def test_las_header_box(client, tmp_path, caplog, header):
    """LAS/LAZ files are decoded once: the grid is laid over the headers' box and the
    binning pass checks it. A loose box (larger than the points) is kept; one that misses
    points is caught and the points binned again on their own box. Either way the bounds
    are the points' and the shape is the monolithic one."""
    import struct

    laspy = pytest.importorskip("laspy")
    pts = clustered_cloud(6)
    paths = [tmp_path / "a.las", tmp_path / "b.laz"]
    decoded = _write_las(laspy, pts, paths)
    for path in paths:  # the public header's Max X, Min X, ..., Min Z (LAS 1.2, offset 179)
        with open(path, "r+b") as fh:
            fh.seek(179)
            mx, mn, my, mny, mz, mnz = struct.unpack("<6d", fh.read(48))
            if header == "loose":
                vals = (mx + 1.0, mn - 2.0, my + 0.5, mny - 0.25, mz + 3.0, mnz - 1.0)
            else:
                vals = (0.5 * (mx + mn), mn, my, mny, mz, mnz)
            fh.seek(179)
            fh.write(struct.pack("<6d", *vals))
    spec = AlphaSpectrum(decoded, backend="cgal")
    with caplog.at_level("WARNING", logger="alphashape3d_plugins.tiled"):
        with TiledAlphaSpectrum(paths, 0.15, tiles=(2, 2, 1), client=client) as ts:
            np.testing.assert_array_equal(ts.bounds[0], decoded.min(axis=0))
            np.testing.assert_array_equal(ts.bounds[1], decoded.max(axis=0))
            assert ts.tile_points.sum() >= len(decoded)
            assert_same(ts.at(0.12), spec.at(0.12), decoded, np.random.default_rng(6))
    assert ("binning again" in caplog.text) == (header == "too_small")


def test_memmap_and_dask_array(client, tmp_path):
    import dask.array as da

    pts = random_cloud(2500, seed=8)
    path = tmp_path / "pts.npy"
    np.save(path, pts)
    mono = AlphaSpectrum(pts, backend="cgal").at(0.06)
    for src in (str(path), np.load(path, mmap_mode="r"), da.from_array(pts, chunks=(700, 3))):
        with TiledAlphaSpectrum(src, 0.06, tiles=(2, 1, 2), client=client) as ts:
            s = ts.at(0.06)
            assert s.volume == pytest.approx(mono.volume, rel=1e-12)
            np.testing.assert_array_equal(s.components, mono.components)


@pytest.mark.parametrize("kind", ["npy", "las"])
def test_partition_by_the_workers_in_many_pieces(client, tmp_path, monkeypatch, kind):
    """A source the workers read by path (.npy, LAS/LAZ files) is binned a piece per task;
    with many small pieces (some within one file, across two files) the tiles hold the same
    points in the same order as the client's streamed pass: the same shape."""
    import importlib

    # the module (``tiled.partition`` is also the name of its function, re-exported)
    part = importlib.import_module("alphashape3d_plugins.tiled.partition")

    pts = clustered_cloud(11)
    if kind == "npy":
        path = tmp_path / "pts.npy"
        np.save(path, pts)
        source: object = str(path)
        decoded = pts
    else:
        laspy = pytest.importorskip("laspy")
        source = [tmp_path / "p0.laz", tmp_path / "p1.laz"]
        decoded = _write_las(laspy, pts, source)
    monkeypatch.setattr(part, "CHUNK", 97)  # pieces of 97 rows (the last of a file shorter)
    pieces = part.open_source(source).pieces()
    assert pieces is not None and len(pieces) > 10
    mono = AlphaSpectrum(decoded, backend="cgal")
    with TiledAlphaSpectrum(source, 0.12, tiles=(2, 2, 2), client=client) as ts:
        assert ts.n_points == len(decoded)
        np.testing.assert_array_equal(ts.bounds[0], decoded.min(axis=0))
        np.testing.assert_array_equal(ts.bounds[1], decoded.max(axis=0))
        for alpha in (0.06, 0.12):
            assert_same(ts.at(alpha), mono.at(alpha), decoded, np.random.default_rng(2))


@pytest.mark.parametrize("shape, n", [((4, 5, 2), 3000), ((3, 1, 1), 500),
                                      ((34, 33, 30), 400)])  # (the last: > 2**15 tiles)
def test_bin_block_puts_each_point_in_every_grown_box_in_input_order(tmp_path, shape, n):
    """Against the definition: tile (i, j, k) holds a point when, on every axis, its core
    interval grown by the halo (closed) holds the coordinate; each tile's file lists those
    points in input order, with their global indices."""
    from alphashape3d_plugins.tiled.partition import TileGrid, bin_block, tile_parts

    rng = np.random.default_rng(sum(shape))
    pts = rng.random((n, 3))
    pts[: n // 10] = np.round(pts[: n // 10] * 4) / 4  # on tile planes (and their halos)
    planes = tuple(np.linspace(0.0, 1.0, c + 1) for c in shape)
    grid = TileGrid(planes, 0.3 / max(shape))
    first = 1000
    counts = bin_block(pts, first, grid, tmp_path, 0)
    member = [(p[:-1][None, :] - grid.halo <= pts[:, a, None])
              & (pts[:, a, None] <= p[1:][None, :] + grid.halo) for a, p in enumerate(planes)]
    holds = (member[0][:, :, None, None] & member[1][:, None, :, None]
             & member[2][:, None, None, :]).reshape(n, -1)
    for k in range(grid.n_tiles):
        want = np.flatnonzero(holds[:, k])
        parts = tile_parts(tmp_path, k)
        assert counts.get(k, 0) == len(want)
        if not len(want):
            assert not parts
            continue
        (xyz, ids), = parts
        np.testing.assert_array_equal(np.fromfile(ids, dtype="<i8"), want + first)
        np.testing.assert_array_equal(np.fromfile(xyz, dtype="<f8").reshape(-1, 3), pts[want])


def test_empty_tile_and_tile_of_few_points(client):
    """A dense blob in one corner, three points alone in another tile (with a singular edge
    and an isolated point), tiles in between empty."""
    rng = np.random.default_rng(9)
    blob = rng.random((800, 3)) * 0.3
    lonely = np.array([[2.9, 2.9, 2.9], [2.95, 2.9, 2.9], [2.9, 2.2, 2.95]])
    pts = np.concatenate([blob, lonely, [[3.0, 0.0, 0.0]]])
    spec = AlphaSpectrum(pts, backend="cgal")
    with TiledAlphaSpectrum(pts, 0.1, tiles=(3, 3, 3), client=client) as ts:
        counts = ts.tile_points
        assert (counts == 0).any() and ((counts > 0) & (counts < 4)).any()
        for a in (0.04, 0.1):
            assert_same(ts.at(a), spec.at(a), pts, np.random.default_rng(2))


# ---------------------------------------------------------------------------------- errors
def test_refusals(client):
    pts = random_cloud(500)
    with pytest.raises(ValueError, match="scipy"):
        TiledAlphaSpectrum(pts, 0.1, backend="scipy", client=client)
    with TiledAlphaSpectrum(pts, 0.1, tiles=(2, 1, 1), client=client) as ts:
        ts.at(0.1)
        with pytest.raises(ValueError, match="alpha_max"):
            ts.at(0.1000001)
    with pytest.raises(ValueError, match="shape"):
        TiledAlphaSpectrum(np.zeros((10, 2)), 0.1, client=client)
    with pytest.raises(ValueError, match="finite"):
        TiledAlphaSpectrum(np.full((10, 3), np.nan), 0.1, client=client)


def test_warns_when_halos_hold_most_points(client):
    with pytest.warns(RuntimeWarning, match="AlphaSpectrum"):
        with TiledAlphaSpectrum(random_cloud(600), 0.4, tiles=(3, 3, 3), client=client):
            pass


@pytest.mark.parametrize("killed", [(1, 5), (0, 3), (2, 6)])
def test_worker_killed_in_the_middle(client, tmp_path, killed):
    """Both workers die, each at the start of one build; the tiles they had finished lose
    their results with them (status "lost": the scheduler runs them again, the map waits)."""
    pts = random_cloud(3000, seed=12)
    for k in killed:
        (tmp_path / f"kill-{k}").touch()
    pids_before = set(client.run(os.getpid).values())
    mono = AlphaSpectrum(pts, backend="cgal").at(0.06)
    with TiledAlphaSpectrum(pts, 0.06, tiles=(2, 2, 2), client=client, workdir=tmp_path) as ts:
        assert not any((tmp_path / f"kill-{k}").exists() for k in killed)
        assert_same(ts.at(0.06), mono, pts, np.random.default_rng(3))
    client.wait_for_workers(2)
    assert set(client.run(os.getpid).values()) != pids_before  # workers did die


def test_a_tile_that_fails_twice_is_named(client, tmp_path, monkeypatch):
    pts = random_cloud(800, seed=13)
    (tmp_path / "part").mkdir()
    # A corrupt tile file: the build raises on every attempt.
    with pytest.raises(TileError, match="tile 3"):
        ts = TiledAlphaSpectrum.__new__(TiledAlphaSpectrum)
        _corrupt_build(ts, pts, client, tmp_path)


def _corrupt_build(ts, pts, client, workdir):
    from alphashape3d_plugins.tiled import _Run, partition
    from alphashape3d_plugins.tiled.partition import choose_grid, halo_width, open_source

    src = open_source(pts)
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    grid = choose_grid(lo, hi, len(pts), halo_width(0.05, lo, hi), tiles=(2, 2, 1),
                       tile_points=None)
    partition(src, grid, workdir)
    xyz = workdir / "part" / "000003" / "000000.xyz"
    with open(xyz, "ab") as fh:
        fh.write(b"\x00" * 8)  # no longer a whole number of points
    _Run(client, None).map("build", worker.build_tile, list(range(4)), str(workdir),
                           grid.to_dict(), 0.05)


def _read_ply(path):
    """Vertices (x, y, z, input_index) and faces of the tiled writer's binary PLY."""
    data = path.read_bytes()
    end = data.index(b"end_header\n") + len(b"end_header\n")
    head = data[:end].decode().split("\n")
    nv = int(next(h for h in head if h.startswith("element vertex")).split()[-1])
    nf = int(next(h for h in head if h.startswith("element face")).split()[-1])
    vert = np.frombuffer(data, dtype=[("x", "<f8"), ("y", "<f8"), ("z", "<f8"),
                                      ("i", "<i8")], count=nv, offset=end)
    faces = np.frombuffer(data, dtype=[("n", "u1"), ("v", "<i4", (3,))], count=nf,
                          offset=end + vert.nbytes)
    assert end + vert.nbytes + faces.nbytes == len(data)
    assert (faces["n"] == 3).all()
    return vert, faces["v"].astype(np.int64)


@pytest.mark.parametrize("range_points", [None, 37, 1000])
def test_write_ply_streamed(client, tmp_path, monkeypatch, range_points):
    if range_points is not None:  # several ranges of ids in the vertex pass, some empty
        monkeypatch.setattr(tiled, "PLY_RANGE_POINTS", range_points)
    pts = clustered_cloud(5)
    with TiledAlphaSpectrum(pts, 0.15, tiles=(2, 2, 2), client=client) as ts:
        s = ts.at(0.12)
        path = s.write_ply(tmp_path / "shape.ply")
        assert not list(ts.workdir.glob("ply-*"))  # its pieces are removed
        m = s.mesh(manifold=False)
    vert, faces = _read_ply(path)
    assert len(faces) == m.n_faces and len(vert) == m.n_vertices
    np.testing.assert_array_equal(np.c_[vert["x"], vert["y"], vert["z"]], pts[vert["i"]])
    np.testing.assert_array_equal(_face_set(vert["i"][faces]),
                                  _face_set(m.vertex_ids[m.faces]))


def test_manifold_mesh_matches(client):
    pts = clustered_cloud(6)
    mono = AlphaSpectrum(pts, backend="cgal").at(0.1)
    with TiledAlphaSpectrum(pts, 0.1, tiles=(2, 2, 2), client=client) as ts:
        mt = ts.at(0.1).mesh()
    mm = mono.mesh()
    assert mt.n_faces == mm.n_faces and mt.n_vertices == mm.n_vertices
    assert mt.is_manifold == mm.is_manifold
    np.testing.assert_array_equal(_face_set(mt.vertex_ids[mt.faces]),
                                  _face_set(mm.vertex_ids[mm.faces]))
    assert mt.volume == pytest.approx(mm.volume, rel=1e-9)


class _UI:
    """The part of the CLI's terminal object compute_tiled uses."""

    def __init__(self):
        self.lines, self.notes, self.timings = [], [], {}

    def out(self, text=""):
        self.lines.append(text)

    def note(self, text):
        self.notes.append(text)

    def progress(self, label, done, total):
        self.notes.append(f"{label} {done}/{total}")

    def stage(self, key, label):
        import contextlib

        return contextlib.nullcontext()


def test_cli_compute_tiled(client, tmp_path):
    import json
    from types import SimpleNamespace

    from alphashape3d_plugins.tiled.cli import compute_tiled

    pts = clustered_cloud(7)
    np.save(tmp_path / "pts.npy", pts)
    args = SimpleNamespace(input=str(tmp_path / "pts.npy"), alpha=[0.08, 0.12],
                           output=str(tmp_path / "shape.ply"),
                           report=str(tmp_path / "report.json"), mode="regularized",
                           workers=None, scheduler=client.scheduler.address,
                           workdir=str(tmp_path / "work"))
    ui = _UI()
    assert compute_tiled(args, ui) == 0
    rep = json.loads((tmp_path / "report.json").read_text())
    spec = AlphaSpectrum(pts, backend="cgal")
    for shape, a in zip(rep["shapes"], (0.08, 0.12), strict=True):
        mono = spec.at(a)
        assert shape["volume"] == pytest.approx(mono.volume, rel=1e-12)
        assert shape["n_components"] == mono.n_components
        vert, faces = _read_ply(tmp_path / f"shape_alpha{a:g}.ply")
        assert len(faces) == mono.mesh(manifold=False).n_faces
    assert any(n.startswith("build") for n in ui.notes)
    assert len(ui.lines) == 2


def test_grid_from_memory():
    """The default grid: tiles (halo included, uniform estimate) within the budget, at
    least one per worker, slabs when the cloud is small against the budget."""
    from alphashape3d_plugins.tiled.partition import (
        choose_grid,
        estimate_tiles,
        tile_points_for_memory,
    )

    budget = tile_points_for_memory(2e9)
    assert 3e5 < budget < 6e5
    assert tile_points_for_memory(None) > 0
    lo, hi = np.zeros(3), np.ones(3)
    for n, halo, workers in ((1_000_000, 0.06, 2), (10_000_000, 0.028, 2),
                             (10_000_000, 0.028, 64), (600_000, 0.07, 2)):
        g = choose_grid(lo, hi, n, halo, tiles=None, tile_points=budget, n_workers=workers)
        biggest, _ = estimate_tiles(hi - lo, n, halo, np.array([g.shape]))
        assert biggest[0] <= budget
        assert g.n_tiles >= workers
    # half the budget's worth of points on 2 workers: two slabs, not a 3-d grid
    g = choose_grid(lo, hi, budget, 0.02, tiles=None, tile_points=budget, n_workers=2)
    assert sorted(g.shape) == [1, 1, 2]
    # a flat (2.5D) cloud is never cut along its thin axis
    g = choose_grid(lo, np.array([1000.0, 1000.0, 5.0]), 10_000_000, 2.0, tiles=None,
                    tile_points=budget, n_workers=2)
    assert g.shape[2] == 1


def test_default_grid_equals_monolithic(client):
    """The grid chosen from a point budget (tiles=None) gives the same shape."""
    pts = random_cloud()
    spec = AlphaSpectrum(pts, backend="cgal")
    with TiledAlphaSpectrum(pts, 0.08, tile_points=len(pts) // 3, client=client) as ts:
        assert ts.n_tiles >= 2
        assert max(ts.tile_points) <= len(pts) // 3 * 1.5  # the uniform estimate, roughly
        assert_same(ts.at(0.08), spec.at(0.08), pts, np.random.default_rng(3))


def test_cli_compute_tiled_end_to_end(tmp_path, capsys):
    """``alphashape3d compute X.npy --tiled``: its own LocalCluster, several alphas, the
    report and the streamed PLYs equal the monolithic shape; spacings are refused."""
    import json

    from alphashape3d_plugins import cli

    pts = clustered_cloud(3)
    path = tmp_path / "pts.npy"
    np.save(path, pts)
    code = cli.main(["compute", "-q", str(path), "-a", "0.08", "0.12", "--tiled",
                     "--workers", "2", "-o", str(tmp_path / "s.ply"),
                     "--report", str(tmp_path / "r.json")])
    assert code == 0, capsys.readouterr().err
    report = json.loads((tmp_path / "r.json").read_text())
    mono = AlphaSpectrum(pts, backend="cgal")
    assert [s["alpha"] for s in report["shapes"]] == [0.08, 0.12]
    for summ in report["shapes"]:
        shape = mono.at(summ["alpha"])
        assert summ["volume"] == pytest.approx(shape.volume, rel=1e-12)
        assert summ["n_components"] == shape.n_components
        vert, faces = _read_ply(Path(summ["output"]))
        m = shape.mesh(manifold=False)
        np.testing.assert_array_equal(_face_set(vert["i"][faces]),
                                      _face_set(m.vertex_ids[m.faces]))
    code = cli.main(["compute", "-q", str(path), "-a", "3x", "--tiled", "--workers", "2"])
    assert code == cli.EXIT_USAGE and "--tiled needs radii" in capsys.readouterr().err
