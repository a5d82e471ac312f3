"""The ``alphashape3d`` command line: the paper's demo, each subcommand, exit codes, messages."""

from __future__ import annotations

import json
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from alphashape3d_plugins import AlphaSpectrum, TriangleMesh, cli
from alphashape3d_plugins import demo as ashdemo
from alphashape3d_plugins.io import read_points, write_mesh, write_points

from .helpers import ROOT, TORI, subprocess_env

Run = Callable[..., tuple[int, str, str]]


@pytest.fixture
def run(capsys: pytest.CaptureFixture[str]) -> Run:
    """Run the CLI in-process: (exit code, stdout, stderr)."""

    def call(*argv: object) -> tuple[int, str, str]:
        capsys.readouterr()
        code = cli.main([str(a) for a in argv])
        out, err = capsys.readouterr()
        return code, out, err

    return call


def _valid_png(path: Path) -> None:
    mpimg = pytest.importorskip("matplotlib.image")
    img = mpimg.imread(str(path))
    assert img.ndim == 3 and img.shape[0] > 200 and img.shape[1] > 200
    rgb = img[..., :3]
    not_white = (rgb < 0.95).any(axis=-1).mean()
    assert not_white > 0.02, f"{path.name} is blank ({not_white:.3%} drawn)"
    assert rgb.std() > 0.05


# ----------------------------------------------------------------------------- demo
@pytest.fixture(scope="module")
def demo(tmp_path_factory: pytest.TempPathFactory) -> tuple[int, str, Path]:
    out = tmp_path_factory.mktemp("demo") / "tmp"
    import contextlib
    import io

    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        code = cli.main(["demo", "-q", "--out", str(out)])
    return code, buf.getvalue(), out


def test_demo_numbers(demo: tuple[int, str, Path]) -> None:
    code, out, folder = demo
    assert code == 0
    report = json.loads((folder / "report.json").read_text())
    s03, s05 = report["shapes"]
    assert s03["alpha"] == 0.3 and s05["alpha"] == 0.5
    assert 14.5 <= s03["volume"] <= 15.0
    assert s03["n_components"] == 2 and s03["component_sizes"] == [2000, 2000]
    assert s05["n_components"] == 1 and s05["component_sizes"] == [4000]
    assert s03["betti"][0] == 2 and s03["mesh"]["watertight"]
    assert np.isclose(sum(s03["volume_by_component"]), s03["volume"])
    assert len(s03["line_inside"]) == ashdemo.LINE_N and any(s03["line_inside"])
    # printed beside the paper's and R's numbers
    assert "14.76" in out and "14.6802" in out and f"{s03['volume']:.4f}" in out
    assert "y = -x, z = 0" in out


def test_demo_files(demo: tuple[int, str, Path]) -> None:
    _, _, folder = demo
    for alpha in ("0.3", "0.5"):
        pts, attrs = read_points(folder / f"shape_alpha{alpha}.ply")
        assert len(attrs["faces"]) > 1000
        pts_off, attrs_off = read_points(folder / f"shape_alpha{alpha}.off")
        assert len(attrs_off["faces"]) >= len(attrs["faces"]) - 50
    for name in ("shape_alpha0.3.png", "shape_alpha0.5.png", "line_membership.png",
                 "spectrum.png"):
        _valid_png(folder / name)
    assert not list(folder.glob(".*.part"))


def test_demo_on_r_sample_matches_r(run: Run, tmp_path: Path) -> None:
    if not (TORI / "points.npy").exists():
        pytest.skip("R reference not found")
    code, out, _ = run("demo", "-q", "--no-png", "--points", TORI / "points.npy",
                       "--out", tmp_path)
    assert code == 0
    shapes = json.loads((tmp_path / "report.json").read_text())["shapes"]
    r = json.loads((TORI / "r_output.json").read_text())["per_alpha"]
    for ours, theirs in zip(shapes, r, strict=True):
        assert ours["volume"] == pytest.approx(theirs["volume"], rel=1e-9)
        assert ours["component_sizes"] == theirs["component_sizes"]


# ----------------------------------------------------------------------------- compute
@pytest.fixture(scope="module")
def cloud() -> np.ndarray:
    """400 points, float32-exact (so STL keeps them), in file order 0..n-1."""
    rng = np.random.default_rng(11)
    pts = rng.normal(size=(402, 3))
    return pts.astype(np.float32).astype(np.float64)


