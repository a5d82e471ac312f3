"""pyvista: round trips with attributes, the solid as an UnstructuredGrid, convert(), pyvista's
own checks on our meshes, and offscreen pictures."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

pv = pytest.importorskip("pyvista")
pv.OFF_SCREEN = True

from alphashape3d_plugins import AlphaSpectrum, TriangleMesh  # noqa: E402
from alphashape3d_plugins.convert import (  # noqa: E402
    convert,
    from_object,
    from_pyvista,
    host_of,
    to_pyvista,
    to_pyvista_grid,
    watertight_report,
)
from alphashape3d_plugins.convert.neutral import ATTRIBUTES, carried  # noqa: E402


def _cloud(n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    x = rng.normal(size=(n, 3))
    x /= np.linalg.norm(x, axis=1, keepdims=True)
    return x * (0.8 + 0.2 * rng.random((n, 1))) + np.array([1e3, -2e3, 5.0])  # far centre


@pytest.fixture(scope="module", params=[0, 1])
def spectrum(request):  # type: ignore[no-untyped-def]
    return AlphaSpectrum(_cloud(600, request.param), backend="scipy")


@pytest.mark.parametrize("manifold", [True, False])
def test_round_trip_keeps_everything(spectrum, manifold):  # type: ignore[no-untyped-def]
    mesh = spectrum.at(0.35).mesh(manifold=manifold)
    rng = np.random.default_rng(3)
    mesh = dataclasses.replace(mesh, vertex_normals=rng.normal(size=(mesh.n_vertices, 3)),
                               vertex_colors=rng.random((mesh.n_vertices, 3)))
    poly = mesh.to_pyvista()
    assert type(poly).__name__ == "PolyData" and host_of(poly).name == "pyvista"
    assert poly.n_points == mesh.n_vertices and poly.n_cells == mesh.n_faces
    assert np.asarray(poly.points).tobytes() == mesh.vertices.tobytes()
    np.testing.assert_array_equal(poly.regular_faces, mesh.faces)
    for key in ("input_index", "component"):
        assert key in poly.point_data
    for key in ("alpha", "em_class", "component", "Normals"):
        assert key in poly.cell_data
    back = from_pyvista(poly)
    assert set(carried(back)) == set(ATTRIBUTES)
    assert back.vertices.tobytes() == mesh.vertices.tobytes()
    np.testing.assert_array_equal(back.faces, mesh.faces)
    np.testing.assert_array_equal(back.vertex_normals, mesh.vertex_normals)
    np.testing.assert_array_equal(back.vertex_colors, mesh.vertex_colors)
    for name in ATTRIBUTES:
        np.testing.assert_array_equal(getattr(back, name), getattr(mesh, name), err_msg=name)
    assert back.alpha == mesh.alpha


def test_file_round_trip_keeps_attributes(spectrum, tmp_path):  # type: ignore[no-untyped-def]
    mesh = spectrum.at(0.35).mesh()
    for ext in ("vtp", "vtk"):
        path = tmp_path / f"shape.{ext}"
        mesh.to_pyvista().save(path)
        back = from_object(pv.read(path))
        assert back.vertices.tobytes() == mesh.vertices.tobytes()
        np.testing.assert_array_equal(back.faces, mesh.faces)
        for name in ATTRIBUTES:
            np.testing.assert_array_equal(getattr(back, name), getattr(mesh, name))


def test_pyvista_checks_on_our_mesh(spectrum):  # type: ignore[no-untyped-def]
    """pyvista's own measures agree with ours; clean() merges the copies manifold=True made,
    which the shipped verdicts and watertight_report record (docs/pyvista.md)."""
    shape = spectrum.at(0.35)
    mesh = shape.mesh(manifold=True)
    poly = to_pyvista(mesh)
    assert poly.volume == pytest.approx(float(shape.volume), rel=1e-9)
    assert poly.area == pytest.approx(mesh.area, rel=1e-12)
    assert poly.n_open_edges == 0
    assert bool(poly.field_data["is_watertight"][0]) and bool(poly.field_data["is_manifold"][0])
    assert watertight_report(poly)["is_watertight"]
    merged = poly.clean()
    assert merged.n_points <= poly.n_points  # merges coincident copies where the solid pinches


def test_interior_tetrahedra_grid(spectrum):  # type: ignore[no-untyped-def]
    for alpha in (0.2, 0.35, 10.0):
        shape = spectrum.at(alpha)
        grid = to_pyvista_grid(shape)
        assert type(grid).__name__ == "UnstructuredGrid"
        n_solid = int(np.count_nonzero(shape.tetrahedra.state == 3))
        assert grid.n_cells == n_solid
        if n_solid:
            assert set(np.unique(grid.celltypes)) == {pv.CellType.TETRA}
            assert grid.volume == pytest.approx(float(shape.volume), rel=1e-9)
            ids = np.asarray(grid.point_data["input_index"])
            assert np.asarray(grid.points).tobytes() == shape.points[ids].tobytes()
            assert (np.asarray(grid.cell_data["rho"]) < alpha).all()
        cloud = from_object(grid)  # a grid reads as its points, as open3d's TetraMesh
        assert cloud.n_faces == 0 and cloud.extra["point_cloud"]


def test_convert_to_and_from_pyvista(spectrum):  # type: ignore[no-untyped-def]
    mesh = spectrum.at(0.35).mesh()
    poly = convert(mesh, to="pyvista", color_by="component")
    np.testing.assert_array_equal(np.asarray(poly.cell_data["colors"]).shape, (mesh.n_faces, 3))
    for target in ("trimesh", "open3d", "pymeshlab"):
        pytest.importorskip({"pymeshlab": "pymeshlab"}.get(target, target))
        other = convert(poly, to=target)
        again = from_object(convert(other, to="pyvista"))
        assert again.vertices.tobytes() == mesh.vertices.tobytes()
        np.testing.assert_array_equal(again.faces, mesh.faces)
    cloud = pv.PolyData(spectrum.points)
    spec = AlphaSpectrum(cloud, backend="scipy")  # the input door reads pyvista clouds
    np.testing.assert_array_equal(spec.points, spectrum.points)
    assert type(convert(cloud, to="pyvista")).__name__ == "PolyData"


def test_polygons_are_triangulated():  # type: ignore[no-untyped-def]
    cube = pv.Cube()  # quads
    mesh = from_pyvista(cube)
    assert mesh.n_faces == 12 and mesh.is_watertight


def test_empty_mesh(spectrum):  # type: ignore[no-untyped-def]
    empty = TriangleMesh(np.empty((0, 3)), np.empty((0, 3), int))
    poly = to_pyvista(empty)
    assert poly.n_points == 0
    assert from_pyvista(poly).n_vertices == 0


def _image(fig):  # type: ignore[no-untyped-def]
    fig.canvas.draw()
    return np.asarray(fig.canvas.buffer_rgba())[..., :3]


def test_offscreen_picture_with_pyvista(spectrum, tmp_path):  # type: ignore[no-untyped-def]
    """Rendered by VTK offscreen: the picture has the shape's colours and is saved as PNG."""
    pytest.importorskip("matplotlib")
    from alphashape3d_plugins.plot import plot_shape, render_pyvista

    mesh = spectrum.at(0.35).mesh()
    try:
        img = render_pyvista(mesh, window_size=(200, 160))
    except RuntimeError as exc:  # pragma: no cover - a machine without offscreen OpenGL
        pytest.skip(f"VTK cannot render offscreen here: {exc}")
    assert img.shape == (160, 200, 3) and img.dtype == np.uint8
    background = (img == 255).all(axis=2)
    assert 0.05 < 1 - background.mean() < 0.95  # the shape covers part of the picture
    fig = plot_shape(mesh, tmp_path / "shape.png", engine="pyvista", figsize=(3, 2.5))
    assert "component(s)" in fig.texts[0].get_text()
    assert (tmp_path / "shape.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    fig2 = plot_shape(mesh, engine="matplotlib", figsize=(3, 2.5))
    assert _image(fig2).shape[2] == 3
    with pytest.raises(ValueError, match="engine must be one of"):
        plot_shape(mesh, engine="vtk")
