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
tetrahedra with radius <= alpha_max, all the tile's cells (for point location), and per core
point its vertex interval. Interval ends above alpha_max and the top end of hull simplices
are stored as ``inf`` ("above alpha_max"): they are not decided locally, and no state at an
alpha <= alpha_max depends on them (docs/scale.md).
"""

from __future__ import annotations

import json
import os
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..backends.cgal import load_kernel
from ..delaunay import cell_neighbors, label_components
from ..orient import faces_into
from ..tables import (
    EXTERIOR,
    INTERIOR,
    REGULAR,
    classify_faces,
    classify_tetrahedra,
    classify_vertices,
)
from .partition import TileGrid, tile_parts

__all__ = ["build_tile", "shape_tile", "simplices_tile", "lookup_roots", "contains_tile",
           "ply_tile"]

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
    kernel = load_kernel()
    if kernel is None:
        raise ValueError("the tiled spectrum needs the compiled CGAL kernel, which is not "
                         "built: install libcgal-dev libgmp-dev libmpfr-dev libboost-dev and "
                         "reinstall the package")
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
        lo, hi = pts.min(axis=0), pts.max(axis=0)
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
    order = np.lexsort((pts[:, 2], pts[:, 1], pts[:, 0]))  # stable: ties in global order
    srt = pts[order]
    new = np.empty(len(pts), dtype=bool)
    new[0] = True
    np.any(srt[1:] != srt[:-1], axis=1, out=new[1:])
    if new.all():  # no duplicates (the usual case): every row is its own first copy
        return np.arange(len(pts), dtype=np.int64), np.arange(len(pts), dtype=np.int64)
    group = np.cumsum(new) - 1
    first = order[new]
    perm = np.argsort(first)  # unique points in global order
    rank = np.empty_like(perm)
    rank[perm] = np.arange(len(perm))
    local_of = np.empty(len(pts), dtype=np.int64)
    local_of[order] = rank[group]
    return first[perm], local_of


def _kept(t: dict[str, NDArray], kind: str, amax: float, core_pad: NDArray[np.bool_]
          ) -> tuple[NDArray, ...]:
    """The ``kind`` ("triangle" or "edge") rows of the kernel's tables that a tile keeps:
    entry value <= alpha_max (the others are EXTERIOR at every allowed alpha; a simplex with
    a sentinel vertex has an entry value far above it) and a core vertex. Returns (rows,
    vertices, attached, rho, mu, Mu), Mu set to inf on the hull and above alpha_max; the
    kernel's arrays are popped from ``t`` (freed as used)."""
    v = t.pop(f"{kind}_vertices")
    att = t.pop(f"{kind}_attached")
    rho, mu = t.pop(f"{kind}_rho"), t.pop(f"{kind}_mu")
    keep = np.flatnonzero(np.where(att, mu, rho) <= amax)
    v = v[keep]
    sel = core_pad[v].any(axis=1)
    keep, v = keep[sel], v[sel]
    big = t.pop(f"{kind}_Mu")[keep]
    big[t.pop(f"{kind}_on_hull")[keep] | (big > amax)] = _INF
    return keep, v, att[keep], rho[keep], mu[keep], big


