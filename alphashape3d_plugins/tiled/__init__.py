"""The exact alpha shape of clouds too large for one process: tiles with halos, on Dask.

:class:`TiledAlphaSpectrum` bins the points into a grid of tiles, each holding every point
within ``2 * alpha_max`` (plus a rounding margin) of its core box; every tile is triangulated
by the compiled CGAL kernel on the user's own float64 coordinates, keeps what it owns (the
simplices whose lowest-index vertex lies in its half-open core box) and stores it in the work
directory. For every ``alpha <= alpha_max`` the result equals the monolithic
``AlphaSpectrum(points, backend="cgal").at(alpha)`` exactly: same simplices, same states
(docs/scale.md gives the argument and its limits). Needs ``dask[distributed]``
(``pip install alphashape3d-plugins[tiled]``).

Examples
--------
>>> import numpy as np
>>> from alphashape3d_plugins.tiled import TiledAlphaSpectrum     # doctest: +SKIP
>>> pts = np.random.default_rng(0).random((20000, 3))              # doctest: +SKIP
>>> with TiledAlphaSpectrum(pts, alpha_max=0.05, tiles=(2, 2, 1)) as ts:  # doctest: +SKIP
...     s = ts.at(0.04)
...     print(s.volume, s.n_components)
"""

from __future__ import annotations

import itertools
import json
import logging
import os
import shutil
import tempfile
import warnings
from collections.abc import Callable
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .. import backends
from .._validate import as_queries, check_alpha
from ..boundary import cell_boundary
from ..delaunay import cell_neighbors, label_components
from ..manifold import split_nonmanifold
from ..mesh import TriangleMesh, half_edges
from ..tables import INTERIOR, REGULAR
from . import worker
from .partition import (
    bounds,
    choose_grid,
    halo_width,
    open_source,
    partition,
    partition_piece,
    piece_bounds,
    tile_points_for_memory,
)

__all__ = ["TiledAlphaSpectrum", "TiledAlphaShape", "TileError"]

log = logging.getLogger(__name__)

#: Most tasks per stage; beyond, tiles are batched several to a task.
MAX_TASKS = 10_000
#: Times a batch's result may be lost with the worker that held it (each time the scheduler
#: runs the batch again) before the stage fails.
MAX_LOST = 3

#: Input rows per range of global ids in ``write_ply``'s vertex pass (a range task holds
#: the used vertices of its rows, 32 bytes each, from every tile that has them).
PLY_RANGE_POINTS = 4_000_000

#: Halo points per core point above which the tiling is pointless: AlphaSpectrum is better.
HALO_WARN = 3.0

Progress = Callable[[str, int, int], None]


class TileError(RuntimeError):
    """A tile failed on its worker (after Dask's retry)."""


def _require_distributed():
    try:
        import distributed
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise ImportError("the tiled spectrum needs dask.distributed: pip install "
                          "'alphashape3d-plugins[tiled]' (or pip install 'dask[distributed]')"
                          ) from exc
    return distributed


def _run_batch(fn: Callable[..., Any], items: list[tuple[int, tuple[Any, ...]]]
               ) -> dict[int, Any]:
    """Run ``fn(*args)`` for several tiles in one task (per-task overhead is paid once);
    an exception names its tile."""
    out = {}
    for k, args in items:
        try:
            out[k] = fn(*args)
        except Exception as exc:
            raise TileError(f"tile {k}: {type(exc).__name__}: {exc}") from exc
    return out


