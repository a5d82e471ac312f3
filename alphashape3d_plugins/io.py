"""Point cloud and mesh files: read ``(points, attributes)``, write :class:`TriangleMesh`.

Pure numpy: no open3d or trimesh needed, except GLB output (trimesh) and LAS/LAZ input
(laspy, extra ``las``).

Reading
-------
:func:`read_points` reads PLY (ASCII and binary; a point cloud or a mesh, whose vertices are
the points), OFF, OBJ, STL, XYZ / TXT / CSV, NPY and, with laspy, LAS / LAZ. Every problem of
the file (empty, truncated, binary garbage, counts in the header that the data do not hold,
faces that point past the vertex list, a header that claims gigabytes the file does not have)
raises one :class:`FileFormatError` (a ``ValueError``) that names the file and the problem.
Counts in headers are checked against the file size *before* anything is allocated.

Writing
-------
:func:`write_off`, :func:`write_ply`, :func:`write_obj`, :func:`write_stl`, :func:`write_glb`
and :func:`write_mesh` (by extension) write to a temporary file in the target's folder and
rename it over the target, so a failed or interrupted write leaves no partial file behind.
"""

from __future__ import annotations

import contextlib
import errno
import logging
import os
import re
import tempfile
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import IO, TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from .convert import require

if TYPE_CHECKING:
    from .mesh import TriangleMesh

__all__ = [
    "FileFormatError", "read_points", "write_off", "write_ply", "write_obj", "write_stl",
    "write_glb", "write_mesh", "write_points", "READ_FORMATS", "WRITE_FORMATS",
]

log = logging.getLogger(__name__)

#: Extensions :func:`read_points` understands, and the reader behind each.
READ_FORMATS = {
    ".ply": "ply", ".off": "off", ".obj": "obj", ".stl": "stl", ".xyz": "text",
    ".txt": "text", ".csv": "text", ".asc": "text", ".npy": "npy", ".las": "las", ".laz": "las",
}
#: Extensions :func:`write_mesh` understands.
WRITE_FORMATS = (".ply", ".off", ".obj", ".stl", ".glb")

_PLY_TYPES = {
    "char": "i1", "int8": "i1", "uchar": "u1", "uint8": "u1", "short": "i2", "int16": "i2",
    "ushort": "u2", "uint16": "u2", "int": "i4", "int32": "i4", "uint": "u4", "uint32": "u4",
    "float": "f4", "float32": "f4", "double": "f8", "float64": "f8",
}
_MAX_HEADER = 1 << 20  # a PLY header longer than 1 MiB is not a PLY header


class FileFormatError(ValueError):
    """A file that cannot be read as the format its name says; the message names the file.

    Attributes
    ----------
    path : str
        The file.
    problem : str
        What is wrong with it.
    """

    def __init__(self, path: Any, problem: str) -> None:
        super().__init__(f"{path}: {problem}")
        self.path = str(path)
        self.problem = problem


class _Bad(Exception):
    """Internal: a problem found by a reader, turned into FileFormatError with the path."""


# ============================================================================ reading
def read_points(path: str | os.PathLike[str], *, format: str | None = None
                ) -> tuple[NDArray[np.float64], dict[str, Any]]:
    """Read the points of a point cloud or mesh file.

    Parameters
    ----------
    path : str or path-like
        The file. Its extension chooses the reader (see :data:`READ_FORMATS`) unless
        ``format`` is given.
    format : {"ply", "off", "obj", "stl", "text", "npy", "las"}, optional
        Force a reader.

    Returns
    -------
    points : ndarray of float64, shape (n, 3)
        The points (a mesh's vertices), in file order; duplicates kept (STL's per-triangle
        corners are merged into shared vertices).
    attributes : dict
        ``"format"`` (str) always; where the file has them: ``"faces"`` (ndarray of int64,
        shape (F, 3), polygons fan-triangulated), ``"normals"`` (n, 3) float64,
        ``"colors"`` (n, 3) float64 in [0, 1]; other per-vertex PLY properties under their
        own names and per-face ones as ``"face_<name>"``.

    Raises
    ------
    FileNotFoundError
        No such file.
    FileFormatError
        A ``ValueError`` naming the file and the problem: unknown extension, empty,
        truncated, garbage, wrong counts, no points, faces out of range.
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
    p = Path(path)
    kind = format or READ_FORMATS.get(p.suffix.lower())
    if kind is None or kind not in _READERS:
        known = ", ".join(sorted({k.lstrip('.').upper() for k in READ_FORMATS}))
        raise FileFormatError(p, f"unknown point file type {p.suffix or '(no extension)'!r}; "
                                 f"readable: {known}")
    if not p.exists():
        raise FileNotFoundError(errno.ENOENT, "no such file", str(p))
    if p.is_dir():
        raise FileFormatError(p, "is a folder, not a file")
    size = p.stat().st_size
    if size == 0:
        raise FileFormatError(p, "the file is empty")
    try:
        points, attrs = _READERS[kind](p, size)
    except _Bad as exc:
        raise FileFormatError(p, str(exc)) from None
    except (ValueError, OverflowError, EOFError, UnicodeError, IndexError) as exc:
        raise FileFormatError(p, f"cannot be read as {kind.upper()}: {exc}") from None
    if len(points) == 0:
        raise FileFormatError(p, "holds no points")
    attrs.setdefault("format", kind)
    log.debug("read %d points from %s (%s)", len(points), p, attrs["format"])
    return points, attrs


# ---------------------------------------------------------------------------- helpers
def _text(data: bytes, what: str) -> str:
    """Decode a text format; binary garbage (NUL bytes) is refused with a clear message."""
    nul = data.find(b"\0", 0, 1 << 16)
    if nul >= 0:
        raise _Bad(f"is binary data (a NUL byte at offset {nul}), not {what} text as expected")
    return data.decode("utf-8", errors="replace")


def _data_lines(text: str, comment: str = "#") -> list[str]:
    """Lines without comments, stripped, blank ones dropped."""
    out = []
    for line in text.splitlines():  # str methods in C; files of any size stay linear
        cut = line.find(comment)
        if cut >= 0:
            line = line[:cut]
        line = line.strip()
        if line:
            out.append(line)
    return out


def _table(lines: list[str], what: str, *, delimiter: str | None = None) -> NDArray[np.float64]:
    """A numeric table, shape (len(lines), k), or the rows' common first columns if ragged."""
    if not lines:
        return np.empty((0, 0))
    try:
        return np.loadtxt(lines, dtype=np.float64, ndmin=2, delimiter=delimiter, comments=None)
    except ValueError as exc:
        if "columns changed" not in str(exc):
            raise _Bad(f"{what}: {exc}") from None
    rows = [ln.split(delimiter) for ln in lines]
    width = min(len(r) for r in rows)
    try:
        return np.array([r[:width] for r in rows], dtype=np.float64).reshape(len(rows), width)
    except ValueError as exc:
        raise _Bad(f"{what}: {exc}") from None


