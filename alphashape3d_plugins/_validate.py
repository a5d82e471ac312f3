"""One door for input: point arrays, query points, alpha values and small numeric arguments
are validated and normalised here, with ``ValueError``s that name the argument, what was
expected and what arrived."""

from __future__ import annotations

import math
import numbers
import sys
import warnings
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .tolerances import TOL

__all__ = ["as_points", "as_queries", "check_alpha", "check_alphas", "check_eps",
           "check_count", "PrecisionWarning"]

#: Integers above this are not all representable in float64 (2**53).
_FLOAT_EXACT_INT = 2 ** 53


class PrecisionWarning(UserWarning):
    """Input that float64 cannot hold exactly (int64 beyond 2**53, long double) was rounded."""


def _to_array(points: Any) -> Any:
    """Accept arrays, sequences and objects of the supported ecosystems (duck-typed)."""
    if isinstance(points, np.ndarray):
        return points
    # Host objects (open3d, trimesh, pymeshlab, pyvista): convert/hosts.py decides, the
    # adapters read them. Imported here, upward on purpose: the door must not know the hosts.
    from .convert import host_of

    host = host_of(points)
    return points if host is None else host.points(points)


def _as_numeric(raw: Any, name: str) -> NDArray:
    """``raw`` as an ndarray of real numbers (bool and integer included), or raise."""
    # (numpy imports numpy.ma on first use of np.ma, ~10 ms: an array cannot be masked
    # before numpy.ma is loaded)
    ma = sys.modules.get("numpy.ma")
    if ma is not None and isinstance(raw, ma.MaskedArray):
        raise ValueError(f"{name} must be a plain array, got a masked array: fill or drop the "
                         "masked rows first (e.g. arr[~arr.mask.any(axis=1)].data)")
    try:
        arr = np.asarray(raw)
    except (TypeError, ValueError) as exc:  # ragged sequences
        raise ValueError(f"{name} must be an (n, 3) array of numbers: {exc}") from None
    if arr.dtype == object:
        raise ValueError(f"{name} must be numeric, got dtype object (ragged rows or "
                         "non-numbers?)")
    if np.issubdtype(arr.dtype, np.complexfloating):
        raise ValueError(f"{name} must be real, got dtype {arr.dtype}")
    if arr.dtype.kind not in "biuf":  # timedelta64 ('m') and datetime64 ('M') are numbers
        raise ValueError(f"{name} must be numeric (int or float), got dtype {arr.dtype}")
    return arr


def _warn_precision(arr: NDArray, name: str) -> None:
    if arr.dtype.kind in "iu" and arr.dtype.itemsize >= 8 and arr.size:
        big = max(abs(int(arr.min())), abs(int(arr.max())))
        if big > _FLOAT_EXACT_INT:
            warnings.warn(f"{name}: integers up to {big} exceed 2**53 and are rounded to "
                          "float64 (subtract an offset first to keep them exact)",
                          PrecisionWarning, stacklevel=4)
    elif arr.dtype.kind == "f" and arr.dtype.itemsize > 8:
        warnings.warn(f"{name}: {arr.dtype} input is rounded to float64 (the computation is "
                      "in float64)", PrecisionWarning, stacklevel=4)


def as_points(points: Any, *, min_points: int = 4, name: str = "points",
              check_rows: Callable[[int], None] | None = None) -> NDArray[np.float64]:
    """Return ``points`` as a C-contiguous ``(n, 3)`` float64 array, or raise ``ValueError``.

    Parameters
    ----------
    points : array_like, shape (n, 3), or an open3d / trimesh / pymeshlab point cloud or mesh
        Coordinates. Integer, bool and float32 input is converted to float64; int64 beyond
        2**53 and long double input are rounded with a :class:`PrecisionWarning`.
    min_points : int
        The smallest accepted ``n``.
    check_rows : callable, optional
        Called with ``n`` once the shape is known and before anything is converted or copied
        (the memory bound).

    Raises
    ------
    ValueError
        Wrong shape, fewer than ``min_points`` rows, NaN or infinite coordinates, or data that
        are not real numbers (complex, str, object, timedelta, datetime, masked arrays).
    """
    arr = _as_numeric(_to_array(points), name)
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise ValueError(f"{name} must have shape (n, 3), got shape {arr.shape}")
    if arr.shape[0] < min_points:
        raise ValueError(
            f"{name} needs at least {min_points} points for a 3D alpha shape, got {arr.shape[0]}"
        )
    if check_rows is not None:
        check_rows(arr.shape[0])
    _warn_precision(arr, name)
    out = np.ascontiguousarray(arr, dtype=np.float64)
    if not np.isfinite(out).all():
        finite = np.isfinite(out).all(axis=1)
        bad = np.flatnonzero(~finite)
        raise ValueError(
            f"{name} contains NaN or infinite coordinates in {bad.size} row(s), "
            f"first at row {bad[0]}: remove or repair them first"
        )
    return out


