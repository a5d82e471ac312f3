"""NPY (NumPy arrays): ``(n, 3)`` numbers or a structured array with x, y, z; read and write.

The header is read and checked against the file size before the data; pickles are never
loaded.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..util.files import atomic_write
from ._common import FileFormat, _Bad

__all__ = ["read_npy", "write_npy", "FORMATS"]


def read_npy(path: Path, size: int) -> tuple[NDArray[np.float64], dict[str, Any]]:
    """Points of an ``.npy`` file (the reader behind ``read_points``)."""
    fmt = np.lib.format
    with open(path, "rb") as fh:
        try:
            version = fmt.read_magic(fh)
            if version == (1, 0):
                shape, fortran, dtype = fmt.read_array_header_1_0(fh)
            else:
                shape, fortran, dtype = fmt.read_array_header_2_0(fh)
        except ValueError as exc:
            raise _Bad(f"is not a NumPy .npy file ({exc})") from None
        start = fh.tell()
        if dtype.hasobject:
            raise _Bad("NPY array holds Python objects (pickles are never loaded)")
        need = int(np.prod(shape, dtype=np.int64)) * dtype.itemsize
        if start + need > size:
            raise _Bad(f"NPY header claims shape {shape} of {dtype} ({need} bytes), but only "
                       f"{size - start} bytes follow (truncated file)")
        arr = np.fromfile(fh, dtype=dtype, count=int(np.prod(shape, dtype=np.int64)))
    arr = arr.reshape(shape, order="F" if fortran else "C")
    if arr.dtype.names and {"x", "y", "z"} <= set(arr.dtype.names):
        arr = np.stack([arr["x"], arr["y"], arr["z"]], axis=-1)
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise _Bad(f"NPY array has shape {arr.shape}, expected (n, 3) points")
    if not (np.issubdtype(arr.dtype, np.integer) or np.issubdtype(arr.dtype, np.floating)):
        raise _Bad(f"NPY array has dtype {arr.dtype}, expected numbers")
    return np.ascontiguousarray(arr, dtype=np.float64), {"format": "npy"}


def write_npy(path: str | os.PathLike[str], points: NDArray[Any],
              columns: dict[str, NDArray[Any]] | None = None) -> Path:
    """Write points as ``.npy``: ``(n, 3)`` float64, or a structured array with the columns.

    Written atomically (:func:`~alphashape3d_plugins.util.files.atomic_write`).
    """
    pts = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    cols = dict(columns or {})
    arr: NDArray[Any]
    if cols:
        dt = [("x", "<f8"), ("y", "<f8"), ("z", "<f8")] + [
            (k, np.asarray(c).dtype.str) for k, c in cols.items()]
        arr = np.zeros(len(pts), dtype=dt)
        arr["x"], arr["y"], arr["z"] = pts.T
        for k, c in cols.items():
            arr[k] = c
    else:
        arr = pts
    with atomic_write(path, "wb") as fh:
        np.save(fh, arr, allow_pickle=False)
    return Path(path)


#: Registry entries of this module (see :data:`alphashape3d_plugins.io.FORMATS`).
FORMATS = (FileFormat("npy", (".npy",), read=read_npy, write_points=write_npy),)
