"""The partition pass: stream the points once, bin them into tiles with halos in ``workdir``.

A tile is a half-open core box of a regular grid over the cloud's bounding box plus every point
within ``halo`` (>= 2 * alpha_max, plus a rounding margin) of that box, in every axis (a box
halo contains the Euclidean one). Points are read in chunks of ``chunk`` rows, in input order,
so each tile's file lists its points by increasing global index: tiles triangulate the user's
own float64 coordinates, in the same relative order everywhere.

A source the workers can read by path (a ``.npy`` file, LAS/LAZ files) is cut into
:class:`Piece` s of ``CHUNK`` rows, and each piece is binned by a worker into part files of its
own (:func:`partition_piece`); a tile reads its parts in piece order (:func:`tile_parts`), so
its file is the same as from the client's stream (:func:`partition`).
"""

from __future__ import annotations

import logging
import os
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..util import arrays

__all__ = ["TileGrid", "Source", "Piece", "open_source", "choose_grid", "partition",
           "partition_piece", "piece_bounds", "tile_parts", "tile_points_for_memory"]

log = logging.getLogger(__name__)

#: Rows per chunk of the partition pass (about 100 MB of work arrays per chunk).
CHUNK = 1_000_000
#: Relative rounding margin added to the halo width 2 * alpha_max.
HALO_MARGIN = 1e-7
LAS_SUFFIXES = (".las", ".laz")


