"""What every format module of :mod:`alphashape3d_plugins.io` shares.

The registry entry type (:class:`FileFormat`), the error type, bounded reading (text in
chunks that end at line ends, every chunk checked for NUL bytes, so a file is refused from
its first bytes, never read whole first), and the small vectorized helpers (fan
triangulation, index checks, colours, row formatting).
"""

from __future__ import annotations

import itertools
import os
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import IO, TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

if TYPE_CHECKING:
    from ..mesh import TriangleMesh

#: Bytes read at once from a text file (also the bound on the memory a refusal costs).
CHUNK_BYTES = 1 << 23
#: Lines parsed at once (one numpy call per batch).
BATCH_LINES = 1 << 18
#: A line longer than this is not a line of a point or mesh file.
MAX_LINE = 1 << 20

Points = NDArray[np.float64]
Attrs = dict[str, Any]
Reader = Callable[[Path, int], tuple[Points, Attrs]]
MeshWriter = Callable[[Any, Any], Path]
PointWriter = Callable[[Any, Any, Any], Path]


@dataclass(frozen=True)
class FileFormat:
    """One registry entry: a file format, its extensions, its reader and writers.

    Attributes
    ----------
    name : str
        Short name (``"ply"``), the value of ``read_points(..., format=)``.
    extensions : tuple of str
        Lower-case extensions with the dot (``(".ply",)``).
    read : callable, optional
        ``read(path, size) -> (points, attributes)``; raises :class:`_Bad` for a bad file.
    write_mesh : callable, optional
        ``write_mesh(path, mesh) -> Path``.
    write_points : callable, optional
        ``write_points(path, points, columns) -> Path``.
    extra : str, optional
        The pip extra of an optional dependency the format needs.
    """

    name: str
    extensions: tuple[str, ...]
    read: Reader | None = None
    write_mesh: MeshWriter | None = None
    write_points: PointWriter | None = None
    extra: str | None = None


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


# ---------------------------------------------------------------------------- bounded text
def text_chunks(fh: IO[bytes], what: str, *, start: int = 0,
                chunk: int | None = None) -> Iterator[str]:
    """The file's text from the current position, in pieces that end at line ends.

    Every piece is checked for NUL bytes before it is decoded, so binary data is refused after
    at most ``chunk`` bytes; a UTF-8 byte-order mark at the start is dropped.
    """
    chunk = CHUNK_BYTES if chunk is None else chunk
    rest = b""
    offset = start
    first = True
    while True:
        block = fh.read(chunk)
        if not block:
            break
        nul = block.find(b"\0")
        if nul >= 0:
            raise _Bad(f"is binary data (a NUL byte at offset {offset + nul}), not {what} "
                       "text as expected")
        offset += len(block)
        data = rest + block if rest else block
        cut = data.rfind(b"\n") + 1
        if cut == 0:
            if len(data) > max(MAX_LINE, chunk):
                raise _Bad(f"has a line longer than {MAX_LINE} bytes: not {what} text")
            rest = data
            continue
        rest = data[cut:]
        piece = data[:cut].decode("utf-8", errors="replace")
        if first:
            piece = piece.removeprefix("\ufeff")
            first = False
        yield piece
    if rest:
        piece = rest.decode("utf-8", errors="replace")
        yield piece.removeprefix("\ufeff") if first else piece


def clean_lines(text: str, comment: str = "#") -> list[str]:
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


def data_lines(fh: IO[bytes], what: str, comment: str = "#", *, start: int = 0
               ) -> Iterator[str]:
    """The file's non-blank, comment-free lines, read in bounded chunks."""
    for piece in text_chunks(fh, what, start=start):
        yield from clean_lines(piece, comment)


def batches(lines: Iterable[str], count: int | None = None,
            size: int | None = None) -> Iterator[list[str]]:
    """Lists of at most ``size`` lines, ``count`` lines in all (all when None)."""
    size = BATCH_LINES if size is None else size
    it = iter(lines) if count is None else itertools.islice(lines, count)
    while True:
        batch = list(itertools.islice(it, size))
        if not batch:
            return
        yield batch


def table(lines: list[str], what: str, *, delimiter: str | None = None,
          quotechar: str | None = None) -> NDArray[np.float64]:
    """A numeric table, shape (len(lines), k), or the rows' common first columns if ragged."""
    if not lines:
        return np.empty((0, 0))
    try:
        return np.loadtxt(lines, dtype=np.float64, ndmin=2, delimiter=delimiter, comments=None,
                          quotechar=quotechar)
    except ValueError as exc:
        if "columns changed" not in str(exc):
            raise _Bad(f"{what}: {exc}") from None
    rows = [ln.split(delimiter) for ln in lines]
    width = min(len(r) for r in rows)
    cells = [[c.strip().strip("\"'") for c in r[:width]] for r in rows]
    if any("_" in c for r in cells for c in r):
        raise _Bad(f"{what}: a value holds '_', which is not a number")
    try:
        return np.array(cells, dtype=np.float64).reshape(len(rows), width)
    except ValueError as exc:
        raise _Bad(f"{what}: {exc}") from None


def stack_tables(parts: list[NDArray[np.float64]]) -> NDArray[np.float64]:
    """Row-concatenate tables of batches, keeping the columns every batch has."""
    if not parts:
        return np.empty((0, 0))
    width = min(p.shape[1] for p in parts)
    return np.concatenate([p[:, :width] for p in parts]) if len(parts) > 1 else parts[0]


