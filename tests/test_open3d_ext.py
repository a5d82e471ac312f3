"""open3d_ext against open3d's own ``create_from_point_cloud_alpha_shape`` on the same clouds and
alphas: the same triangles (as triples of input points); ours oriented outward, with float64
vertices; singular sheets and watertight manifolds on request; the patch; degenerate input."""

from __future__ import annotations

import os
import runpy
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

o3d = pytest.importorskip("open3d")

import open3d_ext  # noqa: E402
from alphashape3d_plugins import INTERIOR, AlphaSpectrum  # noqa: E402
from alphashape3d_plugins.convert import from_open3d  # noqa: E402
from open3d_ext import AlphaShapes, create_from_point_cloud_alpha_shape  # noqa: E402

from .helpers import fibonacci_sphere  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


# ----------------------------------------------------------------------------- clouds
def _cube(rng: np.random.Generator) -> np.ndarray:
    return rng.random((1500, 3))


def _noisy_sphere(rng: np.random.Generator) -> np.ndarray:
    v = rng.normal(size=(1500, 3))
    return v / np.linalg.norm(v, axis=1, keepdims=True) * (1 + 0.02 * rng.normal(size=(1500, 1)))


def _clusters(rng: np.random.Generator) -> np.ndarray:
    centres = np.array([[0, 0, 0], [3, 0, 0], [0, 2.5, 1.0]])
    return np.concatenate([c + rng.normal(scale=0.4, size=(500, 3)) for c in centres])


def _pcd(points: np.ndarray, *, colors: bool = True) -> object:
    # a copy: open3d refuses read-only arrays (AlphaSpectrum makes its input read-only)
    pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(np.array(points)))
    if colors:
        rng = np.random.default_rng(1)
        pcd.colors = o3d.utility.Vector3dVector(rng.random((len(points), 3)))
        pcd.normals = o3d.utility.Vector3dVector(rng.normal(size=(len(points), 3)))
    return pcd


def _safe_alphas(rho: np.ndarray, quantiles: list[float]) -> list[float]:
    """Alphas at the given quantiles of the tetrahedra's circumradii, moved to the middle of
    the gap between two consecutive radii: never a tie, with a margin far above rounding."""
    r = np.unique(rho)
    out = []
    for q in quantiles:
        k = int(np.clip(q * (len(r) - 1), 0, len(r) - 2))
        while (r[k + 1] - r[k]) < 1e-7 * r[k + 1]:
            k += 1
        out.append(float(0.5 * (r[k] + r[k + 1])))
    return out


def _triples(mesh: object, points: np.ndarray) -> set[tuple[int, int, int]]:
    """Triangles of an open3d mesh as sorted triples of input rows (matched by coordinates:
    open3d's vertices are only the used ones, rounded to float32)."""
    from scipy.spatial import cKDTree

    v = np.asarray(mesh.vertices)  # type: ignore[attr-defined]
    tri = np.asarray(mesh.triangles)  # type: ignore[attr-defined]
    if len(tri) == 0:
        return set()
    dist, idx = cKDTree(points).query(v)
    assert dist.max() <= 1e-6 * max(1.0, float(np.abs(points).max()))
    return set(map(tuple, np.sort(idx[tri], axis=1).tolist()))


@pytest.fixture(scope="module")
def tori(rref):  # type: ignore[no-untyped-def]
    return rref.points


CLOUDS = {"cube": _cube, "noisy_sphere": _noisy_sphere, "clusters": _clusters}


