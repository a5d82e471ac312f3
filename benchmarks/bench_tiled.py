"""Benchmark of the tiled spectrum (issue 15); ratios measured in one run.

    python benchmarks/bench_tiled.py [--n 10000000] [--n-mono 1000000] [--workers 2]
                                     [--tile-points 300000] [--json out.json]

1. Monolithic ``AlphaSpectrum(backend="cgal")`` on ``--n-mono`` uniform points: time, points/s.
2. ``AlphaSpectrum`` on ``--n`` points: refused by the memory check (or not).
3. ``TiledAlphaSpectrum`` on ``--n`` points on a LocalCluster of ``--workers`` workers (2 GB
   memory limit each): wall time including the partition pass, points/s, its ratio to (1),
   peak resident memory of every worker, per-tile time and memory against tile size.
4. Halo overhead (halo points / core points) against alpha_max / tile edge (partition only).
5. A projection of the wall time on 16, 64 and 256 workers from the measured per-tile work
   (a projection, not a measurement).

alpha: 2.5 x the mean spacing n^(-1/3) of the uniform unit cube (a solid shape), alpha_max =
alpha. Prints Markdown tables (docs/scale.md has those of the last run).
"""

from __future__ import annotations

import argparse
import gc
import json
import os
import shutil
import sys
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from alphashape3d_plugins import AlphaSpectrum  # noqa: E402


def _rss_peak_mb() -> float:
    import resource

    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def mono(n: int, seed: int) -> dict:
    pts = np.random.default_rng(seed).random((n, 3))
    alpha = 2.5 * n ** (-1 / 3)
    t0 = time.perf_counter()
    spec = AlphaSpectrum(pts, backend="cgal")
    vol = spec.at(alpha).volume
    dt = time.perf_counter() - t0
    out = {"n": n, "alpha": alpha, "seconds": dt, "points_per_s": n / dt, "volume": vol,
           "peak_rss_mb": _rss_peak_mb()}
    del spec
    gc.collect()
    return out


def refused(n: int, seed: int) -> str:
    pts = np.random.default_rng(seed).random((n, 3))
    try:
        AlphaSpectrum(pts, backend="cgal")
    except MemoryError as exc:
        return f"refused: {type(exc).__name__}: {str(exc)[:160]}"
    return "NOT refused"


def tiled(n: int, seed: int, workers: int, tile_points: int) -> dict:
    import distributed

    from alphashape3d_plugins.tiled import TiledAlphaSpectrum

    pts = np.random.default_rng(seed).random((n, 3))
    alpha = 2.5 * n ** (-1 / 3)
    cluster = distributed.LocalCluster(n_workers=workers, threads_per_worker=1,
                                       memory_limit="2GB", dashboard_address=":0")
    client = distributed.Client(cluster)
    work = Path(tempfile.mkdtemp(prefix="bench-tiled-"))
    try:
        t0 = time.perf_counter()
        stamps: dict[str, float] = {}

        def progress(stage: str, done: int, total: int) -> None:
            if done >= total:
                stamps[stage] = time.perf_counter() - t0

        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            ts = TiledAlphaSpectrum(pts, alpha, tile_points=tile_points, client=client,
                                    workdir=work, progress=progress)
        t_build = time.perf_counter() - t0
        s = ts.at(alpha)
        vol = s.volume
        dt = time.perf_counter() - t0
        disk = sum(f.stat().st_size for f in work.rglob("*") if f.is_file())
        summ = list(ts.tile_summaries.values())
        res = {"n": n, "alpha": alpha, "tiles": list(ts.grid.shape), "n_tiles": ts.n_tiles,
               "seconds": dt, "build_seconds": t_build, "partition_seconds":
               stamps.get("partition"), "points_per_s": n / dt, "volume": vol,
               "halo_overhead": ts.halo_overhead, "disk_bytes": disk,
               "worker_peak_mb": {}, "tile_rows": []}
        for t in summ:
            res["worker_peak_mb"][str(t["worker_pid"])] = max(
                res["worker_peak_mb"].get(str(t["worker_pid"]), 0.0), t["peak_rss_mb"])
            res["tile_rows"].append([t["points"], t["seconds"], t["peak_rss_mb"]])
        ts.close()
        return res
    finally:
        client.close()
        cluster.close()
        shutil.rmtree(work, ignore_errors=True)


