"""Profile one tile's work (build_tile, shape_tile) directly, without Dask.

    python benchmarks/profile_tiled.py [--n 2000000] [--tiles 3] [--tile 13]

Uniform points in the unit cube, alpha = alpha_max = 3 n^(-1/3); partitions into tiles^3
tiles, then runs the worker functions of one tile (the central one by default) under cProfile
and prints the top entries by cumulative and by internal time.
"""

from __future__ import annotations

import argparse
import cProfile
import pstats
import shutil
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from alphashape3d_plugins.tiled import worker  # noqa: E402
from alphashape3d_plugins.tiled.partition import (  # noqa: E402
    bounds,
    choose_grid,
    halo_width,
    open_source,
    partition,
)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=2_000_000)
    ap.add_argument("--tiles", type=int, default=3)
    ap.add_argument("--tile", type=int, default=None)
    ap.add_argument("--top", type=int, default=25)
    a = ap.parse_args()
    pts = np.random.default_rng(0).random((a.n, 3))
    alpha = 3.0 * a.n ** (-1 / 3)
    work = Path(tempfile.mkdtemp(prefix="profile-tiled-"))
    try:
        src = open_source(pts)
        lo, hi = bounds(src)
        grid = choose_grid(lo, hi, a.n, halo_width(alpha, lo, hi), tiles=(a.tiles,) * 3,
                           tile_points=None)
        t0 = time.perf_counter()
        counts = partition(src, grid, work)
        print(f"partition: {time.perf_counter() - t0:.2f} s, {a.n} points")
        k = a.tile if a.tile is not None else grid.n_tiles // 2
        print(f"tile {k}: {counts[k]} points (halo included)")
        for name, fn, args in (
                ("build_tile", worker.build_tile, (str(work), k, grid.to_dict(), alpha)),
                ("shape_tile", worker.shape_tile, (str(work), k, alpha, "0"))):
            prof = cProfile.Profile()
            t0 = time.perf_counter()
            res = prof.runcall(fn, *args)
            print(f"\n## {name}: {time.perf_counter() - t0:.2f} s")
            print({key: v for key, v in res.items() if key != "links"})
            st = pstats.Stats(prof)
            st.sort_stats("tottime").print_stats(a.top)
    finally:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
