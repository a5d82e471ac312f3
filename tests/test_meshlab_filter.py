"""meshlab_filter: the alpha shape as pymeshlab filters, checked with pymeshlab's own measures,
and compared honestly with MeshLab's ``generate_alpha_shape``."""

from __future__ import annotations

import math
import subprocess
import sys
import textwrap

import numpy as np
import pytest

pymeshlab = pytest.importorskip("pymeshlab")
meshlab_filter = pytest.importorskip("meshlab_filter")

from scipy.spatial import cKDTree  # noqa: E402

from alphashape3d_plugins import INTERIOR, REGULAR, SINGULAR, AlphaSpectrum  # noqa: E402
from meshlab_filter import (  # noqa: E402
    AlphaShapeFilterError,
    compute_alphashape3d_classification,
    generate_alphashape3d,
    get_alphashape3d_measures,
    get_alphashape3d_optimal_alpha,
)

from .helpers import ROOT, TORI, row_index, subprocess_env  # noqa: E402


def meshset(points: np.ndarray, name: str = "cloud") -> pymeshlab.MeshSet:
    ms = pymeshlab.MeshSet()
    ms.add_mesh(pymeshlab.Mesh(np.asarray(points, dtype=np.float64)), name)
    return ms


def sphere_points(n: int, seed: int) -> np.ndarray:
    x = np.random.default_rng(seed).normal(size=(n, 3))
    return x / np.linalg.norm(x, axis=1, keepdims=True)


@pytest.fixture(scope="module")
def tori_points() -> np.ndarray:
    path = TORI / "points.npy"
    if not path.exists():
        pytest.skip(f"reference tori not found at {path}")
    return np.load(path)


@pytest.fixture(scope="module")
def tori_spec(tori_points: np.ndarray) -> AlphaSpectrum:
    return AlphaSpectrum(tori_points)


@pytest.fixture(autouse=True)
def _fresh_cache():  # type: ignore[no-untyped-def]
    meshlab_filter.clear_cache()
    yield
    meshlab_filter.clear_cache()


# ----------------------------------------------------------------------------- our layer
@pytest.mark.parametrize("alpha", [0.3, 0.5])
def test_tori_layer_is_closed_two_manifold_with_our_volume(tori_points, tori_spec, alpha):
    ms = meshset(tori_points)
    out = generate_alphashape3d(ms, alpha=pymeshlab.PureValue(alpha))
    shape = tori_spec.at(alpha)
    assert ms.mesh_number() == 2 and ms.current_mesh_id() == out["mesh_id"] == 1
    assert out["source_mesh_id"] == 0
    topo = ms.get_topological_measures()
    assert topo["is_mesh_two_manifold"]
    assert topo["boundary_edges"] == 0
    assert topo["non_two_manifold_edges"] == 0 and topo["non_two_manifold_vertices"] == 0
    assert topo["unreferenced_vertices"] == 0
    assert topo["connected_components_number"] == shape.n_components == [2, 1][alpha == 0.5]
    geo = ms.get_geometric_measures()
    assert geo["mesh_volume"] == pytest.approx(shape.volume, rel=1e-9)
    assert geo["mesh_volume"] == pytest.approx(out["mesh_volume"], rel=1e-9)
    assert geo["surface_area"] == pytest.approx(out["surface_area"], rel=1e-6)
    if alpha == 0.3:
        assert out["mesh_volume"] == pytest.approx(14.680245377293739, rel=1e-12)
    # our dict says the same as pymeshlab and the core
    assert out["alpha"] == pymeshlab.PureValue(alpha).value()  # single precision, as MeshLab
    assert out["is_watertight"] and out["is_mesh_two_manifold"]
    assert out["is_winding_consistent"]
    assert out["connected_components_number"] == topo["connected_components_number"]
    assert out["alpha_shape_components"] == shape.n_components
    assert out["betti_numbers"] == shape.betti
    assert out["faces_number"] == topo["faces_number"] == shape.triangles.count(REGULAR)
    assert out["vertices_number"] == topo["vertices_number"]