# ----------------------------------------------------------------------------- same triangles
@pytest.mark.parametrize("name", [*CLOUDS, "tori"])
def test_same_triangles_as_open3d(name, tori):  # type: ignore[no-untyped-def]
    points = tori if name == "tori" else CLOUDS[name](np.random.default_rng(0))
    pcd = _pcd(points)
    shapes = AlphaShapes(pcd, backend="scipy")
    alphas = _safe_alphas(shapes.spectrum.tetrahedra.rho, [0.01, 0.2, 0.5, 0.8, 0.99, 0.9999])
    exact = {tuple(p) for p in points.tolist()}
    non_manifold = 0
    for alpha in alphas:
        theirs = open3d_ext.open3d_alpha_shape(pcd, alpha)
        ours = shapes.mesh(alpha)
        assert _triples(ours, points) == _triples(theirs, points), alpha
        non_manifold += not (theirs.is_edge_manifold() and theirs.is_vertex_manifold())
        # Precision: our vertices are input points, bit for bit; open3d's are float32-rounded.
        assert {tuple(p) for p in np.asarray(ours.vertices).tolist()} <= exact
        # Orientation: outward faces give the solid's volume by the divergence theorem
        # (also where the boundary is not a manifold); open3d's faces are unoriented.
        assert from_open3d(ours).volume == pytest.approx(shapes.volume(alpha), rel=1e-9)
        # Attributes carried as open3d carries them.
        ov = from_open3d(ours)
        rows = _rows(np.asarray(ours.vertices), points)
        np.testing.assert_array_equal(ov.vertex_colors, np.asarray(pcd.colors)[rows])
        np.testing.assert_array_equal(ov.vertex_normals, np.asarray(pcd.normals)[rows])
    if name in ("tori", "cube"):
        assert non_manifold > 0  # the comparison covers alphas where open3d is non-manifold


def _rows(vertices: np.ndarray, points: np.ndarray) -> np.ndarray:
    from scipy.spatial import cKDTree

    dist, idx = cKDTree(points).query(vertices)
    assert (dist == 0).all()
    return idx


def test_open3d_rounds_vertices_we_do_not():  # type: ignore[no-untyped-def]
    rng = np.random.default_rng(2)
    points = rng.random((600, 3)) * 10 + np.array([1e3, -2e3, 5e2])
    pcd = _pcd(points, colors=False)
    alpha = _safe_alphas(AlphaSpectrum(points, backend="scipy").tetrahedra.rho, [0.9])[0]
    theirs = np.asarray(open3d_ext.open3d_alpha_shape(pcd, alpha).vertices)
    ours = np.asarray(create_from_point_cloud_alpha_shape(pcd, alpha, backend="scipy").vertices)
    exact = {tuple(p) for p in points.tolist()}
    assert {tuple(p) for p in ours.tolist()} <= exact
    assert not {tuple(p) for p in theirs.tolist()} <= exact  # open3d's are float32


def test_translation_invariant_where_open3d_is_not():  # type: ignore[no-untyped-def]
    q = np.random.default_rng(0).random((2000, 3)) * 10
    ref = _triples(create_from_point_cloud_alpha_shape(_pcd(q, colors=False), 2.0), q)
    assert ref == _triples(open3d_ext.open3d_alpha_shape(_pcd(q, colors=False), 2.0), q)
    for shift in (1e4, 1e5):
        p = q + shift
        assert _triples(create_from_point_cloud_alpha_shape(_pcd(p, colors=False), 2.0), p) == ref
        # open3d's radii come from determinants of absolute coordinates: wrong out here
        assert _triples(open3d_ext.open3d_alpha_shape(_pcd(p, colors=False), 2.0), p) != ref


# ----------------------------------------------------------------------------- the paper's tori
@pytest.mark.parametrize("alpha", [0.15, 0.3, 0.5])
def test_tori_manifold_where_open3d_is_not(tori, alpha):  # type: ignore[no-untyped-def]
    pcd = _pcd(tori, colors=False)
    theirs = open3d_ext.open3d_alpha_shape(pcd, alpha)
    assert not (theirs.is_edge_manifold() and theirs.is_vertex_manifold())
    shapes = AlphaShapes(pcd, backend="scipy")
    assert _triples(shapes.mesh(alpha), tori) == _triples(theirs, tori)
    ours = shapes.mesh(alpha, manifold=True)
    neutral = from_open3d(ours)
    assert neutral.is_watertight and neutral.is_manifold and neutral.is_winding_consistent
    assert ours.is_edge_manifold(allow_boundary_edges=False) and ours.is_vertex_manifold()
    assert ours.is_orientable()
    assert neutral.volume == pytest.approx(shapes.volume(alpha), rel=1e-12)
    if alpha == 0.3:
        assert neutral.volume == pytest.approx(14.680245377293739, rel=1e-12)


