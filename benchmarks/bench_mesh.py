"""Mesh benchmark (issue 14): ``mesh()`` against the spectrum, as ratios measured in one run.

For each cloud (uniform in a cube, uniform on a sphere surface) and size, one subprocess
builds ``AlphaSpectrum(points, backend=...)``, picks alpha at the 60 % quantile of the cell
radii (as bench_core.py), and times on *fresh* shapes (so that each time includes the
classification and the component labels a mesh needs) ``mesh(manifold=True)`` and
``mesh(manifold=False)``, and again on shapes whose states and component labels are already
computed (passes over the whole spectrum that ``at(alpha)`` and the measures share, so the
second pair is the mesh's own work); then it checks the manifold mesh (closed, oriented,
manifold, volume = shape volume) outside the timings.

    python benchmarks/bench_mesh.py --n 1e5 1e6 --kind cube --backend cgal
    python benchmarks/bench_mesh.py --n 1e6 --kind sphere --backend cgal

Targets: mesh(manifold=True) <= 0.25x the spectrum, mesh(manifold=False) <= 0.1x.
``--impl old new`` times the modules before issue 14 (``tests/_baseline``, with their own
component labels) and the package's on the same spectrum, alternating, and says whether the
meshes are identical; ``numpy`` is the package without the kernel's mesh passes
(``manifold_pairs``, ``outward_faces``...: the numpy fallback they replace).
"""

from __future__ import annotations

import argparse
import importlib
import json
import resource
import subprocess
import sys
import time
import warnings
from pathlib import Path

import numpy as np
from clouds import cloud  # benchmarks/clouds.py (the script's folder is on sys.path)

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))  # the package, and tests/_baseline for --impl old



def _mesh_fn(impl: str):
    """``(shape, manifold) -> mesh`` of the implementation: ``new`` (the package), ``numpy``
    (the package without the kernel's repair and outward-face passes: their numpy fallback),
    ``old`` (tests/_baseline: the modules before issue 14, whose component labels came from
    the old measures too)."""
    if impl == "new":
        return lambda shape, manifold: shape.mesh(manifold=manifold)
    if impl == "numpy":
        from alphashape3d_plugins import boundary
        from alphashape3d_plugins import manifold as manifold_mod

        def numpy_path(shape, manifold):
            saved = manifold_mod._kernel_repair, boundary._kernel_repair
            manifold_mod._kernel_repair = boundary._kernel_repair = lambda: None
            try:
                return shape.mesh(manifold=manifold)
            finally:
                manifold_mod._kernel_repair, boundary._kernel_repair = saved
        return numpy_path
    old_boundary = importlib.import_module("tests._baseline.boundary")
    old_measures = importlib.import_module("tests._baseline.measures")

    def old(shape, manifold):
        if "components" not in shape.__dict__:
            shape.__dict__["components"] = old_measures.components(shape)
        return old_boundary.boundary_mesh(shape, manifold=manifold)
    return old


