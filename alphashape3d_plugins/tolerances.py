"""Every numeric tolerance of the core, in one documented frozen dataclass.

Each field says what it is relative to and where it is used. Change a value only with a
measurement (the comments beside the uses record the ones that were made).
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["Tolerances", "TOL"]


@dataclass(frozen=True)
class Tolerances:
    """The numeric tolerances of the core (read :data:`TOL`, the one instance).

    Attributes
    ----------
    extent_range : (float, float)
        Half-widths of the bounding box the float64 radius formulas handle (they multiply up
        to eight coordinates, which under- or overflows beyond; measured: 1e-35 .. 1e35 work).
        Used by :mod:`~alphashape3d_plugins.preprocess`.
    flat : float
        A cell is flat when ``|det| <= flat * |u||v||w|`` (edge vectors at vertex 0): no
        circumsphere in float64. :mod:`~alphashape3d_plugins.delaunay`, scipy backend.
    orient_trust : float
        A cell is oriented by its determinant's sign only when ``|det| > orient_trust *
        |u||v||w|``; below, by its neighbours (``delaunay.orient_cells``). qhull's folds
        reach 2e-12 (measured: grids 4^3..6^3 jittered by 0..1e-10, rotated or not).
    ill_conditioned : float
        Cells and triangles whose shape quality (``|det| / |u||v||w|``, ``|u x v| / |u||v|``)
        is below this get their radius again in extended precision. scipy backend.
    tie_break_eps : (float, float)
        Strengths of the metric tie-break the scipy backend tries when qhull returns flat cells
        (relative to the squared extent of the cloud).
    qhull_resolution : float
        Relative resolution of float64 qhull: the scipy backend refuses a cloud whose
        median nearest-neighbour spacing is below this times its extent (decisions at
        that scale are rounding; see :func:`~alphashape3d_plugins.preprocess.check_scales`).
    coplanar : float
        scipy backend: points whose smallest over largest singular value (about the
        centroid) is below this are refused as flat to within rounding (qhull cannot
        triangulate them); exactly flat clouds are refused on every backend by an exact test.
    perturb_eps : float
        Default relative size of the ``perturb=True`` jitter (R's ``eps``).
    perturb_eps_max : float
        Largest accepted ``eps``: a jitter of more than this times the spread of the cloud
        is no longer a perturbation.
    """

    extent_range: tuple[float, float] = (1e-30, 1e30)
    flat: float = 1e-13
    orient_trust: float = 1e-9
    ill_conditioned: float = 1e-2
    tie_break_eps: tuple[float, float] = (1e-9, 1e-7)
    qhull_resolution: float = 1e-6
    coplanar: float = 1e-12
    perturb_eps: float = 1e-9
    perturb_eps_max: float = 1e-2


#: The tolerances in use.
TOL = Tolerances()