def _as_indices(values: NDArray[np.float64], what: str) -> NDArray[np.int64]:
    if values.size and not (np.isfinite(values).all() and (values == np.round(values)).all()):
        raise _Bad(f"{what} are not whole numbers: wrong counts in the header, or not a mesh")
    return values.astype(np.int64)


def _fan(polys: NDArray[np.int64]) -> NDArray[np.int64]:
    """Fan-triangulate polygons of one size k, shape (m, k) -> (m (k - 2), 3)."""
    m, k = polys.shape
    if k < 3:
        return np.empty((0, 3), dtype=np.int64)
    j = np.arange(1, k - 1)
    tris = np.stack([np.broadcast_to(polys[:, :1], (m, k - 2)), polys[:, j], polys[:, j + 1]],
                    axis=-1)
    return tris.reshape(-1, 3)


def _fan_ragged(flat: NDArray[np.int64], sizes: NDArray[np.int64]) -> NDArray[np.int64]:
    """Fan-triangulate polygons of mixed sizes given as a flat index list and sizes."""
    starts = np.cumsum(sizes) - sizes
    parts = []
    for k in np.unique(sizes):  # one vectorized pass per distinct polygon size
        rows = starts[sizes == k]
        parts.append(_fan(flat[rows[:, None] + np.arange(k)]))
    return np.concatenate(parts) if parts else np.empty((0, 3), dtype=np.int64)


def _check_faces(faces: NDArray[np.int64], n_vertices: int) -> None:
    if not faces.size:
        return
    bad = (faces < 0) | (faces >= n_vertices)
    if bad.any():
        row = int(np.flatnonzero(bad.any(axis=1))[0])
        value = int(faces[row][bad[row]][0])
        raise _Bad(f"face {row} refers to vertex {value}, but the file has {n_vertices} "
                   f"vertices (0..{n_vertices - 1})")


def _colors(values: NDArray[np.float64]) -> NDArray[np.float64]:
    """Colours as floats in [0, 1] (8-bit integer colours are divided by 255)."""
    v = np.asarray(values, dtype=np.float64)
    if v.size and v.max() > 1.0:
        v = v / 255.0
    return np.clip(v, 0.0, 1.0)


# ---------------------------------------------------------------------------- PLY
@dataclass
class _PlyProperty:
    name: str
    dtype: str  # value type (list item type for lists)
    count_dtype: str | None = None  # set for list properties


@dataclass
class _PlyElement:
    name: str
    count: int
    props: list[_PlyProperty]


