"""File IO: every reader and writer round-trips; every bad file gives one clear error."""

from __future__ import annotations

import os
import time
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from alphashape3d_plugins import AlphaSpectrum, TriangleMesh
from alphashape3d_plugins import io as aio
from alphashape3d_plugins.io import FileFormatError, read_points, write_mesh, write_points


@pytest.fixture(scope="module")
def shape_mesh() -> TriangleMesh:
    rng = np.random.default_rng(3)
    pts = rng.normal(size=(300, 3))
    return AlphaSpectrum(pts, backend="scipy").at(0.8).mesh()


def tetra() -> TriangleMesh:
    v = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]])
    f = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])
    return TriangleMesh(v, f, face_alpha=np.arange(4.0), face_component=np.zeros(4, int),
                        vertex_component=np.zeros(4, int), vertex_ids=np.arange(4))


# ----------------------------------------------------------------------------- round trips
@pytest.mark.parametrize("ext", [".ply", ".off", ".obj"])
def test_mesh_round_trip_exact(tmp_path: Path, shape_mesh: TriangleMesh, ext: str) -> None:
    out = write_mesh(tmp_path / f"m{ext}", shape_mesh)
    pts, attrs = read_points(out)
    np.testing.assert_array_equal(pts, shape_mesh.vertices)  # bit-exact float64
    np.testing.assert_array_equal(attrs["faces"], shape_mesh.faces)


def test_ply_keeps_attributes(tmp_path: Path, shape_mesh: TriangleMesh) -> None:
    out = aio.write_ply(tmp_path / "m.ply", shape_mesh)
    _, a = read_points(out)
    assert a["format"] == "ply-binary_little_endian"
    np.testing.assert_array_equal(a["component"], shape_mesh.vertex_component)
    np.testing.assert_array_equal(a["input_index"], shape_mesh.vertex_ids)
    np.testing.assert_array_equal(a["face_class"], shape_mesh.face_class)
    np.testing.assert_array_equal(a["face_quality"], shape_mesh.face_alpha)
    np.testing.assert_array_equal(a["face_component"], shape_mesh.face_component)
    head = out.read_bytes()[:800].decode("ascii", "replace")
    assert "property double x" in head and "property double quality" in head


def test_ply_normals_colors_round_trip(tmp_path: Path) -> None:
    m = tetra()
    colors = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0.2, 0.4, 1.0]])
    normals = np.eye(4)[:, :3] + 0.5
    m2 = TriangleMesh(m.vertices, m.faces, vertex_colors=colors, vertex_normals=normals)
    _, a = read_points(aio.write_ply(tmp_path / "c.ply", m2))
    np.testing.assert_array_equal(a["normals"], normals)
    np.testing.assert_allclose(a["colors"], colors, atol=0.5 / 255)


def test_stl_merges_corners(tmp_path: Path, shape_mesh: TriangleMesh) -> None:
    out = aio.write_stl(tmp_path / "m.stl", shape_mesh)
    pts, a = read_points(out)
    assert a["format"] == "stl-binary" and len(a["faces"]) == shape_mesh.n_faces
    # float32 storage, shared corners merged back into one vertex each
    unique32 = np.unique(shape_mesh.vertices.astype(np.float32), axis=0)
    assert len(pts) == len(unique32)
    np.testing.assert_allclose(pts[a["faces"]], shape_mesh.vertices[shape_mesh.faces],
                               rtol=1e-6, atol=1e-6)


def test_ascii_stl(tmp_path: Path) -> None:
    f = tmp_path / "a.stl"
    f.write_text("solid t\n facet normal 0 0 1\n  outer loop\n   vertex 0 0 0\n   vertex 1 0 0\n"
                 "   vertex 0 1 0\n  endloop\n endfacet\n facet normal 0 0 1\n  outer loop\n"
                 "   vertex 1 0 0\n   vertex 0 1 0\n   vertex 0 0 1\n  endloop\n endfacet\n"
                 "endsolid t\n")
    pts, a = read_points(f)
    assert pts.shape == (4, 3) and a["format"] == "stl-ascii"
    np.testing.assert_array_equal(a["faces"], [[0, 1, 2], [1, 2, 3]])