def _write_input(folder: Path, name: str, pts: np.ndarray) -> Path:
    f = folder / name
    ext = f.suffix
    if ext in (".ply", ".off", ".obj", ".stl"):
        # a mesh whose faces use every point once, in order (STL stores corners only)
        write_mesh(f, TriangleMesh(pts, np.arange(len(pts)).reshape(-1, 3)))
    elif ext == ".las":
        laspy = pytest.importorskip("laspy")
        las = laspy.create(point_format=0, file_version="1.2")
        las.header.scales = [1e-7] * 3
        las.header.offsets = [0.0] * 3
        las.x, las.y, las.z = pts.T
        las.write(str(f))
    else:
        write_points(f, pts)
    return f


@pytest.mark.parametrize("name", ["in.ply", "in.off", "in.obj", "in.stl", "in.xyz", "in.txt",
                                  "in.csv", "in.npy", "in.las"])
def test_compute_reads_every_format(run: Run, tmp_path: Path, cloud: np.ndarray,
                                    name: str) -> None:
    f = _write_input(tmp_path, name, cloud)
    code, out, err = run("compute", "-q", f, "--alpha", 0.9, "-o", tmp_path / "out.ply",
                         "--report", tmp_path / "r.json")
    assert code == 0, err
    rep = json.loads((tmp_path / "r.json").read_text())
    assert rep["n_points"] == len(cloud)
    expected = AlphaSpectrum(read_points(f)[0], backend="scipy").at(0.9)
    shape = rep["shapes"][0]
    tol = 1e-6 if name.endswith(".las") else 1e-12
    assert shape["volume"] == pytest.approx(expected.volume, rel=tol)
    assert shape["volume"] == pytest.approx(AlphaSpectrum(cloud).at(0.9).volume, rel=1e-6)
    mesh_pts, attrs = read_points(tmp_path / "out.ply")
    assert len(attrs["faces"]) == shape["mesh"]["n_faces"] > 0


def test_compute_options(run: Run, tmp_path: Path, cloud: np.ndarray) -> None:
    f = _write_input(tmp_path, "c.npy", cloud)
    code, out, err = run("compute", "-q", f, "-a", 0.6, 0.9, "auto", "--components", 1,
                         "-o", tmp_path / "s.off", "--mode", "general", "--no-manifold",
                         "--report", tmp_path / "r.json", "--png", tmp_path / "s.png")
    assert code == 0, err
    rep = json.loads((tmp_path / "r.json").read_text())
    alphas = [s["alpha"] for s in rep["shapes"]]
    assert alphas[:2] == [0.6, 0.9] and rep["shapes"][2]["alpha_source"].startswith("auto")
    assert rep["shapes"][2]["n_components"] == 1
    assert set(rep["timings_s"]) >= {"read", "spectrum", "mesh", "write"}
    for a in alphas:
        assert (tmp_path / f"s_alpha{a:g}.off").exists()
        _valid_png(tmp_path / f"s_alpha{a:g}.png")
    assert out.count("alpha ") >= 3


@pytest.mark.parametrize("ext", [".ply", ".obj", ".glb"])
def test_compute_color_by_component(run: Run, tmp_path: Path, cloud: np.ndarray,
                                    ext: str) -> None:
    """issue 16: --color-by-component writes each vertex in its component's colour (PLY,
    OBJ and GLB; GLB read back by trimesh)."""
    from alphashape3d_plugins.convert.neutral import component_colors

    f = _write_input(tmp_path, "c.npy", cloud)
    code, _, err = run("compute", "-q", f, "-a", 0.6, "-o", tmp_path / f"c{ext}",
                       "--color-by-component")
    assert code == 0, err
    if ext == ".glb":
        trimesh = pytest.importorskip("trimesh")
        scene = trimesh.load(tmp_path / "c.glb", process=False)
        geom = next(iter(scene.geometry.values())) if hasattr(scene, "geometry") else scene
        assert geom.visual.kind == "vertex"
        colors = np.asarray(geom.visual.vertex_colors)[:, :3] / 255.0
    else:
        colors = read_points(tmp_path / f"c{ext}")[1]["colors"]
    shape = AlphaSpectrum(cloud).at(0.6)
    mesh = shape.mesh()
    expected = component_colors(shape.components[mesh.vertex_ids])
    np.testing.assert_allclose(colors, expected, atol=1 / 255)
    assert len(np.unique(colors, axis=0)) == min(shape.n_components, 10)


