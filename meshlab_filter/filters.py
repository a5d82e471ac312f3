"""The Edelsbrunner–Mücke alpha shape as pymeshlab filters.

Every filter works on the current mesh of a ``pymeshlab.MeshSet`` (its vertices are the point
cloud) and follows pymeshlab's conventions: ``generate_*`` adds a mesh layer and makes it
current, ``compute_*`` writes per-vertex quality on the current mesh, ``get_*`` only returns
a dict of measures. ``alpha`` is a ``pymeshlab.PercentageValue`` (percent of the current mesh's
bounding-box diagonal, as MeshLab's own filters) or a ``pymeshlab.PureValue`` / plain number
(a radius). The conversion to a radius happens here only: the core always takes a radius.

The spectrum of the last cloud (its Delaunay complex with every alpha interval) is kept, so
that several filters or several alphas on the same cloud triangulate once; see
:func:`clear_cache`.
"""

from __future__ import annotations

import functools
import hashlib
import inspect
import logging
import math
import numbers
import time
from collections import OrderedDict
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Literal, TypeVar

import numpy as np
from numpy.typing import NDArray

from alphashape3d_plugins import AlphaShape, AlphaSpectrum, State, TriangleMesh
from alphashape3d_plugins.convert import add_to_meshset, points_from_object
from alphashape3d_plugins.util.optional import installed, require

__all__ = [  # noqa: F822  (AlphaShapeFilterError, DEFAULT_ALPHA: module __getattr__)
    "AlphaShapeFilterError", "generate_alphashape3d", "compute_alphashape3d_classification",
    "get_alphashape3d_measures", "get_alphashape3d_optimal_alpha", "absolute_alpha",
    "clear_cache", "DEFAULT_ALPHA", "require_pymeshlab", "FILTERING",
]

log = logging.getLogger(__name__)


def require_pymeshlab() -> Any:
    """Import and return ``pymeshlab``, or raise the ``ImportError`` of
    :func:`alphashape3d_plugins.util.optional.require` (not installed / failed to import,
    with the extra ``meshlab``)."""
    return require("pymeshlab", extra="meshlab")


class _LazyPymeshlab:
    """``pymeshlab``, imported on first attribute access (issue 14: ``import meshlab_filter``
    does not pay pymeshlab's import, about a second, before a filter runs)."""

    def __getattr__(self, name: str) -> Any:
        return getattr(require_pymeshlab(), name)


# This front end is pymeshlab's: ``import meshlab_filter`` without pymeshlab installed raises
# the helper's ImportError naming the extra (a look-up, not an import); pymeshlab itself is
# imported when a filter, DEFAULT_ALPHA or AlphaShapeFilterError is first used.
if not installed("pymeshlab"):
    require_pymeshlab()  # raises: not installed, with the pip extra
pymeshlab: Any = _LazyPymeshlab()

Mode = Literal["regularized", "general"]
MODES = ("regularized", "general")
#: MeshLab's own vocabulary (``generate_alpha_shape(filtering=...)``) -> our ``mode``.
#: "Alpha Shape" keeps the boundary of the solid; "Alpha Complex" every triangle of the
#: complex that bounds something, i.e. the singular sheets as well.
FILTERING = {"Alpha Shape": "regularized", "Alpha Complex": "general"}
Backend = Literal["auto", "scipy", "cgal"]
Quality = Literal["state", "component"]
QUALITIES = ("state", "component")


#: How many spectra (one per distinct cloud) are kept between filter calls.
CACHE_SIZE = 1
_CACHE: OrderedDict[tuple[str, str], AlphaSpectrum] = OrderedDict()


class PercentageValue:
    """The filters' default ``alpha``, ``PercentageValue(1.0)`` (MeshLab's default for its own
    filter: 1 % of the bounding-box diagonal), before pymeshlab is imported: it shows in
    signatures as the real one would, and :func:`absolute_alpha` reads it as the real one
    (``DEFAULT_ALPHA`` is the real ``pymeshlab.PercentageValue(1.0)``)."""

    def __init__(self, percent: float) -> None:
        self._percent = float(percent)

    def value(self) -> float:
        return self._percent

    def __repr__(self) -> str:
        return f"PercentageValue({self._percent:g})"


