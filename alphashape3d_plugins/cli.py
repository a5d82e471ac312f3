"""The ``alphashape3d`` command line (also ``python -m alphashape3d_plugins``).

Subcommands
-----------
demo       the paper's two linked tori: numbers beside the paper's and R's, meshes, pictures
compute    alpha shape(s) of a point file: mesh file(s), a JSON report, a picture
spectrum   volume / components / Betti numbers against alpha, critical and suggested alphas
contains   which query points lie inside the shape

Results go to stdout; progress (for stages longer than about a second), warnings and errors
go to stderr, one line each. ``-q`` silences progress and warnings; ``--debug`` shows
tracebacks and debug logging.

Exit codes
----------
0 success; 1 internal error (a bug: rerun with --debug and report it); 2 usage error (bad
option or value); 3 input file not found or not readable; 4 input file malformed or of an
unknown type; 5 input data unusable for a 3D alpha shape (fewer than 4 points, NaN, all
coplanar); 6 output cannot be written; 7 an optional dependency is missing;
130 interrupted.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import logging
import math
import os
import sys
import threading
import time
import traceback
import warnings
from collections.abc import Callable, Iterator, Sequence
from functools import partial
from pathlib import Path
from typing import IO, Any

import numpy as np
from numpy.typing import NDArray

from ._version import __version__
from .convert import require
from .io import (
    READ_FORMATS,
    WRITE_FORMATS,
    FileFormatError,
    _atomic,
    read_points,
    write_mesh,
    write_points,
)

__all__ = ["main", "EXIT_CODES"]

log = logging.getLogger(__name__)

EXIT_OK = 0
EXIT_INTERNAL = 1
EXIT_USAGE = 2
EXIT_NOT_FOUND = 3
EXIT_BAD_FILE = 4
EXIT_BAD_DATA = 5
EXIT_OUTPUT = 6
EXIT_MISSING = 7
EXIT_INTERRUPT = 130
#: Exit code -> meaning (also printed by ``alphashape3d --help``).
EXIT_CODES = {
    EXIT_OK: "success",
    EXIT_INTERNAL: "internal error (a bug: rerun with --debug and report it)",
    EXIT_USAGE: "usage error (bad option or value)",
    EXIT_NOT_FOUND: "input file not found or not readable",
    EXIT_BAD_FILE: "input file malformed or of an unknown type",
    EXIT_BAD_DATA: "input data unusable for a 3D alpha shape (fewer than 4 points, NaN, "
                   "coplanar)",
    EXIT_OUTPUT: "output cannot be written",
    EXIT_MISSING: "an optional dependency is missing",
    EXIT_INTERRUPT: "interrupted",
}

#: The paper's example (Lafarge et al. 2014, J. Stat. Softw. 56(4)), as the paper reports it.
PAPER: dict[str, Any] = {"volume": {0.3: 14.76, 0.5: 18.22}, "n_components": {0.3: 2, 0.5: 1},
         "component_sizes": {0.3: [2000, 2000], 0.5: [4000]}}
#: R alphashape3d 1.3.2 on its own sample of the same model (the project's reference points).
R_REFERENCE: dict[str, Any] = {"volume": {0.3: 14.680245377293739, 0.5: 18.221165140752987},
               "volume_by_component": {0.3: [7.43325762008721, 7.246987757206518],
                                       0.5: [18.22116514075293]},
               "n_components": {0.3: 2, 0.5: 1},
               "component_sizes": {0.3: [2000, 2000], 0.5: [4000]}}
DEMO_ALPHAS = (0.3, 0.5)
#: Stages that run longer than this (seconds) are announced on stderr.
PROGRESS_DELAY = 1.0
#: The paper's Figure 7 line: y = -x, z = 0, 50 points with x from -3.5 to 3.5.
LINE_X = (-3.5, 3.5)
LINE_N = 50


class CLIError(Exception):
    """A failure with its exit code and a one-line message."""

    def __init__(self, code: int, message: str) -> None:
        super().__init__(message)
        self.code = code
        self.message = message


# ============================================================================ terminal
class _UI:
    """Results to stdout; progress, notes and errors to stderr; stage timings."""

    def __init__(self, *, quiet: bool, out: IO[str], err: IO[str], delay: float = 1.0) -> None:
        self.quiet = quiet
        self.out_stream = out
        self.err = err
        self.delay = delay
        self.timings: dict[str, float] = {}
        self._lock = threading.Lock()

    def out(self, text: str = "") -> None:
        print(text, file=self.out_stream)

    def note(self, text: str) -> None:
        if not self.quiet:
            with self._lock:
                print(f"alphashape3d: {text}", file=self.err, flush=True)

    @contextlib.contextmanager
    def stage(self, key: str, label: str) -> Iterator[None]:
        """Time a stage; announce it on stderr if it runs longer than ``delay`` seconds."""
        start = time.perf_counter()
        shown = threading.Event()

        def announce() -> None:
            if not self.quiet:
                shown.set()
                self.note(f"{label} ...")

        timer = threading.Timer(self.delay, announce)
        timer.daemon = True
        timer.start()
        try:
            yield
        finally:
            timer.cancel()
            took = time.perf_counter() - start
            self.timings[key] = self.timings.get(key, 0.0) + took
            if shown.is_set():
                self.note(f"{label}: done in {took:.1f} s")


# ============================================================================ helpers
def _alpha_arg(text: str) -> float | str:
    if text.lower() == "auto":
        return "auto"
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"alpha must be a positive number (a radius) or 'auto', got {text!r}") from None
    if not math.isfinite(value) or value <= 0:
        raise argparse.ArgumentTypeError(f"alpha must be a positive finite radius, got {text}")
    return value


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {value}")
    return value


def _jsonable(obj: Any) -> Any:
    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _jsonable(obj.tolist())
    if isinstance(obj, (np.integer, np.bool_)):
        return obj.item()
    if isinstance(obj, (float, np.floating)):
        value = float(obj)
        return value if math.isfinite(value) else None
    if isinstance(obj, Path):
        return str(obj)
    return obj


def _write_json(path: str | os.PathLike[str], data: Any) -> None:
    with _atomic(path, "w") as fh:
        json.dump(_jsonable(data), fh, indent=1)
        fh.write("\n")


def _with_alpha(path: Path, alpha: float) -> Path:
    return path.with_name(f"{path.stem}_alpha{alpha:g}{path.suffix}")


def _check_output(path: Path | None, kinds: Sequence[str], what: str) -> None:
    """Fail fast (before computing) on an output that cannot be written."""
    if path is None:
        return
    ext = path.suffix.lower()
    if ext not in kinds:
        raise CLIError(EXIT_USAGE, f"{path}: unknown {what} file type {ext or '(none)'!r}; "
                                   f"use one of {', '.join(k[1:].upper() for k in kinds)}")
    folder = path.parent
    if not folder.is_dir():
        raise CLIError(EXIT_OUTPUT, f"{path}: the folder {folder} does not exist")
    if not os.access(folder, os.W_OK):
        raise CLIError(EXIT_OUTPUT, f"{path}: the folder {folder} is not writable")
    if ext == ".glb":
        _need("trimesh", "trimesh", "GLB output")
    if ext == ".png":
        _need("matplotlib", "plot", "PNG pictures")


def _need(module: str, extra: str, feature: str) -> None:
    try:
        require(module, extra=extra)
    except ImportError as exc:
        raise CLIError(EXIT_MISSING, f"{feature}: {exc}") from None


def _save(label: str, fn: Callable[[], Any], path: Path) -> None:
    try:
        fn()
    except OSError as exc:
        raise CLIError(EXIT_OUTPUT, f"{path}: cannot write the {label}: "
                                    f"{exc.strerror or exc}") from None


def _load(path: Path, ui: _UI, *, what: str = "points") -> tuple[NDArray[np.float64],
                                                                 dict[str, Any]]:
    with ui.stage("read", f"reading {path}"):
        try:
            return read_points(path)
        except FileNotFoundError:
            raise CLIError(EXIT_NOT_FOUND, f"{path}: no such file") from None
        except FileFormatError as exc:
            raise CLIError(EXIT_BAD_FILE, str(exc)) from None
        except ImportError as exc:
            raise CLIError(EXIT_MISSING, f"{path}: {exc}") from None
        except OSError as exc:
            raise CLIError(EXIT_NOT_FOUND, f"{path}: cannot open: {exc.strerror or exc}"
                           ) from None


def _spectrum(points: Any, source: str, backend: str, ui: _UI) -> Any:
    from .backends import kernel_available
    from .shape import AlphaSpectrum

    if backend == "cgal" and not kernel_available():
        raise CLIError(EXIT_MISSING, "--backend cgal needs the compiled CGAL kernel, which is "
                                     "not built (see README: make, or --backend scipy)")
    n = len(points)
    with ui.stage("spectrum", f"triangulation and spectrum of {n} points"):
        try:
            return AlphaSpectrum(points, backend=backend)  # type: ignore[arg-type]
        except ValueError as exc:
            raise CLIError(EXIT_BAD_DATA, f"{source}: {exc}") from None


def _resolve_alphas(spec: Any, given: Sequence[float | str], components: int
                    ) -> list[tuple[float, str]]:
    out: list[tuple[float, str]] = []
    for a in given:
        if a == "auto":
            value = spec.optimal_alpha(components)
            out.append((value, f"auto: smallest alpha with at most {components} component(s) "
                               "and every point on the solid"))
        else:
            out.append((float(a), "given"))
    return out


def _shape_summary(shape: Any, mesh: Any | None) -> dict[str, Any]:
    comp = shape.components
    sizes = np.bincount(comp[comp >= 0]) if (comp >= 0).any() else np.zeros(0, np.int64)
    entry: dict[str, Any] = {
        "alpha": shape.alpha,
        "volume": shape.volume,
        "area": shape.area,
        "singular_area": shape.singular_area,
        "n_components": shape.n_components,
        "component_sizes": sizes,
        "n_isolated": shape.n_isolated,
        "volume_by_component": shape.volume_by_component(),
        "betti": list(shape.betti),
        "euler_characteristic": shape.euler_characteristic,
    }
    if mesh is not None:
        entry["mesh"] = {
            "n_vertices": mesh.n_vertices, "n_faces": mesh.n_faces,
            "n_singular_faces": int(np.count_nonzero(mesh.face_class == 1)),
            "watertight": mesh.is_watertight, "manifold": mesh.is_manifold,
            "winding_consistent": mesh.is_winding_consistent, "volume": mesh.volume,
        }
    return entry


def _fmt_sizes(sizes: Sequence[int], limit: int = 6) -> str:
    s = [str(int(x)) for x in sizes]
    return ", ".join(s[:limit]) + (f", ... ({len(s)} in all)" if len(s) > limit else "")


def _fmt_vols(vols: Sequence[float], limit: int = 6) -> str:
    s = [f"{float(v):.4f}" for v in vols]
    return ", ".join(s[:limit]) + (", ..." if len(s) > limit else "")


# ============================================================================ compute
def cmd_compute(args: argparse.Namespace, ui: _UI) -> int:
    out = Path(args.output) if args.output else None
    png = Path(args.png) if args.png else None
    report = Path(args.report) if args.report else None
    _check_output(out, WRITE_FORMATS, "mesh")
    _check_output(png, (".png",), "picture")
    _check_output(report, (".json",), "report")
    points, attrs = _load(Path(args.input), ui)
    spec = _spectrum(points, args.input, args.backend, ui)
    alphas = _resolve_alphas(spec, args.alpha, args.components)
    many = len(alphas) > 1
    ui.out(f"{args.input}: {spec.n_points} points ({attrs.get('format')}), backend "
           f"{spec.backend}, {len(spec.tetrahedra)} Delaunay tetrahedra")
    shapes = []
    for alpha, source in alphas:
        shape = spec.at(alpha)
        with ui.stage("mesh", f"mesh at alpha {alpha:g}"):
            mesh = shape.mesh(mode=args.mode, manifold=args.manifold)
        entry = _shape_summary(shape, mesh)
        entry["alpha_source"] = source
        entry["mode"] = args.mode
        entry["manifold_repair"] = args.manifold
        if out is not None:
            target = _with_alpha(out, alpha) if many else out
            with ui.stage("write", f"writing {target}"):
                _save("mesh", partial(write_mesh, target, mesh), target)
            entry["output"] = str(target)
        if png is not None:
            target = _with_alpha(png, alpha) if many else png
            from .plot import plot_shape

            with ui.stage("png", f"drawing {target}"):
                _save("picture", partial(plot_shape, mesh, target), target)
            entry["png"] = str(target)
        shapes.append(entry)
        m = entry["mesh"]
        flags = ", ".join(f for f, ok in (("watertight", m["watertight"]),
                                          ("manifold", m["manifold"])) if ok) or "open"
        ui.out(f"alpha {alpha:g} ({source.split(':')[0]}): volume {entry['volume']:.6g}, "
               f"area {entry['area']:.6g}, {entry['n_components']} component(s) "
               f"[{_fmt_sizes(entry['component_sizes'])} points], {entry['n_isolated']} "
               f"isolated, Betti {tuple(entry['betti'])}; mesh {m['n_faces']} faces, {flags}"
               + (f" -> {entry['output']}" if "output" in entry else ""))
    if report is not None:
        data = {"tool": f"alphashape3d-plugins {__version__}", "input": args.input,
                "format": attrs.get("format"), "n_points": spec.n_points,
                "backend": spec.backend, "n_tetrahedra": len(spec.tetrahedra),
                "shapes": shapes, "timings_s": dict(ui.timings)}
        _save("report", lambda: _write_json(report, data), report)
        ui.out(f"report -> {report}")
    return EXIT_OK


# ============================================================================ spectrum
def _plateaus(curves: dict[str, NDArray[Any]]) -> list[dict[str, Any]]:
    """Runs of constant component count (>= 1) over at least a factor 2 in alpha, widest
    (in log alpha) first, at most two; the last, unbounded run is left out."""
    a, n = curves["alpha"], curves["n_components"]
    change = np.flatnonzero(np.diff(n) != 0) + 1
    starts, ends = np.r_[0, change], np.r_[change, len(n)] - 1
    runs = [{"n_components": int(n[s]), "from": float(a[s]), "to": float(a[e]),
             "log_width": float(np.log(a[e] / a[s]))}
            for s, e in zip(starts[:-1], ends[:-1], strict=True) if n[s] >= 1 and a[e] >= 2 * a[s]]
    return sorted(runs, key=lambda r: -r["log_width"])[:2]


def cmd_spectrum(args: argparse.Namespace, ui: _UI) -> int:
    from .plot import spectrum_curves

    png = Path(args.png) if args.png else None
    js = Path(args.json) if args.json else None
    crit_out = Path(args.critical) if args.critical else None
    _check_output(png, (".png",), "picture")
    _check_output(js, (".json",), "JSON")
    _check_output(crit_out, (".npy", ".txt"), "critical alphas")
    points, attrs = _load(Path(args.input), ui)
    spec = _spectrum(points, args.input, args.backend, ui)
    with ui.stage("curves", "spectrum curves"):
        suggested = {
            "optimal_1_component": spec.optimal_alpha(1),
            "all_points_on_shape": spec.alpha_enclosing_all(),
            "convex_hull": float(np.max(spec.tetrahedra.rho)),
        }
        curves = spectrum_curves(spec, samples=args.samples,
                                 alphas=[suggested["optimal_1_component"]])
        plateaus = _plateaus(curves)
    crit = spec.critical_alphas
    ui.out(f"{args.input}: {spec.n_points} points, {len(crit)} critical alphas from "
           f"{crit[0]:.6g} to {crit[-1]:.6g}")
    ui.out("suggested alphas:")
    ui.out(f"  {suggested['optimal_1_component']:.6g}  smallest alpha with one solid "
           "component and no point left out (CGAL's optimal alpha)")
    ui.out(f"  {suggested['all_points_on_shape']:.6g}  smallest alpha with no isolated or "
           "singular point")
    for r in plateaus:
        ui.out(f"  {math.sqrt(r['from'] * r['to']):.6g}  middle of the widest plateau of "
               f"{r['n_components']} component(s): alpha {r['from']:.4g} .. {r['to']:.4g}")
    ui.out(f"  {suggested['convex_hull']:.6g}  above this the shape is the convex hull")
    ui.out(f"{'alpha':>12} {'volume':>12} {'components':>10}   Betti (b0, b1, b2)")
    a = curves["alpha"]
    rows = np.unique(np.searchsorted(a, np.geomspace(a[0], a[-1], 12)).clip(0, len(a) - 1))
    for i in rows:
        b = curves["betti"][i]
        ui.out(f"{a[i]:12.5g} {curves['volume'][i]:12.6g} {curves['n_components'][i]:10d}"
               f"   ({b[0]}, {b[1]}, {b[2]})")
    if js is not None:
        data = {"tool": f"alphashape3d-plugins {__version__}", "input": args.input,
                "n_points": spec.n_points, "backend": spec.backend,
                "critical_alphas": {"count": len(crit), "min": crit[0], "max": crit[-1]},
                "suggested": suggested, "plateaus": plateaus,
                "curves": {"alpha": a, "volume": curves["volume"],
                           "n_components": curves["n_components"],
                           "betti": curves["betti"]},
                "timings_s": dict(ui.timings)}
        _save("JSON", lambda: _write_json(js, data), js)
        ui.out(f"curves -> {js}")
    if crit_out is not None:
        def dump() -> None:
            if crit_out.suffix.lower() == ".npy":
                with _atomic(crit_out, "wb") as fh:
                    np.save(fh, np.asarray(crit))
            else:
                with _atomic(crit_out, "w") as fh:
                    fh.write("\n".join(f"{v:.17g}" for v in crit.tolist()) + "\n")
        _save("critical alphas", dump, crit_out)
        ui.out(f"critical alphas -> {crit_out}")
    if png is not None:
        from .plot import plot_spectrum

        marks = {"optimal": suggested["optimal_1_component"]}
        with ui.stage("png", f"drawing {png}"):
            _save("picture", lambda: plot_spectrum(spec, png, marks=marks,
                                                   samples=args.samples), png)
        ui.out(f"picture -> {png}")
    return EXIT_OK


# ============================================================================ contains
def cmd_contains(args: argparse.Namespace, ui: _UI) -> int:
    out = Path(args.output) if args.output else None
    _check_output(out, (".csv", ".txt", ".xyz", ".npy"), "result")
    points, _ = _load(Path(args.shape_input), ui)
    queries, _ = _load(Path(args.queries), ui)
    spec = _spectrum(points, args.shape_input, args.backend, ui)
    alpha, _source = _resolve_alphas(spec, [args.alpha], 1)[0]
    shape = spec.at(alpha)
    with ui.stage("locate", f"locating {len(queries)} query points"):
        try:
            inside = shape.contains(queries)
        except ValueError as exc:
            raise CLIError(EXIT_BAD_DATA, f"{args.queries}: {exc}") from None
    summary = (f"{int(inside.sum())} of {len(inside)} query points inside the shape at alpha "
               f"{alpha:g}")
    if out is not None:
        _save("result", lambda: write_points(out, queries, {"inside": inside.astype(np.int8)}),
              out)
        ui.out(f"{summary} -> {out}")
    else:
        ui.out("\n".join(np.where(inside, "1", "0").tolist()))
        ui.note(summary)
    return EXIT_OK


# ============================================================================ demo
def _demo_points(args: argparse.Namespace, ui: _UI) -> tuple[NDArray[np.float64], str]:
    if args.points:
        pts, _ = _load(Path(args.points), ui)
        return pts, f"points from {args.points}"
    from .rcompat import rtorus

    n = args.n
    t1 = rtorus(n, 0.5, 2.0, seed=args.seed)
    t2 = rtorus(n, 0.5, 2.0, ct=(2.0, 0.0, 0.0), rotx=math.pi / 3, seed=args.seed + 1)
    return np.vstack([t1, t2]), (f"two linked solid tori (R = 2, r = 0.5; the second centred at "
                                 f"(2, 0, 0), rotated pi/3 about x), {n} points each, "
                                 f"seeds {args.seed} and {args.seed + 1}")


def cmd_demo(args: argparse.Namespace, ui: _UI) -> int:
    outdir = Path(args.out)
    try:
        outdir.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise CLIError(EXIT_OUTPUT, f"{outdir}: cannot create the folder: "
                                    f"{exc.strerror or exc}") from None
    pictures = not args.no_png
    if pictures:
        try:
            require("matplotlib", extra="plot")
        except ImportError as exc:
            ui.note(f"pictures skipped: {exc}")
            pictures = False
    points, what = _demo_points(args, ui)
    spec = _spectrum(points, "demo points", args.backend, ui)
    written: list[Path] = []
    _save("points", lambda: write_points(outdir / "points.npy", points), outdir / "points.npy")
    written.append(outdir / "points.npy")

    x = np.linspace(*LINE_X, LINE_N)
    line = np.c_[x, -x, np.zeros(LINE_N)]
    results: dict[float, dict[str, Any]] = {}
    shapes = []
    for alpha in DEMO_ALPHAS:
        shape = spec.at(alpha)
        shapes.append(shape)
        with ui.stage("mesh", f"mesh at alpha {alpha:g}"):
            mesh = shape.mesh()
        entry = _shape_summary(shape, mesh)
        entry["line_inside"] = shape.contains(line)
        ply, off = outdir / f"shape_alpha{alpha:g}.ply", outdir / f"shape_alpha{alpha:g}.off"
        with ui.stage("write", f"writing meshes at alpha {alpha:g}"):
            from .io import write_off, write_ply

            _save("mesh", partial(write_ply, ply, mesh), ply)
            _save("mesh", partial(write_off, off, shape.mesh(mode="general", manifold=False)),
                  off)
        written += [ply, off]
        entry["files"] = {"ply": ply, "off": off}
        results[alpha] = entry

    _demo_print(ui, what, spec, results)
    if pictures:
        from .plot import plot_membership, plot_shape, plot_spectrum

        with ui.stage("png", "drawing the pictures"):
            for alpha, shape in zip(DEMO_ALPHAS, shapes, strict=True):
                target = outdir / f"shape_alpha{alpha:g}.png"
                _save("picture", partial(plot_shape, shape, target), target)
                written.append(target)
            target = outdir / "line_membership.png"
            _save("picture", lambda: plot_membership(
                shapes, line, [results[a]["line_inside"] for a in DEMO_ALPHAS], target,
                elev=60, title=f"{LINE_N} points on the line y = -x, z = 0 "
                               f"(x from {LINE_X[0]} to {LINE_X[1]})"), target)
            written.append(target)
            target = outdir / "spectrum.png"
            _save("picture", lambda: plot_spectrum(
                spec, target, marks={f"{a:g}": a for a in DEMO_ALPHAS},
                title=f"alpha spectrum of the two tori ({spec.n_points} points)"), target)
            written.append(target)
    report = outdir / "report.json"
    data = {"tool": f"alphashape3d-plugins {__version__}", "points": what,
            "n_points": spec.n_points, "backend": spec.backend,
            "line": {"x_from": LINE_X[0], "x_to": LINE_X[1], "n": LINE_N,
                     "equation": "y = -x, z = 0"},
            "shapes": [results[a] for a in DEMO_ALPHAS], "paper": PAPER,
            "r_reference": R_REFERENCE, "timings_s": dict(ui.timings)}
    _save("report", lambda: _write_json(report, data), report)
    written.append(report)
    ui.out("")
    ui.out(f"files in {outdir}/:")
    for p in written:
        ui.out(f"  {p.name}")
    ui.out(f"next: alphashape3d compute {outdir / 'points.npy'} --alpha 0.3 -o shape.ply "
           "--report report.json")
    return EXIT_OK


def _demo_print(ui: _UI, what: str, spec: Any, results: dict[float, dict[str, Any]]) -> None:
    ui.out("The paper's example (Lafarge et al., J. Stat. Softw. 56(4), 2014):")
    ui.out(f"  {what}; {spec.n_points} points, backend {spec.backend}")
    ui.out("")
    ui.out(f"  {'':34}{'paper':>10}{'R, R sample*':>16}{'ours':>12}")

    def row(label: str, paper: Any, r: Any, ours: Any) -> None:
        ui.out(f"  {label:34}{paper:>10}{r:>16}{ours:>12}")

    for a in DEMO_ALPHAS:
        e = results[a]
        row(f"volume, alpha {a:g}", f"{PAPER['volume'][a]:.2f}",
            f"{R_REFERENCE['volume'][a]:.4f}", f"{e['volume']:.4f}")
    for a in DEMO_ALPHAS:
        e = results[a]
        row(f"components, alpha {a:g}", PAPER["n_components"][a],
            R_REFERENCE["n_components"][a], e["n_components"])
    ui.out("")
    for a in DEMO_ALPHAS:
        e = results[a]
        ui.out(f"  alpha {a:g}: component sizes {_fmt_sizes(e['component_sizes'])} "
               f"(paper: {_fmt_sizes(PAPER['component_sizes'][a])}); volume by component "
               f"{_fmt_vols(e['volume_by_component'])} (R on its sample: "
               f"{_fmt_vols(R_REFERENCE['volume_by_component'][a])})")
        b = e["betti"]
        m = e["mesh"]
        ui.out(f"    Betti numbers (b0, b1, b2) = ({b[0]}, {b[1]}, {b[2]}): {b[0]} piece(s), "
               f"{b[1]} tunnel(s), {b[2]} cavit{'y' if b[2] == 1 else 'ies'}; mesh "
               f"{m['n_faces']} faces, {'closed' if m['watertight'] else 'open'}")
    ui.out("")
    ui.out(f"  membership of {LINE_N} points on the line y = -x, z = 0, x from {LINE_X[0]} to "
           f"{LINE_X[1]} (the paper's Figure 7; # inside, . outside):")
    for a in DEMO_ALPHAS:
        ins = results[a]["line_inside"]
        ui.out(f"    alpha {a:g}: {''.join(np.where(ins, '#', '.').tolist())}  "
               f"{int(ins.sum())} inside")
    exact = 2 * (2 * math.pi**2 * 2.0 * 0.5**2)
    ui.out("")
    ui.out(f"  * R alphashape3d 1.3.2 on its own sample of the same model; other samples differ "
           f"by about 0.1 in volume. The solid tori themselves hold {exact:.3f}.")


# ============================================================================ parser
class _Formatter(argparse.RawDescriptionHelpFormatter):
    pass


def build_parser() -> argparse.ArgumentParser:
    """The argument parser (exposed for documentation and tests)."""
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("-q", "--quiet", action="store_true", default=argparse.SUPPRESS,
                        help="no progress or warnings on stderr")
    common.add_argument("--debug", action="store_true", default=argparse.SUPPRESS,
                        help="debug logging, and a traceback on errors")
    backend = argparse.ArgumentParser(add_help=False)
    backend.add_argument("--backend", choices=("auto", "scipy", "cgal"), default="auto",
                         help="triangulation backend (default: auto = CGAL kernel if built)")

    codes = "\n".join(f"  {k:>3}  {v}" for k, v in EXIT_CODES.items())
    readable = ", ".join(sorted({e[1:].upper() for e in READ_FORMATS}))
    parser = argparse.ArgumentParser(
        prog="alphashape3d", formatter_class=_Formatter,
        description="Edelsbrunner-Muecke 3D alpha shapes (the model of R's alphashape3d). "
                    "alpha is a radius.",
        epilog=f"input files: {readable}\nmesh outputs: "
               f"{', '.join(e[1:].upper() for e in WRITE_FORMATS)}\n\nexit codes:\n{codes}")
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    parser.add_argument("-q", "--quiet", action="store_true", help="no progress or warnings")
    parser.add_argument("--debug", action="store_true", help="debug logging and tracebacks")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)

    p = sub.add_parser("demo", parents=[common, backend],
                       help="the paper's two linked tori, with pictures",
                       description="Reproduce the paper's example: two linked solid tori "
                                   "(R = 2, r = 0.5), alphas 0.3 and 0.5. Prints the paper's "
                                   "and R's numbers beside ours; writes meshes (PLY, OFF), "
                                   "pictures (PNG) and report.json.")
    p.add_argument("--out", default="alphashape3d-demo", help="output folder "
                   "(default: alphashape3d-demo)")
    p.add_argument("--seed", type=int, default=1, help="seed of the first torus; the second "
                   "uses seed + 1 (default: 1)")
    p.add_argument("--n", type=_positive_int, default=2000, help="points per torus "
                   "(default: 2000)")
    p.add_argument("--points", help="use the points of this file instead of sampling "
                   "(e.g. R's own sample)")
    p.add_argument("--no-png", action="store_true", help="skip the pictures")
    p.set_defaults(func=cmd_demo)

    p = sub.add_parser("compute", parents=[common, backend],
                       help="alpha shape(s) of a point file: mesh, report, picture",
                       description="Compute the alpha shape of INPUT at one or more alphas "
                                   "(radii), or at 'auto' (the smallest alpha with at most "
                                   "--components solid components and every point on it).",
                       epilog="With several alphas, outputs get _alpha<A> before the "
                              "extension.")
    p.add_argument("input", help=f"point cloud or mesh file ({readable})")
    p.add_argument("--alpha", "-a", nargs="+", type=_alpha_arg, required=True, metavar="A",
                   help="radius (radii), or 'auto'")
    p.add_argument("--components", "-k", type=_positive_int, default=1,
                   help="components wanted for --alpha auto (default: 1)")
    p.add_argument("-o", "--output", help="mesh file to write (PLY, OFF, OBJ, STL, GLB)")
    p.add_argument("--mode", choices=("regularized", "general"), default="regularized",
                   help="regularized: the solid's boundary (default); general: also the "
                        "singular triangles")
    p.add_argument("--manifold", action=argparse.BooleanOptionalAction, default=True,
                   help="split non-manifold edges and vertices (default: on)")
    p.add_argument("--report", help="JSON report: measures, mesh flags, timings")
    p.add_argument("--png", help="picture of the shape, coloured by component")
    p.set_defaults(func=cmd_compute)

    p = sub.add_parser("spectrum", parents=[common, backend],
                       help="curves against alpha, critical and suggested alphas",
                       description="Volume, number of components and Betti numbers against "
                                   "alpha; the critical alphas and suggested alphas.")
    p.add_argument("input", help=f"point cloud or mesh file ({readable})")
    p.add_argument("--png", help="spectrum plot")
    p.add_argument("--json", help="curves, suggested alphas and plateaus as JSON")
    p.add_argument("--critical", help="all critical alphas (.npy or .txt)")
    p.add_argument("--samples", type=_positive_int, default=200,
                   help="alphas on the log-spaced grid (default: 200)")
    p.set_defaults(func=cmd_spectrum)

    p = sub.add_parser("contains", parents=[common, backend],
                       help="which query points lie inside the shape",
                       description="Membership of query points in the alpha shape of "
                                   "SHAPE_INPUT (R's inashape3d). Without -o, prints 1 "
                                   "(inside) or 0 per query point.")
    p.add_argument("shape_input", metavar="SHAPE_INPUT", help="points that define the shape")
    p.add_argument("queries", metavar="QUERIES", help="query points file")
    p.add_argument("--alpha", "-a", type=_alpha_arg, required=True, metavar="A",
                   help="radius, or 'auto'")
    p.add_argument("-o", "--output", help="write x, y, z, inside (CSV, TXT, XYZ or NPY)")
    p.set_defaults(func=cmd_contains)
    return parser


# ============================================================================ main
@contextlib.contextmanager
def _console(ui: _UI, level: int) -> Iterator[None]:
    """Library logging and warnings as one-line notes on stderr, for the call only."""
    handler = logging.StreamHandler(ui.err)
    handler.setFormatter(logging.Formatter("alphashape3d: %(levelname)s: %(message)s"))
    root = logging.getLogger("alphashape3d_plugins")
    old_level, old_prop = root.level, root.propagate
    root.addHandler(handler)
    root.setLevel(level)
    root.propagate = False
    old_show = warnings.showwarning

    def show(message: Any, category: Any, filename: Any, lineno: Any, file: Any = None,
             line: Any = None) -> None:
        ui.note(f"warning: {message}")

    warnings.showwarning = show  # type: ignore[assignment]
    try:
        yield
    finally:
        warnings.showwarning = old_show
        root.removeHandler(handler)
        root.setLevel(old_level)
        root.propagate = old_prop


def _classify(exc: BaseException, debug: bool) -> tuple[int, str]:
    """Exit code and one-line message of an exception that reached :func:`main`."""
    if isinstance(exc, CLIError):
        return exc.code, exc.message
    if isinstance(exc, FileFormatError):
        return EXIT_BAD_FILE, str(exc)
    if isinstance(exc, ImportError):
        return EXIT_MISSING, str(exc)
    if isinstance(exc, ValueError):
        return EXIT_BAD_DATA, str(exc)
    if isinstance(exc, OSError):
        return EXIT_OUTPUT, f"{exc.filename or ''}: {exc.strerror or exc}"
    if isinstance(exc, KeyboardInterrupt):
        return EXIT_INTERRUPT, "interrupted"
    hint = "" if debug else " (rerun with --debug for the traceback, and please report it)"
    return EXIT_INTERNAL, f"internal error: {type(exc).__name__}: {exc}{hint}"


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit code (see :data:`EXIT_CODES`)."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # --help, --version, usage errors
        return int(exc.code or 0) if not isinstance(exc.code, str) else EXIT_USAGE
    quiet = bool(getattr(args, "quiet", False))
    debug = bool(getattr(args, "debug", False))
    ui = _UI(quiet=quiet, out=sys.stdout, err=sys.stderr, delay=PROGRESS_DELAY)
    level = logging.DEBUG if debug else (logging.ERROR if quiet else logging.WARNING)
    code, message = EXIT_OK, ""
    error: BaseException | None = None
    with _console(ui, level):
        try:
            code = args.func(args, ui)
        except BrokenPipeError:  # stdout closed early (| head): not an error
            with contextlib.suppress(OSError):
                os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
            return EXIT_OK
        except (Exception, KeyboardInterrupt) as exc:
            error = exc
            code, message = _classify(exc, debug)
        if code != EXIT_OK:
            if debug and error is not None:
                traceback.print_exception(type(error), error, error.__traceback__, file=ui.err)
            print(f"alphashape3d: error: {message}", file=ui.err, flush=True)
    return code


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