@pytest.mark.parametrize("ext", [".obj", ".stl", ".glb"])
def test_compute_output_formats(run: Run, tmp_path: Path, cloud: np.ndarray, ext: str) -> None:
    if ext == ".glb":
        pytest.importorskip("trimesh")
    f = _write_input(tmp_path, "c.npy", cloud)
    code, _, err = run("compute", "-q", f, "-a", 0.9, "-o", tmp_path / f"o{ext}")
    assert code == 0, err
    assert (tmp_path / f"o{ext}").stat().st_size > 100


# ----------------------------------------------------------------------------- spectrum
def test_spectrum(run: Run, tmp_path: Path, cloud: np.ndarray) -> None:
    f = _write_input(tmp_path, "c.xyz", cloud)
    code, out, err = run("spectrum", "-q", f, "--json", tmp_path / "s.json", "--png",
                         tmp_path / "s.png", "--critical", tmp_path / "c.npy", "--samples", 50)
    assert code == 0, err
    data = json.loads((tmp_path / "s.json").read_text())
    spec = AlphaSpectrum(cloud)
    assert data["suggested"]["optimal_1_component"] == spec.optimal_alpha(1)
    assert len(data["curves"]["alpha"]) >= 50
    vol = np.array(data["curves"]["volume"])
    assert (np.diff(vol) >= -1e-12).all()
    assert data["critical_alphas"]["count"] == len(np.load(tmp_path / "c.npy"))
    _valid_png(tmp_path / "s.png")
    assert "suggested alphas" in out


# ----------------------------------------------------------------------------- contains
def test_contains(run: Run, tmp_path: Path, cloud: np.ndarray) -> None:
    f = _write_input(tmp_path, "c.npy", cloud)
    q = np.random.default_rng(2).uniform(-2, 2, size=(200, 3))
    qf = tmp_path / "q.csv"
    write_points(qf, q)
    expected = AlphaSpectrum(cloud).at(0.9).contains(q)
    code, out, err = run("contains", f, qf, "--alpha", 0.9)
    assert code == 0
    assert out.split() == ["1" if e else "0" for e in expected]
    assert f"{expected.sum()} of 200" in err
    code, out, _ = run("contains", "-q", f, qf, "--alpha", 0.9, "-o", tmp_path / "in.csv")
    assert code == 0
    back, _ = read_points(tmp_path / "in.csv")
    np.testing.assert_array_equal(back, q)
    inside = np.loadtxt(tmp_path / "in.csv", delimiter=",", skiprows=1)[:, 3]
    np.testing.assert_array_equal(inside.astype(bool), expected)


# ----------------------------------------------------------------------------- errors
BAD_INPUTS: dict[str, tuple[bytes, int, str]] = {
    "missing.ply": (b"", cli.EXIT_NOT_FOUND, "no such file"),
    "empty.ply": (b"", cli.EXIT_BAD_FILE, "the file is empty"),
    "garbage.ply": (bytes(range(256)) * 8, cli.EXIT_BAD_FILE, "not a PLY file"),
    "garbage.xyz": (bytes(range(256)) * 8, cli.EXIT_BAD_FILE, "binary data"),
    "truncated.ply": (b"ply\nformat binary_little_endian 1.0\nelement vertex 100\n"
                      b"property float x\nproperty float y\nproperty float z\nend_header\n"
                      + bytes(120), cli.EXIT_BAD_FILE, "truncated"),
    "huge.off": (b"OFF\n2000000000 0 0\n0 0 0\n", cli.EXIT_BAD_FILE, "promises 2000000000"),
    "past_end.off": (b"OFF\n4 1 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 1 9\n", cli.EXIT_BAD_FILE,
                     "refers to vertex 9"),
    "novertex.ply": (b"ply\nformat ascii 1.0\nelement vertex 0\nproperty float x\n"
                     b"property float y\nproperty float z\nend_header\n", cli.EXIT_BAD_FILE,
                     "no vertices"),
    "notcloud.npy": (b"", cli.EXIT_BAD_FILE, "expected (n, 3)"),
    "three.xyz": (b"0 0 0\n1 0 0\n0 1 0\n", cli.EXIT_BAD_DATA, "at least 4 points"),
    "nan.xyz": (b"0 0 0\n1 0 0\n0 1 0\nnan 0 1\n0 0 1\n", cli.EXIT_BAD_DATA, "NaN"),
    "flat.xyz": (b"0 0 0\n1 0 0\n0 1 0\n1 1 0\n2 3 0\n", cli.EXIT_BAD_DATA, "coplanar"),
    "shape.abc": (b"1 2 3\n", cli.EXIT_BAD_FILE, "unknown point file type"),
}