_DEFAULT = PercentageValue(1.0)
_LAZY: dict[str, Any] = {}


def _filter_error() -> type:
    """:class:`AlphaShapeFilterError`, made once pymeshlab is imported (it subclasses
    ``pymeshlab.PyMeshLabException``)."""
    if "AlphaShapeFilterError" not in _LAZY:
        class AlphaShapeFilterError(pymeshlab.PyMeshLabException, ValueError):
            """A filter could not run on this MeshSet: no current mesh, too few or
            degenerate points, a bad parameter. Catch it as ``pymeshlab.PyMeshLabException``
            (like MeshLab's own filter errors) or as ``ValueError`` (like the core's)."""

        AlphaShapeFilterError.__module__ = __name__
        AlphaShapeFilterError.__qualname__ = "AlphaShapeFilterError"
        _LAZY["AlphaShapeFilterError"] = AlphaShapeFilterError
    return _LAZY["AlphaShapeFilterError"]


def __getattr__(name: str) -> Any:
    """``AlphaShapeFilterError`` and ``DEFAULT_ALPHA`` (MeshLab's default alpha for its own
    filter: ``pymeshlab.PercentageValue(1.0)``, 1 % of the bounding-box diagonal) import
    pymeshlab on first use."""
    if name == "AlphaShapeFilterError":
        return _filter_error()
    if name == "DEFAULT_ALPHA":
        if name not in _LAZY:
            _LAZY[name] = pymeshlab.PercentageValue(1.0)
        return _LAZY[name]
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


# ---------------------------------------------------------------------- parameters
def absolute_alpha(alpha: Any, *, diagonal: float) -> float:
    """The radius meant by a pymeshlab alpha parameter.

    Parameters
    ----------
    alpha : pymeshlab.PercentageValue, pymeshlab.PureValue (or AbsoluteValue) or float
        ``PercentageValue(p)``: ``p`` percent of ``diagonal``, as MeshLab; ``PureValue(r)`` or a
        number: the radius ``r`` itself (MeshLab's own filter refuses a plain number here).
        The value objects hold a single-precision float; a Python float is used exactly.
    diagonal : float
        Length of the bounding-box diagonal of the cloud.

    Returns
    -------
    float
        The radius, positive and finite.

    Raises
    ------
    AlphaShapeFilterError
        Another type, or a radius that is not positive and finite.

    Examples
    --------
    >>> import pymeshlab
    >>> absolute_alpha(pymeshlab.PercentageValue(5.0), diagonal=10.0)
    0.5
    >>> absolute_alpha(pymeshlab.PureValue(0.3), diagonal=10.0)  # single precision
    0.30000001192092896
    >>> absolute_alpha(0.3, diagonal=10.0)
    0.3
    """
    if isinstance(alpha, PercentageValue):  # the default, before pymeshlab was imported
        alpha = pymeshlab.PercentageValue(alpha.value())
    absolute = tuple(getattr(pymeshlab, n) for n in ("PureValue", "AbsoluteValue")
                     if hasattr(pymeshlab, n))
    if isinstance(alpha, pymeshlab.PercentageValue):
        radius = float(alpha.value()) / 100.0 * float(diagonal)
        what = f"PercentageValue({alpha.value():g}) of the bounding-box diagonal {diagonal:g}"
    elif isinstance(alpha, absolute):
        radius = float(alpha.value())
        what = f"{type(alpha).__name__}({radius:g})"
    elif isinstance(alpha, numbers.Real) and not isinstance(alpha, bool):
        radius = float(alpha)
        what = repr(alpha)
    else:
        raise _filter_error()(
            "alpha must be pymeshlab.PercentageValue (percent of the bounding-box diagonal), "
            f"pymeshlab.PureValue or a number (a radius), got {type(alpha).__name__}")
    if not (math.isfinite(radius) and radius > 0):
        raise _filter_error()(f"alpha must be a positive radius, got {what} = {radius!r}")
    return radius


def _choice(value: str, choices: tuple[str, ...], name: str) -> str:
    if value not in choices:
        raise _filter_error()(f"{name} must be one of {choices}, got {value!r}")
    return value


