"""Benchmark of the tiled spectrum (issue 15); ratios measured in one run.

    python benchmarks/bench_tiled.py [--n 1000000 10000000] [--n-mono 1000000]
                                     [--mono-repeat 3] [--workers 2] [--memory-limit 2GB]
                                     [--tile-points P] [--baseline DIR] [--json out.json]

1. Monolithic ``AlphaSpectrum(backend="cgal").at(alpha).volume`` on ``--n-mono`` uniform
   points: the best of ``--mono-repeat`` runs, points/s (its TBB table passes use both
   cores).
2. For every ``--n``: ``AlphaSpectrum`` refused by the memory check (or not), when n > n-mono;
   then ``TiledAlphaSpectrum(...).at(alpha).volume`` on a fresh LocalCluster of ``--workers``
   single-threaded workers with ``--memory-limit`` each (started before the clock): wall time
   including the partition pass, points/s and its ratio to (1), the peak resident set (VmHWM)
   of every worker process, per-tile size, time (kernel and the rest) and peak.
   ``--baseline DIR``: the same tiled run (for n <= n-mono), in a child process importing the
   package from the checkout DIR (e.g. an export of the previous commit), right after, for a
   before/after ratio in the same run.
3. Halo overhead (halo points / core points) against alpha_max / tile edge (partition only).

``--sweep [SIZES]``: instead, per-tile build time, ``at(alpha)`` time, peak memory and disk
against the tile size, one tile at a time in a fresh process.

Uniform points in the unit cube; alpha = alpha_max = 3 mean spacings, 3 n^(-1/3). The machine
load (``os.getloadavg``) is recorded before and after every step. Prints Markdown tables.
"""

from __future__ import annotations

import argparse
import gc
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
import warnings
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def _root() -> Path:
    for i, arg in enumerate(sys.argv):
        if arg == "--root" and i + 1 < len(sys.argv):
            return Path(sys.argv[i + 1]).resolve()
    return ROOT


def _use_root(root: str, own: str) -> str:
    """Import the package from ``root``: first on the path, and, for another checkout than
    ``own`` (``--baseline``), without an editable install's finder, which would import the
    installed tree whatever the path says. Run in this process and in every Dask worker
    (whose command line has no ``--root``); returns where the package will come from."""
    if root not in sys.path:
        sys.path.insert(0, root)
    if Path(root) != Path(own):
        sys.meta_path[:] = [f for f in sys.meta_path
                            if not type(f).__module__.startswith("_editable")]
    import importlib.util

    spec = importlib.util.find_spec("alphashape3d_plugins")
    return str(spec.origin) if spec is not None else "?"


_use_root(str(_root()), str(ROOT))

from alphashape3d_plugins import AlphaSpectrum  # noqa: E402


def load() -> float:
    return round(os.getloadavg()[0], 2)


def _rss_peak_mb() -> float:
    import resource

    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def uniform(n: int, seed: int) -> np.ndarray:
    return np.random.default_rng(seed).random((n, 3))


def spacing_alpha(n: int) -> float:
    return 3.0 * n ** (-1 / 3)


def mono(n: int, seed: int, repeat: int = 1) -> dict[str, Any]:
    """The best of ``repeat`` runs (the strictest reference for the tiled ratio)."""
    pts = uniform(n, seed)
    alpha = spacing_alpha(n)
    l0 = load()
    times = []
    for _ in range(max(1, repeat)):
        t0 = time.perf_counter()
        spec = AlphaSpectrum(pts, backend="cgal")
        vol = spec.at(alpha).volume
        times.append(time.perf_counter() - t0)
        del spec
        gc.collect()
    dt = min(times)
    return {"n": n, "alpha": alpha, "seconds": dt, "all_seconds": times,
            "points_per_s": n / dt, "volume": vol, "peak_rss_mb": _rss_peak_mb(),
            "load": [l0, load()]}


def refused(n: int, seed: int) -> str:
    pts = uniform(n, seed)
    try:
        AlphaSpectrum(pts, backend="cgal")
    except MemoryError as exc:
        return f"refused: {type(exc).__name__}: {str(exc)[:160]}"
    return "NOT refused"


def _worker_peak() -> float:
    from alphashape3d_plugins.tiled.worker import _peak_mb

    return _peak_mb()


