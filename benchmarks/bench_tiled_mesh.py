"""Time of the tiled manifold mesh, ``TiledAlphaSpectrum(...).at(alpha).mesh()``.

    python benchmarks/bench_tiled_mesh.py [--n 200000] [--spacings 1.5] [--tiles 2 2 1]
                                          [--workers 2]

Uniform points in the unit cube, alpha = alpha_max = ``--spacings`` mean spacings; one
LocalCluster of ``--workers`` single-threaded workers (started before the clock). After
``at(alpha).volume``: ``mesh(manifold=False)``, then ``mesh()`` (the repair, with the empty
wedges walked in the tiles), then ``mesh()`` at a second alpha just below. For a before/after
ratio run it with two checkouts' interpreters one after the other, alternating (the machine's
load, printed, moves the seconds more than the code does). Prints one line per run.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--n", type=float, default=2e5)
    ap.add_argument("--spacings", type=float, default=1.5)
    ap.add_argument("--tiles", type=int, nargs=3, default=(2, 2, 1))
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args()
    import distributed

    import alphashape3d_plugins
    from alphashape3d_plugins.mesh import half_edges
    from alphashape3d_plugins.tiled import TiledAlphaSpectrum

    n = int(args.n)
    pts = np.random.default_rng(0).random((n, 3))
    alpha = args.spacings * n ** (-1 / 3)
    cluster = distributed.LocalCluster(n_workers=args.workers, threads_per_worker=1,
                                       processes=True, dashboard_address=":0",
                                       memory_limit="2GB")
    client = distributed.Client(cluster)
    try:
        with TiledAlphaSpectrum(pts, alpha, tiles=tuple(args.tiles), client=client) as ts:
            s = ts.at(alpha)
            s.volume  # noqa: B018 - the shape first
            t0 = time.perf_counter()
            flat = s.mesh(manifold=False)
            t1 = time.perf_counter()
            m = s.mesh()
            t2 = time.perf_counter()
            s2 = ts.at(alpha * 0.999)
            s2.volume  # noqa: B018
            t3 = time.perf_counter()
            s2.mesh()
            t4 = time.perf_counter()
        f = flat.vertex_ids[flat.faces]
        count = half_edges(f, n)[2]
        print(f"{os.path.dirname(alphashape3d_plugins.__file__)}: n={n} alpha={alpha:.4g} "
              f"faces={m.n_faces} crowded edges={int((count > 2).sum())} "
              f"mesh(manifold=False) {t1 - t0:.2f} s, mesh() {t2 - t1:.2f} s, "
              f"second alpha mesh() {t4 - t3:.2f} s; vertices {flat.n_vertices} -> "
              f"{m.n_vertices}, manifold {m.is_manifold}; load {os.getloadavg()[0]:.1f}",
              flush=True)
    finally:
        client.close()
        cluster.close()


if __name__ == "__main__":
    main()