@pytest.mark.parametrize("name", sorted(BAD_INPUTS))
def test_bad_input_files(run: Run, tmp_path: Path, name: str) -> None:
    content, code_expected, fragment = BAD_INPUTS[name]
    f = tmp_path / name
    if name == "notcloud.npy":
        np.save(f, np.zeros((6, 2)))
    elif name != "missing.ply":
        f.write_bytes(content)
    code, out, err = run("compute", f, "--alpha", 0.5, "-o", tmp_path / "out.ply", "-q")
    assert code == code_expected, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("alphashape3d: error: "), err
    assert fragment in lines[0] and str(f) in lines[0]
    assert "Traceback" not in err
    assert not (tmp_path / "out.ply").exists()  # nothing written, no partial file


def test_usage_and_output_errors(run: Run, tmp_path: Path, cloud: np.ndarray,
                                 monkeypatch: pytest.MonkeyPatch) -> None:
    f = _write_input(tmp_path, "c.npy", cloud)
    assert run("compute", f, "--alpha", -1)[0] == cli.EXIT_USAGE
    assert run("compute", f)[0] == cli.EXIT_USAGE  # --alpha is required
    assert run("frobnicate")[0] == cli.EXIT_USAGE
    code, _, err = run("compute", "-q", f, "-a", 0.9, "-o", tmp_path / "o.xyz")
    assert code == cli.EXIT_USAGE and "unknown mesh file type" in err
    code, _, err = run("compute", "-q", f, "-a", 0.9, "-o", tmp_path / "no" / "o.ply")
    assert code == cli.EXIT_OUTPUT and "does not exist" in err
    monkeypatch.setattr(cli, "require", lambda m, extra: (_ for _ in ()).throw(
        ImportError(f'{m} is not installed; pip install "alphashape3d-plugins[{extra}]"')))
    code, _, err = run("compute", "-q", f, "-a", 0.9, "-o", tmp_path / "o.glb")
    assert code == cli.EXIT_MISSING and "alphashape3d-plugins[trimesh]" in err
    assert run("--version")[0] == 0


def test_internal_error_and_debug(run: Run, tmp_path: Path, cloud: np.ndarray,
                                  monkeypatch: pytest.MonkeyPatch) -> None:
    f = _write_input(tmp_path, "c.npy", cloud)

    def bug(*args: object, **kwargs: object) -> None:
        raise ZeroDivisionError("oops")

    monkeypatch.setattr(cli, "_resolve_alphas", bug)
    code, _, err = run("compute", "-q", f, "-a", 0.9)
    assert code == cli.EXIT_INTERNAL and "--debug" in err and "Traceback" not in err
    code, _, err = run("compute", "--debug", f, "-a", 0.9)
    assert code == cli.EXIT_INTERNAL and "Traceback" in err and "ZeroDivisionError" in err


def test_progress_on_stderr(run: Run, tmp_path: Path, cloud: np.ndarray,
                            monkeypatch: pytest.MonkeyPatch) -> None:
    f = _write_input(tmp_path, "c.npy", cloud)
    monkeypatch.setattr(cli, "PROGRESS_DELAY", 0.0)
    code, out, err = run("compute", f, "-a", 0.9)
    assert code == 0 and "triangulation and spectrum" in err and "done in" in err
    assert "triangulation" not in out
    code, out, err = run("compute", "-q", f, "-a", 0.9)
    assert code == 0 and err == ""


def test_python_dash_m(tmp_path: Path) -> None:
    env = subprocess_env()
    res = subprocess.run([sys.executable, "-m", "alphashape3d_plugins", "--help"],
                         capture_output=True, text=True, env=env, cwd=tmp_path, timeout=60)
    assert res.returncode == 0 and "exit codes" in res.stdout and "demo" in res.stdout


