"""GLB (binary glTF 2.0): write only, through trimesh (extra ``trimesh``)."""

from __future__ import annotations

import os
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ..convert.neutral import colors_to_uint8
from ..util.files import atomic_write
from ..util.optional import require
from ._common import FileFormat, mesh_arrays

if TYPE_CHECKING:
    from ..mesh import TriangleMesh

__all__ = ["write_glb", "FORMATS"]


def write_glb(path: str | os.PathLike[str], mesh: TriangleMesh) -> Path:
    """Write ``mesh`` as binary glTF (GLB) through trimesh (extra ``trimesh``).

    Vertices are kept as they are (``process=False``), so the split vertices of the manifold
    repair stay split. Written atomically.

    Raises
    ------
    ImportError
        trimesh is not installed (the message names the extra).
    """
    trimesh = require("trimesh", extra="trimesh")
    v, f = mesh_arrays(mesh)
    colors = getattr(mesh, "vertex_colors", None)
    # colours as 8-bit RGBA: trimesh drops float colours ("unable to convert colors!")
    tm = trimesh.Trimesh(vertices=v, faces=f,
                         vertex_colors=None if colors is None else colors_to_uint8(
                             np.asarray(colors, dtype=np.float64)),
                         process=False)
    blob = tm.export(file_type="glb")
    with atomic_write(path, "wb") as fh:
        fh.write(blob)
    return Path(path)


#: Registry entries of this module (see :data:`alphashape3d_plugins.io.FORMATS`).
FORMATS = (FileFormat("glb", (".glb",), write_mesh=write_glb, extra="trimesh"),)
