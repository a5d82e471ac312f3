"""Converters: round trips neutral <-> open3d / trimesh / pymeshlab and between the libraries,
the host libraries' own measures on our meshes, empty results, and the input door."""

from __future__ import annotations

import dataclasses
import sys
import textwrap
from typing import Any

import numpy as np
import pytest

from alphashape3d_plugins import AlphaSpectrum, TriangleMesh
from alphashape3d_plugins.convert import (
    attributes_from_object,
    convert,
    from_object,
    points_from_object,
    require,
    to_meshset,
    to_open3d,
    to_pymeshlab,
    to_pyvista,
    to_trimesh,
)
from alphashape3d_plugins.convert.neutral import ATTRIBUTES, carried

#: Colour precision of each target: exact floats, or 8 bits rounded to the nearest level.
COLOR_TOL = {"open3d": 0.0, "open3d.t": 0.0, "trimesh": 0.5 / 255 + 1e-12,
             "pymeshlab": 0.5 / 255 + 1e-12, "meshset": 0.5 / 255 + 1e-12, "pyvista": 0.0}
#: The named E-M attributes each target stores. A bare pymeshlab Mesh carries none (only
#: the quality slots): custom attributes on a Mesh given to add_mesh crash pymeshlab once the
#: Mesh is freed (test_pymeshlab_idioms_do_not_crash); a MeshSet layer carries them all.
NAMED = {"open3d": (), "open3d.t": tuple(ATTRIBUTES), "trimesh": tuple(ATTRIBUTES),
         "pymeshlab": (), "meshset": tuple(ATTRIBUTES), "pyvista": tuple(ATTRIBUTES)}
#: Targets that keep the input's vertex normals (MeshLab recomputes them from the faces).
NORMALS = {"open3d": True, "open3d.t": True, "trimesh": True, "pymeshlab": False,
           "meshset": True, "pyvista": True}
TARGETS = list(COLOR_TOL)
LIBRARY = {"open3d": "open3d", "open3d.t": "open3d", "trimesh": "trimesh",
           "pymeshlab": "pymeshlab", "meshset": "pymeshlab", "pyvista": "pyvista"}


def _lib(target: str) -> Any:
    return pytest.importorskip(LIBRARY[target])


def _to(mesh: TriangleMesh, target: str) -> Any:
    _lib(target)
    if target == "open3d.t":
        return to_open3d(mesh, tensor=True)
    return {"open3d": to_open3d, "trimesh": to_trimesh, "pymeshlab": to_pymeshlab,
            "meshset": to_meshset, "pyvista": to_pyvista}[target](mesh)


def _convert(obj: Any, target: str) -> Any:
    _lib(target)
    if target == "open3d.t":
        return convert(obj, to="open3d", tensor=True)
    if target == "meshset":
        return to_meshset(from_object(obj))
    return convert(obj, to=target)  # type: ignore[arg-type]


@pytest.fixture(scope="module")
def tori_spectrum(rref):  # type: ignore[no-untyped-def]
    return AlphaSpectrum(rref.points, backend="scipy")


@pytest.fixture(scope="module")
def decorated(tori_spectrum):  # type: ignore[no-untyped-def]
    """Our manifold mesh at alpha 0.3 with (random) input normals and colours."""
    mesh = tori_spectrum.at(0.3).mesh(manifold=True)
    rng = np.random.default_rng(7)
    normals = rng.normal(size=(mesh.n_vertices, 3))
    return dataclasses.replace(mesh, vertex_normals=normals,
                               vertex_colors=rng.random((mesh.n_vertices, 3)))


def _assert_same(a: TriangleMesh, b: TriangleMesh, *, color_tol: float,
                 names: tuple[str, ...], normals: bool = True) -> None:
    assert a.vertices.tobytes() == b.vertices.tobytes()  # bit-exact float64
    np.testing.assert_array_equal(a.faces, b.faces)  # same order, same winding
    if normals:
        np.testing.assert_array_equal(a.vertex_normals, b.vertex_normals)
    if a.vertex_colors is None:
        assert b.vertex_colors is None
    else:
        assert np.abs(a.vertex_colors - b.vertex_colors).max() <= color_tol
    for name in names:
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)


# ----------------------------------------------------------------------------- round trips
@pytest.mark.parametrize("target", TARGETS)
def test_neutral_round_trip(decorated, target):  # type: ignore[no-untyped-def]
    obj = _to(decorated, target)
    back = from_object(obj)
    names = NAMED[target]
    assert set(carried(back)) == set(names)
    _assert_same(decorated, back, color_tol=COLOR_TOL[target], names=names,
                 normals=NORMALS[target])