def test_layer_quality_is_entry_alpha_and_component(tori_points, tori_spec):
    ms = meshset(tori_points)
    generate_alphashape3d(ms, alpha=pymeshlab.PureValue(0.3))
    layer = ms.current_mesh()
    ours = tori_spec.at(0.3).mesh()
    np.testing.assert_array_equal(layer.vertex_matrix(), ours.vertices)  # bit-exact
    np.testing.assert_array_equal(layer.face_matrix(), ours.faces)
    assert layer.has_face_scalar() and layer.has_vertex_scalar()
    np.testing.assert_array_equal(layer.face_scalar_array(), ours.face_alpha)
    assert (layer.face_scalar_array() < 0.3).all()
    np.testing.assert_array_equal(layer.vertex_scalar_array(), ours.vertex_component)
    assert set(np.unique(layer.vertex_scalar_array())) == {0.0, 1.0}


def test_general_mode_adds_the_singular_faces(tori_points, tori_spec):
    ms = meshset(tori_points)
    out = generate_alphashape3d(ms, alpha=pymeshlab.PureValue(0.3), mode="general")
    shape = tori_spec.at(0.3)
    n_sing = shape.triangles.count(SINGULAR)
    assert n_sing > 0
    assert out["singular_faces_number"] == n_sing
    assert ms.current_mesh().face_number() == shape.triangles.count(REGULAR) + n_sing
    assert out["mesh_volume"] == pytest.approx(shape.volume, rel=1e-12)


def test_percentage_and_absolute_alpha_mean_the_same_radius(tori_points):
    diag = float(np.linalg.norm(tori_points.max(0) - tori_points.min(0)))
    ms = meshset(tori_points)
    assert ms.current_mesh().bounding_box().diagonal() == pytest.approx(diag, rel=1e-12)
    pct = 100 * 0.3 / diag
    a = generate_alphashape3d(ms, alpha=pymeshlab.PercentageValue(pct))
    faces_pct = ms.current_mesh().face_matrix()
    ms.set_current_mesh(0)
    b = generate_alphashape3d(ms, alpha=pymeshlab.PureValue(a["alpha"]))
    ms.set_current_mesh(0)
    c = generate_alphashape3d(ms, alpha=a["alpha"])  # a plain number is a radius too
    assert a["alpha"] == pytest.approx(0.3, rel=1e-7)  # PercentageValue is single precision
    assert a["alpha_percentage"] == pytest.approx(pct, rel=1e-7)
    np.testing.assert_array_equal(ms.mesh(b["mesh_id"]).face_matrix(), faces_pct)
    np.testing.assert_array_equal(ms.mesh(c["mesh_id"]).face_matrix(), faces_pct)
    # ...and MeshLab's own filter reads a PercentageValue of the same diagonal.
    ms.set_current_mesh(0)
    ms.generate_alpha_shape(alpha=pymeshlab.PercentageValue(pct), filtering="Alpha Shape")
    n_pct = ms.current_mesh().face_number()
    ms.set_current_mesh(0)
    ms.generate_alpha_shape(alpha=pymeshlab.PureValue(0.3), filtering="Alpha Shape")
    assert ms.current_mesh().face_number() == n_pct


def test_default_alpha_is_one_percent_of_the_diagonal(tori_points):
    ms = meshset(tori_points)
    out = get_alphashape3d_measures(ms)
    assert out["alpha_percentage"] == pytest.approx(1.0)
    assert ms.mesh_number() == 1  # get_* adds no layer


# ----------------------------------------------------------------------------- vs MeshLab
def _meshlab_faces_as_input_ids(layer, points: np.ndarray) -> np.ndarray:  # type: ignore[no-untyped-def]
    """MeshLab runs qhull with joggled input: map its vertices back to the input rows."""
    dist, idx = cKDTree(points).query(layer.vertex_matrix())
    diag = float(np.linalg.norm(points.max(0) - points.min(0)))
    assert dist.max() < 1e-8 * diag
    return idx[layer.face_matrix()]