@dataclass(frozen=True)
class TileGrid:
    """A regular grid of core boxes over the bounding box, with a halo width.

    ``planes[a]`` are the ``shape[a] + 1`` plane coordinates along axis ``a``; the core box of
    tile index ``i`` along that axis is ``[planes[i], planes[i + 1])`` (the last one closed).
    Points are assigned to core tiles by ``searchsorted`` on the planes: an exact rule, the same
    in the partition pass and in every tile.
    """

    planes: tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]
    halo: float

    @property
    def shape(self) -> tuple[int, int, int]:
        return tuple(len(p) - 1 for p in self.planes)  # type: ignore[return-value]

    @property
    def n_tiles(self) -> int:
        nx, ny, nz = self.shape
        return nx * ny * nz

    def tile_id(self, ijk: NDArray[np.int64]) -> NDArray[np.int64]:
        return self.tile_at(ijk[..., 0], ijk[..., 1], ijk[..., 2])

    def tile_at(self, i: NDArray[np.int64], j: NDArray[np.int64], k: NDArray[np.int64]
                ) -> NDArray[np.int64]:
        """Tile id of the tile indices (i, j, k) along the three axes."""
        _, ny, nz = self.shape
        return (i * ny + j) * nz + k

    def tile_index(self, k: int) -> tuple[int, int, int]:
        nx, ny, nz = self.shape
        return k // (ny * nz), (k // nz) % ny, k % nz

    def core_axis(self, coord: NDArray[np.float64], a: int) -> NDArray[np.int64]:
        p = self.planes[a]
        return np.clip(np.searchsorted(p, coord, side="right") - 1, 0, len(p) - 2)

    def core_tile(self, pts: NDArray[np.float64]) -> NDArray[np.int64]:
        """Tile id of the core box holding each point (points outside: the nearest box)."""
        ijk = np.stack([self.core_axis(pts[:, a], a) for a in range(3)], axis=-1)
        return self.tile_id(ijk)

    def halo_range(self, coord: NDArray[np.float64], a: int
                   ) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
        """First and last tile index along axis ``a`` whose core box, grown by the halo,
        holds each coordinate."""
        p = self.planes[a]
        n = len(p) - 1
        lo = np.clip(np.searchsorted(p[1:], coord - self.halo, side="left"), 0, n - 1)
        hi = np.clip(np.searchsorted(p[:-1], coord + self.halo, side="right") - 1, 0, n - 1)
        return lo, hi

    def core_box(self, k: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        i = self.tile_index(k)
        lo = np.array([self.planes[a][i[a]] for a in range(3)])
        hi = np.array([self.planes[a][i[a] + 1] for a in range(3)])
        return lo, hi

    def to_dict(self) -> dict[str, Any]:
        return {"planes": [p.tolist() for p in self.planes], "halo": self.halo}

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> TileGrid:
        return cls(tuple(np.asarray(p, dtype=np.float64) for p in d["planes"]),  # type: ignore[arg-type]
                   float(d["halo"]))


# ---------------------------------------------------------------------------------- sources
class Source:
    """Points read in chunks: an (n, 3) array (memory-mapped .npy included), LAS/LAZ files
    (laspy's chunked reader) or a dask array. ``chunks()`` yields float64 (k, 3) blocks in
    input order; ``n`` is the number of points."""

    def __init__(self, kind: str, obj: Any, n: int, description: str,
                 path: Path | None = None, counts: list[int] | None = None,
                 box: tuple[NDArray[np.float64], NDArray[np.float64]] | None = None) -> None:
        self.kind, self.obj, self.n, self.description = kind, obj, n, description
        self.path = path  # a memory-mapped .npy: its file (the workers open it themselves)
        self.counts = counts  # LAS/LAZ: points per file
        self.box = box  # LAS/LAZ: the box of the headers' mins and maxs (not yet checked)

    def pieces(self, size: int | None = None) -> list[Piece] | None:
        """The source cut into ranges of rows that a worker can read by itself (a .npy file
        or LAS/LAZ files, by path), in input order; None for an array or a dask array in the
        client's memory (the client streams those). ``size``: rows per piece (default
        :data:`CHUNK`)."""
        size = size or CHUNK
        if self.kind == "array" and self.path is not None:
            return [Piece("npy", str(self.path), s, min(s + size, self.n), s)
                    for s in range(0, self.n, size)]
        if self.kind == "las" and self.counts is not None:
            out, first = [], 0
            for path, count in zip(self.obj, self.counts, strict=True):
                out += [Piece("las", str(path), s, min(s + size, count), first + s)
                        for s in range(0, count, size)]
                first += count
            return out
        return None

    def chunks(self, size: int = CHUNK) -> Iterator[NDArray[np.float64]]:
        if self.kind == "array":
            for s in range(0, self.n, size):
                yield _as_block(self.obj[s:s + size])
        elif self.kind == "dask":
            arr = self.obj
            for s in range(0, self.n, size):
                yield _as_block(np.asarray(arr[s:s + size].compute()))
        else:  # las
            import laspy

            for path in self.obj:
                with laspy.open(path) as reader:
                    for pts in reader.chunk_iterator(size):
                        yield _as_block(np.stack([np.asarray(pts.x), np.asarray(pts.y),
                                                  np.asarray(pts.z)], axis=1))


@dataclass(frozen=True)
class Piece:
    """Rows ``[start, stop)`` of one file (``kind`` "npy" or "las"); ``first``: the global
    index of row ``start``."""
    kind: str
    path: str
    start: int
    stop: int
    first: int


def read_piece(piece: Piece) -> NDArray[np.float64]:
    """The points of a piece, float64 (k, 3), checked as every chunk is."""
    if piece.kind == "npy":
        return _as_block(np.load(piece.path, mmap_mode="r")[piece.start:piece.stop])
    import laspy

    with laspy.open(piece.path) as reader:
        reader.seek(piece.start)
        pts = reader.read_points(piece.stop - piece.start)
    return _as_block(np.stack([np.asarray(pts.x), np.asarray(pts.y), np.asarray(pts.z)],
                              axis=1))


def piece_bounds(number: int, piece: Piece) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """(min, max) per axis of the points of piece ``number`` (a worker's share of
    :func:`bounds`)."""
    block = read_piece(piece)
    if not len(block):
        return np.full(3, np.inf), np.full(3, -np.inf)
    return arrays.bounds(block)


def _as_block(block: Any) -> NDArray[np.float64]:
    arr = np.asarray(block)
    if arr.dtype.kind not in "fiu":
        raise ValueError(f"points must be real numbers, got dtype {arr.dtype}")
    arr = np.ascontiguousarray(arr, dtype=np.float64)
    if not np.isfinite(arr).all():
        raise ValueError("points must be finite: the source holds NaN or inf coordinates")
    return arr


def open_source(source: Any) -> Source:
    """Recognise ``source`` (see :class:`TiledAlphaSpectrum`) without reading its points."""
    if isinstance(source, (str, os.PathLike)):
        source = [source]
    if isinstance(source, Sequence) and source and all(
            isinstance(s, (str, os.PathLike)) for s in source):
        paths = [Path(s) for s in source]
        for p in paths:
            if not p.is_file():
                raise ValueError(f"source: no such file {str(p)!r}")
        if len(paths) == 1 and paths[0].suffix.lower() == ".npy":
            arr = np.load(paths[0], mmap_mode="r")
            src = _array_source(arr, f"memory-mapped {paths[0].name}")
            src.path = paths[0].resolve()
            return src
        bad = [str(p) for p in paths if p.suffix.lower() not in LAS_SUFFIXES]
        if bad:
            raise ValueError(f"source files must be one .npy or LAS/LAZ files (.las, .laz), "
                             f"got {bad[:3]}")
        import laspy

        counts, mins, maxs = [], [], []
        for p in paths:
            with laspy.open(p) as reader:
                counts.append(int(reader.header.point_count))
                if counts[-1]:
                    mins.append(np.asarray(reader.header.mins, dtype=np.float64))
                    maxs.append(np.asarray(reader.header.maxs, dtype=np.float64))
        box = (np.min(mins, axis=0), np.max(maxs, axis=0)) if mins else None
        if box is not None and not (np.isfinite(box[0]).all() and np.isfinite(box[1]).all()
                                    and (box[0] <= box[1]).all()):
            box = None  # a header without a usable box: the points' bounds are read
        return Source("las", [p.resolve() for p in paths], sum(counts),
                      f"{len(paths)} LAS/LAZ file(s)", counts=counts, box=box)
    if type(source).__module__.split(".")[0] == "dask":
        if source.ndim != 2 or source.shape[1] != 3:
            raise ValueError(f"points must have shape (n, 3), got {source.shape}")
        return Source("dask", source, int(source.shape[0]), "dask array")
    arr = source if isinstance(source, np.ndarray) else np.asarray(source)
    return _array_source(arr, "array")


def _array_source(arr: NDArray, what: str) -> Source:
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise ValueError(f"points must have shape (n, 3), got {arr.shape}")
    return Source("array", arr, len(arr), what)


# ---------------------------------------------------------------------------------- the grid
#: A worker building a tile peaks at about ``WORKER_BASE_BYTES + BYTES_PER_TILE_POINT * p``
#: for a tile of ``p`` points, halo included (measured: docs/scale.md, "Per tile").
WORKER_BASE_BYTES = 150_000_000
BYTES_PER_TILE_POINT = 2_800
#: Fraction of a worker's memory limit a tile may use (Dask pauses a worker at 0.8 of its
#: limit and restarts it at 0.95).
MEMORY_FRACTION = 0.7
#: Tile points (halo included) without a memory limit to go by.
DEFAULT_TILE_POINTS = 400_000


def tile_points_for_memory(limit_bytes: float | None) -> int:
    """Points per tile (halo included) whose build fits in ``MEMORY_FRACTION`` of a worker
    memory limit of ``limit_bytes`` (None or 0: no limit known, ``DEFAULT_TILE_POINTS``)."""
    if not limit_bytes:
        return DEFAULT_TILE_POINTS
    room = MEMORY_FRACTION * float(limit_bytes) - WORKER_BASE_BYTES
    return int(max(10_000, room / BYTES_PER_TILE_POINT))


def _axis_counts(limit: int) -> NDArray[np.int64]:
    """Candidate tile counts along one axis: every count to 32, then steps of about 4%."""
    small = np.arange(1, min(limit, 32) + 1)
    if limit <= 32:
        return small
    big = np.unique(np.round(np.geomspace(33, limit, 120)).astype(np.int64))
    return np.unique(np.r_[small, big])


def estimate_tiles(ext: NDArray[np.float64], n: int, halo: float,
                   counts: NDArray[np.int64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """(points of the largest tile, total points over all tiles), halo included, of the
    grids ``counts`` (k, 3) over a box of extents ``ext`` holding ``n`` uniform points."""
    live = ext > 0
    ext_l = np.where(live, ext, 1.0)
    core = ext_l / counts
    biggest = np.where(live, np.minimum(core + 2 * halo, ext_l) / ext_l, 1.0)
    total = np.where(live, np.minimum(ext_l + 2 * halo * (counts - 1), counts * ext_l) / ext_l,
                     counts)
    return n * biggest.prod(axis=1), n * total.prod(axis=1)


def choose_grid(lo: NDArray[np.float64], hi: NDArray[np.float64], n: int, halo: float, *,
                tiles: tuple[int, int, int] | None, tile_points: int | None,
                n_workers: int = 1) -> TileGrid:
    """Planes of an ``nx x ny x nz`` grid over the box [lo, hi].

    Without ``tiles``: among the grids whose largest tile (halo included, assuming uniform
    density in the box) holds at most ``tile_points`` points (default
    ``DEFAULT_TILE_POINTS``), the one of the least estimated wall time on ``n_workers``
    workers, ``ceil(tiles / workers) * total points / tiles``: it trades the halo (fewer,
    larger tiles; slabs when the cloud is small) against keeping every worker busy.
    """
    ext = hi - lo
    if tiles is None:
        target = float(tile_points or DEFAULT_TILE_POINTS)
        workers = max(int(n_workers), 1)
        live = ext > 0
        # enough tiles along each axis for tiles of `target` points even without halos
        need = max(1.0, 4.0 * n / max(target, 1.0))
        limit = int(min(max(np.ceil(need ** (1.0 / max(int(live.sum()), 1))) * 2, 2), 4096))
        axes = [_axis_counts(limit) if live[a] else np.ones(1, dtype=np.int64)
                for a in range(3)]
        cand = np.stack([c.ravel() for c in np.meshgrid(*axes, indexing="ij")], axis=1)
        biggest, total = estimate_tiles(ext, n, halo, cand)
        n_t = cand.prod(axis=1)
        wall = np.ceil(n_t / workers) * total / n_t
        fits = biggest <= target
        if fits.any():
            score = np.where(fits, wall, np.inf)
            best = int(np.lexsort((n_t, score))[0])
        else:  # halos alone exceed the target: the grid of the smallest tiles
            best = int(np.lexsort((n_t, biggest))[0])
        tiles = tuple(int(c) for c in cand[best])  # type: ignore[assignment]
    assert tiles is not None
    if len(tiles) != 3 or any(int(t) < 1 for t in tiles):
        raise ValueError(f"tiles must be three positive integers (nx, ny, nz), got {tiles!r}")
    planes = []
    for a in range(3):
        k = int(tiles[a])
        p = lo[a] + (hi[a] - lo[a]) * (np.arange(k + 1) / k)
        p[0], p[-1] = lo[a], hi[a]
        planes.append(p)
    return TileGrid(tuple(planes), float(halo))


def halo_width(alpha_max: float, lo: NDArray[np.float64], hi: NDArray[np.float64]) -> float:
    """2 * alpha_max, grown by a relative margin and a few ulps of the coordinates."""
    scale = float(max(np.abs(lo).max(), np.abs(hi).max(), 1e-300))
    return 2.0 * alpha_max * (1.0 + HALO_MARGIN) + 16 * np.finfo(float).eps * scale


def bounds(src: Source) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Bounding box of the points (one streaming pass)."""
    lo = np.full(3, np.inf)
    hi = np.full(3, -np.inf)
    for block in src.chunks():
        if len(block):
            blo, bhi = arrays.bounds(block)
            lo, hi = np.minimum(lo, blo), np.maximum(hi, bhi)
    return lo, hi


def part_dir(workdir: Path, k: int) -> Path:
    """The folder of tile ``k``'s raw files (removed by the tile's build once it is done)."""
    return Path(workdir) / "part" / f"{k:06d}"


def part_paths(workdir: Path, k: int, piece: int = 0) -> tuple[Path, Path]:
    """The raw files (coordinates, global ids) of tile ``k`` written from piece ``piece`` of
    the source (the client's streamed pass writes piece 0 only)."""
    base = part_dir(workdir, k)
    return base / f"{piece:06d}.xyz", base / f"{piece:06d}.ids"


def tile_parts(workdir: Path, k: int) -> list[tuple[Path, Path]]:
    """Every piece's raw files of tile ``k``, in input order (pieces are numbered in it)."""
    base = part_dir(workdir, k)
    if not base.is_dir():
        return []
    return [(x, x.with_suffix(".ids")) for x in sorted(base.glob("*.xyz"))]


def bin_block(block: NDArray[np.float64], first: int, grid: TileGrid, workdir: Path,
              piece: int) -> dict[int, int]:
    """Append the points of one block (global indices ``first``, ``first + 1``, ...) to the
    raw files of each tile whose halo box holds them; returns points per tile touched."""
    m = len(block)
    out: dict[int, int] = {}
    if not m:
        return out
    ranges = [grid.halo_range(block[:, a], a) for a in range(3)]
    (lx, hx), (ly, hy), (lz, hz) = ranges
    # every point's first tile; the other tiles only for the points whose grown boxes reach
    # more than one along some axis (those near a tile plane)
    tids = [grid.tile_at(lx, ly, lz)]
    rows = [np.arange(m, dtype=np.int64)]
    near = np.flatnonzero((hx > lx) | (hy > ly) | (hz > lz))
    sub = [(lo[near], hi[near]) for lo, hi in ranges]
    spans = [int((hi - lo).max()) + 1 if len(near) else 0 for lo, hi in sub]
    for dx in range(spans[0]):
        for dy in range(spans[1]):
            for dz in range(spans[2]):
                if dx == dy == dz == 0:
                    continue
                i, j, k = sub[0][0] + dx, sub[1][0] + dy, sub[2][0] + dz
                ok = np.flatnonzero((i <= sub[0][1]) & (j <= sub[1][1]) & (k <= sub[2][1]))
                tids.append(grid.tile_at(i[ok], j[ok], k[ok]))
                rows.append(near[ok])
    tid = np.concatenate(tids)
    row = np.concatenate(rows)
    # by tile, then input order: a stable sort by tile (radix on 16-bit ids) leaves each
    # tile's rows in a few ascending runs, which a stable sort of (tile, row) merges
    if grid.n_tiles <= np.iinfo(np.int16).max:
        by_tile = np.argsort(tid.astype(np.int16), kind="stable")
        key = tid[by_tile] * m + row[by_tile]
    else:
        key = tid * m + row
    key.sort(kind="stable")
    tid, row = np.divmod(key, m)
    cuts = np.flatnonzero(np.r_[True, tid[1:] != tid[:-1]])
    ends = np.r_[cuts[1:], len(tid)]
    for s, e in zip(cuts, ends, strict=True):
        tile = int(tid[s])
        r = row[s:e]
        xyz, ids = part_paths(workdir, tile, piece)
        xyz.parent.mkdir(parents=True, exist_ok=True)
        with open(xyz, "ab") as fh:
            fh.write(block[r].tobytes())
        with open(ids, "ab") as fh:
            fh.write((r + first).astype("<i8").tobytes())
        out[tile] = out.get(tile, 0) + int(e - s)
    return out


def partition_piece(grid: dict[str, Any], number: int, workdir: str, piece: Piece
                    ) -> tuple[dict[int, int], NDArray[np.float64], NDArray[np.float64]]:
    """A worker's share of the partition pass: piece ``number`` of the source binned into
    the tiles' raw files of that piece; returns (points per tile touched, min and max of the
    piece's points per axis, inf and -inf when it has none)."""
    block = read_piece(piece)
    lo, hi = arrays.bounds(block) if len(block) else (np.full(3, np.inf), np.full(3, -np.inf))
    return bin_block(block, piece.first, TileGrid.from_dict(grid), Path(workdir),
                     number), lo, hi


def partition(src: Source, grid: TileGrid, workdir: Path,
              progress: Any = None) -> NDArray[np.int64]:
    """Append every point to the raw files of each tile whose halo box holds it, streamed
    on the client (piece 0); returns the number of points (halo included) per tile."""
    (workdir / "part").mkdir(parents=True, exist_ok=True)
    counts = np.zeros(grid.n_tiles, dtype=np.int64)
    start = 0
    for block in src.chunks():
        for tile, c in bin_block(block, start, grid, workdir, 0).items():
            counts[tile] += c
        start += len(block)
        if progress is not None:
            progress(start)
    return counts
