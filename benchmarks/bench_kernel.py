"""The compiled kernel side by side with CGAL's own alpha shapes and scipy's Delaunay.

On the same points, in one run, each in its own process (so each gets its own peak memory):

- ``cgal dt`` / ``cgal dt_par``: CGAL's bare Delaunay_triangulation_3 (sequential / TBB), the
  floor for any CGAL-based spectrum;
- ``cgal fixed``: Fixed_alpha_shape_3 at one alpha; ``cgal regularized``: Alpha_shape_3 (the
  whole spectrum, REGULARIZED mode), both from /work/shared/peers/cgal_alpha3.cpp;
- ``scipy Delaunay``: ``scipy.spatial.Delaunay(points)`` alone (the scipy backend's first step);
- ``kernel seq`` / ``kernel par`` / ``kernel auto``: ``_kernel.spectrum(points)`` with
  ``parallel=False`` / ``True`` / ``None`` (every table of the E-M spectrum; auto = sequential
  insertion, threaded table passes).

Times are wall seconds of the computation only (no file reading, no point generation); the
best of ``--repeat`` runs. Peak memory is the process's peak resident set (the CGAL program's
own report; ``getrusage`` for the Python children), so it includes the points and, for the
Python rows, the interpreter with numpy (about 40 MiB). ``others`` is the share of the
machine's CPU that other processes used during the measurement: on a shared machine they slow
everything down (``--wait-idle 0.1`` waits for a quiet second before each measurement).

Run: ``python benchmarks/bench_kernel.py`` (n = 1e4 1e5), ``--n 1e4 1e5 1e6``,
``--shape cube sphere``, ``--repeat 3``, ``--only kernel_seq kernel_par``, ``--json out.json``,
``--timeout 900`` (seconds per measurement: scipy's qhull is very slow on the sphere),
``--baseline DIR`` (the same kernel and package rows from another source tree, e.g. the previous
commit exported with its built module: before/after in one run). ``cpu s`` is the child
process's user + system time (the Python rows include the interpreter's start and reading the
points, ~0.3 s): on a loaded machine a steadier measure of the work than wall time.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import resource
import subprocess
import sys
import tempfile
import textwrap
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
PEER = Path(os.environ.get("ASH3D_PEERS", ROOT.parent / "shared" / "peers")) / "cgal_alpha3.cpp"

METHODS = ["cgal_dt", "cgal_dt_par", "cgal_fixed", "cgal_regularized", "scipy_delaunay",
           "kernel_seq", "kernel_par", "kernel_auto", "spectrum", "job", "o3d", "o3d_ext"]
#: Python-level rows (the package, not only the kernel): ``spectrum`` = AlphaSpectrum(points,
#: backend="cgal"); ``job`` = that + ``.at(alpha).mesh()`` (manifold repair on); ``o3d`` =
#: open3d's create_from_point_cloud_alpha_shape(pcd, alpha); ``o3d_ext`` = the drop-in.
PACKAGE_METHODS = ("spectrum", "job", "o3d", "o3d_ext")
LABELS = {
    "cgal_dt": "cgal dt", "cgal_dt_par": "cgal dt_par", "cgal_fixed": "cgal fixed",
    "cgal_regularized": "cgal regularized", "scipy_delaunay": "scipy Delaunay",
    "kernel_seq": "kernel seq", "kernel_par": "kernel par", "kernel_auto": "kernel auto",
    "spectrum": "AlphaSpectrum", "job": "spectrum+at+mesh", "o3d": "open3d alpha",
    "o3d_ext": "open3d_ext drop-in",
}


def build_peer(rebuild: bool = False) -> Path:
    """Compile the CGAL peer (with TBB) into a temp dir keyed by its source; reuse it."""
    source = PEER.read_bytes()
    tag = hashlib.sha1(source).hexdigest()[:12]
    out_dir = Path(tempfile.gettempdir()) / f"ash3d_cgal_alpha3_{tag}"
    exe = out_dir / "cgal_alpha3"
    if exe.exists() and not rebuild:
        return exe
    out_dir.mkdir(parents=True, exist_ok=True)
    # the README's TBB build line
    cmd = ["g++", "-O2", "-std=c++17", "-DNDEBUG", str(PEER), "-o",
           str(exe), "-DCGAL_LINKED_WITH_TBB", "-ltbb", "-ltbbmalloc", "-lgmp", "-lmpfr"]
    print("building the CGAL peer:", " ".join(cmd), file=sys.stderr, flush=True)
    subprocess.run(cmd, check=True)
    return exe


def make_points(shape: str, n: int, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    if shape == "cube":
        p = rng.random((n, 3))
    elif shape == "sphere":  # on the unit sphere: nearly cospherical, CGAL's hard case
        p = rng.normal(size=(n, 3))
        p /= np.linalg.norm(p, axis=1, keepdims=True)
    else:
        raise ValueError(f"shape must be 'cube' or 'sphere', got {shape!r}")
    p = np.unique(p, axis=0)  # the kernel's contract: no exact duplicates
    return np.ascontiguousarray(p - (p.min(axis=0) + p.max(axis=0)) / 2)  # and centred


def alpha_for(shape: str, n: int) -> float:
    """An alpha (radius) of a few point spacings, for the one-alpha CGAL modes."""
    spacing = n ** (-1 / 3) if shape == "cube" else np.sqrt(4 * np.pi / n)
    return 2.0 * spacing


_PY_CHILD = textwrap.dedent("""
    import json, resource, sys, time
    import numpy as np
    sys.path.insert(0, {root!r})
    if {baseline!r}:  # an editable install's finder would import the installed tree instead
        sys.meta_path[:] = [f for f in sys.meta_path
                            if not type(f).__module__.startswith("_editable")]
    points = np.load({path!r})
    method = {method!r}
    alpha = {alpha!r}
    if method in ("o3d", "o3d_ext"):
        import open3d as o3d
        pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points))
        if method == "o3d":
            make = o3d.geometry.TriangleMesh.create_from_point_cloud_alpha_shape
        else:
            import open3d_ext
            make = open3d_ext.create_from_point_cloud_alpha_shape
        t0 = time.perf_counter()
        mesh = make(pcd, alpha)
        dt = time.perf_counter() - t0
        extra = {{"triangles": len(mesh.triangles)}}
    elif method in ("spectrum", "job"):
        from alphashape3d_plugins import AlphaSpectrum
        t0 = time.perf_counter()
        spec = AlphaSpectrum(points, backend="cgal")
        extra = {{"cells": len(spec.tetrahedra), "t_spectrum": time.perf_counter() - t0}}
        if method == "job":
            mesh = spec.at(alpha).mesh()
            extra["triangles"] = int(mesh.n_faces)
        dt = time.perf_counter() - t0
    elif method == "scipy_delaunay":
        from scipy.spatial import Delaunay
        t0 = time.perf_counter()
        tri = Delaunay(points)
        dt = time.perf_counter() - t0
        extra = {{"cells": int(len(tri.simplices))}}
    else:
        from alphashape3d_plugins import _kernel
        par = {{"kernel_seq": False, "kernel_par": True, "kernel_auto": None}}[method]
        t0 = time.perf_counter()
        tables = _kernel.spectrum(points, parallel=par, timings=True)
        dt = time.perf_counter() - t0
        extra = {{"cells": int(len(tables["tetra_vertices"])), "phases": tables["timings"],
                  "output_mib": sum(v.nbytes for k, v in tables.items() if k != "timings")
                  / 2**20}}
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(json.dumps(dict(seconds=dt, peak_mib=peak, **extra)))
""")


def cpu_jiffies() -> tuple[int, int] | None:
    """(busy, total) jiffies of the whole machine, from /proc/stat (Linux)."""
    try:
        with open("/proc/stat") as f:
            fields = [int(x) for x in f.readline().split()[1:]]
    except (OSError, ValueError):
        return None
    idle = fields[3] + (fields[4] if len(fields) > 4 else 0)
    return sum(fields) - idle, sum(fields)


def wait_for_idle(max_busy: float, timeout: float = 900.0) -> float:
    """Wait (up to ``timeout`` s) until the machine was less than ``max_busy`` busy over one
    second; return the last busy fraction seen."""
    deadline = time.monotonic() + timeout
    while True:
        a = cpu_jiffies()
        time.sleep(1.0)
        b = cpu_jiffies()
        if a is None or b is None:
            return float("nan")
        busy = (b[0] - a[0]) / max(1, b[1] - a[1])
        if busy < max_busy or time.monotonic() > deadline:
            return busy


def run_one(method: str, npy: Path, raw: Path, alpha: float, exe: Path | None,
            timeout: float, root: Path = ROOT) -> dict:
    """One measurement in a fresh process; ``{"timeout": seconds}`` if it ran too long.
    ``others`` is the share of the machine's CPU used by other processes meanwhile."""
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1")
    before, c0 = cpu_jiffies(), resource.getrusage(resource.RUSAGE_CHILDREN)
    try:
        r = _run_one(method, npy, raw, alpha, exe, env, timeout, root)
    except subprocess.TimeoutExpired:
        return {"timeout": timeout, "seconds": float("inf"), "peak_mib": float("nan")}
    after, c1 = cpu_jiffies(), resource.getrusage(resource.RUSAGE_CHILDREN)
    if before is not None and after is not None:
        ticks = os.sysconf("SC_CLK_TCK")
        ours = (c1.ru_utime + c1.ru_stime - c0.ru_utime - c0.ru_stime) * ticks
        total = max(1, after[1] - before[1])
        r["others"] = max(0.0, (after[0] - before[0] - ours) / total)
        r["cpu"] = c1.ru_utime + c1.ru_stime - c0.ru_utime - c0.ru_stime
    return r


