"""Choosing alpha: from the point spacing, from the spectrum, or relative to the cloud.

Alpha is a radius in the units of the points (Edelsbrunner & Mücke 1994). This module holds
the heuristics the command line uses, as plain functions for Python users:

=============================  ==========================================================
:func:`median_spacing`         median nearest-neighbour distance of the distinct points
:func:`bbox_diagonal`          length of the bounding-box diagonal
:func:`alpha_from_spacing`     ``factor`` times the median spacing (the CLI's ``3x``)
:func:`alpha_from_diagonal`    ``percent`` % of the bounding-box diagonal (the CLI's ``1%``,
                               MeshLab's ``PercentageValue`` convention)
:func:`parse_alpha`            ``"0.3"``, ``"auto"``, ``"3x"``, ``"1%"`` -> :class:`AlphaRequest`
:func:`resolve_alpha`          an :class:`AlphaRequest` -> ``(alpha, how it was chosen)``
:func:`spectrum_range`         the alphas where the shape changes most
:func:`spectrum_curves`        volume, components, Betti numbers on a log grid of alphas
:func:`plateaus`               widest runs of a constant number of components
:func:`suggested_alphas`       optimal alpha for one component, all points on the shape, hull
:func:`voxel_downsample`       one point per voxel (uniform density before choosing alpha)
=============================  ==========================================================

``"auto"`` is :meth:`AlphaSpectrum.optimal_alpha` (CGAL's ``find_optimal_alpha``): the
smallest alpha whose solid has at most ``n_components`` components and every point on it.

References
----------
H. Edelsbrunner and E. P. Mücke, Three-dimensional alpha shapes, ACM Trans. Graph. 13(1),
1994, https://doi.org/10.1145/174462.156635.

T. Lafarge, B. Pateiro-López, A. Possolo and J. Dunkers, R implementation of a polyhedral
approximation to a 3D set of points using the alpha-shape, J. Stat. Softw. 56(4), 2014,
https://doi.org/10.18637/jss.v056.i04.

Examples
--------
>>> import numpy as np
>>> from alphashape3d_plugins import AlphaSpectrum
>>> from alphashape3d_plugins.choose import parse_alpha, resolve_alpha
>>> grid = np.stack(np.meshgrid(*[np.arange(5.0)] * 3), -1).reshape(-1, 3)
>>> resolve_alpha(parse_alpha("3x"), grid)[0]     # 3 x spacing 1
3.0
>>> spec = AlphaSpectrum(grid)
>>> alpha, how = resolve_alpha(parse_alpha("auto"), grid, spectrum=spec)
>>> spec.at(alpha).n_components
1
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.spatial import cKDTree

if TYPE_CHECKING:
    from .spectrum import AlphaSpectrum

__all__ = [
    "AlphaRequest", "parse_alpha", "parse_number", "resolve_alpha", "median_spacing",
    "bbox_diagonal", "alpha_from_spacing", "alpha_from_diagonal", "spectrum_range",
    "spectrum_curves", "plateaus", "suggested_alphas", "voxel_downsample",
]

_DECIMAL = re.compile(r"^[+]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?$")


def parse_number(text: str, what: str = "value") -> float:
    """A positive finite decimal number, strictly: no ``_``, ``inf``, ``nan``, hex or sign.

    Python's ``float()`` reads ``"1_0"`` as 10 and ``"inf"`` as infinity; a command line
    should refuse both.

    Raises
    ------
    ValueError
        Not a positive finite decimal number (the message names ``what``).

    Examples
    --------
    >>> parse_number("0.25"), parse_number("1e-3")
    (0.25, 0.001)
    """
    s = text.strip()
    if not _DECIMAL.match(s):
        raise ValueError(f"{what} must be a positive decimal number, got {text!r}")
    value = float(s)
    if not math.isfinite(value) or value <= 0:
        raise ValueError(f"{what} must be a positive finite number, got {text!r}")
    return value


@dataclass(frozen=True)
class AlphaRequest:
    """An alpha as a user wrote it, before it is resolved against the points.

    Attributes
    ----------
    kind : {"absolute", "auto", "spacing", "percent"}
        ``absolute``: ``value`` is the radius; ``auto``: the optimal alpha; ``spacing``:
        ``value`` times the median nearest-neighbour spacing; ``percent``: ``value`` percent of
        the bounding-box diagonal.
    value : float
        The number written (1.0 for ``auto``).
    text : str
        What was written.
    """

    kind: Literal["absolute", "auto", "spacing", "percent"]
    value: float
    text: str


def parse_alpha(text: str) -> AlphaRequest:
    """Read an alpha: ``0.3`` (a radius), ``auto``, ``3x`` (spacings) or ``1%`` (diagonal).

    Raises
    ------
    ValueError
        Anything else, zero, negative or non-finite values, underscores (``1_0``).

    Examples
    --------
    >>> parse_alpha("3x")
    AlphaRequest(kind='spacing', value=3.0, text='3x')
    >>> parse_alpha("1.5%").kind, parse_alpha("AUTO").kind, parse_alpha("0.3").value
    ('percent', 'auto', 0.3)
    """
    s = text.strip()
    if s.lower() == "auto":
        return AlphaRequest("auto", 1.0, s)
    expect = ("alpha must be a positive number (a radius), 'auto', a multiple of the point "
              f"spacing ('3x') or a percentage of the bounding-box diagonal ('1%'), got {text!r}")
    try:
        if s[:-1] != s[:-1].rstrip():  # "3 x": a typo, not three spacings
            raise ValueError(s)
        if s.lower().endswith("x"):
            return AlphaRequest("spacing", parse_number(s[:-1]), s)
        if s.endswith("%"):
            return AlphaRequest("percent", parse_number(s[:-1]), s)
        return AlphaRequest("absolute", parse_number(s), s)
    except ValueError:
        raise ValueError(expect) from None


def _distinct(points: ArrayLike) -> NDArray[np.float64]:
    p = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    if not np.isfinite(p).all():
        raise ValueError("points must be finite to measure their spacing")
    return np.unique(p, axis=0)


def median_spacing(points: ArrayLike) -> float:
    """Median distance from each distinct point to its nearest neighbour.

    Parameters
    ----------
    points : array_like, shape (n, 3)

    Returns
    -------
    float
        The median spacing (duplicates are merged first, so it is > 0 for 2+ distinct points).

    Raises
    ------
    ValueError
        Fewer than 2 distinct points, or non-finite coordinates.
    """
    u = _distinct(points)
    if len(u) < 2:
        raise ValueError(f"the spacing needs at least 2 distinct points, got {len(u)}")
    d = cKDTree(u).query(u, k=2)[0][:, 1]
    return float(np.median(d))


def bbox_diagonal(points: ArrayLike) -> float:
    """Length of the diagonal of the axis-aligned bounding box of ``points``."""
    p = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    if not len(p) or not np.isfinite(p).all():
        raise ValueError("the bounding box needs finite points")
    return float(np.linalg.norm(p.max(axis=0) - p.min(axis=0)))


def alpha_from_spacing(points: ArrayLike, factor: float) -> float:
    """``factor`` times :func:`median_spacing` (the CLI's ``--alpha 3x``).

    A few spacings is where the useful range usually starts: below half a spacing most points
    are isolated.
    """
    return float(factor) * median_spacing(points)


def alpha_from_diagonal(points: ArrayLike, percent: float) -> float:
    """``percent`` % of the bounding-box diagonal (the CLI's ``--alpha 1%``).

    MeshLab states its alpha as a percentage of the diagonal (``PercentageValue``); this is
    that convention, converted to our radius.
    """
    return float(percent) / 100.0 * bbox_diagonal(points)


def resolve_alpha(request: AlphaRequest, points: ArrayLike, *,
                  spectrum: AlphaSpectrum | None = None, n_components: int = 1
                  ) -> tuple[float, str]:
    """The radius a request stands for, and a sentence saying how it was chosen.

    Parameters
    ----------
    request : AlphaRequest
    points : array_like, shape (n, 3)
        The points the shape is built from (relative alphas are measured on them).
    spectrum : AlphaSpectrum, optional
        Needed for ``auto``.
    n_components : int
        Components allowed for ``auto``.

    Raises
    ------
    ValueError
        ``auto`` without a spectrum; a resolved alpha that is not positive and finite.
    """
    if request.kind == "absolute":
        return request.value, "given"
    if request.kind == "auto":
        if spectrum is None:
            raise ValueError("alpha 'auto' needs the spectrum")
        value = float(spectrum.optimal_alpha(n_components))
        return value, (f"auto: smallest alpha with at most {n_components} component(s) and "
                       "every point on the solid")
    if request.kind == "spacing":
        spacing = median_spacing(points)
        value, how = request.value * spacing, (f"{request.text}: {request.value:g} x the "
                                               f"median neighbour spacing {spacing:.6g}")
    else:
        diag = bbox_diagonal(points)
        value, how = request.value / 100.0 * diag, (f"{request.text}: {request.value:g} % of "
                                                    f"the bounding-box diagonal {diag:.6g}")
    if not math.isfinite(value) or value <= 0:
        raise ValueError(f"alpha {request.text} gives {value:g} on these points; it must be a "
                         "positive radius")
    return value, how


# ---------------------------------------------------------------------------- spectrum
def spectrum_range(spectrum: AlphaSpectrum) -> tuple[float, float]:
    """The alphas where the shape changes most.

    From where 1 % of the Delaunay edges are in the complex to 1.5 times the alpha at which
    the shape holds 99 % of the hull's volume.

    Returns
    -------
    (low, high) : tuple of float
    """
    edges = np.asarray(spectrum.edges.low)
    edges = edges[np.isfinite(edges) & (edges > 0)]
    rho = np.asarray(spectrum.tetrahedra.rho)
    vol = np.asarray(spectrum.tetra_volumes)
    order = np.argsort(rho)
    cum = np.cumsum(vol[order])
    at = min(int(np.searchsorted(cum, 0.99 * cum[-1])), len(order) - 1)
    hi = float(rho[order[at]]) * 1.5
    lo = float(np.quantile(edges, 0.01)) if len(edges) else hi / 1000
    return min(lo, hi / 10), hi


def spectrum_curves(spectrum: AlphaSpectrum, *, samples: int = 200,
                    alphas: ArrayLike | None = None) -> dict[str, NDArray[Any]]:
    """Volume, number of components and Betti numbers on a log-spaced alpha grid.

    The grid spans :func:`spectrum_range` with ``samples`` alphas, plus the given ``alphas``.

    Returns
    -------
    dict
        ``alpha`` (k,) float64, ``volume`` (k,) float64, ``n_components`` (k,) int64,
        ``betti`` (k, 3) int64.
    """
    lo, hi = spectrum_range(spectrum)
    grid = np.geomspace(lo, hi, int(samples))
    if alphas is not None:
        grid = np.union1d(grid, np.asarray(alphas, dtype=np.float64))
    return {"alpha": grid, "volume": spectrum.volume(grid),
            "n_components": spectrum.n_components(grid), "betti": spectrum.betti(grid)}


def plateaus(curves: dict[str, NDArray[Any]], *, min_ratio: float = 2.0,
             count: int = 2) -> list[dict[str, Any]]:
    """Runs of a constant number of components (>= 1), widest in log alpha first.

    A run must span at least a factor ``min_ratio`` in alpha; the last, unbounded run (the
    hull's single component) is left out. An alpha in the middle of the widest run (on a log
    scale, ``sqrt(from * to)``) is robust: a small change does not change the topology.

    Parameters
    ----------
    curves : dict
        ``alpha`` (sorted) and ``n_components`` arrays, as :func:`spectrum_curves` returns.
    min_ratio : float
    count : int
        At most this many runs.

    Returns
    -------
    list of dict
        ``n_components``, ``from``, ``to``, ``log_width`` per run.
    """
    a, n = np.asarray(curves["alpha"]), np.asarray(curves["n_components"])
    if len(a) < 2:
        return []
    change = np.flatnonzero(np.diff(n) != 0) + 1
    starts, ends = np.r_[0, change], np.r_[change, len(n)] - 1
    runs = [{"n_components": int(n[s]), "from": float(a[s]), "to": float(a[e]),
             "log_width": float(np.log(a[e] / a[s]))}
            for s, e in zip(starts[:-1], ends[:-1], strict=True)
            if n[s] >= 1 and a[e] >= min_ratio * a[s]]
    return sorted(runs, key=lambda r: -r["log_width"])[:count]


def suggested_alphas(spectrum: AlphaSpectrum) -> dict[str, float]:
    """The alphas worth looking at first.

    Returns
    -------
    dict
        ``optimal_1_component``: :meth:`AlphaSpectrum.optimal_alpha` (1);
        ``all_points_on_shape``: :meth:`AlphaSpectrum.alpha_enclosing_all`;
        ``convex_hull``: above this alpha the shape is the convex hull.
    """
    return {
        "optimal_1_component": float(spectrum.optimal_alpha(1)),
        "all_points_on_shape": float(spectrum.alpha_enclosing_all()),
        "convex_hull": float(np.max(spectrum.tetrahedra.rho)),
    }


def voxel_downsample(points: ArrayLike, size: float) -> NDArray[np.int64]:
    """Rows of ``points`` that keep one point per cube of side ``size``.

    The kept point of a voxel is its first in input order (an input point, not an average,
    so coordinates stay bit-exact). Voxels are anchored at the minimum corner of the cloud.

    Parameters
    ----------
    points : array_like, shape (n, 3)
    size : float
        Voxel side, > 0, in the units of the points.

    Returns
    -------
    ndarray of int64, shape (m,)
        Sorted row indices of the kept points.

    Examples
    --------
    >>> import numpy as np
    >>> voxel_downsample(np.array([[0, 0, 0], [0.1, 0, 0], [1.5, 0, 0.]]), 1.0)
    array([0, 2])
    """
    p = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    size = float(size)
    if not math.isfinite(size) or size <= 0:
        raise ValueError(f"voxel size must be a positive finite number, got {size}")
    if not len(p):
        return np.empty(0, dtype=np.int64)
    if not np.isfinite(p).all():
        raise ValueError("points must be finite to downsample them")
    cells = np.floor((p - p.min(axis=0)) / size)
    if cells.max() >= 2.0**62:
        raise ValueError(f"voxel size {size:g} is too small for the extent of the points")
    _, first = np.unique(cells.astype(np.int64), axis=0, return_index=True)
    return np.sort(first).astype(np.int64)