def _mode(mode: str | None, filtering: str | None) -> Mode:
    """Our ``mode`` from ``mode=`` or MeshLab's ``filtering=`` (both given: they must agree)."""
    from_filtering = None
    if filtering is not None:
        from_filtering = FILTERING.get(filtering)
        if from_filtering is None:
            raise _filter_error()(
                f"filtering must be one of {tuple(FILTERING)} (MeshLab's names), got "
                f"{filtering!r}")
    if mode is None:
        return "general" if from_filtering == "general" else "regularized"
    _choice(mode, MODES, "mode")
    if from_filtering is not None and from_filtering != mode:
        raise _filter_error()(
            f"mode={mode!r} and filtering={filtering!r} disagree; give one of them")
    return "general" if mode == "general" else "regularized"


F = TypeVar("F", bound=Callable[..., Any])


def _pymeshlab_call(fn: F) -> F:
    """Make a filter answer a wrong call as pymeshlab's filters do: an unknown or positional
    parameter raises ``PyMeshLabException`` (our :class:`AlphaShapeFilterError`) with
    pymeshlab's message, instead of Python's ``TypeError``."""
    sig = inspect.signature(fn)
    name = fn.__name__

    @functools.wraps(fn)
    def call(*args: Any, **kwargs: Any) -> Any:
        for key in kwargs:
            if key not in sig.parameters or key == "ms":
                raise _filter_error()(
                    f"Parameter {key} not found for filter {name}. Please check the "
                    f"documentation (pymeshlab.print_filter_parameter_list({name!r}) after "
                    "meshlab_filter.register()).")
        if len(args) > 1:
            raise _filter_error()(
                f"{name} takes its parameters by name only, as pymeshlab's filters "
                f"(got {len(args) - 1} positional)")
        return fn(*args, **kwargs)

    return call  # type: ignore[return-value]


# ---------------------------------------------------------------------- the current cloud
@dataclass(frozen=True)
class _Cloud:
    """The current mesh of a MeshSet, read once."""

    mesh: Any  # pymeshlab.Mesh (a reference into the MeshSet)
    mesh_id: int
    points: NDArray[np.float64]
    diagonal: float


def _current_cloud(ms: Any, filter_name: str) -> _Cloud:
    if not isinstance(ms, pymeshlab.MeshSet):
        raise TypeError(f"{filter_name} works on a pymeshlab.MeshSet, got {type(ms).__name__}")
    if ms.mesh_number() == 0:
        raise _filter_error()(
            f"{filter_name}: the MeshSet has no current mesh; load a point cloud first, e.g. "
            "ms.load_new_mesh('scan.ply') or ms.add_mesh(pymeshlab.Mesh(points))")
    try:
        mesh = ms.current_mesh()
        mesh_id = int(ms.current_mesh_id())
    except pymeshlab.PyMeshLabException as exc:
        raise _filter_error()(f"{filter_name}: the MeshSet has no current mesh ({exc})"
                                    ) from None
    points = points_from_object(mesh)
    bad = np.flatnonzero(~np.isfinite(points).all(axis=1))
    if len(bad):
        raise _filter_error()(
            f"{filter_name}: the current mesh '{mesh.label()}' (id {mesh_id}) has "
            f"{len(bad)} vertices with NaN or infinite coordinates (first: vertex "
            f"{int(bad[0])}, {points[bad[0]].tolist()}); remove them first, e.g. rebuild "
            "the mesh from the finite rows of ms.current_mesh().vertex_matrix()")
    if len(points) < 4:
        raise _filter_error()(
            f"{filter_name}: a 3D alpha shape needs at least 4 vertices, the current mesh "
            f"'{mesh.label()}' (id {mesh_id}) has {len(points)}")
    diagonal = float(np.linalg.norm(points.max(axis=0) - points.min(axis=0)))
    return _Cloud(mesh, mesh_id, points, diagonal)


def _digest(cloud: _Cloud) -> str:
    """Key of a cloud: its coordinates and the per-vertex data the spectrum carries over."""
    h = hashlib.blake2b(digest_size=16)
    h.update(np.ascontiguousarray(cloud.points).tobytes())
    mesh = cloud.mesh
    h.update(np.ascontiguousarray(mesh.vertex_normal_matrix()).tobytes())
    if mesh.has_vertex_color():
        h.update(np.ascontiguousarray(mesh.vertex_color_matrix()).tobytes())
    return h.hexdigest()


