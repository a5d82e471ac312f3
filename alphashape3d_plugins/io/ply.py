"""PLY (Stanford polygon files): ASCII and binary of either endianness, read and write.

Reading checks the magic and the header first (at most 1 MiB), then every element's size
against the bytes the file has, before anything is allocated; the body is read record by
record type with ``numpy.fromfile`` (binary) or in bounded batches of lines (ASCII).
"""

from __future__ import annotations

import logging
import os
import re
from dataclasses import dataclass
from pathlib import Path
from typing import IO, TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from .._version import __version__
from ..util.files import atomic_write
from ._common import (
    FileFormat,
    _Bad,
    batches,
    check_faces,
    data_lines,
    fan,
    mesh_arrays,
    polygon_lines,
    read_head,
    stack_tables,
    table,
)

if TYPE_CHECKING:
    from ..mesh import TriangleMesh

__all__ = ["read_ply", "write_ply", "FORMATS"]

log = logging.getLogger(__name__)

_TYPES = {
    "char": "i1", "int8": "i1", "uchar": "u1", "uint8": "u1", "short": "i2", "int16": "i2",
    "ushort": "u2", "uint16": "u2", "int": "i4", "int32": "i4", "uint": "u4", "uint32": "u4",
    "float": "f4", "float32": "f4", "double": "f8", "float64": "f8",
}
_MAX_HEADER = 1 << 20  # a PLY header longer than 1 MiB is not a PLY header


@dataclass
class _Property:
    name: str
    dtype: str  # value type (list item type for lists)
    count_dtype: str | None = None  # set for list properties


@dataclass
class _Element:
    name: str
    count: int
    props: list[_Property]


def _header(data: bytes) -> tuple[str, list[_Element], int]:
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
    elements: list[_Element] = []
    for no, raw in enumerate(header.splitlines()[1:], start=2):
        words = raw.split()
        if not words or words[0] in ("end_header", "obj_info", "comment"):
            continue
        key = words[0]
        if key == "format":
            if len(words) < 2 or words[1] not in ("ascii", "binary_little_endian",
                                                  "binary_big_endian"):
                raise _Bad(f"PLY header line {no}: unknown format {raw.strip()!r}")
            fmt = words[1]
        elif key == "element":
            if len(words) != 3 or not words[2].isdigit():
                raise _Bad(f"PLY header line {no}: expected 'element NAME COUNT', "
                           f"got {raw.strip()!r}")
            elements.append(_Element(words[1], int(words[2]), []))
        elif key == "property":
            if not elements:
                raise _Bad(f"PLY header line {no}: property before any element")
            if len(words) == 5 and words[1] == "list":
                if words[2] not in _TYPES or words[3] not in _TYPES:
                    raise _Bad(f"PLY header line {no}: unknown type in {raw.strip()!r}")
                elements[-1].props.append(
                    _Property(words[4], _TYPES[words[3]], _TYPES[words[2]]))
            elif len(words) == 3 and words[1] in _TYPES:
                elements[-1].props.append(_Property(words[2], _TYPES[words[1]]))
            else:
                raise _Bad(f"PLY header line {no}: cannot read property {raw.strip()!r}")
        else:
            raise _Bad(f"PLY header line {no}: unknown keyword {key!r}")
    if not fmt:
        raise _Bad("PLY header has no 'format' line")
    return fmt, elements, end