def as_queries(points: Any) -> NDArray[np.float64]:
    """Query points, validated as strictly as :func:`as_points`: any number of rows (also 0),
    and a single point of shape ``(3,)``.

    Raises
    ------
    ValueError
        As :func:`as_points`: wrong shape, NaN / inf, complex, str, object, timedelta,
        masked arrays, ragged rows.
    """
    arr = _as_numeric(_to_array(points), "query points")
    if arr.ndim == 1 and arr.shape == (3,):
        arr = arr[None, :]
    if (arr.ndim == 2 and arr.shape[0] == 0 and arr.shape[1] in (0, 3)) or arr.shape == (0,):
        return np.empty((0, 3))
    return as_points(arr, min_points=0, name="query points")


def check_alpha(alpha: Any) -> float:
    """Return ``alpha`` as a positive finite float (a radius), or raise ``ValueError``.

    Accepts real numbers (Python, numpy scalars, 0-d arrays); refuses bool, str, bytes,
    complex, NaN, inf, values <= 0 and integers too large for a float (``10**400``).
    """
    if isinstance(alpha, np.ndarray) and alpha.ndim == 0:
        alpha = alpha[()]
    if isinstance(alpha, (bool, np.bool_)) or not isinstance(alpha, numbers.Real):
        raise ValueError(f"alpha must be a positive number (a radius), got {alpha!r}")
    try:
        value = float(alpha)
    except (TypeError, ValueError, OverflowError):
        raise ValueError(f"alpha must be a positive finite radius, got an {type(alpha).__name__}"
                         " too large for a float") from None
    if not math.isfinite(value) or value <= 0:
        raise ValueError(f"alpha must be a positive finite radius, got {value!r}")
    return value


def check_alphas(alphas: Any) -> NDArray[np.float64]:
    """Return ``alphas`` as a 1-D float64 array of positive finite radii, or raise."""
    if isinstance(alphas, np.ndarray) and alphas.dtype.kind in "iuf":
        arr = np.atleast_1d(alphas.astype(np.float64))
    else:
        raw = np.atleast_1d(np.asarray(alphas, dtype=object))
        if raw.ndim != 1:
            raise ValueError(f"alphas must be a scalar or a 1-D sequence, got shape "
                             f"{raw.shape}")
        arr = np.array([check_alpha(a) for a in raw], dtype=np.float64) if raw.size else (
            np.empty(0))
    if arr.ndim != 1:
        raise ValueError(f"alphas must be a scalar or a 1-D sequence, got shape {arr.shape}")
    if not (np.isfinite(arr).all() and (arr > 0).all()):
        raise ValueError(f"every alpha must be a positive finite radius, got {arr.tolist()}")
    return arr


def check_count(value: Any, name: str, *, minimum: int = 1) -> int:
    """Return ``value`` as an ``int >= minimum``; refuse bool, float (also 1.0), str, NaN."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Integral):
        raise ValueError(f"{name} must be an integer >= {minimum}, got {value!r}")
    if int(value) < minimum:
        raise ValueError(f"{name} must be an integer >= {minimum}, got {value!r}")
    return int(value)


def check_eps(eps: Any) -> float:
    """The relative size of R's perturbation: a finite float in (0, ``TOL.perturb_eps_max``]."""
    if isinstance(eps, (bool, np.bool_)) or not isinstance(eps, numbers.Real):
        raise ValueError(f"eps must be a positive number (relative jitter), got {eps!r}")
    value = float(eps)
    if not (math.isfinite(value) and 0 < value <= TOL.perturb_eps_max):
        raise ValueError(f"eps must be a relative jitter in (0, {TOL.perturb_eps_max:g}], "
                         f"got {eps!r}")
    return value
