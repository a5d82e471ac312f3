"""Wavefront OBJ: ``v`` lines (optional colours) and ``f`` lines, read and write.

Read in bounded batches of lines; ``f`` entries may be ``i``, ``i/j``, ``i//k``, ``i/j/k`` and
negative (relative to the vertices defined so far).
"""

from __future__ import annotations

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
    fan_ragged,
    format_rows,
    mesh_arrays,
    stack_tables,
    table,
)

if TYPE_CHECKING:
    from ..mesh import TriangleMesh

__all__ = ["read_obj", "write_obj", "FORMATS"]


def read_obj(path: Path, size: int) -> tuple[NDArray[np.float64], dict[str, Any]]:
    """Points and attributes of an OBJ file (the reader behind ``read_points``)."""
    v_parts: list[NDArray[np.float64]] = []
    f_parts: list[NDArray[np.int64]] = []
    n_before = 0  # vertices defined before the current batch
    with open(path, "rb") as fh:
        for lines in batches(data_lines(fh, "OBJ")):
            kinds = [ln.split(None, 1)[0] for ln in lines]
            v_rows = [i for i, k in enumerate(kinds) if k == "v"]
            if v_rows:
                tab = table([lines[i][2:] for i in v_rows], "OBJ vertex lines")
                if tab.shape[1] < 3:
                    raise _Bad("OBJ 'v' lines need x y z")
                v_parts.append(tab)
            f_rows = [i for i, k in enumerate(kinds) if k == "f"]
            if f_rows:
                tokens = [[t.split("/", 1)[0] for t in lines[i].split()[1:]] for i in f_rows]
                sizes = np.array([len(t) for t in tokens], dtype=np.int64)
                try:
                    flat = np.array([v for t in tokens for v in t], dtype=np.int64)
                except ValueError:
                    raise _Bad("OBJ 'f' lines hold something other than vertex numbers"
                               ) from None
                if (flat == 0).any():
                    raise _Bad("OBJ face refers to vertex 0 (OBJ numbers vertices from 1)")
                # Negative numbers count back from the vertices defined so far.
                before = n_before + np.searchsorted(np.asarray(v_rows, dtype=np.int64),
                                                    np.asarray(f_rows))
                base = np.repeat(before, sizes)
                flat = np.where(flat < 0, base + flat, flat - 1)
                f_parts.append(fan_ragged(flat, sizes))
            n_before += len(v_rows)
    tab = stack_tables(v_parts)
    points = np.ascontiguousarray(tab[:, :3]) if v_parts else np.empty((0, 3))
    attrs: dict[str, Any] = {"format": "obj"}
    if v_parts and tab.shape[1] in (6, 7):
        attrs["colors"] = colors01(tab[:, 3:6])
    if f_parts:
        faces = np.concatenate(f_parts)
        check_faces(faces, len(points))
        attrs["faces"] = faces
    return points, attrs


def write_obj(path: str | os.PathLike[str], mesh: TriangleMesh) -> Path:
    """Write ``mesh`` as Wavefront OBJ (``v x y z [r g b]`` and 1-based ``f i j k``).

    Written atomically (:func:`~alphashape3d_plugins.util.files.atomic_write`).
    """
    v, f = mesh_arrays(mesh)
    f = f + 1
    colors = getattr(mesh, "vertex_colors", None)
    with atomic_write(path, "w") as fh:
        fh.write("# alphashape3d-plugins\n")
        if colors is not None:
            rows = np.hstack([v, np.asarray(colors, dtype=np.float64).reshape(-1, 3)])
            parts = format_rows("v %.17g %.17g %.17g %.6g %.6g %.6g\n", rows)
        else:
            parts = format_rows("v %.17g %.17g %.17g\n", v)
        for part in parts:
            fh.write(part)
        for part in format_rows("f %d %d %d\n", f):
            fh.write(part)
    return Path(path)


#: Registry entries of this module (see :data:`alphashape3d_plugins.io.FORMATS`).
FORMATS = (FileFormat("obj", (".obj",), read=read_obj, write_mesh=write_obj),)