# ----------------------------------------------------------------------------- general mode
def test_general_mode_closes_an_exact_sphere_sample():  # type: ignore[no-untyped-def]
    points = fibonacci_sphere(2000)
    pcd = _pcd(points, colors=False)
    shapes = AlphaShapes(pcd, backend="scipy")
    for alpha in (0.3, 0.7):
        assert len(open3d_ext.open3d_alpha_shape(pcd, alpha).triangles) == 0
        assert len(shapes.mesh(alpha).triangles) == 0  # regularized: no solid either
        sheet = from_open3d(shapes.mesh(alpha, mode="general"))
        assert sheet.is_watertight and sheet.is_manifold and sheet.is_winding_consistent
        assert sheet.n_faces == 2 * 2000 - 4  # a closed triangulated sphere on all points
        assert sheet.euler_characteristic == 2
        assert sheet.area == pytest.approx(4 * np.pi, rel=5e-3)
        assert sheet.volume == pytest.approx(4 / 3 * np.pi, rel=5e-3)  # outward sheet


# ----------------------------------------------------------------------------- tensor, reuse
def test_tensor_input_gives_tensor_mesh(tori):  # type: ignore[no-untyped-def]
    legacy = _pcd(tori)
    tensor = o3d.t.geometry.PointCloud.from_legacy(legacy, o3d.core.float64)
    out = create_from_point_cloud_alpha_shape(tensor, 0.3, backend="scipy")
    assert type(out).__name__ == "TriangleMesh" and ".t." in type(out).__module__
    ref = create_from_point_cloud_alpha_shape(legacy, 0.3, backend="scipy")
    leg = out.to_legacy()
    np.testing.assert_array_equal(np.asarray(leg.vertices), np.asarray(ref.vertices))
    np.testing.assert_array_equal(np.asarray(leg.triangles), np.asarray(ref.triangles))
    ids = out.vertex["input_index"].numpy()
    assert ids.shape == (len(ids), 1)  # open3d's per-element scalar: an (N, 1) column
    ids = ids.ravel()
    np.testing.assert_array_equal(out.vertex.positions.numpy(), tori[ids])
    assert set(np.unique(out.triangle["em_class"].numpy())) == {2}
    assert (out.triangle["alpha"].numpy() < 0.3).all()
    f32 = o3d.t.geometry.PointCloud(o3d.core.Tensor(tori.astype(np.float32)))
    m32 = create_from_point_cloud_alpha_shape(f32, 0.3, backend="scipy")
    assert m32.vertex.positions.dtype == o3d.core.float32  # open3d: dtypes follow the input
    assert m32.triangle.indices.dtype == o3d.core.int64
    assert len(m32.triangle.indices) > 0
    ids32 = m32.vertex["input_index"].numpy().ravel()
    # float32 -> float64 -> float32 is exact: the positions are the cloud's own values
    assert m32.vertex.positions.numpy().tobytes() == tori.astype(np.float32)[ids32].tobytes()


def _tensor_mesh(tori, dtype):  # type: ignore[no-untyped-def]
    cloud = o3d.t.geometry.PointCloud(o3d.core.Tensor(tori.astype(dtype)))
    return create_from_point_cloud_alpha_shape(cloud, 0.3, backend="scipy", manifold=True)


