"""``alphashape3d compute INPUT --alpha A --tiled [--workers N] [--scheduler ADDRESS]
[--workdir DIR] [-o shape.ply] [--report report.json]``: the tiled front end of the CLI.

The CLI (``alphashape3d_plugins.cli``) imports this module only for ``--tiled`` and calls
:func:`compute_tiled` with its parsed arguments and its terminal object ``ui`` (``out``,
``note``, ``stage``, ``progress``, ``timings``).
"""

from __future__ import annotations

import json
import os
import time
from pathlib import Path
from typing import Any

__all__ = ["compute_tiled"]

_INPUTS = (".npy", ".las", ".laz")


def _fail(code_name: str, message: str) -> Exception:
    """The CLI's error with its exit code (a ValueError where the CLI has no CLIError)."""
    from .. import cli

    error = getattr(cli, "CLIError", None)
    if error is None:
        return ValueError(message)
    return error(getattr(cli, code_name), message)


def compute_tiled(args: Any, ui: Any) -> int:
    """Run ``compute`` tile by tile on Dask; returns the exit code (0 on success).

    Input: one ``.npy`` (memory-mapped) or LAS/LAZ file(s) (``args.input``, a path or a
    list). Alphas must be radii; the largest one is ``alpha_max``. Writes ``-o`` (binary PLY,
    streamed; several alphas get ``_alpha<A>`` before the extension) and ``--report`` (JSON:
    measures per alpha, tiles, halo overhead, per-worker peak memory, timings).
    """
    from . import TiledAlphaSpectrum

    inputs = args.input if isinstance(args.input, (list, tuple)) else [args.input]
    paths = [Path(p) for p in inputs]
    for p in paths:
        if not p.is_file():
            raise _fail("EXIT_NOT_FOUND", f"{p}: no such file")
        if p.suffix.lower() not in _INPUTS:
            raise _fail("EXIT_BAD_FILE", f"{p}: --tiled reads .npy, .las or .laz files "
                                         "(convert other formats first)")
    alphas = []
    for a in args.alpha:
        # the parser's AlphaRequest (choose.parse_alpha), or a number or text given directly
        kind = getattr(a, "kind", "absolute" if not isinstance(a, str) else "text")
        if kind != "absolute":
            text = getattr(a, "text", a)
            raise _fail("EXIT_USAGE", f"--tiled needs radii for --alpha, got {text!r} ('auto', "
                                      "spacings and percentages need the whole spectrum)")
        alphas.append(float(getattr(a, "value", a)))
    out = Path(args.output) if getattr(args, "output", None) else None
    if out is not None and out.suffix.lower() != ".ply":
        raise _fail("EXIT_USAGE", f"-o {out}: --tiled writes PLY only (streamed)")
    if getattr(args, "mode", "regularized") != "regularized":
        raise _fail("EXIT_USAGE", "--tiled writes the regularized boundary only")
    client = None
    if getattr(args, "scheduler", None):
        import distributed

        client = distributed.Client(args.scheduler)
    workdir = getattr(args, "workdir", None)
    report: dict[str, Any] = {"input": [str(p) for p in paths], "tiled": True, "shapes": []}
    t0 = time.perf_counter()
    source = str(paths[0]) if len(paths) == 1 else [str(p) for p in paths]
    try:
        with ui.stage("spectrum", f"tiling and triangulating {', '.join(p.name for p in paths)}"):
            ts = TiledAlphaSpectrum(source, max(alphas), client=client, workdir=workdir,
                                    n_workers=getattr(args, "workers", None),
                                    progress=getattr(ui, "progress", None))
        with ts:
            report.update({"n_points": ts.n_points, "tiles": list(ts.grid.shape),
                           "alpha_max": ts.alpha_max, "halo_overhead": ts.halo_overhead,
                           "peak_worker_memory_mb": ts.peak_worker_memory_mb()})
            ui.note(f"{ts.n_points} points in {ts.n_tiles} tiles {ts.grid.shape}, halo "
                    f"overhead {ts.halo_overhead:.2f}")
            for a in alphas:
                s = ts.at(a)
                with ui.stage(f"shape_{a:g}", f"shape at alpha {a:g}"):
                    summ = s.summary()
                if out is not None:
                    target = out if len(alphas) == 1 else out.with_name(
                        f"{out.stem}_alpha{a:g}{out.suffix}")
                    with ui.stage(f"write_{a:g}", f"writing {target.name}"):
                        s.write_ply(target)
                    summ["output"] = str(target)
                report["shapes"].append(summ)
                ui.out(f"alpha {a:g}: volume {summ['volume']:.6g}, area {summ['area']:.6g}, "
                       f"{summ['n_components']} component(s), Euler characteristic "
                       f"{summ['euler_characteristic']}")
    finally:
        if client is not None:
            client.close()
    report["timings"] = dict(getattr(ui, "timings", {}))
    report["seconds"] = time.perf_counter() - t0
    if getattr(args, "report", None):
        path = Path(args.report)
        tmp = path.with_name(path.name + ".part")
        tmp.write_text(json.dumps(report, indent=2, default=float))
        os.replace(tmp, path)
    return 0
