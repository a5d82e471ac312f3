"""Point cloud and mesh files: read ``(points, attributes)`` or a mesh, write :class:`TriangleMesh`.

Pure numpy: no open3d or trimesh needed, except GLB output (trimesh) and LAS/LAZ input
(laspy, extra ``las``).

One module per format (:mod:`.ply`, :mod:`.off`, :mod:`.obj`, :mod:`.stl`, :mod:`.glb`,
:mod:`.text` for XYZ / TXT / CSV / ASC / PTS, :mod:`.npy`, :mod:`.las`), each ending in its
registry entries (``FORMATS``, :class:`FileFormat`: name, extensions, reader, writers); this
module collects them in :data:`FORMATS` and dispatches on the extension. A new format is one
module and one line in ``_MODULES`` (or :func:`register` from outside).

Reading
-------
:func:`read_points` and :func:`read_mesh` check the file before they read it: the magic and
the header first, then the header's counts against the file size, then the body in bounded
chunks (text) or record arrays whose size the file holds (binary). Every problem of the file
(empty, truncated, binary garbage, counts in the header that the data do not hold, faces that
point past the vertex list) raises one :class:`FileFormatError` (a ``ValueError``) that names
the file and the problem; a 2 GB file of zeros is refused after its first chunk.

Writing
-------
:func:`write_mesh` (by extension), :func:`write_points`, and the per-format writers write
through :func:`~alphashape3d_plugins.util.files.atomic_write`: a temporary
``.NAME.alphashape3d-XXXXXXXX.part`` beside the target, fsync, rename, fsync of the folder;
the target's mode is kept; symbolic links are followed. Every file written reads back with
:func:`read_mesh` / :func:`read_points`, empty meshes included.
"""

from __future__ import annotations

import errno
import logging
import os
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..mesh import TriangleMesh
from . import glb, las, npy, obj, off, ply, stl, text
from ._common import FileFormat, FileFormatError, _Bad
from .glb import write_glb
from .obj import write_obj
from .off import write_off
from .ply import write_ply
from .stl import write_stl

__all__ = [
    "FileFormat", "FileFormatError", "FORMATS", "register", "read_points", "read_mesh",
    "write_off", "write_ply", "write_obj", "write_stl", "write_glb", "write_mesh",
    "write_points", "READ_FORMATS", "WRITE_FORMATS", "POINT_WRITE_FORMATS",
]

log = logging.getLogger(__name__)

_MODULES = (ply, off, obj, stl, glb, text, npy, las)

#: Every known format by name (the registry).
FORMATS: dict[str, FileFormat] = {}
#: Extension -> reader name, for :func:`read_points`.
READ_FORMATS: dict[str, str] = {}
#: Extensions :func:`write_mesh` understands.
WRITE_FORMATS: tuple[str, ...] = ()
#: Extensions :func:`write_points` understands.
POINT_WRITE_FORMATS: tuple[str, ...] = ()



def register(fmt: FileFormat) -> None:
    """Add (or replace) a format in the registry; its extensions then dispatch to it."""
    global WRITE_FORMATS, POINT_WRITE_FORMATS
    FORMATS[fmt.name] = fmt
    for ext in fmt.extensions:
        if fmt.read is not None:
            READ_FORMATS[ext] = fmt.name
    WRITE_FORMATS = tuple(e for f in FORMATS.values() if f.write_mesh for e in f.extensions)
    POINT_WRITE_FORMATS = tuple(e for f in FORMATS.values() if f.write_points
                                for e in f.extensions)


for _module in _MODULES:
    for _fmt in _module.FORMATS:
        register(_fmt)


def _by_extension(path: Path, kind: str) -> FileFormat | None:
    ext = path.suffix.lower()
    for fmt in FORMATS.values():
        if ext in fmt.extensions and getattr(fmt, kind) is not None:
            return fmt
    return None


