"""The R package alphashape3d, function for function, for porting R scripts literally.

An R call ports by changing syntax only (``TRUE`` -> ``True``, ``c(...)`` -> ``[...]``,
``$`` -> ``.``, ``pi`` -> ``np.pi``): same function names, argument names, argument order,
defaults and meanings as R alphashape3d 1.3.2, and R's numbers. Everything here speaks R:

- ``indexAlpha`` counts from **1** (``indexAlpha=1`` is ``as3d.alpha[0]``), or is ``"all"``
  / ``"ALL"``; several indices (a list or a ``range``) give a list of results, as in R;
  a bool or a float is refused, not rounded;
- the tables ``as3d.tetra``, ``.triang``, ``.edge``, ``.vertex`` are R's matrices, point
  indices **1-based** (R's numbers: ``as3d.x[as3d.triang[:, :3].astype(int) - 1]`` gives the
  coordinates), their column names in ``as3d.columns``;
- component labels are R's: 1 = the component with most points, -1 an isolated point.

The Pythonic API (:class:`~alphashape3d_plugins.AlphaSpectrum`, 0-based) is what this module
calls; use it for new code. Table row order may differ from R's (match rows by their sorted
vertex tuples), and degenerate input is handled exactly where R needs ``pert=TRUE``.

The functions (R's signature, then ours):

- ``ashape3d(x, alpha, pert = FALSE, eps = 1e-09)``: :func:`ashape3d` (also
  ``ashape3d(as3d, alpha)``, reusing the triangulation);
- ``components_ashape3d(as3d, indexAlpha = 1)``: :func:`components_ashape3d`;
- ``volume_ashape3d(as3d, byComponents = FALSE, indexAlpha = 1)``: :func:`volume_ashape3d`;
- ``inashape3d(as3d, indexAlpha = 1, points)``: :func:`inashape3d`;
- ``surfaceNormals(x, indexAlpha = 1, display = FALSE, col = 3, scale = 1, ...)``:
  :func:`surfaceNormals`;
- ``plot(x, clear = TRUE, col = c(2, 2, 2), byComponents = FALSE, indexAlpha = 1, ...)``:
  :func:`plot` (matplotlib);
- ``rtorus(n, r, R, ct = c(0, 0, 0), rotx = NULL)``: :func:`rtorus`;
- the paper's OFF export: :func:`write_off`.

References
----------
Lafarge, T., Pateiro-López, B., Possolo, A., Dunkers, J. (2014). R implementation of a
polyhedral approximation to a 3D set of points using the alpha-shape. *Journal of Statistical
Software* 56(4). https://doi.org/10.18637/jss.v056.i04
"""

from __future__ import annotations

import math
import numbers
import os
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._validate import as_points, check_alphas
from .shape import AlphaShape
from .spectrum import AlphaSpectrum
from .tables import INTERIOR, R_CODES
from .util.optional import require

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = [
    "Ashape3d", "Normals", "ashape3d", "components_ashape3d", "volume_ashape3d",
    "inashape3d", "surfaceNormals", "plot", "rtorus", "write_off", "COLUMNS", "R_PALETTE",
]

#: R's column names of every table, before the ``fc:<alpha>`` columns.
COLUMNS = {
    "tetra": ["v1", "v2", "v3", "v4", "rhoT"],
    "triang": ["tr1", "tr2", "tr3", "on.ch", "attached", "rhoT", "muT", "MuT"],
    "edge": ["ed1", "ed2", "on.ch", "attached", "rhoT", "muT", "MuT"],
    "vertex": ["v1", "on.ch", "muT", "MuT"],
}

#: R's default palette (R >= 4.0), for colours given as numbers as in R (``col = 4``: blue).
R_PALETTE = ["black", "#DF536B", "#61D04F", "#2297E6", "#28E2E5", "#CD0BBC", "#F5C710",
             "gray"]

IndexAlpha = int | Sequence[int] | range | Literal["all", "ALL"]


