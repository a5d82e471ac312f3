"""The facade: :class:`AlphaSpectrum` (every alpha, computed once) and :class:`AlphaShape`."""

from __future__ import annotations

import logging
from functools import cached_property
from typing import TYPE_CHECKING, Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import measures, query
from ._validate import as_points, as_queries, check_alpha, check_alphas
from .backends import Backend, build_tables, resolve_backend
from .tables import (
    EdgeTable,
    State,
    TetrahedronTable,
    TriangleTable,
    VertexTable,
    classify_faces,
    classify_tetrahedra,
    classify_vertices,
)

if TYPE_CHECKING:
    from .mesh import TriangleMesh

__all__ = ["AlphaSpectrum", "AlphaShape", "alpha_shape", "Mode"]

log = logging.getLogger(__name__)

Mode = Literal["regularized", "general"]
MODES = ("regularized", "general")
#: Relative coplanarity threshold of the whole cloud (smallest / largest singular value).
COPLANAR_TOL = 1e-12
#: Half-widths of the bounding box that float64 radius formulas handle: they multiply up to
#: eight coordinates, which under- or overflows beyond (measured: 1e-35 .. 1e35 work).
EXTENT_RANGE = (1e-30, 1e30)


def _dedupe(points: NDArray[np.float64]) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """(first input index of each unique point in lexicographic order, unique id per input)."""
    order = np.lexsort((points[:, 2], points[:, 1], points[:, 0]))
    srt = points[order]
    new = np.ones(len(points), dtype=bool)
    new[1:] = (srt[1:] != srt[:-1]).any(axis=1)
    group = np.cumsum(new) - 1
    inverse = np.empty(len(points), dtype=np.int64)
    inverse[order] = group
    rep = order[new].astype(np.int64)
    # Number unique points by first occurrence, so that unique -> input ids are increasing
    # and sorted index rows stay sorted after the mapping.
    perm = np.argsort(rep)
    rank = np.empty_like(perm)
    rank[perm] = np.arange(len(perm))
    return rep[perm], rank[inverse]


def _check_extent(centred: NDArray[np.float64]) -> None:
    extent = float(np.abs(centred).max())
    lo, hi = EXTENT_RANGE
    if not lo <= extent <= hi:
        raise ValueError(
            f"the points span {extent:.3g} (half-width of their bounding box), outside the "
            f"supported {lo:g} .. {hi:g} where float64 radii neither under- nor overflow: "
            "rescale the points first (alpha scales by the same factor)"
        )