def _ply_header(data: bytes) -> tuple[str, list[_PlyElement], int, list[str]]:
    if not data.startswith(b"ply"):
        raise _Bad("is not a PLY file (it does not start with 'ply')")
    m = re.search(rb"end_header[ \t]*\r?\n", data[:_MAX_HEADER])
    if m is None:
        raise _Bad("PLY header has no 'end_header' line (truncated or not a PLY file)")
    end = m.end()
    try:
        header = data[:end].decode("ascii")
    except UnicodeDecodeError:
        raise _Bad("PLY header holds non-ASCII bytes (not a PLY file)") from None
    fmt = ""
    elements: list[_PlyElement] = []
    comments: list[str] = []
    for no, raw in enumerate(header.splitlines()[1:], start=2):
        words = raw.split()
        if not words or words[0] in ("end_header", "obj_info"):
            continue
        key = words[0]
        if key == "comment":
            comments.append(raw.strip()[8:])
        elif key == "format":
            if len(words) < 2 or words[1] not in ("ascii", "binary_little_endian",
                                                  "binary_big_endian"):
                raise _Bad(f"PLY header line {no}: unknown format {raw.strip()!r}")
            fmt = words[1]
        elif key == "element":
            if len(words) != 3 or not words[2].isdigit():
                raise _Bad(f"PLY header line {no}: expected 'element NAME COUNT', "
                           f"got {raw.strip()!r}")
            elements.append(_PlyElement(words[1], int(words[2]), []))
        elif key == "property":
            if not elements:
                raise _Bad(f"PLY header line {no}: property before any element")
            if len(words) == 5 and words[1] == "list":
                if words[2] not in _PLY_TYPES or words[3] not in _PLY_TYPES:
                    raise _Bad(f"PLY header line {no}: unknown type in {raw.strip()!r}")
                elements[-1].props.append(
                    _PlyProperty(words[4], _PLY_TYPES[words[3]], _PLY_TYPES[words[2]]))
            elif len(words) == 3 and words[1] in _PLY_TYPES:
                elements[-1].props.append(_PlyProperty(words[2], _PLY_TYPES[words[1]]))
            else:
                raise _Bad(f"PLY header line {no}: cannot read property {raw.strip()!r}")
        else:
            raise _Bad(f"PLY header line {no}: unknown keyword {key!r}")
    if not fmt:
        raise _Bad("PLY header has no 'format' line")
    return fmt, elements, end, comments


def _read_ply(path: Path, size: int) -> tuple[NDArray[np.float64], dict[str, Any]]:
    data = path.read_bytes()
    fmt, elements, offset, _ = _ply_header(data)
    vertex = next((e for e in elements if e.name == "vertex"), None)
    if vertex is None:
        raise _Bad("PLY file has no 'vertex' element")
    if vertex.count == 0:
        raise _Bad("PLY file has no vertices (element vertex 0)")
    names = {p.name for p in vertex.props}
    if not {"x", "y", "z"} <= names:
        raise _Bad(f"PLY vertex element lacks x, y, z properties (has {sorted(names)})")
    if any(p.count_dtype for p in vertex.props):
        raise _Bad("PLY vertex element has a list property: not a point cloud")
    if fmt == "ascii":
        values = _ply_ascii(data[offset:], elements)
    else:
        values = _ply_binary(data, offset, elements, "<" if fmt.endswith("little_endian") else ">")
    vx = values["vertex"]
    points = np.stack([vx["x"], vx["y"], vx["z"]], axis=1).astype(np.float64)
    attrs: dict[str, Any] = {"format": f"ply-{fmt}"}
    if {"nx", "ny", "nz"} <= names:
        attrs["normals"] = np.stack([vx["nx"], vx["ny"], vx["nz"]], axis=1).astype(np.float64)
    rgb = [c for c in (("red", "green", "blue"), ("r", "g", "b")) if set(c) <= names]
    if rgb:
        cols = np.stack([vx[c] for c in rgb[0]], axis=1)
        attrs["colors"] = (cols / 255.0 if np.issubdtype(cols.dtype, np.integer)
                           else np.clip(cols.astype(np.float64), 0, 1))
    used = {"x", "y", "z", "nx", "ny", "nz", *(rgb[0] if rgb else ())}
    for name in sorted(names - used):
        attrs[name] = np.asarray(vx[name])
    face = values.get("face")
    if face is not None:
        key = next((k for k in ("vertex_indices", "vertex_index") if k in face), None)
        if key is not None:
            faces = face[key]
            _check_faces(faces, len(points))
            attrs["faces"] = faces
        for name, arr in face.items():
            if name not in ("vertex_indices", "vertex_index"):
                attrs[f"face_{name}"] = arr
    return points, attrs


def _ply_ascii(body: bytes, elements: list[_PlyElement]) -> dict[str, dict[str, Any]]:
    text = _text(body, "PLY")
    lines = [ln for ln in (s.strip() for s in text.splitlines()) if ln]
    out: dict[str, dict[str, Any]] = {}
    at = 0
    for el in elements:
        if el.count > len(lines) - at:
            raise _Bad(f"PLY header promises {el.count} {el.name} lines, but only "
                       f"{len(lines) - at} lines remain (truncated file or wrong count)")
        rows = lines[at:at + el.count]
        at += el.count
        lists = [p for p in el.props if p.count_dtype]
        if not lists:
            table = _table(rows, f"PLY {el.name} data")
            if table.shape[1] < len(el.props):
                raise _Bad(f"PLY {el.name} lines have {table.shape[1]} values, the header "
                           f"declares {len(el.props)} properties")
            out[el.name] = {p.name: table[:, i].astype(p.dtype)
                            for i, p in enumerate(el.props)}
        elif el.props[0].count_dtype:
            out[el.name] = _ply_ascii_lists(rows, el)
        else:
            log.info("PLY element %r: list after scalar properties in ASCII is not read",
                     el.name)
    return out


