"""STL: binary and ASCII read, binary write (float32 coordinates, as the format has it).

Reading merges the per-triangle corners into shared vertices (exact equality, first-seen
order). Writing warns when float32 rounding makes distinct vertices coincide.
"""

from __future__ import annotations

import os
import re
import warnings
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from ..util.arrays import unique_rows
from ..util.files import atomic_write
from ._common import FileFormat, _Bad, mesh_arrays, table, text_chunks

if TYPE_CHECKING:
    from ..mesh import TriangleMesh

__all__ = ["read_stl", "write_stl", "FORMATS"]

_RECORD = np.dtype([("n", "<f4", 3), ("v", "<f4", (3, 3)), ("attr", "<u2")])
_VERTEX = re.compile(r"^\s*vertex\s+(.+?)\s*$", flags=re.MULTILINE)


def read_stl(path: Path, size: int) -> tuple[NDArray[np.float64], dict[str, Any]]:
    """Points (merged corners) and faces of an STL file (the reader behind ``read_points``)."""
    with open(path, "rb") as fh:
        head = fh.read(84)
        n_binary = int(np.frombuffer(head, "<u4", 1, 80)[0]) if len(head) >= 84 else -1
        if n_binary >= 0 and 84 + _RECORD.itemsize * n_binary == size:
            corners = np.fromfile(fh, _RECORD, n_binary)["v"].reshape(-1, 3)
            fmt = "stl-binary"
        elif head[:5].lower() == b"solid" and b"\0" not in head:
            fh.seek(0)
            parts = []
            for piece in text_chunks(fh, "STL"):
                rows = _VERTEX.findall(piece)
                if rows:
                    parts.append(table(rows, "STL vertex lines"))
            if not parts:
                raise _Bad("ASCII STL file has no 'vertex' lines")
            if any(p.shape[1] != 3 for p in parts):
                raise _Bad("ASCII STL 'vertex' lines need exactly x y z")
            corners = np.concatenate(parts)
            if len(corners) % 3:
                raise _Bad(f"ASCII STL has {len(corners)} vertex lines, not 3 per facet "
                           "(truncated file?)")
            fmt = "stl-ascii"
        elif n_binary >= 0:
            raise _Bad(f"binary STL header claims {n_binary} triangles "
                       f"({84 + _RECORD.itemsize * n_binary} bytes), but the file has {size} "
                       "bytes (truncated file or not an STL)")
        else:
            raise _Bad(f"is too short for an STL file ({size} bytes)")
    corners = np.asarray(corners, dtype=np.float64).reshape(-1, 3)
    first, inverse = unique_rows(corners)  # STL repeats every corner: merge exact copies
    return corners[first], {"format": fmt, "faces": inverse.reshape(-1, 3)}


def float32_collapses(vertices: NDArray[np.float64]) -> int:
    """How many distinct float64 vertices coincide with another once rounded to float32."""
    v = np.asarray(vertices, dtype=np.float64).reshape(-1, 3)
    if not len(v):
        return 0
    return len(np.unique(v, axis=0)) - len(np.unique(v.astype(np.float32), axis=0))


def write_stl(path: str | os.PathLike[str], mesh: TriangleMesh) -> Path:
    """Write ``mesh`` as binary STL (float32 coordinates, as the format has it).

    Warns (``UserWarning``) when distinct vertices are closer than float32 resolution and
    therefore coincide in the file (their triangles may become degenerate); PLY or OFF keep
    float64. Written atomically (:func:`~alphashape3d_plugins.util.files.atomic_write`).
    """
    v, f = mesh_arrays(mesh)
    lost = float32_collapses(v)
    if lost:
        warnings.warn(f"{path}: STL stores float32 coordinates; {lost} distinct vertices "
                      "coincide with others after rounding (closer than float32 resolution); "
                      "write PLY or OFF to keep float64", UserWarning, stacklevel=2)
    tri = v[f]
    n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    length = np.linalg.norm(n, axis=1, keepdims=True)
    n = np.divide(n, length, out=np.zeros_like(n), where=length > 0)
    rec = np.zeros(len(f), dtype=_RECORD)
    rec["n"] = n
    rec["v"] = tri
    head = b"alphashape3d-plugins binary STL".ljust(80, b" ")
    with atomic_write(path, "wb") as fh:
        fh.write(head)
        fh.write(np.uint32(len(f)).tobytes())
        fh.write(rec.tobytes())
    return Path(path)


#: Registry entries of this module (see :data:`alphashape3d_plugins.io.FORMATS`).
FORMATS = (FileFormat("stl", (".stl",), read=read_stl, write_mesh=write_stl),)