def _spectrum(cloud: _Cloud, backend: str, filter_name: str) -> AlphaSpectrum:
    key = (backend, _digest(cloud))
    spec = _CACHE.get(key)
    if spec is not None:
        _CACHE.move_to_end(key)
        log.debug("%s: reusing the spectrum of this cloud", filter_name)
        return spec
    start = time.perf_counter()
    try:
        spec = AlphaSpectrum(cloud.mesh, backend=backend)  # type: ignore[arg-type]
    except ValueError as exc:
        raise _filter_error()(f"{filter_name}: {exc}") from exc
    log.info("%s: spectrum of %d points (%s) in %.2f s", filter_name, spec.n_points,
             spec.backend, time.perf_counter() - start)
    _CACHE[key] = spec
    while len(_CACHE) > CACHE_SIZE:
        _CACHE.popitem(last=False)
    return spec


def clear_cache() -> None:
    """Forget the kept spectrum (frees its memory; the next filter call triangulates again)."""
    _CACHE.clear()


def _shape(ms: Any, alpha: Any, backend: str, filter_name: str) -> tuple[_Cloud, AlphaShape]:
    cloud = _current_cloud(ms, filter_name)
    radius = absolute_alpha(alpha, diagonal=cloud.diagonal)
    return cloud, _spectrum(cloud, backend, filter_name).at(radius)


def _percent(radius: float, diagonal: float) -> float:
    return 100.0 * radius / diagonal if diagonal > 0 else math.inf


def _measures(cloud: _Cloud, shape: AlphaShape, mesh: TriangleMesh) -> dict[str, Any]:
    topo = mesh.topology
    return {
        "alpha": shape.alpha,
        "alpha_percentage": _percent(shape.alpha, cloud.diagonal),
        "mesh_volume": shape.volume,
        "surface_area": mesh.area,
        "singular_area": shape.singular_area,
        "alpha_shape_components": shape.n_components,
        "isolated_points": shape.n_isolated,
        "betti_numbers": shape.betti,
        "euler_characteristic": shape.euler_characteristic,
        "vertices_number": mesh.n_vertices,
        "faces_number": mesh.n_faces,
        "singular_faces_number": int(np.count_nonzero(mesh.face_class == State.SINGULAR)),
        "connected_components_number": int(topo["connected_components"]),
        "boundary_edges": int(topo["boundary_edges"]),
        "non_two_manifold_edges": int(topo["non_manifold_edges"]),
        "non_two_manifold_vertices": int(topo["non_manifold_vertices"]),
        "is_mesh_two_manifold": bool(mesh.is_manifold),
        "is_watertight": bool(mesh.is_watertight),
        "is_winding_consistent": bool(mesh.is_winding_consistent),
        "backend": shape.spectrum.backend,
    }