@dataclass(eq=False)
class Ashape3d:
    """R's ``ashape3d`` object: the tables as float64 matrices in R's column order.

    Attributes
    ----------
    tetra, triang, edge, vertex : ndarray of float64, 2-D
        R's matrices, point indices 1-based as in R; ``fc:<alpha>`` columns hold R's codes
        (tetrahedra 1 in / 0 out; triangles and edges 0 exterior, 1 interior, 2 regular,
        3 singular; vertices 1 interior, 2 regular, 3 singular).
    x : ndarray of float64, shape (n, 3)
        The input points (every row, duplicates included).
    alpha : ndarray of float64
        The alphas of the ``fc`` columns, in order (``indexAlpha=k`` is ``alpha[k - 1]``).
    xpert : ndarray of float64, shape (n, 3), or None
        The perturbed points when ``pert=True`` had to perturb, else None.
    columns : dict of list of str
        Column names of each table (R's ``colnames``).
    spectrum : AlphaSpectrum
        The underlying spectrum (use it for anything beyond R's API).
    """

    tetra: NDArray[np.float64]
    triang: NDArray[np.float64]
    edge: NDArray[np.float64]
    vertex: NDArray[np.float64]
    x: NDArray[np.float64]
    alpha: NDArray[np.float64]
    xpert: NDArray[np.float64] | None
    spectrum: AlphaSpectrum
    columns: dict[str, list[str]] = field(default_factory=dict)

    def shape(self, indexAlpha: int = 1) -> AlphaShape:  # noqa: N803 (R's name)
        """The :class:`AlphaShape` at ``alpha[indexAlpha - 1]`` (1-based, as in R)."""
        (i,), _ = _indices(self, indexAlpha, many_ok=False)
        return self.spectrum.at(float(self.alpha[i]))

    def column(self, table: str, name: str) -> NDArray[np.float64]:
        """One column by its R name, e.g. ``as3d.column("triang", "fc:0.3")``."""
        cols = self.columns[table]
        if name not in cols:
            raise ValueError(f"{table} has no column {name!r}; its columns: {cols}")
        return getattr(self, table)[:, cols.index(name)]


@dataclass(eq=False)
class Normals:
    """R's ``"normals"`` object (``surfaceNormals``): one row per regular triangle.

    Attributes
    ----------
    normals : ndarray of float64, shape (m, 3)
        Outward normal of each regular triangle, length = the triangle's area.
    centers : ndarray of float64, shape (m, 3)
        The triangles' centroids.
    figure : matplotlib Figure or None
        The picture, when ``display=True``.
    """

    normals: NDArray[np.float64]
    centers: NDArray[np.float64]
    figure: Any = None


# ----------------------------------------------------------------------------- arguments
def _is_int(v: Any) -> bool:
    return isinstance(v, numbers.Integral) and not isinstance(v, (bool, np.bool_))


def _indices(as3d: Ashape3d, indexAlpha: Any, *, many_ok: bool = True,  # noqa: N803
             ) -> tuple[list[int], bool]:
    """R's ``indexAlpha`` (1-based, or "all") -> 0-based rows of ``as3d.alpha`` and whether R
    returns a list (more than one index)."""
    if not isinstance(as3d, Ashape3d):
        raise ValueError(f"expected an Ashape3d (the result of ashape3d), got "
                         f"{type(as3d).__name__}")
    n = len(as3d.alpha)
    if isinstance(indexAlpha, str):
        if indexAlpha not in ("all", "ALL"):
            raise ValueError(f"indexAlpha must be an integer from 1 to {n}, a list of them, "
                             f"or 'all'; got {indexAlpha!r}")
        raw: list[Any] = list(range(1, n + 1))
    elif isinstance(indexAlpha, (list, tuple, range, np.ndarray)):
        raw = list(np.asarray(indexAlpha, dtype=object).ravel())
        if not raw:
            raise ValueError("indexAlpha is empty")
    else:
        raw = [indexAlpha]
    for v in raw:
        if not _is_int(v):
            hint = (" (a bool is not an index: byComponents comes before indexAlpha, as in R)"
                    if isinstance(v, (bool, np.bool_)) else "")
            raise ValueError(f"indexAlpha must be an integer from 1 to {n} (1-based, as in "
                             f"R), a list of them, or 'all'; got {v!r}{hint}")
    bad = [int(v) for v in raw if not 1 <= int(v) <= n]
    if bad:
        worst = max(bad) if max(bad) > n else min(bad)
        raise ValueError(f"indexAlpha out of bound : valid range = 1:{n}, problematic value "
                         f"= {worst}")
    if len(raw) > 1 and not many_ok:
        raise ValueError(f"indexAlpha must be a single index here, got {indexAlpha!r}")
    return [int(v) - 1 for v in raw], len(raw) > 1