def _check_input(p: Path) -> int:
    """The size of an existing regular file; clear errors for anything else."""
    try:
        st = os.stat(p)
    except FileNotFoundError:
        if p.is_symlink():
            raise FileNotFoundError(errno.ENOENT, f"broken symbolic link (to "
                                    f"{os.readlink(p)})", str(p)) from None
        raise FileNotFoundError(errno.ENOENT, "no such file", str(p)) from None
    except OSError as exc:
        if exc.errno == errno.ELOOP:
            raise OSError(errno.ELOOP, "symbolic link loop", str(p)) from None
        raise
    if os.path.isdir(p):
        raise FileFormatError(p, "is a folder, not a file")
    if st.st_size == 0:
        raise FileFormatError(p, "the file is empty")
    return st.st_size


def _read(path: str | os.PathLike[str], format: str | None
          ) -> tuple[Path, NDArray[np.float64], dict[str, Any]]:
    p = Path(path)
    name = format or READ_FORMATS.get(p.suffix.lower())
    fmt = FORMATS.get(name) if name else None
    if fmt is None or fmt.read is None:
        known = ", ".join(sorted({k.lstrip('.').upper() for k in READ_FORMATS}))
        raise FileFormatError(p, f"unknown point file type {p.suffix or '(no extension)'!r}; "
                                 f"readable: {known}")
    size = _check_input(p)
    try:
        points, attrs = fmt.read(p, size)
    except _Bad as exc:
        raise FileFormatError(p, str(exc)) from None
    except (ValueError, OverflowError, EOFError, UnicodeError, IndexError) as exc:
        raise FileFormatError(p, f"cannot be read as {fmt.name.upper()}: {exc}") from None
    attrs.setdefault("format", fmt.name)
    return p, points, attrs


def read_points(path: str | os.PathLike[str], *, format: str | None = None
                ) -> tuple[NDArray[np.float64], dict[str, Any]]:
    """Read the points of a point cloud or mesh file.

    Parameters
    ----------
    path : str or path-like
        The file. Its extension chooses the reader (see :data:`READ_FORMATS`) unless
        ``format`` is given.
    format : {"ply", "off", "obj", "stl", "text", "pts", "npy", "las"}, optional
        Force a reader.

    Returns
    -------
    points : ndarray of float64, shape (n, 3)
        The points (a mesh's vertices), in file order; duplicates kept (STL's per-triangle
        corners are merged into shared vertices).
    attributes : dict
        ``"format"`` (str) always; where the file has them: ``"faces"`` (ndarray of int64,
        shape (F, 3), polygons fan-triangulated), ``"normals"`` (n, 3) float64,
        ``"colors"`` (n, 3) float64 in [0, 1], ``"intensity"`` (n,); other per-vertex PLY
        properties under their own names and per-face ones as ``"face_<name>"``.

    Raises
    ------
    FileNotFoundError
        No such file (or a broken symbolic link).
    OSError
        A symbolic link loop (``errno.ELOOP``), or the file cannot be opened.
    FileFormatError
        A ``ValueError`` naming the file and the problem: unknown extension, empty,
        truncated, garbage, wrong counts, no points (an empty mesh: use :func:`read_mesh`),
        faces out of range.
    ImportError
        LAS/LAZ without laspy.

    Examples
    --------
    >>> import numpy as np, tempfile, pathlib
    >>> from alphashape3d_plugins.io import read_points
    >>> f = pathlib.Path(tempfile.mkdtemp()) / "cloud.xyz"
    >>> _ = f.write_text("0 0 0\\n1 0 0\\n0 1 0\\n0 0 1\\n")
    >>> points, attrs = read_points(f)
    >>> points.shape, attrs["format"]
    ((4, 3), 'xyz')
    """
    p, points, attrs = _read(path, format)
    if len(points) == 0:
        raise FileFormatError(p, "has no vertices: no points to read (an empty mesh reads "
                                 "with read_mesh)")
    log.debug("read %d points from %s (%s)", len(points), p, attrs["format"])
    return points, attrs