@pytest.mark.parametrize("source", TARGETS)
@pytest.mark.parametrize("target", TARGETS)
def test_library_round_trip(decorated, source, target):  # type: ignore[no-untyped-def]
    """X -> Y -> X: what X held comes back, the attributes Y can store included."""
    x = _to(decorated, source)
    y = _convert(x, target)
    x2 = _convert(y, source)
    a, b = from_object(x), from_object(x2)
    names = tuple(n for n in NAMED[source] if n in NAMED[target])
    assert set(names) <= set(carried(b))
    tol = max(COLOR_TOL[source], COLOR_TOL[target])
    _assert_same(a, b, color_tol=tol, names=names,
                 normals=NORMALS[source] and NORMALS[target])


def test_alpha_travels_with_trimesh(decorated):  # type: ignore[no-untyped-def]
    pytest.importorskip("trimesh")
    tm = to_trimesh(decorated)
    assert tm.metadata["alpha"] == 0.3
    assert from_object(tm).alpha == 0.3
    np.testing.assert_array_equal(tm.face_attributes["alpha"], decorated.face_alpha)
    np.testing.assert_array_equal(tm.vertex_attributes["input_index"], decorated.vertex_ids)


def test_meshlab_quality_slots(decorated):  # type: ignore[no-untyped-def]
    pytest.importorskip("pymeshlab")
    ms = to_meshset(decorated)  # keep the MeshSet: current_mesh() is a view into it
    m = ms.current_mesh()
    np.testing.assert_array_equal(m.face_scalar_array(), decorated.face_alpha)
    np.testing.assert_array_equal(m.vertex_scalar_array(), decorated.vertex_component)
    np.testing.assert_array_equal(m.vertex_custom_scalar_attribute_array("input_index"),
                                  decorated.vertex_ids)
    bare = to_pymeshlab(decorated)  # only the quality slots, no custom attributes
    np.testing.assert_array_equal(bare.face_scalar_array(), decorated.face_alpha)
    with pytest.raises(Exception, match="alpha"):
        bare.face_custom_scalar_attribute_array("alpha")


def test_foreign_mesh_gains_no_attributes():  # type: ignore[no-untyped-def]
    """A mesh that never was an alpha shape does not get invented E-M attributes."""
    tm = pytest.importorskip("trimesh")
    box = tm.creation.box()
    y = convert(convert(box, to="neutral"), to="trimesh")
    assert not y.face_attributes and not y.vertex_attributes
    np.testing.assert_array_equal(y.faces, box.faces)


# ----------------------------------------------------------------------------- point clouds
@pytest.mark.parametrize("target", TARGETS)
def test_point_cloud_round_trip(target):  # type: ignore[no-untyped-def]
    o3d = pytest.importorskip("open3d")
    rng = np.random.default_rng(3)
    pts = rng.random((50, 3)) * 1e5
    pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(pts))
    pcd.normals = o3d.utility.Vector3dVector(rng.normal(size=(50, 3)))
    pcd.colors = o3d.utility.Vector3dVector(rng.random((50, 3)))
    y = _convert(pcd, target)
    assert type(y).__name__ in ("PointCloud", "Mesh", "MeshSet", "PolyData")
    back = convert(y, to="open3d")
    assert type(back).__name__ == "PointCloud"
    assert np.asarray(back.points).tobytes() == pts.tobytes()
    np.testing.assert_array_equal(np.asarray(back.normals), np.asarray(pcd.normals))
    assert np.abs(np.asarray(back.colors) - np.asarray(pcd.colors)).max() <= COLOR_TOL[target]


