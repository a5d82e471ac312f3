"""The open3d front end: ``create_from_point_cloud_alpha_shape`` and :class:`AlphaShapes`."""

from __future__ import annotations

import dataclasses
import logging
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.spatial import cKDTree

from alphashape3d_plugins import AlphaShape, AlphaSpectrum, check_alpha, check_alphas
from alphashape3d_plugins.convert import (
    ColorBy,
    attributes_from_object,
    host_of,
    points_from_object,
    to_open3d,
)
from alphashape3d_plugins.convert.open3d import is_tensor, tensor_dtype
from alphashape3d_plugins.util.optional import require

from ._tetra import spectrum_from_tetrahedra

__all__ = ["AlphaShapes", "create_from_point_cloud_alpha_shape", "closed_alpha"]

log = logging.getLogger(__name__)

Mode = Literal["regularized", "general"]
Backend = Literal["auto", "scipy", "cgal"]


def closed_alpha(alpha: Any) -> float:
    """The core's alpha that gives open3d's closed rule (a simplex of radius ``r`` is in the
    shape when ``r <= alpha``): the next float above ``alpha``, since the core keeps ``r <
    alpha``. Raises ``ValueError`` unless ``alpha`` is a positive finite radius."""
    return float(np.nextafter(check_alpha(alpha), np.inf))


def _closed_alphas(alphas: ArrayLike) -> NDArray[np.float64]:
    """The core's check (numbers only: no strings, no booleans), then open3d's closed rule."""
    return np.nextafter(np.atleast_1d(check_alphas(alphas)), np.inf)


def _is_array(obj: Any) -> bool:
    return host_of(obj) is None


