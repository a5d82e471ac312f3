"""The pipeline before a backend: the exact rank test (issue 13 item 4), the scale check of
the scipy backend (item 3), the quick refusal of too large an input, Ctrl-C during qhull."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

from alphashape3d_plugins import AlphaSpectrum
from alphashape3d_plugins.backends import kernel_available
from alphashape3d_plugins.preprocess import check_scales, check_spans_3d
from alphashape3d_plugins.util.arrays import readonly, unique_rows

ROOT = Path(__file__).resolve().parents[1]
needs_kernel = pytest.mark.skipif(not kernel_available(), reason="compiled kernel not built")


def _rotation(seed: int) -> np.ndarray:
    q, _ = np.linalg.qr(np.random.default_rng(seed).normal(size=(3, 3)))
    return q


# ---------------------------------------------------------------------- util.arrays
def test_unique_rows_first_seen_order() -> None:
    x = np.array([[2, 0, 0], [1, 0, 0], [2, 0, 0], [0, 5, 0], [1, 0, 0.0]])
    first, inverse = unique_rows(x)
    np.testing.assert_array_equal(first, [0, 1, 3])
    np.testing.assert_array_equal(inverse, [0, 1, 0, 2, 1])
    np.testing.assert_array_equal(x[first][inverse], x)
    rng = np.random.default_rng(3)
    y = rng.integers(0, 4, (500, 3)).astype(float)
    first, inverse = unique_rows(y)
    assert (np.diff(first) > 0).all() and len(first) == len(np.unique(y, axis=0))
    np.testing.assert_array_equal(y[first][inverse], y)


def test_readonly_does_not_freeze_the_callers_array() -> None:
    a = np.zeros((3, 3))
    r = readonly(a)
    assert not r.flags.writeable and a.flags.writeable and np.shares_memory(a, r)
    assert readonly(None) is None


# ---------------------------------------------------------------------- item 4: exact rank
@pytest.mark.parametrize("far", [1e6, 1e10, 1e13, 1e15, -1e13])
def test_a_far_point_never_makes_a_cloud_flat(far: float) -> None:
    rng = np.random.default_rng(int(abs(np.log10(abs(far)))))
    pts = np.vstack([rng.random((60, 3)), [[far, far, far]]])
    check_spans_3d(pts)  # spans 3D exactly: no ValueError


@needs_kernel
def test_cgal_triangulates_unit_cloud_plus_1e13() -> None:
    rng = np.random.default_rng(0)
    pts = np.vstack([rng.random((60, 3)), [[1e13, 1e13, 1e13]]])
    spec = AlphaSpectrum(pts, backend="cgal")
    small = AlphaSpectrum(pts[:60], backend="cgal")
    for alpha in (0.3, 0.6):
        assert spec.at(alpha).volume == pytest.approx(small.at(alpha).volume, rel=1e-12)


@pytest.mark.parametrize("seed", range(4))
def test_exactly_flat_clouds_are_refused(seed: int) -> None:
    rng = np.random.default_rng(seed)
    plane = np.c_[rng.integers(-50, 50, (40, 2)).astype(float), np.zeros(40)]
    with pytest.raises(ValueError, match="coplanar \\(exactly"):
        check_spans_3d(plane[:, rng.permutation(3)] + [0.0, 7.0, -3.0])
    line = np.outer(rng.integers(-9, 9, 30).astype(float), [1.0, 2.0, -4.0]) + 2.0**20
    line = np.unique(line, axis=0)
    with pytest.raises(ValueError, match="collinear"):
        check_spans_3d(line)


def test_one_point_off_the_plane_by_an_ulp_spans_3d() -> None:
    plane = np.c_[np.random.default_rng(1).random((40, 2)), np.zeros(40)]
    plane[7, 2] = 5e-324  # the smallest subnormal: exactly off the plane
    check_spans_3d(plane)


# ---------------------------------------------------------------------- item 3: scales
@pytest.mark.parametrize("exponent", [6, 7, 9, 11, 13])
def test_scipy_refuses_a_far_outlier(exponent: int) -> None:
    rng = np.random.default_rng(exponent)
    pts = np.vstack([rng.random((60, 3)), [[10.0**exponent] * 3]])
    with pytest.raises(ValueError, match="mix scales.*spread of scales.*backend='cgal'"):
        AlphaSpectrum(pts, backend="scipy")


@pytest.mark.parametrize("exponent", [2, 3, 4, 5])
def test_scipy_outlier_it_accepts_is_right(exponent: int, backend: str) -> None:
    gudhi = pytest.importorskip("gudhi")
    rng = np.random.default_rng(exponent)
    pts = np.vstack([rng.random((60, 3)), [[10.0**exponent, -(10.0**exponent) / 2, 0.3]]])
    spec = AlphaSpectrum(pts, backend=backend)
    st = gudhi.AlphaComplex(points=pts, precision="exact").create_simplex_tree()
    exact = {tuple(s) for s, f in st.get_simplices() if len(s) == 4 and f < 0.4**2}
    ours = {tuple(sorted(t)) for t in spec.tetrahedra.vertices[spec.tetrahedra.rho < 0.4].tolist()}
    assert ours == exact


def test_scipy_refuses_clusters_far_apart() -> None:
    rng = np.random.default_rng(5)
    pts = np.vstack([rng.random((40, 3)), rng.random((40, 3)) + [3e7, 0, 0]])
    with pytest.raises(ValueError, match="mix scales"):
        AlphaSpectrum(pts, backend="scipy")


@pytest.mark.parametrize("n, kind", [(20_000, "uniform"), (5_000, "normal"), (3_000, "shell"),
                                     (2_000, "anisotropic")])
def test_normal_clouds_pass_the_scale_check(n: int, kind: str) -> None:
    rng = np.random.default_rng(n)
    pts = {"uniform": lambda: rng.random((n, 3)) * 1e3 + 5e3,
           "normal": lambda: rng.normal(size=(n, 3)) * [1, 10, 100],
           "shell": lambda: (lambda p: p / np.linalg.norm(p, axis=1, keepdims=True))(
               rng.normal(size=(n, 3))),
           "anisotropic": lambda: rng.random((n, 3)) * [1.0, 1e-3, 1e3]}[kind]()
    check_scales(pts)


# ---------------------------------------------------------------------- resources
def _run(code: str, timeout: float = 120) -> subprocess.CompletedProcess[str]:
    env = dict(os.environ, PYTHONPATH=str(ROOT), PYTHONDONTWRITEBYTECODE="1")
    return subprocess.run([sys.executable, "-c", textwrap.dedent(code)], capture_output=True,
                          text=True, env=env, timeout=timeout, cwd=str(ROOT))


def test_too_large_input_is_refused_quickly_and_small() -> None:
    """5e7 rows as a broadcast view (no memory of its own): refused before any copy/sort."""
    out = _run("""
        import resource, time, numpy as np
        from alphashape3d_plugins import AlphaSpectrum
        from alphashape3d_plugins.memory import InsufficientMemoryError
        pts = np.broadcast_to(np.arange(3.0), (50_000_000, 3))   # 24 bytes of data
        before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
        t = time.perf_counter()
        import alphashape3d_plugins.memory as m
        m.available_memory = lambda: 2 * 2**30      # a 2 GiB machine, whatever this one has
        try:
            AlphaSpectrum(pts, backend="scipy")
        except InsufficientMemoryError as err:
            print("refused", time.perf_counter() - t,
                  resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - before, err)
    """)
    assert out.returncode == 0, out.stderr
    word, seconds, grown_kb, *_ = out.stdout.split()
    assert word == "refused"
    assert float(seconds) < 1.0
    assert int(grown_kb) < 200_000  # well under the 1.2 GB a float64 copy of the input needs


def test_ctrl_c_during_qhull_reaches_the_caller_quickly() -> None:
    code = """
        import signal, sys, time, numpy as np
        # Python's Ctrl-C handler, even when this process was started with SIGINT ignored
        # (a background job of a non-interactive shell): then Python keeps it ignored
        signal.signal(signal.SIGINT, signal.default_int_handler)
        from alphashape3d_plugins import AlphaSpectrum
        rng = np.random.default_rng(0)
        s = rng.normal(size=(400_000, 3))
        s /= np.linalg.norm(s, axis=1, keepdims=True)   # qhull's slow case: minutes
        print("start", flush=True)
        try:
            AlphaSpectrum(s, backend="scipy", memory_check=False)
        except KeyboardInterrupt:
            print("interrupted", time.perf_counter(), flush=True)
            sys.exit(0)
        print("finished", flush=True)
    """
    env = dict(os.environ, PYTHONPATH=str(ROOT), PYTHONDONTWRITEBYTECODE="1")
    proc = subprocess.Popen([sys.executable, "-c", textwrap.dedent(code)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    try:
        assert proc.stdout is not None
        assert proc.stdout.readline().strip() == "start"
        time.sleep(3.0)  # dedupe and checks done: inside qhull
        sent = time.perf_counter()
        proc.send_signal(signal.SIGINT)
        line = proc.stdout.readline().split()
        assert proc.wait(timeout=60) == 0, proc.stderr.read() if proc.stderr else ""
        assert line[0] == "interrupted"
        assert float(line[1]) - sent < 5.0  # loose: the machine is shared; qhull needs minutes
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
