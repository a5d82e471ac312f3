"""Membership benchmark: ``contains`` on many queries against the spectrum, in one run.

For each size n of uniform points in a cube: ``AlphaSpectrum(points, backend=...)`` and then
``shape.contains`` on ``--queries`` uniform queries in the points' bounding box, at alpha about
three mean spacings, with the kernel's walk and with the numpy walk (the scipy backend's path).

    python benchmarks/bench_query.py --n 1e5 --queries 1e6 --backend cgal
    python benchmarks/bench_query.py --n 1e5 1e6 --queries 1e6 --json out.json

Targets (issue 14), as ratios measured in the same run:
- kernel: 1e6 queries <= 0.5x the spectrum of 1e5 points, <= 0.1x the spectrum of 1e6 points;
- numpy (scipy backend, no kernel): <= 2x the scipy backend's own spectrum.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from alphashape3d_plugins import AlphaSpectrum, query  # noqa: E402


def run(n: int, m: int, backend: str, methods: list[str], seed: int = 0) -> dict:
    rng = np.random.default_rng(seed)
    points = rng.random((n, 3))
    queries = rng.random((m, 3))
    alpha = 3.0 * n ** (-1.0 / 3.0)
    t0 = time.perf_counter()
    spec = AlphaSpectrum(points, backend=backend)
    t_spec = time.perf_counter() - t0
    shape = spec.at(alpha)
    shape.tetrahedra.state  # noqa: B018 - classification, cached, not part of contains
    row = {"n": n, "queries": m, "backend": backend, "alpha": alpha, "spectrum_s": t_spec}
    answers = {}
    for method in methods:
        query.contains(shape, queries[:1000], method=method)  # build any cache once
        t0 = time.perf_counter()
        answers[method] = query.contains(shape, queries, method=method)
        row[f"contains_{method}_s"] = time.perf_counter() - t0
        row[f"contains_{method}_ratio"] = row[f"contains_{method}_s"] / t_spec
    if len(answers) == 2:
        row["agree"] = bool((answers["kernel"] == answers["numpy"]).all())
    row["inside_fraction"] = float(next(iter(answers.values())).mean())
    return row


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=float, nargs="+", default=[1e5])
    ap.add_argument("--queries", type=float, default=1e6)
    ap.add_argument("--backend", choices=["cgal", "scipy"], default="cgal")
    ap.add_argument("--methods", nargs="+", default=None,
                    help="kernel and/or numpy (default: both when the kernel is built)")
    ap.add_argument("--json", type=Path)
    args = ap.parse_args()
    methods = args.methods or (["kernel", "numpy"] if query._has_kernel() else ["numpy"])
    rows = [run(int(n), int(args.queries), args.backend, methods) for n in args.n]
    cols = ["n", "queries", "backend", "spectrum_s"] + [
        f"contains_{m}_{k}" for m in methods for k in ("s", "ratio")]
    print("| " + " | ".join(cols) + " |")
    print("|" + "---|" * len(cols))
    for r in rows:
        print("| " + " | ".join(f"{r[c]:.3g}" if isinstance(r[c], float) else str(r[c])
                                for c in cols) + " |")
    if args.json:
        args.json.write_text(json.dumps(rows, indent=1))


if __name__ == "__main__":
    main()
