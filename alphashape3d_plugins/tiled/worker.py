"""What runs on a worker: triangulate one tile, keep what it owns, answer one alpha.

Every function takes the work directory and a tile id, reads and writes files in the tile's
folder, and returns a small dict (counts and sums). Large arrays never travel.

Tile tables (``build_tile``): the tile's unique points (first copy of each duplicate, in
global index order) plus eight *sentinel* points far outside the halo triangulated by the
compiled kernel on their raw coordinates. The sentinels make every tile three-dimensional
(empty tiles, tiles of fewer than four points, flat tiles) and put every real simplex inside
the tile's hull; any simplex with a sentinel has a radius far above ``alpha_max``, so they
never reach the tables kept. Kept: every triangle and edge with a vertex in the core box and
entry value <= alpha_max (the others are EXTERIOR at every allowed alpha), the owned
tetrahedra with radius <= alpha_max, and per core point its vertex interval. All the tile's
cells are not kept by the build: the first ``contains`` (point location) triangulates the
tile's points again (the same kernel on the same points gives the same cells) and keeps them
in the tile's folder; the manifold mesh uses them, or triangulates only the points near its
crowded edges when those are few (:func:`empty_twins_tile`). Interval ends above alpha_max
and the top end of hull simplices are stored as ``inf`` ("above alpha_max"): they are not
decided locally, and no state at an alpha <= alpha_max depends on them (docs/scale.md).

For the manifold mesh, the tile that owns an edge of more than two boundary faces walks the
empty wedges round it in its own cells (:func:`empty_twins_tile`): the one thing the repair
reads from the cells outside the shape.
"""

from __future__ import annotations

import json
import os
import shutil
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..backends.cgal import load_kernel
from ..delaunay import label_components
from ..tables import (
    EXTERIOR,
    INTERIOR,
    REGULAR,
    classify_faces,
    classify_tetrahedra,
    classify_vertices,
)
from ..util.arrays import bounds
from .partition import TileGrid, part_dir, tile_parts

__all__ = ["build_tile", "shape_tile", "volume_tile", "simplices_tile", "lookup_roots",
           "contains_tile", "empty_twins_tile", "ply_tile"]

_INF = np.inf


def tile_dir(workdir: str | Path, k: int) -> Path:
    return Path(workdir) / "tiles" / f"{k:06d}"


def _save(d: Path, **arrays: NDArray) -> None:
    for name, arr in arrays.items():
        np.save(d / f"{name}.npy", np.ascontiguousarray(arr))


def _load(d: Path, *names: str, mmap: bool = False) -> list[NDArray]:
    if mmap:
        return [np.load(d / f"{n}.npy", mmap_mode="r") for n in names]
    return [np.load(d / f"{n}.npy") for n in names]


def _kernel() -> Any:
    """The compiled kernel, with its pages kept from one call to the next in this process
    (``keep_pages``): a worker triangulates one tile after the other, and each call would
    otherwise fault in and zero its memory afresh (docs/scale.md)."""
    kernel = load_kernel()
    if kernel is None:
        raise ValueError("the tiled spectrum needs the compiled CGAL kernel, which is not "
                         "built: install libcgal-dev libgmp-dev libmpfr-dev libboost-dev and "
                         "reinstall the package")
    kernel.keep_pages(True)
    return kernel


def _peak_mb() -> float:
    """Peak resident set of this worker process so far, MB: VmHWM of /proc/self/status
    (``ru_maxrss`` would report the parent's peak: Linux carries it across fork and exec)."""
    try:
        with open("/proc/self/status") as fh:
            for line in fh:
                if line.startswith("VmHWM:"):
                    return float(line.split()[1]) / 1024.0
    except OSError:  # pragma: no cover - not Linux
        pass
    try:
        import resource
    except ImportError:  # pragma: no cover - not on POSIX
        return float("nan")
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return rss / (1024.0 * 1024.0) if sys.platform == "darwin" else rss / 1024.0


def _maybe_fail(workdir: Path, k: int) -> None:
    """Test hook: a file ``kill-<k>`` in the work directory makes the worker die once."""
    marker = Path(workdir) / f"kill-{k}"
    try:
        marker.unlink()
    except FileNotFoundError:
        return
    os._exit(17)


def sentinels(pts: NDArray[np.float64], alpha_max: float) -> NDArray[np.float64]:
    """Eight points far outside the halo: corners of the points' box grown by more than its
    size and 8 alpha_max on every side (slightly skewed, so they are not cospherical)."""
    if len(pts):
        lo, hi = bounds(pts)
    else:
        lo = hi = np.zeros(3)
    grow = 2.0 * float((hi - lo).max()) + 8.0 * alpha_max
    corner = np.array([[i, j, k] for i in (0, 1) for j in (0, 1) for k in (0, 1)], float)
    skew = 1.0 + 0.01 * np.arange(8)[:, None] * np.array([1.0, 0.7, 0.3])
    return np.where(corner > 0, hi + grow * skew, lo - grow * skew)


# ---------------------------------------------------------------------------------- build
class _Clock:
    """Seconds per stage of a tile's work (reported in its summary, docs/scale.md)."""

    def __init__(self) -> None:
        self.t0 = self.last = time.perf_counter()
        self.stages: dict[str, float] = {}

    def __call__(self, stage: str) -> None:
        now = time.perf_counter()
        self.stages[stage] = self.stages.get(stage, 0.0) + now - self.last
        self.last = now

    @property
    def total(self) -> float:
        return time.perf_counter() - self.t0