# ----------------------------------------------------------------------------- host measures
@pytest.mark.parametrize("alpha", [0.3, 0.5, 1.0])
def test_host_measures_agree(tori_spectrum, alpha):  # type: ignore[no-untyped-def]
    pml = pytest.importorskip("pymeshlab")
    tm = pytest.importorskip("trimesh")
    o3d = pytest.importorskip("open3d")
    del pml, tm, o3d
    shape = tori_spectrum.at(alpha)
    mesh = shape.mesh(manifold=True)
    assert mesh.is_watertight and mesh.is_manifold and mesh.is_winding_consistent
    assert mesh.volume == pytest.approx(shape.volume, rel=1e-12)
    assert mesh.area == pytest.approx(shape.area, rel=1e-12)

    ms = to_meshset(mesh)
    geo = ms.get_geometric_measures()
    top = ms.get_topological_measures()
    assert geo["mesh_volume"] == pytest.approx(shape.volume, rel=1e-12)
    assert geo["surface_area"] == pytest.approx(shape.area, rel=1e-6)  # MeshLab sums in float
    assert top["connected_components_number"] == shape.n_components
    assert top["non_two_manifold_edges"] == 0
    assert top["non_two_manifold_vertices"] == 0
    assert top["boundary_edges"] == 0
    b0, b1, b2 = shape.betti
    assert b2 == 0  # no cavities here: the surface is the boundary of the solid alone
    assert top["genus"] == b1  # total genus of the boundary = tunnels of the solid
    assert 2 * top["connected_components_number"] - 2 * top["genus"] == \
        mesh.euler_characteristic

    t = to_trimesh(mesh)
    assert t.volume == pytest.approx(shape.volume, rel=1e-12)
    assert t.area == pytest.approx(shape.area, rel=1e-12)
    assert t.is_watertight and t.is_winding_consistent

    o = to_open3d(mesh)
    assert o.get_surface_area() == pytest.approx(shape.area, rel=1e-12)
    assert o.is_edge_manifold() and o.is_vertex_manifold() and o.is_orientable()
    pinched = len(np.unique(mesh.vertices, axis=0)) < mesh.n_vertices
    if not pinched:
        assert o.is_watertight()
        assert o.get_volume() == pytest.approx(shape.volume, rel=1e-12)
    else:
        # Where the solid touches itself, the manifold mesh has two vertices at one point;
        # open3d's is_watertight() also asks for no self-intersection, and it reports the
        # sheets that touch at such a point (no shared vertex index, a shared coordinate),
        # so is_watertight() is False and get_volume() refuses. Nothing else intersects.
        assert not o.is_watertight()
        pairs = np.asarray(o.get_self_intersecting_triangles())
        corners = mesh.vertices[mesh.faces[pairs]]  # (k, 2, 3, 3)
        same = (corners[:, 0, :, None, :] == corners[:, 1, None, :, :]).all(-1).any((1, 2))
        assert same.all()
        with pytest.raises(RuntimeError, match="not watertight"):
            o.get_volume()


def test_empty_results_convert(tori_spectrum):  # type: ignore[no-untyped-def]
    alpha = 0.5 * float(tori_spectrum.edges.rho.min())  # below every radius
    empty = tori_spectrum.at(alpha).mesh()
    assert empty.n_faces == 0
    for target in TARGETS:
        obj = _to(empty, target)
        back = from_object(obj)
        assert back.n_faces == 0 and back.n_vertices == 0
    assert to_trimesh(empty).volume == 0.0
    assert to_open3d(empty).is_empty()
    assert len(to_open3d(empty, tensor=True).vertex.positions) == 0
    ms = to_meshset(empty)
    assert ms.current_mesh().vertex_number() == 0
    assert ms.get_topological_measures()["faces_number"] == 0
    for target in TARGETS:  # the shape's own adapters as well
        lib = _lib(target)
        del lib
    shape = tori_spectrum.at(alpha)
    assert len(shape.to_trimesh().faces) == 0
    ms = shape.to_meshset()
    assert ms.current_mesh().face_number() == 0
    assert len(shape.to_open3d().triangles) == 0


# ----------------------------------------------------------------------------- input door
def _objects(pts: np.ndarray, colors: np.ndarray) -> dict[str, Any]:
    out: dict[str, Any] = {}
    try:
        import open3d as o3d

        pc = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(pts))
        pc.colors = o3d.utility.Vector3dVector(colors)
        out["o3d.PointCloud"] = pc
        m = o3d.geometry.TriangleMesh()
        m.vertices = o3d.utility.Vector3dVector(pts)
        out["o3d.TriangleMesh"] = m
        t = o3d.t.geometry.PointCloud(o3d.core.Tensor(pts))
        t.point.colors = o3d.core.Tensor(np.rint(colors * 255).astype(np.uint8))
        out["o3d.t.PointCloud"] = t
        tm = o3d.t.geometry.TriangleMesh()
        tm.vertex.positions = o3d.core.Tensor(pts)
        out["o3d.t.TriangleMesh"] = tm
    except ImportError:
        pass
    try:
        import trimesh

        out["trimesh.PointCloud"] = trimesh.PointCloud(pts)
        out["trimesh.Trimesh"] = trimesh.Trimesh(pts, np.zeros((0, 3), int), process=False)
    except ImportError:
        pass
    try:
        import pymeshlab

        out["pymeshlab.Mesh"] = pymeshlab.Mesh(pts)
        ms = pymeshlab.MeshSet()
        ms.add_mesh(pymeshlab.Mesh(pts), "cloud")
        out["pymeshlab.MeshSet"] = ms
    except ImportError:
        pass
    return out