def _check_not_coplanar(centred: NDArray[np.float64]) -> None:
    # About the mean: the centroid lies on the best-fit plane, the bounding-box centre of a
    # tilted plane does not (the check then missed it and qhull failed instead).
    s = np.linalg.svd(centred - centred.mean(axis=0), compute_uv=False)
    if s[0] == 0 or s[-1] <= COPLANAR_TOL * s[0]:
        kind = "collinear" if s[1] <= COPLANAR_TOL * s[0] else "coplanar"
        raise ValueError(
            f"all points are {kind} (their spread across the best-fit plane is "
            f"{s[-1] / max(s[0], 1e-300):.1e} of their extent): a 3D alpha shape needs points "
            "that span three dimensions; use a 2D alpha shape for planar data"
        )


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

    Attributes
    ----------
    points : ndarray of float64, shape (n, 3)
        The input, read-only.
    tetrahedra, triangles, edges, vertices
        :class:`TetrahedronTable`, :class:`TriangleTable`, :class:`EdgeTable`,
        :class:`VertexTable`; indices are 0-based rows of ``points``.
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
                 seed: int = 0, eps: float = 1e-9, memory_check: bool = True) -> None:
        pts = as_points(points)
        if isinstance(points, np.ndarray) and np.may_share_memory(pts, points):
            pts = pts.copy()  # the points are frozen below: never the caller's array
        name = resolve_backend(backend)
        #: Per-point "normals" / "colors" (n, 3) carried over from an open3d, trimesh or
        #: pymeshlab input object (empty for plain arrays); meshes pass them on.
        self.point_attributes: dict[str, NDArray[np.float64]] = {}
        if (type(points).__module__ or "").startswith(("open3d", "trimesh", "pymeshlab")):
            from .convert import attributes_from_object

            self.point_attributes = attributes_from_object(points)
        rep, inverse = _dedupe(pts)
        if len(rep) < 4:
            raise ValueError(
                f"points needs at least 4 distinct points, got {len(rep)} distinct "
                f"among {len(pts)}")
        if memory_check:
            from .memory import check_memory

            check_memory(len(rep), name)  # type: ignore[arg-type]
        unique = pts[rep]
        centre = 0.5 * (unique.min(axis=0) + unique.max(axis=0))
        centred = unique - centre
        _check_extent(centred)
        _check_not_coplanar(centred)
        self.points_perturbed: NDArray[np.float64] | None = None
        if perturb and self._degenerate(centred, rep, pts):
            rng = np.random.default_rng(seed)
            jitter = rng.normal(scale=eps * float(pts.std()), size=pts.shape)
            perturbed = pts + jitter
            perturbed.setflags(write=False)
            self.points_perturbed = perturbed
            log.info("perturbed the input by %g x sd (seed %d)", eps, seed)
            rep, inverse = _dedupe(perturbed)
            unique = perturbed[rep]
            centre = 0.5 * (unique.min(axis=0) + unique.max(axis=0))
            centred = unique - centre
        tables, info = build_tables(centred, name)
        self._set_tables(pts, rep, inverse, centre, centred, tables, info)

    def _set_tables(self, pts: NDArray[np.float64], rep: NDArray[np.int64],
                    inverse: NDArray[np.int64], centre: NDArray[np.float64],
                    centred: NDArray[np.float64], tables: dict[str, NDArray],
                    info: dict[str, Any]) -> None:
        """Store the backend's tables, mapped from unique points to input rows."""
        self.backend: str = info["backend"]
        self.tie_break = info["tie_break"]
        pts.setflags(write=False)
        self.points: NDArray[np.float64] = pts
        self._centre = centre
        self._centred = centred  # unique points, centred (all geometry is computed on these)
        self._rep = rep

        # Points qhull merged into a vertex (closer than its precision) share that vertex.
        u_eff = np.arange(len(rep), dtype=np.int64)
        cop = info["coplanar"]
        if len(cop):
            u_eff[cop[:, 0]] = cop[:, 1]
            log.warning("%d point(s) closer than qhull's precision to another were merged",
                        len(cop))
        self._unique_of_input = u_eff[inverse]  # (n,) row of _centred for every input point
        to_input = rep  # unique id -> input index of its first copy

        self.tetrahedra = TetrahedronTable(
            to_input[tables["tetra_vertices"]], tables["tetra_neighbors"], tables["tetra_rho"])
        self.triangles = TriangleTable(
            to_input[tables["triangle_vertices"]], tables["triangle_tetra"],
            np.where(tables["triangle_opposite"] >= 0,
                     to_input[np.maximum(tables["triangle_opposite"], 0)], -1),
            tables["triangle_on_hull"], tables["triangle_attached"], tables["triangle_rho"],
            tables["triangle_mu"], tables["triangle_Mu"])
        self.edges = EdgeTable(
            to_input[tables["edge_vertices"]], tables["edge_on_hull"], tables["edge_attached"],
            tables["edge_rho"], tables["edge_mu"], tables["edge_Mu"])
        uq = self._unique_of_input
        self.vertices = VertexTable(
            to_input[uq], tables["vertex_on_hull"][uq], tables["vertex_mu"][uq],
            tables["vertex_Mu"][uq])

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
        from .delaunay import Triangulation, cell_neighbors, signed_volumes6
        from .spectrum import spectrum_from_triangulation

        pts = as_points(points, min_points=4).copy()
        tets = np.asarray(tetrahedra)
        if tets.ndim != 2 or tets.shape[1] != 4 or len(tets) == 0 or tets.dtype.kind not in "iu":
            raise ValueError(f"tetrahedra must be a non-empty (T, 4) integer array, got shape "
                             f"{tets.shape} and dtype {tets.dtype}")
        tets = tets.astype(np.int64)
        if tets.min() < 0 or tets.max() >= len(pts):
            raise ValueError(f"tetrahedra index points outside 0..{len(pts) - 1}")
        rep, inverse = _dedupe(pts)
        cells = inverse[tets]
        srt = np.sort(cells, axis=1)
        if (srt[:, 1:] == srt[:, :-1]).any():
            raise ValueError("a tetrahedron has a repeated vertex (or two vertices at one point)")
        unique = pts[rep]
        centre = 0.5 * (unique.min(axis=0) + unique.max(axis=0))
        centred = unique - centre
        neg = signed_volumes6(centred, cells) < 0
        cells[neg] = cells[neg][:, [1, 0, 2, 3]]
        tri = Triangulation(cells, cell_neighbors(cells), 0.0, np.empty((0, 2), np.int64))
        spec = cls.__new__(cls)
        spec.point_attributes = dict(point_attributes or {})
        spec.points_perturbed = None
        spec._set_tables(pts, rep, inverse, centre, centred,
                         spectrum_from_triangulation(centred, tri),
                         {"backend": "given", "tie_break": 0.0, "coplanar": tri.coplanar})
        return spec

    @staticmethod
    def _degenerate(centred: NDArray[np.float64], rep: NDArray[np.int64],
                    pts: NDArray[np.float64]) -> bool:
        from .delaunay import delaunay_scipy

        return len(rep) < len(pts) or delaunay_scipy(centred).tie_break > 0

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

    @cached_property
    def tetra_volumes(self) -> NDArray[np.float64]:
        """Volume of every tetrahedron, shape (T,), from centred coordinates."""
        from .delaunay import signed_volumes6

        vol = np.abs(signed_volumes6(self._centred, self._unique_tets)) / 6.0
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
        return measures.optimal_alpha(self, int(n_components))

    def alpha_enclosing_all(self) -> float:
        """Smallest alpha at which no point is isolated or singular: every vertex is at least
        regular (it lies on or in the solid of the tetrahedra, or on a regular face)."""
        return measures.alpha_enclosing_all(self)


