"""Everything between the user's points and a backend, in one place.

``prepare`` runs the pipeline: validation (:func:`~alphashape3d_plugins._validate.as_points`)
-> the memory bound on the number of rows (before anything is copied or sorted) -> exact dedupe
(first-seen order) -> extent check -> an exact rank test (the cloud spans three dimensions)
-> the coordinates handed to the backend: the unique points as given (see :func:`_transform`).
``prepare_given`` is the part that ``AlphaSpectrum.from_tetrahedra`` shares.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from fractions import Fraction
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ._geometry import cross as _cross
from ._geometry import dot as _dot
from ._validate import as_points, check_eps
from .backends import BackendSpec, resolve
from .memory import check_memory
from .tolerances import TOL
from .util.arrays import bounds, unique_rows

__all__ = ["Prepared", "prepare", "prepare_given", "check_extent", "check_spans_3d",
           "check_scales", "check_not_nearly_flat", "EXTENT_RANGE"]

log = logging.getLogger(__name__)

#: See :class:`~alphashape3d_plugins.tolerances.Tolerances` ``extent_range``.
EXTENT_RANGE = TOL.extent_range


@dataclass(frozen=True, eq=False)
class Prepared:
    """The input, ready for a backend.

    Attributes
    ----------
    points : ndarray of float64, shape (n, 3)
        The input, read-only (never the caller's array).
    rep : ndarray of int64, shape (u,)
        Input row of the first copy of each unique point, increasing.
    inverse : ndarray of int64, shape (n,)
        Unique id of every input row.
    centre : ndarray of float64, shape (3,)
        The shift subtracted from the unique points: zeros (kept as a field for the query
        code, which subtracts it from query points).
    coords : ndarray of float64, shape (u, 3)
        ``points[rep] - centre``: what the backend triangulates and all geometry uses.
    backend : BackendSpec or None
    perturbed : ndarray of float64, shape (n, 3), or None
        The jittered input of ``perturb=True`` when it was used.
    """

    points: NDArray[np.float64]
    rep: NDArray[np.int64]
    inverse: NDArray[np.int64]
    centre: NDArray[np.float64]
    coords: NDArray[np.float64]
    backend: BackendSpec | None = None
    perturbed: NDArray[np.float64] | None = None


def _own(points: Any, pts: NDArray[np.float64]) -> NDArray[np.float64]:
    if isinstance(points, np.ndarray) and np.may_share_memory(pts, points):
        pts = pts.copy()  # the points are frozen: never the caller's array
    pts.setflags(write=False)
    return pts


def _dedupe(pts: NDArray[np.float64]) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    rep, inverse = unique_rows(pts)
    if len(rep) < 4:
        raise ValueError(f"points needs at least 4 distinct points, got {len(rep)} distinct "
                         f"among {len(pts)}")
    return rep, inverse


def _transform(unique: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The coordinates every backend and all geometry use: the unique points themselves.

    Not centred: subtracting a bounding-box centre rounds (a unit cloud beside a point at 1e12
    loses all its digits), so an exact backend would triangulate other points (issue 13, item
    2). Every radius and volume is computed from differences local to its simplex, which keep
    their precision at any offset; qhull gets its own centred copy inside the scipy backend.
    """
    return np.zeros(3), unique


def check_extent(unique: NDArray[np.float64]) -> None:
    """Refuse clouds whose bounding box is too small or too large for float64 radii."""
    low, high = bounds(unique)
    extent = float((0.5 * (high - low)).max())
    lo, hi = EXTENT_RANGE
    if not lo <= extent <= hi:
        raise ValueError(
            f"the points span {extent:.3g} (half-width of their bounding box), outside the "
            f"supported {lo:g} .. {hi:g} where float64 radii neither under- nor overflow: "
            "rescale the points first (alpha scales by the same factor)"
        )


def _exact_cross_nonzero(a: NDArray, b: NDArray, c: NDArray) -> bool:
    u = [Fraction(float(x)) - Fraction(float(y)) for x, y in zip(b, a, strict=True)]
    v = [Fraction(float(x)) - Fraction(float(y)) for x, y in zip(c, a, strict=True)]
    return any((u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2],
                u[0] * v[1] - u[1] * v[0]))


def _exact_orient_nonzero(a: NDArray, b: NDArray, c: NDArray, d: NDArray) -> bool:
    u, v, w = ([Fraction(float(x)) - Fraction(float(y)) for x, y in zip(p, a, strict=True)]
               for p in (b, c, d))
    det = (u[0] * (v[1] * w[2] - v[2] * w[1]) - u[1] * (v[0] * w[2] - v[2] * w[0])
           + u[2] * (v[0] * w[1] - v[1] * w[0]))
    return det != 0