def _flag(name: str, value: Any) -> bool:
    if not isinstance(value, (bool, np.bool_)):
        raise ValueError(f"{name} must be True or False, got {value!r}")
    return bool(value)


# ----------------------------------------------------------------------------- ashape3d
def _fc_names(alphas: NDArray[np.float64]) -> list[str]:
    """R's ``paste("fc:", alpha)`` (15 significant digits); alphas that print alike there
    get their shortest round-trip form, so that no two columns share a name."""
    names = [f"fc:{a:.15g}" for a in alphas.tolist()]
    seen: dict[str, int] = {}
    for name in names:
        seen[name] = seen.get(name, 0) + 1
    return [f"fc:{a!r}" if seen[n] > 1 else n for n, a in zip(names, alphas.tolist(),
                                                                  strict=True)]


def _tables(spec: AlphaSpectrum, alphas: NDArray[np.float64]) -> dict[str, NDArray[np.float64]]:
    t, f, e, v = spec.tetrahedra, spec.triangles, spec.edges, spec.vertices
    base: dict[str, list[NDArray[Any]]] = {
        "tetra": [np.sort(t.vertices, axis=1) + 1, t.rho[:, None]],
        "triang": [f.vertices + 1, f.on_hull[:, None], f.attached[:, None], f.rho[:, None],
                   f.mu[:, None], f.Mu[:, None]],
        "edge": [e.vertices + 1, e.on_hull[:, None], e.attached[:, None], e.rho[:, None],
                 e.mu[:, None], e.Mu[:, None]],
        "vertex": [np.arange(1, spec.n_points + 1)[:, None], v.on_hull[:, None],
                   v.mu[:, None], v.Mu[:, None]],
    }
    for a in alphas:
        s = spec.at(float(a))
        base["tetra"].append((s.tetrahedra.state == INTERIOR)[:, None])
        base["triang"].append(R_CODES[s.triangles.state][:, None])
        base["edge"].append(R_CODES[s.edges.state][:, None])
        base["vertex"].append(R_CODES[s.vertices.state][:, None])
    return {k: np.hstack([np.asarray(c, dtype=np.float64) for c in cols])
            for k, cols in base.items()}