def _unique_points(pts: NDArray[np.float64], ids: NDArray[np.int64]
                   ) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """(rows of the first copy of every distinct point, in global order; the unique row of
    every input row). The file lists points by increasing global index, so a stable sort
    keeps the first copy first."""
    if not len(pts):
        return np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)
    xs = np.sort(pts[:, 0])
    if (xs[1:] != xs[:-1]).all():  # no two points share x (the usual case): no duplicates
        return np.arange(len(pts), dtype=np.int64), np.arange(len(pts), dtype=np.int64)
    order = np.lexsort((pts[:, 2], pts[:, 1], pts[:, 0]))  # stable: ties in global order
    srt = pts[order]
    new = np.empty(len(pts), dtype=bool)
    new[0] = True
    np.any(srt[1:] != srt[:-1], axis=1, out=new[1:])
    if new.all():  # no duplicates: every row is its own first copy
        return np.arange(len(pts), dtype=np.int64), np.arange(len(pts), dtype=np.int64)
    group = np.cumsum(new) - 1
    first = order[new]
    perm = np.argsort(first)  # unique points in global order
    rank = np.empty_like(perm)
    rank[perm] = np.arange(len(perm))
    local_of = np.empty(len(pts), dtype=np.int64)
    local_of[order] = rank[group]
    return first[perm], local_of


def _save_sparse(d: Path, name: str, x: NDArray, mask: NDArray[np.bool_]) -> None:
    """Column ``x`` stored only where ``mask`` holds (its values there, the mask as bits); the
    other rows are filled on load (:func:`_load_sparse`)."""
    np.save(d / f"{name}.npy", np.ascontiguousarray(x[mask]))
    np.save(d / f"{name}_bits.npy", np.packbits(mask))


def _load_sparse(d: Path, name: str, fill: NDArray) -> tuple[NDArray, NDArray[np.bool_]]:
    """(the column saved by :func:`_save_sparse`, its mask); ``fill`` (an array of the
    column's length, overwritten and returned) gives the rows outside the mask."""
    mask = np.unpackbits(np.load(d / f"{name}_bits.npy"), count=len(fill)).astype(bool)
    fill[mask] = np.load(d / f"{name}.npy")
    return fill, mask


def intervals(d: Path, kind: str) -> tuple[NDArray[np.bool_], NDArray[np.float64],
                                            NDArray[np.float64], NDArray[np.float64]]:
    """(attached, low, mu, Mu) of the stored triangles (``kind`` "f") or edges ("e") of the
    tile folder ``d``: ``low`` is the entry value (``rho`` if unattached, else ``mu``), ends
    above alpha_max and the top end of hull simplices are inf. Stored: ``mu`` in full,
    ``low`` only where unattached, ``Mu`` only where finite."""
    mu = np.load(d / f"{kind}mu.npy")
    big, _ = _load_sparse(d, f"{kind}Mu", np.full(len(mu), _INF))
    low, unattached = _load_sparse(d, f"{kind}low", mu.copy())
    return ~unattached, low, mu, big


def _vertex_mu(d: Path) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """(mu, Mu) of the tile's unique points (Mu inf on the hull and above alpha_max)."""
    vmu = np.load(d / "vmu.npy")
    return vmu, _load_sparse(d, "vMu", np.full(len(vmu), _INF))[0]


def input_rows(d: Path, core: NDArray[np.bool_], ids: NDArray[np.int64]
               ) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """(global index, unique row) of the tile's core input points, duplicates included. A
    tile without duplicates stores nothing: its core points are its core rows."""
    if (d / "inp_ids.npy").exists():
        inp_ids, inp_row = _load(d, "inp_ids", "inp_row")
        return inp_ids, inp_row
    rows = np.flatnonzero(core)
    return ids[rows], rows