def read_ply(path: Path, size: int) -> tuple[NDArray[np.float64], dict[str, Any]]:
    """Points and attributes of a PLY file (the reader behind :func:`~..read_points`)."""
    with open(path, "rb") as fh:
        fmt, elements, offset = _header(read_head(fh, _MAX_HEADER, b"end_header"))
        vertex = next((e for e in elements if e.name == "vertex"), None)
        if vertex is None:
            raise _Bad("PLY file has no 'vertex' element")
        names = {p.name for p in vertex.props}
        if not {"x", "y", "z"} <= names:
            raise _Bad(f"PLY vertex element lacks x, y, z properties (has {sorted(names)})")
        if any(p.count_dtype for p in vertex.props):
            raise _Bad("PLY vertex element has a list property: not a point cloud")
        fh.seek(offset)
        if fmt == "ascii":
            values = _ascii(fh, offset, size, elements)
        else:
            endian = "<" if fmt.endswith("little_endian") else ">"
            values = _binary(fh, offset, size, elements, endian)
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
            faces = np.asarray(face[key], dtype=np.int64).reshape(-1, 3)
            check_faces(faces, len(points))
            attrs["faces"] = faces
        for name, arr in face.items():
            if name not in ("vertex_indices", "vertex_index"):
                attrs[f"face_{name}"] = arr
    return points, attrs


def _ascii(fh: IO[bytes], offset: int, size: int, elements: list[_Element]
           ) -> dict[str, dict[str, Any]]:
    remaining = size - offset
    need = sum(el.count * 2 * max(len(el.props), 1) for el in elements)  # "v " per value
    if need > remaining:
        el = max(elements, key=lambda e: e.count)
        raise _Bad(f"PLY header promises {el.count} {el.name} lines, but the file has only "
                   f"{remaining} bytes after the header (truncated file or wrong count)")
    lines = data_lines(fh, "PLY", comment="\0", start=offset)  # no comments in PLY bodies
    out: dict[str, dict[str, Any]] = {}
    for el in elements:
        lists = [p for p in el.props if p.count_dtype]
        got = 0
        parts: list[Any] = []
        for rows in batches(lines, el.count):
            got += len(rows)
            if not lists:
                tab = table(rows, f"PLY {el.name} data")
                if tab.shape[1] < len(el.props):
                    raise _Bad(f"PLY {el.name} lines have {tab.shape[1]} values, the header "
                               f"declares {len(el.props)} properties")
                parts.append(tab)
            elif el.props[0].count_dtype:
                parts.append(_ascii_lists(rows, el))
        if got < el.count:
            raise _Bad(f"PLY header promises {el.count} {el.name} lines, but only {got} "
                       "lines remain (truncated file or wrong count)")
        if not lists:
            tab = stack_tables(parts) if parts else np.empty((0, len(el.props)))
            out[el.name] = {p.name: tab[:, i].astype(p.dtype) for i, p in enumerate(el.props)}
        elif el.props[0].count_dtype:
            merged: dict[str, Any] = {}
            for key in (parts[0] if parts else {el.props[0].name: None}):
                vals = [p[key] for p in parts if key in p]
                merged[key] = (np.concatenate(vals) if vals
                               else np.empty((0, 3), dtype=np.int64))
            out[el.name] = merged
        else:
            log.info("PLY element %r: list after scalar properties in ASCII is not read",
                     el.name)
    return out


def _ascii_lists(rows: list[str], el: _Element) -> dict[str, Any]:
    """An ASCII element whose first property is a list (faces); scalar properties after the
    list are kept for triangles only (one value per written face)."""
    faces, rest = polygon_lines(rows, f"PLY {el.name}")
    res: dict[str, Any] = {el.props[0].name: faces}
    if rest is not None and len(faces) == len(rows):
        for i, p in enumerate(el.props[1:]):
            if i < rest.shape[1] and not p.count_dtype:
                res[p.name] = rest[:, i].astype(p.dtype)
    return res


def _binary(fh: IO[bytes], offset: int, size: int, elements: list[_Element], endian: str
            ) -> dict[str, dict[str, Any]]:
    out: dict[str, dict[str, Any]] = {}
    seen_vertex = False
    for el in elements:
        remaining = size - offset
        if not any(p.count_dtype for p in el.props):
            dt = np.dtype([(p.name, endian + p.dtype) for p in el.props])
            need = el.count * dt.itemsize
            if need > remaining:  # checked before anything is allocated
                raise _Bad(f"PLY header promises {el.count} {el.name} records of {dt.itemsize} "
                           f"bytes ({need} bytes), but only {remaining} bytes follow "
                           "(truncated file or wrong count)")
            fh.seek(offset)
            arr = np.fromfile(fh, dtype=dt, count=el.count)
            out[el.name] = {p.name: _native(arr[p.name]) for p in el.props}
            offset += need
        else:
            parsed = _binary_uniform_lists(fh, offset, size, el, endian)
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


