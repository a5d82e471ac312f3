"""One door for input: point arrays and alpha values are validated and normalised here."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = ["as_points", "check_alpha", "check_alphas", "as_queries"]


def _to_array(points: Any) -> Any:
    """Accept arrays, sequences and objects of the supported ecosystems (duck-typed)."""
    if isinstance(points, np.ndarray):
        return points
    # Host objects (open3d, trimesh, pymeshlab, pyvista): convert/hosts.py decides, the
    # adapters read them. Imported here, upward on purpose: the door must not know the hosts.
    from .convert import host_of

    host = host_of(points)
    return points if host is None else host.points(points)


def as_points(points: Any, *, min_points: int = 4, name: str = "points") -> NDArray[np.float64]:
    """Return ``points`` as a C-contiguous ``(n, 3)`` float64 array, or raise ``ValueError``.

    Parameters
    ----------
    points : array_like, shape (n, 3), or an open3d / trimesh / pymeshlab point cloud or mesh
        Coordinates. Integer and float32 input is converted to float64.
    min_points : int
        The smallest accepted ``n``.

    Raises
    ------
    ValueError
        Wrong shape, fewer than ``min_points`` rows, NaN or infinite coordinates, or data that
        cannot be read as numbers.
    """
    raw = _to_array(points)
    try:
        arr = np.asarray(raw)
    except (TypeError, ValueError) as exc:  # ragged sequences
        raise ValueError(f"{name} must be an (n, 3) array of numbers: {exc}") from None
    if arr.dtype == object or not (
        np.issubdtype(arr.dtype, np.number) or arr.dtype == np.bool_
    ):
        raise ValueError(f"{name} must be numeric, got dtype {arr.dtype}")
    if np.issubdtype(arr.dtype, np.complexfloating):
        raise ValueError(f"{name} must be real, got dtype {arr.dtype}")
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise ValueError(f"{name} must have shape (n, 3), got shape {arr.shape}")
    if arr.shape[0] < min_points:
        raise ValueError(
            f"{name} needs at least {min_points} points for a 3D alpha shape, got {arr.shape[0]}"
        )
    out = np.ascontiguousarray(arr, dtype=np.float64)
    finite = np.isfinite(out).all(axis=1)
    if not finite.all():
        bad = np.flatnonzero(~finite)
        raise ValueError(
            f"{name} contains NaN or infinite coordinates in {bad.size} row(s), "
            f"first at row {bad[0]}: remove or repair them first"
        )
    return out


def as_queries(points: Any) -> NDArray[np.float64]:
    """Query points: like :func:`as_points` but any number of rows (also 0) and ``(3,)``."""
    arr = np.asarray(_to_array(points), dtype=np.float64) if not isinstance(
        points, np.ndarray) else points.astype(np.float64, copy=False)
    if arr.ndim == 1 and arr.shape == (3,):
        arr = arr[None, :]
    if arr.ndim == 2 and arr.shape[0] == 0:
        return np.empty((0, 3))
    return as_points(arr, min_points=0, name="query points")


def check_alpha(alpha: Any) -> float:
    """Return ``alpha`` as a positive finite float (a radius), or raise ``ValueError``."""
    if isinstance(alpha, (bool, np.bool_, str, bytes)):
        raise ValueError(f"alpha must be a positive number (a radius), got {alpha!r}")
    try:
        value = float(alpha)
    except (TypeError, ValueError):
        raise ValueError(f"alpha must be a positive number (a radius), got {alpha!r}") from None
    if not math.isfinite(value) or value <= 0:
        raise ValueError(f"alpha must be a positive finite radius, got {value!r}")
    return value


def check_alphas(alphas: Any) -> NDArray[np.float64]:
    """Return ``alphas`` as a 1-D float64 array of positive finite radii, or raise."""
    raw = np.atleast_1d(np.asarray(alphas, dtype=object))
    if any(isinstance(a, (bool, np.bool_, str, bytes)) for a in raw.ravel()[:10_000]):
        raise ValueError(f"alphas must be positive numbers (radii), got {alphas!r}")
    try:
        arr = np.atleast_1d(np.asarray(alphas, dtype=np.float64))
    except (TypeError, ValueError):
        raise ValueError(f"alphas must be positive numbers (radii), got {alphas!r}") from None
    if arr.ndim != 1:
        raise ValueError(f"alphas must be a scalar or a 1-D sequence, got shape {arr.shape}")
    if not (np.isfinite(arr).all() and (arr > 0).all()):
        raise ValueError(f"every alpha must be a positive finite radius, got {arr.tolist()}")
    return arr
