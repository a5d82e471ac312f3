"""open3d_ext vs open3d's built-in alpha shape: same points, same alphas, one run each.

    PYTHONPATH=. python benchmarks/bench_open3d.py --n 100000 [--clouds cube sphere]

For every cloud it times, in seconds:

- ``o3d_1``: ``o3d.geometry.TriangleMesh.create_from_point_cloud_alpha_shape(pcd, alpha)``;
- ``ours_1``: ``open3d_ext.create_from_point_cloud_alpha_shape(pcd, alpha)`` (same call);
- ``o3d_5``: five open3d calls at five alphas; ``o3d_5_reuse``: one ``TetraMesh`` and five
  calls that reuse it (open3d's own way to try several alphas);
- ``ours_5``: one ``AlphaShapes(pcd)`` and five ``.mesh(alpha)``;
- ``ours_general_1``: one more ``.mesh(alpha, mode="general")`` on that family (the sphere's
  surface, which open3d cannot return);

and prints the ratios (> 1: ours faster). Targets of issue 5: ``o3d_1 / ours_1 >= 1`` and
``o3d_5 / ours_5 >= 2``. Clouds: ``cube`` (uniform in the unit cube) and ``sphere`` (uniform on
the unit sphere's surface, i.e. cospherical input). ``--skip-o3d-5`` estimates ``o3d_5`` as
5 x ``o3d_1`` (for n = 1e6, where five open3d runs take long); the output says so.
"""

from __future__ import annotations

import argparse
import json
import time
from typing import Any

import numpy as np
from clouds import cloud  # benchmarks/clouds.py (the script's folder is on sys.path)


def alphas_for(name: str, n: int) -> list[float]:
    """Five alphas around the typical point spacing (a few multiples of it)."""
    spacing = n ** (-1 / 3) if name == "cube" else np.sqrt(4 * np.pi / n)
    return [float(f * spacing) for f in (1.5, 2.0, 3.0, 4.5, 6.0)]


def timed(fn: Any) -> tuple[float, Any]:
    t = time.perf_counter()
    out = fn()
    return time.perf_counter() - t, out


def run(name: str, n: int, *, backend: Any, skip_o3d_5: bool) -> dict[str, Any]:
    import open3d as o3d

    import open3d_ext

    pts = cloud(name, n)
    pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(pts))
    alphas = alphas_for(name, n)
    a0 = alphas[2]
    builtin = open3d_ext.open3d_alpha_shape
    res: dict[str, Any] = {"cloud": name, "n": n, "alpha": a0, "alphas": alphas}

    res["o3d_1"], m = timed(lambda: builtin(pcd, a0))
    res["o3d_triangles"] = len(m.triangles)
    res["ours_1"], m = timed(lambda: open3d_ext.create_from_point_cloud_alpha_shape(
        pcd, a0, backend=backend))
    res["ours_triangles"] = len(m.triangles)

    t_spec, shapes = timed(lambda: open3d_ext.AlphaShapes(pcd, backend=backend))
    t_mesh = [timed(lambda a=a: shapes.mesh(a))[0] for a in alphas]
    res["ours_5"] = t_spec + sum(t_mesh)
    res["ours_spectrum"] = t_spec
    res["ours_mesh_each"] = t_mesh
    res["backend"] = shapes.spectrum.backend
    res["ours_general_1"], m = timed(lambda: shapes.mesh(a0, mode="general"))
    res["ours_general_triangles"] = len(m.triangles)
    if skip_o3d_5:
        res["o3d_5"] = 5 * res["o3d_1"]
        res["o3d_5_estimated"] = True
    else:
        res["o3d_5"] = sum(timed(lambda a=a: builtin(pcd, a))[0] for a in alphas)
    t_tetra, (tetra, pt_map) = timed(lambda: o3d.geometry.TetraMesh.create_from_point_cloud(pcd))
    res["o3d_5_reuse"] = t_tetra + sum(
        timed(lambda a=a: builtin(pcd, a, tetra, pt_map))[0] for a in alphas)
    res["ratio_1"] = res["o3d_1"] / res["ours_1"]
    res["ratio_5"] = res["o3d_5"] / res["ours_5"]
    res["ratio_5_reuse"] = res["o3d_5_reuse"] / res["ours_5"]
    return res


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=float, default=1e5)
    parser.add_argument("--clouds", nargs="+", default=["cube", "sphere"])
    parser.add_argument("--backend", default="auto", choices=["auto", "scipy", "cgal"])
    parser.add_argument("--skip-o3d-5", action="store_true")
    args = parser.parse_args()
    for name in args.clouds:
        res = run(name, int(args.n), backend=args.backend, skip_o3d_5=args.skip_o3d_5)
        print(json.dumps({k: (round(v, 3) if isinstance(v, float) else v)
                          for k, v in res.items()}, default=str))


if __name__ == "__main__":
    main()