@pytest.mark.parametrize("dtype", [np.float32, np.float64])
def test_tensor_mesh_in_open3d_tensor_ops(tori, dtype, capfd):  # type: ignore[no-untyped-def]
    """What an open3d tensor user does next: ray casting, fill_holes, attribute columns."""
    mesh = _tensor_mesh(tori, dtype)
    for attrs in (mesh.vertex, mesh.triangle):
        for key in ("component", "input_index", "alpha", "em_class"):
            if key in attrs:
                assert attrs[key].shape[1] == 1, key  # (N, 1), not 1-D
    capfd.readouterr()
    filled = mesh.fill_holes()
    err = capfd.readouterr()
    assert "ndim" not in err.out + err.err
    assert len(filled.triangle.indices) >= len(mesh.triangle.indices)
    if dtype is np.float32:  # RaycastingScene takes Float32 positions only
        scene = o3d.t.geometry.RaycastingScene()
        scene.add_triangles(mesh)
        rng = np.random.default_rng(0)
        lo, hi = tori.min(axis=0), tori.max(axis=0)
        queries = (lo + rng.random((2000, 3)) * (hi - lo)).astype(np.float32)
        far = scene.compute_distance(o3d.core.Tensor(queries)).numpy() > 1e-3
        queries = queries[far]  # off the surface: the inside test is well defined
        occ = scene.compute_occupancy(o3d.core.Tensor(queries)).numpy().astype(bool)
        ref = AlphaSpectrum(tori, backend="scipy").at(np.nextafter(0.3, 1)).contains(
            queries.astype(np.float64))
        assert len(queries) > 1000 and occ.any() and (occ == ref).all()
    else:  # a Float64 cloud keeps its coordinates bit-exact, as open3d keeps a Float64 cloud's
        assert mesh.vertex.positions.dtype == o3d.core.float64


def test_tensor_mesh_write_read_round_trip(tori, tmp_path):  # type: ignore[no-untyped-def]
    """``o3d.t.io``: npz keeps every triangle attribute and float64 positions; PLY keeps the
    triangles and positions rounded to float32 (open3d's tensor PLY writer stores float and
    no custom properties; docs/open3d.md)."""
    mesh = _tensor_mesh(tori, np.float64)
    path = str(tmp_path / "shape.npz")
    assert o3d.t.io.write_triangle_mesh(path, mesh)
    back = o3d.t.io.read_triangle_mesh(path)
    for key in ("indices", "alpha", "em_class", "component"):
        np.testing.assert_array_equal(back.triangle[key].numpy(), mesh.triangle[key].numpy())
        assert back.triangle[key].dtype == mesh.triangle[key].dtype
    np.testing.assert_array_equal(back.vertex.positions.numpy(), mesh.vertex.positions.numpy())
    ply = str(tmp_path / "shape.ply")
    assert o3d.t.io.write_triangle_mesh(ply, mesh)
    back = o3d.t.io.read_triangle_mesh(ply)
    np.testing.assert_array_equal(back.vertex.positions.numpy(),
                                  mesh.vertex.positions.numpy().astype(np.float32))
    np.testing.assert_array_equal(back.triangle.indices.numpy(), mesh.triangle.indices.numpy())


def test_tetra_mesh_and_pt_map_are_used(tori):  # type: ignore[no-untyped-def]
    pcd = _pcd(tori)
    tetra, pt_map = o3d.geometry.TetraMesh.create_from_point_cloud(pcd)
    fresh = AlphaShapes(pcd, backend="scipy")
    given = AlphaShapes(pcd, tetra, pt_map)
    assert given.spectrum.backend == "given"
    for alpha in (0.15, 0.3, 0.5):
        a = create_from_point_cloud_alpha_shape(pcd, alpha, tetra, pt_map)
        assert _triples(a, tori) == _triples(fresh.mesh(alpha), tori)
        assert _triples(a, tori) == _triples(open3d_ext.open3d_alpha_shape(
            pcd, alpha, tetra, pt_map), tori)
        assert given.volume(alpha) == pytest.approx(fresh.volume(alpha), rel=1e-12)
    # Without pt_map the vertices are matched to the cloud by coordinates.
    np.testing.assert_array_equal(
        np.asarray(create_from_point_cloud_alpha_shape(pcd, 0.3, tetra).triangles),
        np.asarray(create_from_point_cloud_alpha_shape(pcd, 0.3, tetra, pt_map).triangles))
    # The caller's cells define the complex: drop every other cell, and the shape is the one
    # open3d builds from those same cells, not the Delaunay one.
    sub = o3d.geometry.TetraMesh(tetra.vertices,
                                 o3d.utility.Vector4iVector(np.asarray(tetra.tetras)[::2]))
    for alpha in (0.3, 1.0):
        ours = _triples(create_from_point_cloud_alpha_shape(pcd, alpha, sub, pt_map), tori)
        assert ours == _triples(open3d_ext.open3d_alpha_shape(pcd, alpha, sub, pt_map), tori)
        assert ours != _triples(fresh.mesh(alpha), tori)