@pytest.mark.parametrize("alpha", [0.3, 0.5])
def test_documented_differences_from_meshlab_alpha_shape(tori_points, tori_spec, alpha):
    """MeshLab's "Alpha Shape" keeps every input vertex, is not two-manifold, tests a triangle
    by its circumradius only (so it adds attached triangles, E–M exterior) and treats a
    tetrahedron as solid when its four triangles pass (so it drops regular triangles there)."""
    ms = meshset(tori_points)
    ms.generate_alpha_shape(alpha=pymeshlab.PureValue(alpha), filtering="Alpha Shape")
    topo = ms.get_topological_measures()
    assert topo["unreferenced_vertices"] > 0 and not topo["is_mesh_two_manifold"]
    assert "mesh_volume" not in ms.get_geometric_measures()  # not closed: no volume at all
    ml = _meshlab_faces_as_input_ids(ms.current_mesh(), tori_points)

    shape = tori_spec.at(alpha)
    tri = tori_spec.triangles
    row = row_index(tri.vertices, ml)
    assert (row >= 0).all()  # same Delaunay triangles: the joggle changed nothing here
    state = shape.triangles.state[row]
    extra = row[state == 0]  # EXTERIOR
    assert not (state == INTERIOR).any()
    assert len(extra) > 1000
    assert tri.attached[extra].all() and (tri.rho[extra] < alpha).all()
    sing = np.flatnonzero(shape.triangles.state == SINGULAR)
    assert np.isin(sing, row).all()  # every singular triangle is there
    reg = np.flatnonzero(shape.triangles.state == REGULAR)
    missed = np.setdiff1d(reg, row)
    assert 0 < len(missed) < 0.05 * len(reg)
    # each missed regular triangle borders an exterior tetrahedron whose four triangles all
    # have circumradius below alpha
    tets = tri.tetrahedra[missed]
    t_state = shape.tetrahedra.state
    outside = np.where(t_state[tets[:, 0]] == 0, tets[:, 0], tets[:, 1])
    assert (t_state[outside] == 0).all()
    tv = tori_spec.tetrahedra.vertices[outside]
    faces4 = np.concatenate([np.delete(tv, k, axis=1) for k in range(4)])
    r4 = tri.rho[row_index(tri.vertices, faces4)].reshape(4, -1)
    assert (r4 <= alpha).all()

    # "Alpha Complex" is our complex plus the same extra attached triangles.
    ms.set_current_mesh(0)
    ms.generate_alpha_shape(alpha=pymeshlab.PureValue(alpha), filtering="Alpha Complex")
    cx = row_index(tri.vertices, _meshlab_faces_as_input_ids(ms.current_mesh(), tori_points))
    ours = np.flatnonzero(shape.triangles.state != 0)
    assert np.isin(ours, cx).all()
    np.testing.assert_array_equal(np.sort(np.setdiff1d(cx, ours)), np.sort(extra))


@pytest.mark.parametrize("seed", [0, 1])
def test_sphere_meshlab_volume_is_wrong_ours_is_right(seed):
    """2000 points on the unit sphere at alpha 1.01: both results are closed two-manifolds,
    but MeshLab winds faces inconsistently, so its mesh_volume is far from 4.19."""
    pts = sphere_points(2000, seed)
    ms = meshset(pts)
    ms.generate_alpha_shape(alpha=pymeshlab.PureValue(1.01), filtering="Alpha Shape")
    topo = ms.get_topological_measures()
    assert topo["is_mesh_two_manifold"] and topo["boundary_edges"] == 0
    theirs = ms.get_geometric_measures()["mesh_volume"]
    ms.set_current_mesh(0)
    out = generate_alphashape3d(ms, alpha=pymeshlab.PureValue(1.01))
    ours = ms.get_geometric_measures()["mesh_volume"]
    ball = 4 / 3 * math.pi
    assert ours == pytest.approx(out["mesh_volume"], rel=1e-9)
    assert ours == pytest.approx(AlphaSpectrum(pts).at(1.01).volume, rel=1e-9)
    assert abs(ours - ball) < 0.01 * ball
    assert abs(theirs - ball) > 0.5 * ball  # e.g. 0.083 (seed 0), -0.103 (seed 1)
    # Winding is MeshLab's only problem here: re-oriented, its volume is ours (to the joggle).
    ms.set_current_mesh(1)
    ms.meshing_re_orient_faces_coherently()
    assert abs(ms.get_geometric_measures()["mesh_volume"]) == pytest.approx(ours, rel=1e-8)