def _binary_uniform_lists(fh: IO[bytes], offset: int, size: int, el: _Element, endian: str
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
            if at + cdt.itemsize > size:
                raise _Bad(f"PLY {el.name} data end early (truncated file)")
            fh.seek(at)
            k = int(np.frombuffer(fh.read(cdt.itemsize), dtype=cdt, count=1)[0])
            fields.append((p.name + "__n", cdt))
            fields.append((p.name, np.dtype(endian + p.dtype), (k,)))
            at += cdt.itemsize + k * np.dtype(p.dtype).itemsize
        else:
            fields.append((p.name, np.dtype(endian + p.dtype)))
            at += np.dtype(p.dtype).itemsize
    dt = np.dtype(fields)
    remaining = size - offset
    fit = min(el.count, remaining // dt.itemsize)  # never more than the file holds
    fh.seek(offset)
    arr = np.fromfile(fh, dtype=dt, count=fit)
    counts = [arr[p.name + "__n"] for p in el.props if p.count_dtype]
    if any((c != c[0]).any() for c in counts if len(c)):
        return None
    if fit < el.count:
        raise _Bad(f"PLY header promises {el.count} {el.name} records of {dt.itemsize} bytes "
                   f"({el.count * dt.itemsize} bytes), but only {remaining} bytes follow "
                   "(truncated file or wrong count)")
    res: dict[str, Any] = {}
    for p in el.props:
        vals = _native(arr[p.name])
        if p.count_dtype and p.name.startswith("vertex_ind"):
            vals = fan(vals.astype(np.int64))
        res[p.name] = vals
    return res, offset + el.count * dt.itemsize


def _native(a: NDArray[Any]) -> NDArray[Any]:
    """A copy of ``a`` in native byte order (PLY data may be big-endian)."""
    return np.ascontiguousarray(a, dtype=a.dtype.newbyteorder("="))


def _attr(mesh: Any, name: str, size: int, default: float) -> NDArray[Any]:
    val = getattr(mesh, name, None)
    return np.full(size, default) if val is None else np.asarray(val)


def write_ply(path: str | os.PathLike[str], mesh: TriangleMesh) -> Path:
    """Write ``mesh`` as binary little-endian PLY with its attributes.

    Vertex properties: ``double x, y, z``; ``double nx, ny, nz`` and ``uchar red, green,
    blue`` when the mesh has normals / colours; ``int component`` (the vertex's component,
    -1 unknown) and ``int input_index`` (its row in the input cloud, -1 unknown).
    Face properties: ``list uchar int vertex_indices``; ``uchar class`` (State code:
    2 regular, 1 singular); ``double quality`` (the face's entry alpha, a radius: the face is
    in the shape for every alpha above it); ``int component``. MeshLab reads ``quality`` as
    face quality. An empty mesh gives a valid file with 0 vertices and 0 faces. Written
    atomically (:func:`~alphashape3d_plugins.util.files.atomic_write`).

    Returns
    -------
    Path
        The file written.
    """
    v, f = mesh_arrays(mesh)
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
    with atomic_write(path, "wb") as fh:
        fh.write(("\n".join(header) + "\n").encode("ascii"))
        fh.write(vert.tobytes())
        fh.write(face.tobytes())
    return Path(path)


#: Registry entries of this module (see :data:`alphashape3d_plugins.io.FORMATS`).
FORMATS = (FileFormat("ply", (".ply",), read=read_ply, write_mesh=write_ply),)