def ashape3d(x: Any, alpha: ArrayLike, pert: bool = False, eps: float = 1e-9, *,
             seed: int = 0, backend: str = "auto") -> Ashape3d:
    """R's ``ashape3d(x, alpha, pert = FALSE, eps = 1e-09)``: the alpha shapes of a point
    cloud for every alpha in ``alpha``.

    Parameters
    ----------
    x : array_like, shape (n, 3), or Ashape3d
        Points; or a previous result, whose triangulation is reused (its alphas are kept and
        the new ones appended; alphas already there are skipped with a warning, as in R).
    alpha : float or sequence of float
        Radii (> 0). Alphas that R would name alike (``0.3`` and ``0.1 + 0.2``) get distinct
        column names.
    pert : bool
        As R: perturb the points (seeded by ``seed``) when they are not in general position.
        Without it, degenerate input is handled exactly (R would stop with an error).
    eps : float
        Relative size of the perturbation.
    seed, backend : keyword-only
        Not in R: the perturbation's seed and the triangulation backend.

    Returns
    -------
    Ashape3d

    Examples
    --------
    >>> from alphashape3d_plugins.rcompat import ashape3d, rtorus
    >>> x = rtorus(1000, 0.5, 2.0, seed=1)
    >>> as3d = ashape3d(x, alpha=[0.3, 0.5])
    >>> as3d.columns["triang"][-2:]
    ['fc:0.3', 'fc:0.5']
    >>> int(as3d.triang[:, :3].min())       # point indices count from 1, as in R
    1
    """
    alphas = check_alphas(alpha)
    uniq, first = np.unique(alphas, return_index=True)
    if len(uniq) < len(alphas):
        warnings.warn("repeated values of alpha were computed once", stacklevel=2)
        alphas = alphas[np.sort(first)]
    _flag("pert", pert)
    if isinstance(x, Ashape3d):
        spec, xpert = x.spectrum, x.xpert
        old = set(x.alpha.tolist())
        if any(a in old for a in alphas.tolist()):
            warnings.warn("Some values of alpha have already been computed", stacklevel=2)
        alphas = np.r_[x.alpha, [a for a in alphas.tolist() if a not in old]]
    else:
        pts = as_points(x)
        spec = AlphaSpectrum(pts, backend=backend, perturb=pert, seed=seed,  # type: ignore[arg-type]
                             eps=eps)
        xpert = spec.points_perturbed
    tables = _tables(spec, alphas)
    fc = _fc_names(alphas)
    columns = {k: COLUMNS[k] + fc for k in COLUMNS}
    return Ashape3d(tables["tetra"], tables["triang"], tables["edge"], tables["vertex"],
                    spec.points, alphas.copy(), xpert, spec, columns)


# ----------------------------------------------------------------------------- measures
def _per_alpha(as3d: Ashape3d, indexAlpha: Any, fn: Any) -> Any:  # noqa: N803
    idx, many = _indices(as3d, indexAlpha)
    out = [fn(as3d.spectrum.at(float(as3d.alpha[i]))) for i in idx]
    return out if many else out[0]


def _r_labels(shape: AlphaShape) -> NDArray[np.int64]:
    labels = np.asarray(shape.components, dtype=np.int64)
    return np.where(labels >= 0, labels + 1, -1)


def components_ashape3d(as3d: Ashape3d, indexAlpha: IndexAlpha = 1) -> Any:  # noqa: N803
    """R's ``components_ashape3d(as3d, indexAlpha = 1)``: the component label of every point.

    Returns
    -------
    ndarray of int64, shape (n,), or a list of them (several ``indexAlpha``)
        R's labels: 1 = the component with most points, 2 the next, ...; -1 an isolated
        point.

    Examples
    --------
    >>> from alphashape3d_plugins.rcompat import ashape3d, components_ashape3d, rtorus
    >>> as3d = ashape3d(rtorus(800, 0.5, 2.0, seed=1), alpha=[0.5, 5.0])
    >>> [sorted(set(c.tolist())) for c in components_ashape3d(as3d, indexAlpha="all")]
    [[1], [1]]
    """
    return _per_alpha(as3d, indexAlpha, _r_labels)