def test_four_points_work_where_meshlab_fails():
    pts = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], dtype=float)
    ms = meshset(pts)
    with pytest.raises(pymeshlab.PyMeshLabException):  # qhull with QJ needs 5 points
        ms.generate_alpha_shape(alpha=pymeshlab.PureValue(10.0), filtering="Alpha Shape")
    with pytest.raises(pymeshlab.PyMeshLabException, match="AbsoluteValue"):
        ms.generate_alpha_shape(alpha=10.0)  # MeshLab refuses a plain number; we take it
    # MeshLab's failed call still left an empty layer behind; a failed call of ours adds none
    assert ms.mesh_number() == 2 and ms.mesh(1).vertex_number() == 0
    ms.set_current_mesh(0)
    out = generate_alphashape3d(ms, alpha=pymeshlab.PureValue(10.0))
    assert out["faces_number"] == 4 and out["mesh_volume"] == pytest.approx(1 / 6)
    assert ms.get_geometric_measures()["mesh_volume"] == pytest.approx(1 / 6, rel=1e-12)


# ----------------------------------------------------------------------------- errors
def _assert_filter_error(exc: pytest.ExceptionInfo, *words: str) -> None:
    assert isinstance(exc.value, pymeshlab.PyMeshLabException)
    assert isinstance(exc.value, ValueError)
    for w in words:
        assert w in str(exc.value)


@pytest.mark.parametrize("filt", [generate_alphashape3d, get_alphashape3d_measures,
                                  compute_alphashape3d_classification,
                                  get_alphashape3d_optimal_alpha])
def test_empty_meshset_is_a_clear_error(filt):
    with pytest.raises(pymeshlab.PyMeshLabException) as exc:
        filt(pymeshlab.MeshSet())
    _assert_filter_error(exc, "no current mesh", filt.__name__)


@pytest.mark.parametrize("n", [0, 1, 3])
def test_fewer_than_four_vertices_is_a_clear_error(n):
    ms = meshset(np.random.default_rng(0).random((max(n, 1), 3)))
    if n == 0:  # pymeshlab.Mesh refuses an empty matrix: empty the layer with MeshLab
        ms.meshing_remove_unreferenced_vertices()
        assert ms.current_mesh().vertex_number() == 0
    with pytest.raises(AlphaShapeFilterError) as exc:
        generate_alphashape3d(ms, alpha=1.0)
    _assert_filter_error(exc, "at least 4 vertices", f"has {n}")
    assert ms.mesh_number() == 1


def test_degenerate_and_bad_parameters_are_clear_errors():
    rng = np.random.default_rng(1)
    flat = np.c_[rng.random((50, 2)), np.zeros(50)]
    with pytest.raises(AlphaShapeFilterError) as exc:
        generate_alphashape3d(meshset(flat), alpha=1.0)
    _assert_filter_error(exc, "coplanar")
    dup = np.repeat(rng.random((3, 3)), 4, axis=0)
    with pytest.raises(AlphaShapeFilterError, match="4 distinct"):
        generate_alphashape3d(meshset(dup), alpha=1.0)
    ms = meshset(rng.random((30, 3)))
    for bad, words in [("0.3", "PercentageValue"), (pymeshlab.PercentageValue(0.0), "positive"),
                       (-1.0, "positive"), (math.nan, "positive"), (True, "PercentageValue")]:
        with pytest.raises(AlphaShapeFilterError, match=words):
            generate_alphashape3d(ms, alpha=bad)
    with pytest.raises(AlphaShapeFilterError, match="mode must be one of"):
        generate_alphashape3d(ms, mode="solid")  # type: ignore[arg-type]
    with pytest.raises(AlphaShapeFilterError, match="quality must be one of"):
        compute_alphashape3d_classification(ms, quality="colour")  # type: ignore[arg-type]
    with pytest.raises(AlphaShapeFilterError, match="backend"):
        generate_alphashape3d(ms, backend="qhull")  # type: ignore[arg-type]
    with pytest.raises(AlphaShapeFilterError, match="n_components"):
        get_alphashape3d_optimal_alpha(ms, n_components=0)
    with pytest.raises(TypeError, match="MeshSet"):
        generate_alphashape3d(ms.current_mesh())
    assert ms.mesh_number() == 1  # nothing was added by a failed call