def build_tile(workdir: str, k: int, grid: dict[str, Any], alpha_max: float) -> dict[str, Any]:
    """Triangulate tile ``k`` and store what it owns (see the module docstring); its part
    files are deleted once the tables are written."""
    work = Path(workdir)
    _maybe_fail(work, k)
    clock = _Clock()
    g = TileGrid.from_dict(grid)
    d = tile_dir(work, k)
    done = d / "summary.json"
    if done.exists() and not part_dir(work, k).exists():
        # built before (a retry after the worker died between the summary and its reply)
        old: dict[str, Any] = json.loads(done.read_text())
        if old.get("alpha_max") == alpha_max:
            return old
    d.mkdir(parents=True, exist_ok=True)
    parts = tile_parts(work, k)  # in input order: piece by piece, rows in order in each
    if parts:
        pts = np.concatenate([np.fromfile(x, dtype="<f8").reshape(-1, 3) for x, _ in parts])
        ids = np.concatenate([np.fromfile(i, dtype="<i8") for _, i in parts])
    else:
        pts, ids = np.zeros((0, 3)), np.zeros(0, dtype=np.int64)
    clock("read")
    tile_of = g.core_tile(pts)
    core_in = tile_of == k
    # Duplicates: the first copy (smallest global index; the file is in input order).
    rep, local_of = _unique_points(pts, ids)
    plain = len(rep) == len(pts) and bool((rep == np.arange(len(pts))).all())
    upts = pts if plain else pts[rep]
    uids = ids if plain else ids[rep]
    ucore = core_in if plain else core_in[rep]
    m = len(upts)
    allp = np.ascontiguousarray(np.r_[upts, sentinels(upts, alpha_max)])
    core_pad = np.r_[ucore, np.zeros(8, dtype=bool)]  # sentinels are never in the core
    clock("prepare")
    kernel = _kernel()
    # only the simplices with a core vertex are computed: every one kept below has one (the
    # others' rows hold placeholders, never read)
    t = dict(kernel.spectrum(allp, parallel=False, core=core_pad))
    clock("kernel")
    small = np.int32 if len(allp) < 2**31 and len(t["tetra_vertices"]) < 2**31 else np.int64
    amax = alpha_max

    # cells: the owned ones with radius <= alpha_max (vertices, radius, volume). All the
    # cells (point location) are not stored: contains() triangulates the tile again.
    del t["tetra_neighbors"]
    tv = t.pop("tetra_vertices")
    trho = t.pop("tetra_rho")
    own_t = np.flatnonzero(core_pad[tv.min(axis=1)] & (trho <= amax))
    ct = tv[own_t].astype(small, copy=False)
    n_cells, n_tet = int(len(tv)), int(len(own_t))
    owner = (tile_of if plain else tile_of[rep]).astype(np.int32 if g.n_tiles < 2**31
                                                        else np.int64)
    # the kernel's volumes: the same bits as the whole cloud's (from the cell's vertices in
    # input order, docs/scale.md), so the tiled volume differs only in the order of the sum
    _save(d, pts=allp, ids=uids, core=ucore, owner=owner, ct=ct, crho=trho[own_t],
          cvol=t.pop("tetra_volume")[own_t])
    del own_t, ct, owner
    clock("cells")

    # owned triangles (lowest vertex in the core; rows are sorted) with entry value <=
    # alpha_max, cut by the kernel in one pass (_kernel.keep_triangles); their orientation
    # is read there off their first cell and that cell's opposite vertex (bit 0 of fflag),
    # and bit 1 says whether that cell is the smaller of the two (its radius is then the
    # triangle's mu, else its Mu): at(alpha) needs no cells
    fv, fflag, fatt, flow, fmu, fMu, _ = kernel.keep_triangles(
        *(t.pop(f"triangle_{c}") for c in ("vertices", "tetra", "opposite", "attached", "rho",
                                           "mu", "Mu", "on_hull")),
        tv, trho, core_pad, amax)
    del tv, trho
    _save(d, fv=fv.astype(small, copy=False), fflag=fflag, fmu=fmu)
    _save_sparse(d, "flow", flow, ~fatt)
    _save_sparse(d, "fMu", fMu, np.isfinite(fMu))
    n_tri_owned = int(len(fv))
    del fv, fatt, flow, fmu, fMu, fflag
    clock("triangles")

    # edges with a core vertex (owned or not: the local components need every edge of the
    # complex at a core vertex) and entry value <= alpha_max (_kernel.keep_edges)
    ev, _, eatt, elow, emu, eMu, n_edge_owned = kernel.keep_edges(
        *(t.pop(f"edge_{c}") for c in ("vertices", "attached", "rho", "mu", "Mu", "on_hull")),
        core_pad, amax)
    _save(d, ev=ev.astype(small, copy=False), emu=emu)
    _save_sparse(d, "elow", elow, ~eatt)
    _save_sparse(d, "eMu", eMu, np.isfinite(eMu))
    del ev, eatt, elow, emu, eMu
    clock("edges")

    # vertices; the core input points (duplicates included) and their unique row, stored
    # only when the tile has duplicates
    inp = np.flatnonzero(core_in)
    vMu = t.pop("vertex_Mu")[:m]
    vMu[t.pop("vertex_on_hull")[:m] | (vMu > amax)] = _INF
    _save(d, vmu=_cap(t.pop("vertex_mu")[:m], amax))
    _save_sparse(d, "vMu", vMu, np.isfinite(vMu))
    if not plain:
        _save(d, inp_ids=ids[inp], inp_row=local_of[inp])
    clock("vertices")
    summary = {"tile": k, "points": int(len(pts)), "core_points": int(len(inp)),
               "unique": int(m), "core_unique": int(ucore.sum()),
               "cells": n_cells, "tetrahedra": n_tet, "triangles": n_tri_owned,
               "edges": n_edge_owned,
               "seconds": clock.total, "stage_seconds": clock.stages,
               "peak_rss_mb": _peak_mb(), "worker_pid": os.getpid(), "alpha_max": alpha_max,
               "bytes": int(sum(f.stat().st_size for f in d.iterdir()))}
    tmp = d / f"summary-{os.getpid()}.json"
    tmp.write_text(json.dumps(summary))
    os.replace(tmp, done)
    shutil.rmtree(part_dir(work, k), ignore_errors=True)
    return summary


def _cap(x: NDArray[np.float64], alpha_max: float) -> NDArray[np.float64]:
    """Values above alpha_max as inf ("above alpha_max": not decided by the tile)."""
    x = np.array(x, dtype=np.float64)
    x[x > alpha_max] = _INF
    return x


