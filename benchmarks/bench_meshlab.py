"""meshlab_filter against MeshLab's own ``generate_alpha_shape``, on the same cloud and alpha.

For each cloud and size, one fresh subprocess per filter (each with a time limit) builds a
MeshSet holding the cloud and times, end to end (triangulation, classification, the new layer
added and made current):

- MeshLab: ``ms.generate_alpha_shape(alpha=PureValue(a), filtering="Alpha Shape")`` (qhull);
- ours: ``meshlab_filter.generate_alphashape3d(ms, alpha=PureValue(a))`` with no kept
  spectrum, then again at 1.5 a with the spectrum kept (the "query many" case).

Clouds: ``sphere``, uniform on the unit sphere (points exactly cospherical to rounding: the
worst case of a Delaunay triangulation), ``shell``, the same with a radial jitter of 1e-6 (a
scan of a sphere), and ``cube``, uniform in the unit cube. ``a`` is 1.01 on the sphere and the
shell (a closed shape: below 1 a cospherical sample has no tetrahedra, only sheets) and three
times the mean spacing n ** (-1/3) in the cube. Both filters get the same ``PureValue``
(single precision, as MeshLab stores it).

    python benchmarks/bench_meshlab.py --n 1e4 1e5
    python benchmarks/bench_meshlab.py --n 1e4 --kinds cube --backend scipy --json out.json

Prints a Markdown table; ``speed-up`` = MeshLab time / our time (target: >= 3).
"""

from __future__ import annotations

import argparse
import json
import math
import subprocess
import sys
import time
import warnings
from pathlib import Path

from clouds import cloud  # benchmarks/clouds.py (the script's folder is on sys.path)

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


KINDS = ("sphere", "shell", "cube")



def alpha_for(kind: str, n: int) -> float:
    return 1.01 if kind in ("sphere", "shell") else 3.0 * n ** (-1 / 3)


def run_one(kind: str, n: int, who: str, backend: str) -> dict:
    warnings.simplefilter("ignore")
    import pymeshlab

    import meshlab_filter

    alpha = pymeshlab.PureValue(alpha_for(kind, n))
    ms = pymeshlab.MeshSet()
    ms.add_mesh(pymeshlab.Mesh(cloud(kind, n)), "cloud")
    out: dict = {"alpha": alpha.value()}
    if who == "meshlab":
        t = time.perf_counter()
        ms.generate_alpha_shape(alpha=alpha, filtering="Alpha Shape")
        out["s"] = time.perf_counter() - t
        topo = ms.get_topological_measures()
        out["faces"] = topo["faces_number"]
        out["two_manifold"] = bool(topo["is_mesh_two_manifold"])
        return out
    meshlab_filter.clear_cache()
    t = time.perf_counter()
    res = meshlab_filter.generate_alphashape3d(ms, alpha=alpha, backend=backend)
    out["s"] = time.perf_counter() - t
    out["faces"] = res["faces_number"]
    out["two_manifold"] = res["is_mesh_two_manifold"]
    out["backend"] = res["backend"]
    ms.set_current_mesh(0)
    t = time.perf_counter()
    meshlab_filter.generate_alphashape3d(ms, alpha=1.5 * alpha.value(), backend=backend)
    out["kept_s"] = time.perf_counter() - t
    return out


def measure(kind: str, n: int, who: str, backend: str, limit: float) -> dict:
    cmd = [sys.executable, __file__, "--one", kind, str(n), who, "--backend", backend]
    try:
        r = subprocess.run(cmd, capture_output=True, text=True, check=True, timeout=limit)
    except subprocess.TimeoutExpired:
        return {"s": math.inf, "timeout": limit}
    return json.loads(r.stdout.strip().splitlines()[-1])


def _s(x: float) -> str:
    return "> limit" if math.isinf(x) else f"{x:.2f}"


def table(rows: list[dict]) -> str:
    """The Markdown table of :func:`main`'s rows (a timed-out MeshLab run gives a bound)."""
    lines = ["| cloud | n | alpha | MeshLab s | ours s | speed-up | ours, spectrum kept s | "
             "faces MeshLab / ours | two-manifold MeshLab / ours | backend |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        ml, ours = r["meshlab"], r["ours"]
        if not math.isfinite(ours["s"]):
            ratio = "-"
        elif math.isfinite(ml["s"]):
            ratio = f"{ml['s'] / ours['s']:.1f}x"
        else:
            ratio = f"> {ml['timeout'] / ours['s']:.0f}x"
        alpha = ml.get("alpha", ours.get("alpha", math.nan))
        lines.append(
            f"| {r['kind']} | {r['n']:.0e} | {alpha:.4g} | {_s(ml['s'])} | {_s(ours['s'])} | "
            f"{ratio} | {_s(ours.get('kept_s', math.inf))} | "
            f"{ml.get('faces', '-')} / {ours.get('faces', '-')} | "
            f"{ml.get('two_manifold', '-')} / {ours.get('two_manifold', '-')} | "
            f"{ours.get('backend', '-')} |")
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--n", nargs="+", type=float, default=[1e4, 1e5])
    ap.add_argument("--kinds", nargs="+", default=list(KINDS), choices=KINDS)
    ap.add_argument("--backend", default="auto", choices=["auto", "scipy", "cgal"])
    ap.add_argument("--limit", type=float, default=300.0, help="seconds per measurement")
    ap.add_argument("--json", type=Path, help="also write the rows to this file")
    ap.add_argument("--table", type=Path, help="print the table of a saved --json file")
    ap.add_argument("--one", nargs=3, help=argparse.SUPPRESS)  # internal: kind n who
    args = ap.parse_args()
    if args.table:
        print(table(json.loads(args.table.read_text())))
        return
    if args.one:
        kind, n, who = args.one
        print(json.dumps(run_one(kind, int(n), who, args.backend)))
        return
    rows = []
    for kind in args.kinds:
        for n in (int(x) for x in args.n):
            ml = measure(kind, n, "meshlab", args.backend, args.limit)
            ours = measure(kind, n, "ours", args.backend, args.limit)
            rows.append({"kind": kind, "n": n, "meshlab": ml, "ours": ours})
            print(f"{kind} {n}: MeshLab {_s(ml['s'])} s, ours {_s(ours['s'])} s",
                  file=sys.stderr, flush=True)
    print(table(rows))
    if args.json:
        args.json.write_text(json.dumps(rows, indent=1))


if __name__ == "__main__":
    main()
