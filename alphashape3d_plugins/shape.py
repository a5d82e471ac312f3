"""The shape at one alpha: :class:`AlphaShape` (from ``AlphaSpectrum.at``) and
:func:`alpha_shape`."""

from __future__ import annotations

from functools import cached_property
from typing import TYPE_CHECKING, Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import measures, query
from ._validate import as_queries, check_alpha
from .backends import Backend
from .boundary import boundary_mesh
from .delaunay import classify_faces
from .tables import State, classify_tetrahedra, classify_vertices

if TYPE_CHECKING:
    from .mesh import TriangleMesh
    from .spectrum import AlphaSpectrum

__all__ = ["AlphaShape", "alpha_shape", "Mode", "MODES"]

Mode = Literal["regularized", "general"]
MODES = ("regularized", "general")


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
        if mode not in MODES:
            raise ValueError(f"mode must be one of {MODES}, got {mode!r}")
        return boundary_mesh(self, mode=mode, manifold=bool(manifold))

    def write_off(self, path: Any, *, mode: Mode = "general") -> None:
        """Write the OFF file R's ``ashape3d`` export writes (regular and singular triangles)."""
        # io/ is an adapter layer above the facade: imported on use (listed in test_layers).
        from .io import write_off

        write_off(path, self.mesh(mode=mode, manifold=False))

    def write_ply(self, path: Any, *, mode: Mode = "regularized", manifold: bool = True) -> None:
        """Write the boundary mesh as binary PLY with its per-face and per-vertex attributes."""
        # io/ is an adapter layer above the facade: imported on use (listed in test_layers).
        from .io import write_ply

        write_ply(path, self.mesh(mode=mode, manifold=manifold))

    def to_open3d(self, *, mode: Mode = "regularized", manifold: bool = True,
                  tensor: bool = False, **options: Any) -> Any:
        """The boundary as an open3d ``TriangleMesh`` (``tensor=True``: ``o3d.t.geometry``)."""
        return self.mesh(mode=mode, manifold=manifold).to_open3d(tensor=tensor, **options)

    def to_trimesh(self, *, mode: Mode = "regularized", manifold: bool = True,
                   **options: Any) -> Any:
        """The boundary as a ``trimesh.Trimesh`` (process=False)."""
        return self.mesh(mode=mode, manifold=manifold).to_trimesh(**options)

    def to_pymeshlab(self, *, mode: Mode = "regularized", manifold: bool = True,
                     **options: Any) -> Any:
        """The boundary as a ``pymeshlab.Mesh``."""
        return self.mesh(mode=mode, manifold=manifold).to_pymeshlab(**options)

    def to_meshset(self, *, mode: Mode = "regularized", manifold: bool = True,
                   **options: Any) -> Any:
        """A ``pymeshlab.MeshSet`` holding the boundary."""
        return self.mesh(mode=mode, manifold=manifold).to_meshset(**options)

    def to_pyvista(self, *, mode: Mode = "regularized", manifold: bool = True,
                   **options: Any) -> Any:
        """The boundary as a ``pyvista.PolyData`` (``convert.to_pyvista_grid(shape)``: the
        solid's tetrahedra as an ``UnstructuredGrid``)."""
        return self.mesh(mode=mode, manifold=manifold).to_pyvista(**options)


def alpha_shape(points: Any, alpha: float, *, backend: Backend = "auto") -> AlphaShape:
    """One-shot: ``AlphaSpectrum(points, backend=backend).at(alpha)``.

    For several alphas build the :class:`AlphaSpectrum` once and call :meth:`~AlphaSpectrum.at`.
    """
    # spectrum.py imports this module (``at`` builds an AlphaShape): a real cycle.
    from .spectrum import AlphaSpectrum

    value = check_alpha(alpha)
    return AlphaSpectrum(points, backend=backend).at(value)