def test_glb(tmp_path: Path, shape_mesh: TriangleMesh) -> None:
    trimesh = pytest.importorskip("trimesh")
    out = write_mesh(tmp_path / "m.glb", shape_mesh)
    scene = trimesh.load(str(out))
    geom = next(iter(scene.geometry.values())) if hasattr(scene, "geometry") else scene
    assert len(geom.faces) == shape_mesh.n_faces


def test_other_libraries_read_our_ply(tmp_path: Path, shape_mesh: TriangleMesh) -> None:
    o3d = pytest.importorskip("open3d")
    out = aio.write_ply(tmp_path / "m.ply", shape_mesh)
    m = o3d.io.read_triangle_mesh(str(out))
    assert len(m.vertices) == shape_mesh.n_vertices and len(m.triangles) == shape_mesh.n_faces
    np.testing.assert_array_equal(np.asarray(m.vertices), shape_mesh.vertices)


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow,
                                                                 HealthCheck.function_scoped_fixture])
@given(pts=arrays(np.float64, st.tuples(st.integers(1, 40), st.just(3)),
                  elements=st.floats(-1e12, 1e12, allow_nan=False, width=64)),
       ext=st.sampled_from([".csv", ".txt", ".xyz", ".npy"]))
def test_point_files_round_trip_exactly(tmp_path: Path, pts: np.ndarray, ext: str) -> None:
    out = write_points(tmp_path / f"p{ext}", pts, {"label": np.arange(len(pts))})
    back, _ = read_points(out)
    np.testing.assert_array_equal(back, pts)


# ----------------------------------------------------------------------------- readers
def test_ascii_ply_with_quads_normals_colors(tmp_path: Path) -> None:
    f = tmp_path / "q.ply"
    f.write_text("ply\nformat ascii 1.0\ncomment a quad\nelement vertex 4\nproperty float x\n"
                 "property float y\nproperty float z\nproperty float nx\nproperty float ny\n"
                 "property float nz\nproperty uchar red\nproperty uchar green\n"
                 "property uchar blue\nelement face 1\nproperty list uchar int vertex_indices\n"
                 "end_header\n0 0 0 0 0 1 255 0 0\n1 0 0 0 0 1 0 255 0\n1 1 0 0 0 1 0 0 255\n"
                 "0 1 0 0 0 1 255 255 255\n4 0 1 2 3\n")
    pts, a = read_points(f)
    assert pts.shape == (4, 3)
    np.testing.assert_array_equal(a["faces"], [[0, 1, 2], [0, 2, 3]])
    np.testing.assert_array_equal(a["normals"][:, 2], 1.0)
    np.testing.assert_array_equal(a["colors"][0], [1, 0, 0])


def test_big_endian_ply_and_point_cloud_ply(tmp_path: Path) -> None:
    pts = np.random.default_rng(0).normal(size=(20, 3))
    f = tmp_path / "be.ply"
    head = (b"ply\nformat binary_big_endian 1.0\nelement vertex 20\nproperty double x\n"
            b"property double y\nproperty double z\nend_header\n")
    f.write_bytes(head + pts.astype(">f8").tobytes())
    back, a = read_points(f)
    np.testing.assert_array_equal(back, pts)
    assert "faces" not in a


def test_binary_ply_mixed_polygons_reads_vertices(tmp_path: Path) -> None:
    v = np.eye(4)[:, :3].astype("<f4")
    faces = b"".join([np.uint8(3).tobytes() + np.array([0, 1, 2], "<i4").tobytes(),
                      np.uint8(4).tobytes() + np.array([0, 1, 2, 3], "<i4").tobytes()])
    f = tmp_path / "mixed.ply"
    f.write_bytes(b"ply\nformat binary_little_endian 1.0\nelement vertex 4\nproperty float x\n"
                  b"property float y\nproperty float z\nelement face 2\n"
                  b"property list uchar int vertex_indices\nend_header\n" + v.tobytes() + faces)
    pts, a = read_points(f)
    np.testing.assert_array_equal(pts, v)
    assert "faces" not in a  # lists of mixed lengths in binary are skipped, vertices kept


