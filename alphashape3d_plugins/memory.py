"""Peak memory of an alpha spectrum: a measured linear model, and a check before computing.

Building :class:`~alphashape3d_plugins.AlphaSpectrum` for ``n`` points holds the Delaunay
triangulation (about 6.5 tetrahedra per point in 3D) and every table of the spectrum at once;
its peak resident memory grows linearly with ``n``. :func:`estimate_peak_memory` gives that
peak from a model fitted to measurements (:func:`measure_peak_memory`, run in fresh
subprocesses by ``benchmarks/bench_memory.py``); :func:`check_memory` compares it with the
memory the machine has free and raises *before* a computation that cannot fit, instead of
letting the machine swap or the kernel's OOM killer end the process.

The model
---------
``peak(n) = intercept + slope * n`` bytes above the resident memory of the process before the
call, fitted by least squares on n = 25 000 .. 200 000 for two clouds, uniform random points
and an integer grid jittered by 1e-7 (near-degenerate: more slivers, extended-precision
radii), and taken as the envelope of both. Measured on x86-64 Linux, Python 3.11, numpy 2.4,
scipy 1.17, with the tables' int32 index columns (``backends.contract.index_dtype``; past
2**31 - 1 cells or triangles they are int64 and the cgal slope is about 2100 bytes per point);
see ``docs/robustness.md`` for the numbers and ``benchmarks/bench_memory.py`` to refit.
Only the construction is modelled: meshes and measures at one alpha allocate a fraction of it.
"""

from __future__ import annotations

import json
import logging
import os
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import numpy as np

__all__ = [
    "MemoryModel", "MODELS", "InsufficientMemoryError", "estimate_peak_memory",
    "available_memory", "check_memory", "measure_peak_memory", "fit_model",
]

log = logging.getLogger(__name__)

MemoryBackend = Literal["scipy", "cgal"]


@dataclass(frozen=True)
class MemoryModel:
    """``peak(n) = intercept + slope * n`` bytes; ``measured`` says whether it was fitted on
    this backend (False: borrowed from another backend, see :data:`MODELS`)."""

    intercept: float
    slope: float
    measured: bool
    note: str = ""

    def __call__(self, n: int) -> int:
        return int(np.ceil(self.intercept + self.slope * n))


#: Fitted models, per backend (bytes; see the module docstring and docs/robustness.md).
MODELS: dict[str, MemoryModel] = {
    # Measured slopes (2026-12-22, int32 table indices): 3880 B/point (uniform), 5130 B/point
    # (grid jittered by 1e-7; the peak is qhull's and the int64 work arrays, which int32
    # tables do not change); the model is their envelope and bounds all eight samples.
    "scipy": MemoryModel(intercept=8.5e6, slope=5300.0, measured=True,
                         note="envelope of uniform and jittered-grid clouds, n = 24e3 .. 2e5"),
    # Measured slopes: 1425 B/point (uniform), 1478 B/point (jittered grid) with int32 index
    # columns (2085 B/point with int64, before issue 14); bounds 1e6 uniform (1363 MiB) too.
    "cgal": MemoryModel(intercept=2.0e6, slope=1500.0, measured=True,
                        note="envelope of uniform and jittered-grid clouds, n = 24e3 .. 2e5"),
}

#: Fraction of the available memory a computation may plan to use.
SAFETY_FRACTION = 0.9


class InsufficientMemoryError(ValueError, MemoryError):
    """The computation would not fit in the available memory (a ``ValueError`` and a
    ``MemoryError``: catch either)."""


def _check_backend(backend: str) -> str:
    if backend not in MODELS:
        raise ValueError(f"backend must be one of {tuple(MODELS)}, got {backend!r}")
    return backend


def estimate_peak_memory(n: int, *, backend: MemoryBackend = "scipy") -> int:
    """Peak memory, in bytes, that ``AlphaSpectrum`` of ``n`` points adds to the process.

    Parameters
    ----------
    n : int
        Number of (distinct) points, >= 0.
    backend : {"scipy", "cgal"}
        The backend that will build the spectrum (a resolved name, not ``"auto"``).

    Returns
    -------
    int
        The estimate from :data:`MODELS` (linear in ``n``).

    Raises
    ------
    ValueError
        Negative ``n`` or an unknown backend.

    Examples
    --------
    >>> from alphashape3d_plugins.memory import estimate_peak_memory
    >>> estimate_peak_memory(1_000_000) > estimate_peak_memory(100_000) > 0
    True
    """
    if int(n) != n or n < 0:
        raise ValueError(f"n must be a non-negative integer, got {n!r}")
    return MODELS[_check_backend(backend)](int(n))


def _read_int(path: str) -> int | None:
    try:
        text = Path(path).read_text().strip()
    except OSError:
        return None
    return int(text) if text.isdigit() else None


def available_memory() -> int | None:
    """Bytes this process can still allocate without swapping: ``MemAvailable`` of
    ``/proc/meminfo``, lowered to the cgroup (v2) limit minus its usage when the process runs
    in a memory-limited container. None where neither can be read (not Linux)."""
    avail: int | None = None
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    avail = int(line.split()[1]) * 1024
                    break
    except OSError:
        pass
    limit = _read_int("/sys/fs/cgroup/memory.max")  # "max" (no limit) reads as None
    used = _read_int("/sys/fs/cgroup/memory.current")
    if limit is not None and used is not None:
        room = max(limit - used, 0)
        avail = room if avail is None else min(avail, room)
    return avail


def _fmt(nbytes: float) -> str:
    return f"{nbytes / 2**30:.2f} GiB" if nbytes >= 2**30 else f"{nbytes / 2**20:.0f} MiB"