class _Run:
    """Submits the tiles (one per task, batched past ``MAX_TASKS``), waits, names the tile
    that failed.

    Dask retries a failed batch once (``retries=1``); a worker that dies is replaced and its
    batch rescheduled, and a result lost with its worker before it was read is computed again
    and waited for (up to ``MAX_LOST`` times). A tile that fails on both attempts raises
    :class:`TileError` naming it.
    """

    def __init__(self, client: Any, progress: Progress | None) -> None:
        self.client = client
        self.progress = progress
        self._ids = itertools.count()

    def _n_workers(self) -> int:
        try:
            return max(1, len(self.client.scheduler_info()["workers"]))
        except Exception:  # pragma: no cover - exotic clients
            return 1

    def memory_limit(self) -> float | None:
        """The smallest memory limit of the workers (bytes), None when they have none."""
        try:
            limits = [w.get("memory_limit") or 0
                      for w in self.client.scheduler_info()["workers"].values()]
        except Exception:  # pragma: no cover - exotic clients
            return None
        limits = [x for x in limits if x]
        return float(min(limits)) if limits else None

    def map(self, label: str, fn: Callable[..., Any], tiles: list[int], *args: Any,
            per_tile: dict[int, tuple[Any, ...]] | None = None,
            heaviest_first: NDArray[np.int64] | None = None) -> dict[int, Any]:
        """``fn(args[0], k, *args[1:], *per_tile[k])`` for every k of ``tiles``: {k: result}.
        ``heaviest_first`` (a weight per k, e.g. its points): submit the heaviest first, so
        that the last tasks, when workers fall idle, are the shortest."""
        distributed = _require_distributed()
        run = next(self._ids)
        if heaviest_first is not None:
            tiles = sorted(tiles, key=lambda k: (-int(heaviest_first[k]), k))
        items = [(k, (*args[:1], k, *args[1:], *(per_tile[k] if per_tile else ())))
                 for k in tiles]
        # one tile per task (a tile is seconds of work: the task overhead, milliseconds, is
        # nothing; progress, balance and retries are per tile), batches past MAX_TASKS
        n_batches = min(len(items), max(MAX_TASKS, 4 * self._n_workers()))
        batches = [items[i::n_batches] for i in range(n_batches)] if items else []
        futs: dict[str, tuple[list[tuple[int, tuple[Any, ...]]], Any]] = {}
        for b, chunk in enumerate(batches):
            fut = self.client.submit(_run_batch, fn, chunk, retries=1, pure=False,
                                     key=f"tiled-{label}-{os.getpid()}-{id(self)}-{run}-{b}")
            futs[fut.key] = (chunk, fut)
        out: dict[int, Any] = {}
        done = 0
        lost: dict[str, int] = {}
        try:
            pending = distributed.as_completed([f for _, f in futs.values()])
            for fut in pending:
                chunk = futs[fut.key][0]
                ks = [k for k, _ in chunk]
                if fut.status == "lost":
                    # the batch finished, but the worker holding its result died before the
                    # result was read: the scheduler runs it again (every tile function can
                    # run twice; a build finds its tile done); wait for that run
                    lost[fut.key] = lost.get(fut.key, 0) + 1
                    if lost[fut.key] > MAX_LOST:
                        raise TileError(f"{label}: the results of tiles {ks} were lost with "
                                        f"their workers {lost[fut.key]} times")
                    pending.add(fut)
                    continue
                if fut.status != "finished":
                    exc = fut.exception()
                    what = str(exc) if isinstance(exc, TileError) else (
                        f"tiles {ks}: {type(exc).__name__}: {exc}")
                    raise TileError(f"{label} failed twice, {what}") from exc
                out.update(fut.result())
                done += len(ks)
                if self.progress is not None:
                    self.progress(label, done, len(tiles))
        finally:
            for _, f in futs.values():
                f.release()
        return out


