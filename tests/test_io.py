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
from alphashape3d_plugins.util.files import atomic_write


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


@pytest.mark.parametrize("lines, faces", [
    (["3 0 1 2 7", "3 0 1 3 9"], [[0, 1, 2], [0, 1, 3]]),            # trailing values
    (["3 0 1 2", "4 0 1 2 3"], [[0, 1, 2], [0, 1, 2], [0, 2, 3]]),   # mixed sizes
    (["4 0 1 2 3 5 5", "3 1 2 3 6"], [[0, 1, 2], [0, 2, 3], [1, 2, 3]]),
])
def test_ascii_polygon_lines_read_alike_in_ply_and_off(tmp_path: Path, lines: list[str],
                                                       faces: list[list[int]]) -> None:
    verts = "0 0 0\n1 0 0\n0 1 0\n0 0 1\n"
    off = tmp_path / "p.off"
    off.write_text(f"OFF\n4 {len(lines)} 0\n{verts}" + "\n".join(lines) + "\n")
    ply = tmp_path / "p.ply"
    ply.write_text("ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\n"
                   "property float y\nproperty float z\n"
                   f"element face {len(lines)}\nproperty list uchar int vertex_indices\n"
                   "end_header\n" + verts + "\n".join(lines) + "\n")
    for f in (off, ply):
        np.testing.assert_array_equal(read_points(f)[1]["faces"], faces)


@pytest.mark.parametrize("line", ["4 0 1 2", "x 0 1 2", "0", "3 0 1 2.5"])
def test_bad_ascii_polygon_lines(tmp_path: Path, line: str) -> None:
    verts = "0 0 0\n1 0 0\n0 1 0\n0 0 1\n"
    off = tmp_path / "bad.off"
    off.write_text(f"OFF\n4 2 0\n{verts}3 0 1 2\n{line}\n")
    ply = tmp_path / "bad.ply"
    ply.write_text("ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\n"
                   "property float y\nproperty float z\nelement face 2\n"
                   "property list uchar int vertex_indices\nend_header\n"
                   f"{verts}3 0 1 2\n{line}\n")
    for f in (off, ply):
        with pytest.raises(ValueError, match="face"):
            read_points(f)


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
    with pytest.raises(RuntimeError), atomic_write(target, "wb") as fh:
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


# ============================================================================ issue 13: files
# ----------------------------------------------------------------------------- text headers
HEADERLESS = np.array([[0.1, 0.2, 0.3], [1.5, -2.0, 3e-5], [4.0, 5.0, 6.0], [7, 8, 9.25]])


def _rows(pts: np.ndarray, sep: str, quote: str = "") -> str:
    return "".join(sep.join(f"{quote}{float(v)!r}{quote}" for v in row) + "\n" for row in pts)


@pytest.mark.parametrize("ext,sep", [(".csv", ","), (".txt", " "), (".xyz", "\t"),
                                     (".csv", ";")])
@pytest.mark.parametrize("variant", ["plain", "bom", "quoted", "bom+quoted", "crlf"])
def test_first_row_is_data_unless_it_cannot_be_numbers(tmp_path: Path, ext: str, sep: str,
                                                        variant: str) -> None:
    """BOM (Excel's CSV UTF-8), quoted numbers, CRLF: the first point is never dropped."""
    text = _rows(HEADERLESS, sep, '"' if "quoted" in variant else "")
    if variant == "crlf":
        text = text.replace("\n", "\r\n")
    data = text.encode()
    if "bom" in variant:
        data = b"\xef\xbb\xbf" + data
    f = tmp_path / f"p{ext}"
    f.write_bytes(data)
    pts, _ = read_points(f)
    np.testing.assert_array_equal(pts, HEADERLESS)


@pytest.mark.parametrize("spelling", ["inf", "Infinity", "-infinity", "+INF", "nan", "NaN",
                                      "-nan"])
def test_non_finite_first_row_is_data_not_header(tmp_path: Path, spelling: str) -> None:
    f = tmp_path / "p.xyz"
    f.write_text(f"{spelling} 0 0\n" + _rows(HEADERLESS, " "))
    pts, _ = read_points(f)
    assert len(pts) == len(HEADERLESS) + 1 and not np.isfinite(pts[0, 0])
    np.testing.assert_array_equal(pts[1:], HEADERLESS)