# ----------------------------------------------------------------------------- pictures
def _torus_mesh(nu: int, nv: int) -> TriangleMesh:
    u, v = np.meshgrid(np.linspace(0, 2 * np.pi, nu, endpoint=False),
                       np.linspace(0, 2 * np.pi, nv, endpoint=False), indexing="ij")
    pts = np.stack([(2 + 0.5 * np.cos(v)) * np.cos(u), (2 + 0.5 * np.cos(v)) * np.sin(u),
                    0.5 * np.sin(v)], -1).reshape(-1, 3)
    i, j = np.meshgrid(np.arange(nu), np.arange(nv), indexing="ij")
    a, b = i * nv + j, (i + 1) % nu * nv + j
    c, d = (i + 1) % nu * nv + (j + 1) % nv, i * nv + (j + 1) % nv
    faces = np.r_[np.c_[a.ravel(), b.ravel(), c.ravel()], np.c_[a.ravel(), c.ravel(), d.ravel()]]
    return TriangleMesh(pts, faces, face_component=np.zeros(len(faces), dtype=int))


def test_big_mesh_is_decimated_for_the_picture(tmp_path: Path) -> None:
    pytest.importorskip("matplotlib")
    from alphashape3d_plugins.plot import decimate, plot_shape

    mesh = _torus_mesh(400, 250)  # 200,000 faces
    v, f, kept = decimate(mesh.vertices, mesh.faces, 5000)
    assert 1000 < len(f) <= 5000 and f.max() < len(v) and kept.max() < mesh.n_faces
    fig = plot_shape(mesh, tmp_path / "big.png", max_faces=5000)
    assert "200000 faces, decimated to" in fig.texts[0].get_text()
    _valid_png(tmp_path / "big.png")


def test_picture_of_an_empty_shape(run: Run, tmp_path: Path, cloud: np.ndarray) -> None:
    pytest.importorskip("matplotlib")
    f = _write_input(tmp_path, "c.npy", cloud)
    code, out, err = run("compute", "-q", f, "-a", 1e-6, "--png", tmp_path / "e.png")
    assert code == 0, err
    assert "volume 0" in out and (tmp_path / "e.png").stat().st_size > 0


def test_cli_without_optional_libraries(tmp_path: Path, cloud: np.ndarray) -> None:
    """compute works with numpy and scipy only; a PNG then fails with the extra to install."""
    f = _write_input(tmp_path, "c.ply", cloud)
    script = (
        "import sys\n"
        "class Block:\n"
        "    def find_spec(self, name, path=None, target=None):\n"
        "        if name.split('.')[0] in ('open3d', 'pymeshlab', 'trimesh', 'matplotlib',\n"
        "                                  'laspy'):\n"
        "            raise ImportError(name + ' blocked', name=name)\n"
        "sys.meta_path.insert(0, Block())\n"
        "from alphashape3d_plugins.cli import main\n"
        f"a = main(['compute', '-q', {str(f)!r}, '-a', '0.9', '-o', 'o.ply'])\n"
        f"b = main(['compute', '-q', {str(f)!r}, '-a', '0.9', '--png', 'o.png'])\n"
        "print(a, b)\n")
    env = subprocess_env()
    res = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                         env=env, cwd=tmp_path, timeout=120)
    assert res.stdout.splitlines()[-1].split() == ["0", str(cli.EXIT_MISSING)], res.stderr
    assert "alphashape3d-plugins[plot]" in res.stderr
    assert (tmp_path / "o.ply").exists() and not (tmp_path / "o.png").exists()


# ============================================================================ issue 13 / 16
def _report(path: Path) -> dict:
    return json.loads(path.read_text())


@pytest.mark.parametrize("alphas", [["0.3", "0.3000001"], ["1", "1.0000000001", "1.0000000002"],
                                    ["0.5", "5e-1x"]])
def test_alphas_that_print_alike_get_distinct_files(run: Run, tmp_path: Path,
                                                    cloud: np.ndarray, alphas: list[str]) -> None:
    f = _write_input(tmp_path, "c.npy", cloud)
    code, out, err = run("compute", "-q", f, "-a", *alphas, "-o", tmp_path / "col.ply",
                         "--report", tmp_path / "r.json")
    assert code == 0, err
    shapes = _report(tmp_path / "r.json")["shapes"]
    outputs = [s["output"] for s in shapes]
    assert len(set(outputs)) == len(outputs) == len({s["alpha"] for s in shapes})
    from alphashape3d_plugins.io import read_mesh

    for s in shapes:
        assert read_mesh(s["output"]).n_faces == s["mesh"]["n_faces"]
    assert sorted(p.name for p in tmp_path.glob("col*.ply")) == sorted(
        Path(o).name for o in outputs)