def test_spectrum_from_tetrahedra_matches_the_core(tori):  # type: ignore[no-untyped-def]
    """On qhull's own cells the stand-in gives the core's tables (guards its coupling)."""
    core = AlphaSpectrum(tori, backend="scipy")
    spec = open3d_ext.spectrum_from_tetrahedra(tori, core.tetrahedra.vertices[:, ::-1])
    for table in ("triangles", "edges"):
        ours, theirs = getattr(spec, table), getattr(core, table)
        key_o = np.lexsort(ours.vertices.T[::-1])
        key_t = np.lexsort(theirs.vertices.T[::-1])
        np.testing.assert_array_equal(ours.vertices[key_o], theirs.vertices[key_t])
        for f in ("on_hull", "attached", "rho", "mu", "Mu"):
            np.testing.assert_allclose(getattr(ours, f)[key_o], getattr(theirs, f)[key_t],
                                       rtol=1e-12, err_msg=f"{table}.{f}")
    for alpha in (0.15, 0.3, 0.5):
        a, b = spec.at(alpha), core.at(alpha)
        assert a.volume == pytest.approx(b.volume, rel=1e-12)
        assert a.n_components == b.n_components and a.betti == b.betti
        assert a.mesh().n_faces == b.mesh().n_faces
        q = np.random.default_rng(0).random((300, 3)) * 6 - 3
        np.testing.assert_array_equal(a.contains(q), b.contains(q))


# ----------------------------------------------------------------------------- the family
def test_alpha_shapes_family(tori):  # type: ignore[no-untyped-def]
    pcd = _pcd(tori)
    shapes = AlphaShapes(pcd, backend="scipy")
    alphas = [0.15, 0.3, 0.5]
    np.testing.assert_allclose(shapes.volume(alphas), [shapes.volume(a) for a in alphas],
                               rtol=1e-12)
    assert shapes.n_components(0.3) == 2 and list(shapes.n_components(alphas)) == [
        shapes.n_components(a) for a in alphas]
    best = shapes.optimal_alpha()
    assert shapes.n_components(best) == 1
    assert shapes.contains(pcd, best).all()  # every point in the solid (an o3d cloud)
    q = np.random.default_rng(3).random((500, 3)) * 6 - 3
    t = o3d.t.geometry.PointCloud(o3d.core.Tensor(q))
    np.testing.assert_array_equal(shapes.contains(t, 0.3), shapes.contains(q, 0.3))
    np.testing.assert_array_equal(shapes.contains(q, 0.3), shapes.at(0.3).contains(q))
    assert shapes.area(0.3) == pytest.approx(shapes.at(0.3).area)
    with pytest.raises(ValueError, match="positive finite"):
        shapes.mesh(-1.0)


def test_ties_follow_open3d(tori):  # type: ignore[no-untyped-def]
    """A tetrahedron whose circumradius equals alpha is in (open3d's r <= alpha)."""
    shapes = AlphaShapes(tori, backend="scipy")
    rho = shapes.spectrum.tetrahedra.rho
    t = int(np.argsort(rho)[len(rho) // 2])
    assert shapes.at(float(rho[t])).tetrahedra.state[t] == INTERIOR
    assert shapes.spectrum.at(float(rho[t])).tetrahedra.state[t] != INTERIOR  # core: strict


# ----------------------------------------------------------------------------- the patch
def test_install_uninstall_round_trip(tori):  # type: ignore[no-untyped-def]
    cls = o3d.geometry.TriangleMesh
    original = cls.__dict__["create_from_point_cloud_alpha_shape"]
    pcd = _pcd(tori, colors=False)
    assert not open3d_ext.is_installed()
    open3d_ext.install()
    try:
        open3d_ext.install()  # idempotent
        assert open3d_ext.is_installed()
        patched = cls.create_from_point_cloud_alpha_shape(pcd, 0.3)
        manifold = cls.create_from_point_cloud_alpha_shape(pcd, 0.3, manifold=True)
        assert manifold.is_edge_manifold() and manifold.is_vertex_manifold()
        builtin = open3d_ext.open3d_alpha_shape(pcd, 0.3)  # still reachable
        assert _triples(patched, tori) == _triples(builtin, tori)
        assert from_open3d(patched).volume == pytest.approx(14.680245377293739, rel=1e-9)
    finally:
        open3d_ext.uninstall()
    assert not open3d_ext.is_installed()
    assert cls.__dict__["create_from_point_cloud_alpha_shape"] is original
    with open3d_ext.installed():
        assert open3d_ext.is_installed()
    assert cls.__dict__["create_from_point_cloud_alpha_shape"] is original
    open3d_ext.uninstall()  # no-op when not installed


def test_import_patches_nothing():  # type: ignore[no-untyped-def]
    code = ("import open3d as o3d; d = dict(o3d.geometry.TriangleMesh.__dict__); "
            "import open3d_ext; "
            "assert o3d.geometry.TriangleMesh.__dict__['create_from_point_cloud_alpha_shape'] "
            "is d['create_from_point_cloud_alpha_shape']; "
            "assert not open3d_ext.is_installed(); print('OK')")
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT), os.environ.get(
        "PYTHONPATH", "")]))
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env,
                         timeout=120)
    assert res.returncode == 0 and "OK" in res.stdout, res.stderr