# ---------------------------------------------------------------------------------- one alpha
def shape_dir(workdir: str | Path, tag: str, k: int) -> Path:
    return Path(workdir) / f"at-{tag}" / f"{k:06d}"


def _interior(crho: NDArray[np.float64], alpha: float) -> NDArray[np.bool_]:
    """Which owned cells are in the shape at ``alpha`` (their volumes summed in this order by
    :func:`shape_tile` and :func:`volume_tile` alike)."""
    return classify_tetrahedra(crho, alpha) == INTERIOR


def volume_tile(workdir: str, k: int, alpha: float) -> float:
    """The volume of tile ``k``'s owned tetrahedra in the shape at ``alpha``: the
    ``"volume"`` of :func:`shape_tile`'s summary (the same sum, bit for bit), from the two
    cell columns alone, for a volume asked before anything else of the shape."""
    _maybe_fail(Path(workdir), k)
    crho, cvol = _load(tile_dir(workdir, k), "crho", "cvol")
    return float(cvol[_interior(crho, alpha)].sum())


def shape_tile(workdir: str, k: int, alpha: float, tag: str) -> dict[str, Any]:
    """Classify tile ``k``'s owned simplices at ``alpha``; store which stored triangles are
    the regular faces and how each turns, and the local components (the simplex lists:
    :func:`simplices_tile`, on demand); return counts, sums and the links of local
    components to vertices of other tiles."""
    work = Path(workdir)
    _maybe_fail(work, k)
    d = tile_dir(work, k)
    out = shape_dir(work, tag, k)
    out.mkdir(parents=True, exist_ok=True)
    core, ct, crho, cvol, fv, fflag, ev, ids, owner = _load(
        d, "core", "ct", "crho", "cvol", "fv", "fflag", "ev", "ids", "owner")
    fatt, flow, fmu, fMu = intervals(d, "f")
    eatt, elow, emu, eMu = intervals(d, "e")
    pts, = _load(d, "pts", mmap=True)  # read only at the regular faces' vertices
    m = len(ids)
    # tetrahedra: the owned cells up to alpha_max (volumes computed by the build)
    inside = _interior(crho, alpha)
    vol = cvol[inside]
    # triangles: every stored one is owned (lowest vertex in the core, entry <= alpha_max)
    fstate = classify_faces(np.isinf(fMu), fatt, flow, fmu, fMu, alpha)
    reg = np.flatnonzero(fstate == REGULAR)
    a = pts[fv[reg, 0]]
    nrm = np.cross(pts[fv[reg, 1]] - a, pts[fv[reg, 2]] - a)
    area = float(0.5 * np.linalg.norm(nrm, axis=1).sum())
    # outward orientation: the stored row faces into its first cell (bit 0), which is in
    # the shape when its radius (mu if bit 1, else Mu) is below alpha; values above alpha_max
    # are inf and alpha <= alpha_max, so the test is the cell's own radius < alpha
    flag = fflag[reg]
    first_in = np.where(flag & 2 > 0, fmu[reg] < alpha, fMu[reg] < alpha)
    turn = (flag & 1 > 0) == first_in
    # edges
    estate = classify_faces(np.isinf(eMu), eatt, elow, emu, eMu, alpha)
    eown = core[ev[:, 0]]
    # local components over every kept edge of the complex (each has a core vertex, so its
    # state is the whole cloud's); roots are core vertices
    cx = ev[estate != EXTERIOR]
    _, lab, _ = label_components(m, cx[:, 0], cx[:, 1])
    deg = np.bincount(cx.ravel(), minlength=m)
    # root of each label: its smallest core vertex
    big = np.iinfo(np.int64).max
    root_of_lab = np.full(lab.max() + 1 if m else 0, big, dtype=np.int64)
    corev = np.flatnonzero(core & (deg > 0))
    np.minimum.at(root_of_lab, lab[corev], corev)
    in_cx = deg > 0
    vroot = np.full(m, -1, dtype=np.int64)  # global id of the root, -1 isolated
    okr = in_cx & (root_of_lab[lab] < big) if m else in_cx
    vroot[okr] = ids[root_of_lab[lab[okr]]]
    halo_v = np.flatnonzero(in_cx & ~core)
    links = np.stack([ids[halo_v], vroot[halo_v], owner[halo_v]], axis=1).astype(np.int64)
    # per input point of the core: root; per root: points, first input index, volume
    inp_ids, inp_row = input_rows(d, core, ids)
    proot = vroot[inp_row]
    cvol_root = vroot[ct[inside].min(axis=1)] if inside.any() else np.zeros(0, np.int64)
    roots = np.unique(vroot[core & in_cx])
    ri = np.searchsorted(roots, proot[proot >= 0])
    r_count = np.bincount(ri, minlength=len(roots)).astype(np.int64)
    r_first = np.full(len(roots), big, dtype=np.int64)
    np.minimum.at(r_first, ri, inp_ids[proot >= 0])
    r_vol = np.bincount(np.searchsorted(roots, cvol_root), weights=vol,
                        minlength=len(roots)) if len(roots) else np.zeros(0)
    n_mesh_vertices = int(len(_used(fv[reg], m)))
    _save(out, inp_root=proot, roots=roots, r_count=r_count, r_first=r_first, r_vol=r_vol,
          reg=reg.astype(np.int32 if len(fv) < 2**31 else np.int64), turn=turn,
          core_root=vroot[core])
    counts = {
        "T": int(np.count_nonzero(inside)), "F": int(np.count_nonzero(fstate != EXTERIOR)),
        "E": int(np.count_nonzero(estate[eown] != EXTERIOR)), "V": int(np.count_nonzero(core)),
    }
    return {"tile": k, "volume": float(vol.sum()), "area": area, "counts": counts,
            "regular_faces": int(len(reg)), "n_roots": int(len(roots)), "links": links,
            "mesh_vertices": n_mesh_vertices}