def test_repeated_alpha_is_computed_once(run: Run, tmp_path: Path, cloud: np.ndarray) -> None:
    f = _write_input(tmp_path, "c.npy", cloud)
    code, _, err = run("compute", f, "-a", 0.9, 0.9, "-o", tmp_path / "one.ply")
    assert code == 0 and "already computed" in err
    assert [p.name for p in tmp_path.glob("one*.ply")] == ["one.ply"]


def test_output_equal_to_input_is_refused(run: Run, tmp_path: Path, cloud: np.ndarray,
                                          monkeypatch: pytest.MonkeyPatch) -> None:
    f = _write_input(tmp_path, "c.ply", cloud)
    before = f.read_bytes()
    link = tmp_path / "link.ply"
    link.symlink_to(f)
    monkeypatch.chdir(tmp_path)
    for target in (f, link, Path("c.ply"), Path("sub/../c.ply")):
        (tmp_path / "sub").mkdir(exist_ok=True)
        code, _, err = run("compute", "-q", f, "-a", 0.9, "-o", target)
        assert code == cli.EXIT_USAGE and "is the input file" in err, (target, err)
    # also per-alpha names and the other commands' outputs
    g = _write_input(tmp_path, "m_alpha0.9.ply", cloud)
    code, _, err = run("compute", "-q", g, "-a", 0.9, 1.2, "-o", tmp_path / "m.ply")
    assert code == cli.EXIT_USAGE and "is the input file" in err
    q = tmp_path / "q.csv"
    write_points(q, cloud[:10])
    code, _, err = run("contains", "-q", f, q, "-a", 0.9, "-o", q)
    assert code == cli.EXIT_USAGE and "is the input file" in err
    assert f.read_bytes() == before and read_points(q)[0].shape == (10, 3)


@pytest.mark.parametrize("ext", [".ply", ".off", ".obj", ".stl"])
def test_empty_result_warns_and_reads_back(run: Run, tmp_path: Path, cloud: np.ndarray,
                                           ext: str) -> None:
    from alphashape3d_plugins.io import read_mesh

    f = _write_input(tmp_path, "c.npy", cloud)
    code, out, err = run("compute", f, "-a", 1e-6, "-o", tmp_path / f"e{ext}", "--report",
                         tmp_path / "r.json")
    assert code == 0
    assert "warning: alpha 1e-06: the shape is empty (0 faces" in err
    assert "empty" in out and "watertight" not in out
    rep = _report(tmp_path / "r.json")
    assert rep["shapes"][0]["warnings"] and rep["warnings"]
    assert read_mesh(tmp_path / f"e{ext}").n_faces == 0


def test_stl_precision_loss_warns(run: Run, tmp_path: Path, cloud: np.ndarray) -> None:
    top = cloud[np.argmax(cloud[:, 0])]  # both extreme in x: both hull vertices
    pts = np.vstack([cloud, top + [0, 1e-12, 0]])  # two vertices closer than float32 resolution
    f = tmp_path / "near.npy"
    np.save(f, pts)
    code, _, err = run("compute", f, "-a", 100, "-o", tmp_path / "o.stl", "--report",
                       tmp_path / "r.json")
    assert code == 0 and "float32" in err
    assert any("float32" in w for w in _report(tmp_path / "r.json")["warnings"])


@pytest.mark.parametrize("argv", [["demo", "--seed", "-5"], ["demo", "--seed", "1.5"],
                                  ["demo", "--n", "0"], ["compute", "X", "-a", "1_0"],
                                  ["compute", "X", "-a", "inf"], ["compute", "X", "-a", "nan"],
                                  ["compute", "X", "-a", "0x"], ["compute", "X", "-a", "2",
                                                                 "--voxel", "auto"],
                                  ["compute", "X", "-a", "1", "--workers", "0"]])
def test_bad_values_are_usage_errors(run: Run, argv: list[str]) -> None:
    code, _, err = run(*argv)
    assert code == cli.EXIT_USAGE, err