def volume_ashape3d(as3d: Ashape3d, byComponents: bool = False,  # noqa: N803
                    indexAlpha: IndexAlpha = 1) -> Any:  # noqa: N803
    """R's ``volume_ashape3d(as3d, byComponents = FALSE, indexAlpha = 1)``.

    Returns
    -------
    float, ndarray of float64 or list
        One ``indexAlpha``: the volume, or (``byComponents=True``) the volume of each
        component in R's label order (entry 0 is component 1). Several: a vector of
        volumes, or a list of those per-component vectors (as R).

    Raises
    ------
    ValueError
        ``byComponents`` not a bool (``volume_ashape3d(a, 1.5)``), ``indexAlpha`` not a
        1-based integer index, a list of them or "all".

    Examples
    --------
    >>> from alphashape3d_plugins.rcompat import ashape3d, rtorus, volume_ashape3d
    >>> as3d = ashape3d(rtorus(800, 0.5, 2.0, seed=1), alpha=[0.5, 5.0])
    >>> round(volume_ashape3d(as3d, indexAlpha=2), 3) > round(volume_ashape3d(as3d), 3)
    True
    >>> volume_ashape3d(as3d, True).shape        # positional as in R: byComponents
    (1,)
    """
    by = _flag("byComponents", byComponents)
    idx, many = _indices(as3d, indexAlpha)
    shapes = [as3d.spectrum.at(float(as3d.alpha[i])) for i in idx]
    if by:
        out = [np.asarray(s.volume_by_component(), dtype=np.float64) for s in shapes]
        return out if many else out[0]
    vols = np.array([float(s.volume) for s in shapes])
    return vols if many else float(vols[0])


def inashape3d(as3d: Ashape3d, indexAlpha: IndexAlpha = 1,  # noqa: N803
               points: ArrayLike | None = None) -> Any:
    """R's ``inashape3d(as3d, indexAlpha = 1, points)``: True for each point inside the shape.

    Parameters
    ----------
    points : array_like, shape (m, 3) or (3,)
        Query points (one point may be given as a vector of 3, as R's
        ``c(-2.5, 2.5, 0)``). Points on the boundary are inside.

    Returns
    -------
    ndarray of bool, shape (m,), or a list of them (several ``indexAlpha``)

    Examples
    --------
    >>> from alphashape3d_plugins.rcompat import ashape3d, inashape3d, rtorus
    >>> as3d = ashape3d(rtorus(2000, 0.5, 2.0, seed=1), alpha=[0.3, 0.5])
    >>> [bool(v[0]) for v in inashape3d(as3d, indexAlpha="all", points=[2.0, 0, 0])]
    [True, True]
    >>> bool(inashape3d(as3d, 1, [0.0, 0.0, 0.0])[0])     # the hole of the torus
    False
    """
    if points is None:
        raise ValueError("inashape3d needs points (R's order: as3d, indexAlpha, points)")
    if isinstance(indexAlpha, np.ndarray) and indexAlpha.dtype.kind == "f":
        raise ValueError("indexAlpha got an array of coordinates: R's order is inashape3d("
                         "as3d, indexAlpha, points); pass points=... by name")
    q = np.asarray(points)
    if q.ndim == 1 and q.shape[0] == 3:
        q = q[None, :]
    return _per_alpha(as3d, indexAlpha, lambda s: np.asarray(s.contains(q)))


def surfaceNormals(x: Ashape3d, indexAlpha: IndexAlpha = 1, display: bool = False,  # noqa: N802,N803
                   col: Any = 3, scale: float = 1, **kwargs: Any) -> Any:
    """R's ``surfaceNormals(x, indexAlpha = 1, display = FALSE, col = 3, scale = 1, ...)``.

    The outward normals of the regular triangles (the boundary of the solid), length = the
    triangle's area, in ``x.triang`` row order, and the triangles' centres.

    Parameters
    ----------
    display : bool
        Draw the shape and its normals (matplotlib, R draws with rgl); the figure is on the
        result's ``.figure``; ``file=`` (keyword) saves it as a picture.
    col : int or str
        Colour of the normals: an R palette number or a matplotlib colour.
    scale : float
        Length factor of the drawn normals (display only).
    **kwargs
        ``file`` (path of a picture), other keywords go to the normals' line collection.

    Returns
    -------
    Normals, or a list of them (several ``indexAlpha``)

    Examples
    --------
    >>> from alphashape3d_plugins.rcompat import ashape3d, rtorus, surfaceNormals
    >>> as3d = ashape3d(rtorus(1000, 0.5, 1, seed=0), alpha=0.25)
    >>> normv = surfaceNormals(as3d, indexAlpha=1)
    >>> normv.normals.shape == normv.centers.shape
    True
    """
    show = _flag("display", display)
    if not (isinstance(scale, numbers.Real) and math.isfinite(scale)):
        raise ValueError(f"scale must be a finite number, got {scale!r}")
    file = kwargs.pop("file", None)
    idx, many = _indices(x, indexAlpha)
    out = []
    for i in idx:
        shape = x.spectrum.at(float(x.alpha[i]))
        normals, centers = shape.surface_normals()
        res = Normals(np.asarray(normals), np.asarray(centers))
        if show:
            fig = _draw(x, i, col=(2, 2, 2), by_components=False, transparency=1.0,
                        walpha=False, parts=(True, True, True), material={})
            seg = np.stack([res.centers, res.centers + scale * res.normals], axis=1)
            from mpl_toolkits.mplot3d.art3d import Line3DCollection

            fig.axes[0].add_collection3d(Line3DCollection(seg, colors=_colour(col),
                                                          linewidths=0.8, **kwargs))
            res.figure = fig
            if file is not None:
                fig.savefig(_numbered(file, i, many), dpi=110)
        out.append(res)
    return out if many else out[0]


