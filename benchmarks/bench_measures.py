"""Measures benchmark: every measure at one alpha, and the curves, against the spectrum.

For each cloud (uniform in a cube, uniform on a sphere surface) and size, one subprocess builds
``AlphaSpectrum(points)`` and times, at alpha = three mean spacings (cube: ``3 n**(-1/3)``;
sphere: ``3 sqrt(4 pi / n)``), each measure *cold*: a fresh ``at(alpha)`` and the measures'
per-spectrum caches cleared before each (the spectrum's own lazy arrays, e.g.
``tetra_volumes``, are built by the first measure that needs them and counted there), then
*warm* (right after, at a second alpha, that measure's caches kept); then each curve over 100
alphas, cold. Imports are done before the clock starts (import time is a target of its own).

    python benchmarks/bench_measures.py --n 1e5 1e6 --kind cube sphere
    python benchmarks/bench_measures.py --n 1e5 --root /path/to/other/checkout   # a baseline

Prints a Markdown table of seconds and ratios to the spectrum of the same run.
Targets (issue 14): volume, area, singular_area, components <= 0.03x the spectrum each;
betti, euler_characteristic <= 0.2x; optimal_alpha <= 0.3x; each curve over 100 alphas <= 1x.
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

ONE_ALPHA = ("volume", "area", "singular_area", "components", "betti", "euler_characteristic",
             "optimal_alpha")
CURVES = ("volume", "n_components", "betti", "euler_characteristic")
TARGETS = {"volume": 0.03, "area": 0.03, "singular_area": 0.03, "components": 0.03,
           "betti": 0.2, "euler_characteristic": 0.2, "optimal_alpha": 0.3}


def cloud_and_alpha(kind: str, n: int, seed: int = 0) -> tuple[np.ndarray, float]:
    """(points, alpha of about three mean spacings)."""
    spacing = n ** (-1.0 / 3.0) if kind == "cube" else float(np.sqrt(4 * np.pi / n))
    return cloud(kind, n, seed), 3.0 * spacing


def _measure(spec, shape, name: str):  # type: ignore[no-untyped-def]
    if name == "optimal_alpha":
        return spec.optimal_alpha()
    if name == "components":
        return shape.n_components
    return getattr(shape, name)


def run_one(kind: str, n: int, backend: str, root: Path) -> dict:
    sys.path.insert(0, str(root))
    warnings.simplefilter("ignore")
    import scipy.sparse.csgraph  # noqa: F401  (imports are not what is measured)

    import alphashape3d_plugins.delaunay  # noqa: F401
    from alphashape3d_plugins import AlphaSpectrum

    pts, alpha = cloud_and_alpha(kind, n)
    out: dict = {"kind": kind, "n": n, "backend": backend, "alpha": alpha,
                 "root": str(root)}
    t = time.perf_counter()
    spec = AlphaSpectrum(pts, backend=backend)
    out["spectrum_s"] = time.perf_counter() - t
    out["peak_spectrum_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    for name in ONE_ALPHA:
        spec.__dict__.pop("_measure_cache", None)
        shape = spec.at(alpha)
        t = time.perf_counter()
        value = _measure(spec, shape, name)
        out[f"{name}_s"] = time.perf_counter() - t
        out[name] = value if np.ndim(value) == 0 else [int(v) for v in value]
        shape = spec.at(0.9 * alpha)  # warm: another alpha, this measure's caches kept
        t = time.perf_counter()
        _measure(spec, shape, name)
        out[f"{name}_warm_s"] = time.perf_counter() - t
    alphas = np.linspace(alpha / 10, 2 * alpha, 100)
    for name in CURVES:
        spec.__dict__.pop("_measure_cache", None)
        t = time.perf_counter()
        getattr(spec, name)(alphas)
        out[f"curve_{name}_s"] = time.perf_counter() - t
    out["peak_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", nargs="+", type=float, default=[1e5])
    ap.add_argument("--kind", nargs="+", default=["cube"])
    ap.add_argument("--backend", default="cgal", choices=["scipy", "cgal"])
    ap.add_argument("--root", type=Path, default=ROOT,
                    help="checkout whose alphashape3d_plugins is measured (a baseline)")
    ap.add_argument("--json", type=Path)
    ap.add_argument("--one", nargs=2, metavar=("KIND", "N"), help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.one:
        kind, n = args.one
        print(json.dumps(run_one(kind, int(float(n)), args.backend, args.root.resolve())))
        return
    rows = []
    for kind in args.kind:
        for n in (int(x) for x in args.n):
            cmd = [sys.executable, __file__, "--backend", args.backend, "--root",
                   str(args.root), "--one", kind, str(n)]
            line = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
            rows.append(json.loads(line.strip().splitlines()[-1]))
    print(f"backend: {args.backend}; root: {args.root}\n")
    print("| cloud | n | spectrum s | measure | cold s | cold / spectrum | warm s | target |")
    print("|---|---|---|---|---|---|---|---|")
    for r in rows:
        sp = r["spectrum_s"]
        for name in ONE_ALPHA:
            cold, warm = r[f"{name}_s"], r[f"{name}_warm_s"]
            print(f"| {r['kind']} | {r['n']:.0e} | {sp:.2f} | {name} | {cold:.3f} | "
                  f"{cold / sp:.3f} | {warm:.3f} | {TARGETS[name]} |")
        for name in CURVES:
            c = r[f"curve_{name}_s"]
            print(f"| {r['kind']} | {r['n']:.0e} | {sp:.2f} | curve {name} x100 | {c:.3f} | "
                  f"{c / sp:.3f} | | 1 |")
        print(f"| {r['kind']} | {r['n']:.0e} | {sp:.2f} | peak MB (spectrum / run) | "
              f"{r['peak_spectrum_mb']:.0f} | | {r['peak_mb']:.0f} | |")
    if args.json:
        args.json.write_text(json.dumps(rows, indent=1))


if __name__ == "__main__":
    main()