class TiledAlphaSpectrum:
    """The alpha spectrum up to ``alpha_max`` of a cloud split into tiles, on Dask.

    Parameters
    ----------
    source : ndarray (n, 3), path of a ``.npy`` file (memory-mapped), path(s) of LAS/LAZ
        files (read in chunks with laspy, never whole), or a dask array of shape (n, 3)
        Point indices are rows in input order (files concatenated in the order given).
    alpha_max : float
        Largest alpha that will be asked for (a radius, > 0). It sets the halo: each tile
        holds every point within ``2 * alpha_max`` of its core box.
    tiles : (nx, ny, nz), optional
        Tile grid over the bounding box. Default: the grid of the least estimated wall time
        whose tiles hold at most ``tile_points`` points each (halo included): few large tiles,
        slabs when the cloud is small, at least one tile per worker.
    tile_points : int, optional
        Largest number of points in a tile, halo included, when ``tiles`` is None. Default:
        from the workers' memory limit (a tile peaks at about 0.15 GB + 2.8 kB per point; it
        may use 70% of the limit: 4.5e5 points at 2 GB), 4e5 when the workers have none.
    client : distributed.Client, optional
        Any Dask client (LocalCluster, dask-jobqueue, Kubernetes, SSH: the work directory must
        then be on a file system all workers see). Default: a ``LocalCluster`` with one
        single-threaded worker process per core, closed by :meth:`close`.
    workdir : path, optional
        Where tiles and results are stored. Default: a temporary folder, removed by
        :meth:`close` (or the ``with`` block).
    backend : {"cgal", "auto"}
        Only the compiled kernel is exact across tiles; ``"scipy"`` is refused.
    n_workers, memory_limit
        For the default LocalCluster only (``memory_limit`` per worker, Dask's syntax).
    progress : callable(stage, done, total), optional
        Called as tiles finish (stages ``"partition"``, ``"build"``, ``"shape"``...).

    Raises
    ------
    ValueError
        Bad source or alpha_max, ``backend="scipy"``, no compiled kernel.

    Notes
    -----
    Values above ``alpha_max`` are not decided locally (a tile may hold spurious large cells
    near its border), so :meth:`at` refuses ``alpha > alpha_max``. Betti numbers b1 and b2 are
    not offered (they are not sums of local counts; see docs/scale.md).
    """

    def __init__(self, source: Any, alpha_max: float, *, tiles: tuple[int, int, int] | None = None,
                 tile_points: int | None = None, client: Any = None,
                 workdir: str | os.PathLike[str] | None = None, backend: str = "cgal",
                 n_workers: int | None = None, memory_limit: str | float = "auto",
                 progress: Progress | None = None) -> None:
        chosen = backends.resolve(backend)  # ValueError for unknown or unbuilt backends
        if "tiles" not in chosen.capabilities:
            raise ValueError(
                f"backend={chosen.name!r} cannot be tiled: tiles agree only when every tie is "
                "decided the same way in every tile, from the points alone (exact predicates "
                "and symbolic perturbation); qhull's tie-break is not shared across tiles. "
                f"Tiling backends: {_tiling_backends()} "
                "(the compiled CGAL kernel: see the install notes); AlphaSpectrum(points, "
                f"backend={chosen.name!r}) works on one machine")
        self.alpha_max = check_alpha(alpha_max)
        self.progress = progress
        self._own_workdir = workdir is None
        self.workdir = Path(tempfile.mkdtemp(prefix="alphashape3d-tiled-")) if workdir is None \
            else Path(workdir)
        self.workdir.mkdir(parents=True, exist_ok=True)
        self._own_client = client is None
        self._cluster = None
        self._closed = False
        self._shapes = itertools.count()
        try:
            self.source = open_source(source)
            self.n_points = self.source.n
            if self.n_points < 1:
                raise ValueError("source holds no points")
            if client is None:
                client = self._start_cluster(n_workers, memory_limit)
            self.client = client
            self._run = _Run(client, progress)
            self._build(tiles, tile_points)
        except BaseException:
            self.close()
            raise

    # ------------------------------------------------------------------ set-up
    def _start_cluster(self, n_workers: int | None, memory_limit: str | float) -> Any:
        distributed = _require_distributed()
        import dask

        n = n_workers or os.cpu_count() or 1
        with dask.config.set({"distributed.scheduler.allowed-failures": 1}):
            self._cluster = distributed.LocalCluster(
                n_workers=n, threads_per_worker=1, processes=True, memory_limit=memory_limit,
                dashboard_address=":0", local_directory=str(self.workdir / "dask"))
        return distributed.Client(self._cluster)

    def _build(self, tiles: tuple[int, int, int] | None, tile_points: int | None) -> None:
        # A source the workers can read by path (a .npy file, LAS/LAZ files) is read by
        # them, a piece each, for the bounds and for the binning; one in the client's memory
        # is streamed by the client. LAS/LAZ files are decoded once: the grid is laid over
        # the box of their headers, and the binning pass checks it against the points.
        pieces = self.source.pieces()
        # a work directory used before: its tiles and shapes are not this run's (part files
        # are appended to, and a build that finds its tile done keeps it)
        for sub in ("part", "tiles"):
            shutil.rmtree(self.workdir / sub, ignore_errors=True)
        for old in [*self.workdir.glob("at-*"), *self.workdir.glob("ply-*")]:
            shutil.rmtree(old, ignore_errors=True)
        box = self.source.box if pieces is not None else None
        if pieces is None:
            lo, hi = bounds(self.source)
        elif box is not None:
            lo, hi = box
        else:
            got = self._run.map("bounds", piece_bounds,
                                list(range(len(pieces))), per_tile={
                                    i: (p,) for i, p in enumerate(pieces)})
            lo = np.min([got[i][0] for i in got], axis=0) if got else np.full(3, np.inf)
            hi = np.max([got[i][1] for i in got], axis=0) if got else np.full(3, -np.inf)
        if tiles is None and tile_points is None:
            tile_points = tile_points_for_memory(self._run.memory_limit())
        self._lay_grid(lo, hi, tiles, tile_points)
        true_lo, true_hi = self._partition(pieces, lo, hi)
        if box is not None and not ((true_lo >= lo).all() and (true_hi <= hi).all()):
            log.warning("the LAS/LAZ headers' box [%s, %s] does not hold every point ([%s, "
                        "%s]): binning again on the points' own box", lo, hi, true_lo,
                        true_hi)
            shutil.rmtree(self.workdir / "part", ignore_errors=True)
            self._lay_grid(true_lo, true_hi, tiles, tile_points)
            self._partition(pieces, true_lo, true_hi)
        self.bounds = (true_lo, true_hi)
        self.halo_overhead = float(self.tile_points.sum() / max(self.n_points, 1) - 1.0)
        edges = [float(p[1] - p[0]) for p in self.grid.planes if len(p) > 1 and p[1] > p[0]]
        if self.grid.n_tiles > 1 and self.halo_overhead > HALO_WARN:
            warnings.warn(
                f"alpha_max = {self.alpha_max:g} is not small against the tiles "
                f"(tile edge {min(edges):.3g}, halo {self.grid.halo:.3g}): halos hold "
                f"{self.halo_overhead:.1f} points per core point. Use fewer, larger tiles, "
                "or AlphaSpectrum(points, backend='cgal') if the cloud fits in memory",
                RuntimeWarning, stacklevel=3)
        gd = self.grid.to_dict()
        tiles_all = list(range(self.grid.n_tiles))
        self.tile_summaries = self._run.map("build", worker.build_tile, tiles_all,
                                            str(self.workdir), gd, self.alpha_max,
                                            heaviest_first=self.tile_points)

    def _lay_grid(self, lo: NDArray[np.float64], hi: NDArray[np.float64],
                  tiles: tuple[int, int, int] | None, tile_points: int | None) -> None:
        halo = halo_width(self.alpha_max, lo, hi)
        self.grid = choose_grid(lo, hi, self.n_points, halo, tiles=tiles,
                                tile_points=tile_points, n_workers=self._run._n_workers())

    def _partition(self, pieces: list[Any] | None, lo: NDArray[np.float64],
                   hi: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Bin the source into the tiles' part files (``self.tile_points``: points per tile,
        halo included); returns the points' bounding box (pieces: as the workers found it;
        the client's stream: ``lo, hi``, its bounds pass)."""
        total = self.n_points

        def report(done: int) -> None:
            if self.progress is not None:
                self.progress("partition", done, total)

        if pieces is None:
            self.tile_points = partition(self.source, self.grid, self.workdir, report)
            return lo, hi
        (self.workdir / "part").mkdir(parents=True, exist_ok=True)
        got = self._run.map("partition", partition_piece, list(range(len(pieces))),
                            self.grid.to_dict(), str(self.workdir),
                            per_tile={i: (p,) for i, p in enumerate(pieces)})
        self.tile_points = np.zeros(self.grid.n_tiles, dtype=np.int64)
        for per, _, _ in got.values():
            for tile, c in per.items():
                self.tile_points[tile] += c
        lo = np.min([g[1] for g in got.values()], axis=0) if got else np.full(3, np.inf)
        hi = np.max([g[2] for g in got.values()], axis=0) if got else np.full(3, -np.inf)
        return lo, hi

    # ------------------------------------------------------------------ basic facts
    def __repr__(self) -> str:
        return (f"TiledAlphaSpectrum(n={self.n_points}, alpha_max={self.alpha_max!r}, "
                f"tiles={self.grid.shape}, workdir={str(self.workdir)!r})")

    def __enter__(self) -> TiledAlphaSpectrum:
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()

    def close(self) -> None:
        """Close the LocalCluster it started and remove the temporary work directory."""
        if self._closed:
            return
        self._closed = True
        if self._own_client and getattr(self, "client", None) is not None:
            try:
                self.client.close()
            finally:
                if self._cluster is not None:
                    self._cluster.close()
        if self._own_workdir:
            shutil.rmtree(self.workdir, ignore_errors=True)

    @property
    def n_tiles(self) -> int:
        return self.grid.n_tiles

    def peak_worker_memory_mb(self) -> float:
        """Largest peak resident set measured by a worker while building a tile (MB)."""
        return max(s["peak_rss_mb"] for s in self.tile_summaries.values())

    def at(self, alpha: float) -> TiledAlphaShape:
        """The alpha shape at radius ``alpha`` (0 < alpha <= alpha_max).

        Raises
        ------
        ValueError
            ``alpha`` above ``alpha_max``: states there are not decided by the tiles.
        """
        value = check_alpha(alpha)
        if value > self.alpha_max:
            raise ValueError(
                f"alpha = {value!r} is above alpha_max = {self.alpha_max!r}: the tiles hold "
                "halos of 2 * alpha_max, which decide the shape only for alpha <= alpha_max; "
                "build TiledAlphaSpectrum with a larger alpha_max")
        return TiledAlphaShape(self, value, str(next(self._shapes)))