# ----------------------------------------------------------------------------- plot
def _colour(c: Any) -> Any:
    if _is_int(c):
        return R_PALETTE[(int(c) - 1) % len(R_PALETTE)]
    return c


def _numbered(file: Any, i: int, many: bool) -> str:
    path = os.fspath(file)
    if not many:
        return path
    stem, ext = os.path.splitext(path)
    return f"{stem}_{i + 1}{ext or '.png'}"


def _draw(as3d: Ashape3d, i: int, *, col: Any, by_components: bool, transparency: float,
          walpha: bool, parts: tuple[bool, bool, bool], material: dict[str, Any]) -> Figure:
    """One picture of ``as3d`` at ``alpha[i]`` as R's plot draws it: the triangles, edges and
    vertices of classes regular and singular (R's codes 2 and 3)."""
    require("matplotlib", extra="plot")
    # matplotlib is imported on use (an optional library): the core imports without it
    from matplotlib.figure import Figure
    from mpl_toolkits.mplot3d.art3d import Line3DCollection, Poly3DCollection

    shape = as3d.spectrum.at(float(as3d.alpha[i]))
    pts = as3d.x
    labels = _r_labels(shape)
    cmap = None
    if by_components:
        from matplotlib import colormaps

        k = max(int(labels.max()), 1)
        cmap = colormaps["hsv"](np.linspace(0, 1, k, endpoint=False))

    def colours(vertex_rows: NDArray[np.int64], default: Any) -> Any:
        if cmap is None:
            return _colour(default)
        lab = labels[vertex_rows]
        return np.where((lab > 0)[:, None], cmap[np.maximum(lab, 1) - 1],
                        np.array([[0.0, 0.0, 0.0, 1.0]]))

    fig = Figure(figsize=(6, 5))
    ax = fig.add_subplot(projection="3d")
    boundary = (2.0, 3.0)
    tri = np.isin(as3d.triang[:, 8 + i], boundary)
    edg = np.isin(as3d.edge[:, 7 + i], boundary)
    ver = np.isin(as3d.vertex[:, 4 + i], boundary)
    if parts[0] and tri.any():
        t = as3d.triang[tri, :3].astype(np.int64) - 1
        ax.add_collection3d(Poly3DCollection(pts[t], facecolors=colours(t[:, 0], col[0]),
                                             edgecolors="none", alpha=transparency,
                                             **material))
    if parts[1] and edg.any():
        e = as3d.edge[edg, :2].astype(np.int64) - 1
        ax.add_collection3d(Line3DCollection(pts[e], colors=colours(e[:, 0], col[1]),
                                             linewidths=0.3, alpha=transparency))
    if parts[2] and ver.any():
        v = as3d.vertex[ver, 0].astype(np.int64) - 1
        ax.scatter(*pts[v].T, s=1, c=colours(v, col[2]), alpha=transparency)
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    centre, half = (lo + hi) / 2, float((hi - lo).max()) / 2 or 1.0
    ax.set_xlim(centre[0] - half, centre[0] + half)
    ax.set_ylim(centre[1] - half, centre[1] + half)
    ax.set_zlim(centre[2] - half, centre[2] + half)
    ax.set_box_aspect((1, 1, 1))
    ax.set_axis_off()
    if walpha:
        fig.suptitle(f"alpha = {as3d.alpha[i]:.15g}")
    return fig


