"""int32 against int64 index columns: the downstream work on one cloud, in one process.

Builds the spectrum twice, int32 tables (the default below 2**31 - 1 of every count) and int64
(``backends.contract.wide_indices``), then times each downstream call cold (a fresh
``at(alpha)``, the measure caches cleared) on both, alternating, ``--repeat`` times (best
kept), so both see the same machine load. Checks that both give the same values.

    python benchmarks/bench_index_dtype.py --n 1e6 --repeat 2

Prints a Markdown table: seconds int32, seconds int64, int32 / int64.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import numpy as np
from clouds import cloud  # benchmarks/clouds.py

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from alphashape3d_plugins import AlphaSpectrum  # noqa: E402
from alphashape3d_plugins.backends.contract import wide_indices  # noqa: E402


def calls(spec, alpha, queries):  # type: ignore[no-untyped-def]
    alphas = np.linspace(alpha / 10, 2 * alpha, 100)
    return {
        "mesh()": lambda s: s.mesh().faces,
        "mesh(manifold=False)": lambda s: s.mesh(manifold=False).faces,
        "mesh(mode='general')": lambda s: s.mesh(mode="general").faces,
        "area": lambda s: s.area,
        "volume": lambda s: s.volume,
        "components": lambda s: s.components,
        "n_solid_components": lambda s: s.n_solid_components,
        "betti": lambda s: s.betti,
        "contains (1e5 queries)": lambda s: s.contains(queries),
        "optimal_alpha": lambda s: spec.optimal_alpha(),
        "curve n_components x100": lambda s: spec.n_components(alphas),
        "curve betti x100": lambda s: spec.betti(alphas),
    }


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=float, default=1e5)
    ap.add_argument("--kind", default="cube")
    ap.add_argument("--backend", default="cgal")
    ap.add_argument("--repeat", type=int, default=2)
    args = ap.parse_args()
    n = int(args.n)
    pts = cloud(args.kind, n, 0)
    alpha = 3.0 * n ** (-1 / 3)
    rng = np.random.default_rng(1)
    queries = rng.uniform(pts.min(axis=0), pts.max(axis=0), (100_000, 3))
    print(f"load at start: {os.getloadavg()}")
    specs, build = {}, {}
    for label, wide in (("int32", False), ("int64", True)):
        with wide_indices(wide):
            t = time.perf_counter()
            specs[label] = AlphaSpectrum(pts, backend=args.backend)
            build[label] = time.perf_counter() - t
        assert specs[label].tetrahedra.vertices.dtype == np.dtype(label)
    best: dict[str, dict[str, float]] = {"int32": {}, "int64": {}}
    values: dict[str, dict[str, object]] = {"int32": {}, "int64": {}}
    names = list(calls(specs["int32"], alpha, queries))
    for _ in range(args.repeat):
        for name in names:
            for label in ("int32", "int64"):
                spec = specs[label]
                spec.__dict__.pop("_measure_cache", None)
                spec.__dict__.pop("_query_cache", None)
                fn = calls(spec, alpha, queries)[name]
                shape = spec.at(alpha)
                t = time.perf_counter()
                v = fn(shape)
                dt = time.perf_counter() - t
                best[label][name] = min(dt, best[label].get(name, np.inf))
                values[label][name] = v
    print(f"\n{args.kind}, n = {n:,}, alpha = {alpha:.4g}, backend {args.backend}, "
          f"best of {args.repeat}; load at end: {os.getloadavg()}\n")
    print("| call | int32 s | int64 s | int32 / int64 | same values |")
    print("|---|---:|---:|---:|---|")
    print(f"| spectrum (one build each) | {build['int32']:.3f} | {build['int64']:.3f} | "
          f"{build['int32'] / build['int64']:.2f} | |")
    for name in names:
        a, b = best["int32"][name], best["int64"][name]
        same = all(np.array_equal(np.asarray(x), np.asarray(y)) for x, y in
                   zip(np.atleast_1d(values["int32"][name]), np.atleast_1d(values["int64"][name]),
                       strict=True)) if not isinstance(values["int32"][name], tuple) else \
            values["int32"][name] == values["int64"][name]
        print(f"| {name} | {a:.3f} | {b:.3f} | {a / b:.2f} | {same} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