# ---------------------------------------------------------------------- the filters
@_pymeshlab_call
def generate_alphashape3d(
    ms: Any, *, alpha: Any = _DEFAULT, mode: Mode | None = None,
    manifold: bool = True, backend: Backend = "auto", name: str | None = None,
    filtering: str | None = None,
) -> dict[str, Any]:
    """Alpha Shape 3D (Edelsbrunner–Mücke): add the boundary of the alpha shape of the current
    mesh's vertices as a new layer and make it current.

    The pymeshlab counterpart of ``ms.generate_alpha_shape(alpha=..., filtering="Alpha
    Shape")``, with the Edelsbrunner–Mücke definition: the regular triangles of the alpha
    complex, wound outward, exact input coordinates, no unreferenced vertices.

    Parameters
    ----------
    ms : pymeshlab.MeshSet
        Its current mesh (a point cloud, or a mesh whose vertices are used) is the input.
    alpha : pymeshlab.PercentageValue, pymeshlab.PureValue or float
        ``PercentageValue(p)``: a radius of ``p`` percent of the current mesh's bounding-box
        diagonal (MeshLab's convention and default, 1 %). ``PureValue(r)`` or ``r``: the radius.
        Both value objects store single precision (as MeshLab); a float is used exactly.
    mode : {"regularized", "general"}, optional
        ``"regularized"`` (the default): the boundary of the solid (regular triangles);
        ``"general"``: also the singular triangles (sheets of no thickness).
    manifold : bool
        Split vertices and edges where the solid pinches, so that the layer is two-manifold.
    backend : {"auto", "scipy", "cgal"}
        Who triangulates (see ``AlphaSpectrum``).
    name : str, optional
        Label of the new layer; default ``"Alpha Shape 3D (alpha=<radius>)"``.
    filtering : {"Alpha Shape", "Alpha Complex"}, optional
        MeshLab's vocabulary for ``mode`` (``generate_alpha_shape(filtering=...)``):
        ``"Alpha Shape"`` is ``mode="regularized"``, ``"Alpha Complex"`` is
        ``mode="general"``. Note that MeshLab's own default is ``"Alpha Complex"``; ours
        stays ``"regularized"`` (``docs/defaults.md``).

    Returns
    -------
    dict
        ``mesh_id`` (the new layer), ``source_mesh_id``, ``alpha`` (the radius used),
        ``alpha_percentage``, ``mesh_volume`` (volume of the solid: the union of the shape's
        tetrahedra, equal to the layer's enclosed volume when it is closed),
        ``surface_area`` (of the layer's faces), ``singular_area``,
        ``alpha_shape_components`` (components of the alpha shape, isolated points not
        counted), ``isolated_points``, ``betti_numbers`` (b0, b1, b2),
        ``euler_characteristic``, ``vertices_number``, ``faces_number``,
        ``singular_faces_number``, and of the layer as ``get_topological_measures`` names them:
        ``connected_components_number``, ``boundary_edges``, ``non_two_manifold_edges``,
        ``non_two_manifold_vertices``, ``is_mesh_two_manifold``; also ``is_watertight``,
        ``is_winding_consistent``, ``backend``.

    Raises
    ------
    AlphaShapeFilterError
        (a ``pymeshlab.PyMeshLabException`` and a ``ValueError``) No current mesh, fewer than
        4 (distinct) vertices, all vertices coplanar, NaN coordinates, a bad parameter.

    Notes
    -----
    The new layer's per-face quality is each face's entry alpha (the smallest alpha at which
    it is in the complex), its per-vertex quality the vertex's component id (0 = the
    component with most points); vertex normals and colours of the input are carried over.
    The layer gets no transformation matrix (as MeshLab's own filter); coordinates are the
    current mesh's ``vertex_matrix()``.

    References
    ----------
    H. Edelsbrunner and E. P. Mücke, Three-dimensional alpha shapes, ACM Trans. Graph. 13(1),
    1994, https://doi.org/10.1145/174462.156635.

    Examples
    --------
    >>> import numpy as np, pymeshlab
    >>> from meshlab_filter import generate_alphashape3d
    >>> grid = np.stack(np.meshgrid(*[np.arange(4.0)] * 3), -1).reshape(-1, 3)
    >>> ms = pymeshlab.MeshSet()
    >>> ms.add_mesh(pymeshlab.Mesh(grid), "grid")
    >>> out = generate_alphashape3d(ms, alpha=pymeshlab.PureValue(1.0), backend="scipy")
    >>> out["mesh_volume"], out["is_watertight"], ms.current_mesh().face_number()
    (27.0, True, 108)
    """
    chosen = _mode(mode, filtering)
    start = time.perf_counter()
    cloud, shape = _shape(ms, alpha, backend, "generate_alphashape3d")
    mesh = shape.mesh(mode=chosen, manifold=bool(manifold))
    if mesh.n_faces == 0:
        log.warning("generate_alphashape3d: the alpha shape at alpha=%g has no faces; try a "
                    "larger alpha (get_alphashape3d_optimal_alpha)", shape.alpha)
    label = name if name is not None else f"Alpha Shape 3D (alpha={shape.alpha:.6g})"
    add_to_meshset(ms, mesh, label, set_as_current=True)
    out = {"mesh_id": int(ms.current_mesh_id()), "source_mesh_id": cloud.mesh_id}
    out.update(_measures(cloud, shape, mesh))
    log.info("generate_alphashape3d: %d faces at alpha=%g (%.3g %% of the diagonal) in %.2f s",
             mesh.n_faces, shape.alpha, out["alpha_percentage"], time.perf_counter() - start)
    return out