def plot(x: Ashape3d, clear: bool = True, col: Any = (2, 2, 2),
         byComponents: bool = False, indexAlpha: IndexAlpha = 1,  # noqa: N803
         transparency: float = 1, walpha: bool = False, triangles: bool = True,
         edges: bool = True, vertices: bool = True, **kwargs: Any) -> Any:
    """R's ``plot(x, clear = TRUE, col = c(2, 2, 2), byComponents = FALSE, indexAlpha = 1,
    transparency = 1, walpha = FALSE, triangles = TRUE, edges = TRUE, vertices = TRUE, ...)``
    for an :class:`Ashape3d`, drawn with matplotlib (R draws with rgl).

    Draws the triangles, edges and vertices of classes regular and singular, one figure per
    ``indexAlpha``; ``byComponents=True`` colours each component (isolated points black).
    ``col`` holds the colours of triangles, edges and vertices (R palette numbers, e.g.
    ``[4, 4, 4]`` blue, or matplotlib colours). ``clear`` is accepted for R's sake (every
    figure is new). Keyword ``file`` saves the picture(s) (``name_1.png``, ``name_2.png`` ...
    for several); other keywords go to the triangles (matplotlib material properties).

    Returns
    -------
    matplotlib.figure.Figure, or a list of them (several ``indexAlpha``)

    Examples
    --------
    >>> from alphashape3d_plugins.rcompat import ashape3d, plot, rtorus
    >>> as3d = ashape3d(rtorus(500, 0.5, 2.0, seed=1), alpha=[0.5, 1.0])
    >>> figs = plot(as3d, col=[4, 4, 4], indexAlpha="all", file="tori.png")
    >>> len(figs)
    2
    """
    _flag("clear", clear)
    by = _flag("byComponents", byComponents)
    parts = (_flag("triangles", triangles), _flag("edges", edges), _flag("vertices", vertices))
    walpha = _flag("walpha", walpha)
    if not (isinstance(transparency, numbers.Real) and 0 <= transparency <= 1):
        raise ValueError(f"transparency must be a number from 0 to 1, got {transparency!r}")
    cols = [col] * 3 if isinstance(col, (str, numbers.Integral)) else list(col)
    if len(cols) != 3:
        raise ValueError(f"col must give 3 colours (triangles, edges, vertices), got {col!r}")
    file = kwargs.pop("file", None)
    idx, many = _indices(x, indexAlpha)
    figs = []
    for i in idx:
        fig = _draw(x, i, col=cols, by_components=by, transparency=float(transparency),
                    walpha=walpha, parts=parts, material=kwargs)
        if file is not None:
            fig.savefig(_numbered(file, i, many), dpi=110)
        figs.append(fig)
    return figs if many else figs[0]


def write_off(as3d: Ashape3d, path: Any, indexAlpha: int = 1) -> None:  # noqa: N803
    """Write the shape at ``alpha[indexAlpha - 1]`` as OFF, as the paper's script does: every
    point of ``as3d.x`` and the triangles of classes regular and singular (R's codes 2 and 3),
    in ``as3d.triang`` row order.

    Raises
    ------
    ValueError
        ``path`` does not end in ``.off``.
    """
    from .io import write_mesh
    from .mesh import TriangleMesh

    if os.path.splitext(os.fspath(path))[1].lower() != ".off":
        raise ValueError(f"write_off writes OFF: name the file *.off, got {path!r}")
    (i,), _ = _indices(as3d, indexAlpha, many_ok=False)
    keep = np.isin(as3d.triang[:, 8 + i], (2.0, 3.0))
    faces = as3d.triang[keep, :3].astype(np.int64) - 1
    write_mesh(path, TriangleMesh(np.array(as3d.x), faces))


