"""The family: :class:`AlphaSpectrum`, every simplex and its alpha interval, computed once."""

from __future__ import annotations

import logging
from functools import cached_property
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import measures
from ._validate import check_alpha, check_alphas, check_count
from .backends import Backend
from .backends.contract import FIELDS, SpectrumTables, index_dtype
from .backends.scipy import delaunay_scipy, spectrum_from_triangulation
from .delaunay import Triangulation, cell_neighbors, orient_cells
from .preprocess import Prepared, check_spans_3d, prepare, prepare_given
from .shape import AlphaShape
from .tables import EdgeTable, TetrahedronTable, TriangleTable, VertexTable
from .tolerances import TOL
from .util.progress import ProgressCallback, default_progress

__all__ = ["AlphaSpectrum"]

log = logging.getLogger(__name__)


def _degenerate(coords: NDArray[np.float64]) -> bool:
    """R's test for ``perturb=True``: does qhull need the tie-break on these unique points?"""
    return delaunay_scipy(coords).tie_break > 0


class AlphaSpectrum:
    """The Edelsbrunner–Mücke alpha spectrum of a 3D point cloud: every alpha at once.

    Triangulates once and gives every tetrahedron, triangle, edge and vertex of the Delaunay
    complex its alpha interval; :meth:`at` then classifies in one vectorized comparison.

    Parameters
    ----------
    points : array_like, shape (n, 3), or an open3d / trimesh / pymeshlab cloud or mesh
        Input coordinates (converted to float64). Exact duplicates are merged before
        triangulating; every per-point answer is reported for all ``n`` input points.
    backend : {"auto", "scipy", "cgal"}
        ``"cgal"``: the compiled kernel (exact predicates); ``"scipy"``: qhull with a
        deterministic tie-break for degenerate input; ``"auto"``: the kernel when built.
    perturb : bool
        R's behaviour: when the points are not in general position, jitter them (normal noise
        of ``eps`` times their standard deviation, seeded) and use the jittered points
        (:attr:`points_perturbed`). Default False: degenerate input is handled exactly.
    seed : int
        Seed of the perturbation.
    eps : float
        Relative size of the perturbation.
    memory_check : bool
        Before triangulating, compare the measured peak-memory model of the backend
        (:func:`alphashape3d_plugins.memory.estimate_peak_memory`) with the memory available
        and raise instead of swapping or being killed. False skips the check.
    progress : callable, "auto" or None
        ``progress(label, done, total)`` is called as each step starts (``done=0``) and ends
        (``done == total``): preparing the points, then the triangulation with every interval
        (:mod:`alphashape3d_plugins.util.progress`). ``"auto"``: a tqdm bar on a terminal when
        tqdm is installed. None (default): quiet.

    Attributes
    ----------
    points : ndarray of float64, shape (n, 3)
        The input, read-only (a copy: never the caller's array).
    tetrahedra, triangles, edges, vertices
        :class:`TetrahedronTable`, :class:`TriangleTable`, :class:`EdgeTable`,
        :class:`VertexTable`; indices are 0-based rows of ``points``, int32 while every count
        (points, cells, triangles, edges) is at most ``2**31 - 1``, else int64 (one dtype for
        every index column; docs/concepts.md, "Index dtypes").
    backend : str
        ``"scipy"`` or ``"cgal"``.

    Raises
    ------
    ValueError
        Bad shape, fewer than 4 points (or 4 unique ones), NaN or inf, all points coplanar
        or collinear, an unknown backend; or (``InsufficientMemoryError``, also a
        ``MemoryError``) a cloud whose spectrum would not fit in the available memory.

    References
    ----------
    H. Edelsbrunner and E. P. Mücke, Three-dimensional alpha shapes, ACM Trans. Graph. 13(1),
    1994, https://doi.org/10.1145/174462.156635. T. Lafarge, B. Pateiro-López, A. Possolo and
    J. Dunkers, R implementation of a polyhedral approximation to a 3D set of points using the
    alpha-shape, J. Stat. Softw. 56(4), 2014, https://doi.org/10.18637/jss.v056.i04.

    Examples
    --------
    >>> import numpy as np
    >>> from alphashape3d_plugins import AlphaSpectrum
    >>> grid = np.stack(np.meshgrid(*[np.arange(4.0)] * 3), -1).reshape(-1, 3)
    >>> spec = AlphaSpectrum(grid, backend="scipy")
    >>> len(spec.tetrahedra)
    162
    >>> float(spec.at(0.9).volume), float(spec.at(0.8).volume)
    (27.0, 0.0)
    """

    def __init__(self, points: Any, *, backend: Backend = "auto", perturb: bool = False,
                 seed: int = 0, eps: float = TOL.perturb_eps, memory_check: bool = True,
                 progress: ProgressCallback | Literal["auto"] | None = None) -> None:
        report = default_progress() if progress == "auto" else progress
        if report is not None:
            report("prepare points", 0, 1)
        prep = prepare(points, backend=backend, memory_check=memory_check, perturb=perturb,
                       seed=seed, eps=eps, degenerate=_degenerate)
        if report is not None:
            report("prepare points", 1, 1)
        #: Per-point "normals" / "colors" (n, 3) carried over from an open3d, trimesh or
        #: pymeshlab input object (empty for plain arrays); meshes pass them on.
        self.point_attributes: dict[str, NDArray[np.float64]] = {}
        # Upward on purpose (listed in tests/test_layers.py): convert/hosts.py alone decides
        # which host an object comes from, and the adapters read its attributes. (A plain
        # ndarray has none: no import of the adapters, ~12 ms on the first call.)
        if not isinstance(points, np.ndarray):
            from .convert import attributes_from_object, host_of

            if host_of(points) is not None:
                self.point_attributes = attributes_from_object(points)
        self.points_perturbed: NDArray[np.float64] | None = prep.perturbed
        assert prep.backend is not None
        label = f"triangulate {len(prep.coords)} points ({prep.backend.name})"
        if report is not None:
            report(label, 0, 1)
        try:
            tables, info = prep.backend.build(prep.coords)
        except ValueError as err:
            if "dimension" in str(err):  # an exact backend found the points flat: say how
                check_spans_3d(prep.coords)
            raise
        self._set_tables(prep, tables, info)
        if report is not None:
            report(label, 1, 1)

    def _set_tables(self, prep: Prepared, tables: SpectrumTables, info: dict[str, Any]) -> None:
        """Store the backend's tables, mapped from unique points to input rows."""
        self.backend: str = info["backend"]
        self.tie_break = info["tie_break"]
        self.points: NDArray[np.float64] = prep.points
        self._centre = prep.centre
        self._centred = prep.coords  # unique points, as the backend saw them (all geometry)
        rep, inverse = prep.rep, prep.inverse
        self._rep = rep

        # Points qhull merged into a vertex (closer than its precision) share that vertex.
        cop = info["coplanar"]
        identity = len(rep) == len(inverse) and not len(cop)
        if len(cop):
            u_eff = np.arange(len(rep), dtype=np.int64)
            u_eff[cop[:, 0]] = cop[:, 1]
            log.warning("%d point(s) closer than qhull's precision to another were merged",
                        len(cop))
            self._unique_of_input = u_eff[inverse]  # (n,) row of _centred for every input
        else:
            self._unique_of_input = inverse
        # The public tables index input rows: their dtype is the contract's for the counts
        # with n input points (the backend's unless n passes 2**31 - 1; never a copy then).
        idx = index_dtype(len(inverse), len(tables.tetra_vertices),
                          len(tables.triangle_vertices), len(tables.edge_vertices))
        if tables.tetra_vertices.dtype != idx:
            tables = SpectrumTables(**{k: (v.astype(idx) if FIELDS[k][0] == "i" else v)
                                       for k, v in tables.as_dict().items()})
        # (n,) in the same dtype: the measures' mapped copies of the tables (cells and edges
        # as unique rows) then take it too
        self._unique_of_input = self._unique_of_input.astype(idx, copy=False)
        if identity:
            # No duplicates and no merged points: unique ids are input rows (rep and inverse
            # are arange), so the tables are used as the backend made them, without a mapping
            # (a gather over every index array: 10% of the construction at 1e5 points).
            tet_v, tri_v = tables.tetra_vertices, tables.triangle_vertices
            tri_opp, edge_v = tables.triangle_opposite, tables.edge_vertices
            twin = self._unique_of_input  # = inverse = arange
            v_hull, v_mu, v_Mu = tables.vertex_on_hull, tables.vertex_mu, tables.vertex_Mu
        else:
            to_input = rep.astype(idx)  # unique id -> input index of its first copy
            # np.take: indexing with int32 arrays casts them to intp in chunks (2x slower
            # than int64 indices for a gather; take converts once)
            tet_v = np.take(to_input, tables.tetra_vertices)
            tri_v = np.take(to_input, tables.triangle_vertices)
            tri_opp = np.where(tables.triangle_opposite >= 0,
                               np.take(to_input, np.maximum(tables.triangle_opposite, 0)), -1)
            edge_v = np.take(to_input, tables.edge_vertices)
            uq = self._unique_of_input
            twin = to_input[uq]
            v_hull, v_mu, v_Mu = (tables.vertex_on_hull[uq], tables.vertex_mu[uq],
                                  tables.vertex_Mu[uq])
        self.tetrahedra = TetrahedronTable(tet_v, tables.tetra_neighbors, tables.tetra_rho)
        self.triangles = TriangleTable(
            tri_v, tables.triangle_tetra, tri_opp, tables.triangle_on_hull,
            tables.triangle_attached, tables.triangle_rho, tables.triangle_mu,
            tables.triangle_Mu)
        self.edges = EdgeTable(edge_v, tables.edge_on_hull, tables.edge_attached,
                               tables.edge_rho, tables.edge_mu, tables.edge_Mu)
        self.vertices = VertexTable(twin, v_hull, v_mu, v_Mu)
        self._tetra_volume = tables.tetra_volume

    @classmethod
    def from_tetrahedra(cls, points: Any, tetrahedra: Any, *,
                        point_attributes: dict[str, NDArray[np.float64]] | None = None
                        ) -> AlphaSpectrum:
        """The spectrum of given cells (no new triangulation), e.g. open3d's ``TetraMesh``.

        Parameters
        ----------
        points : array_like, shape (n, 3)
            Vertex coordinates.
        tetrahedra : array_like of int, shape (T, 4)
            Cells as rows of ``points``, any orientation. For the Edelsbrunner–Mücke shape
            they must be a Delaunay tetrahedralization of the points; for other cells the
            result is the alpha filtration of those cells.
        point_attributes : dict, optional
            Per-point ``"normals"`` / ``"colors"`` (n, 3) for the meshes.

        Returns
        -------
        AlphaSpectrum
            ``backend`` is ``"given"``; points that no cell uses are isolated vertices
            (``mu`` = inf).

        Raises
        ------
        ValueError
            Bad shapes, indices out of range, NaN coordinates, a cell with a repeated vertex
            (or two vertices at one point), a triangle shared by more than two cells, no cell.
        """
        prep = prepare_given(points)
        pts = prep.points
        tets = np.asarray(tetrahedra)
        if tets.ndim != 2 or tets.shape[1] != 4 or len(tets) == 0 or tets.dtype.kind not in "iu":
            raise ValueError(f"tetrahedra must be a non-empty (T, 4) integer array, got shape "
                             f"{tets.shape} and dtype {tets.dtype}")
        tets = tets.astype(np.int64)
        if tets.min() < 0 or tets.max() >= len(pts):
            raise ValueError(f"tetrahedra index points outside 0..{len(pts) - 1}")
        cells = prep.inverse[tets]
        srt = np.sort(cells, axis=1)
        if (srt[:, 1:] == srt[:, :-1]).any():
            raise ValueError("a tetrahedron has a repeated vertex (or two vertices at one point)")
        centred = prep.coords
        # one consistent orientation (as the scipy backend's: given cells can come from a
        # float64 triangulation that folds over at slivers)
        cells, nbrs, _ = orient_cells(centred, cells, cell_neighbors(cells))
        tri = Triangulation(cells, nbrs, 0.0, np.empty((0, 2), np.int64))
        spec = cls.__new__(cls)
        spec.point_attributes = dict(point_attributes or {})
        spec.points_perturbed = None
        tables = spectrum_from_triangulation(centred, tri).validate(len(centred))
        spec._set_tables(prep, tables,
                         {"backend": "given", "tie_break": 0.0, "coplanar": tri.coplanar})
        return spec

    # ------------------------------------------------------------------ basic facts
    def __repr__(self) -> str:
        return (f"AlphaSpectrum(n={len(self.points)}, tetrahedra={len(self.tetrahedra)}, "
                f"triangles={len(self.triangles)}, edges={len(self.edges)}, "
                f"backend={self.backend!r})")

    @property
    def n_points(self) -> int:
        """Number of input points (duplicates included)."""
        return len(self.points)

    @cached_property
    def critical_alphas(self) -> NDArray[np.float64]:
        """Sorted unique finite interval ends of every simplex (where some state changes)."""
        parts = [self.tetrahedra.rho, self.triangles.rho, self.triangles.mu, self.triangles.Mu,
                 self.edges.rho, self.edges.mu, self.edges.Mu, self.vertices.mu,
                 self.vertices.Mu]
        vals = np.unique(np.concatenate(parts))
        vals = vals[np.isfinite(vals) & (vals > 0)]
        vals.setflags(write=False)
        return vals

    @property
    def tetra_volumes(self) -> NDArray[np.float64]:
        """Volume of every tetrahedron, shape (T,), read-only: the backend's ``tetra_volume``
        column (computed with the radii, from the same local coordinates)."""
        vol = self._tetra_volume
        vol.setflags(write=False)
        return vol

    @cached_property
    def _unique_tets(self) -> NDArray[np.int64]:
        return self._unique_of_input[self.tetrahedra.vertices]

    # ------------------------------------------------------------------ one alpha
    def at(self, alpha: float) -> AlphaShape:
        """The alpha shape at radius ``alpha`` (> 0): cheap, no new triangulation."""
        return AlphaShape(self, check_alpha(alpha))

    # ------------------------------------------------------------------ curves
    def volume(self, alphas: ArrayLike) -> NDArray[np.float64]:
        """Volume of the shape at every alpha, shape (len(alphas),): sorted radii + cumsum."""
        return measures.volume_curve(self, check_alphas(alphas))

    def n_components(self, alphas: ArrayLike) -> NDArray[np.int64]:
        """Number of components (isolated points not counted, as R) at every alpha."""
        return measures.components_curve(self, check_alphas(alphas))

    def betti(self, alphas: ArrayLike) -> NDArray[np.int64]:
        """Betti numbers (b0, b1, b2) of the alpha-complex at every alpha, shape (k, 3)."""
        return measures.betti_curve(self, check_alphas(alphas))

    def euler_characteristic(self, alphas: ArrayLike) -> NDArray[np.int64]:
        """V - E + F - T of the alpha-complex at every alpha."""
        return measures.euler_curve(self, check_alphas(alphas))

    def optimal_alpha(self, n_components: int = 1) -> float:
        """Smallest alpha whose solid has at most ``n_components`` components and leaves no
        point outside it (CGAL's ``find_optimal_alpha``).

        Guarantee: at the returned alpha (the smallest float above a critical value) every
        input point is a vertex of a tetrahedron of the shape, and the shape's tetrahedra form
        at most ``n_components`` solid components (cells connected through shared triangles).
        """
        return measures.optimal_alpha(self, check_count(n_components, "n_components"))

    def alpha_enclosing_all(self) -> float:
        """Smallest alpha at which no point is isolated or singular: every vertex is at least
        regular (it lies on or in the solid of the tetrahedra, or on a regular face)."""
        return measures.alpha_enclosing_all(self)