def build_tile(workdir: str, k: int, grid: dict[str, Any], alpha_max: float) -> dict[str, Any]:
    """Triangulate tile ``k`` and store what it owns (see the module docstring)."""
    work = Path(workdir)
    _maybe_fail(work, k)
    clock = _Clock()
    g = TileGrid.from_dict(grid)
    d = tile_dir(work, k)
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
    clock("prepare")
    t = dict(_kernel().spectrum(allp, parallel=False))
    clock("kernel")
    small = np.int32 if len(allp) < 2**31 and len(t["tetra_vertices"]) < 2**31 else np.int64
    core_pad = np.r_[ucore, np.zeros(8, dtype=bool)]  # sentinels are never in the core
    amax = alpha_max

    # cells: all of them (point location), the owned ones with radius <= alpha_max
    del t["tetra_neighbors"]  # rebuilt from the cells if contains() is ever asked
    tv = t.pop("tetra_vertices").astype(small, copy=False)
    trho = t.pop("tetra_rho")
    tmin = tv.min(axis=1)
    own_t = np.flatnonzero(core_pad[tmin] & (trho <= amax))
    del tmin
    _save(d, pts=allp, ids=uids, core=ucore, owner=tile_of if plain else tile_of[rep],
          tv=tv, trho=trho, own_t=own_t, tvol=_volumes(allp, tv[own_t]))
    clock("cells")

    # triangles with a core vertex and entry value <= alpha_max (the others are EXTERIOR at
    # every allowed alpha); with the first cell and its opposite vertex, for orientation
    fkeep, fv, fatt, frho, fmu, fMu = _kept(t, "triangle", amax, core_pad)
    ft0 = t.pop("triangle_tetra")[fkeep, 0]
    fo0 = t.pop("triangle_opposite")[fkeep, 0]
    n_tri_owned = int(np.count_nonzero(core_pad[fv[:, 0]]))
    _save(d, fv=fv.astype(small, copy=False), ft0=ft0.astype(small, copy=False),
          fo0=fo0.astype(small, copy=False),
          fatt=fatt, frho=_cap(frho, amax), fmu=_cap(fmu, amax), fMu=fMu)
    del fv, fatt, frho, fmu, fMu, ft0, fo0, fkeep
    clock("triangles")

    _, ev, eatt, erho, emu, eMu = _kept(t, "edge", amax, core_pad)
    n_edge_owned = int(np.count_nonzero(core_pad[ev[:, 0]]))
    _save(d, ev=ev.astype(small), eatt=eatt, erho=_cap(erho, amax), emu=_cap(emu, amax),
          eMu=eMu)
    del ev, eatt, erho, emu, eMu
    clock("edges")

    # the core input points (duplicates included) and their unique row
    inp = np.flatnonzero(core_in)
    vMu = t.pop("vertex_Mu")[:m]
    vMu[t.pop("vertex_on_hull")[:m] | (vMu > amax)] = _INF
    _save(d, vmu=_cap(t.pop("vertex_mu")[:m], amax), vMu=vMu, inp_ids=ids[inp],
          inp_row=local_of[inp])
    clock("vertices")
    summary = {"tile": k, "points": int(len(pts)), "core_points": int(len(inp)),
               "unique": int(m), "core_unique": int(ucore.sum()), "cells": int(len(tv)),
               "tetrahedra": int(len(own_t)), "triangles": n_tri_owned, "edges": n_edge_owned,
               "seconds": clock.total, "stage_seconds": clock.stages,
               "peak_rss_mb": _peak_mb(), "worker_pid": os.getpid()}
    (d / "summary.json").write_text(json.dumps(summary))
    return summary


def _cap(x: NDArray[np.float64], alpha_max: float) -> NDArray[np.float64]:
    """Values above alpha_max as inf ("above alpha_max": not decided by the tile)."""
    x = np.array(x, dtype=np.float64)
    x[x > alpha_max] = _INF
    return x


# ---------------------------------------------------------------------------------- one alpha
def _volumes(p: NDArray[np.float64], cells: NDArray[np.int64]) -> NDArray[np.float64]:
    a = p[cells[:, 0]]
    u, v, w = (p[cells[:, j]] - a for j in (1, 2, 3))
    return np.abs(np.einsum("ij,ij->i", np.cross(u, v), w)) / 6.0


def shape_dir(workdir: str | Path, tag: str, k: int) -> Path:
    return Path(workdir) / f"at-{tag}" / f"{k:06d}"