# ----------------------------------------------------------------------------- files
@pytest.mark.parametrize("ext", ["ply", "xyz", "off", "obj"])
def test_point_cloud_files_loaded_by_pymeshlab(tmp_path, ext):
    pts = np.random.default_rng(2).random((400, 3))
    writer = meshset(pts)
    path = str(tmp_path / f"scan.{ext}")
    writer.save_current_mesh(path)
    ms = pymeshlab.MeshSet()
    ms.load_new_mesh(path)
    loaded = ms.current_mesh().vertex_matrix()
    assert loaded.shape == (400, 3)
    np.testing.assert_allclose(loaded, pts, atol=1e-5)  # text formats round the coordinates
    out = generate_alphashape3d(ms, alpha=pymeshlab.PureValue(0.25))
    shape = AlphaSpectrum(loaded).at(0.25)
    assert out["mesh_volume"] == pytest.approx(shape.volume, rel=1e-12)
    assert ms.get_geometric_measures()["mesh_volume"] == pytest.approx(shape.volume, rel=1e-9)
    assert ms.get_topological_measures()["is_mesh_two_manifold"]


def test_a_mesh_layer_uses_its_vertices():
    gen = pymeshlab.MeshSet()
    gen.create_torus(hradius=2.0, vradius=0.5)
    faces = gen.current_mesh().face_matrix()
    # MeshLab's primitives are grids (degenerate Delaunay): jitter them a little.
    rng = np.random.default_rng(6)
    verts = gen.current_mesh().vertex_matrix() + rng.normal(scale=1e-3, size=(288, 3))
    ms = pymeshlab.MeshSet()
    ms.add_mesh(pymeshlab.Mesh(verts, faces), "torus")
    out = generate_alphashape3d(ms, alpha=0.6)
    shape = AlphaSpectrum(verts).at(0.6)
    assert out["mesh_volume"] == pytest.approx(shape.volume, rel=1e-12) and shape.volume > 0
    assert out["betti_numbers"] == shape.betti == (1, 1, 0)  # a solid torus
    assert ms.get_geometric_measures()["mesh_volume"] == pytest.approx(shape.volume, rel=1e-9)
    assert ms.get_topological_measures()["is_mesh_two_manifold"]


# ----------------------------------------------------------------------------- companions
def test_classification_writes_vertex_quality_in_place(tori_points, tori_spec):
    ms = meshset(tori_points)
    res = compute_alphashape3d_classification(ms, alpha=pymeshlab.PureValue(0.3))
    shape = tori_spec.at(0.3)
    assert ms.mesh_number() == 1 and ms.current_mesh_id() == 0  # no layer left behind
    cloud = ms.current_mesh()
    np.testing.assert_array_equal(cloud.vertex_matrix(), tori_points)
    np.testing.assert_array_equal(cloud.vertex_scalar_array(), shape.vertices.state)
    np.testing.assert_array_equal(res["vertex_state"], shape.vertices.state)
    assert res["regular_vertices"] + res["interior_vertices"] + res["singular_vertices"] == 4000
    assert res["regular_vertices"] == len(np.unique(shape.mesh().vertex_ids))
    ms.compute_selection_by_scalar_per_vertex(minq=2, maxq=2)
    assert cloud.selected_vertex_number() == res["regular_vertices"]
    compute_alphashape3d_classification(ms, alpha=pymeshlab.PureValue(0.3), quality="component")
    np.testing.assert_array_equal(ms.current_mesh().vertex_scalar_array(), shape.components)


