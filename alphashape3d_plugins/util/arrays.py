"""Small array idioms used in several modules: read-only views, unique rows, and the keys
computed from index arrays (widened to int64 first: the tables' indices may be int32, and
NumPy 2 keeps ``int32_array * python_int`` in int32, where it wraps past 2**31)."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = ["readonly", "unique_rows", "as_int64", "pair_key", "flat_index", "bounds",
           "kernel_indices"]


def as_int64(a: Any) -> NDArray[np.int64]:
    """``a`` as an int64 array (no copy when it already is one): the one place where index
    arrays of the tables (int32 or int64, see ``backends.contract.index_dtype``) are widened
    before arithmetic that can pass 2**31."""
    return np.asarray(a).astype(np.int64, copy=False)


def pair_key(a: Any, b: Any, n: int) -> NDArray[np.int64]:
    """``a * n + b`` in int64 (a key that orders pairs ``(a, b)`` with ``0 <= b < n``), whatever
    the dtype of ``a`` and ``b``; exact while ``a * n + b < 2**63``."""
    return as_int64(a) * np.int64(n) + as_int64(b)


def flat_index(rows: Any, cols: Any, width: int) -> NDArray[np.int64]:
    """``rows * width + cols`` in int64: the flat position of ``(row, col)`` in a C-contiguous
    ``(.., width)`` table (e.g. ``4 * cell + column`` of the tetrahedra)."""
    return pair_key(rows, cols, width)


def kernel_indices(*arrays: NDArray[np.integer]) -> tuple[NDArray[np.integer], ...]:
    """Index arrays as the compiled kernel takes them, in one dtype: int32 when all are (no
    copy), else int64; C-contiguous (no copy when they are)."""
    if all(a.dtype == np.int32 for a in arrays):
        return tuple(np.ascontiguousarray(a) for a in arrays)
    return tuple(np.ascontiguousarray(a, dtype=np.int64) for a in arrays)


def bounds(x: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Per-column minimum and maximum of an ``(n, k)`` array, one strided pass per column:
    ``x.min(axis=0)`` on a C-contiguous ``(n, 3)`` array runs an inner loop of 3 per row and
    takes ~10x longer (at 1e6 points: 3.7 ms for all six against 67 ms; ``np.ptp`` 87 ms)."""
    lo = np.array([x[:, j].min() for j in range(x.shape[1])])
    hi = np.array([x[:, j].max() for j in range(x.shape[1])])
    return lo, hi


def readonly(a: Any, dtype: Any = None) -> Any:
    """``a`` as a C-contiguous array that cannot be written through; ``None`` stays ``None``.

    Returns a read-only *view*: the caller's array keeps its own flags (freezing it in place
    would make e.g. open3d refuse it later). No copy unless ``dtype`` or the memory layout
    requires one.
    """
    if a is None:
        return None
    arr = np.ascontiguousarray(a, dtype=dtype)
    view = arr.view()
    view.setflags(write=False)
    return view


def unique_rows(x: NDArray) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """Exact unique rows of a 2-D array in first-seen order.

    Parameters
    ----------
    x : ndarray, shape (n, k)

    Returns
    -------
    first : ndarray of int64, shape (u,)
        Row of ``x`` where each unique row first occurs, increasing (``x[first]`` are the unique
        rows in first-seen order).
    inverse : ndarray of int64, shape (n,)
        The unique row of every row: ``x[first][inverse] == x``.

    Notes
    -----
    Rows compare with ``==`` (``-0.0`` equals ``0.0``). float64 rows are first hashed (one
    int64 per row) and the hashes sorted: without two equal hashes there is no duplicate, and
    ``first`` and ``inverse`` are ``arange(n)`` (the common case: 0.12 s instead of the
    lexsort's 0.9 s at 1e5 points on a loaded machine). Otherwise one ``lexsort`` over the
    columns; the unique ids are numbered by first occurrence, so index rows that are sorted stay
    sorted when mapped from unique ids back to rows of ``x``.
    """
    n = len(x)
    if n == 0:
        return np.empty(0, np.int64), np.empty(0, np.int64)
    if x.dtype == np.float64 and x.shape[1:] == (3,) and not _may_have_duplicates(x):
        ident = np.arange(n, dtype=np.int64)
        return ident, ident
    order = np.lexsort(x.T[::-1])
    srt = x[order]
    new = np.ones(n, dtype=bool)
    new[1:] = (srt[1:] != srt[:-1]).any(axis=1)
    del srt
    group = np.cumsum(new) - 1
    inverse = np.empty(n, dtype=np.int64)
    inverse[order] = group
    rep = order[new].astype(np.int64)
    perm = np.argsort(rep)
    rank = np.empty_like(perm)
    rank[perm] = np.arange(len(perm))
    return rep[perm], rank[inverse]


_HASH = np.array([0x9E3779B97F4A7C15, 0xC2B2AE3D27D4EB4F, 0x165667B19E3779F9], dtype=np.uint64)


def _may_have_duplicates(x: NDArray[np.float64]) -> bool:
    """For (n, 3) float64 rows: False only when no two rows are equal (equal rows have equal
    hashes; -0.0 and 0.0 get the same bits first). A hash collision only sends the caller to
    the exact path."""
    bits = (x + 0.0).view(np.uint64)  # + 0.0 turns -0.0 into 0.0
    with np.errstate(over="ignore"):
        h = bits[:, 0] * _HASH[0]
        h ^= bits[:, 1] * _HASH[1]
        h ^= bits[:, 2] * _HASH[2]
    h.sort()
    return bool((h[1:] == h[:-1]).any())