def halo_table(n: int, seed: int, tiles: int) -> list[list[float]]:
    from alphashape3d_plugins.tiled.partition import choose_grid, halo_width, open_source, partition

    pts = np.random.default_rng(seed).random((n, 3))
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    rows = []
    edge = float((hi - lo).max()) / tiles
    for ratio in (0.01, 0.02, 0.05, 0.1, 0.2):
        am = ratio * edge
        grid = choose_grid(lo, hi, n, halo_width(am, lo, hi), tiles=(tiles,) * 3,
                           tile_points=None)
        work = Path(tempfile.mkdtemp(prefix="bench-halo-"))
        try:
            counts = partition(open_source(pts), grid, work)
        finally:
            shutil.rmtree(work, ignore_errors=True)
        rows.append([ratio, float(counts.sum() / n - 1.0), (1 + 4 * ratio) ** 3 - 1])
    return rows


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=10_000_000)
    ap.add_argument("--n-mono", type=int, default=1_000_000)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--tile-points", type=int, default=300_000)
    ap.add_argument("--no-refusal", action="store_true",
                    help="skip step 2 (at small --n it builds the whole spectrum)")
    ap.add_argument("--json")
    a = ap.parse_args()
    out: dict = {"cpus": os.cpu_count(), "load_before": os.getloadavg()}
    out["mono"] = mono(a.n_mono, 0)
    print(f"monolithic n={a.n_mono}: {out['mono']['seconds']:.1f} s, "
          f"{out['mono']['points_per_s']:.0f} points/s, peak {out['mono']['peak_rss_mb']:.0f} MB",
          flush=True)
    out["refused"] = "skipped" if a.no_refusal else refused(a.n, 1)
    print(f"AlphaSpectrum n={a.n}: {out['refused']}", flush=True)
    gc.collect()
    out["tiled"] = t = tiled(a.n, 1, a.workers, a.tile_points)
    ratio = t["points_per_s"] / out["mono"]["points_per_s"]
    out["ratio"] = ratio
    print(f"tiled n={a.n}: {t['seconds']:.1f} s (partition {t['partition_seconds']:.1f} s), "
          f"{t['points_per_s']:.0f} points/s = {ratio:.2f} x monolithic; tiles {t['tiles']}; "
          f"halo overhead {t['halo_overhead']:.2f}; worker peaks (MB) "
          f"{sorted(round(v) for v in t['worker_peak_mb'].values())}; disk "
          f"{t['disk_bytes'] / 1e9:.2f} GB", flush=True)
    rows = np.array(t["tile_rows"])
    order = np.argsort(rows[:, 0])
    print("\n| tile points (halo incl.) | seconds | peak MB |\n|---|---|---|")
    for q in np.unique(np.linspace(0, len(order) - 1, 6).astype(int)):
        p, s, m = rows[order[q]]
        print(f"| {int(p)} | {s:.2f} | {m:.0f} |")
    out["halo"] = halo_table(1_000_000, 2, 4)
    print("\n| alpha_max / tile edge | halo points / core points | box estimate (1+4r)^3-1 |"
          "\n|---|---|---|")
    for r, h, est in out["halo"]:
        print(f"| {r:g} | {h:.3f} | {est:.3f} |")
    work = rows[:, 1].sum()
    part = t["partition_seconds"] or 0.0
    print("\n| workers | projected wall time (s) for n = "
          f"{a.n:.0e} |\n|---|---|")
    out["projection"] = {}
    for w in (16, 64, 256):
        wall = part + work / w + rows[:, 1].max()
        out["projection"][w] = wall
        print(f"| {w} | {wall:.1f} |")
    out["load_after"] = os.getloadavg()
    if a.json:
        Path(a.json).write_text(json.dumps(out, indent=2, default=float))


if __name__ == "__main__":
    main()