@_pymeshlab_call
def get_alphashape3d_measures(
    ms: Any, *, alpha: Any = _DEFAULT, mode: Mode | None = None,
    manifold: bool = True, backend: Backend = "auto", filtering: str | None = None,
) -> dict[str, Any]:
    """Measures of the alpha shape of the current mesh's vertices, without adding a layer.

    Same parameters (``filtering`` included) and the same dict as
    :func:`generate_alphashape3d` (without ``mesh_id``); the MeshSet is not changed.

    Examples
    --------
    >>> import numpy as np, pymeshlab
    >>> from meshlab_filter import get_alphashape3d_measures
    >>> grid = np.stack(np.meshgrid(*[np.arange(4.0)] * 3), -1).reshape(-1, 3)
    >>> ms = pymeshlab.MeshSet()
    >>> ms.add_mesh(pymeshlab.Mesh(grid), "grid")
    >>> m = get_alphashape3d_measures(ms, alpha=pymeshlab.PureValue(1.0), backend="scipy")
    >>> m["mesh_volume"], m["betti_numbers"], ms.mesh_number()
    (27.0, (1, 0, 0), 1)
    """
    chosen = _mode(mode, filtering)
    cloud, shape = _shape(ms, alpha, backend, "get_alphashape3d_measures")
    out = {"source_mesh_id": cloud.mesh_id}
    out.update(_measures(cloud, shape, shape.mesh(mode=chosen, manifold=bool(manifold))))
    return out


def _set_vertex_quality(ms: Any, cloud: _Cloud, values: NDArray[np.float64]) -> None:
    """Write per-vertex quality on the current mesh in place (pymeshlab has no setter): a
    temporary layer carrying ``values`` on the same coordinates (and transformation matrix)
    hands them over with MeshLab's vertex attribute transfer, then is deleted. Checked by
    reading the quality back."""
    target = cloud.mesh_id
    matrix = np.array(cloud.mesh.transform_matrix(), dtype=np.float64)
    ms.add_mesh(pymeshlab.Mesh(cloud.points, v_scalar_array=values),
                "alphashape3d quality (temporary)", set_as_current=True)
    source = int(ms.current_mesh_id())
    try:
        if not np.array_equal(matrix, np.eye(4)):  # the transfer compares placed coordinates
            ms.set_matrix(transformmatrix=matrix, freeze=False)
        ms.transfer_attributes_per_vertex(
            sourcemesh=source, targetmesh=target, vertexsampling=True, colortransfer=False,
            qualitytransfer=True, upperbound=pymeshlab.PercentageValue(0.01))
    finally:
        ms.set_current_mesh(source)
        ms.delete_current_mesh()
        ms.set_current_mesh(target)
    got = ms.current_mesh().vertex_scalar_array()
    if not np.array_equal(got, values):
        raise _filter_error()(
            "compute_alphashape3d_classification: MeshLab's attribute transfer did not hand "
            f"over the quality exactly ({int(np.count_nonzero(got != values))} vertices differ)")