class AlphaShapes:
    """Every alpha shape of one open3d point cloud: triangulate once, query many alphas.

    Parameters
    ----------
    pcd : open3d.geometry.PointCloud, open3d.t.geometry.PointCloud or array_like (n, 3)
        The points (float64 kept exactly; a tensor cloud's dtype is converted to float64).
        Normals and colours of the cloud are carried to the meshes' vertices.
    tetra_mesh : open3d.geometry.TetraMesh, optional
        Tetrahedra to use instead of a new triangulation (as open3d's own function), e.g.
        from ``o3d.geometry.TetraMesh.create_from_point_cloud(pcd)``. Their cells define the
        complex; their vertices are the geometry.
    pt_map : sequence of int, optional
        Row of ``pcd`` of every ``tetra_mesh`` vertex (open3d's second return value). When
        omitted with a ``tetra_mesh``, vertices are matched to ``pcd`` by exact coordinates.
    backend : {"auto", "scipy", "cgal"}
        Triangulation backend of the core (ignored with ``tetra_mesh``).

    Notes
    -----
    Ties follow open3d: a simplex whose radius equals ``alpha`` is in the shape (open3d keeps
    a tetrahedron when ``r <= alpha``; the core, like R and Edelsbrunner–Mücke, when
    ``r < alpha``); every method here evaluates the core at :func:`closed_alpha`. Exact ties
    are rare on measured data, and open3d computes radii from 4x4 determinants in absolute
    coordinates, which differ from ours in the last bits (and by far more far from the origin),
    so at an alpha equal to a radius the two can still differ by rounding.

    Examples
    --------
    >>> import numpy as np, open3d as o3d
    >>> from open3d_ext import AlphaShapes
    >>> pts = np.random.default_rng(0).random((500, 3))
    >>> pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(pts))
    >>> shapes = AlphaShapes(pcd)
    >>> meshes = [shapes.mesh(a) for a in (0.1, 0.2, 0.4)]   # one triangulation
    >>> bool(shapes.contains(pts[:5]).all())
    True
    """

    def __init__(self, pcd: Any, tetra_mesh: Any = None, pt_map: Any = None, *,
                 backend: Backend = "auto") -> None:
        self._o3d = require("open3d", extra="open3d")
        self._tensor = is_tensor(pcd)
        #: open3d's tensor convention: the mesh keeps the cloud's float dtype
        self._dtype = tensor_dtype(pcd) or "float64"
        self._ids: NDArray[np.int64] | None = None
        if tetra_mesh is None:
            if pt_map is not None:
                raise ValueError("pt_map needs the tetra_mesh it maps")
            self.spectrum: AlphaSpectrum = AlphaSpectrum(pcd, backend=backend)
            return
        if type(tetra_mesh).__name__ != "TetraMesh":
            raise ValueError(f"tetra_mesh must be an open3d.geometry.TetraMesh, got "
                             f"{type(tetra_mesh).__qualname__}")
        verts = np.asarray(tetra_mesh.vertices, dtype=np.float64)
        cells = np.asarray(tetra_mesh.tetras, dtype=np.int64)
        cloud = (np.asarray(pcd, dtype=np.float64) if _is_array(pcd)
                 else points_from_object(pcd))
        ids = self._map(verts, cloud, pt_map)
        attrs = {} if _is_array(pcd) else attributes_from_object(pcd)
        self.spectrum = spectrum_from_tetrahedra(
            verts, cells, point_attributes={k: v[ids] for k, v in attrs.items()})
        self._ids = ids

    @staticmethod
    def _map(verts: NDArray[np.float64], cloud: NDArray[np.float64], pt_map: Any
             ) -> NDArray[np.int64]:
        if pt_map is not None:
            ids = np.asarray(pt_map, dtype=np.int64).ravel()
            if len(ids) != len(verts) or (len(ids) and (ids.min() < 0 or ids.max() >= len(cloud))):
                raise ValueError(f"pt_map must give a row of pcd (0..{len(cloud) - 1}) for each "
                                 f"of the {len(verts)} tetra_mesh vertices, got {len(ids)} rows")
            return ids
        dist, ids = cKDTree(cloud).query(verts)
        if len(dist) and dist.max() > 0:
            raise ValueError("tetra_mesh has vertices that are not points of pcd; pass pt_map")
        return ids.astype(np.int64)

    def __repr__(self) -> str:
        return (f"AlphaShapes(n={self.spectrum.n_points}, "
                f"tetrahedra={len(self.spectrum.tetrahedra)}, backend={self.spectrum.backend!r})")

    @property
    def points(self) -> NDArray[np.float64]:
        """The points of the complex, shape (n, 3) (the ``tetra_mesh`` vertices if given)."""
        return self.spectrum.points

    @property
    def critical_alphas(self) -> NDArray[np.float64]:
        """Sorted alphas at which some simplex changes state."""
        return self.spectrum.critical_alphas

    def at(self, alpha: float) -> AlphaShape:
        """The core's :class:`~alphashape3d_plugins.AlphaShape` at ``alpha`` (closed rule)."""
        return self.spectrum.at(closed_alpha(alpha))

    def mesh(self, alpha: float, *, mode: Mode = "regularized", manifold: bool = False,
             tensor: bool | None = None, color_by: ColorBy = None) -> Any:
        """The alpha shape's boundary as an open3d ``TriangleMesh``.

        Parameters
        ----------
        alpha : float
            Radius (> 0), as open3d's ``alpha``.
        mode : {"regularized", "general"}
            ``"regularized"``: the boundary of the union of the tetrahedra with circumradius
            <= alpha (open3d's triangle set). ``"general"``: also the singular triangles
            (sheets: a surface from a sample of a surface).
        manifold : bool
            Split the vertices where the solid touches itself, so that the mesh is a
            watertight two-manifold (edge- and vertex-manifold; each such point then holds
            two vertices at the same coordinates).
        tensor : bool, optional
            Return an ``open3d.t.geometry.TriangleMesh``; default: the type of the input.
        color_by : {None, "component"}
            Colour the vertices (and the tensor mesh's triangles) by component.

        Returns
        -------
        open3d.geometry.TriangleMesh or open3d.t.geometry.TriangleMesh
            Float64 vertices (bit-exact input points, only those used), triangles oriented
            outward, the cloud's normals and colours per vertex, unit triangle normals; the
            tensor mesh follows open3d's tensor conventions: positions, normals and colours
            in the input cloud's dtype (a Float32 cloud gives a Float32 mesh, Float64 keeps
            the coordinates bit-exact), Int64 ``triangle.indices``, and the (N, 1) attributes
            ``vertex.input_index`` (row of ``pcd``), ``triangle.alpha``,
            ``triangle.em_class``, ``triangle.component`` and ``vertex.component``.
        """
        m = self.at(alpha).mesh(mode=mode, manifold=manifold)
        if self._ids is not None:
            local = np.asarray(m.vertex_ids)
            m = dataclasses.replace(m, vertex_ids=np.where(
                local >= 0, self._ids[np.maximum(local, 0)], -1))
        if m.n_faces == 0:
            rho = self.spectrum.tetrahedra.rho
            log.warning("the alpha shape at alpha=%g has no triangles (mode=%r); the smallest "
                        "circumradius of a tetrahedron is %g", alpha, mode,
                        float(rho.min()) if len(rho) else float("nan"))
        as_tensor = self._tensor if tensor is None else bool(tensor)
        return to_open3d(m, tensor=as_tensor, dtype=self._dtype, color_by=color_by)

    def volume(self, alpha: ArrayLike) -> Any:
        """Volume of the shape at ``alpha``: a float, or an array for a sequence of alphas."""
        if np.ndim(alpha) == 0:
            return float(self.at(alpha).volume)  # type: ignore[arg-type]
        return self.spectrum.volume(_closed_alphas(alpha))

    def area(self, alpha: float) -> float:
        """Area of the boundary (the regular triangles) at ``alpha``."""
        return float(self.at(alpha).area)

    def n_components(self, alpha: ArrayLike) -> Any:
        """Number of components at ``alpha`` (isolated points not counted)."""
        if np.ndim(alpha) == 0:
            return int(self.at(alpha).n_components)  # type: ignore[arg-type]
        return self.spectrum.n_components(_closed_alphas(alpha))

    def optimal_alpha(self, n_components: int = 1) -> float:
        """Smallest alpha whose solid has at most ``n_components`` components and encloses
        every point (CGAL's ``find_optimal_alpha``); ``mesh(optimal_alpha())`` is that solid."""
        return self.spectrum.optimal_alpha(n_components)

    def contains(self, points: Any, alpha: float | None = None) -> NDArray[np.bool_]:
        """True for every query inside or on the solid at ``alpha`` (default: the optimal).

        Parameters
        ----------
        points : open3d PointCloud (legacy or tensor) or array_like, shape (m, 3) or (3,)
        """
        a = self.optimal_alpha() if alpha is None else alpha
        return self.at(a).contains(points)