def test_classification_with_duplicate_points():
    pts = np.random.default_rng(3).random((300, 3))
    pts = np.r_[pts, pts[:20]]
    ms = meshset(pts)
    res = compute_alphashape3d_classification(ms, alpha=0.2)
    np.testing.assert_array_equal(ms.current_mesh().vertex_scalar_array(), res["vertex_state"])
    np.testing.assert_array_equal(res["vertex_state"][300:], res["vertex_state"][:20])


def test_classification_of_a_placed_layer():
    """A layer with a transformation matrix: quality still lands on the right vertices."""
    pts = np.random.default_rng(7).random((300, 3))
    ms = meshset(pts)
    matrix = np.diag([2.0, 1.0, 1.0, 1.0])
    matrix[0, 3] = 5.0
    ms.set_matrix(transformmatrix=matrix, freeze=False)
    res = compute_alphashape3d_classification(ms, alpha=0.2)
    np.testing.assert_array_equal(ms.current_mesh().vertex_scalar_array(), res["vertex_state"])
    np.testing.assert_array_equal(ms.current_mesh().transform_matrix(), matrix)
    np.testing.assert_array_equal(res["vertex_state"], AlphaSpectrum(pts).at(0.2).vertices.state)


def test_optimal_alpha_encloses_every_point(tori_points, tori_spec):
    ms = meshset(tori_points)
    best = get_alphashape3d_optimal_alpha(ms)
    diag = ms.current_mesh().bounding_box().diagonal()
    assert best["alpha"] == tori_spec.optimal_alpha()
    assert best["alpha_enclosing_all"] == tori_spec.alpha_enclosing_all()
    assert best["alpha_percentage"] == pytest.approx(100 * best["alpha"] / diag)
    out = generate_alphashape3d(ms, alpha=pymeshlab.PureValue(best["alpha"]))
    assert out["alpha_shape_components"] == 1 and out["isolated_points"] == 0
    ms.set_current_mesh(0)
    assert get_alphashape3d_optimal_alpha(ms, n_components=2)["n_components"] == 2


def test_value_objects_are_single_precision_floats_are_exact():
    """PureValue / PercentageValue hold a float32: the optimal alpha (the float just above a
    critical radius) must be passed as a plain float to give exactly the optimal shape."""
    pts = np.random.default_rng(1).random((500, 3))
    spec = AlphaSpectrum(pts)
    ms = meshset(pts)
    best = get_alphashape3d_optimal_alpha(ms)["alpha"]
    as_float = get_alphashape3d_measures(ms, alpha=best)
    rounded = pymeshlab.PureValue(best).value()
    as_value = get_alphashape3d_measures(ms, alpha=pymeshlab.PureValue(best))
    assert as_float["alpha"] == best and as_value["alpha"] == rounded < best
    assert as_float["mesh_volume"] == spec.at(best).volume
    assert as_value["mesh_volume"] == spec.at(rounded).volume < as_float["mesh_volume"]


def test_spectrum_is_kept_between_calls(tori_points, monkeypatch):
    from meshlab_filter import filters

    made = []
    real = filters.AlphaSpectrum
    monkeypatch.setattr(filters, "AlphaSpectrum", lambda *a, **k: made.append(1) or real(*a, **k))
    ms = meshset(tori_points)
    get_alphashape3d_optimal_alpha(ms)
    generate_alphashape3d(ms, alpha=0.3)
    ms.set_current_mesh(0)
    get_alphashape3d_measures(ms, alpha=0.5)
    assert len(made) == 1
    ms.set_current_mesh(1)
    generate_alphashape3d(ms, alpha=0.3)  # on the layer: another cloud
    assert len(made) == 2
    meshlab_filter.clear_cache()
    ms.set_current_mesh(0)
    get_alphashape3d_measures(ms, alpha=0.5)
    assert len(made) == 3