def _local_faces(d: Path, out: Path) -> tuple[NDArray, NDArray[np.int64]]:
    """(the regular faces of a shape as rows of the tile's points, outward; their rows in
    the tile's triangle table)."""
    fv, = _load(d, "fv", mmap=True)
    reg, turn = _load(out, "reg", "turn")
    faces = np.array(fv[reg])
    faces[turn] = faces[turn][:, [0, 2, 1]]
    return faces, reg


def _used(faces: NDArray, m: int) -> NDArray[np.int64]:
    """The rows (of ``m``) that ``faces`` use, once each, ascending (a mask: no sort)."""
    used = np.zeros(m, dtype=bool)
    used[faces.ravel()] = True
    return np.flatnonzero(used)


def mesh_vertices(workdir: str | Path, tag: str, k: int
                  ) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
    """(global ids, coordinates) of the vertices tile ``k``'s regular faces use in shape
    ``tag``, once each, by increasing id (a tile's points are in global order)."""
    d = tile_dir(workdir, k)
    faces, _ = _local_faces(d, shape_dir(workdir, tag, k))
    ids, = _load(d, "ids")
    pts, = _load(d, "pts", mmap=True)
    vid = _used(faces, len(ids))
    return ids[vid], np.asarray(pts[vid])


def shape_array(workdir: str | Path, tag: str, k: int, name: str) -> NDArray:
    """One array of tile ``k``'s shape ``tag``, as the client gathers them: ``faces``
    (global ids, outward), ``face_low`` (their entry values), ``mesh_ids`` and ``mesh_pts``
    (the vertices they use), ``inp_ids`` (the core input points) are rebuilt from the
    tile's tables; the others are read from the shape's folder."""
    d = tile_dir(workdir, k)
    out = shape_dir(workdir, tag, k)
    if name == "inp_ids":
        core, ids = _load(d, "core", "ids")
        return input_rows(d, core, ids)[0]
    if name in ("faces", "face_low", "mesh_ids", "mesh_pts"):
        faces, reg = _local_faces(d, out)
        if name == "face_low":
            return intervals(d, "f")[1][reg]
        if name == "faces":
            ids, = _load(d, "ids")
            return ids[faces]
        return mesh_vertices(workdir, tag, k)[0 if name == "mesh_ids" else 1]
    return np.load(out / f"{name}.npy")


def simplices_tile(workdir: str, k: int, alpha: float, tag: str) -> int:
    """Store tile ``k``'s owned non-EXTERIOR simplices at ``alpha`` (global indices and
    states) and the state of its core input points, for the simplex lists of the shape
    (asked for on demand: sums, components and meshes do not need them)."""
    work = Path(workdir)
    d = tile_dir(work, k)
    out = shape_dir(work, tag, k)
    out.mkdir(parents=True, exist_ok=True)
    ids, core, crho, ct, fv, ev = _load(d, "ids", "core", "crho", "ct", "fv", "ev")
    tstate = classify_tetrahedra(crho, alpha)
    tin = tstate != EXTERIOR
    fstate = _classify(intervals(d, "f"), alpha)
    own_f = np.flatnonzero(fstate != EXTERIOR)
    estate = _classify(intervals(d, "e"), alpha)
    own_e = np.flatnonzero(core[ev[:, 0]] & (estate != EXTERIOR))
    vmu, vMu = _vertex_mu(d)
    vstate = classify_vertices(np.isinf(vMu), vmu, vMu, alpha)
    _, inp_row = input_rows(d, core, ids)
    _save(out, tet=ids[ct[tin]], tet_state=tstate[tin],
          tri=ids[fv[own_f]], tri_state=fstate[own_f], edge=ids[ev[own_e]],
          edge_state=estate[own_e], inp_state=vstate[inp_row])
    return int(np.count_nonzero(tin))


def _classify(iv: tuple[NDArray[np.bool_], NDArray[np.float64], NDArray[np.float64],
                         NDArray[np.float64]], alpha: float) -> NDArray[np.uint8]:
    """:func:`classify_faces` of the (attached, low, mu, Mu) that :func:`intervals` reads."""
    att, low, mu, big = iv
    return classify_faces(np.isinf(big), att, low, mu, big, alpha)


def lookup_roots(workdir: str, k: int, tag: str, gids: NDArray[np.int64]) -> NDArray[np.int64]:
    """Roots (in tile ``k``, which owns them) of the core vertices ``gids``."""
    core, ids = _load(tile_dir(workdir, k), "core", "ids")
    core_ids = ids[core]
    core_root, = _load(shape_dir(workdir, tag, k), "core_root")
    pos = np.searchsorted(core_ids, gids)
    pos = np.minimum(pos, max(len(core_ids) - 1, 0))
    if len(gids) and not (core_ids[pos] == gids).all():
        raise RuntimeError(f"tile {k}: asked for the roots of points it does not own")
    return core_root[pos]