def read_mesh(path: str | os.PathLike[str], *, format: str | None = None) -> TriangleMesh:
    """Read a mesh file (PLY, OFF, OBJ, STL; a point file gives a mesh without faces).

    Unlike :func:`read_points`, an empty mesh (0 vertices, 0 faces, as an alpha too small
    writes) is a valid result. PLY files written by :func:`write_ply` give back the face
    class, entry alpha and component and the vertex component and input index.

    Returns
    -------
    TriangleMesh

    Raises
    ------
    FileNotFoundError, OSError, FileFormatError, ImportError
        As :func:`read_points`.

    Examples
    --------
    >>> import numpy as np, tempfile, pathlib
    >>> from alphashape3d_plugins import TriangleMesh
    >>> from alphashape3d_plugins.io import read_mesh, write_mesh
    >>> empty = TriangleMesh(np.empty((0, 3)), np.empty((0, 3), dtype=int))
    >>> read_mesh(write_mesh(pathlib.Path(tempfile.mkdtemp()) / "e.off", empty)).n_faces
    0
    """
    _, points, attrs = _read(path, format)
    faces = attrs.get("faces", np.empty((0, 3), dtype=np.int64))
    nf = len(faces)

    def face(name: str) -> Any:
        val = attrs.get(name)
        return None if val is None or len(val) != nf else val

    def vertex(name: str) -> Any:
        val = attrs.get(name)
        return None if val is None or len(val) != len(points) else val

    cls = face("face_class")
    return TriangleMesh(points, faces, vertex_ids=vertex("input_index"),
                        face_class=None if cls is None else cls.astype(np.uint8),
                        face_alpha=face("face_quality"), face_component=face("face_component"),
                        vertex_component=vertex("component"),
                        vertex_normals=vertex("normals"), vertex_colors=vertex("colors"))


def write_mesh(path: str | os.PathLike[str], mesh: TriangleMesh) -> Path:
    """Write ``mesh`` in the format its extension names: PLY, OFF, OBJ, STL or GLB.

    Raises
    ------
    ValueError
        Unknown extension (the message lists the known ones).
    ImportError
        GLB without trimesh (the message names the extra to install).
    OSError
        The folder does not exist or cannot be written; no partial file is left.

    Examples
    --------
    >>> import numpy as np, tempfile, pathlib
    >>> from alphashape3d_plugins import TriangleMesh
    >>> from alphashape3d_plugins.io import read_points, write_mesh
    >>> tet = TriangleMesh(np.eye(4)[:, :3], np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2],
    ...                                                [1, 2, 3]]))
    >>> out = write_mesh(pathlib.Path(tempfile.mkdtemp()) / "tet.ply", tet)
    >>> read_points(out)[1]["faces"].shape
    (4, 3)
    """
    p = Path(path)
    fmt = _by_extension(p, "write_mesh")
    if fmt is None or fmt.write_mesh is None:
        raise ValueError(f"{path}: unknown mesh file type {p.suffix.lower() or '(no extension)'!r}"
                         f"; writable: {', '.join(e[1:].upper() for e in WRITE_FORMATS)}")
    return fmt.write_mesh(path, mesh)


def write_points(path: str | os.PathLike[str], points: NDArray[np.float64],
                 columns: dict[str, NDArray[Any]] | None = None) -> Path:
    """Write points (and extra per-point columns) as CSV/TXT/XYZ text or NPY, atomically.

    Parameters
    ----------
    path : str or path-like
        ``.csv`` (comma-separated with a header line), ``.txt`` / ``.xyz`` (space-separated,
        header as a ``#`` comment) or ``.npy`` (the points only, or a structured array
        with the columns).
    points : ndarray, shape (n, 3)
    columns : dict of str to ndarray of shape (n,), optional
        Extra columns (written as integers when integer or boolean).

    Returns
    -------
    Path
        The file written.
    """
    p = Path(path)
    fmt = _by_extension(p, "write_points")
    if fmt is None or fmt.write_points is None:
        raise ValueError(f"{path}: unknown point file type {p.suffix.lower()!r}; writable: "
                         f"{', '.join(e[1:].upper() for e in POINT_WRITE_FORMATS)}")
    return fmt.write_points(path, points, columns)
