"""Wall seconds per phase of the kernel's manifold repair (``_kernel.manifold_repair``).

Builds the spectrum of a cloud (benchmarks/clouds.py), the outward boundary faces of the shape
at the 60 % quantile of the cell radii (as bench_mesh.py), dumps what the repair reads, compiles
``repair_phases.cpp`` (manifold.hpp with its REPAIR_TICK hooks printing each phase; TBB when
found, as the kernel) and runs it:

    python benchmarks/repair_phases.py --n 1e6 --kind cube --repeat 3
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
from clouds import cloud  # benchmarks/clouds.py

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=float, default=1e6)
    ap.add_argument("--kind", default="cube")
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    from alphashape3d_plugins import AlphaSpectrum
    from alphashape3d_plugins.boundary import _outward_rows_kernel
    from alphashape3d_plugins.tables import INTERIOR, REGULAR

    spec = AlphaSpectrum(cloud(args.kind, int(args.n)), backend="cgal")
    shape = spec.at(float(np.quantile(spec.tetrahedra.rho, 0.6)))
    tri, tet = spec.triangles, spec.tetrahedra
    rows = np.flatnonzero(shape.triangles.state == REGULAR)
    solid = shape.tetrahedra.state == INTERIOR
    found = _outward_rows_kernel(rows, tri.vertices, tri.tetrahedra, tri.opposite,
                                 tet.vertices, solid)
    if found is None:
        sys.exit("needs the compiled kernel")
    faces, cell, _ = found
    with tempfile.TemporaryDirectory() as tmp:
        prefix = str(Path(tmp) / "in")
        for name, arr, dtype in (("faces", faces, np.int64), ("cell", cell, np.int64),
                                 ("cells", tet.vertices, np.int32),
                                 ("nb", tet.neighbors, np.int32), ("solid", solid, np.uint8)):
            np.ascontiguousarray(arr, dtype=dtype).tofile(f"{prefix}.{name}.bin")
        exe = str(Path(tmp) / "repair_phases")
        cmd = [shutil.which("g++") or "c++", "-O3", "-std=c++17", "-DNDEBUG",
               f"-I{ROOT / 'src' / 'kernel'}", str(Path(__file__).with_suffix(".cpp")),
               "-o", exe]
        tbb = subprocess.run(cmd[:1] + ["-ltbb", "-x", "c++", "-", "-o", "/dev/null"],
                             input="#include <tbb/parallel_for.h>\nint main(){}\n",
                             text=True, capture_output=True).returncode == 0
        if tbb:
            cmd += ["-DCGAL_LINKED_WITH_TBB", "-ltbb"]
        subprocess.run(cmd, check=True)
        print(f"{args.kind} {args.n:.0e}: {len(faces)} faces, {len(tet.vertices)} cells, "
              f"TBB {'on' if tbb else 'off'}")
        subprocess.run([exe, prefix, str(args.repeat)], check=True)


if __name__ == "__main__":
    main()