#: How many candidates (by floating-point magnitude) the rank test evaluates exactly, and the
#: cloud size up to which it then evaluates every point exactly before answering "flat".
_EXACT_CANDIDATES = 16
_EXACT_ALL_UP_TO = 20_000


def _first_exact(candidates: NDArray[np.float64], test: Any) -> int | None:
    """Index (into ``candidates`` order) of the first row for which ``test`` is true."""
    mag = np.abs(candidates)
    if len(mag) > _EXACT_ALL_UP_TO:  # the largest few only (no full sort of a large cloud)
        top = np.argpartition(-mag, _EXACT_CANDIDATES)[:_EXACT_CANDIDATES]
        order = top[np.argsort(-mag[top], kind="stable")]
    else:
        order = np.argsort(-mag, kind="stable")
    for k in order:
        if test(int(k)):
            return int(k)
    return None


def check_spans_3d(unique: NDArray[np.float64]) -> None:
    """Refuse a cloud that is exactly coplanar or collinear; never refuse one that spans 3D.

    An exact rank test: pick ``a`` (the first point), ``b`` (the farthest from
    ``a``), ``c`` (largest ``|(b-a) x (c-a)|``), ``d`` (largest ``|orient(a, b, c, d)|``) in
    floating point, then decide whether ``c`` and ``d`` are off the line / plane with exact
    rational arithmetic (``fractions.Fraction`` of the float64 coordinates: no rounding). The
    largest few floating-point candidates are tried exactly (every point on clouds of up to
    20 000 points), so a cloud is called flat only when those are exactly on the plane.
    Rounding in the floating-point choice can only pick a worse candidate, never a wrong
    answer on the ones tried.
    """
    a = unique[0]  # any point will do; the exact tests decide
    rel = unique - a
    d2 = _dot(rel, rel)
    b = unique[int(np.argmax(d2))]
    del d2
    u = b - a
    cr = _cross(np.broadcast_to(u, rel.shape), rel)
    area2 = _dot(cr, cr)
    del cr
    ic = _first_exact(area2, lambda k: _exact_cross_nonzero(a, b, unique[k]))
    if ic is None:
        raise ValueError("all points are collinear (exactly, on a line through the cloud): a "
                         "3D alpha shape needs points that span three dimensions")
    c = unique[ic]
    det = rel @ np.cross(u, c - a)
    del rel
    if _first_exact(det, lambda k: _exact_orient_nonzero(a, b, c, unique[k])) is None:
        s = np.linalg.svd(unique - unique.mean(axis=0), compute_uv=False)
        if s[1] <= TOL.coplanar * s[0]:  # exactly in a plane, and a line to within rounding
            raise ValueError(
                f"all points are collinear to within float64 rounding (and exactly coplanar; "
                f"their spread off the line is {s[1] / s[0]:.1e} of their extent): a 3D alpha "
                "shape needs points that span three dimensions")
        raise ValueError(
            "all points are coplanar (exactly, in one plane): a 3D alpha shape needs points "
            "that span three dimensions; use a 2D alpha shape for planar data")


#: Quantile of the nearest-neighbour distances the scale check looks at: the median, the
#: spacing of the bulk of the cloud. Stray near-duplicates (which qhull merges, with a warning)
#: do not refuse a cloud; a bulk at another scale than the extent (a far outlier, clusters far
#: apart, a tight cluster of most of the points) does.
_SCALE_QUANTILE = 0.5


def check_scales(unique: NDArray[np.float64]) -> None:
    """Refuse, for a floating-point backend (qhull), a cloud whose scales float64 cannot hold.

    qhull decides in-sphere tests on coordinates lifted to ``|p|^2``: for a cloud of extent
    ``D`` whose points are ``s`` apart, those decisions lose about ``(D / s)^2`` ulps. The
    measure is the ratio of the median nearest-neighbour distance to the largest side of the
    bounding box; below ``TOL.qhull_resolution`` (1e-6) the cloud is refused. Measured (60
    unit points plus one at (d, d, d); ratio = median spacing / extent): d = 1e5 (ratio 1.6e-6)
    gives the exact volume and Betti numbers; d = 1e6 (1.6e-7) a volume 1% off and wrong Betti
    numbers; d >= 1e7 empty shapes. Normal clouds are far from it: 1e6 uniform points have a
    ratio of 5.5e-3.
    """
    # scipy.spatial (cKDTree) is imported here, not at module level: only the scipy backend
    # needs this check, and the cgal path then never loads scipy.spatial (0.6 s of import).
    from scipy.spatial import cKDTree

    lo, hi = bounds(unique)
    extent = float((hi - lo).max())
    dist = cKDTree(unique).query(unique, k=2)[0][:, 1]
    k = int(_SCALE_QUANTILE * (len(dist) - 1))
    spacing = float(np.partition(dist, k)[k])
    ratio = spacing / extent
    if ratio < TOL.qhull_resolution:
        raise ValueError(
            f"the points mix scales that float64 qhull cannot resolve: the cloud spans "
            f"{extent:.3g} but its points are {spacing:.3g} apart (a spread of scales of "
            f"{1 / ratio:.1e} : 1, more than the {1 / TOL.qhull_resolution:.0e} : 1 the scipy "
            "backend handles; a far outlier or clusters far apart?): use backend='cgal' "
            "(exact predicates), or remove the outliers / split the clusters first")