def _ply_ascii_lists(rows: list[str], el: _PlyElement) -> dict[str, Any]:
    """An ASCII element whose first property is a list (faces)."""
    prop = el.props[0]
    table = None
    try:
        table = np.loadtxt(rows, dtype=np.float64, ndmin=2, comments=None)
    except ValueError:
        pass
    if table is not None and len(table) and (table[:, 0] == table[0, 0]).all():
        k = int(table[0, 0])
        if table.shape[1] < 1 + k:
            raise _Bad(f"PLY {el.name} lines are shorter than their vertex counts")
        idx = _as_indices(table[:, 1:1 + k], f"PLY {el.name} indices")
        res: dict[str, Any] = {prop.name: _fan(idx)}
        for i, p in enumerate(el.props[1:]):
            if 1 + k + i < table.shape[1] and not p.count_dtype and k == 3:
                res[p.name] = table[:, 1 + k + i].astype(p.dtype)
        return res
    tokens = [r.split() for r in rows]
    try:
        sizes = np.array([int(t[0]) for t in tokens], dtype=np.int64)
        flat = np.array([v for t, k in zip(tokens, sizes, strict=True) for v in t[1:1 + k]],
                        dtype=np.float64)
    except (ValueError, IndexError):
        raise _Bad(f"PLY {el.name} lines are not 'count index index ...'") from None
    if len(flat) != sizes.sum():
        raise _Bad(f"PLY {el.name} lines are shorter than their vertex counts")
    return {prop.name: _fan_ragged(_as_indices(flat, f"PLY {el.name} indices"), sizes)}


def _ply_binary(data: bytes, offset: int, elements: list[_PlyElement], endian: str
                ) -> dict[str, dict[str, Any]]:
    out: dict[str, dict[str, Any]] = {}
    seen_vertex = False
    for el in elements:
        remaining = len(data) - offset
        if not any(p.count_dtype for p in el.props):
            dt = np.dtype([(p.name, endian + p.dtype) for p in el.props])
            need = el.count * dt.itemsize
            if need > remaining:
                raise _Bad(f"PLY header promises {el.count} {el.name} records of {dt.itemsize} "
                           f"bytes ({need} bytes), but only {remaining} bytes follow "
                           "(truncated file or wrong count)")
            arr = np.frombuffer(data, dtype=dt, count=el.count, offset=offset)
            out[el.name] = {p.name: _native(arr[p.name]) for p in el.props}
            offset += need
        else:
            parsed = _ply_binary_uniform_lists(data, offset, el, endian)
            if parsed is None:
                if not seen_vertex:
                    raise _Bad(f"PLY element {el.name!r} (lists of mixed lengths) comes "
                               "before the vertices: not supported")
                log.info("PLY element %r has lists of mixed lengths: not read (the vertices "
                         "are)", el.name)
                break
            out[el.name], offset = parsed
        seen_vertex = seen_vertex or el.name == "vertex"
    return out