def test_tiled_options_need_tiled(run: Run, tmp_path: Path, cloud: np.ndarray) -> None:
    f = _write_input(tmp_path, "c.npy", cloud)
    code, _, err = run("compute", "-q", f, "-a", 1, "--workers", 2)
    assert code == cli.EXIT_USAGE and "--workers needs --tiled" in err


def test_tiled_dispatch_and_missing_dask(run: Run, tmp_path: Path,
                                         monkeypatch: pytest.MonkeyPatch) -> None:
    import types

    seen = {}

    def compute_tiled(args: object, ui: object) -> int:
        seen["args"], seen["ui"] = args, ui
        return 0

    fake = types.ModuleType("alphashape3d_plugins.tiled.cli")
    fake.compute_tiled = compute_tiled  # type: ignore[attr-defined]
    real_import = cli.importlib.import_module
    monkeypatch.setattr(cli.importlib, "import_module",
                        lambda name: fake if name == "alphashape3d_plugins.tiled.cli"
                        else real_import(name))
    code, _, _ = run("compute", "-q", "big.laz", "-a", "1", "--tiled", "--workers", "3",
                     "--scheduler", "tcp://h:8786", "--workdir", tmp_path)
    assert code == 0
    args = seen["args"]
    assert args.workers == 3 and args.scheduler == "tcp://h:8786"  # type: ignore[attr-defined]
    assert hasattr(seen["ui"], "stage") and hasattr(seen["ui"], "warn")

    def no_dask(name: str) -> object:
        raise ModuleNotFoundError("No module named 'dask'", name="dask")

    monkeypatch.setattr(cli.importlib, "import_module", no_dask)
    code, _, err = run("compute", "-q", "big.laz", "-a", "1", "--tiled")
    assert code == cli.EXIT_MISSING and "dask is not installed" in err
    assert 'alphashape3d-plugins[tiled]' in err


def test_symlink_loop_and_broken_link_inputs(run: Run, tmp_path: Path) -> None:
    a, b = tmp_path / "a.xyz", tmp_path / "b.xyz"
    a.symlink_to(b)
    b.symlink_to(a)
    code, _, err = run("compute", a, "-a", 1)
    assert code == cli.EXIT_NOT_FOUND and "symbolic link loop" in err and "no such" not in err
    broken = tmp_path / "broken.xyz"
    broken.symlink_to(tmp_path / "gone.xyz")
    code, _, err = run("compute", broken, "-a", 1)
    assert code == cli.EXIT_NOT_FOUND and "broken symbolic link" in err


def test_infinity_row_is_refused_as_data(run: Run, tmp_path: Path, cloud: np.ndarray) -> None:
    f = tmp_path / "inf.csv"
    f.write_text("infinity,0,0\n" + "".join(f"{x!r},{y!r},{z!r}\n" for x, y, z in
                                              cloud.tolist()))
    code, _, err = run("compute", f, "-a", 1)
    assert code == cli.EXIT_BAD_DATA and "infinite coordinates" in err and "row 0" in err


# ----------------------------------------------------------------------------- relative alpha
def test_relative_alpha_matches_the_absolute_one(run: Run, tmp_path: Path,
                                                 cloud: np.ndarray) -> None:
    from alphashape3d_plugins.choose import bbox_diagonal, median_spacing

    f = _write_input(tmp_path, "c.npy", cloud)
    code, out, err = run("compute", "-q", f, "-a", "3x", "10%", "--report", tmp_path / "r.json")
    assert code == 0, err
    s3x, s10 = _report(tmp_path / "r.json")["shapes"]
    assert s3x["alpha"] == pytest.approx(3 * median_spacing(cloud), rel=1e-12)
    assert s10["alpha"] == pytest.approx(0.1 * bbox_diagonal(cloud), rel=1e-12)
    assert "spacing" in s3x["alpha_source"] and "diagonal" in s10["alpha_source"]
    expected = AlphaSpectrum(cloud).at(s3x["alpha"]).volume
    assert s3x["volume"] == pytest.approx(expected, rel=1e-12)