def shape_tile(workdir: str, k: int, alpha: float, tag: str) -> dict[str, Any]:
    """Classify tile ``k``'s owned simplices at ``alpha``; store the oriented regular faces
    and the local components (the simplex lists: :func:`simplices_tile`, on demand); return
    counts, sums and the links of local components to vertices of other tiles."""
    work = Path(workdir)
    _maybe_fail(work, k)
    d = tile_dir(work, k)
    out = shape_dir(work, tag, k)
    out.mkdir(parents=True, exist_ok=True)
    (core, own_t, tvol, fv, ft0, fo0, fatt, frho, fmu, fMu, ev, eatt, erho, emu, eMu, inp_ids,
     inp_row) = _load(
        d, "core", "own_t", "tvol", "fv", "ft0", "fo0", "fatt", "frho", "fmu", "fMu", "ev",
        "eatt", "erho", "emu", "eMu", "inp_ids", "inp_row")
    # read only where needed: the owned cells, the cells and points of regular faces
    pts, ids, tv, trho = _load(d, "pts", "ids", "tv", "trho", mmap=True)
    m = len(ids)
    # tetrahedra (volumes of the owned cells: computed by the build)
    own_rho = trho[own_t]
    tstate = classify_tetrahedra(own_rho, alpha)
    inside = tstate == INTERIOR
    vol = tvol[inside]
    # triangles (kept: a core vertex, entry <= alpha_max); owned: lowest vertex in the core
    fstate = classify_faces(np.isinf(fMu), fatt, frho, fmu, fMu, alpha)
    fown = core[fv[:, 0]]
    reg = np.flatnonzero(fown & (fstate == REGULAR))
    a = pts[fv[reg, 0]]
    nrm = np.cross(pts[fv[reg, 1]] - a, pts[fv[reg, 2]] - a)
    area = float(0.5 * np.linalg.norm(nrm, axis=1).sum())
    # outward orientation, read off the first incident cell's vertex order (as the core)
    f0 = ft0[reg].astype(np.int64)
    first_in = trho[f0] < alpha  # a kept triangle is never on the tile's hull (sentinels)
    into0 = faces_into(tv[f0].astype(np.int64), fv[reg], fo0[reg].astype(np.int64))
    faces = fv[reg].copy()
    turn = into0 == first_in
    faces[turn] = faces[turn][:, [0, 2, 1]]
    flow = np.where(fatt[reg], fmu[reg], frho[reg])
    # edges
    estate = classify_faces(np.isinf(eMu), eatt, erho, emu, eMu, alpha)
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
    owner, = _load(d, "owner")
    links = np.stack([ids[halo_v], vroot[halo_v], owner[halo_v]], axis=1)
    # per input point of the core: root; per root: points, first input index, volume
    proot = vroot[inp_row]
    cvol_root = vroot[tv[own_t[inside]].min(axis=1)] if inside.any() else np.zeros(0, np.int64)
    roots = np.unique(vroot[core & in_cx])
    ri = np.searchsorted(roots, proot[proot >= 0])
    r_count = np.bincount(ri, minlength=len(roots)).astype(np.int64)
    r_first = np.full(len(roots), big, dtype=np.int64)
    np.minimum.at(r_first, ri, inp_ids[proot >= 0])
    r_vol = np.bincount(np.searchsorted(roots, cvol_root), weights=vol,
                        minlength=len(roots)) if len(roots) else np.zeros(0)
    vid = np.unique(faces)
    _save(out, inp_ids=inp_ids, inp_root=proot, roots=roots, r_count=r_count,
          r_first=r_first, r_vol=r_vol,
          faces=ids[faces], face_low=flow, mesh_ids=ids[vid], mesh_pts=pts[vid],
          core_ids=ids[core], core_root=vroot[core])
    counts = {
        "T": int(np.count_nonzero(inside)), "F": int(np.count_nonzero(fstate[fown] != EXTERIOR)),
        "E": int(np.count_nonzero(estate[eown] != EXTERIOR)), "V": int(np.count_nonzero(core)),
    }
    return {"tile": k, "volume": float(vol.sum()), "area": area, "counts": counts,
            "regular_faces": int(len(reg)), "n_roots": int(len(roots)), "links": links,
            "mesh_vertices": int(len(vid))}