@pytest.mark.parametrize("header", ["x,y,z", '"x","y","z"', "\ufeffX,Y,Z", "id,z,y,x"])
def test_real_headers_still_name_columns(tmp_path: Path, header: str) -> None:
    f = tmp_path / "p.csv"
    cols = 4 if header.startswith("id") else 3
    body = HEADERLESS if cols == 3 else np.c_[np.arange(4), HEADERLESS[:, ::-1]]
    f.write_text(header + "\n" + _rows(body, ","), encoding="utf-8")
    pts, _ = read_points(f)
    np.testing.assert_array_equal(pts, HEADERLESS)


@pytest.mark.parametrize("cell", ["1_0", "0x10", "1,5.0"])
def test_not_numbers_are_refused_not_skipped(tmp_path: Path, cell: str) -> None:
    f = tmp_path / "p.xyz"
    f.write_text("0 0 0\n" + f"{cell} 2 3\n")
    with pytest.raises(FileFormatError, match="could not convert|not a number"):
        read_points(f)


def test_is_number_is_stricter_than_float() -> None:
    from alphashape3d_plugins.io.text import is_number

    assert float("1_0") == 10.0  # the trap
    assert not is_number("1_0") and is_number("1e-3") and is_number('"0.5"')
    assert is_number("-Infinity") and not is_number("x") and not is_number("")


# ----------------------------------------------------------------------------- .pts
@pytest.mark.parametrize("count_line", [True, False])
@pytest.mark.parametrize("width", [3, 4, 6, 7])
def test_pts_files(tmp_path: Path, count_line: bool, width: int) -> None:
    rng = np.random.default_rng(width)
    pts = rng.uniform(-5, 5, (30, 3)).round(4)
    extra = {3: np.empty((30, 0)), 4: rng.integers(-2048, 2047, (30, 1)),
             6: rng.integers(0, 256, (30, 3)), 7: np.c_[rng.integers(-2048, 2047, (30, 1)),
                                                       rng.integers(0, 256, (30, 3))]}[width]
    rows = np.c_[pts, extra]
    f = tmp_path / "scan.pts"
    f.write_text((f"{len(rows)}\n" if count_line else "")
                 + "".join(" ".join(f"{v:g}" for v in r) + "\n" for r in rows))
    back, a = read_points(f)
    np.testing.assert_array_equal(back, pts)
    if width in (4, 7):
        np.testing.assert_array_equal(a["intensity"], extra[:, 0])
    if width >= 6:
        np.testing.assert_allclose(a["colors"] * 255, extra[:, -3:])


def test_pts_with_several_scans(tmp_path: Path) -> None:
    f = tmp_path / "two.pts"
    f.write_text("2\n0 0 0 1\n1 0 0 2\n3\n0 1 0 3\n0 0 1 4\n1 1 1 5\n")
    pts, a = read_points(f)
    assert pts.shape == (5, 3)
    np.testing.assert_array_equal(a["intensity"], [1, 2, 3, 4, 5])


# ----------------------------------------------------------------------------- chunking
@pytest.mark.parametrize("ext", [".xyz", ".csv", ".off", ".obj", ".ply-ascii", ".stl-ascii",
                                 ".pts"])