def read_head(fh: IO[bytes], limit: int, until: bytes) -> bytes:
    """Bytes from the start up to ``limit``, read in small pieces, stopping after ``until``."""
    data = b""
    while len(data) < limit:
        block = fh.read(min(1 << 16, limit - len(data)))
        if not block:
            break
        data += block
        if until in data:
            break
    return data


# ---------------------------------------------------------------------------- arrays
def as_indices(values: NDArray[np.float64], what: str) -> NDArray[np.int64]:
    if values.size and not (np.isfinite(values).all() and (values == np.round(values)).all()):
        raise _Bad(f"{what} are not whole numbers: wrong counts in the header, or not a mesh")
    return values.astype(np.int64)


def fan(polys: NDArray[np.int64]) -> NDArray[np.int64]:
    """Fan-triangulate polygons of one size k, shape (m, k) -> (m (k - 2), 3)."""
    m, k = polys.shape
    if k < 3:
        return np.empty((0, 3), dtype=np.int64)
    j = np.arange(1, k - 1)
    tris = np.stack([np.broadcast_to(polys[:, :1], (m, k - 2)), polys[:, j], polys[:, j + 1]],
                    axis=-1)
    return tris.reshape(-1, 3)


def fan_ragged(flat: NDArray[np.int64], sizes: NDArray[np.int64]) -> NDArray[np.int64]:
    """Fan-triangulate polygons of mixed sizes given as a flat index list and sizes; the
    triangles come in the polygons' order (polygons of fewer than 3 vertices give none)."""
    starts = np.cumsum(sizes) - sizes
    n_tris = np.maximum(sizes - 2, 0)
    out_starts = np.cumsum(n_tris) - n_tris
    out = np.empty((int(n_tris.sum()), 3), dtype=np.int64)
    for k in np.unique(sizes[sizes >= 3]):  # one vectorized pass per distinct polygon size
        rows = np.flatnonzero(sizes == k)
        tris = fan(flat[starts[rows][:, None] + np.arange(k)])
        out[(out_starts[rows][:, None] + np.arange(k - 2)).ravel()] = tris
    return out


def polygon_lines(rows: list[str], what: str
                  ) -> tuple[NDArray[np.int64], NDArray[np.float64] | None]:
    """Triangles of ``k i j ...`` lines (vertex count first), fan-triangulated, and the values
    that follow the k indices, shape (m, c), when every line has the same k (else None).

    The common case (every polygon of one size) is one ``np.loadtxt``; mixed sizes are split
    into tokens once and triangulated one polygon size at a time."""
    tab = None
    try:
        tab = np.loadtxt(rows, dtype=np.float64, ndmin=2, comments=None)
    except ValueError:
        pass
    if tab is not None and len(tab) and (tab[:, 0] == tab[0, 0]).all():
        k = int(as_indices(tab[:1, 0], f"{what} vertex counts")[0])
        if k < 1 or tab.shape[1] < 1 + k:
            raise _Bad(f"{what} lines are shorter than their vertex counts ('k i j ...' with k "
                       "indices): wrong counts in the header?")
        return fan(as_indices(tab[:, 1:1 + k], f"{what} indices")), tab[:, 1 + k:]
    tokens = [r.split() for r in rows]
    try:
        sizes = np.array([int(t[0]) for t in tokens], dtype=np.int64)
        flat = np.array([v for t, k in zip(tokens, sizes, strict=True) for v in t[1:1 + k]],
                        dtype=np.float64)
    except (ValueError, IndexError):
        raise _Bad(f"{what} lines are not 'k i j ...' (vertex count first): wrong counts "
                   "in the header?") from None
    if (sizes < 1).any() or len(flat) != sizes.sum():
        raise _Bad(f"{what} lines are shorter than their vertex counts")
    return fan_ragged(as_indices(flat, f"{what} indices"), sizes), None


def check_faces(faces: NDArray[np.int64], n_vertices: int) -> None:
    if not faces.size:
        return
    bad = (faces < 0) | (faces >= n_vertices)
    if bad.any():
        row = int(np.flatnonzero(bad.any(axis=1))[0])
        value = int(faces[row][bad[row]][0])
        raise _Bad(f"face {row} refers to vertex {value}, but the file has {n_vertices} "
                   f"vertices (0..{n_vertices - 1})")


def colors01(values: NDArray[np.float64]) -> NDArray[np.float64]:
    """Colours as floats in [0, 1] (8-bit integer colours are divided by 255)."""
    v = np.asarray(values, dtype=np.float64)
    if v.size and v.max() > 1.0:
        v = v / 255.0
    return np.clip(v, 0.0, 1.0)


def mesh_arrays(mesh: TriangleMesh) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """``(vertices (V, 3) float64, faces (F, 3) int64)`` of a mesh-like object."""
    v = np.asarray(mesh.vertices, dtype=np.float64).reshape(-1, 3)
    f = np.asarray(mesh.faces, dtype=np.int64).reshape(-1, 3)
    return v, f


def format_rows(fmt: str, values: NDArray[Any], chunk: int = 200_000) -> Iterator[str]:
    """Rows of ``values`` formatted with ``fmt`` (one row's format), in chunks of text."""
    for start in range(0, len(values), chunk):  # one %-format call per chunk of rows
        block = values[start:start + chunk]
        yield (fmt * len(block)) % tuple(block.ravel().tolist())


def suffix(path: str | os.PathLike[str]) -> str:
    return Path(path).suffix.lower()