def test_off_variants(tmp_path: Path) -> None:
    f = tmp_path / "c.off"
    f.write_text("COFF\n# comment\n5 2 0\n0 0 0 255 0 0 255\n1 0 0 0 255 0 255\n"
                 "0 1 0 0 0 255 255\n0 0 1 10 10 10 255\n1 1 1 0 0 0 255\n"
                 "3 0 1 2\n4 1 2 3 4 255 0 0\n")
    pts, a = read_points(f)
    assert pts.shape == (5, 3)
    np.testing.assert_array_equal(a["colors"][1], [0, 1, 0])
    np.testing.assert_array_equal(a["faces"], [[0, 1, 2], [1, 2, 3], [1, 3, 4]])
    g = tmp_path / "inline.off"
    g.write_text("OFF 4 1 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 1 2\n")
    assert read_points(g)[0].shape == (4, 3)


def test_obj_negative_and_slashed_indices(tmp_path: Path) -> None:
    f = tmp_path / "m.obj"
    f.write_text("# obj\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nf 1/1/1 2/2/1 3/3/1\n"
                 "v 0 0 1 0.5 0.5 0.5\nf -1//1 -2//1 -3//1\n")
    pts, a = read_points(f)
    assert pts.shape == (4, 3)
    np.testing.assert_array_equal(a["faces"], [[0, 1, 2], [3, 2, 1]])


def test_text_with_header_and_delimiters(tmp_path: Path) -> None:
    f = tmp_path / "p.csv"
    f.write_text("id,z,y,x,r,g,b\n0,3,2,1,255,0,0\n1,6,5,4,0,255,0\n")
    pts, a = read_points(f)
    np.testing.assert_array_equal(pts, [[1, 2, 3], [4, 5, 6]])
    np.testing.assert_array_equal(a["colors"], [[1, 0, 0], [0, 1, 0]])
    g = tmp_path / "p.txt"
    g.write_text("// scanner\n# x y z intensity\n1;2;3;9\n4;5;6;9\n")
    np.testing.assert_array_equal(read_points(g)[0], [[1, 2, 3], [4, 5, 6]])


def test_npy_structured(tmp_path: Path) -> None:
    arr = np.zeros(3, dtype=[("x", "f4"), ("y", "f4"), ("z", "f4"), ("i", "u2")])
    arr["x"] = [1, 2, 3]
    np.save(tmp_path / "s.npy", arr)
    pts, _ = read_points(tmp_path / "s.npy")
    np.testing.assert_array_equal(pts[:, 0], [1, 2, 3])


def test_las(tmp_path: Path) -> None:
    laspy = pytest.importorskip("laspy")
    pts = np.random.default_rng(1).uniform(0, 10, size=(50, 3)).round(3)
    las = laspy.create(point_format=2, file_version="1.2")
    las.header.scales = [0.001] * 3
    las.x, las.y, las.z = pts[:, 0], pts[:, 1], pts[:, 2]
    las.red = np.full(50, 65535)
    las.write(str(tmp_path / "p.las"))
    back, a = read_points(tmp_path / "p.las")
    np.testing.assert_allclose(back, pts, atol=1e-9)
    np.testing.assert_allclose(a["colors"][:, 0], 1.0)


# ----------------------------------------------------------------------------- bad files
PLY_HEAD = (b"ply\nformat binary_little_endian 1.0\nelement vertex %d\nproperty float x\n"
            b"property float y\nproperty float z\nend_header\n")
FACE_HEAD = (b"ply\nformat binary_little_endian 1.0\nelement vertex 4\nproperty float x\n"
             b"property float y\nproperty float z\nelement face 2\n"
             b"property list uchar int vertex_indices\nend_header\n")


def _faces(rows: list[list[int]]) -> bytes:
    rec = np.zeros(len(rows), dtype=[("n", "u1"), ("v", "<i4", 3)])
    rec["n"], rec["v"] = 3, rows
    return rec.tobytes()


