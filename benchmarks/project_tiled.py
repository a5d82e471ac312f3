"""A projection (not a measurement) of the tiled wall time on many workers, from measured runs.

    python benchmarks/project_tiled.py --terrain terrain.json [--uniform bench.json]

Inputs: the JSON of ``bench_terrain.py`` (and of ``bench_tiled.py``: its largest tiled run).
From a run it takes c, the worker-seconds per tile point (the sum of the tile builds plus
``at(alpha)`` wall time x workers, over the points of all tiles, halo included), p, the
partition seconds per input point (the client, serial), and the halo overhead h. Then for n
points in tiles of P points (halo included):

    tiles = ceil(n (1 + h) / P),  wall(W) = n p + ceil(tiles / W) P c

Assumed: the workers are as fast per point as the measured ones (on this loaded machine:
pessimistic for dedicated cores), one tile per task with a scheduler overhead of milliseconds
(ignored against tile times of tens of seconds), a shared file system that keeps up with the
workers' I/O (about 1.2 kB written and read per tile point: the aggregate rate is printed), and
the partition pass as now, one streaming pass on the client (it dominates at scale).
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path
from typing import Any


def from_terrain(d: dict[str, Any]) -> dict[str, float]:
    rows = d["tile_rows"]
    pts = sum(r[0] for r in rows)
    work = sum(r[2] for r in rows) + d["at"]["seconds"] * d["workers"]
    return {"c": work / pts, "p": d["spectrum"]["partition_seconds"] / d["n"],
            "h": d["spectrum"]["halo_overhead"], "P": max(r[0] for r in rows)}


def from_uniform(d: dict[str, Any]) -> dict[str, float]:
    t = max((r["tiled"] for r in d["runs"]), key=lambda t: t["n"])
    rows = t["tile_rows"]
    pts = sum(r[0] for r in rows)
    work = sum(r[2] for r in rows) + (t["seconds"] - t["build_seconds"]) * 2
    return {"c": work / pts, "p": t["partition_seconds"] / t["n"], "h": t["halo_overhead"],
            "P": max(r[0] for r in rows), "n_measured": t["n"]}


def table(label: str, n: float, m: dict[str, float]) -> None:
    tiles = math.ceil(n * (1 + m["h"]) / m["P"])
    t_tile = m["P"] * m["c"]
    print(f"\n{label}: n = {n:.0e}, {tiles} tiles of {m['P']:.0f} points, "
          f"c = {m['c'] * 1e6:.1f} us per tile point, p = {m['p'] * 1e6:.2f} us per point, "
          f"h = {m['h']:.3f}, one tile {t_tile:.0f} s")
    print("| workers | partition (client) s | tiles s | projected wall s | "
          "shared FS rate needed |\n|---|---|---|---|---|")
    for w in (16, 64, 256):
        part = n * m["p"]
        work = math.ceil(tiles / w) * t_tile
        rate = min(w, tiles) * m["P"] * 1.2e3 / t_tile
        print(f"| {w} | {part:.0f} | {work:.0f} | {part + work:.0f} | {rate / 1e9:.2f} GB/s |")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--terrain")
    ap.add_argument("--uniform")
    ap.add_argument("--uniform-halo", type=float, default=None,
                    help="halo overhead for the 1e9 uniform projection (default: measured)")
    a = ap.parse_args()
    if a.terrain:
        m = from_terrain(json.loads(Path(a.terrain).read_text()))
        table("terrain (2.5D LiDAR-like, LAZ)", 1e8, m)
        table("terrain (2.5D LiDAR-like, LAZ)", 1e9, m)
    if a.uniform:
        m = from_uniform(json.loads(Path(a.uniform).read_text()))
        if a.uniform_halo is not None:
            m["h"] = a.uniform_halo
        table(f"uniform cube (measured at {m['n_measured']:.0e})", 1e9, m)


if __name__ == "__main__":
    main()