def tiled(n: int, seed: int, workers: int, memory_limit: str,
          tile_points: int | None) -> dict[str, Any]:
    import distributed

    from alphashape3d_plugins.tiled import TiledAlphaSpectrum

    pts = uniform(n, seed)
    alpha = spacing_alpha(n)
    cluster = distributed.LocalCluster(n_workers=workers, threads_per_worker=1,
                                       memory_limit=memory_limit, dashboard_address=":0")
    client = distributed.Client(cluster)
    where = set(client.run(_use_root, str(_root()), str(ROOT)).values())
    if where != {str(_root() / "alphashape3d_plugins" / "__init__.py")}:
        raise RuntimeError(f"the workers would import the package from {where}, not {_root()}")
    work = Path(tempfile.mkdtemp(prefix="bench-tiled-"))
    try:
        l0 = load()
        t0 = time.perf_counter()
        stamps: dict[str, float] = {}

        def progress(stage: str, done: int, total: int) -> None:
            if done >= total:
                stamps[stage] = time.perf_counter() - t0

        kw: dict[str, Any] = {}
        if tile_points:
            kw["tile_points"] = tile_points
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            ts = TiledAlphaSpectrum(pts, alpha, client=client, workdir=work, progress=progress,
                                    **kw)
        t_build = time.perf_counter() - t0
        s = ts.at(alpha)
        vol = s.volume
        dt = time.perf_counter() - t0
        l1 = load()
        disk = sum(f.stat().st_size for f in work.rglob("*") if f.is_file())
        peaks = client.run(_worker_peak)
        summ = list(ts.tile_summaries.values())
        res: dict[str, Any] = {
            "n": n, "alpha": alpha, "tiles": list(ts.grid.shape), "n_tiles": ts.n_tiles,
            "seconds": dt, "build_seconds": t_build,
            "partition_seconds": stamps.get("partition"), "points_per_s": n / dt,
            "volume": vol, "halo_overhead": ts.halo_overhead, "disk_bytes": disk,
            "worker_peak_mb": sorted(float(v) for v in peaks.values()), "load": [l0, l1],
            "tile_rows": []}
        for t in summ:
            stages = t.get("stage_seconds", {})
            res["tile_rows"].append([t["points"], t["core_points"], t["seconds"],
                                     stages.get("kernel", float("nan")), t["peak_rss_mb"]])
        ts.close()
        return res
    finally:
        client.close()
        cluster.close()
        shutil.rmtree(work, ignore_errors=True)


def halo_table(n: int, seed: int, tiles: int) -> list[list[float]]:
    from alphashape3d_plugins.tiled.partition import choose_grid, halo_width, open_source, partition

    pts = uniform(n, seed)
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
        interior = counts.reshape(tiles, tiles, tiles)[1:-1, 1:-1, 1:-1]
        core = n / tiles**3
        rows.append([ratio, float(counts.sum() / n - 1.0),
                     float(interior.mean() / core - 1.0) if interior.size else float("nan"),
                     (1 + 4 * ratio) ** 3 - 1])
    return rows


def _one_tile(args: tuple[str, dict[str, Any], float]) -> dict[str, Any]:
    """A fresh process: build tile 0 and classify it at alpha (the sweep's unit of work)."""
    from alphashape3d_plugins.tiled import worker

    work, grid, alpha = args
    t0 = time.perf_counter()
    res = worker.build_tile(work, 0, grid, alpha)
    t1 = time.perf_counter()
    worker.shape_tile(work, 0, alpha, "sweep")
    res["shape_seconds"] = time.perf_counter() - t1
    res["build_seconds"] = t1 - t0
    res["peak_after_shape_mb"] = worker._peak_mb()
    return res


def sweep(sizes: list[int]) -> list[dict[str, Any]]:
    """Per-tile time and memory against tile size: one tile of ``size`` uniform points
    (no halo: a 1x1x1 grid), built and classified in a fresh spawned process."""
    import multiprocessing as mp

    from alphashape3d_plugins.tiled.partition import choose_grid, halo_width, open_source, partition

    rows = []
    ctx = mp.get_context("spawn")
    for size in sizes:
        pts = uniform(size, 5)
        alpha = spacing_alpha(size)
        work = Path(tempfile.mkdtemp(prefix="bench-sweep-"))
        try:
            src = open_source(pts)
            lo, hi = pts.min(axis=0), pts.max(axis=0)
            grid = choose_grid(lo, hi, size, halo_width(alpha, lo, hi), tiles=(1, 1, 1),
                               tile_points=None)
            partition(src, grid, work)
            l0 = load()
            with ctx.Pool(1) as pool:
                res = pool.map(_one_tile, [(str(work), grid.to_dict(), alpha)])[0]
            disk = sum(f.stat().st_size for f in (work / "tiles").rglob("*") if f.is_file())
            rows.append({"points": size, "build_seconds": res["build_seconds"],
                         "stages": res["stage_seconds"], "shape_seconds": res["shape_seconds"],
                         "peak_mb": res["peak_after_shape_mb"], "tile_bytes": disk,
                         "load": [l0, load()]})
            r = rows[-1]
            print(f"| {size} | {r['build_seconds']:.2f} | {r['stages']['kernel']:.2f} | "
                  f"{r['shape_seconds']:.2f} | {r['peak_mb']:.0f} | "
                  f"{disk / size:.0f} | {r['load'][0]}-{r['load'][1]} |", flush=True)
        finally:
            shutil.rmtree(work, ignore_errors=True)
    return rows