def test_bounded_chunks_give_the_same_result(tmp_path: Path, ext: str,
                                             monkeypatch: pytest.MonkeyPatch) -> None:
    """Chunks and batches cut lines anywhere: the result is that of one big read."""
    from alphashape3d_plugins.io import _common

    rng = np.random.default_rng(5)
    pts = rng.normal(size=(60, 3))
    faces = rng.integers(0, 60, (40, 3))
    f = tmp_path / ("m" + ext.split("-")[0])
    if ext == ".ply-ascii":
        f.write_text("ply\nformat ascii 1.0\nelement vertex 60\nproperty double x\n"
                     "property double y\nproperty double z\nelement face 40\n"
                     "property list uchar int vertex_indices\nend_header\n"
                     + _rows(pts, " ") + "".join(f"3 {a} {b} {c}\n" for a, b, c in faces))
    elif ext == ".stl-ascii":
        f.write_text("solid s\n" + "".join(
            " facet normal 0 0 1\n  outer loop\n" + "".join(
                f"   vertex {float(x)!r} {float(y)!r} {float(z)!r}\n" for x, y, z in pts[t]) +
            "  endloop\n endfacet\n" for t in faces) + "endsolid s\n")
    elif ext == ".pts":
        f.write_text("60\n" + _rows(pts, " "))
    elif ext in (".off", ".obj"):
        write_mesh(f, TriangleMesh(pts, faces))
    else:
        write_points(f, pts)
    whole_pts, whole = read_points(f)
    monkeypatch.setattr(_common, "CHUNK_BYTES", 7)
    monkeypatch.setattr(_common, "BATCH_LINES", 3)
    small_pts, small = read_points(f)
    np.testing.assert_array_equal(small_pts, whole_pts)
    assert small.keys() == whole.keys()
    if "faces" in whole:
        np.testing.assert_array_equal(small["faces"], whole["faces"])
    if ext not in (".stl-ascii",):
        np.testing.assert_array_equal(whole_pts, pts)


# ----------------------------------------------------------------------------- sparse files
_RSS_SCRIPT = """
import resource, sys, time
from alphashape3d_plugins.io import FileFormatError, read_points
base = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
t = time.perf_counter()
try:
    read_points(sys.argv[1])
    outcome = "read"
except FileFormatError as exc:
    outcome = "refused: " + str(exc)
took = time.perf_counter() - t
grown = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - base
print(grown, took)
print(outcome)
"""

_SPARSE = {
    "hole.xyz": b"0 0 0\n1 0 0\n0 1 0\n",
    "hole.csv": b"x,y,z\n0,0,0\n",
    "hole.pts": b"1000000\n0 0 0 1\n",
    "hole.obj": b"v 0 0 0\nv 1 0 0\n",
    "hole_ascii.ply": (b"ply\nformat ascii 1.0\nelement vertex 100000000\nproperty float x\n"
                       b"property float y\nproperty float z\nend_header\n0 0 0\n"),
    "hole_binary.ply": (b"ply\nformat binary_little_endian 1.0\nelement vertex 900000000\n"
                        b"property double x\nproperty double y\nproperty double z\n"
                        b"end_header\n"),
    "hole.off": b"OFF\n100000000 0 0\n0 0 0\n",
    "hole.stl": b"solid big\n facet normal 0 0 1\n",
    "zeros.xyz": b"",
}


@pytest.mark.parametrize("name", sorted(_SPARSE))
def test_2gb_sparse_file_is_refused_from_its_first_bytes(tmp_path: Path, name: str) -> None:
    import subprocess
    import sys

    f = tmp_path / name
    with open(f, "wb") as fh:
        fh.write(_SPARSE[name])
        fh.truncate(2 * 1024**3)  # a 2 GiB file that takes no disk: the rest reads as zeros
    res = subprocess.run([sys.executable, "-c", _RSS_SCRIPT, str(f)], capture_output=True,
                         text=True, timeout=120, env=dict(os.environ))
    assert res.returncode == 0, res.stderr
    first, outcome = res.stdout.strip().splitlines()
    grown_kib, took = float(first.split()[0]), float(first.split()[1])
    assert outcome.startswith("refused"), outcome
    assert grown_kib < 200 * 1024, f"{grown_kib / 1024:.0f} MiB to refuse {name}"  # not 2 GiB
    assert took < 30


# ----------------------------------------------------------------------------- empty meshes
@pytest.mark.parametrize("ext", [".ply", ".off", ".obj", ".stl"])
def test_every_written_file_reads_back_even_empty(tmp_path: Path, ext: str) -> None:
    from alphashape3d_plugins.io import read_mesh

    empty = TriangleMesh(np.empty((0, 3)), np.empty((0, 3), dtype=int))
    back = read_mesh(write_mesh(tmp_path / f"e{ext}", empty))
    assert back.n_vertices == 0 and back.n_faces == 0
    full = read_mesh(write_mesh(tmp_path / f"t{ext}", tetra()))
    assert full.n_faces == 4
    if ext != ".stl":
        np.testing.assert_array_equal(full.faces, tetra().faces)


