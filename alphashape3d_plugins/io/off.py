"""OFF (Object File Format, R's and Geomview's exchange format): ASCII, read and write.

OFF, COFF, NOFF, CNOFF; polygons are fan-triangulated. The header's counts are checked
against the file size before the body is read, then the body in bounded batches of lines.
"""

from __future__ import annotations

import logging
import os
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from ..util.files import atomic_write
from ._common import (
    FileFormat,
    _Bad,
    batches,
    check_faces,
    colors01,
    data_lines,
    format_rows,
    mesh_arrays,
    polygon_lines,
    stack_tables,
    table,
)

if TYPE_CHECKING:
    from ..mesh import TriangleMesh

__all__ = ["read_off", "write_off", "FORMATS"]

log = logging.getLogger(__name__)

_KEYS = {"OFF": (0, 0), "COFF": (0, 1), "NOFF": (1, 0), "CNOFF": (1, 1), "NCOFF": (1, 1),
         "STOFF": (0, 0)}
_MIN_VERTEX_LINE = 6  # "0 0 0\n"
_MIN_FACE_LINE = 2  # "0\n"


def read_off(path: Path, size: int) -> tuple[NDArray[np.float64], dict[str, Any]]:
    """Points and attributes of an ASCII OFF file (the reader behind ``read_points``)."""
    with open(path, "rb") as fh:
        lines = data_lines(fh, "OFF")
        first = next(lines, None)
        if first is None:
            raise _Bad("holds only comments or blank lines")
        head = first.split()
        key = head[0].upper()
        if key not in _KEYS:
            if key.endswith("OFF"):
                raise _Bad(f"OFF variant {head[0]!r} is not supported (OFF, COFF, NOFF, "
                           "CNOFF are)")
            raise _Bad("is not an OFF file (it does not start with 'OFF')")
        if len(head) > 1 and head[1].upper() == "BINARY":
            raise _Bad("binary OFF is not supported: save it as ASCII OFF or PLY")
        has_normals, has_colors = _KEYS[key]
        counts = head[1:]
        if not counts:
            nxt = next(lines, None)
            if nxt is None:
                raise _Bad("OFF header has no counts line (truncated file)")
            counts = nxt.split()
        try:
            nv, nf = int(counts[0]), int(counts[1])
        except (ValueError, IndexError):
            raise _Bad(f"OFF counts line should be 'vertices faces edges', got "
                       f"{' '.join(counts)!r}") from None
        if nv < 0 or nf < 0:
            raise _Bad(f"OFF counts are negative: {nv} vertices, {nf} faces")
        if nv * _MIN_VERTEX_LINE + nf * _MIN_FACE_LINE > size:
            raise _Bad(f"OFF header promises {nv} vertices and {nf} faces, but the file has "
                       f"only {size} bytes (truncated file or wrong counts)")
        parts = []
        got_v = 0
        for rows in batches(lines, nv):
            got_v += len(rows)
            parts.append(table(rows, "OFF vertex lines"))
        tris = []
        got_f = 0
        if got_v == nv:
            for rows in batches(lines, nf):
                got_f += len(rows)
                tris.append(polygon_lines(rows, "OFF face")[0])
        if got_v + got_f < nv + nf:
            raise _Bad(f"OFF header promises {nv} vertices and {nf} faces, but only "
                       f"{got_v + got_f} data lines follow (truncated file or wrong counts)")
        extra = sum(1 for _ in lines)
    if extra:
        log.warning("%s: %d lines after the %d vertices and %d faces the header promises are "
                    "ignored", path, extra, nv, nf)
    tab = stack_tables(parts) if parts else np.empty((0, 3))
    if nv and tab.shape[1] < 3:
        raise _Bad(f"OFF vertex lines have {tab.shape[1]} values, need x y z: "
                   "wrong counts in the header?")
    points = np.ascontiguousarray(tab[:, :3]) if nv else np.empty((0, 3))
    attrs: dict[str, Any] = {"format": key.lower()}
    width = 3 + 3 * has_normals
    if has_normals and tab.shape[1] >= 6:
        attrs["normals"] = tab[:, 3:6].copy()
    if has_colors and tab.shape[1] >= width + 3:
        attrs["colors"] = colors01(tab[:, width:width + 3])
    if nf:
        faces = np.concatenate(tris)
        check_faces(faces, nv)
        attrs["faces"] = faces
    return points, attrs


def write_off(path: str | os.PathLike[str], mesh: TriangleMesh) -> Path:
    """Write ``mesh`` as ASCII OFF: vertices (17 significant digits) and triangles.

    The file R users exchange (R's OFF export of an ``ashape3d`` shape: vertices and the
    triangles of the shape). An empty mesh gives ``OFF / 0 0 0``, which reads back.
    Written atomically (:func:`~alphashape3d_plugins.util.files.atomic_write`).

    Parameters
    ----------
    path : str or path-like
    mesh : TriangleMesh
        ``vertices`` (V, 3) and ``faces`` (F, 3).

    Returns
    -------
    Path
        The file written.
    """
    v, f = mesh_arrays(mesh)
    with atomic_write(path, "w") as fh:
        fh.write(f"OFF\n{len(v)} {len(f)} 0\n")
        for part in format_rows("%.17g %.17g %.17g\n", v):
            fh.write(part)
        for part in format_rows("3 %d %d %d\n", f):
            fh.write(part)
    return Path(path)


#: Registry entries of this module (see :data:`alphashape3d_plugins.io.FORMATS`).
FORMATS = (FileFormat("off", (".off",), read=read_off, write_mesh=write_off),)