# ----------------------------------------------------------------------------- degenerate input
def test_degenerate_input_clear_error_or_valid_result():  # type: ignore[no-untyped-def]
    rng = np.random.default_rng(4)
    flat = np.c_[rng.random((200, 2)), np.zeros(200)]
    with pytest.raises(ValueError, match="coplanar"):
        create_from_point_cloud_alpha_shape(_pcd(flat, colors=False), 0.5)
    line = np.c_[np.linspace(0, 1, 50), np.zeros(50), np.zeros(50)]
    with pytest.raises(ValueError, match="collinear"):
        create_from_point_cloud_alpha_shape(_pcd(line, colors=False), 0.5)
    with pytest.raises(ValueError, match="at least 4"):
        create_from_point_cloud_alpha_shape(_pcd(rng.random((3, 3)), colors=False), 0.5)
    with pytest.raises(ValueError, match="positive finite"):
        create_from_point_cloud_alpha_shape(_pcd(rng.random((30, 3)), colors=False), 0.0)
    # A grid (every cell cospherical) with duplicates: a valid, closed result.
    g = np.stack(np.meshgrid(*[np.arange(5.0)] * 3), -1).reshape(-1, 3)
    grid = np.concatenate([g, g[:10]])
    mesh = from_open3d(create_from_point_cloud_alpha_shape(_pcd(grid, colors=False), 1.0,
                                                           manifold=True, backend="scipy"))
    assert mesh.is_watertight and mesh.volume == pytest.approx(64.0, rel=1e-12)


# ----------------------------------------------------------------------------- the example
def test_pipeline_example_runs(tmp_path, monkeypatch):  # type: ignore[no-untyped-def]
    monkeypatch.setenv("OPEN3D_PIPELINE_OUT", str(tmp_path))
    ns = runpy.run_path(str(ROOT / "docs" / "examples" / "open3d_pipeline.py"),
                        run_name="__main__")
    mesh = o3d.io.read_triangle_mesh(str(ns["OUT_MESH"]))
    assert len(mesh.triangles) > 0 and mesh.has_vertex_normals()
    assert mesh.is_edge_manifold() and mesh.is_vertex_manifold()


@pytest.mark.parametrize("bad", ["0.3", [True], True, [0.3, "0.4"], [[0.3]], np.nan, -1.0, 0.0])
def test_alpha_is_validated_by_the_core(bad):  # type: ignore[no-untyped-def]
    """open3d_ext checks alpha with the core's public check_alpha / check_alphas: no string
    or boolean read as a number (issue 13)."""
    pts = np.random.default_rng(0).random((60, 3))
    shapes = AlphaShapes(_pcd(pts), backend="scipy")
    for method in (shapes.volume, shapes.n_components):
        with pytest.raises(ValueError, match="alpha"):
            method(bad)
    if np.ndim(bad) == 0:
        with pytest.raises(ValueError, match="alpha"):
            create_from_point_cloud_alpha_shape(_pcd(pts), bad)