def test_points_from_every_object_type():  # type: ignore[no-untyped-def]
    rng = np.random.default_rng(5)
    pts = rng.random((40, 3)) + 1e4
    colors = rng.random((40, 3))
    objs = _objects(pts, colors)
    if not objs:
        pytest.skip("none of open3d, trimesh, pymeshlab installed")
    ref = AlphaSpectrum(pts, backend="scipy")
    for name, obj in objs.items():
        got = points_from_object(obj)
        assert got.dtype == np.float64 and got.shape == (40, 3), name
        assert got.tobytes() == pts.tobytes(), name
        spec = AlphaSpectrum(obj, backend="scipy")
        np.testing.assert_array_equal(spec.tetrahedra.vertices, ref.tetrahedra.vertices)
    if "o3d.PointCloud" in objs:
        np.testing.assert_array_equal(attributes_from_object(objs["o3d.PointCloud"])["colors"],
                                      colors)
        t = attributes_from_object(objs["o3d.t.PointCloud"])["colors"]
        assert np.abs(t - colors).max() <= 0.5 / 255 + 1e-12
        spec = AlphaSpectrum(objs["o3d.PointCloud"], backend="scipy")
        mesh = spec.at(spec.optimal_alpha()).mesh()
        np.testing.assert_array_equal(mesh.vertex_colors, colors[mesh.vertex_ids])
    assert attributes_from_object(objs.get("trimesh.PointCloud", TriangleMesh(pts, []))) == {}