def test_empty_shape_adds_an_empty_layer(caplog):
    ms = meshset(np.random.default_rng(4).random((50, 3)))
    with caplog.at_level("WARNING", logger="meshlab_filter"):
        out = generate_alphashape3d(ms, alpha=1e-6)
    assert out["faces_number"] == 0 and out["mesh_volume"] == 0.0
    assert "no faces" in caplog.text
    assert ms.mesh_number() == 2


# ----------------------------------------------------------------------------- register
def test_register_round_trip():
    names = list(meshlab_filter.FILTERS)
    assert not any(hasattr(pymeshlab.MeshSet, n) for n in names)
    try:
        assert meshlab_filter.register() == names
        assert meshlab_filter.register() == names  # idempotent
        ms = meshset(np.random.default_rng(5).random((200, 3)))
        out = ms.generate_alphashape3d(alpha=pymeshlab.PureValue(0.3))
        ms.set_current_mesh(0)
        assert ms.get_alphashape3d_measures(alpha=0.3)["mesh_volume"] == out["mesh_volume"]
        assert meshlab_filter.registered() == names
    finally:
        assert meshlab_filter.unregister() == names
    assert not any(hasattr(pymeshlab.MeshSet, n) for n in names)
    assert meshlab_filter.unregister() == []


def test_register_refuses_to_shadow():
    class Host:
        def get_alphashape3d_measures(self) -> None: ...

    with pytest.raises(ValueError, match="refusing to shadow"):
        meshlab_filter.register(Host)
    assert not hasattr(Host, "generate_alphashape3d")  # nothing attached
    assert meshlab_filter.unregister(Host) == []
    assert Host.__dict__["get_alphashape3d_measures"] is not None
    with pytest.raises(TypeError):
        meshlab_filter.register(pymeshlab.MeshSet())  # an instance, not the class


def _run(code: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", textwrap.dedent(code)], cwd=ROOT,
                          capture_output=True, text=True, timeout=120, env=subprocess_env())


def test_import_patches_nothing():
    r = _run("""
        import pymeshlab, meshlab_filter
        assert not hasattr(pymeshlab.MeshSet, "generate_alphashape3d")
        print("ok")
    """)
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip() == "ok"


def test_meshlab_per_vertex_filters_run_on_our_layer():
    """pymeshlab 2025.7 crashes (SIGSEGV) in per-vertex muparser filters on a mesh added with
    per-vertex custom attributes; our layer must stay safe for them."""
    r = _run("""
        import numpy as np, pymeshlab, warnings
        warnings.simplefilter("ignore")
        from meshlab_filter import generate_alphashape3d
        ms = pymeshlab.MeshSet()
        ms.add_mesh(pymeshlab.Mesh(np.random.default_rng(0).random((300, 3))), "cloud")
        generate_alphashape3d(ms, alpha=0.3)
        ms.compute_scalar_by_function_per_vertex(q="x")
        ms.compute_selection_by_condition_per_vertex(condselect="q > 0.5")
        print("ok")
    """)
    assert r.returncode == 0, f"exit {r.returncode}: {r.stderr[-2000:]}"