def _run_one(method: str, npy: Path, raw: Path, alpha: float, exe: Path | None, env: dict,
             timeout: float, root: Path = ROOT) -> dict:
    if method.startswith("cgal_"):
        assert exe is not None
        mode = method[len("cgal_"):]
        out = subprocess.run([str(exe), str(raw), repr(alpha * alpha), mode], check=True,
                             capture_output=True, text=True, env=env, timeout=timeout).stdout
        js = json.loads(out)
        return {"seconds": js["t_total"], "peak_mib": js["peak_rss_kb"] / 1024,
                "cells": js.get("num_finite_cells"), "phases": {
                    k: js[k] for k in ("t_triangulation", "t_alpha", "t_classify")}}
    code = _PY_CHILD.format(root=str(root), path=str(npy), method=method, alpha=alpha,
                            baseline=Path(root).resolve() != ROOT.resolve())
    out = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True,
                         text=True, env=env, timeout=timeout).stdout
    return json.loads(out.strip().splitlines()[-1])


def load_average() -> str:
    try:
        return " ".join(f"{x:.2f}" for x in os.getloadavg())
    except OSError:
        return "n/a"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", nargs="+", type=float, default=[1e4, 1e5])
    ap.add_argument("--shape", nargs="+", default=["cube", "sphere"], choices=["cube", "sphere"])
    ap.add_argument("--repeat", type=int, default=1)
    ap.add_argument("--only", nargs="+", choices=METHODS, default=METHODS)
    ap.add_argument("--json", type=Path, help="also write all measurements here")
    ap.add_argument("--rebuild", action="store_true", help="recompile the CGAL peer")
    ap.add_argument("--wait-idle", type=float, default=None, metavar="BUSY",
                    help="before each measurement wait until the machine is less than BUSY "
                         "(0-1) busy over a second (a shared machine)")
    ap.add_argument("--baseline", type=Path, default=None, metavar="DIR",
                    help="also run the kernel and package rows from this source tree (e.g. "
                         "an export of the previous commit with its built _kernel*.so): the "
                         "'before' rows of a before/after table in one run")
    ap.add_argument("--timeout", type=float, default=900.0,
                    help="seconds per measurement before giving up on it (scipy on the sphere)")
    args = ap.parse_args(argv)

    exe = build_peer(args.rebuild) if any(m.startswith("cgal_") for m in args.only) else None
    if any(m.startswith("kernel") for m in args.only):
        sys.path.insert(0, str(ROOT))
        from alphashape3d_plugins import _kernel

        print(f"kernel: {_kernel.version()}")
    print(f"cpus: {os.cpu_count()}, load average at start: {load_average()}")
    records = []
    with tempfile.TemporaryDirectory(prefix="ash3d_bench_") as tmp:
        for shape in args.shape:
            timed_out: set[str] = set()  # not run again at a larger n
            for n_f in sorted(args.n):
                n = int(n_f)
                pts = make_points(shape, n)
                npy, raw = Path(tmp) / "points.npy", Path(tmp) / "points.bin"
                np.save(npy, pts)
                pts.astype("<f8").tofile(raw)
                alpha = alpha_for(shape, n)
                res: dict[str, dict] = {}
                for _rep in range(args.repeat):
                    for m in args.only:
                        if m in timed_out:
                            res[m] = {"skipped": True, "seconds": float("inf"),
                                      "peak_mib": float("nan")}
                            continue
                        if m in res and "timeout" in res[m]:
                            continue
                        if args.wait_idle is not None:
                            wait_for_idle(args.wait_idle)
                        r = run_one(m, npy, raw, alpha, exe, args.timeout)
                        if m not in res or r["seconds"] < res[m]["seconds"]:
                            res[m] = r
                        if args.baseline is not None and (m.startswith("kernel")
                                                          or m in ("spectrum", "job", "o3d_ext")):
                            if args.wait_idle is not None:
                                wait_for_idle(args.wait_idle)
                            rb = run_one(m, npy, raw, alpha, exe, args.timeout, args.baseline)
                            key = "before " + m
                            if key not in res or rb["seconds"] < res[key]["seconds"]:
                                res[key] = rb
                timed_out |= {m for m, r in res.items() if "timeout" in r}
                records.append({"shape": shape, "n": len(pts), "alpha": alpha,
                                "load_average": load_average(), "results": res})
                print_table(shape, len(pts), alpha, res)
    print(f"load average at end: {load_average()}")
    if args.json:
        args.json.write_text(json.dumps(records, indent=1))
    return 0