# ----------------------------------------------------------------------------- rtorus
def _finite(name: str, value: Any) -> float:
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise ValueError(f"rtorus: {name} must be a finite number, got {value!r}")
    v = float(value)
    if not math.isfinite(v):
        raise ValueError(f"rtorus: {name} must be finite, got {value!r}")
    return v


def rtorus(n: int, r: float, R: float, ct: ArrayLike = (0.0, 0.0, 0.0),  # noqa: N803
           rotx: float | None = None, *, seed: int | None = None) -> NDArray[np.float64]:
    """R's ``rtorus(n, r, R, ct = c(0, 0, 0), rotx = NULL)``: ``n`` points uniform in the
    solid torus of tube radius ``r`` and centre-circle radius ``R`` about the z axis, moved to
    ``ct`` and then, when ``rotx`` is given, rotated by ``rotx`` radians about the x axis (R's
    order: a centre off the x axis turns with the torus).

    Uniform in volume: the angle around the tube is accepted with probability proportional to
    the distance from the torus axis (rejection, vectorized). ``seed`` (keyword, not in R)
    makes the sample reproducible; R's own sample differs (another generator).

    Raises
    ------
    ValueError
        ``n`` not an integer >= 1; ``r``, ``R``, ``rotx`` or ``ct`` not finite numbers;
        not ``0 < r < R``; ``ct`` not 3 numbers.

    Examples
    --------
    >>> x = rtorus(2000, 0.5, 2.0, seed=0)
    >>> x.shape
    (2000, 3)
    """
    if not _is_int(n) or n < 1:
        if isinstance(n, numbers.Real) and not isinstance(n, (bool, np.bool_)) \
                and math.isfinite(n) and n >= 1 and float(n).is_integer():
            n = int(n)  # R's numbers are doubles: rtorus(2000.0, ...) is rtorus(2000, ...)
        else:
            raise ValueError(f"rtorus: n must be an integer >= 1, got {n!r}")
    r_, R_ = _finite("r", r), _finite("R", R)
    if not 0 < r_ < R_:
        raise ValueError(f"rtorus needs 0 < r < R (a ring torus), got r={r!r}, R={R!r}")
    try:
        centre = np.asarray(ct, dtype=np.float64).reshape(-1)
    except (TypeError, ValueError):
        raise ValueError(f"rtorus: ct must be 3 finite numbers, got {ct!r}") from None
    if centre.shape != (3,) or not np.isfinite(centre).all():
        raise ValueError(f"rtorus: ct must be 3 finite numbers, got {ct!r}")
    angle = None if rotx is None else _finite("rotx", rotx)
    n = int(n)
    rng = np.random.default_rng(seed)
    chunks, have = [], 0
    while have < n:  # acceptance >= (R - r) / (R + r) > 0: ends
        m = 2 * (n - have) + 16
        rho = r_ * np.sqrt(rng.random(m))
        theta = rng.random(m) * 2 * np.pi
        phi = rng.random(m) * 2 * np.pi
        dist = R_ + rho * np.cos(theta)
        keep = rng.random(m) * (R_ + r_) < dist
        pts = np.stack([dist * np.cos(phi), dist * np.sin(phi), rho * np.sin(theta)], axis=1)
        chunks.append(pts[keep])
        have += int(keep.sum())
    out = np.vstack(chunks)[:n] + centre
    if angle is not None:
        c, s = np.cos(angle), np.sin(angle)
        out = out @ np.array([[1, 0, 0], [0, c, -s], [0, s, c]]).T
    return out