def test_clear_errors():  # type: ignore[no-untyped-def]
    with pytest.raises(ValueError, match="expected an alphashape3d_plugins TriangleMesh"):
        convert(object(), to="trimesh")
    mesh = TriangleMesh(np.eye(4)[:, :3], [[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])
    with pytest.raises(ValueError, match="to must be one of"):
        convert(mesh, to="blender")  # type: ignore[arg-type]
    pml = pytest.importorskip("pymeshlab")
    with pytest.raises(ValueError, match="MeshSet holds no mesh"):
        points_from_object(pml.MeshSet())


def test_require_messages(tmp_path, monkeypatch):  # type: ignore[no-untyped-def]
    hint = r'pip install "alphashape3d-plugins\[x\]"'
    with pytest.raises(ImportError, match="not installed.*" + hint):
        require("surely_not_a_module_name_42", extra="x")
    pkg = tmp_path / "broken_lib_42"
    pkg.mkdir()
    (pkg / "__init__.py").write_text(textwrap.dedent("""
        raise OSError("libfoo.so: cannot open shared object file")
    """))
    monkeypatch.syspath_prepend(str(tmp_path))
    with pytest.raises(ImportError, match="installed but failed to import.*libfoo") as info:
        require("broken_lib_42", extra="open3d")
    assert 'pip install "alphashape3d-plugins[open3d]"' in str(info.value)
    assert isinstance(info.value.__cause__, OSError)
    sys.modules.pop("broken_lib_42", None)


# ----------------------------------------------------------------------------- pymeshlab idioms
_PML_IDIOMS = """
import os, sys, numpy as np, pymeshlab
from alphashape3d_plugins import AlphaSpectrum
from alphashape3d_plugins.convert import add_to_meshset
import meshlab_filter
rng = np.random.default_rng(int(sys.argv[2]))
pts = rng.random((300, 3))
shape = AlphaSpectrum(pts, backend="scipy").at(0.35)
ms = pymeshlab.MeshSet()
how = sys.argv[1]
if how == "add_mesh":            # the idiom of issue 13: a bare Mesh into a MeshSet
    ms.add_mesh(shape.to_pymeshlab(), "x")
elif how == "add_mesh_colored":
    ms.add_mesh(shape.to_pymeshlab(color_by="component"), "x")
elif how == "add_to_meshset":
    add_to_meshset(ms, shape.mesh(), "x")
elif how == "to_meshset":
    ms = shape.to_meshset()
elif how == "filter":
    ms.add_mesh(pymeshlab.Mesh(pts), "cloud")
    meshlab_filter.generate_alphashape3d(ms, alpha=0.35)
n = ms.current_mesh().face_number()
ms.compute_scalar_by_function_per_vertex(q="x")
ms.compute_scalar_by_function_per_face(q="x0 + y1")
ms.compute_selection_by_condition_per_vertex(condselect="q > 0.5")
ms.compute_color_by_function_per_vertex(x="255*x", y="0", z="0")
path = os.path.join(sys.argv[3], "layer.ply")
ms.save_current_mesh(path)
ms.load_new_mesh(path)
assert ms.current_mesh().face_number() == n > 0
ms2 = pymeshlab.MeshSet()
ms2.add_mesh(ms.current_mesh(), "copy")     # a reloaded layer into another MeshSet
ms2.compute_scalar_by_function_per_vertex(q="y")
print("ok", n)
"""


@pytest.mark.parametrize("how", ["add_mesh", "add_mesh_colored", "add_to_meshset",
                                 "to_meshset", "filter"])
@pytest.mark.parametrize("seed", [0, 1])
def test_pymeshlab_idioms_do_not_crash(how, seed, tmp_path):  # type: ignore[no-untyped-def]
    """Issue 13: what a pymeshlab user does next (per-vertex and per-face formula filters,
    colour, save, reload, copy to another MeshSet) on each way our mesh enters a MeshSet. In a
    subprocess, so that a segmentation fault (exit -11 / 139) fails this test instead of
    killing pytest."""
    pytest.importorskip("pymeshlab")
    import os
    import subprocess

    from .conftest import ROOT

    r = subprocess.run([sys.executable, "-c", _PML_IDIOMS, how, str(seed), str(tmp_path)],
                       cwd=ROOT, capture_output=True, text=True, timeout=300,
                       env=dict(os.environ, PYTHONDONTWRITEBYTECODE="1"))
    assert r.returncode == 0, f"exit {r.returncode}: {r.stderr[-2000:]}"
    assert r.stdout.startswith("ok")


def test_pymeshlab_custom_attributes_on_request(decorated):  # type: ignore[no-untyped-def]
    """Opt-in on a bare Mesh (for Python use only, see the module): every attribute is read
    back exactly, as from a MeshSet layer."""
    pytest.importorskip("pymeshlab")
    for obj in (to_pymeshlab(decorated, custom_attributes=True), to_meshset(decorated)):
        back = from_object(obj)
        assert set(carried(back)) == set(ATTRIBUTES)
        _assert_same(decorated, back, color_tol=COLOR_TOL["pymeshlab"], names=tuple(ATTRIBUTES))


# ----------------------------------------------------------------------------- the registry
def test_adding_a_host_is_one_entry(monkeypatch):  # type: ignore[no-untyped-def]
    """A new host = an adapter (functions) + one Host entry: the input door, convert(),
    from_object and TriangleMesh.to() find it, and nothing else needs to change."""
    from alphashape3d_plugins.convert import hosts

    class FakeCloud:  # an object "of" a library named fakehost42
        def __init__(self, xyz: np.ndarray) -> None:
            self.xyz = xyz

    FakeCloud.__module__ = "fakehost42.core"
    entry = hosts.Host(
        name="fakehost42", extra="fake", modules=("fakehost42",), types="a fakehost42 cloud",
        to_mesh=lambda mesh, **kw: FakeCloud(np.array(mesh.vertices)),
        to_cloud=lambda mesh, **kw: FakeCloud(np.array(mesh.vertices)),
        from_object=lambda obj: TriangleMesh(obj.xyz, np.empty((0, 3), int),
                                             extra={"point_cloud": True}),
        points=lambda obj: np.array(obj.xyz, dtype=np.float64))
    monkeypatch.setitem(hosts._REGISTRY, "fakehost42", entry)
    pts = np.random.default_rng(0).random((60, 3))
    obj = FakeCloud(pts)
    assert hosts.host_of(obj) is entry
    spec = AlphaSpectrum(obj, backend="scipy")  # the input door
    np.testing.assert_array_equal(spec.points, pts)
    out = spec.at(spec.optimal_alpha()).mesh().to("fakehost42")
    assert isinstance(out, FakeCloud)
    assert from_object(convert(obj, to="fakehost42")).n_vertices == 60
    assert "fakehost42" in str(pytest.raises(ValueError, convert, object(), to="trimesh").value)


def test_front_ends_use_public_modules_only():  # type: ignore[no-untyped-def]
    """Front ends never import a private core module, nor decide hosts by module name."""
    import re

    from .conftest import ROOT

    for pkg in ("open3d_ext", "meshlab_filter", "alphashape3d_plugins"):
        for path in (ROOT / pkg).rglob("*.py"):
            text = path.read_text()
            if pkg != "alphashape3d_plugins":
                assert not re.search(r"from alphashape3d_plugins\._|\.convert\._", text), path
            if path.name != "hosts.py":
                assert 'startswith(("open3d"' not in text, path
                assert "library_of" not in text, path


def test_watertight_report_sees_through_host_checks(tori_spectrum):  # type: ignore[no-untyped-def]
    """Where open3d's is_watertight() says False on a split mesh, the report (reading the
    same open3d triangles) says watertight, with the volume equal to the shape's."""
    o3d = pytest.importorskip("open3d")
    del o3d
    for alpha in (0.3, 0.5):
        shape = tori_spectrum.at(alpha)
        mesh = shape.mesh(manifold=True)
        for obj in [mesh.to_open3d(), mesh.to_open3d(tensor=True), mesh]:
            r = convert_report(obj)
            assert r["is_watertight"] and r["is_manifold"] and r["is_winding_consistent"]
            assert r["volume"] == pytest.approx(float(shape.volume), rel=1e-9)
    assert convert_report(mesh)["coincident_vertices"] >= 0


def convert_report(obj: Any) -> dict[str, Any]:
    from alphashape3d_plugins.convert import watertight_report

    return watertight_report(obj)


def test_color_by_component_on_every_output(tori_spectrum):  # type: ignore[no-untyped-def]
    from alphashape3d_plugins.convert import component_colors

    mesh = tori_spectrum.at(0.3).mesh()
    want_v = component_colors(mesh.vertex_component)
    want_f = component_colors(mesh.face_component)
    assert len(np.unique(mesh.face_component)) > 1
    for target in TARGETS:
        _lib(target)
        opts = {"tensor": True} if target == "open3d.t" else {}
        lib = "pymeshlab" if target == "meshset" else LIBRARY[target]
        obj = (to_meshset(mesh, color_by="component") if target == "meshset"
               else convert(mesh, to=lib, color_by="component", **opts))  # type: ignore[arg-type]
        back = from_object(obj)
        assert np.abs(back.vertex_colors - want_v).max() <= COLOR_TOL[target], target
        if target == "open3d.t":
            np.testing.assert_array_equal(obj.triangle.colors.numpy(), want_f)
        if target == "pyvista":
            np.testing.assert_array_equal(obj.cell_data["colors"], want_f)
        if target in ("pymeshlab", "meshset"):
            m = obj.current_mesh() if target == "meshset" else obj
            assert np.abs(m.face_color_matrix()[:, :3] - want_f).max() <= COLOR_TOL[target]
        if target == "trimesh":
            got = obj.visual.face_colors[:, :3] / 255.0
            assert np.abs(got - want_f).max() <= COLOR_TOL[target]
    with pytest.raises(ValueError, match="color_by must be one of"):
        convert(mesh, to="neutral", color_by="state")  # type: ignore[arg-type]


def test_trimesh_keeps_our_verdict_and_says_when_it_no_longer_holds(tori_spectrum, tmp_path):  # type: ignore[no-untyped-def]
    """Issue 16.4: trimesh merges the copies manifold=True made (process=True, trimesh.load's
    default); process=False keeps the mesh; the shipped metadata tells the two apart."""
    tm_lib = pytest.importorskip("trimesh")
    from alphashape3d_plugins.convert import watertight_report
    from alphashape3d_plugins.convert.trimesh import agrees_with_metadata

    mesh = tori_spectrum.at(0.3).mesh(manifold=True)
    assert watertight_report(mesh)["coincident_vertices"] > 0  # the solid pinches here
    tm = to_trimesh(mesh)
    assert tm.metadata["alphashape3d"]["is_watertight"] and tm.is_watertight
    assert agrees_with_metadata(tm) is True
    merged = tm_lib.Trimesh(tm.vertices, tm.faces, metadata=dict(tm.metadata))  # process=True
    assert len(merged.vertices) < mesh.n_vertices
    assert agrees_with_metadata(merged) is False
    path = tmp_path / "shape.ply"
    tm.export(path)
    kept = tm_lib.load(path, process=False)
    assert len(kept.vertices) == mesh.n_vertices and kept.is_watertight
    assert agrees_with_metadata(tm_lib.Trimesh(np.eye(3), [[0, 1, 2]])) is None
