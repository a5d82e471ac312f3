"""The ``alphashape3d`` command line (also ``python -m alphashape3d_plugins``).

Subcommands
-----------
demo       the paper's two linked tori: numbers beside the paper's and R's, meshes, pictures
compute    alpha shape(s) of a point file: mesh file(s), a JSON report, a picture
spectrum   volume / components / Betti numbers against alpha, critical and suggested alphas
contains   which query points lie inside the shape

Results go to stdout; progress (every step longer than about a second, with its time; a
progress bar on a terminal), warnings and errors go to stderr, one line each. ``-q``
silences progress and warnings; ``--debug`` shows tracebacks and debug logging.

The logic lives elsewhere: choosing alpha in :mod:`alphashape3d_plugins.choose`, the demo's
data and reference numbers in :mod:`alphashape3d_plugins.demo`, files in
:mod:`alphashape3d_plugins.io`. This module is the command line only.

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
import errno
import importlib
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

from . import backends, demo
from ._version import __version__
from .choose import (
    AlphaRequest,
    parse_alpha,
    plateaus,
    resolve_alpha,
    spectrum_curves,
    suggested_alphas,
    voxel_downsample,
)
from .convert.neutral import colored
from .io import (
    POINT_WRITE_FORMATS,
    READ_FORMATS,
    WRITE_FORMATS,
    FileFormatError,
    read_points,
    write_mesh,
    write_off,
    write_ply,
    write_points,
)
from .plot import plot_membership, plot_shape, plot_spectrum
from .spectrum import AlphaSpectrum
from .util.files import atomic_write, resolve_output
from .util.optional import require

__all__ = ["main", "build_parser", "EXIT_CODES", "CLIError"]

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

#: Steps that run longer than this (seconds) are announced on stderr with their time.
PROGRESS_DELAY = 1.0
#: Seconds between redraws of the progress bar on a terminal.
BAR_INTERVAL = 0.25
_BAR_WIDTH = 24


class CLIError(Exception):
    """A failure with its exit code and a one-line message."""

    def __init__(self, code: int, message: str) -> None:
        super().__init__(message)
        self.code = code
        self.message = message


# ============================================================================ terminal
class _UI:
    """Results to stdout; progress, warnings and errors to stderr; step timings.

    The interface other front ends (``alphashape3d_plugins.tiled.cli.compute_tiled(args,
    ui)``) may use: ``out(text)`` (a result line), ``note(text)`` (stderr, silenced by
    ``-q``), ``warn(text)`` (stderr and kept in ``warnings`` for the report),
    ``stage(key, label)`` (a context manager timing a step into ``timings[key]``, announced
    after ``delay`` seconds, with a bar on a terminal) and ``progress(label, done, total)``
    (a :class:`~alphashape3d_plugins.util.progress.ProgressCallback` filling the bar of the
    running step).
    """

    def __init__(self, *, quiet: bool, out: IO[str], err: IO[str], delay: float = 1.0,
                 tty: bool | None = None) -> None:
        self.quiet = quiet
        self.out_stream = out
        self.err = err
        self.delay = delay
        self.tty = bool(getattr(err, "isatty", lambda: False)()) if tty is None else tty
        self.timings: dict[str, float] = {}
        self.warnings: list[str] = []
        self._lock = threading.Lock()
        self._fraction: float | None = None

    def out(self, text: str = "") -> None:
        print(text, file=self.out_stream)

    def note(self, text: str) -> None:
        if not self.quiet:
            with self._lock:
                print(f"alphashape3d: {text}", file=self.err, flush=True)

    def warn(self, text: str) -> None:
        self.warnings.append(text)
        self.note(f"warning: {text}")

    def progress(self, label: str, done: float, total: float | None) -> None:
        self._fraction = None if not total else min(max(done / total, 0.0), 1.0)

    def _bar(self, label: str, elapsed: float, tick: int) -> str:
        if self._fraction is None:  # unknown length: a block sweeping back and forth
            pos = tick % (2 * (_BAR_WIDTH - 4))
            pos = pos if pos < _BAR_WIDTH - 4 else 2 * (_BAR_WIDTH - 4) - pos
            bar = " " * pos + "====" + " " * (_BAR_WIDTH - 4 - pos)
            tail = ""
        else:
            full = int(round(self._fraction * _BAR_WIDTH))
            bar = "#" * full + " " * (_BAR_WIDTH - full)
            tail = f" {self._fraction:4.0%}"
        return f"\ralphashape3d: {label} [{bar}]{tail} {elapsed:.0f} s\x1b[K"

    @contextlib.contextmanager
    def stage(self, key: str, label: str) -> Iterator[None]:
        """Time a step; announce it (with a bar on a terminal) if it runs over ``delay`` s."""
        start = time.perf_counter()
        shown = threading.Event()
        stop = threading.Event()
        self._fraction = None

        def watch() -> None:
            if stop.wait(self.delay) or self.quiet:
                return
            shown.set()
            if not self.tty:
                self.note(f"{label} ...")
                return
            tick = 0
            while not stop.wait(BAR_INTERVAL if tick else 0.0):
                with self._lock:
                    self.err.write(self._bar(label, time.perf_counter() - start, tick))
                    self.err.flush()
                tick += 1

        watcher = threading.Thread(target=watch, name="alphashape3d-progress", daemon=True)
        watcher.start()
        try:
            yield
        finally:
            stop.set()
            watcher.join()
            took = time.perf_counter() - start
            self.timings[key] = self.timings.get(key, 0.0) + took
            if shown.is_set():
                if self.tty:
                    with self._lock:
                        self.err.write("\r\x1b[K")
                self.note(f"{label}: done in {took:.1f} s")


# ============================================================================ arguments
def _alpha_arg(text: str) -> AlphaRequest:
    try:
        return parse_alpha(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def _length_arg(text: str) -> AlphaRequest:
    try:
        req = parse_alpha(text)
    except ValueError:
        req = None
    if req is None or req.kind == "auto":
        raise argparse.ArgumentTypeError(
            f"expected a positive length, a multiple of the point spacing ('0.5x') or a "
            f"percentage of the bounding-box diagonal ('0.5%'), got {text!r}")
    return req


def _int_arg(text: str, low: int) -> int:
    s = text.strip()
    if not (s.isdigit() or (s[:1] in "+-" and s[1:].isdigit())):
        raise argparse.ArgumentTypeError(f"expected an integer >= {low}, got {text!r}")
    value = int(s)
    if value < low:
        raise argparse.ArgumentTypeError(f"expected an integer >= {low}, got {value}")
    return value


def _positive_int(text: str) -> int:
    return _int_arg(text, 1)


def _nonneg_int(text: str) -> int:
    return _int_arg(text, 0)


# ============================================================================ helpers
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
    with atomic_write(path, "w") as fh:
        json.dump(_jsonable(data), fh, indent=1)
        fh.write("\n")


def _alpha_labels(alphas: Sequence[float]) -> list[str]:
    """Short labels for file names, distinct for distinct alphas (``%g``, else ``repr``)."""
    short = [f"{a:g}" for a in alphas]
    if len(set(short)) == len(short):
        return short
    return [repr(float(a)) for a in alphas]  # shortest round-trip text: distinct for distinct


def _with_label(path: Path, label: str) -> Path:
    return path.with_name(f"{path.stem}_alpha{label}{path.suffix}")


def _check_output(path: Path | None, kinds: Sequence[str], what: str,
                  inputs: Sequence[Path] = ()) -> None:
    """Fail fast (before computing) on an output that cannot or must not be written."""
    if path is None:
        return
    ext = path.suffix.lower()
    if ext not in kinds:
        raise CLIError(EXIT_USAGE, f"{path}: unknown {what} file type {ext or '(none)'!r}; "
                                   f"use one of {', '.join(k[1:].upper() for k in kinds)}")
    try:
        target = resolve_output(path)
    except OSError as exc:
        raise CLIError(EXIT_OUTPUT, f"{path}: cannot write there: {exc.strerror or exc}"
                       ) from None
    _refuse_input(path, inputs)
    folder = target.parent
    if not folder.is_dir():
        raise CLIError(EXIT_OUTPUT, f"{path}: the folder {folder} does not exist")
    if not os.access(folder, os.W_OK):
        raise CLIError(EXIT_OUTPUT, f"{path}: the folder {folder} is not writable")
    if ext == ".glb":
        _need("trimesh", "trimesh", "GLB output")
    if ext == ".png":
        _need("matplotlib", "plot", "PNG pictures")


def _refuse_input(path: Path, inputs: Sequence[Path]) -> None:
    """An output that is one of the input files (also through a link) is refused."""
    for src in inputs:
        with contextlib.suppress(OSError):
            if os.path.samefile(path, src):
                raise CLIError(EXIT_USAGE, f"{path}: is the input file {src}; refusing to "
                                           "overwrite it (choose another output name)")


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


def _load(path: Path, ui: _UI) -> tuple[NDArray[np.float64], dict[str, Any]]:
    with ui.stage("read", f"reading {path}"):
        try:
            return read_points(path)
        except FileNotFoundError as exc:
            raise CLIError(EXIT_NOT_FOUND, f"{path}: {exc.strerror or 'no such file'}"
                           ) from None
        except FileFormatError as exc:
            raise CLIError(EXIT_BAD_FILE, str(exc)) from None
        except ImportError as exc:
            raise CLIError(EXIT_MISSING, f"{path}: {exc}") from None
        except OSError as exc:
            what = ("is a symbolic link loop" if exc.errno == errno.ELOOP
                    else f"cannot open: {exc.strerror or exc}")
            raise CLIError(EXIT_NOT_FOUND, f"{path}: {what}") from None


def _downsample(points: NDArray[np.float64], voxel: AlphaRequest | None, ui: _UI
                ) -> NDArray[np.float64]:
    if voxel is None:
        return points
    size, how = resolve_alpha(voxel, points)
    with ui.stage("voxel", f"voxel downsampling at {size:.6g}"):
        keep = voxel_downsample(points, size)
    ui.note(f"voxel downsampling ({how if voxel.kind != 'absolute' else f'{size:g}'}): "
            f"{len(points)} -> {len(keep)} points")
    return points[keep]


def _spectrum(points: Any, source: str, backend: str, ui: _UI) -> AlphaSpectrum:
    if backend != "auto" and not backends.spec(backend).is_built():
        raise CLIError(EXIT_MISSING, f"--backend {backend} is not built (the compiled CGAL "
                                     "kernel: see README, make; or --backend scipy)")
    n = len(points)
    with ui.stage("spectrum", f"triangulation and spectrum of {n} points"):
        try:
            return AlphaSpectrum(points, backend=backend)  # type: ignore[arg-type]
        except ValueError as exc:
            raise CLIError(EXIT_BAD_DATA, f"{source}: {exc}") from None


def _resolve_alphas(spec: AlphaSpectrum, points: NDArray[np.float64],
                    given: Sequence[AlphaRequest], components: int, ui: _UI
                    ) -> list[tuple[float, str]]:
    """Each requested alpha as (radius, how it was chosen); repeated values once."""
    out: list[tuple[float, str]] = []
    seen: set[float] = set()
    for req in given:
        key = "auto" if req.kind == "auto" else "alpha"
        with ui.stage(key, "optimal alpha" if req.kind == "auto" else f"alpha {req.text}"):
            try:
                value, how = resolve_alpha(req, points, spectrum=spec, n_components=components)
            except ValueError as exc:
                raise CLIError(EXIT_BAD_DATA, str(exc)) from None
        if value in seen:
            ui.note(f"alpha {req.text} = {value:.17g} was already computed; skipped")
            continue
        seen.add(value)
        out.append((value, how))
    return out


def _measures(shape: Any, mesh: Any | None) -> dict[str, Any]:
    comp = shape.components
    sizes = np.bincount(comp[comp >= 0]) if (comp >= 0).any() else np.zeros(0, np.int64)
    return {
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


def _mesh_summary(mesh: Any, *, checks: bool = True) -> dict[str, Any]:
    entry: dict[str, Any] = {"n_vertices": mesh.n_vertices, "n_faces": mesh.n_faces,
                             "n_singular_faces": int(np.count_nonzero(mesh.face_class == 1))}
    if checks:
        entry.update({"watertight": mesh.is_watertight, "manifold": mesh.is_manifold,
                      "winding_consistent": mesh.is_winding_consistent,
                      "volume": mesh.volume})
    return entry


def _shape_summary(shape: Any, mesh: Any | None) -> dict[str, Any]:
    entry: dict[str, Any] = {"alpha": shape.alpha, **_measures(shape, mesh)}
    if mesh is not None:
        entry["mesh"] = _mesh_summary(mesh)
    return entry


def _fmt_sizes(sizes: Sequence[int], limit: int = 6) -> str:
    s = [str(int(x)) for x in sizes]
    return ", ".join(s[:limit]) + (f", ... ({len(s)} in all)" if len(s) > limit else "")


def _empty_warning(spec: AlphaSpectrum, alpha: float, label: str, mode: str) -> str:
    first = float(np.min(spec.tetrahedra.rho)) if len(spec.tetrahedra.rho) else math.inf
    hint = (f"the first tetrahedron enters at alpha {first:.6g}" if mode == "regularized"
            else "no triangle is in the shape yet")
    return (f"alpha {label}: the shape is empty (0 faces; {hint}); try a larger alpha, "
            "'auto' or a multiple of the point spacing ('3x')")


# ============================================================================ compute
def _compute_tiled(args: argparse.Namespace, ui: _UI) -> int:
    try:
        # Imported only for --tiled: the tiled front end and dask are optional (extra
        # "tiled"); by name, so that the core never depends on that package.
        module = importlib.import_module("alphashape3d_plugins.tiled.cli")
        compute_tiled = module.compute_tiled
    except ModuleNotFoundError as exc:
        missing = exc.name or "alphashape3d_plugins.tiled"
        what = ("the tiled backend is not part of this installation"
                if missing.startswith("alphashape3d_plugins") else f"{missing} is not installed")
        raise CLIError(EXIT_MISSING, f"--tiled: {what}; pip install "
                                     '"alphashape3d-plugins[tiled]"') from None
    except (ImportError, AttributeError) as exc:
        raise CLIError(EXIT_MISSING, f"--tiled: {exc}; pip install "
                                     '"alphashape3d-plugins[tiled]"') from None
    return int(compute_tiled(args, ui))


def cmd_compute(args: argparse.Namespace, ui: _UI) -> int:
    if args.tiled:
        return _compute_tiled(args, ui)
    for opt in ("workers", "scheduler", "workdir"):
        if getattr(args, opt) is not None:
            raise CLIError(EXIT_USAGE, f"--{opt} needs --tiled")
    inp = Path(args.input)
    out = Path(args.output) if args.output else None
    png = Path(args.png) if args.png else None
    report = Path(args.report) if args.report else None
    _check_output(out, WRITE_FORMATS, "mesh", [inp])
    _check_output(png, (".png",), "picture", [inp])
    _check_output(report, (".json",), "report", [inp])
    points, attrs = _load(inp, ui)
    points = _downsample(points, args.voxel, ui)
    spec = _spectrum(points, args.input, args.backend, ui)
    alphas = _resolve_alphas(spec, points, args.alpha, args.components, ui)
    labels = _alpha_labels([a for a, _ in alphas])
    many = len(alphas) > 1
    ui.out(f"{args.input}: {spec.n_points} points ({attrs.get('format')}), backend "
           f"{spec.backend}, {len(spec.tetrahedra)} Delaunay tetrahedra")
    shapes = []
    for (alpha, source), label in zip(alphas, labels, strict=True):
        shape = spec.at(alpha)
        with ui.stage("mesh", f"mesh at alpha {label}"):
            mesh = shape.mesh(mode=args.mode, manifold=args.manifold)
            if args.color_by_component:
                mesh = colored(mesh, "component")
        entry: dict[str, Any] = {"alpha": alpha, "alpha_source": source, "mode": args.mode,
                                 "manifold_repair": args.manifold, "warnings": []}
        with ui.stage("measures", f"measures at alpha {label}"):
            if args.summary:
                entry.update(_measures(shape, mesh))
            entry["mesh"] = _mesh_summary(mesh, checks=args.summary)
        if mesh.n_faces == 0:
            text = _empty_warning(spec, alpha, label, args.mode)
            ui.warn(text)
            entry["warnings"].append(text)
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            if out is not None:
                target = _with_label(out, label) if many else out
                _refuse_input(target, [inp])
                with ui.stage("write", f"writing {target}"):
                    _save("mesh", partial(write_mesh, target, mesh), target)
                entry["output"] = str(target)
            if png is not None:
                target = _with_label(png, label) if many else png
                _refuse_input(target, [inp])
                with ui.stage("png", f"drawing {target}"):
                    _save("picture", partial(plot_shape, mesh, target), target)
                entry["png"] = str(target)
        for w in caught:
            ui.warn(str(w.message))
            entry["warnings"].append(str(w.message))
        shapes.append(entry)
        m = entry["mesh"]
        if m["n_faces"] == 0:
            flags = "empty"
        elif args.summary:
            flags = ", ".join(f for f, ok in (("watertight", m["watertight"]),
                                              ("manifold", m["manifold"])) if ok) or "open"
        else:
            flags = "not checked"
        measures = (f"volume {entry['volume']:.6g}, area {entry['area']:.6g}, "
                    f"{entry['n_components']} component(s) "
                    f"[{_fmt_sizes(entry['component_sizes'])} points], {entry['n_isolated']} "
                    f"isolated, Betti {tuple(entry['betti'])}; " if args.summary else "")
        ui.out(f"alpha {label} ({source.split(':')[0]}): {measures}mesh {m['n_faces']} faces, "
               f"{flags}" + (f" -> {entry['output']}" if "output" in entry else ""))
    if report is not None:
        data = {"tool": f"alphashape3d-plugins {__version__}", "input": args.input,
                "format": attrs.get("format"), "n_points": spec.n_points,
                "backend": spec.backend, "n_tetrahedra": len(spec.tetrahedra),
                "shapes": shapes, "warnings": list(ui.warnings),
                "timings_s": dict(ui.timings)}
        _save("report", lambda: _write_json(report, data), report)
        ui.out(f"report -> {report}")
    return EXIT_OK


# ============================================================================ spectrum
def cmd_spectrum(args: argparse.Namespace, ui: _UI) -> int:
    inp = Path(args.input)
    png = Path(args.png) if args.png else None
    js = Path(args.json) if args.json else None
    crit_out = Path(args.critical) if args.critical else None
    _check_output(png, (".png",), "picture", [inp])
    _check_output(js, (".json",), "JSON", [inp])
    _check_output(crit_out, (".npy", ".txt"), "critical alphas", [inp])
    points, attrs = _load(inp, ui)
    points = _downsample(points, args.voxel, ui)
    spec = _spectrum(points, args.input, args.backend, ui)
    with ui.stage("suggested", "suggested alphas"):
        suggested = suggested_alphas(spec)
    with ui.stage("curves", "spectrum curves"):
        curves = spectrum_curves(spec, samples=args.samples,
                                 alphas=[suggested["optimal_1_component"]])
        runs = plateaus(curves)
    crit = spec.critical_alphas
    ui.out(f"{args.input}: {spec.n_points} points, {len(crit)} critical alphas from "
           f"{crit[0]:.6g} to {crit[-1]:.6g}")
    ui.out("suggested alphas:")
    ui.out(f"  {suggested['optimal_1_component']:.6g}  smallest alpha with one solid "
           "component and no point left out (CGAL's optimal alpha)")
    ui.out(f"  {suggested['all_points_on_shape']:.6g}  smallest alpha with no isolated or "
           "singular point")
    for r in runs:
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
                "suggested": suggested, "plateaus": runs,
                "curves": {"alpha": a, "volume": curves["volume"],
                           "n_components": curves["n_components"],
                           "betti": curves["betti"]},
                "timings_s": dict(ui.timings)}
        _save("JSON", lambda: _write_json(js, data), js)
        ui.out(f"curves -> {js}")
    if crit_out is not None:
        def dump() -> None:
            if crit_out.suffix.lower() == ".npy":
                with atomic_write(crit_out, "wb") as fh:
                    np.save(fh, np.asarray(crit))
            else:
                with atomic_write(crit_out, "w") as fh:
                    fh.write("\n".join(f"{v:.17g}" for v in crit.tolist()) + "\n")
        _save("critical alphas", dump, crit_out)
        ui.out(f"critical alphas -> {crit_out}")
    if png is not None:
        marks = {"optimal": suggested["optimal_1_component"]}
        with ui.stage("png", f"drawing {png}"):
            _save("picture", lambda: plot_spectrum(spec, png, marks=marks,
                                                   samples=args.samples), png)
        ui.out(f"picture -> {png}")
    return EXIT_OK


# ============================================================================ contains
def cmd_contains(args: argparse.Namespace, ui: _UI) -> int:
    src, qfile = Path(args.shape_input), Path(args.queries)
    out = Path(args.output) if args.output else None
    _check_output(out, POINT_WRITE_FORMATS, "result", [src, qfile])
    points, _ = _load(src, ui)
    queries, _ = _load(qfile, ui)
    spec = _spectrum(points, args.shape_input, args.backend, ui)
    alpha, _source = _resolve_alphas(spec, points, [args.alpha], 1, ui)[0]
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
    if args.points:
        points, _ = _load(Path(args.points), ui)
        what = f"points from {args.points}"
    else:
        points, what = demo.sample_tori(args.n, seed=args.seed)
    spec = _spectrum(points, "demo points", args.backend, ui)
    written: list[Path] = []
    line = demo.membership_line()
    for name, rows in (("points.npy", points), ("line.csv", line)):
        target = outdir / name
        _save("points", partial(write_points, target, rows), target)
        written.append(target)

    results: dict[float, dict[str, Any]] = {}
    shapes = []
    for alpha in demo.DEMO_ALPHAS:
        shape = spec.at(alpha)
        shapes.append(shape)
        with ui.stage("mesh", f"mesh at alpha {alpha:g}"):
            mesh = shape.mesh()
        with ui.stage("measures", f"measures at alpha {alpha:g}"):
            entry = _shape_summary(shape, mesh)
            entry["line_inside"] = shape.contains(line)
        ply, off = outdir / f"shape_alpha{alpha:g}.ply", outdir / f"shape_alpha{alpha:g}.off"
        with ui.stage("write", f"writing meshes at alpha {alpha:g}"):
            _save("mesh", partial(write_ply, ply, mesh), ply)
            _save("mesh", partial(write_off, off, shape.mesh(mode="general", manifold=False)),
                  off)
        written += [ply, off]
        entry["files"] = {"ply": ply, "off": off}
        results[alpha] = entry

    for text in demo.comparison_lines(what, spec.n_points, spec.backend, results):
        ui.out(text)
    if pictures:
        with ui.stage("png", "drawing the pictures"):
            for alpha, shape in zip(demo.DEMO_ALPHAS, shapes, strict=True):
                target = outdir / f"shape_alpha{alpha:g}.png"
                _save("picture", partial(plot_shape, shape, target), target)
                written.append(target)
            target = outdir / "line_membership.png"
            _save("picture", lambda: plot_membership(
                shapes, line, [results[a]["line_inside"] for a in demo.DEMO_ALPHAS], target,
                elev=60, title=f"{demo.LINE_N} points on the line y = -x, z = 0 "
                               f"(x from {demo.LINE_X[0]} to {demo.LINE_X[1]})"), target)
            written.append(target)
            target = outdir / "spectrum.png"
            _save("picture", lambda: plot_spectrum(
                spec, target, marks={f"{a:g}": a for a in demo.DEMO_ALPHAS},
                title=f"alpha spectrum of the two tori ({spec.n_points} points)"), target)
            written.append(target)
    report = outdir / "report.json"
    data: dict[str, Any] = {"tool": f"alphashape3d-plugins {__version__}", "points": what,
            "n_points": spec.n_points, "backend": spec.backend,
            "line": {"x_from": demo.LINE_X[0], "x_to": demo.LINE_X[1], "n": demo.LINE_N,
                     "equation": "y = -x, z = 0", "file": "line.csv"},
            "shapes": [results[a] for a in demo.DEMO_ALPHAS], "paper": demo.PAPER,
            "r_reference": demo.R_REFERENCE, "timings_s": dict(ui.timings)}
    _save("report", lambda: _write_json(report, data), report)
    written.append(report)
    ui.out("")
    ui.out(f"files in {outdir}/:")
    for p in written:
        ui.out(f"  {p.name}")
    ui.out(f"next: alphashape3d compute {outdir / 'points.npy'} --alpha 0.3 -o shape.ply "
           "--report report.json")
    return EXIT_OK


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
    voxel = argparse.ArgumentParser(add_help=False)
    voxel.add_argument("--voxel", type=_length_arg, metavar="SIZE",
                       help="keep one point per voxel of this side first (a length, or "
                            "'0.5x' spacings, or '0.5%%' of the diagonal)")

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
                                   "and R's numbers beside ours; writes the points "
                                   "(points.npy), the query line (line.csv), meshes (PLY, "
                                   "OFF), pictures (PNG) and report.json.")
    p.add_argument("--out", default="alphashape3d-demo", help="output folder "
                   "(default: alphashape3d-demo)")
    p.add_argument("--seed", type=_nonneg_int, default=1, help="seed (>= 0) of the first "
                   "torus; the second uses seed + 1 (default: 1)")
    p.add_argument("--n", type=_positive_int, default=2000, help="points per torus "
                   "(default: 2000)")
    p.add_argument("--points", help="use the points of this file instead of sampling "
                   "(e.g. R's own sample)")
    p.add_argument("--no-png", action="store_true", help="skip the pictures")
    p.set_defaults(func=cmd_demo)

    p = sub.add_parser("compute", parents=[common, backend, voxel],
                       help="alpha shape(s) of a point file: mesh, report, picture",
                       description="Compute the alpha shape of INPUT at one or more alphas: "
                                   "radii (0.3), 'auto' (the smallest alpha with at most "
                                   "--components solid components and every point on it), "
                                   "multiples of the median nearest-neighbour spacing (3x) or "
                                   "percentages of the bounding-box diagonal (1%%, as "
                                   "MeshLab).",
                       epilog="With several alphas, outputs get _alpha<A> before the "
                              "extension (A as %g, or in full where %g would make two names "
                              "alike).")
    p.add_argument("input", help=f"point cloud or mesh file ({readable})")
    p.add_argument("--alpha", "-a", nargs="+", type=_alpha_arg, required=True, metavar="A",
                   help="radius (radii), 'auto', '3x' (spacings) or '1%%' (of the diagonal)")
    p.add_argument("--components", "-k", type=_positive_int, default=1,
                   help="components wanted for --alpha auto (default: 1)")
    p.add_argument("-o", "--output", help="mesh file to write (PLY, OFF, OBJ, STL, GLB)")
    p.add_argument("--mode", choices=("regularized", "general"), default="regularized",
                   help="regularized: the solid's boundary (default); general: also the "
                        "singular triangles")
    p.add_argument("--manifold", action=argparse.BooleanOptionalAction, default=True,
                   help="split non-manifold edges and vertices (default: on)")
    p.add_argument("--summary", action=argparse.BooleanOptionalAction, default=True,
                   help="measure each shape (volume, area, components, Betti numbers, mesh "
                        "checks) for stdout and the report; --no-summary writes the meshes "
                        "only (default: on)")
    p.add_argument("--report", help="JSON report: measures, mesh flags, warnings, timings")
    p.add_argument("--png", help="picture of the shape, coloured by component")
    p.add_argument("--color-by-component", action="store_true",
                   help="colour the mesh's vertices by component (PLY, OBJ, GLB keep them)")
    tiled = p.add_argument_group("tiled computation (out of core, on Dask; extra 'tiled')")
    tiled.add_argument("--tiled", action="store_true",
                       help="compute tile by tile (alphashape3d_plugins.tiled)")
    tiled.add_argument("--workers", type=_positive_int, metavar="N",
                       help="local Dask workers (with --tiled)")
    tiled.add_argument("--scheduler", metavar="ADDRESS",
                       help="address of a running Dask scheduler (with --tiled)")
    tiled.add_argument("--workdir", metavar="DIR",
                       help="folder for the tiles' intermediate files (with --tiled)")
    p.set_defaults(func=cmd_compute)

    p = sub.add_parser("spectrum", parents=[common, backend, voxel],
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
                   help="radius, 'auto', '3x' or '1%%'")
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

    warnings.showwarning = show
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