@_pymeshlab_call
def compute_alphashape3d_classification(
    ms: Any, *, alpha: Any = _DEFAULT, quality: Quality = "state",
    backend: Backend = "auto",
) -> dict[str, Any]:
    """Classify every vertex of the current mesh at ``alpha`` and write it as vertex quality.

    Parameters
    ----------
    ms : pymeshlab.MeshSet
    alpha : pymeshlab.PercentageValue, pymeshlab.PureValue or float
        As in :func:`generate_alphashape3d`.
    quality : {"state", "component"}
        What the per-vertex quality becomes: ``"state"``, the Edelsbrunner–Mücke class of the
        vertex (1 singular: on no regular face, e.g. isolated; 2 regular: on the boundary of the
        shape; 3 interior), or ``"component"``, its component id (0 = the component with most
        points, -1 = isolated).
    backend : {"auto", "scipy", "cgal"}

    Returns
    -------
    dict
        ``alpha``, ``alpha_percentage``, ``singular_vertices``, ``regular_vertices``,
        ``interior_vertices``, ``isolated_points``, ``alpha_shape_components``, and the arrays
        ``vertex_state`` (uint8, shape (n,)) and ``vertex_component`` (int64, shape (n,)).

    Notes
    -----
    Select with pymeshlab afterwards, e.g. the boundary points:
    ``ms.compute_selection_by_scalar_per_vertex(minq=2, maxq=2)``. The current mesh stays the
    current one; nothing else of it changes.

    Examples
    --------
    >>> import numpy as np, pymeshlab
    >>> from meshlab_filter import compute_alphashape3d_classification
    >>> grid = np.stack(np.meshgrid(*[np.arange(4.0)] * 3), -1).reshape(-1, 3)
    >>> ms = pymeshlab.MeshSet()
    >>> ms.add_mesh(pymeshlab.Mesh(grid), "grid")
    >>> c = compute_alphashape3d_classification(ms, alpha=1.0, backend="scipy")
    >>> c["interior_vertices"], c["regular_vertices"]
    (8, 56)
    """
    _choice(quality, QUALITIES, "quality")
    cloud, shape = _shape(ms, alpha, backend, "compute_alphashape3d_classification")
    state = np.asarray(shape.vertices.state)
    comp = np.asarray(shape.components)
    values = (state if quality == "state" else comp).astype(np.float64)
    _set_vertex_quality(ms, cloud, values)
    return {
        "alpha": shape.alpha,
        "alpha_percentage": _percent(shape.alpha, cloud.diagonal),
        "singular_vertices": int(np.count_nonzero(state == State.SINGULAR)),
        "regular_vertices": int(np.count_nonzero(state == State.REGULAR)),
        "interior_vertices": int(np.count_nonzero(state == State.INTERIOR)),
        "isolated_points": shape.n_isolated,
        "alpha_shape_components": shape.n_components,
        "vertex_state": state,
        "vertex_component": comp,
    }


@_pymeshlab_call
def get_alphashape3d_optimal_alpha(
    ms: Any, *, n_components: int = 1, backend: Backend = "auto",
) -> dict[str, Any]:
    """The smallest alpha that leaves no vertex of the current mesh outside the solid and
    gives at most ``n_components`` solid components (CGAL's ``find_optimal_alpha``).

    Returns
    -------
    dict
        ``alpha`` (a radius: pass it to the other filters as the plain float ``d["alpha"]``;
        ``pymeshlab.PureValue`` would round it to single precision, possibly below the
        critical radius it sits just above),
        ``alpha_percentage`` (of the bounding-box diagonal), ``n_components`` (as asked),
        ``alpha_enclosing_all`` and ``alpha_enclosing_all_percentage`` (the smallest alpha at
        which no vertex is singular).

    Examples
    --------
    >>> import numpy as np, pymeshlab
    >>> from meshlab_filter import get_alphashape3d_optimal_alpha
    >>> grid = np.stack(np.meshgrid(*[np.arange(4.0)] * 3), -1).reshape(-1, 3)
    >>> ms = pymeshlab.MeshSet()
    >>> ms.add_mesh(pymeshlab.Mesh(grid), "grid")
    >>> d = get_alphashape3d_optimal_alpha(ms, backend="scipy")
    >>> round(d["alpha"], 6)
    0.866025
    """
    name = "get_alphashape3d_optimal_alpha"
    if isinstance(n_components, bool) or not isinstance(n_components, numbers.Integral) or \
            n_components < 1:
        raise _filter_error()(f"n_components must be an integer >= 1, got {n_components!r}")
    cloud = _current_cloud(ms, name)
    spec = _spectrum(cloud, backend, name)
    best = spec.optimal_alpha(int(n_components))
    enclosing = spec.alpha_enclosing_all()
    return {
        "alpha": best,
        "alpha_percentage": _percent(best, cloud.diagonal),
        "n_components": int(n_components),
        "alpha_enclosing_all": enclosing,
        "alpha_enclosing_all_percentage": _percent(enclosing, cloud.diagonal),
    }
