"""LAS / LAZ (ASPRS LiDAR point clouds): read through laspy (extra ``las``)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..util.optional import require
from ._common import FileFormat, _Bad

__all__ = ["read_las", "FORMATS"]


def read_las(path: Path, size: int) -> tuple[NDArray[np.float64], dict[str, Any]]:
    """Points (scaled coordinates), colours in [0, 1] and intensity of a LAS / LAZ file.

    The header is read first (``laspy.open``); for uncompressed LAS its point count is checked
    against the file size before the points are read.
    """
    laspy = require("laspy", extra="las")
    try:
        with laspy.open(str(path)) as reader:
            header = reader.header
            n = int(header.point_count)
            if path.suffix.lower() == ".las":
                need = int(header.offset_to_point_data) + n * int(
                    header.point_format.size)
                if need > size:
                    raise _Bad(f"LAS header promises {n} points ({need} bytes), but the file "
                               f"has {size} bytes (truncated file)")
            las = reader.read()
    except _Bad:
        raise
    except Exception as exc:  # laspy raises its own LaspyException and plain errors
        raise _Bad(f"cannot be read as LAS/LAZ: {exc}") from None
    points = np.stack([np.asarray(las.x), np.asarray(las.y), np.asarray(las.z)], axis=1)
    attrs: dict[str, Any] = {"format": path.suffix.lower().lstrip(".")}
    dims = set(las.point_format.dimension_names)
    if {"red", "green", "blue"} <= dims:
        rgb = np.stack([np.asarray(las.red), np.asarray(las.green), np.asarray(las.blue)], 1)
        attrs["colors"] = rgb / (65535.0 if rgb.max(initial=0) > 255 else 255.0)
    if "intensity" in dims:
        attrs["intensity"] = np.asarray(las.intensity)
    return np.ascontiguousarray(points, dtype=np.float64), attrs


#: Registry entries of this module (see :data:`alphashape3d_plugins.io.FORMATS`).
FORMATS = (FileFormat("las", (".las", ".laz"), read=read_las, extra="las"),)