def simplices_tile(workdir: str, k: int, alpha: float, tag: str) -> int:
    """Store tile ``k``'s owned non-EXTERIOR simplices at ``alpha`` (global indices and
    states) and the state of its core input points, for the simplex lists of the shape
    (asked for on demand: sums, components and meshes do not need them)."""
    work = Path(workdir)
    d = tile_dir(work, k)
    out = shape_dir(work, tag, k)
    out.mkdir(parents=True, exist_ok=True)
    (ids, core, trho, own_t, fv, fatt, frho, fmu, fMu, ev, eatt, erho, emu, eMu, vmu, vMu,
     inp_row) = _load(d, "ids", "core", "trho", "own_t", "fv", "fatt", "frho", "fmu", "fMu",
                      "ev", "eatt", "erho", "emu", "eMu", "vmu", "vMu", "inp_row")
    tv, = _load(d, "tv", mmap=True)
    tstate = classify_tetrahedra(trho[own_t], alpha)
    tin = own_t[tstate != EXTERIOR]
    fstate = classify_faces(np.isinf(fMu), fatt, frho, fmu, fMu, alpha)
    own_f = np.flatnonzero(core[fv[:, 0]] & (fstate != EXTERIOR))
    estate = classify_faces(np.isinf(eMu), eatt, erho, emu, eMu, alpha)
    own_e = np.flatnonzero(core[ev[:, 0]] & (estate != EXTERIOR))
    vstate = classify_vertices(np.isinf(vMu), vmu, vMu, alpha)
    _save(out, tet=ids[tv[tin]], tet_state=tstate[tstate != EXTERIOR],
          tri=ids[fv[own_f]], tri_state=fstate[own_f], edge=ids[ev[own_e]],
          edge_state=estate[own_e], inp_state=vstate[inp_row])
    return int(len(tin))


def lookup_roots(workdir: str, k: int, tag: str, gids: NDArray[np.int64]) -> NDArray[np.int64]:
    """Roots (in tile ``k``, which owns them) of the core vertices ``gids``."""
    out = shape_dir(workdir, tag, k)
    core_ids, core_root = _load(out, "core_ids", "core_root")
    pos = np.searchsorted(core_ids, gids)
    pos = np.minimum(pos, max(len(core_ids) - 1, 0))
    if len(gids) and not (core_ids[pos] == gids).all():
        raise RuntimeError(f"tile {k}: asked for the roots of points it does not own")
    return core_root[pos]


def _neighbors(d: Path, tv: NDArray[np.int64]) -> NDArray[np.int64]:
    """The cells' neighbours (face opposite vertex i), rebuilt from the cells on the first
    ``contains`` of the tile and kept in its folder (the build does not store them: most
    runs never locate points)."""
    path = d / "tn.npy"
    if path.exists():
        return np.ascontiguousarray(np.load(path), dtype=np.int64)
    tn = cell_neighbors(tv)
    tmp = d / f"tn-{os.getpid()}.npy"
    np.save(tmp, tn.astype(np.int32 if len(tv) < 2**31 else np.int64))
    os.replace(tmp, path)
    return tn


def contains_tile(workdir: str, k: int, alpha: float, queries: NDArray[np.float64]
                  ) -> NDArray[np.bool_]:
    """Exact membership of queries whose core tile is ``k``: inside or on a closed cell of
    radius < alpha. The kernel's exact walk finds the cell; a query on that cell's boundary is
    also tested against the shape's cells around its vertices (exact orientation tests)."""
    if len(queries) == 0:
        return np.zeros(0, dtype=bool)
    kernel = _kernel()
    d = tile_dir(workdir, k)
    pts, tv, trho = _load(d, "pts", "tv", "trho")
    tv = np.ascontiguousarray(tv, dtype=np.int64)
    tn = _neighbors(d, tv)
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


#: One PLY vertex record of the tiled writer: coordinates and the row in the input cloud.
PLY_VERTEX = np.dtype([("x", "<f8"), ("y", "<f8"), ("z", "<f8"), ("input_index", "<i8")])


def ply_vertices_tile(workdir: str, k: int, tag: str, n_ranges: int, n_points: int,
                      out_path: str) -> list[int]:
    """The mesh vertices tile ``k``'s faces use, once each and sorted by global id, as PLY
    vertex records in ``out_path`` (.npy); returns where each of ``n_ranges`` equal ranges
    of global ids starts in them (``n_ranges + 1`` rows)."""
    ids, pts = _load(shape_dir(workdir, tag, k), "mesh_ids", "mesh_pts")
    uid, first = np.unique(ids, return_index=True)
    rec = np.empty(len(uid), dtype=PLY_VERTEX)
    rec["x"], rec["y"], rec["z"] = pts[first].T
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
    faces, = _load(shape_dir(workdir, tag, k), "faces")
    index = np.load(index_ids, mmap_mode="r")
    rows = np.searchsorted(index, faces.ravel()).reshape(-1, 3)
    rec = np.zeros(len(rows), dtype=[("n", "u1"), ("v", "<i4", (3,))])
    rec["n"] = 3
    rec["v"] = rows
    rec.tofile(out_path)
    return int(len(rows))