def _tiling_backends() -> list[str]:
    return [b.name for b in backends.REGISTRY.values() if "tiles" in b.capabilities]


def _match_rows(table: NDArray[np.int64], rows: NDArray[np.int64]) -> NDArray[np.int64]:
    """For every row of ``rows``, the index of the equal row of ``table`` (all must occur)."""
    order = np.lexsort(table.T[::-1])
    srt = table[order]
    key = np.lexsort(rows.T[::-1])
    # both sorted lexicographically: a merge by searchsorted on a structured view
    view = np.dtype([("a", np.int64), ("b", np.int64), ("c", np.int64)])
    pos = np.searchsorted(np.ascontiguousarray(srt).view(view).ravel(),
                          np.ascontiguousarray(rows[key]).view(view).ravel())
    out = np.empty(len(rows), dtype=np.int64)
    out[key] = order[np.minimum(pos, len(order) - 1)]
    if not (table[out] == rows).all():
        raise RuntimeError("a boundary face of the tiled shape has no solid cell: the tiles "
                           "disagree (please report this with the input)")
    return out


class _Simplices:
    """Owned non-EXTERIOR simplices at one alpha: ``vertices`` (global indices), ``state``."""

    def __init__(self, vertices: NDArray[np.int64], state: NDArray[np.uint8]) -> None:
        vertices.setflags(write=False)
        state.setflags(write=False)
        self.vertices = vertices
        self.state = state

    def __len__(self) -> int:
        return len(self.state)

    def count(self, state: int) -> int:
        return int(np.count_nonzero(self.state == state))


_SIMPLEX_FILES = {"tet", "tet_state", "tri", "tri_state", "edge", "edge_state", "inp_state"}


