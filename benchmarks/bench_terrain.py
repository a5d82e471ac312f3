"""End-to-end out-of-core run on a synthetic airborne-LiDAR-like terrain, written as LAZ.

    python benchmarks/bench_terrain.py --n 1e8 [--files 10] [--workers 2]
        [--memory-limit 2GB] [--density 10] [--spacings 3] [--dir DIR] [--ply] [--json out]

1. Generation, block by block (never the whole cloud in memory): a 2.5D height field
   (a few smooth hills and valleys, amplitude ~30 m over a square of side sqrt(n / density)
   metres, ``--density`` points per m^2) plus 5 cm Gaussian noise; points uniform in x, y;
   written as ``--files`` LAZ files of square blocks (laspy, point format 6, millimetre
   scale: coordinates are quantized, so duplicates occur as in real data).
2. ``TiledAlphaSpectrum(files, alpha_max)`` on a LocalCluster of ``--workers`` workers
   (``--memory-limit`` each): partition pass (laspy's chunked reader), tile builds, then
   ``at(alpha)``: volume, area, components; ``--ply``: ``write_ply`` streamed.
   alpha = alpha_max = ``--spacings`` x the mean 2D spacing 1 / sqrt(density).
3. Reports wall time per stage, points/s, the peak resident set of every worker process
   (VmHWM), the client's peak, disk used (LAZ input, work directory at its largest, PLY),
   and the machine load before and after every stage. A thread samples the work directory's
   size and the disk's free space every ``--sample`` seconds (the peak is reported) and stops
   the run (KeyboardInterrupt) if the disk's free space falls below ``--min-free`` GB.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import shutil
import sys
import threading
import time
import warnings
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))


def load() -> float:
    return round(os.getloadavg()[0], 2)


def height(x: np.ndarray, y: np.ndarray, side: float) -> np.ndarray:
    """A smooth terrain: a few hills and valleys of wavelengths side/2 .. side/40."""
    u, v = x / side, y / side
    z = 30.0 * np.sin(2 * np.pi * (1.3 * u + 0.2)) * np.cos(2 * np.pi * (0.9 * v - 0.1))
    z += 8.0 * np.sin(2 * np.pi * (7.1 * u + 3.3 * v)) + 3.0 * np.cos(2 * np.pi * 19.7 * v)
    z += 1.0 * np.sin(2 * np.pi * (41.0 * u - 37.0 * v))
    return z


def generate(n: int, files: int, density: float, folder: Path, seed: int = 0) -> list[Path]:
    import laspy

    side = float(np.sqrt(n / density))
    per_axis = int(np.ceil(np.sqrt(files)))
    blocks = [(i, j) for i in range(per_axis) for j in range(per_axis)][:files]
    rng = np.random.default_rng(seed)
    paths = []
    base, extra = divmod(n, len(blocks))
    w = side / per_axis
    for b, (i, j) in enumerate(blocks):
        m = base + (b < extra)
        header = laspy.LasHeader(point_format=6, version="1.4")
        header.scales = np.array([0.001, 0.001, 0.001])
        header.offsets = np.array([500_000.0, 4_000_000.0, 0.0])
        path = folder / f"terrain_{b:03d}.laz"
        with laspy.open(path, mode="w", header=header) as wr:
            for s in range(0, m, 2_000_000):
                k = min(2_000_000, m - s)
                x = (i + rng.random(k)) * w
                y = (j + rng.random(k)) * w
                z = height(x, y, side) + rng.normal(0.0, 0.05, k)
                rec = laspy.ScaleAwarePointRecord.zeros(k, header=header)
                rec.x = x + 500_000.0
                rec.y = y + 4_000_000.0
                rec.z = z
                wr.write_points(rec)
        paths.append(path)
    return paths


def _worker_peak() -> float:
    from alphashape3d_plugins.tiled.worker import _peak_mb

    return _peak_mb()


def du(path: Path) -> int:
    return sum(f.stat().st_size for f in path.rglob("*") if f.is_file()) if path.exists() else 0


class DiskWatch:
    """Samples the work directory's size and the disk's free space in a thread; interrupts
    the main thread when the free space falls below ``min_free`` bytes."""

    def __init__(self, work: Path, every: float, min_free: float) -> None:
        self.work, self.every, self.min_free = work, every, min_free
        self.peak_work = 0
        self.min_free_seen = float("inf")
        self.samples: list[tuple[float, int, int, float]] = []
        self.stopped_for_disk = False
        self._stop = threading.Event()
        self._t0 = time.perf_counter()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def _run(self) -> None:
        import _thread

        while not self._stop.wait(self.every):
            try:
                w = du(self.work)
            except OSError:  # files removed while listed
                continue
            free = shutil.disk_usage(self.work.parent).free
            self.peak_work = max(self.peak_work, w)
            self.min_free_seen = min(self.min_free_seen, free)
            self.samples.append((round(time.perf_counter() - self._t0, 1), w, free, load()))
            if free < self.min_free:
                print(f"disk free {free / 1e9:.1f} GB < {self.min_free / 1e9:.1f} GB: "
                      "stopping the run", flush=True)
                self.stopped_for_disk = True
                _thread.interrupt_main()
                return

    def stop(self) -> None:
        self._stop.set()
        self._thread.join()


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=float, default=1e8)
    ap.add_argument("--files", type=int, default=10)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--memory-limit", default="2GB")
    ap.add_argument("--density", type=float, default=10.0)
    ap.add_argument("--spacings", type=float, default=3.0)
    ap.add_argument("--dir", default=None)
    ap.add_argument("--ply", action="store_true")
    ap.add_argument("--keep-input", action="store_true")
    ap.add_argument("--json")
    ap.add_argument("--sample", type=float, default=10.0)
    ap.add_argument("--min-free", type=float, default=5.0)
    a = ap.parse_args()
    import distributed

    from alphashape3d_plugins.tiled import TiledAlphaSpectrum

    n = int(a.n)
    folder = Path(a.dir or f"/tmp/terrain-{n:.0e}")
    folder.mkdir(parents=True, exist_ok=True)
    out: dict[str, Any] = {"n": n, "files": a.files, "workers": a.workers,
                           "memory_limit": a.memory_limit, "density": a.density}

    def stage(name: str, t0: float, l0: float, **more: Any) -> None:
        out[name] = {"seconds": time.perf_counter() - t0, "load": [l0, load()], **more}
        print(name, json.dumps(out[name], default=float), flush=True)
        if a.json:
            Path(a.json).write_text(json.dumps(out, indent=2, default=float))

    lazdir = folder / "laz"
    lazdir.mkdir(exist_ok=True)
    t0, l0 = time.perf_counter(), load()
    paths = sorted(lazdir.glob("terrain_*.laz"))
    if len(paths) != a.files:
        paths = generate(n, a.files, a.density, lazdir)
    stage("generate", t0, l0, laz_bytes=du(lazdir))
    alpha = a.spacings / np.sqrt(a.density)
    out["alpha"] = alpha
    cluster = distributed.LocalCluster(n_workers=a.workers, threads_per_worker=1,
                                       memory_limit=a.memory_limit, dashboard_address=":0")
    client = distributed.Client(cluster)
    work = folder / "work"
    shutil.rmtree(work, ignore_errors=True)
    work.mkdir(parents=True)
    watch = DiskWatch(work, a.sample, a.min_free * 1e9)
    try:
        marks: dict[str, float] = {}
        t_all = time.perf_counter()

        def progress(st: str, done: int, total: int) -> None:
            if done >= total:
                marks[st] = time.perf_counter() - t_all
            if st == "build" and (done % 10 == 0 or done == total):
                print(f"  build {done}/{total} tiles, {time.perf_counter() - t_all:.0f} s, "
                      f"load {load()}", flush=True)

        t0, l0 = time.perf_counter(), load()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            ts = TiledAlphaSpectrum([str(p) for p in paths], alpha, client=client,
                                    workdir=work, progress=progress)
        summ = list(ts.tile_summaries.values())
        stage("spectrum", t0, l0, partition_seconds=marks.get("partition"),
              tiles=list(ts.grid.shape), n_tiles=ts.n_tiles, halo_overhead=ts.halo_overhead,
              largest_tile=max(s["points"] for s in summ),
              tile_seconds_sum=sum(s["seconds"] for s in summ),
              kernel_seconds_sum=sum(s["stage_seconds"]["kernel"] for s in summ),
              tile_peak_mb_max=max(s["peak_rss_mb"] for s in summ), work_bytes=du(work))
        out["tile_rows"] = [[s["points"], s["core_points"], s["seconds"],
                             s["stage_seconds"]["kernel"], s["peak_rss_mb"]] for s in summ]
        t0, l0 = time.perf_counter(), load()
        s = ts.at(alpha)
        stage("at", t0, l0, volume=s.volume, area=s.area, n_components=s.n_components,
              euler=s.euler_characteristic, work_bytes=du(work))
        if a.ply:
            t0, l0 = time.perf_counter(), load()
            ply = folder / "terrain.ply"
            s.write_ply(ply)
            stage("write_ply", t0, l0, ply_bytes=ply.stat().st_size, work_bytes=du(work))
        total = time.perf_counter() - t_all
        out["total_seconds"] = total
        out["points_per_s"] = n / total
        out["worker_peak_mb"] = sorted(float(v) for v in client.run(_worker_peak).values())
        out["client_peak_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
        print(json.dumps({k: out[k] for k in ("total_seconds", "points_per_s",
                                              "worker_peak_mb", "client_peak_mb")}
                         | {"work_peak_bytes": watch.peak_work}),
              flush=True)
        out["work_peak_bytes"] = watch.peak_work
        out["work_peak_bytes_per_point"] = watch.peak_work / n
        ts.close()
    finally:
        watch.stop()
        out["disk_min_free_bytes"] = watch.min_free_seen
        out["disk_samples"] = watch.samples
        out["stopped_for_disk"] = watch.stopped_for_disk
        client.close()
        cluster.close()
        shutil.rmtree(work, ignore_errors=True)
        if not a.keep_input:
            shutil.rmtree(lazdir, ignore_errors=True)
    if a.json:
        Path(a.json).write_text(json.dumps(out, indent=2, default=float))


if __name__ == "__main__":
    main()