def print_tiled(t: dict[str, Any], mono_pps: float, label: str = "tiled") -> None:
    ratio = t["points_per_s"] / mono_pps
    print(f"{label} n={t['n']}: {t['seconds']:.1f} s (partition {t['partition_seconds']:.1f} s,"
          f" build {t['build_seconds']:.1f} s), {t['points_per_s']:.0f} points/s = "
          f"{ratio:.2f} x monolithic; tiles {t['tiles']}; halo overhead "
          f"{t['halo_overhead']:.2f}; worker peaks (MB) "
          f"{[round(v) for v in t['worker_peak_mb']]}; disk {t['disk_bytes'] / 1e9:.2f} GB; "
          f"load {t['load']}", flush=True)
    rows = np.array(t["tile_rows"])
    order = np.argsort(rows[:, 0])
    print("\n| tile points (halo incl.) | core points | seconds | kernel s | peak MB |\n"
          "|---|---|---|---|---|")
    for q in np.unique(np.linspace(0, len(order) - 1, 6).astype(int)):
        p, c, s, kern, m = rows[order[q]]
        print(f"| {int(p)} | {int(c)} | {s:.2f} | {kern:.2f} | {m:.0f} |")
    print(flush=True)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=float, nargs="+", default=[1e6, 1e7])
    ap.add_argument("--n-mono", type=float, default=1e6)
    ap.add_argument("--mono-repeat", type=int, default=3,
                    help="monolithic runs; the best is the reference")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--memory-limit", default="2GB")
    ap.add_argument("--tile-points", type=int, default=None)
    ap.add_argument("--baseline", help="checkout to compare with (before/after in one run)")
    ap.add_argument("--baseline-tile-points", type=int, default=None)
    ap.add_argument("--root", help=argparse.SUPPRESS)
    ap.add_argument("--only-tiled", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--no-halo", action="store_true")
    ap.add_argument("--sweep", type=float, nargs="*", default=None,
                    help="only the per-tile sweep over these tile sizes")
    ap.add_argument("--json")
    a = ap.parse_args()
    if a.only_tiled:  # child of --baseline
        res = tiled(int(a.n[0]), 1, a.workers, a.memory_limit, a.tile_points)
        Path(a.json).write_text(json.dumps(res, default=float))
        return
    out: dict[str, Any] = {"cpus": os.cpu_count(), "load_before": os.getloadavg(), "runs": []}
    if a.sweep is not None:
        print("| tile points | build s | kernel s | at(alpha) s | peak MB | disk B/point | load |"
              "\n|---|---|---|---|---|---|---|", flush=True)
        out["sweep"] = sweep([int(x) for x in a.sweep or (5e4, 1e5, 2e5, 4e5, 8e5)])
        if a.json:
            Path(a.json).write_text(json.dumps(out, indent=2, default=float))
        return
    m = out["mono"] = mono(int(a.n_mono), 0, a.mono_repeat)
    print(f"monolithic n={m['n']}: {m['seconds']:.2f} s (best of "
          f"{', '.join(f'{x:.2f}' for x in m['all_seconds'])}), {m['points_per_s']:.0f} points/s, "
          f"peak {m['peak_rss_mb']:.0f} MB, load {m['load']}", flush=True)
    for n in (int(x) for x in a.n):
        run: dict[str, Any] = {"n": n}
        if n > a.n_mono:
            run["refused"] = refused(n, 1)
            print(f"AlphaSpectrum n={n}: {run['refused']}", flush=True)
            gc.collect()
        run["tiled"] = t = tiled(n, 1, a.workers, a.memory_limit, a.tile_points)
        run["ratio"] = t["points_per_s"] / m["points_per_s"]
        print_tiled(t, m["points_per_s"])
        if a.baseline and n <= a.n_mono:
            tmp = Path(tempfile.mkstemp(suffix=".json")[1])
            cmd = [sys.executable, str(Path(__file__).resolve()), "--only-tiled", "--root",
                   a.baseline, "--n", str(n), "--workers", str(a.workers), "--memory-limit",
                   a.memory_limit, "--json", str(tmp)]
            if a.baseline_tile_points:
                cmd += ["--tile-points", str(a.baseline_tile_points)]
            subprocess.run(cmd, check=True)
            run["baseline"] = b = json.loads(tmp.read_text())
            tmp.unlink()
            print_tiled(b, m["points_per_s"], label=f"baseline {a.baseline}")
            print(f"after / before throughput: {t['points_per_s'] / b['points_per_s']:.2f}\n",
                  flush=True)
        out["runs"].append(run)
    if not a.no_halo:
        out["halo"] = halo_table(1_000_000, 2, 4)
        print("| alpha_max / tile edge | halo / core, all tiles | interior tiles | "
              "box estimate (1+4r)^3-1 |\n|---|---|---|---|")
        for r, h, hi, est in out["halo"]:
            print(f"| {r:g} | {h:.3f} | {hi:.3f} | {est:.3f} |")
    out["load_after"] = os.getloadavg()
    if a.json:
        Path(a.json).write_text(json.dumps(out, indent=2, default=float))


if __name__ == "__main__":
    main()