class TiledAlphaShape:
    """The shape at one alpha of a :class:`TiledAlphaSpectrum` (use :meth:`~TiledAlphaSpectrum.at`).

    Sums (``volume``, ``area``, ``euler_characteristic``) and ``n_components`` travel as small
    per-tile summaries; arrays (``components``, the simplex lists, ``mesh()``) are gathered from
    the work directory on first use. ``tetrahedra``, ``triangles``, ``edges`` list the simplices
    that are not EXTERIOR, ``vertices`` has one row per input point.
    """

    def __init__(self, spectrum: TiledAlphaSpectrum, alpha: float, tag: str) -> None:
        self.spectrum = spectrum
        self.alpha = float(alpha)
        self._tag = tag

    def __repr__(self) -> str:
        return f"TiledAlphaShape(alpha={self.alpha!r}, n={self.spectrum.n_points})"

    @property
    def _tiles(self) -> list[int]:
        return list(range(self.spectrum.n_tiles))

    def _dir(self, k: int) -> Path:
        return worker.shape_dir(self.spectrum.workdir, self._tag, k)

    @cached_property
    def _summaries(self) -> dict[int, dict[str, Any]]:
        sp = self.spectrum
        return sp._run.map("shape", worker.shape_tile, self._tiles, str(sp.workdir),
                           self.alpha, self._tag, heaviest_first=sp.tile_points)

    @cached_property
    def _simplex_tables(self) -> bool:
        """The owned simplex lists, written by the workers on first use."""
        sp = self.spectrum
        self._summaries  # noqa: B018 - computes the tiles first
        sp._run.map("simplices", worker.simplices_tile, self._tiles, str(sp.workdir),
                    self.alpha, self._tag)
        return True

    def _gather(self, *names: str) -> list[NDArray]:
        self._summaries  # noqa: B018 - computes the tiles first
        if set(names) & _SIMPLEX_FILES:
            self._simplex_tables  # noqa: B018
        parts: list[list[NDArray]] = [[] for _ in names]
        for k in self._tiles:
            for i, n in enumerate(names):
                parts[i].append(worker.shape_array(self.spectrum.workdir, self._tag, k, n))
        return [np.concatenate(p) for p in parts]

    # ------------------------------------------------------------------ sums
    @cached_property
    def volume(self) -> float:
        """Volume of the union of the shape's tetrahedra (sum over tiles). Asked first, it
        reads only the tiles' cell radii and volumes (one light pass, as
        ``AlphaShape.volume`` classifies only the tetrahedra); the same value either way."""
        if "_summaries" in self.__dict__:
            per = {k: s["volume"] for k, s in self._summaries.items()}
        else:
            sp = self.spectrum
            per = sp._run.map("volume", worker.volume_tile, self._tiles, str(sp.workdir),
                              self.alpha, heaviest_first=sp.tile_points)
        return float(sum(per[k] for k in self._tiles))

    @cached_property
    def area(self) -> float:
        """Area of the boundary (the regular triangles; sum over tiles)."""
        return float(sum(self._summaries[k]["area"] for k in self._tiles))

    @cached_property
    def euler_characteristic(self) -> int:
        """V - E + F - T of the alpha-complex, from the owned counts."""
        c = [s["counts"] for s in self._summaries.values()]
        return int(sum(x["V"] - x["E"] + x["F"] - x["T"] for x in c))

    # ------------------------------------------------------------------ components
    @cached_property
    def _merge(self) -> dict[str, Any]:
        """Union-find over the links between tiles: canonical id of every linked root."""
        sp = self.spectrum
        links = [s["links"] for s in self._summaries.values() if len(s["links"])]
        links_a = np.concatenate(links) if links else np.zeros((0, 3), dtype=np.int64)
        h, r, owner = links_a[:, 0], links_a[:, 1], links_a[:, 2]
        asks: dict[int, tuple[Any, ...]] = {}
        order = np.argsort(owner, kind="stable")
        hs, os_ = h[order], owner[order]
        cuts: Any = np.flatnonzero(np.r_[True, os_[1:] != os_[:-1]]) if len(os_) else []
        for s, e in zip(cuts, np.r_[cuts[1:], len(os_)] if len(os_) else [], strict=True):
            asks[int(os_[s])] = (np.unique(hs[s:e]),)
        got = sp._run.map("merge", worker.lookup_roots, sorted(asks), str(sp.workdir),
                          self._tag, per_tile=asks)
        hh = [asks[k][0] for k in sorted(asks)]
        rr = [got[k] for k in sorted(asks)]
        a = np.concatenate([h, *hh])
        b = np.concatenate([r, *rr])
        nodes, inv = np.unique(np.r_[a, b], return_inverse=True)
        ia, ib = inv[:len(a)], inv[len(a):]
        n_cc, cc, _ = label_components(len(nodes), ia, ib)
        canon = np.full(n_cc, np.iinfo(np.int64).max, dtype=np.int64)
        np.minimum.at(canon, cc, nodes)
        roots_in_graph = np.unique(b)
        n_roots = sum(s["n_roots"] for s in self._summaries.values())
        return {"nodes": nodes, "canon": canon[cc], "n": int(n_roots - len(roots_in_graph)
                                                            + n_cc)}

    def _canonical(self, roots: NDArray[np.int64]) -> NDArray[np.int64]:
        m = self._merge
        nodes, canon = m["nodes"], m["canon"]
        if not len(nodes):
            return roots.copy()
        pos = np.minimum(np.searchsorted(nodes, roots), len(nodes) - 1)
        return np.where(nodes[pos] == roots, canon[pos], roots)

    @cached_property
    def n_components(self) -> int:
        """Number of components, isolated points not counted (as ``AlphaShape``)."""
        return self._merge["n"]

    @cached_property
    def _labels(self) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
        """(sorted canonical roots in label order -> label, volume per label)."""
        roots, cnt, first, vol = self._gather("roots", "r_count", "r_first", "r_vol")
        c = self._canonical(roots)
        uc, inv = np.unique(c, return_inverse=True)
        size = np.bincount(inv, weights=cnt, minlength=len(uc)).astype(np.int64)
        fst = np.full(len(uc), np.iinfo(np.int64).max, dtype=np.int64)
        np.minimum.at(fst, inv, first)
        volume = np.bincount(inv, weights=vol, minlength=len(uc))
        order = np.lexsort((fst, -size))
        label = np.empty(len(uc), dtype=np.int64)
        label[order] = np.arange(len(uc))
        return uc, label, volume[order]  # type: ignore[return-value]

    @cached_property
    def components(self) -> NDArray[np.int64]:
        """Component label of every input point, shape (n,): 0 = the component with most
        points (ties: the smallest first index), -1 = isolated (as ``AlphaShape``)."""
        uc, label, _ = self._labels  # type: ignore[misc]
        ids, root = self._gather("inp_ids", "inp_root")
        out = np.full(self.spectrum.n_points, -1, dtype=np.int64)
        ok = root >= 0
        c = self._canonical(root[ok])
        out[ids[ok]] = label[np.searchsorted(uc, c)]
        out.setflags(write=False)
        return out

    def volume_by_component(self) -> NDArray[np.float64]:
        """Volume of each component, shape (n_components,), in label order."""
        return self._labels[2].copy()  # type: ignore[misc]

    # ------------------------------------------------------------------ simplices
    @cached_property
    def tetrahedra(self) -> _Simplices:
        return _Simplices(*self._gather("tet", "tet_state"))

    @cached_property
    def triangles(self) -> _Simplices:
        return _Simplices(*self._gather("tri", "tri_state"))

    @cached_property
    def edges(self) -> _Simplices:
        return _Simplices(*self._gather("edge", "edge_state"))

    @cached_property
    def vertices(self) -> _Simplices:
        ids, state = self._gather("inp_ids", "inp_state")
        out = np.zeros(self.spectrum.n_points, dtype=np.uint8)
        out[ids] = state
        return _Simplices(np.arange(self.spectrum.n_points, dtype=np.int64), out)

    # ------------------------------------------------------------------ queries
    def contains(self, points: ArrayLike) -> NDArray[np.bool_]:
        """True for every query inside or on the union of the shape's tetrahedra; each query
        is answered by the tile whose core box holds it (exact point location)."""
        q = as_queries(points)
        sp = self.spectrum
        lo, hi = sp.bounds
        res = np.zeros(len(q), dtype=bool)
        inbox = np.flatnonzero((q >= lo).all(axis=1) & (q <= hi).all(axis=1))
        if not len(inbox):
            return res
        tile = sp.grid.core_tile(q[inbox])
        per: dict[int, tuple[Any, ...]] = {}
        rows: dict[int, NDArray[np.int64]] = {}
        for k in np.unique(tile):
            sel = inbox[tile == k]
            rows[int(k)] = sel
            per[int(k)] = (q[sel],)
        got = sp._run.map("contains", worker.contains_tile, sorted(per), str(sp.workdir),
                          self.alpha, per_tile=per)
        for k, sel in rows.items():
            res[sel] = got[k]
        return res

    # ------------------------------------------------------------------ mesh
    def _faces(self) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
        faces, low = self._gather("faces", "face_low")
        key = np.sort(faces, axis=1)
        order = np.lexsort((key[:, 2], key[:, 1], key[:, 0]))
        return faces[order], low[order]

    @cached_property
    def _mesh_table(self) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
        """(global ids, coordinates) of the mesh vertices, once each, by increasing id."""
        ids, pts = self._gather("mesh_ids", "mesh_pts")
        uid, first = np.unique(ids, return_index=True)
        return uid, pts[first]

    def _mesh_points(self, vids: NDArray[np.int64]) -> NDArray[np.float64]:
        uid, pts = self._mesh_table
        return pts[np.searchsorted(uid, vids)]

    def _empty_twins(self, faces: NDArray[np.int64], face_cells: NDArray[np.int64]
                     ) -> NDArray[np.int64]:
        """The partner across its empty wedge (``manifold.empty_twins``) of every half-edge
        ``3 f + k`` of ``faces`` (F, 3), outward, global ids, whose solid cells are
        ``face_cells`` (F, 4), at the edges of more than two faces (-1 elsewhere): each edge's
        wedges are walked by the tile whose core holds its smaller vertex."""
        twin = np.full(3 * len(faces), -1, dtype=np.int64)
        order, start, count, src, dst = half_edges(faces, int(faces.max()) + 1)
        many = count > 2
        if not many.any():
            return twin
        gid = np.repeat(np.arange(len(count)), count)
        h = order[many[gid]]
        g = gid[many[gid]]
        f, kk = np.divmod(h, 3)
        third = faces[f, (kk + 2) % 3]
        a, b = np.minimum(src[h], dst[h]), np.maximum(src[h], dst[h])
        w = face_cells[f].sum(axis=1) - faces[f].sum(axis=1)
        sp = self.spectrum
        tile = sp.grid.core_tile(self._mesh_points(a))
        per: dict[int, tuple[Any, ...]] = {}
        rows: dict[int, NDArray[np.int64]] = {}
        for k in np.unique(tile):
            sel = np.flatnonzero(tile == k)
            rows[int(k)] = sel
            per[int(k)] = (np.c_[a[sel], b[sel], third[sel], w[sel]],)
        got = sp._run.map("empty wedges", worker.empty_twins_tile, sorted(per),
                          str(sp.workdir), self.alpha, sp.alpha_max, sp.grid.halo,
                          per_tile=per)
        y = np.empty(len(h), dtype=np.int64)
        for k, sel in rows.items():
            y[sel] = got[k]
        # the half-edge of face (a, b, y) at the same edge: by (edge, third vertex)
        key = np.lexsort((third, g))
        ks, kt = g[key], third[key]
        view = np.dtype([("g", np.int64), ("t", np.int64)])
        table = np.ascontiguousarray(np.c_[ks, kt]).view(view).ravel()
        want = np.ascontiguousarray(np.c_[g, y]).view(view).ravel()
        at = np.minimum(np.searchsorted(table, want), len(table) - 1)
        if not (table[at] == want).all():
            raise RuntimeError("an empty wedge ends at no boundary face of its edge: the tiles "
                               "disagree (please report this with the input)")
        twin[h] = h[key[at]]
        return twin

    def mesh(self, *, manifold: bool = True) -> Any:
        """The boundary as the same :class:`~alphashape3d_plugins.mesh.TriangleMesh` as
        ``AlphaShape.mesh(mode="regularized")`` (faces sorted by their vertex indices), when
        it fits in memory; for meshes that do not fit use :meth:`write_ply`.

        ``manifold=True`` runs the core's repair (:func:`~alphashape3d_plugins.manifold.
        split_nonmanifold`) on the merged faces and the solid's cells (the INTERIOR
        tetrahedra, gathered from their owning tiles): the solid wedges around every edge are
        walked exactly as in one process. The one thing the repair reads from the cells
        outside the solid, where each empty wedge round an edge of more than two faces ends,
        is computed by the tile that owns the edge in its own triangulation
        (:func:`~alphashape3d_plugins.tiled.worker.empty_twins_tile`, exact: docs/scale.md),
        so the vertex split is the one of ``AlphaShape.mesh()`` too.
        """
        faces, low = self._faces()
        comp = self.components
        if manifold and len(faces):
            tets = self.tetrahedra
            cells = tets.vertices[tets.state == INTERIOR]
            # Only the solid cells with two vertices on the mesh: the solid cell of every face
            # and every solid cell round a mesh edge, which is all the repair's walks visit
            # (they go round mesh edges); a neighbour dropped reads as -1, where the walk
            # would not have gone. 6% of the solid cells at 2e5 uniform points, alpha 1.5
            # spacings (77 535 of 1 308 778), and cell_neighbors sorts 4 rows per cell.
            on = np.zeros(self.spectrum.n_points, dtype=bool)
            on[faces.ravel()] = True
            cells = np.ascontiguousarray(cells[on[cells].sum(axis=1) >= 2], dtype=np.int64)
            neighbors = cell_neighbors(cells)
            solid = np.ones(len(cells), dtype=bool)
            tri, tri_cells, _ = cell_boundary(cells, neighbors, solid)
            # the solid cell of every merged face, by its sorted vertex triple
            face_cell = tri_cells[_match_rows(np.sort(tri, axis=1), np.sort(faces, axis=1)), 0]
            new_faces, old = split_nonmanifold(
                faces, face_cell, cells, neighbors, solid,
                empty_twin=self._empty_twins(faces, cells[face_cell]))
            vertex_ids = old
            faces_ids = new_faces
            coords = self._mesh_points(vertex_ids)
        else:
            vertex_ids, inv = np.unique(faces, return_inverse=True)
            faces_ids = inv.reshape(-1, 3)
            coords = self._mesh_points(vertex_ids)
        return TriangleMesh(
            vertices=coords, faces=faces_ids, vertex_ids=vertex_ids,
            face_class=np.full(len(faces), REGULAR, dtype=np.uint8), face_alpha=low,
            face_component=comp[faces.min(axis=1)] if len(faces) else np.zeros(0, np.int64),
            vertex_component=comp[vertex_ids], alpha=self.alpha)

    def write_ply(self, path: str | os.PathLike[str]) -> Path:
        """Write the boundary (regular faces, outward, ``manifold=False``) as binary PLY,
        streamed: the workers sort the mesh vertices by global id in ranges of ids and write
        the vertex rows and the faces tile by tile; the client holds one count per range and
        per tile, never a vertex or face list. Vertices (in input order): ``double x, y, z``
        and ``int64 input_index`` (row in the input cloud); faces: ``list uchar int
        vertex_indices``."""
        sp = self.spectrum
        self._summaries  # noqa: B018 - the tiles' shapes (faces, used vertices) first
        tmp = sp.workdir / f"ply-{self._tag}"
        tmp.mkdir(exist_ok=True)
        n_points = int(sp.n_points)
        n_ranges = max(1, -(-n_points // PLY_RANGE_POINTS))
        # 1. each tile: its used vertices, sorted by id, and where each id range starts
        per = {k: (n_ranges, n_points, str(tmp / f"v{k:06d}.npy")) for k in self._tiles}
        starts = sp._run.map("ply vertices", worker.ply_vertices_tile, self._tiles,
                             str(sp.workdir), self._tag, per_tile=per)
        files = tmp / "tiles.txt"
        files.write_text("".join(f"{per[k][2]}\n" for k in self._tiles))
        np.save(tmp / "starts.npy", np.array([starts[k] for k in self._tiles],
                                             dtype=np.int64).reshape(-1, n_ranges + 1))
        # 2. each id range: merged across tiles (the vertex rows, in id order)
        ranges = list(range(n_ranges))
        per_r = {r: (str(tmp / f"r{r:06d}.bin"), str(tmp / f"r{r:06d}.npy")) for r in ranges}
        counts_r = sp._run.map("ply ranges", worker.ply_vertices_range, ranges,
                               str(sp.workdir), self._tag, str(files),
                               str(tmp / "starts.npy"), per_tile=per_r)
        for k in self._tiles:  # merged into the ranges' files
            Path(per[k][2]).unlink(missing_ok=True)
        n_vertices = sum(counts_r.values())
        if n_vertices >= 2**31:
            raise ValueError("the mesh has more than 2^31 vertices: PLY int indices overflow")
        # the sorted vertex ids (the ranges' ids one after the other), for the faces'
        # numbering: streamed into one .npy
        with open(tmp / "index.npy", "wb") as fh:
            np.lib.format.write_array_header_1_0(
                fh, {"descr": "<i8", "fortran_order": False, "shape": (n_vertices,)})
            for r in ranges:
                with open(per_r[r][1], "rb") as src:
                    np.lib.format.read_magic(src)
                    np.lib.format.read_array_header_1_0(src)
                    shutil.copyfileobj(src, fh, 1 << 22)
                Path(per_r[r][1]).unlink()
        # 3. each tile: its faces against that numbering
        per_f = {k: (str(tmp / "index.npy"), str(tmp / f"{k:06d}.bin")) for k in self._tiles}
        counts = sp._run.map("ply", worker.ply_tile, self._tiles, str(sp.workdir), self._tag,
                             per_tile=per_f)
        n_faces = sum(counts.values())
        (tmp / "index.npy").unlink()
        header = ("ply\nformat binary_little_endian 1.0\ncomment alphashape3d-plugins tiled, "
                  f"alpha {self.alpha!r}\nelement vertex {n_vertices}\nproperty double x\n"
                  "property double y\nproperty double z\nproperty int64 input_index\n"
                  f"element face {n_faces}\nproperty list uchar int vertex_indices\n"
                  "end_header\n")
        path = Path(path)
        part = path.with_name(path.name + ".part")
        with open(part, "wb") as fh:
            fh.write(header.encode("ascii"))
            for src_path in [per_r[r][0] for r in ranges] + [per_f[k][1] for k in self._tiles]:
                with open(src_path, "rb") as src:
                    shutil.copyfileobj(src, fh, 1 << 22)
                Path(src_path).unlink()  # the disk holds each row once (but for a chunk)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(part, path)
        shutil.rmtree(tmp, ignore_errors=True)
        return path

    def summary(self) -> dict[str, Any]:
        """The small numbers, as a JSON-ready dict."""
        return {"alpha": self.alpha, "volume": self.volume, "area": self.area,
                "n_components": self.n_components,
                "euler_characteristic": self.euler_characteristic,
                "tiles": list(self.spectrum.grid.shape), "n_points": self.spectrum.n_points,
                "alpha_max": self.spectrum.alpha_max}


def _json(obj: Any) -> str:  # pragma: no cover - debugging aid
    return json.dumps(obj, default=lambda o: o.tolist() if hasattr(o, "tolist") else str(o))
