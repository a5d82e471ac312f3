"""Text point lists: XYZ, TXT, CSV, ASC and PTS; read, and write (CSV, TXT, XYZ).

Rows of numbers separated by whitespace, ``,`` or ``;``; ``#`` and ``//`` comments.

* A first row is a **header** only if it cannot be read as numbers and holds a name (a cell
  starting with a letter that is not a spelling of infinity or NaN): ``x,y,z`` is a header;
  ``"0.1","0.2","0.3"`` (quoted numbers), a row after a UTF-8 byte-order mark (Excel's "CSV
  UTF-8") and ``infinity 0 0`` are data (the last one is then refused as non-finite by the
  validation of the points, never dropped silently).
* Header names choose the columns: ``x y z``, ``nx ny nz``, ``r g b`` / ``red green blue``.
* A first row holding one whole number is a point count (PTS, and some XYZ exporters); in
  ``.pts`` files every such row is (a PTS file may hold several scans, each after its count).
* PTS rows are ``x y z [intensity [r g b]]`` (Leica / Faro's export, intensity then 8-bit
  colours) or ``x y z r g b``.

The file is read in bounded chunks; binary data is refused from its first chunk.
"""

from __future__ import annotations

import logging
import os
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..util.files import atomic_write
from ._common import (
    FileFormat,
    _Bad,
    batches,
    colors01,
    data_lines,
    format_rows,
    stack_tables,
    table,
)

__all__ = ["read_text", "write_text", "is_number", "FORMATS"]

log = logging.getLogger(__name__)

_NON_FINITE = {"nan", "+nan", "-nan", "inf", "+inf", "-inf", "infinity", "+infinity",
               "-infinity"}


def is_number(cell: str) -> bool:
    """Whether a cell (quotes and blanks stripped) is a decimal number, inf or NaN.

    Stricter than ``float()``: underscores (``1_0``) are not numbers.

    Examples
    --------
    >>> [is_number(c) for c in ("0.1", '"0.2"', "-Infinity", "nan", "1_0", "x")]
    [True, True, True, True, False, False]
    """
    c = cell.strip().strip("\"'").strip()
    if not c or "_" in c:
        return False
    try:
        float(c)
    except ValueError:
        return False
    return True


def _is_name(cell: str) -> bool:
    c = cell.strip().strip("\"'").strip()
    return bool(c) and (c[0].isalpha() or c[0] == "_") and c.lower() not in _NON_FINITE


def _cells(line: str, delimiter: str | None) -> list[str]:
    return [c.strip() for c in (line.split(delimiter) if delimiter else line.split())]


def _delimiter(line: str) -> str | None:
    return next((d for d in (",", ";") if d in line), None)  # else whitespace


def read_text(path: Path, size: int) -> tuple[NDArray[np.float64], dict[str, Any]]:
    """Points and attributes of a text point list (the reader behind ``read_points``)."""
    ext = path.suffix.lower()
    pts_file = ext == ".pts"
    with open(path, "rb") as fh:
        lines = (ln for ln in data_lines(fh, "point list") if not ln.startswith("//"))
        first = next(lines, None)
        if first is None:
            raise _Bad("holds only comments or blank lines")
        delimiter = _delimiter(first)
        cells = _cells(first, delimiter)
        names: list[str] | None = None
        count: int | None = None
        pending: list[str] = []
        if len(cells) == 1 and cells[0].isdigit():
            count = int(cells[0])
        elif not all(is_number(c) for c in cells) and any(_is_name(c) for c in cells):
            names = [c.strip("\"' ").lower() for c in cells]
        else:
            pending = [first]
        if not pending:
            nxt = next(lines, None)
            if nxt is None:
                raise _Bad("holds a header line but no points" if names is not None
                           else "holds a point count but no points")
            pending = [nxt]
            delimiter = _delimiter(nxt)
        quoted = '"' in pending[0] or "'" in pending[0]
        parts: list[NDArray[np.float64]] = []
        n_counts = 0

        def rows() -> Any:
            yield from pending
            yield from lines

        for batch in batches(rows()):
            if quoted:
                batch = [ln.replace('"', "").replace("'", "") for ln in batch]
            if pts_file:
                keep = [ln for ln in batch if len(ln.split()) != 1]
                n_counts += len(batch) - len(keep)
                batch = keep
                if not batch:
                    continue
            parts.append(table(batch, "point rows", delimiter=delimiter))
    tab = stack_tables(parts)
    if tab.shape[1] < 3:
        raise _Bad(f"point rows have {tab.shape[1]} column(s), need at least x y z")
    if count is not None and count != len(tab) and not n_counts:
        log.warning("%s: the first line says %d points, the file has %d", path, count,
                    len(tab))
    attrs: dict[str, Any] = {"format": ext.lstrip(".") or "text"}
    cols = {n: i for i, n in enumerate(names or []) if i < tab.shape[1]}

    def named(*keys: str) -> list[int] | None:
        idx = [cols[k] for k in keys if k in cols]
        return idx if len(idx) == len(keys) else None

    points = np.ascontiguousarray(tab[:, named("x", "y", "z") or [0, 1, 2]])
    normal = named("nx", "ny", "nz")
    if normal:
        attrs["normals"] = tab[:, normal]
    rgb = named("r", "g", "b") or named("red", "green", "blue")
    if rgb:
        attrs["colors"] = colors01(tab[:, rgb])
    if "intensity" in cols:
        attrs["intensity"] = tab[:, cols["intensity"]]
    if pts_file and names is None:
        width = tab.shape[1]
        if width in (4, 7):
            attrs["intensity"] = tab[:, 3].copy()
        if width >= 6:
            attrs["colors"] = np.clip(tab[:, width - 3:width] / 255.0, 0.0, 1.0)  # 8-bit
    return points, attrs


def write_text(path: str | os.PathLike[str], points: NDArray[Any],
               columns: dict[str, NDArray[Any]] | None = None) -> Path:
    """Write points (and extra per-point columns) as CSV, TXT or XYZ text, atomically.

    ``.csv``: comma-separated with a header line; ``.txt`` / ``.xyz``: space-separated, the
    header as a ``#`` comment. Coordinates with 17 significant digits (they read back
    bit-exact); integer and boolean columns as integers.
    """
    pts = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    cols = dict(columns or {})
    ext = Path(path).suffix.lower()
    sep = "," if ext == ".csv" else " "
    names = ["x", "y", "z", *cols]
    fmts = ["%.17g"] * 3
    data = [pts]
    for c in cols.values():
        c = np.asarray(c)
        integral = np.issubdtype(c.dtype, np.integer) or c.dtype == np.bool_
        fmts.append("%d" if integral else "%.17g")
        data.append(c.reshape(-1, 1).astype(np.int64 if integral else np.float64))
    tab = np.hstack(data)
    row = sep.join(fmts) + "\n"
    with atomic_write(path, "w") as fh:
        fh.write((sep.join(names) if ext == ".csv" else "# " + " ".join(names)) + "\n")
        for part in format_rows(row, tab):
            fh.write(part)
    return Path(path)


#: Registry entries of this module (see :data:`alphashape3d_plugins.io.FORMATS`).
FORMATS = (
    FileFormat("text", (".xyz", ".txt", ".csv", ".asc"), read=read_text,
               write_points=write_text),
    FileFormat("pts", (".pts",), read=read_text),
)