def _ply_binary_uniform_lists(data: bytes, offset: int, el: _PlyElement, endian: str
                              ) -> tuple[dict[str, Any], int] | None:
    """Binary element with list properties, read as fixed-size records when every list has
    the first record's length; None when the lengths differ (mixed polygons)."""
    if el.count == 0:
        return {p.name: np.empty((0, 3), dtype=np.int64) if p.count_dtype else np.empty(0)
                for p in el.props}, offset
    fields: list[tuple[Any, ...]] = []
    at = offset
    for p in el.props:  # the first record's list lengths give the record type
        if p.count_dtype:
            cdt = np.dtype(endian + p.count_dtype)
            if at + cdt.itemsize > len(data):
                raise _Bad(f"PLY {el.name} data end early (truncated file)")
            k = int(np.frombuffer(data, dtype=cdt, count=1, offset=at)[0])
            fields.append((p.name + "__n", cdt))
            fields.append((p.name, np.dtype(endian + p.dtype), (k,)))
            at += cdt.itemsize + k * np.dtype(p.dtype).itemsize
        else:
            fields.append((p.name, np.dtype(endian + p.dtype)))
            at += np.dtype(p.dtype).itemsize
    dt = np.dtype(fields)
    remaining = len(data) - offset
    fit = min(el.count, remaining // dt.itemsize)
    arr = np.frombuffer(data, dtype=dt, count=fit, offset=offset)
    counts = [arr[p.name + "__n"] for p in el.props if p.count_dtype]
    if any((c != c[0]).any() for c in counts):
        return None
    if fit < el.count:
        raise _Bad(f"PLY header promises {el.count} {el.name} records of {dt.itemsize} bytes "
                   f"({el.count * dt.itemsize} bytes), but only {remaining} bytes follow "
                   "(truncated file or wrong count)")
    res: dict[str, Any] = {}
    for p in el.props:
        vals = _native(arr[p.name])
        if p.count_dtype and p.name.startswith("vertex_ind"):
            vals = _fan(vals.astype(np.int64))
        res[p.name] = vals
    return res, offset + el.count * dt.itemsize


def _native(a: NDArray[Any]) -> NDArray[Any]:
    """A copy of ``a`` in native byte order (PLY data may be big-endian)."""
    return np.ascontiguousarray(a, dtype=a.dtype.newbyteorder("="))


# ---------------------------------------------------------------------------- OFF
_OFF_KEYS = {"OFF": (0, 0), "COFF": (0, 1), "NOFF": (1, 0), "CNOFF": (1, 1), "NCOFF": (1, 1),
             "STOFF": (0, 0)}


def _read_off(path: Path, size: int) -> tuple[NDArray[np.float64], dict[str, Any]]:
    data = path.read_bytes()
    lines = _data_lines(_text(data, "OFF"))
    if not lines:
        raise _Bad("holds only comments or blank lines")
    head = lines[0].split()
    key = head[0].upper()
    if key not in _OFF_KEYS:
        if key.endswith("OFF"):
            raise _Bad(f"OFF variant {head[0]!r} is not supported (OFF, COFF, NOFF, CNOFF are)")
        raise _Bad("is not an OFF file (it does not start with 'OFF')")
    if len(head) > 1 and head[1].upper() == "BINARY":
        raise _Bad("binary OFF is not supported: save it as ASCII OFF or PLY")
    has_normals, has_colors = _OFF_KEYS[key]
    counts, body = head[1:], lines[1:]
    if not counts:
        if not body:
            raise _Bad("OFF header has no counts line (truncated file)")
        counts, body = body[0].split(), body[1:]
    try:
        nv, nf = int(counts[0]), int(counts[1])
    except (ValueError, IndexError):
        raise _Bad(f"OFF counts line should be 'vertices faces edges', got "
                   f"{' '.join(counts)!r}") from None
    if nv < 0 or nf < 0:
        raise _Bad(f"OFF counts are negative: {nv} vertices, {nf} faces")
    if nv == 0:
        raise _Bad("OFF file has no vertices (count 0)")
    if nv + nf > len(body):
        raise _Bad(f"OFF header promises {nv} vertices and {nf} faces, but only {len(body)} "
                   "data lines follow (truncated file or wrong counts)")
    if nv + nf < len(body):
        log.warning("%s: %d lines after the %d vertices and %d faces the header promises are "
                    "ignored", path, len(body) - nv - nf, nv, nf)
    table = _table(body[:nv], "OFF vertex lines")
    width = 3 + 3 * has_normals
    if table.shape[1] < 3:
        raise _Bad(f"OFF vertex lines have {table.shape[1]} values, need x y z: "
                   "wrong counts in the header?")
    points = np.ascontiguousarray(table[:, :3])
    attrs: dict[str, Any] = {"format": key.lower()}
    if has_normals and table.shape[1] >= 6:
        attrs["normals"] = table[:, 3:6].copy()
    if has_colors and table.shape[1] >= width + 3:
        attrs["colors"] = _colors(table[:, width:width + 3])
    if nf:
        attrs["faces"] = _off_faces(body[nv:nv + nf], nv)
    return points, attrs


def _off_faces(rows: list[str], nv: int) -> NDArray[np.int64]:
    table = None
    try:
        table = np.loadtxt(rows, dtype=np.float64, ndmin=2, comments=None)
    except ValueError:
        pass
    if table is not None and (table[:, 0] == table[0, 0]).all():
        k = _as_indices(table[:1, 0], "OFF face vertex counts")[0]
        if k < 1 or table.shape[1] < 1 + k:
            raise _Bad("OFF face lines are not 'k i j ...' with k indices: wrong counts in "
                       "the header?")
        faces = _fan(_as_indices(table[:, 1:1 + k], "OFF face indices"))
    else:
        tokens = [r.split() for r in rows]
        try:
            sizes = np.array([int(t[0]) for t in tokens], dtype=np.int64)
            flat = np.array([v for t, k in zip(tokens, sizes, strict=True) for v in t[1:1 + k]],
                            dtype=np.float64)
        except (ValueError, IndexError):
            raise _Bad("OFF face lines are not 'k i j ...' (vertex count first): wrong counts "
                       "in the header?") from None
        if (sizes < 1).any() or len(flat) != sizes.sum():
            raise _Bad("OFF face lines are shorter than their vertex counts")
        faces = _fan_ragged(_as_indices(flat, "OFF face indices"), sizes)
    _check_faces(faces, nv)
    return faces


# ---------------------------------------------------------------------------- OBJ
def _read_obj(path: Path, size: int) -> tuple[NDArray[np.float64], dict[str, Any]]:
    lines = _data_lines(_text(path.read_bytes(), "OBJ"))
    kinds = [ln.split(None, 1)[0] for ln in lines]
    v_rows = [i for i, k in enumerate(kinds) if k == "v"]
    if not v_rows:
        raise _Bad("OBJ file has no vertices ('v' lines)")
    table = _table([lines[i][2:] for i in v_rows], "OBJ vertex lines")
    if table.shape[1] < 3:
        raise _Bad("OBJ 'v' lines need x y z")
    points = np.ascontiguousarray(table[:, :3])
    attrs: dict[str, Any] = {"format": "obj"}
    if table.shape[1] in (6, 7):
        attrs["colors"] = _colors(table[:, 3:6])
    f_rows = [i for i, k in enumerate(kinds) if k == "f"]
    if f_rows:
        tokens = [[t.split("/", 1)[0] for t in lines[i].split()[1:]] for i in f_rows]
        sizes = np.array([len(t) for t in tokens], dtype=np.int64)
        try:
            flat = np.array([v for t in tokens for v in t], dtype=np.int64)
        except ValueError:
            raise _Bad("OBJ 'f' lines hold something other than vertex numbers") from None
        if (flat == 0).any():
            raise _Bad("OBJ face refers to vertex 0 (OBJ numbers vertices from 1)")
        # Negative numbers count back from the vertices defined so far.
        before = np.searchsorted(np.asarray(v_rows), np.asarray(f_rows))
        base = np.repeat(before, sizes)
        flat = np.where(flat < 0, base + flat, flat - 1)
        faces = _fan_ragged(flat, sizes)
        _check_faces(faces, len(points))
        attrs["faces"] = faces
    return points, attrs


# ---------------------------------------------------------------------------- STL
def _read_stl(path: Path, size: int) -> tuple[NDArray[np.float64], dict[str, Any]]:
    data = path.read_bytes()
    n_binary = int(np.frombuffer(data, "<u4", 1, 80)[0]) if size >= 84 else -1
    if n_binary >= 0 and 84 + 50 * n_binary == size:
        rec = np.dtype([("n", "<f4", 3), ("v", "<f4", (3, 3)), ("attr", "<u2")])
        corners = np.frombuffer(data, rec, n_binary, 84)["v"].reshape(-1, 3)
        fmt = "stl-binary"
    elif data[:5].lower() == b"solid" and b"\0" not in data[:1024]:
        text = _text(data, "STL")
        rows = re.findall(r"^\s*vertex\s+(.+?)\s*$", text, flags=re.MULTILINE)
        if not rows:
            raise _Bad("ASCII STL file has no 'vertex' lines")
        corners = _table(rows, "STL vertex lines")
        if corners.shape[1] != 3 or len(corners) % 3:
            raise _Bad(f"ASCII STL has {len(corners)} vertex lines, not 3 per facet "
                       "(truncated file?)")
        fmt = "stl-ascii"
    elif n_binary >= 0:
        raise _Bad(f"binary STL header claims {n_binary} triangles ({84 + 50 * n_binary} "
                   f"bytes), but the file has {size} bytes (truncated file or not an STL)")
    else:
        raise _Bad(f"is too short for an STL file ({size} bytes)")
    points, first, inverse = _merge_exact(np.asarray(corners, dtype=np.float64))
    faces = inverse.reshape(-1, 3)
    return points, {"format": fmt, "faces": faces}


def _merge_exact(x: NDArray[np.float64]
                 ) -> tuple[NDArray[np.float64], NDArray[np.int64], NDArray[np.int64]]:
    """Unique rows in first-seen order, their first row, and each row's unique index."""
    if not len(x):
        return x, np.empty(0, np.int64), np.empty(0, np.int64)
    _, first, inverse = np.unique(x, axis=0, return_index=True, return_inverse=True)
    inverse = inverse.ravel()
    order = np.argsort(first)
    rank = np.empty_like(order)
    rank[order] = np.arange(len(order))
    return x[first[order]], first[order], rank[inverse]


# ---------------------------------------------------------------------------- XYZ / CSV
_NUMBER = re.compile(r"^[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?$|^[+-]?(nan|inf)$", re.I)


def _read_text(path: Path, size: int) -> tuple[NDArray[np.float64], dict[str, Any]]:
    text = _text(path.read_bytes(), "point list")
    lines = [ln for ln in _data_lines(text) if not ln.startswith("//")]
    if not lines:
        raise _Bad("holds only comments or blank lines")
    first = lines[0]
    delimiter = next((d for d in (",", ";") if d in first), None)  # else whitespace
    cells = [c.strip() for c in (first.split(delimiter) if delimiter else first.split())]
    names: list[str] | None = None
    if not all(_NUMBER.match(c) for c in cells):
        names = [c.strip("\"' ").lower() for c in cells]
        lines = lines[1:]
        if not lines:
            raise _Bad("holds a header line but no points")
    table = _table(lines, "point rows", delimiter=delimiter)
    if table.shape[1] < 3:
        raise _Bad(f"point rows have {table.shape[1]} column(s), need at least x y z")
    attrs: dict[str, Any] = {"format": path.suffix.lower().lstrip(".") or "text"}
    cols = {n: i for i, n in enumerate(names or []) if i < table.shape[1]}

    def named(*keys: str) -> list[int] | None:
        idx = [cols[k] for k in keys if k in cols]
        return idx if len(idx) == len(keys) else None

    points = np.ascontiguousarray(table[:, named("x", "y", "z") or [0, 1, 2]])
    normal = named("nx", "ny", "nz")
    if normal:
        attrs["normals"] = table[:, normal]
    rgb = named("r", "g", "b") or named("red", "green", "blue")
    if rgb:
        attrs["colors"] = _colors(table[:, rgb])
    return points, attrs


# ---------------------------------------------------------------------------- NPY
def _read_npy(path: Path, size: int) -> tuple[NDArray[np.float64], dict[str, Any]]:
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
    arr = np.load(path, allow_pickle=False)
    if arr.dtype.names and {"x", "y", "z"} <= set(arr.dtype.names):
        arr = np.stack([arr["x"], arr["y"], arr["z"]], axis=-1)
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise _Bad(f"NPY array has shape {arr.shape}, expected (n, 3) points")
    if not (np.issubdtype(arr.dtype, np.integer) or np.issubdtype(arr.dtype, np.floating)):
        raise _Bad(f"NPY array has dtype {arr.dtype}, expected numbers")
    return np.ascontiguousarray(arr, dtype=np.float64), {"format": "npy"}


# ---------------------------------------------------------------------------- LAS / LAZ
def _read_las(path: Path, size: int) -> tuple[NDArray[np.float64], dict[str, Any]]:
    laspy = require("laspy", extra="las")
    try:
        las = laspy.read(str(path))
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


_READERS: dict[str, Callable[[Path, int], tuple[NDArray[np.float64], dict[str, Any]]]] = {
    "ply": _read_ply, "off": _read_off, "obj": _read_obj, "stl": _read_stl,
    "text": _read_text, "npy": _read_npy, "las": _read_las,
}


# ============================================================================ writing
def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


@contextlib.contextmanager
def _atomic(path: str | os.PathLike[str], mode: str = "wb") -> Iterator[IO[Any]]:
    """Write to a temporary file beside ``path``, then rename it over ``path``.

    On any error the temporary file is removed and ``path`` is left as it was.
    """
    target = Path(path)
    folder = target.parent
    if not folder.is_dir():
        raise FileNotFoundError(errno.ENOENT, "output folder does not exist", str(folder))
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".part", dir=folder)
    try:
        with os.fdopen(fd, mode) as fh:
            yield fh
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, target)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