def _cells(d: Path, pts: NDArray[np.float64]
           ) -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.float64]]:
    """All the tile's cells, their neighbours and radii, for point location: the build does
    not store them (most runs never locate points); the first ``contains`` of the tile
    triangulates its points again (the same kernel on the same points: the same cells) and
    keeps them in its folder."""
    names = ("tv", "tn", "trho")
    if all((d / f"{n}.npy").exists() for n in names):
        tv, tn, trho = _load(d, *names)
        return (np.ascontiguousarray(tv, dtype=np.int64),
                np.ascontiguousarray(tn, dtype=np.int64), trho)
    t = _kernel().spectrum(np.ascontiguousarray(pts), parallel=False)
    tv = np.ascontiguousarray(t["tetra_vertices"], dtype=np.int64)
    tn = np.ascontiguousarray(t["tetra_neighbors"], dtype=np.int64)
    trho = np.array(t["tetra_rho"])
    del t
    small = np.int32 if len(pts) < 2**31 and len(tv) < 2**31 else np.int64
    for n, arr in (("trho", trho), ("tv", tv.astype(small, copy=False)),
                   ("tn", tn.astype(small, copy=False))):
        tmp = d / f"{n}-{os.getpid()}.npy"
        np.save(tmp, arr)
        os.replace(tmp, d / f"{n}.npy")
    return tv, tn, trho


def contains_tile(workdir: str, k: int, alpha: float, queries: NDArray[np.float64]
                  ) -> NDArray[np.bool_]:
    """Exact membership of queries whose core tile is ``k``: inside or on a closed cell of
    radius < alpha. The kernel's exact walk finds the cell; a query on that cell's boundary is
    also tested against the shape's cells around its vertices (exact orientation tests)."""
    if len(queries) == 0:
        return np.zeros(0, dtype=bool)
    kernel = _kernel()
    d = tile_dir(workdir, k)
    pts, = _load(d, "pts")
    tv, tn, trho = _cells(d, pts)
    q = np.ascontiguousarray(queries, dtype=np.float64)
    from scipy.spatial import cKDTree

    tree = cKDTree(pts[tv].mean(axis=1))
    start = tree.query(q)[1].astype(np.int64)
    cell = kernel.locate(pts, tv, tn, q, start)
    inner = trho < alpha
    res = np.zeros(len(q), dtype=bool)
    found = cell >= 0
    res[found] = inner[cell[found]]
    check = np.flatnonzero(found & ~res)
    if len(check) and inner.any():
        # shape cells sharing a vertex with the located cell (any cell whose closure holds
        # the query does, when the query is on the located cell's boundary)
        sc = np.flatnonzero(inner)
        vert = tv[sc].ravel()
        order = np.argsort(vert, kind="stable")
        vs = vert[order]
        owners = sc[order // 4]
        qi, cand = [], []
        for j in range(4):
            v = tv[cell[check], j]
            lo = np.searchsorted(vs, v, "left")
            hi = np.searchsorted(vs, v, "right")
            cnt = hi - lo
            rep = np.repeat(np.arange(len(check)), cnt)
            off = np.arange(cnt.sum()) - np.repeat(np.cumsum(cnt) - cnt, cnt)
            qi.append(rep)
            cand.append(owners[np.repeat(lo, cnt) + off])
        qi_a = np.concatenate(qi)
        cand_a = np.concatenate(cand)
        key = np.unique(qi_a * np.int64(len(tv)) + cand_a)
        qi_a, cand_a = key // len(tv), key % len(tv)
        if len(qi_a):
            # each candidate as a one-cell triangulation: the exact walk answers "in it"
            single = tv[cand_a]
            alone = np.full((len(single), 4), -1, dtype=np.int64)
            hit = kernel.locate(pts, np.ascontiguousarray(single), alone,
                                np.ascontiguousarray(q[check[qi_a]]),
                                np.arange(len(single), dtype=np.int64)) >= 0
            good = np.zeros(len(check), dtype=bool)
            np.logical_or.at(good, qi_a, hit)
            res[check] = good
    return res


def _rows_of(table: NDArray[np.int64], rows: NDArray[np.int64]) -> NDArray[np.int64]:
    """Index in ``table`` (k, 4) of every row of ``rows`` (m, 4), both with sorted rows;
    -1 where a row is absent (a merge of the two lexicographic orders by search)."""
    view = np.dtype([(f"c{j}", np.int64) for j in range(4)])
    order = np.lexsort(table.T[::-1])
    key = np.ascontiguousarray(table[order], dtype=np.int64).view(view).ravel()
    want = np.ascontiguousarray(rows, dtype=np.int64).view(view).ravel()
    pos = np.minimum(np.searchsorted(key, want), max(len(key) - 1, 0))
    hit = key[pos] == want if len(key) else np.zeros(len(want), dtype=bool)
    return np.where(hit, order[pos] if len(order) else -1, -1)


#: Past this fraction of a tile's points near its crowded edges, the walks use all its cells
#: (triangulated once and kept, as for ``contains``) rather than a triangulation of those
#: points alone.
NEAR_FRACTION = 0.5


def _near(pts: NDArray[np.float64], centres: NDArray[np.float64], h: float
          ) -> NDArray[np.bool_]:
    """Mask of the points ``pts`` that may lie within ``h`` of some centre in every axis (a
    superset: the points in the 27 cells of side ``h`` round each centre's cell)."""
    lo = bounds(pts)[0]
    cell = np.floor((pts - lo) / h).astype(np.int64) + 1
    ccell = np.floor((centres - lo) / h).astype(np.int64) + 1
    off = np.stack(np.meshgrid(*[np.arange(-1, 2)] * 3, indexing="ij"), -1).reshape(-1, 3)
    dims = np.maximum(cell.max(axis=0), ccell.max(axis=0)) + 2

    def key(c: NDArray[np.int64]) -> NDArray[np.int64]:
        return (c[..., 0] * dims[1] + c[..., 1]) * dims[2] + c[..., 2]

    marked = np.unique(key(np.clip(ccell[:, None, :] + off, 0, dims - 1)))
    return np.isin(key(cell), marked)


def _cells_round(d: Path, pts: NDArray[np.float64], m: int, centres: NDArray[np.int64],
                 alpha_max: float, halo: float
                 ) -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.int64],
                            NDArray[np.float64]]:
    """(rows, cells, neighbours, radii) of a triangulation holding every cell of the tile
    round its points ``centres``: all the tile's cells when it has them (or when most of its
    points are near the centres: then triangulated and kept, :func:`_cells`), else the
    cells of its points within ``halo`` of a centre, plus new sentinels; ``rows`` maps the
    cells' vertex numbers to the tile's rows (sentinels: -1).

    The same cells round the centres, in the radius range that matters: the tile holds every
    point of the cloud within ``halo`` (>= 2 alpha_max) of a core point, so does the subset,
    and a cell with a centre as vertex and radius <= alpha_max has its ball within
    2 alpha_max of it: such a cell is a Delaunay cell of the subset exactly when it is one of
    the cloud (the tile's own argument, docs/scale.md); the points keep their order and
    coordinates, so the radii have the same bits."""
    real = pts[:m]
    full = all((d / f"{n}.npy").exists() for n in ("tv", "tn", "trho"))
    keep = None if full else _near(real, real[centres], halo)
    if full or keep is None or np.count_nonzero(keep) > NEAR_FRACTION * m:
        tv, tn, trho = _cells(d, pts)
        return np.r_[np.arange(m), np.full(len(pts) - m, -1)], tv, tn, trho
    sub = np.flatnonzero(keep)
    spts = np.ascontiguousarray(np.r_[real[sub], sentinels(real[sub], alpha_max)])
    t = _kernel().spectrum(spts, parallel=False)
    tv = np.ascontiguousarray(t["tetra_vertices"], dtype=np.int64)
    tn = np.ascontiguousarray(t["tetra_neighbors"], dtype=np.int64)
    trho = np.array(t["tetra_rho"])
    return np.r_[sub, np.full(8, -1)], tv, tn, trho