def test_pts_input_and_voxel(run: Run, tmp_path: Path, cloud: np.ndarray) -> None:
    from alphashape3d_plugins.choose import voxel_downsample

    f = tmp_path / "scan.pts"
    rows = np.c_[cloud, np.arange(len(cloud)) % 100, np.zeros((len(cloud), 3)) + 128]
    f.write_text(f"{len(rows)}\n" + "".join(" ".join(f"{v!r}" for v in r) + "\n"
                                            for r in rows.tolist()))
    code, out, err = run("compute", "-q", f, "-a", "auto", "--report", tmp_path / "r.json")
    assert code == 0, err
    assert _report(tmp_path / "r.json")["n_points"] == len(cloud)
    code, out, err = run("compute", f, "-a", "3x", "--voxel", 0.5, "--report",
                         tmp_path / "v.json")
    assert code == 0, err
    n = len(voxel_downsample(cloud, 0.5))
    assert _report(tmp_path / "v.json")["n_points"] == n < len(cloud)
    assert f"{len(cloud)} -> {n} points" in err


def test_no_summary_skips_the_measures(run: Run, tmp_path: Path, cloud: np.ndarray) -> None:
    f = _write_input(tmp_path, "c.npy", cloud)
    code, out, err = run("compute", "-q", f, "-a", 0.9, "--no-summary", "-o", tmp_path / "o.ply",
                         "--report", tmp_path / "r.json")
    assert code == 0, err
    shape = _report(tmp_path / "r.json")["shapes"][0]
    assert "volume" not in shape and "betti" not in shape and shape["mesh"]["n_faces"] > 0
    assert "volume" not in out and "not checked" in out


# ----------------------------------------------------------------------------- progress
class _Tty:
    def __init__(self, tty: bool) -> None:
        self.parts: list[str] = []
        self._tty = tty

    def write(self, s: str) -> int:
        self.parts.append(s)
        return len(s)

    def flush(self) -> None:
        pass

    def isatty(self) -> bool:
        return self._tty

    @property
    def text(self) -> str:
        return "".join(self.parts)


@pytest.mark.parametrize("tty", [True, False])
def test_long_steps_are_announced_with_their_time(tty: bool) -> None:
    import io
    import time

    err = _Tty(tty)
    ui = cli._UI(quiet=False, out=io.StringIO(), err=err, delay=0.05)  # type: ignore[arg-type]
    with ui.stage("work", "long work"):
        for i in range(5):
            ui.progress("long work", i, 5)
            time.sleep(0.12)
    with ui.stage("quick", "quick step"):
        pass
    text = err.text
    assert "long work: done in" in text and "quick" not in text
    assert ui.timings["work"] >= 0.5
    if tty:
        assert "\r" in text and "[" in text and "%" in text  # a bar, redrawn in place
    else:
        assert "\r" not in text and text.count("\n") == 2  # "long work ..." and "done in"
    quiet = _Tty(tty)
    ui = cli._UI(quiet=True, out=io.StringIO(), err=quiet, delay=0.0)  # type: ignore[arg-type]
    with ui.stage("work", "long work"):
        time.sleep(0.1)
    assert quiet.text == ""


def test_progress_helper() -> None:
    from alphashape3d_plugins.util.progress import default_progress, steps

    calls: list[tuple[str, float, float | None]] = []
    assert list(steps(iter("ab"), lambda *a: calls.append(a), "x", total=2)) == ["a", "b"]
    assert calls == [("x", 0, 2), ("x", 1, 2), ("x", 2, 2)]
    assert default_progress(stream=_Tty(False)) is None  # not a terminal: quiet


# ----------------------------------------------------------------------------- README
def _readme_cli_lines() -> list[str]:
    text = (ROOT / "README.md").read_text()
    section = text.split("### Command line", 1)[1]
    block = section.split("```bash", 1)[1].split("```", 1)[0]
    return [ln.split("#", 1)[0].strip() for ln in block.strip().splitlines()
            if ln.strip() and not ln.strip().startswith("#")]


def test_readme_cli_examples_run_as_written(run: Run, tmp_path: Path,
                                            monkeypatch: pytest.MonkeyPatch) -> None:
    """`make demo` writes alphashape3d-demo/; the README's commands then run as written."""
    import shlex

    lines = _readme_cli_lines()
    assert lines[0] == "alphashape3d demo --out alphashape3d-demo"  # what `make demo` runs
    make = (ROOT / "Makefile").read_text()
    assert "alphashape3d demo --out alphashape3d-demo" in make
    monkeypatch.chdir(tmp_path)
    for line in lines:
        argv = shlex.split(line)
        assert argv[0] == "alphashape3d"
        code, out, err = run(*argv[1:])
        assert code == 0, (line, err)
        assert "warning" not in err, (line, err)
