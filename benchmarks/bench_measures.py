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
    python benchmarks/bench_measures.py --n 1e5 1e6 --pair   # before/after issue 14, one run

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


def _old_measure(old, spec, shape, name: str):  # type: ignore[no-untyped-def]
    """A measure by the modules before issue 14 (tests/_baseline/measures.py)."""
    if name == "optimal_alpha":
        return old.optimal_alpha(spec)
    if name == "components":
        lab = old.components(shape)
        return int(lab.max() + 1) if lab.size else 0
    if name in ("area", "singular_area"):
        return old.triangle_area(shape, 2 if name == "area" else 1)
    return getattr(old, name)(shape)


OLD_CURVES = {"volume": "volume_curve", "n_components": "components_curve",
              "betti": "betti_curve", "euler_characteristic": "euler_curve"}


def run_pair(kind: str, n: int, backend: str) -> dict:
    """Old (tests/_baseline) and new measures on one spectrum, alternating, each cold."""
    sys.path.insert(0, str(ROOT))
    warnings.simplefilter("ignore")
    import importlib

    import scipy.sparse.csgraph  # noqa: F401  (imports are not what is measured)

    import alphashape3d_plugins.delaunay  # noqa: F401
    from alphashape3d_plugins import AlphaSpectrum

    old = importlib.import_module("tests._baseline.measures")
    pts, alpha = cloud_and_alpha(kind, n)
    out: dict = {"kind": kind, "n": n, "backend": backend, "alpha": alpha, "pair": True}
    t = time.perf_counter()
    spec = AlphaSpectrum(pts, backend=backend)
    out["spectrum_s"] = time.perf_counter() - t
    _ = spec.tetra_volumes  # another helper's column: not what is compared here
    for name in ONE_ALPHA:
        for impl in ("old", "new"):
            spec.__dict__.pop("_measure_cache", None)
            shape = spec.at(alpha)
            t = time.perf_counter()
            value = (_old_measure(old, spec, shape, name) if impl == "old"
                     else _measure(spec, shape, name))
            out[f"{impl}_{name}_s"] = time.perf_counter() - t
            out[f"{impl}_{name}"] = value if np.ndim(value) == 0 else [int(v) for v in value]
    alphas = np.linspace(alpha / 10, 2 * alpha, 100)
    for name in CURVES:
        for impl in ("old", "new"):
            spec.__dict__.pop("_measure_cache", None)
            t = time.perf_counter()
            if impl == "old":
                res = getattr(old, OLD_CURVES[name])(spec, alphas)
            else:
                res = getattr(spec, name)(alphas)
            out[f"{impl}_curve_{name}_s"] = time.perf_counter() - t
            out[f"{impl}_curve_{name}"] = np.asarray(res).tolist()
    out["same"] = all(out[f"old_{k}"] == out[f"new_{k}"] for k in ONE_ALPHA if k != "volume") \
        and all(out[f"old_curve_{k}"] == out[f"new_curve_{k}"] for k in CURVES)
    for k in list(out):
        if k.startswith(("old_curve_", "new_curve_")) and not k.endswith("_s"):
            del out[k]
    out["peak_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    return out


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
    ap.add_argument("--pair", action="store_true",
                    help="time the measures before issue 14 (tests/_baseline) and the "
                         "package's on one spectrum, alternating")
    ap.add_argument("--json", type=Path)
    ap.add_argument("--one", nargs=2, metavar=("KIND", "N"), help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.one:
        kind, n = args.one
        if args.pair:
            print(json.dumps(run_pair(kind, int(float(n)), args.backend)))
        else:
            print(json.dumps(run_one(kind, int(float(n)), args.backend, args.root.resolve())))
        return
    if args.pair:
        rows = []
        for kind in args.kind:
            for n in (int(x) for x in args.n):
                cmd = [sys.executable, __file__, "--backend", args.backend, "--pair", "--one",
                       kind, str(n)]
                line = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
                rows.append(json.loads(line.strip().splitlines()[-1]))
        print(f"backend: {args.backend}; old (tests/_baseline) and new on one spectrum\n")
        print("| cloud | n | spectrum s | measure | old s | old / spectrum | new s "
              "| new / spectrum | old / new | target |")
        print("|---|---|---|---|---|---|---|---|---|---|")
        for r in rows:
            sp = r["spectrum_s"]
            names = [(k, k, TARGETS[k]) for k in ONE_ALPHA] + [
                (f"curve {k} x100", f"curve_{k}", 1) for k in CURVES]
            for label, key, target in names:
                o, w = r[f"old_{key}_s"], r[f"new_{key}_s"]
                print(f"| {r['kind']} | {r['n']:.0e} | {sp:.2f} | {label} | {o:.3f} | "
                      f"{o / sp:.3f} | {w:.3f} | {w / sp:.3f} | {o / w:.1f} | {target} |")
            print(f"\n{r['kind']} {r['n']:.0e}: same values: {r['same']}; peak "
                  f"{r['peak_mb']:.0f} MB\n")
        if args.json:
            args.json.write_text(json.dumps(rows, indent=1))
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