def empty_twins_tile(workdir: str, k: int, alpha: float, alpha_max: float, halo: float,
                     wedges: NDArray[np.int64]) -> NDArray[np.int64]:
    """Where each empty wedge ends, round edges that tile ``k`` owns, from its own cells.

    ``wedges`` (m, 4), global ids ``(a, b, x, w)``: a boundary face ``(a, b, x)`` of the
    shape at ``alpha``, whose solid cell is ``(a, b, x, w)``, and its edge ``(a, b)``, whose
    smaller vertex ``a`` is in the tile's core. Returns, per row, the third vertex ``y`` of
    the boundary face that closes the empty wedge beyond ``(a, b, x)``: the walk round the
    edge from the face, away from ``w``, through cells outside the shape (radius not below
    ``alpha``), stops before the first solid one; ``(a, b, y)`` is the face between them
    (:func:`~alphashape3d_plugins.manifold.empty_twins` in one process).

    Exact: the solid cells round the edge (radius < alpha <= alpha_max, a core vertex) are
    the cloud's, and every cell of the tile round the edge that is not solid is outside the
    shape (a spurious cell, or one of a sentinel, has a radius above alpha_max); the cells
    of a triangulation round an edge are in the order of their angle about it, so the first
    solid one reached in the tile is the first one in the whole cloud, where the outside of
    the hull counts as one empty wedge (the sentinels put every real edge inside the tile).
    The cells are the tile's, or those of its points near the edges (:func:`_cells_round`).
    """
    d = tile_dir(workdir, k)
    pts, ids = _load(d, "pts", "ids")
    q = np.asarray(wedges, dtype=np.int64).reshape(-1, 4)
    if not len(q):
        return np.zeros(0, dtype=np.int64)
    m = len(ids)
    loc = np.minimum(np.searchsorted(ids, q), max(m - 1, 0))
    if not m or not (ids[loc] == q).all():
        raise RuntimeError(f"tile {k}: a wedge has a vertex the tile does not hold")
    rows, tv, tn, trho = _cells_round(d, pts, m, np.unique(loc[:, 0]), alpha_max, halo)
    back = np.full(m, -1, dtype=np.int64)  # tile row -> vertex of the cells
    back[rows[rows >= 0]] = np.flatnonzero(rows >= 0)
    loc = back[loc]
    if (loc < 0).any():
        raise RuntimeError(f"tile {k}: a wedge's vertex is not near its edge")
    a, b, x, w = loc.T
    # the solid cell of each face, among the cells at the edges' first vertices
    mark = np.zeros(len(rows), dtype=bool)
    mark[a] = True
    cand = np.flatnonzero(mark[tv].any(axis=1))
    found = _rows_of(np.sort(tv[cand], axis=1), np.sort(loc, axis=1))
    if (found < 0).any():
        raise RuntimeError(f"tile {k}: a boundary face's solid cell is not a cell of the tile")
    s = cand[found]
    solid = trho < alpha  # INTERIOR at alpha (classify_tetrahedra)
    if not solid[s].all():
        raise RuntimeError(f"tile {k}: a boundary face's solid cell is outside the shape")
    c = tn[s, _column(tv[s], w)]  # the cell beyond the face
    p = x
    out = np.full(len(q), -1, dtype=np.int64)
    idx = np.arange(len(q))
    for _ in range(1 << 16):  # MAX_CYCLE of the repair: a longer walk is a broken table
        if not len(idx):
            break
        if (c < 0).any() or solid[c].any():
            raise RuntimeError(f"tile {k}: a walk round an edge left the tile's cells")
        cr = tv[c]
        nxt = tn[c, _column(cr, p)]  # across the face (a, b, y) away from p
        y = cr.sum(axis=1) - a[idx] - b[idx] - p
        stop = (nxt >= 0) & solid[np.maximum(nxt, 0)]
        out[idx[stop]] = y[stop]
        go = ~stop
        idx, c, p = idx[go], nxt[go], y[go]
    else:
        raise RuntimeError(f"tile {k}: a walk round an edge did not close")
    if (rows[out] < 0).any():
        raise RuntimeError(f"tile {k}: an empty wedge ends at a sentinel")
    return ids[rows[out]]