class _Classified:
    """A spectrum table seen at one alpha: the table's fields plus ``state``."""

    def __init__(self, table: Any, state: NDArray[np.uint8]) -> None:
        state.setflags(write=False)
        self._table = table
        self.state = state

    def __getattr__(self, name: str) -> Any:
        return getattr(self._table, name)

    def __len__(self) -> int:
        return len(self.state)

    def count(self, state: State) -> int:
        """Number of simplices in ``state``."""
        return int(np.count_nonzero(self.state == state))


class AlphaShape:
    """The alpha shape at one alpha; build it with :meth:`AlphaSpectrum.at` or
    :func:`alpha_shape`. Every field is computed on first use and cached; arrays are read-only.

    ``tetrahedra``, ``triangles``, ``edges``, ``vertices`` are the spectrum's tables with a
    ``state`` array of :class:`State` codes (EXTERIOR, SINGULAR, REGULAR, INTERIOR).
    """

    def __init__(self, spectrum: AlphaSpectrum, alpha: float) -> None:
        self.spectrum = spectrum
        self.alpha = float(alpha)

    def __repr__(self) -> str:
        return f"AlphaShape(alpha={self.alpha!r}, n={self.spectrum.n_points})"

    @property
    def points(self) -> NDArray[np.float64]:
        """The input points, shape (n, 3)."""
        return self.spectrum.points

    @cached_property
    def tetrahedra(self) -> _Classified:
        t = self.spectrum.tetrahedra
        return _Classified(t, classify_tetrahedra(t.rho, self.alpha))

    @cached_property
    def triangles(self) -> _Classified:
        t = self.spectrum.triangles
        return _Classified(t, classify_faces(t.on_hull, t.attached, t.rho, t.mu, t.Mu,
                                             self.alpha))

    @cached_property
    def edges(self) -> _Classified:
        e = self.spectrum.edges
        return _Classified(e, classify_faces(e.on_hull, e.attached, e.rho, e.mu, e.Mu,
                                             self.alpha))

    @cached_property
    def vertices(self) -> _Classified:
        v = self.spectrum.vertices
        return _Classified(v, classify_vertices(v.on_hull, v.mu, v.Mu, self.alpha))

    # ------------------------------------------------------------------ measures
    @cached_property
    def volume(self) -> float:
        """Volume of the union of the shape's tetrahedra."""
        return float(self.spectrum.tetra_volumes[self.tetrahedra.state == State.INTERIOR].sum())

    @cached_property
    def area(self) -> float:
        """Area of the boundary: the regular triangles."""
        return measures.triangle_area(self, State.REGULAR)

    @cached_property
    def singular_area(self) -> float:
        """Area of the singular triangles (sheets of no thickness)."""
        return measures.triangle_area(self, State.SINGULAR)

    @cached_property
    def components(self) -> NDArray[np.int64]:
        """Component label of every input point, shape (n,): 0 = the component with most
        points, -1 = isolated point (as R's ``components_ashape3d``, 0-based)."""
        return measures.components(self)

    @property
    def n_components(self) -> int:
        """Number of components, isolated points not counted (as R)."""
        return int(self.components.max() + 1) if self.components.size else 0

    @property
    def n_isolated(self) -> int:
        """Number of input points that are isolated (in no edge of the complex)."""
        return int(np.count_nonzero(self.components < 0))

    @property
    def n_solid_components(self) -> int:
        """Number of solid components: the shape's tetrahedra connected through shared
        triangles (CGAL's ``number_of_solid_components``)."""
        return measures.solid_components(self)[0]

    def volume_by_component(self) -> NDArray[np.float64]:
        """Volume of each component, shape (n_components,), in label order."""
        return measures.volume_by_component(self)

    @cached_property
    def betti(self) -> tuple[int, int, int]:
        """(b0, b1, b2): connected pieces (isolated points included), tunnels, cavities."""
        b = measures.betti_curve(self.spectrum, np.array([self.alpha]))[0]
        return int(b[0]), int(b[1]), int(b[2])

    @cached_property
    def euler_characteristic(self) -> int:
        """V - E + F - T over the alpha-complex (= b0 - b1 + b2)."""
        return int(measures.euler_curve(self.spectrum, np.array([self.alpha]))[0])

    def contains(self, points: ArrayLike) -> NDArray[np.bool_]:
        """True for every query point inside or on the union of the shape's tetrahedra.

        Point location in the Delaunay triangulation (a vectorized walk), not ray casting.
        """
        return query.contains(self, as_queries(points))

    def surface_normals(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """(normals, centers), one row per regular triangle in triangle-table order; normals
        point out of the solid and have length = the triangle's area (R's surfaceNormals)."""
        return measures.surface_normals(self)

    # ------------------------------------------------------------------ mesh & export
    def mesh(self, *, mode: Mode = "regularized", manifold: bool = True) -> TriangleMesh:
        """The boundary as a neutral :class:`~alphashape3d_plugins.mesh.TriangleMesh`.

        Parameters
        ----------
        mode : {"regularized", "general"}
            ``"regularized"``: the regular triangles, the boundary of the union of tetrahedra,
            every face oriented outward. ``"general"``: also the singular triangles, oriented
            consistently per connected sheet where the sheet is orientable.
        manifold : bool
            Resolve non-manifold edges and pinched vertices of the regular boundary by
            duplicating vertices, so that every edge has two faces and every vertex one fan.
        """
        from .boundary import boundary_mesh

        if mode not in MODES:
            raise ValueError(f"mode must be one of {MODES}, got {mode!r}")
        return boundary_mesh(self, mode=mode, manifold=bool(manifold))

    def write_off(self, path: Any, *, mode: Mode = "general") -> None:
        """Write the OFF file R's ``ashape3d`` export writes (regular and singular triangles)."""
        from .io import write_off

        write_off(path, self.mesh(mode=mode, manifold=False))

    def write_ply(self, path: Any, *, mode: Mode = "regularized", manifold: bool = True) -> None:
        """Write the boundary mesh as binary PLY with its per-face and per-vertex attributes."""
        from .io import write_ply

        write_ply(path, self.mesh(mode=mode, manifold=manifold))

    def to_open3d(self, *, mode: Mode = "regularized", manifold: bool = True,
                  tensor: bool = False) -> Any:
        """The boundary as an open3d ``TriangleMesh`` (``tensor=True``: ``o3d.t.geometry``)."""
        from .convert import to_open3d

        return to_open3d(self.mesh(mode=mode, manifold=manifold), tensor=tensor)

    def to_trimesh(self, *, mode: Mode = "regularized", manifold: bool = True) -> Any:
        """The boundary as a ``trimesh.Trimesh`` (process=False)."""
        from .convert import to_trimesh

        return to_trimesh(self.mesh(mode=mode, manifold=manifold))

    def to_pymeshlab(self, *, mode: Mode = "regularized", manifold: bool = True) -> Any:
        """The boundary as a ``pymeshlab.Mesh``."""
        from .convert import to_pymeshlab

        return to_pymeshlab(self.mesh(mode=mode, manifold=manifold))

    def to_meshset(self, *, mode: Mode = "regularized", manifold: bool = True) -> Any:
        """A ``pymeshlab.MeshSet`` holding the boundary."""
        from .convert import to_meshset

        return to_meshset(self.mesh(mode=mode, manifold=manifold))


def alpha_shape(points: Any, alpha: float, *, backend: Backend = "auto") -> AlphaShape:
    """One-shot: ``AlphaSpectrum(points, backend=backend).at(alpha)``.

    For several alphas build the :class:`AlphaSpectrum` once and call :meth:`~AlphaSpectrum.at`.
    """
    value = check_alpha(alpha)
    return AlphaSpectrum(points, backend=backend).at(value)