# ----------------------------------------------------------------------------- pymeshlab's doors
def test_registered_filters_reach_pymeshlab_entry_points(capfd):  # type: ignore[no-untyped-def]
    """After register(): apply_filter, filter_list, search, print_filter_parameter_list and
    print_filter_list find ours; unregister() restores pymeshlab's own functions."""
    originals = (pymeshlab.filter_list, pymeshlab.search, pymeshlab.print_filter_parameter_list,
                 pymeshlab.MeshSet.__dict__["apply_filter"])
    names = meshlab_filter.register()
    try:
        ms = meshset(np.random.default_rng(2).random((200, 3)))
        direct = get_alphashape3d_measures(ms, alpha=0.3)
        for name in names:
            assert name in pymeshlab.filter_list()
        out = ms.apply_filter("generate_alphashape3d", alpha=0.3)
        assert out["mesh_volume"] == direct["mesh_volume"] and ms.mesh_number() == 2
        # pymeshlab's own filters still go through apply_filter and the bound methods
        assert ms.apply_filter("get_topological_measures")["faces_number"] == out["faces_number"]
        assert ms.get_topological_measures()["faces_number"] == out["faces_number"]
        capfd.readouterr()
        pymeshlab.search("alpha")
        cap = capfd.readouterr()
        found = cap.out + cap.err
        # (MeshLab's own lines come from C++ streams, which capfd may see late: not checked)
        assert "generate_alphashape3d" in found
        pymeshlab.print_filter_parameter_list("generate_alphashape3d")
        cap = capfd.readouterr()
        text = cap.out + cap.err
        for param in ("alpha", "mode", "manifold", "backend", "filtering"):
            assert f"\t{param} :" in text
        pymeshlab.print_filter_parameter_list("generate_alpha_shape")  # MeshLab's still works
        with pytest.raises(pymeshlab.PyMeshLabException, match="Parameter foo not found"):
            ms.apply_filter("generate_alphashape3d", foo=1)
        with pytest.raises(pymeshlab.PyMeshLabException, match="Filter does not exist"):
            ms.apply_filter("generate_alphashape3d_typo")
    finally:
        meshlab_filter.unregister()
    assert (pymeshlab.filter_list, pymeshlab.search, pymeshlab.print_filter_parameter_list,
            pymeshlab.MeshSet.__dict__["apply_filter"]) == originals
    assert "generate_alphashape3d" not in pymeshlab.filter_list()


@pytest.mark.parametrize("fn", [generate_alphashape3d, get_alphashape3d_measures,
                                compute_alphashape3d_classification,
                                get_alphashape3d_optimal_alpha])
def test_unknown_keyword_is_pymeshlab_exception(fn):  # type: ignore[no-untyped-def]
    ms = meshset(np.random.default_rng(3).random((40, 3)))
    with pytest.raises(pymeshlab.PyMeshLabException, match="Parameter alfa not found"):
        fn(ms, alfa=0.3)
    with pytest.raises(pymeshlab.PyMeshLabException, match="by name only"):
        fn(ms, 0.3)
    assert ms.mesh_number() == 1


def test_meshlab_filtering_vocabulary():  # type: ignore[no-untyped-def]
    ms = meshset(sphere_points(300, 4))
    ours = {m: get_alphashape3d_measures(ms, alpha=0.4, mode=m)["faces_number"]
            for m in ("regularized", "general")}
    for word, mode in meshlab_filter.FILTERING.items():
        got = get_alphashape3d_measures(ms, alpha=0.4, filtering=word)
        assert got["faces_number"] == ours[mode]
        assert get_alphashape3d_measures(ms, alpha=0.4, filtering=word, mode=mode) == got
    assert ours["general"] >= ours["regularized"]
    with pytest.raises(AlphaShapeFilterError, match="disagree"):
        generate_alphashape3d(ms, alpha=0.4, filtering="Alpha Complex", mode="regularized")
    with pytest.raises(AlphaShapeFilterError, match="filtering must be one of"):
        generate_alphashape3d(ms, alpha=0.4, filtering="alpha shape")
    assert ms.mesh_number() == 1


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_vertex_is_blamed(bad):  # type: ignore[no-untyped-def]
    pts = np.random.default_rng(6).random((30, 3))
    pts[17, 1] = bad
    ms = meshset(pts)
    for fn in (generate_alphashape3d, get_alphashape3d_measures,
               compute_alphashape3d_classification, get_alphashape3d_optimal_alpha):
        with pytest.raises(AlphaShapeFilterError, match="vertex 17") as exc:
            fn(ms)
        assert "alpha must" not in str(exc.value)
    assert ms.mesh_number() == 1