def _column(rows: NDArray[np.int64], v: NDArray[np.int64]) -> NDArray[np.int64]:
    """Column of ``v`` in each row of ``rows`` (k, 4); it must occur."""
    hit = rows == np.asarray(v)[:, None]
    if not hit.any(axis=1).all():
        raise RuntimeError("a vertex is not in its cell")
    return np.argmax(hit, axis=1)


#: One PLY vertex record of the tiled writer: coordinates and the row in the input cloud.
PLY_VERTEX = np.dtype([("x", "<f8"), ("y", "<f8"), ("z", "<f8"), ("input_index", "<i8")])


def ply_vertices_tile(workdir: str, k: int, tag: str, n_ranges: int, n_points: int,
                      out_path: str) -> list[int]:
    """The mesh vertices tile ``k``'s faces use, once each and sorted by global id, as PLY
    vertex records in ``out_path`` (.npy); returns where each of ``n_ranges`` equal ranges
    of global ids starts in them (``n_ranges + 1`` rows)."""
    uid, pts = mesh_vertices(workdir, tag, k)
    rec = np.empty(len(uid), dtype=PLY_VERTEX)
    rec["x"], rec["y"], rec["z"] = pts.T
    rec["input_index"] = uid
    np.save(out_path, rec)
    edges = np.arange(n_ranges + 1, dtype=np.int64) * n_points // n_ranges
    return [int(i) for i in np.searchsorted(uid, edges)]


def ply_vertices_range(workdir: str, r: int, tag: str, files: str, starts: str,
                       out_records: str, out_ids: str) -> int:
    """Range ``r`` of global ids: the vertex records of every tile (paths in ``files``, one
    per line; range starts in ``starts``, shape (tiles, ranges + 1)) merged, once each, in
    id order, written raw to ``out_records`` (the PLY rows) and their ids to ``out_ids``;
    returns their count."""
    table = np.load(starts, mmap_mode="r")
    parts = [np.load(f, mmap_mode="r")[int(table[i, r]):int(table[i, r + 1])]
             for i, f in enumerate(Path(files).read_text().split("\n")) if f]
    rec = np.concatenate(parts) if parts else np.empty(0, dtype=PLY_VERTEX)
    _, first = np.unique(rec["input_index"], return_index=True)
    rec = rec[first]
    rec.tofile(out_records)
    with open(out_ids, "wb") as fh:  # format 1.0: write_ply copies the data after its header
        np.lib.format.write_array(fh, np.ascontiguousarray(rec["input_index"]), version=(1, 0))
    return int(len(rec))


def ply_tile(workdir: str, k: int, tag: str, index_ids: str, out_path: str) -> int:
    """Faces of tile ``k`` as PLY rows (uchar 3, int a, b, c) against the vertex numbering in
    ``index_ids`` (sorted global ids of the mesh vertices); returns the face count."""
    faces = shape_array(workdir, tag, k, "faces")
    index = np.load(index_ids, mmap_mode="r")
    rows = np.searchsorted(index, faces.ravel()).reshape(-1, 3)
    rec = np.zeros(len(rows), dtype=[("n", "u1"), ("v", "<i4", (3,))])
    rec["n"] = 3
    rec["v"] = rows
    rec.tofile(out_path)
    return int(len(rows))