def check_not_nearly_flat(unique: NDArray[np.float64]) -> None:
    """Refuse, for a floating-point backend, points within rounding of a plane or a line.

    They span three dimensions exactly (:func:`check_spans_3d` passed) but qhull cannot
    triangulate them: the smallest over the largest singular value of the points about their
    centroid is <= ``TOL.coplanar`` (1e-12). The exact cgal backend takes such input.
    """
    s = np.linalg.svd(unique - unique.mean(axis=0), compute_uv=False)
    if s[-1] <= TOL.coplanar * s[0]:
        kind = "collinear" if s[1] <= TOL.coplanar * s[0] else "coplanar"
        raise ValueError(
            f"all points are {kind} to within float64 rounding (their spread across the "
            f"best-fit {'line' if kind == 'collinear' else 'plane'} is "
            f"{s[-1] / max(s[0], 1e-300):.1e} of their extent): a 3D alpha shape needs points "
            "that span three dimensions; backend='cgal' (exact) triangulates them as they "
            "are, or use a 2D alpha shape for planar data")


def _row_bound(n: int, backend: BackendSpec, memory_check: bool) -> None:
    """The memory check on the number of input rows, before any copy, sort or dedupe: the
    refusal of a too large input is then immediate (the row count bounds the unique count)."""
    if memory_check:
        check_memory(n, backend.name, model=backend.memory)  # type: ignore[arg-type]


def prepare(points: Any, *, backend: str = "auto", memory_check: bool = True,
            perturb: bool = False, seed: int = 0, eps: float = TOL.perturb_eps,
            degenerate: Any = None) -> Prepared:
    """Run the pipeline for :class:`~alphashape3d_plugins.spectrum.AlphaSpectrum`.

    Parameters
    ----------
    points : array_like, shape (n, 3)
    backend : {"auto", "scipy", "cgal"}
    memory_check : bool
    perturb, seed, eps
        R's perturbation (see ``AlphaSpectrum``); ``degenerate(coords)`` says whether the
        unique points need it.

    Raises
    ------
    ValueError
        Everything :func:`as_points` refuses; fewer than 4 distinct points; an extent outside
        :data:`EXTENT_RANGE`; exactly coplanar or collinear points; a bad ``eps``;
        ``InsufficientMemoryError`` (a ``ValueError``) when the model says it cannot fit.
    """
    chosen = resolve(backend)
    if perturb:
        eps = check_eps(eps)
    pts = as_points(points, check_rows=lambda n: _row_bound(n, chosen, memory_check))
    pts = _own(points, pts)
    rep, inverse = _dedupe(pts)
    unique = pts[rep] if len(rep) < len(pts) else pts
    check_extent(unique)
    if not chosen.exact:
        # An exact backend decides the dimension itself (CGAL's triangulation has dimension
        # < 3 exactly when the points are flat) and the facade then asks check_spans_3d for the
        # message: 2.2 s of 3.8 s of this pipeline at 1e6 points saved on the cgal path.
        check_spans_3d(unique)
        check_scales(unique)
        check_not_nearly_flat(unique)
    centre, coords = _transform(unique)
    perturbed = None
    if perturb and degenerate is not None and (len(rep) < len(pts) or degenerate(coords)):
        rng = np.random.default_rng(seed)
        jitter = rng.normal(scale=eps * float(pts.std()), size=pts.shape)
        perturbed = pts + jitter
        perturbed.setflags(write=False)
        log.info("perturbed the input by %g x sd (seed %d)", eps, seed)
        rep, inverse = _dedupe(perturbed)
        unique = perturbed[rep]
        centre, coords = _transform(unique)
    return Prepared(pts, rep, inverse, centre, coords, chosen, perturbed)


def prepare_given(points: Any) -> Prepared:
    """The pipeline for given cells (``from_tetrahedra``): validation, dedupe, centring."""
    pts = _own(points, as_points(points, min_points=4))
    rep, inverse = unique_rows(pts)
    unique = pts[rep]
    centre, coords = _transform(unique)
    return Prepared(pts, rep, inverse, centre, coords)