def _npy_claiming(rows: int) -> bytes:
    import io as _io

    buf = _io.BytesIO()
    np.save(buf, np.zeros((10, 3)))
    data = buf.getvalue()
    return data.replace(b"(10, 3)", f"({rows}, 3)".encode()).replace(
        b" " * (len(str(rows)) - 2) + b"\n", b"\n", 1)


GARBAGE = np.random.default_rng(7).integers(0, 256, 4096, dtype=np.uint8).tobytes()
VERTS = np.eye(4)[:, :3].astype("<f4").tobytes()

BAD_FILES = {
    "empty.ply": (b"", "the file is empty"),
    "empty.xyz": (b"", "the file is empty"),
    "garbage.ply": (GARBAGE, "not a PLY file"),
    "garbage.off": (GARBAGE, "binary data"),
    "garbage.xyz": (GARBAGE, "binary data"),
    "garbage.obj": (GARBAGE, "binary data"),
    "garbage.stl": (GARBAGE, "binary STL header claims"),
    "garbage.npy": (GARBAGE, "not a NumPy .npy file"),
    "text.ply": (b"hello\n", "not a PLY file"),
    "noend.ply": (b"ply\nformat ascii 1.0\nelement vertex 3\n", "no 'end_header'"),
    "noformat.ply": (b"ply\nelement vertex 1\nproperty float x\nend_header\n",
                     "no 'format' line"),
    "truncated.ply": (PLY_HEAD % 100 + VERTS, "promises 100 vertex records"),
    "huge.ply": (PLY_HEAD % 2_000_000_000 + VERTS, "promises 2000000000 vertex records"),
    "novertex.ply": (PLY_HEAD % 0, "no vertices"),
    "noxyz.ply": (b"ply\nformat ascii 1.0\nelement vertex 1\nproperty float a\nend_header\n1\n",
                  "lacks x, y, z"),
    "truncated_faces.ply": (FACE_HEAD + VERTS + _faces([[0, 1, 2], [0, 1, 3]])[:-3],
                            "promises 2 face records"),
    "past_end.ply": (FACE_HEAD + VERTS + _faces([[0, 1, 2], [0, 1, 4]]),
                     "face 1 refers to vertex 4, but the file has 4 vertices"),
    "ascii_short.ply": (b"ply\nformat ascii 1.0\nelement vertex 5\nproperty float x\n"
                        b"property float y\nproperty float z\nend_header\n0 0 0\n1 1 1\n",
                        "promises 5 vertex lines"),
    "notoff.off": (b"PLY 1 2 3\n", "not an OFF file"),
    "nocounts.off": (b"OFF\n", "no counts line"),
    "badcounts.off": (b"OFF\nfour two zero\n", "counts line"),
    "truncated.off": (b"OFF\n10 1 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 1 2\n",
                      "promises 10 vertices and 1 faces"),
    "huge.off": (b"OFF\n2000000000 0 0\n0 0 0\n", "promises 2000000000 vertices"),
    "undercount.off": (b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n0.5 0.5 0.5\n3 0 1 2\n",
                       "not whole numbers"),
    "past_end.off": (b"OFF\n4 2 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 1 2\n3 0 1 7\n",
                     "face 1 refers to vertex 7, but the file has 4 vertices"),
    "novertex.off": (b"OFF\n0 0 0\n", "no vertices"),
    "binary.off": (b"OFF BINARY\n", "binary OFF is not supported"),
    "noverts.obj": (b"# nothing\nvn 0 0 1\n", "no vertices"),
    "past_end.obj": (b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n", "refers to vertex 8"),
    "short.stl": (b"solid\n", "no 'vertex' lines"),
    "truncated.stl": (b"\0" * 80 + np.uint32(10).tobytes() + b"\0" * 100,
                      "claims 10 triangles"),
    "twocols.csv": (b"1,2\n3,4\n", "need at least x y z"),
    "words.xyz": (b"1 2 3\n4 five 6\n", "could not convert"),
    "onlyheader.csv": (b"x,y,z\n", "header line but no points"),
    "comments.xyz": (b"# a\n# b\n", "only comments"),
    "flat.npy": (None, "expected (n, 3)"),
    "huge.npy": (_npy_claiming(900_000_000), "claims shape (900000000, 3)"),
    "pickle.npy": (None, "Python objects"),
    "unknown.abc": (b"1 2 3\n", "unknown point file type '.abc'"),
}


@pytest.mark.parametrize("name", sorted(BAD_FILES))
def test_bad_files_give_one_clear_error(tmp_path: Path, name: str) -> None:
    content, fragment = BAD_FILES[name]
    f = tmp_path / name
    if name == "flat.npy":
        np.save(f, np.zeros((5, 2)))
    elif name == "pickle.npy":
        np.save(f, np.array([{"a": 1}], dtype=object), allow_pickle=True)
    else:
        f.write_bytes(content)
    start = time.perf_counter()
    with pytest.raises(FileFormatError) as info:
        read_points(f)
    assert time.perf_counter() - start < 5  # a 2 GB claim is refused, not allocated
    msg = str(info.value)
    assert msg.startswith(str(f)) and fragment in msg, msg
    assert isinstance(info.value, ValueError) and "\n" not in msg


def test_missing_file_and_folder(tmp_path: Path) -> None:
    with pytest.raises(FileNotFoundError):
        read_points(tmp_path / "nope.ply")
    (tmp_path / "dir.ply").mkdir()
    with pytest.raises(FileFormatError, match="folder"):
        read_points(tmp_path / "dir.ply")


# ----------------------------------------------------------------------------- writers
def test_failed_write_leaves_nothing_behind(tmp_path: Path) -> None:
    target = tmp_path / "out.ply"
    target.write_bytes(b"old")
    with pytest.raises(RuntimeError), aio._atomic(target, "wb") as fh:
        fh.write(b"partial")
        raise RuntimeError("disk full")
    assert target.read_bytes() == b"old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.ply"]