def check_memory(n: int, backend: MemoryBackend = "scipy", *, available: int | None = None,
                 fraction: float = SAFETY_FRACTION, model: MemoryModel | None = None) -> int:
    """Raise before building a spectrum of ``n`` points that cannot fit in memory.

    Parameters
    ----------
    n : int
        Number of distinct points.
    backend : {"scipy", "cgal"}
        The resolved backend.
    available : int, optional
        Bytes available; default :func:`available_memory`. When unknown, nothing is checked.
    fraction : float
        The estimate must stay below ``fraction * available``.
    model : MemoryModel, optional
        The backend's model (the registry passes it); default ``MODELS[backend]``.

    Returns
    -------
    int
        The estimate, in bytes.

    Raises
    ------
    InsufficientMemoryError
        (a ``ValueError`` and a ``MemoryError``) when the estimate exceeds
        ``fraction * available``; the message gives both numbers.
    """
    need = model(int(n)) if model is not None else estimate_peak_memory(n, backend=backend)
    avail = available_memory() if available is None else int(available)
    if avail is None:
        log.debug("available memory unknown: not checking the %s estimate", _fmt(need))
        return need
    if need > fraction * avail:
        raise InsufficientMemoryError(
            f"an alpha spectrum of {n} points (backend {backend!r}) needs about {_fmt(need)} "
            f"at its peak, but only {_fmt(avail)} is available (MemAvailable / cgroup limit): "
            "use fewer points (e.g. voxel-downsample the cloud) or free memory first"
        )
    return need


# ---------------------------------------------------------------------- measuring the model
_PROBE = r"""
import json, resource, sys, warnings
import numpy as np
warnings.simplefilter("ignore")
from alphashape3d_plugins import AlphaSpectrum
n, backend, kind, seed = int(sys.argv[1]), sys.argv[2], sys.argv[3], int(sys.argv[4])
rng = np.random.default_rng(seed)
if kind == "grid":
    k = int(round(n ** (1 / 3)))
    g = np.stack(np.meshgrid(*[np.arange(float(k))] * 3, indexing="ij"), -1).reshape(-1, 3)
    pts = g + rng.normal(scale=1e-7, size=g.shape)
else:
    pts = rng.random((n, 3))
AlphaSpectrum(rng.random((50, 3)), backend=backend)   # warm up: imports, first allocations
def rss():
    with open("/proc/self/statm") as fh:
        return int(fh.read().split()[1]) * resource.getpagesize()
def hwm():  # peak RSS since the last reset, bytes (Linux >= 4.0), else None
    try:
        with open("/proc/self/status") as fh:
            return next(int(l.split()[1]) * 1024 for l in fh if l.startswith("VmHWM:"))
    except (OSError, StopIteration):
        return None
try:  # reset the high-water mark, so that the call's own peak is measured
    with open("/proc/self/clear_refs", "w") as fh:
        fh.write("5")
    reset = True
except OSError:
    reset = False
before_rss = rss()
before_max = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
spec = AlphaSpectrum(pts, backend=backend)
after_max = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
peak_hwm = hwm() if reset else None
if peak_hwm is not None:
    peak = peak_hwm - before_rss
else:
    peak = after_max - before_rss if after_max > before_max else None
print(json.dumps({"n": len(pts), "backend": backend, "kind": kind,
                  "tetrahedra": len(spec.tetrahedra), "before_rss": before_rss,
                  "before_maxrss": before_max, "peak_maxrss": after_max,
                  "peak_hwm": peak_hwm, "peak": peak, "after_rss": rss() - before_rss}))
"""


def measure_peak_memory(n: int, *, backend: MemoryBackend = "scipy",
                        kind: Literal["uniform", "grid"] = "uniform", seed: int = 0,
                        timeout: float = 3600.0) -> dict[str, object]:
    """Build ``AlphaSpectrum`` of ``n`` points in a fresh Python process and report its peak.

    The child resets its resident-memory high-water mark (``/proc/self/clear_refs``),
    records its resident memory before the call (``/proc/self/statm``) and the high-water
    mark after it (``VmHWM``; where it cannot be reset, ``getrusage().ru_maxrss``): ``peak``
    is their difference, every allocation counted (numpy, qhull, the compiled kernel).

    Parameters
    ----------
    n : int
        Number of points (``kind="grid"``: the nearest cube, jittered by 1e-7).
    backend : {"scipy", "cgal"}
    kind : {"uniform", "grid"}
    seed : int

    Returns
    -------
    dict
        ``n``, ``backend``, ``kind``, ``tetrahedra``, ``peak`` (bytes), ``after_rss`` (bytes
        the spectrum keeps), and the raw readings.
    """
    _check_backend(backend)
    env = dict(os.environ)
    root = str(Path(__file__).resolve().parents[1])
    env["PYTHONPATH"] = root + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
    out = subprocess.run([sys.executable, "-c", _PROBE, str(int(n)), backend, kind, str(seed)],
                         capture_output=True, text=True, env=env, timeout=timeout, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def fit_model(samples: list[dict[str, object]]) -> MemoryModel:
    """Least-squares line through ``(n, peak)`` of the samples, then raised so that it bounds
    every sample (the intercept absorbs the largest residual)."""
    n = np.array([s["n"] for s in samples], dtype=float)
    peak = np.array([s["peak"] for s in samples], dtype=float)
    if len(np.unique(n)) < 2:
        raise ValueError("fitting a line needs samples at two or more sizes n")
    slope, intercept = np.polyfit(n, peak, 1)
    intercept += max(float((peak - (intercept + slope * n)).max()), 0.0)
    return MemoryModel(intercept=float(intercept), slope=float(slope), measured=True,
                       note=f"fitted on n = {int(n.min())} .. {int(n.max())}")