def test_read_mesh_keeps_ply_attributes(tmp_path: Path, shape_mesh: TriangleMesh) -> None:
    from alphashape3d_plugins.io import read_mesh

    back = read_mesh(aio.write_ply(tmp_path / "m.ply", shape_mesh))
    for name in ("vertices", "faces", "face_class", "face_alpha", "face_component",
                 "vertex_component", "vertex_ids"):
        np.testing.assert_array_equal(getattr(back, name), getattr(shape_mesh, name))


# ----------------------------------------------------------------------------- STL float32
def test_stl_warns_when_float32_merges_vertices(tmp_path: Path) -> None:
    import warnings

    m = tetra()
    v = np.vstack([m.vertices, m.vertices[1] + [1e-12, 0, 0]])
    near = TriangleMesh(v, np.vstack([m.faces, [[0, 4, 2]]]))
    with pytest.warns(UserWarning, match="float32"):
        aio.write_stl(tmp_path / "near.stl", near)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        aio.write_stl(tmp_path / "ok.stl", m)  # float32-exact: silent


# ----------------------------------------------------------------------------- atomic writes
def test_overwrite_keeps_the_destination_mode(tmp_path: Path) -> None:
    for mode in (0o600, 0o640, 0o604):
        target = tmp_path / f"m{mode:o}.ply"
        target.write_bytes(b"old")
        target.chmod(mode)
        write_mesh(target, tetra())
        assert target.stat().st_mode & 0o777 == mode
        assert read_points(target)[0].shape == (4, 3)


def test_no_umask_change_and_fsync_of_file_and_folder(tmp_path: Path,
                                                      monkeypatch: pytest.MonkeyPatch) -> None:
    import stat

    from alphashape3d_plugins.util import files

    def no_umask(mask: int) -> int:
        raise AssertionError("os.umask is process-wide: never called during a write")

    synced: list[str] = []
    real_fsync = os.fsync

    def fsync(fd: int) -> None:
        synced.append("dir" if stat.S_ISDIR(os.fstat(fd).st_mode) else "file")
        real_fsync(fd)

    monkeypatch.setattr(files.os, "umask", no_umask)
    monkeypatch.setattr(files.os, "fsync", fsync)
    aio.write_off(tmp_path / "a.off", tetra())
    assert synced == ["file", "dir"]


def test_symlink_output_is_followed(tmp_path: Path) -> None:
    real = tmp_path / "data" / "real.ply"
    real.parent.mkdir()
    real.write_bytes(b"old")
    link = tmp_path / "link.ply"
    link.symlink_to(real)
    write_mesh(link, tetra())
    assert link.is_symlink() and os.readlink(link) == str(real)
    assert read_points(real)[1]["faces"].shape == (4, 3)
    assert not list(real.parent.glob(".*.part")) and not list(tmp_path.glob(".*.part"))
    dangling = tmp_path / "dangling.off"
    dangling.symlink_to(tmp_path / "data" / "new.off")
    write_mesh(dangling, tetra())
    assert (tmp_path / "data" / "new.off").exists() and dangling.is_symlink()


def test_symlink_loop_output_and_input(tmp_path: Path) -> None:
    import errno

    a, b = tmp_path / "a.ply", tmp_path / "b.ply"
    a.symlink_to(b)
    b.symlink_to(a)
    with pytest.raises(OSError) as out_err:
        write_mesh(a, tetra())
    assert out_err.value.errno == errno.ELOOP
    with pytest.raises(OSError) as in_err:
        read_points(a)
    assert in_err.value.errno == errno.ELOOP and "loop" in str(in_err.value)
    assert not isinstance(in_err.value, FileNotFoundError)
    broken = tmp_path / "broken.ply"
    broken.symlink_to(tmp_path / "nowhere.ply")
    with pytest.raises(FileNotFoundError, match="broken symbolic link"):
        read_points(broken)


def test_temporary_file_is_named_recognisably(tmp_path: Path) -> None:
    import re

    from alphashape3d_plugins.util.files import PART_GLOB, atomic_write

    target = tmp_path / "out.ply"
    with atomic_write(target, "wb") as fh:
        fh.write(b"x")
        parts = list(tmp_path.glob(PART_GLOB))
        assert len(parts) == 1
        assert re.fullmatch(r"\.out\.ply\.alphashape3d-[0-9a-f]{8}\.part", parts[0].name)
    assert not list(tmp_path.glob(PART_GLOB)) and target.read_bytes() == b"x"