def _format_rows(fmt: str, values: NDArray[Any], chunk: int = 200_000) -> Iterator[str]:
    """Rows of ``values`` formatted with ``fmt`` (one row's format), in chunks of text."""
    for start in range(0, len(values), chunk):  # one %-format call per chunk of rows
        block = values[start:start + chunk]
        yield (fmt * len(block)) % tuple(block.ravel().tolist())


def write_off(path: str | os.PathLike[str], mesh: TriangleMesh) -> Path:
    """Write ``mesh`` as ASCII OFF: vertices (17 significant digits) and triangles.

    The file R users exchange (R's OFF export of an ``ashape3d`` shape: vertices and the
    triangles of the shape). Written atomically (temporary file, then rename).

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
    v = np.asarray(mesh.vertices, dtype=np.float64).reshape(-1, 3)
    f = np.asarray(mesh.faces, dtype=np.int64).reshape(-1, 3)
    with _atomic(path, "w") as fh:
        fh.write(f"OFF\n{len(v)} {len(f)} 0\n")
        for part in _format_rows("%.17g %.17g %.17g\n", v):
            fh.write(part)
        for part in _format_rows("3 %d %d %d\n", f):
            fh.write(part)
    return Path(path)


def write_ply(path: str | os.PathLike[str], mesh: TriangleMesh) -> Path:
    """Write ``mesh`` as binary little-endian PLY with its attributes.

    Vertex properties: ``double x, y, z``; ``double nx, ny, nz`` and ``uchar red, green,
    blue`` when the mesh has normals / colours; ``int component`` (the vertex's component,
    -1 unknown) and ``int input_index`` (its row in the input cloud, -1 unknown).
    Face properties: ``list uchar int vertex_indices``; ``uchar class`` (State code:
    2 regular, 1 singular); ``double quality`` (the face's entry alpha, a radius: the face is
    in the shape for every alpha above it); ``int component``. MeshLab reads ``quality`` as
    face quality. Written atomically (temporary file, then rename).

    Returns
    -------
    Path
        The file written.
    """
    from ._version import __version__

    v = np.asarray(mesh.vertices, dtype=np.float64).reshape(-1, 3)
    f = np.asarray(mesh.faces, dtype=np.int64).reshape(-1, 3)
    nv, nf = len(v), len(f)
    vfields: list[tuple[str, str]] = [("x", "<f8"), ("y", "<f8"), ("z", "<f8")]
    normals = getattr(mesh, "vertex_normals", None)
    colors = getattr(mesh, "vertex_colors", None)
    if normals is not None:
        vfields += [("nx", "<f8"), ("ny", "<f8"), ("nz", "<f8")]
    if colors is not None:
        vfields += [("red", "u1"), ("green", "u1"), ("blue", "u1")]
    vfields += [("component", "<i4"), ("input_index", "<i4")]
    vert = np.zeros(nv, dtype=vfields)
    vert["x"], vert["y"], vert["z"] = v[:, 0], v[:, 1], v[:, 2]
    if normals is not None:
        nrm = np.asarray(normals, dtype=np.float64)
        vert["nx"], vert["ny"], vert["nz"] = nrm[:, 0], nrm[:, 1], nrm[:, 2]
    if colors is not None:
        c = np.round(np.clip(np.asarray(colors, dtype=np.float64), 0, 1) * 255).astype(np.uint8)
        vert["red"], vert["green"], vert["blue"] = c[:, 0], c[:, 1], c[:, 2]
    vert["component"] = _attr(mesh, "vertex_component", nv, -1)
    vert["input_index"] = _attr(mesh, "vertex_ids", nv, -1)
    face = np.zeros(nf, dtype=[("n", "u1"), ("v", "<i4", (3,)), ("class", "u1"),
                               ("quality", "<f8"), ("component", "<i4")])
    face["n"] = 3
    face["v"] = f
    face["class"] = _attr(mesh, "face_class", nf, 2)
    face["quality"] = _attr(mesh, "face_alpha", nf, np.nan)
    face["component"] = _attr(mesh, "face_component", nf, -1)
    alpha = getattr(mesh, "alpha", None)
    names = {"<f8": "double", "u1": "uchar", "<i4": "int"}
    header = ["ply", "format binary_little_endian 1.0",
              f"comment alphashape3d-plugins {__version__}"]
    if alpha is not None:
        header.append(f"comment alpha {float(alpha)!r} (a radius)")
    header += ["comment face class: 2 regular, 1 singular (Edelsbrunner-Muecke states)",
               "comment face quality: entry alpha of the face (a radius)",
               f"element vertex {nv}"]
    header += [f"property {names[t]} {n}" for n, t in vfields]
    header += [f"element face {nf}", "property list uchar int vertex_indices",
               "property uchar class", "property double quality", "property int component",
               "end_header"]
    with _atomic(path, "wb") as fh:
        fh.write(("\n".join(header) + "\n").encode("ascii"))
        fh.write(vert.tobytes())
        fh.write(face.tobytes())
    return Path(path)


def _attr(mesh: Any, name: str, size: int, default: float) -> NDArray[Any]:
    val = getattr(mesh, name, None)
    return np.full(size, default) if val is None else np.asarray(val)


def write_obj(path: str | os.PathLike[str], mesh: TriangleMesh) -> Path:
    """Write ``mesh`` as Wavefront OBJ (``v x y z [r g b]`` and 1-based ``f i j k``)."""
    v = np.asarray(mesh.vertices, dtype=np.float64).reshape(-1, 3)
    f = np.asarray(mesh.faces, dtype=np.int64).reshape(-1, 3) + 1
    colors = getattr(mesh, "vertex_colors", None)
    with _atomic(path, "w") as fh:
        fh.write("# alphashape3d-plugins\n")
        if colors is not None:
            rows = np.hstack([v, np.asarray(colors, dtype=np.float64)])
            parts = _format_rows("v %.17g %.17g %.17g %.6g %.6g %.6g\n", rows)
        else:
            parts = _format_rows("v %.17g %.17g %.17g\n", v)
        for part in parts:
            fh.write(part)
        for part in _format_rows("f %d %d %d\n", f):
            fh.write(part)
    return Path(path)


def write_stl(path: str | os.PathLike[str], mesh: TriangleMesh) -> Path:
    """Write ``mesh`` as binary STL (float32 coordinates, as the format has it)."""
    v = np.asarray(mesh.vertices, dtype=np.float64).reshape(-1, 3)
    f = np.asarray(mesh.faces, dtype=np.int64).reshape(-1, 3)
    tri = v[f]
    n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    length = np.linalg.norm(n, axis=1, keepdims=True)
    n = np.divide(n, length, out=np.zeros_like(n), where=length > 0)
    rec = np.zeros(len(f), dtype=[("n", "<f4", 3), ("v", "<f4", (3, 3)), ("attr", "<u2")])
    rec["n"] = n
    rec["v"] = tri
    head = b"alphashape3d-plugins binary STL".ljust(80, b" ")
    with _atomic(path, "wb") as fh:
        fh.write(head)
        fh.write(np.uint32(len(f)).tobytes())
        fh.write(rec.tobytes())
    return Path(path)


def write_glb(path: str | os.PathLike[str], mesh: TriangleMesh) -> Path:
    """Write ``mesh`` as binary glTF (GLB) through trimesh (extra ``trimesh``)."""
    trimesh = require("trimesh", extra="trimesh")
    colors = getattr(mesh, "vertex_colors", None)
    tm = trimesh.Trimesh(vertices=np.asarray(mesh.vertices), faces=np.asarray(mesh.faces),
                         vertex_colors=None if colors is None else np.asarray(colors),
                         process=False)
    blob = tm.export(file_type="glb")
    with _atomic(path, "wb") as fh:
        fh.write(blob)
    return Path(path)


_WRITERS: dict[str, Callable[[Any, Any], Path]] = {
    ".ply": write_ply, ".off": write_off, ".obj": write_obj, ".stl": write_stl,
    ".glb": write_glb,
}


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
    ext = Path(path).suffix.lower()
    writer = _WRITERS.get(ext)
    if writer is None:
        raise ValueError(f"{path}: unknown mesh file type {ext or '(no extension)'!r}; "
                         f"writable: {', '.join(e[1:].upper() for e in WRITE_FORMATS)}")
    return writer(path, mesh)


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
    """
    pts = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    cols = dict(columns or {})
    ext = Path(path).suffix.lower()
    if ext == ".npy":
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
        with _atomic(path, "wb") as fh:
            np.save(fh, arr, allow_pickle=False)
        return Path(path)
    if ext not in (".csv", ".txt", ".xyz"):
        raise ValueError(f"{path}: unknown point file type {ext!r}; writable: CSV, TXT, XYZ, "
                         "NPY")
    sep = "," if ext == ".csv" else " "
    names = ["x", "y", "z", *cols]
    fmts = ["%.17g"] * 3
    data = [pts]
    for c in cols.values():
        c = np.asarray(c)
        integral = np.issubdtype(c.dtype, np.integer) or c.dtype == np.bool_
        fmts.append("%d" if integral else "%.17g")
        data.append(c.reshape(-1, 1).astype(np.int64 if integral else np.float64))
    table = np.hstack(data)
    row = sep.join(fmts) + "\n"
    with _atomic(path, "w") as fh:
        fh.write((sep.join(names) if ext == ".csv" else "# " + " ".join(names)) + "\n")
        for part in _format_rows(row, table):
            fh.write(part)
    return Path(path)