def test_writer_error_mid_write_keeps_old_file(tmp_path: Path, shape_mesh: TriangleMesh,
                                               monkeypatch: pytest.MonkeyPatch) -> None:
    target = tmp_path / "m.off"
    target.write_text("old")

    def boom(*args: object, **kwargs: object) -> None:
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(aio.off, "format_rows", boom)
    with pytest.raises(OSError, match="No space"):
        aio.write_off(target, shape_mesh)
    assert target.read_text() == "old" and len(list(tmp_path.iterdir())) == 1


def test_written_file_mode_follows_umask(tmp_path: Path) -> None:
    out = aio.write_off(tmp_path / "t.off", tetra())
    mask = os.umask(0)
    os.umask(mask)
    assert out.stat().st_mode & 0o777 == 0o666 & ~mask


def test_write_errors(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    with pytest.raises(ValueError, match="unknown mesh file type '.xyz'"):
        write_mesh(tmp_path / "m.xyz", tetra())
    with pytest.raises(FileNotFoundError):
        write_mesh(tmp_path / "no" / "m.ply", tetra())

    def missing(module: str, *, extra: str) -> None:
        raise ImportError(f'{module} is not installed; this feature needs it: pip install '
                          f'"alphashape3d-plugins[{extra}]"')

    monkeypatch.setattr(aio.glb, "require", missing)
    with pytest.raises(ImportError, match=r"alphashape3d-plugins\[trimesh\]"):
        write_mesh(tmp_path / "m.glb", tetra())
    assert not (tmp_path / "m.glb").exists()


def test_empty_mesh_writes(tmp_path: Path) -> None:
    empty = TriangleMesh(np.empty((0, 3)), np.empty((0, 3), dtype=int))
    for ext in (".ply", ".off", ".obj", ".stl"):
        out = write_mesh(tmp_path / f"e{ext}", empty)
        assert out.stat().st_size > 0
        with pytest.raises(FileFormatError):  # no points to read back: a clear error
            read_points(out)