@pytest.mark.parametrize("error", [RuntimeError, KeyboardInterrupt, OSError])
def test_no_part_file_after_a_python_level_failure(tmp_path: Path, error: type) -> None:
    from alphashape3d_plugins.util.files import atomic_write

    target = tmp_path / "t.off"
    target.write_text("old")
    with pytest.raises(error), atomic_write(target, "w") as fh:
        fh.write("partial")
        raise error("boom")
    assert target.read_text() == "old" and os.listdir(tmp_path) == ["t.off"]


def test_stale_parts_are_cleaned_only_when_safe(tmp_path: Path) -> None:
    import fcntl

    from alphashape3d_plugins.util.files import STALE_AFTER_S, atomic_write

    old = time.time() - STALE_AFTER_S - 60
    stale = tmp_path / ".x.ply.alphashape3d-0123abcd.part"
    locked = tmp_path / ".y.ply.alphashape3d-89abcdef.part"
    fresh = tmp_path / ".z.ply.alphashape3d-00000000.part"
    foreign = tmp_path / ".x.ply.1234.part"  # not ours: never touched
    for p in (stale, locked, fresh, foreign):
        p.write_bytes(b"junk")
    for p in (stale, locked, foreign):
        os.utime(p, (old, old))
    with open(locked, "rb+") as held:
        fcntl.flock(held.fileno(), fcntl.LOCK_EX)
        with atomic_write(tmp_path / "new.ply") as fh:
            fh.write(b"x")
    left = sorted(p.name for p in tmp_path.iterdir())
    assert stale.name not in left
    assert {locked.name, fresh.name, foreign.name, "new.ply"} == set(left)


def test_concurrent_writes_from_threads(tmp_path: Path) -> None:
    from concurrent.futures import ThreadPoolExecutor

    def job(i: int) -> int:
        target = tmp_path / f"m{i}.ply"
        if i % 2:
            target.write_bytes(b"old")
            target.chmod(0o600)
        write_mesh(target, tetra())
        return target.stat().st_mode & 0o777

    with ThreadPoolExecutor(4) as pool:
        modes = list(pool.map(job, range(16)))
    mask = os.umask(0)
    os.umask(mask)
    assert all(m == (0o600 if i % 2 else 0o666 & ~mask) for i, m in enumerate(modes))
    assert not list(tmp_path.glob(".*.part"))


# ----------------------------------------------------------------------------- registry
def test_registry_dispatch_and_register(tmp_path: Path) -> None:
    from alphashape3d_plugins.io import FORMATS, READ_FORMATS, FileFormat, register

    for fmt in FORMATS.values():
        assert fmt.extensions and all(e.startswith(".") for e in fmt.extensions)
        assert fmt.read or fmt.write_mesh or fmt.write_points
    assert READ_FORMATS[".pts"] == "pts" and ".glb" in aio.WRITE_FORMATS

    def read_fake(path: Path, size: int) -> tuple[np.ndarray, dict]:
        return np.eye(4)[:, :3].copy(), {}

    register(FileFormat("fake", (".fake",), read=read_fake))
    try:
        (tmp_path / "a.fake").write_text("anything")
        pts, a = read_points(tmp_path / "a.fake")
        assert pts.shape == (4, 3) and a["format"] == "fake"
    finally:
        del FORMATS["fake"]
        del READ_FORMATS[".fake"]


def test_many_writes_into_one_folder_scan_it_once(tmp_path: Path,
                                                  monkeypatch: pytest.MonkeyPatch) -> None:
    from alphashape3d_plugins.util import files

    scans: list[Path] = []
    real = files.clean_stale_parts
    monkeypatch.setattr(files, "clean_stale_parts",
                        lambda folder, **kw: scans.append(Path(folder)) or real(folder, **kw))
    for i in range(50):
        with files.atomic_write(tmp_path / f"tile{i}.bin") as fh:
            fh.write(b"x")
    assert scans == [tmp_path]  # not once per file: n writes stay O(n)