def label(m: str) -> str:
    """Row label; ``before X`` rows come from ``--baseline``."""
    return "  before" if m.startswith("before ") else LABELS[m]


def print_table(shape: str, n: int, alpha: float, res: dict[str, dict]) -> None:
    def ratio(a: str, b: str, key: str = "seconds") -> str:
        if a in res and b in res and 0 < res[b].get(key, 0) < float("inf") and key in res[a]:
            return f"{res[a][key] / res[b][key]:.2f}"
        return "-"

    print(f"\n{shape}, n = {n:,} (alpha = {alpha:.4g} for fixed/regularized), "
          f"load {load_average()}")
    print(f"{'method':<18}{'seconds':>10}{'peak MiB':>10}{'cells':>11}"
          f"{'/ cgal dt':>11}{'/ fixed':>9}{'/ scipy':>9}{'/ o3d':>8}{'others':>8}"
          f"{'cpu s':>9}{'cpu/dt':>8}{'cpu/fixed':>10}{'cpu/o3d':>8}")
    for m in [x for k in METHODS for x in (k, "before " + k)]:
        if m not in res:
            continue
        r = res[m]
        if "timeout" in r:
            print(f"{label(m):<18}{'> ' + format(r['timeout'], '.0f'):>10}  (timed out)")
            continue
        if "skipped" in r:
            print(f"{label(m):<18}{'-':>10}  (skipped: timed out at a smaller n)")
            continue
        cells = f"{r['cells']:,}" if r.get("cells") is not None else "-"
        others = f"{100 * r['others']:.0f}%" if "others" in r else "-"
        print(f"{label(m):<18}{r['seconds']:>10.3f}{r['peak_mib']:>10.0f}{cells:>11}"
              f"{ratio(m, 'cgal_dt'):>11}{ratio(m, 'cgal_fixed'):>9}"
              f"{ratio(m, 'scipy_delaunay'):>9}{ratio(m, 'o3d'):>8}{others:>8}"
              f"{r.get('cpu', float('nan')):>9.2f}{ratio(m, 'cgal_dt', 'cpu'):>8}"
              f"{ratio(m, 'cgal_fixed', 'cpu'):>10}{ratio(m, 'o3d', 'cpu'):>8}")
        if "t_spectrum" in r and m.endswith("job"):
            print(f"  {label(m)}: spectrum {r['t_spectrum']:.3f} s, at + mesh "
                  f"{r['seconds'] - r['t_spectrum']:.3f} s, {r.get('triangles')} triangles")
    for m in [x for k in ("kernel_seq", "kernel_par", "kernel_auto") for x in (k, "before " + k)]:
        if m in res and "phases" in res[m]:
            ph = res[m]["phases"]
            print(f"  {label(m)} phases: " + ", ".join(
                f"{k} {ph[k]:.3f}" for k in ("triangulation", "tetrahedra", "triangles",
                                             "edges"))
                  + (f", serial part of the tables {ph['serial_tables']:.3f}"
                     if "serial_tables" in ph else "")
                  + f" (parallel triangulation={ph.get('parallel_triangulation')},"
                  f" tables={ph.get('parallel_tables')})")


if __name__ == "__main__":
    raise SystemExit(main())
