"""Core benchmark: the spectrum against its Delaunay floor, and the per-alpha work.

For each cloud (uniform in a cube, uniform on a sphere surface) and size, one subprocess per
measurement (so that peak memory is that measurement's own) times, on the same points:
``scipy.spatial.Delaunay`` alone, ``AlphaSpectrum(points, backend=...)``, then on that
spectrum ``at(alpha)`` with all states, ``volume``, ``components``, ``mesh()``, ``contains``
on 1e6 queries and the curves (volume, components, Betti numbers) over 100 alphas.

    python benchmarks/bench_core.py --n 1e5 1e6 --backend scipy
    python benchmarks/bench_core.py --n 1e4 1e5 --backend cgal --json out.json

Prints a Markdown table; ratios are against the Delaunay alone in the same run. The JSON also
has ``build_s`` (the backend's bare build, same process) and ``layer_s`` (the Python layer of
``AlphaSpectrum`` around it).
Targets (issue 2): spectrum <= 1.4x Delaunay; at(alpha) <= 5% of the construction; peak
memory <= 4 GB at n = 1e6.
"""

from __future__ import annotations

import argparse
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
sys.path.insert(0, str(ROOT))



def _peak_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def run_one(kind: str, n: int, what: str, backend: str) -> dict:
    pts = cloud(kind, n)
    out: dict = {"kind": kind, "n": n, "what": what, "backend": backend}
    if what == "delaunay":
        from scipy.spatial import Delaunay

        t = time.perf_counter()
        Delaunay(pts)
        out["delaunay_s"] = time.perf_counter() - t
    else:
        warnings.simplefilter("ignore")
        from alphashape3d_plugins import AlphaSpectrum
        from alphashape3d_plugins.backends import REGISTRY

        # The backend's bare build (the tables of the unique points, contract-checked) in the
        # same process: spectrum_s - build_s is the Python layer around it (issue 14).
        t = time.perf_counter()
        REGISTRY[backend].build(pts)  # the clouds here have no duplicates
        out["build_s"] = time.perf_counter() - t
        t = time.perf_counter()
        spec = AlphaSpectrum(pts, backend=backend)
        out["spectrum_s"] = time.perf_counter() - t
        out["layer_s"] = out["spectrum_s"] - out["build_s"]
        out["peak_spectrum_mb"] = _peak_mb()
        alpha = float(np.quantile(spec.tetrahedra.rho, 0.6))
        out["alpha"] = alpha
        t = time.perf_counter()
        shape = spec.at(alpha)
        states = [getattr(shape, name).state
                  for name in ("tetrahedra", "triangles", "edges", "vertices")]
        out["n_states"] = sum(len(s) for s in states)
        out["at_s"] = time.perf_counter() - t
        t = time.perf_counter()
        out["volume"] = shape.volume
        out["volume_s"] = time.perf_counter() - t
        t = time.perf_counter()
        out["n_components"] = shape.n_components
        out["components_s"] = time.perf_counter() - t
        t = time.perf_counter()
        mesh = shape.mesh()
        out["mesh_s"] = time.perf_counter() - t
        out["mesh_faces"] = mesh.n_faces
        out["mesh_manifold"] = bool(mesh.is_manifold)
        q = np.random.default_rng(1).random((1_000_000, 3)) * 1.2 - 0.1
        t = time.perf_counter()
        shape.contains(q)
        out["contains_1e6_s"] = time.perf_counter() - t
        alphas = np.geomspace(spec.critical_alphas[0], spec.critical_alphas[-1], 100)
        t = time.perf_counter()
        spec.volume(alphas)
        spec.n_components(alphas)
        spec.betti(alphas)
        out["curves_100_s"] = time.perf_counter() - t
    out["peak_mb"] = _peak_mb()
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", nargs="+", type=float, default=[1e4, 1e5])
    ap.add_argument("--kind", nargs="+", default=["cube", "sphere"])
    ap.add_argument("--backend", default="scipy", choices=["scipy", "cgal"])
    ap.add_argument("--json", type=Path)
    ap.add_argument("--timeout", type=float, default=300.0,
                    help="seconds per measurement; slower ones are reported as '> T'")
    ap.add_argument("--one", nargs=3, metavar=("KIND", "N", "WHAT"), help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.one:
        kind, n, what = args.one
        print(json.dumps(run_one(kind, int(float(n)), what, args.backend)))
        return
    rows = []
    for kind in args.kind:
        for n in (int(x) for x in args.n):
            res: dict = {"kind": kind, "n": n}
            for what in ("delaunay", "spectrum"):
                cmd = [sys.executable, __file__, "--backend", args.backend, "--one", kind,
                       str(n), what]
                try:
                    line = subprocess.run(cmd, check=True, capture_output=True, text=True,
                                          timeout=args.timeout).stdout
                except subprocess.TimeoutExpired:
                    res[f"{what}_timeout"] = args.timeout
                    continue
                part = json.loads(line.strip().splitlines()[-1])
                res.update({k: v for k, v in part.items() if k != "peak_mb"})
                res[f"peak_{what}_process_mb"] = part["peak_mb"]
            rows.append(res)
    print(f"backend: {args.backend}\n")
    print("| cloud | n | Delaunay s | spectrum s | ratio | at(alpha) % | volume s | components s"
          " | mesh s | contains 1e6 s | curves x100 s | peak MB (spectrum) | peak MB (Delaunay) |")
    print("|" + "---|" * 13)
    for r in rows:
        dl = r.get("delaunay_s")
        sp = r.get("spectrum_s")
        if sp is None:
            print(f"| {r['kind']} | {r['n']:.0e} | "
                  f"{dl if dl is None else f'{dl:.2f}'} | > {args.timeout:.0f} |" + " |" * 9)
            continue
        dl_txt = f"{dl:.2f}" if dl is not None else f"> {args.timeout:.0f}"
        ratio = f"{sp / dl:.2f}" if dl is not None else f"< {sp / args.timeout:.2f}"
        peak_dl = r.get("peak_delaunay_process_mb")
        print(f"| {r['kind']} | {r['n']:.0e} | {dl_txt} | {sp:.2f} | {ratio} | "
              f"{100 * r['at_s'] / sp:.1f} | {r['volume_s']:.3f} | "
              f"{r['components_s']:.3f} | {r['mesh_s']:.3f} | {r['contains_1e6_s']:.2f} | "
              f"{r['curves_100_s']:.2f} | {r['peak_spectrum_mb']:.0f} | "
              f"{'-' if peak_dl is None else f'{peak_dl:.0f}'} |")
    if args.json:
        args.json.write_text(json.dumps(rows, indent=1))


if __name__ == "__main__":
    main()