def run_one(kind: str, n: int, backend: str, impls: list[str]) -> dict:
    warnings.simplefilter("ignore")
    from alphashape3d_plugins import AlphaSpectrum

    pts = cloud(kind, n)
    out: dict = {"kind": kind, "n": n, "backend": backend, "impls": impls}
    t, c = time.perf_counter(), time.process_time()
    spec = AlphaSpectrum(pts, backend=backend)
    out["spectrum_s"] = time.perf_counter() - t
    out["spectrum_cpu_s"] = time.process_time() - c
    alpha = float(np.quantile(spec.tetrahedra.rho, 0.6))
    out["alpha"] = alpha
    meshes = {}
    fns = {impl: _mesh_fn(impl) for impl in impls}
    # Fresh shapes and an empty per-spectrum measure cache: each time includes the
    # classification and the component labels a mesh needs. Implementations alternate.
    for manifold in (True, False):
        key = "manifold" if manifold else "raw"
        for impl, fn in fns.items():
            spec.__dict__.pop("_measure_cache", None)
            shape = spec.at(alpha)
            t, c = time.perf_counter(), time.process_time()
            mesh = fn(shape, manifold)
            out[f"{impl}_mesh_{key}_s"] = time.perf_counter() - t
            out[f"{impl}_mesh_{key}_cpu_s"] = time.process_time() - c
            out[f"{impl}_ratio_{key}"] = out[f"{impl}_mesh_{key}_s"] / out["spectrum_s"]
            if manifold:
                meshes[impl] = (mesh, shape)
    # The same on a shape whose states and component labels are already computed (passes
    # over the whole spectrum that at(alpha) and the measures share): the mesh's own work.
    for manifold in (True, False):
        key = "manifold" if manifold else "raw"
        for impl, fn in fns.items():
            shape = spec.at(alpha)
            _ = (shape.triangles.state, shape.tetrahedra.state, shape.components)
            t, c = time.perf_counter(), time.process_time()
            fn(shape, manifold)
            out[f"{impl}_own_{key}_s"] = time.perf_counter() - t
            out[f"{impl}_own_{key}_cpu_s"] = time.process_time() - c
            out[f"{impl}_own_ratio_{key}"] = out[f"{impl}_own_{key}_s"] / out["spectrum_s"]
    mesh, shape = meshes[impls[-1]]
    if len(impls) > 1:
        ref = meshes[impls[0]][0]
        out["same_as_" + impls[0]] = bool(
            np.array_equal(mesh.faces, ref.faces) and np.array_equal(mesh.vertex_ids,
                                                                     ref.vertex_ids))
    out["faces"] = mesh.n_faces
    topo = mesh.topology
    out["non_manifold_edges"] = topo["non_manifold_edges"]
    out["non_manifold_vertices"] = topo["non_manifold_vertices"]
    out["closed_oriented_manifold"] = bool(mesh.is_watertight and mesh.is_manifold
                                           and mesh.is_winding_consistent)
    out["volume_rel_err"] = abs(mesh.volume - shape.volume) / shape.volume
    out["peak_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", nargs="+", type=float, default=[1e5])
    ap.add_argument("--kind", nargs="+", default=["cube"])
    ap.add_argument("--backend", default="cgal", choices=["scipy", "cgal"])
    ap.add_argument("--impl", nargs="+", default=["new"], choices=["new", "numpy", "old"],
                    help="old: tests/_baseline (the modules before issue 14); numpy: the "
                         "package without the kernel's mesh passes (their fallback); 'old new' "
                         "times both on the same spectrum, alternating")
    ap.add_argument("--json", type=Path)
    ap.add_argument("--one", nargs=2, metavar=("KIND", "N"), help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.one:
        kind, n = args.one
        print(json.dumps(run_one(kind, int(float(n)), args.backend, args.impl)))
        return
    rows = []
    for kind in args.kind:
        for n in (int(x) for x in args.n):
            cmd = [sys.executable, __file__, "--backend", args.backend, "--impl", *args.impl,
                   "--one", kind, str(n)]
            line = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
            rows.append(json.loads(line.strip().splitlines()[-1]))
    print(f"backend: {args.backend}; ratios to the spectrum of the same run\n")
    print("| cloud | n | spectrum s | faces | impl | mesh() s | / spectrum "
          "| mesh(manifold=False) s | / spectrum | own work: mesh() / spectrum "
          "| own: manifold=False / spectrum | closed, oriented, manifold | volume rel. error "
          "| peak MB |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        for impl in r["impls"]:
            print(f"| {r['kind']} | {r['n']:.0e} | {r['spectrum_s']:.2f} | {r['faces']} | "
                  f"{impl} | {r[impl + '_mesh_manifold_s']:.3f} | "
                  f"{r[impl + '_ratio_manifold']:.3f} | {r[impl + '_mesh_raw_s']:.3f} | "
                  f"{r[impl + '_ratio_raw']:.3f} | {r[impl + '_own_ratio_manifold']:.3f} | "
                  f"{r[impl + '_own_ratio_raw']:.3f} | "
                  f"{r['closed_oriented_manifold']} ({r['non_manifold_edges']} edges, "
                  f"{r['non_manifold_vertices']} vertices) | {r['volume_rel_err']:.1e} | "
                  f"{r['peak_mb']:.0f} |")
    # CPU seconds of this process (all threads): less disturbed than wall time by other
    # processes on a shared machine (the spectrum's threaded passes count every thread).
    print("\n| cloud | n | impl | spectrum CPU s | mesh() CPU s | mesh(manifold=False) CPU s "
          "| own mesh() CPU s | own manifold=False CPU s |")
    print("|---|---|---|---|---|---|---|---|")
    for r in rows:
        for impl in r["impls"]:
            cpu = [r[f"{impl}_{k}_cpu_s"] for k in ("mesh_manifold", "mesh_raw",
                                                     "own_manifold", "own_raw")]
            print(f"| {r['kind']} | {r['n']:.0e} | {impl} | {r['spectrum_cpu_s']:.2f} | "
                  + " | ".join(f"{x:.3f}" for x in cpu) + " |")
    for r in rows:
        for k, v in r.items():
            if k.startswith("same_as_"):
                print(f"\n{r['kind']} {r['n']:.0e}: new mesh identical to {k[8:]}: {v}")
    if args.json:
        args.json.write_text(json.dumps(rows, indent=1))


if __name__ == "__main__":
    main()