def create_from_point_cloud_alpha_shape(pcd: Any, alpha: float, tetra_mesh: Any = None,
                                        pt_map: Any = None, *, mode: Mode = "regularized",
                                        manifold: bool = False, backend: Backend = "auto",
                                        color_by: ColorBy = None) -> Any:
    """open3d's ``TriangleMesh.create_from_point_cloud_alpha_shape``, the same call, exact.

    Parameters
    ----------
    pcd : open3d.geometry.PointCloud or open3d.t.geometry.PointCloud
    alpha : float
        Radius (> 0). A tetrahedron is in the shape when its circumradius is <= alpha
        (open3d's rule, ties included).
    tetra_mesh, pt_map
        As open3d: reuse ``o3d.geometry.TetraMesh.create_from_point_cloud(pcd)``.
    mode, manifold, backend, color_by
        See :meth:`AlphaShapes.mesh`; with the defaults the triangles are open3d's (the
        defaults differ from the core's on purpose: ``docs/defaults.md``).

    Returns
    -------
    open3d.geometry.TriangleMesh or open3d.t.geometry.TriangleMesh
        The type matching ``pcd``. With the defaults, the same triangles as open3d's own
        function (the same triples of input points) on input in general position; they
        differ in that ours are oriented outward, our vertices are the input's float64
        coordinates (open3d's are rounded to float32), and input in degenerate position
        (coplanar, cospherical, duplicates) is handled instead of raising qhull errors.

    Raises
    ------
    ValueError
        Fewer than 4 distinct points, all points coplanar or collinear, NaN coordinates, a
        non-positive alpha: with a message that says so.

    Examples
    --------
    >>> import numpy as np, open3d as o3d, open3d_ext
    >>> pts = np.random.default_rng(0).random((400, 3))
    >>> pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(pts))
    >>> mesh = open3d_ext.create_from_point_cloud_alpha_shape(pcd, 0.2)
    >>> mesh.is_orientable()
    True
    """
    closed_alpha(alpha)  # a bad alpha fails before the triangulation
    shapes = AlphaShapes(pcd, tetra_mesh, pt_map, backend=backend)
    return shapes.mesh(alpha, mode=mode, manifold=manifold, color_by=color_by)
