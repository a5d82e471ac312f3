"""Pictures, offscreen (extra ``plot``; ``pyvista`` for 3D rendering): shapes, membership,
spectrum, classes.

Every function draws on a new :class:`matplotlib.figure.Figure` with the Agg canvas (no
pyplot, no window, no global state), saves it when ``path`` is given and returns it.
:func:`plot_shape` renders the mesh with pyvista (VTK, offscreen: a depth buffer, so the
occlusion is right, and the full mesh) when pyvista is installed and can render
(``engine="auto"``), and puts the image on the figure; otherwise matplotlib draws the mesh
face by face with flat shading (its painter's algorithm can misorder overlapping faces):
beyond ``max_faces`` faces the mesh is decimated first (vertex clustering on a grid) and
the title says how many faces were drawn, so a 1e6-triangle mesh takes seconds, not minutes.
"""

from __future__ import annotations

import contextlib
import logging
import os
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from .choose import spectrum_curves, spectrum_range
from .convert import to_pyvista
from .convert.neutral import component_colors
from .mesh import TriangleMesh
from .tables import INTERIOR, REGULAR, SINGULAR
from .util.files import atomic_write
from .util.optional import installed, require

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from .shape import AlphaShape
    from .spectrum import AlphaSpectrum

__all__ = ["plot_shape", "plot_membership", "plot_spectrum", "plot_classes", "decimate",
           "spectrum_curves", "spectrum_range", "component_colors", "MAX_FACES",
           "render_pyvista", "ENGINES"]

log = logging.getLogger(__name__)

#: Default largest number of faces drawn; larger meshes are decimated first.
MAX_FACES = 50_000
ENGINES = ("auto", "pyvista", "matplotlib")
_LIGHT = np.array([0.4, -0.5, 0.77])


def _figure(figsize: tuple[float, float]) -> Figure:
    require("matplotlib", extra="plot")
    # matplotlib is imported on use (a host library): the core must import without it
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=figsize, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def _save(fig: Figure, path: str | os.PathLike[str] | None, dpi: int) -> None:
    if path is not None:
        with atomic_write(path, "wb") as fh:
            fig.savefig(fh, format="png", dpi=dpi)


def _as_mesh(obj: Any, mode: str = "regularized") -> TriangleMesh:
    return obj.mesh(mode=mode) if hasattr(obj, "spectrum") else obj


def decimate(vertices: NDArray[np.float64], faces: NDArray[np.int64], max_faces: int
             ) -> tuple[NDArray[np.float64], NDArray[np.int64], NDArray[np.int64]]:
    """Vertex-clustering decimation to at most ``max_faces`` faces (for drawing only).

    Vertices are snapped to a grid whose cell grows until few enough faces remain; faces that
    collapse are dropped and duplicates merged.

    Returns
    -------
    vertices : ndarray, shape (V', 3)
    faces : ndarray of int64, shape (F', 3)
    kept : ndarray of int64, shape (F',)
        The input face each output face comes from (to carry colours over).
    """
    f = np.asarray(faces, dtype=np.int64)
    v = np.asarray(vertices, dtype=np.float64)
    if len(f) <= max_faces:
        return v, f, np.arange(len(f))
    lo = v.min(axis=0)
    extent = float(np.ptp(v, axis=0).max()) or 1.0
    cells = max(int(np.sqrt(max_faces / 2.0)), 4)
    for _ in range(40):  # a few grid sizes; each pass is vectorized
        ijk = np.minimum(np.floor((v - lo) * (cells / extent)).astype(np.int64), cells)
        key = (ijk[:, 0] * (cells + 1) + ijk[:, 1]) * (cells + 1) + ijk[:, 2]
        _, cluster = np.unique(key, return_inverse=True)
        n_clusters = int(cluster.max()) + 1
        g = cluster[f]
        ok = (g[:, 0] != g[:, 1]) & (g[:, 1] != g[:, 2]) & (g[:, 0] != g[:, 2])
        srt = np.sort(g[ok], axis=1)
        order = np.lexsort((srt[:, 2], srt[:, 1], srt[:, 0]))
        s_o = srt[order]
        first = np.r_[True, (s_o[1:] != s_o[:-1]).any(axis=1)] if len(s_o) else s_o[:, 0] > 0
        kept = np.flatnonzero(ok)[np.sort(order[first])]
        if len(kept) <= max_faces:
            centre = np.zeros((n_clusters, 3))
            np.add.at(centre, cluster, v)
            centre /= np.bincount(cluster, minlength=n_clusters)[:, None]
            return centre, cluster[f[kept]], kept
        cells = max(int(cells * min(0.9, np.sqrt(max_faces / len(kept)))), 2)
    raise RuntimeError("decimation did not converge")  # pragma: no cover


def _view_vector(elev: float, azim: float) -> NDArray[np.float64]:
    e, a = np.radians(elev), np.radians(azim)
    return np.array([np.cos(e) * np.cos(a), np.cos(e) * np.sin(a), np.sin(e)])


def _draw_mesh(ax: Any, mesh: TriangleMesh, *, max_faces: int, elev: float, azim: float,
               face_alpha: float = 1.0, colors: NDArray[np.float64] | None = None
               ) -> tuple[int, int, bool]:
    """Draw a mesh on 3D axes; returns (faces drawn, faces in the mesh, decimated)."""
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    v = np.asarray(mesh.vertices)
    f = np.asarray(mesh.faces)
    labels = np.asarray(mesh.face_component)
    rgb = component_colors(labels) if colors is None else np.asarray(colors)
    total = len(f)
    if total == 0:
        return 0, 0, False
    n = mesh.face_normals
    # Back faces of the (outward) regular boundary are hidden anyway: skip them.
    if face_alpha >= 1.0:
        front = (n @ _view_vector(elev, azim) > 0) | (mesh.face_class != REGULAR)
        f, rgb, n = f[front], rgb[front], n[front]
    decimated = len(f) > max_faces
    if decimated:
        v, f, kept = decimate(v, f, max_faces)
        rgb = rgb[kept]
        tri = v[f]
        n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
        n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-300)
    light = _LIGHT / np.linalg.norm(_LIGHT)
    shade = 0.35 + 0.65 * np.abs(n @ light)
    rgba = np.c_[np.clip(rgb * shade[:, None], 0, 1), np.full(len(f), face_alpha)]
    # Edges in the face colour hide the antialiasing seams between faces.
    coll = Poly3DCollection(v[f], facecolors=rgba, edgecolors=rgba if face_alpha >= 1 else
                            "none", linewidths=0.3 if face_alpha >= 1 else 0)
    ax.add_collection3d(coll)
    return len(f), total, decimated


def _frame(ax: Any, pts: NDArray[np.float64], elev: float, azim: float) -> None:
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    centre, half = (lo + hi) / 2, max(float((hi - lo).max()) / 2, 1e-12)
    ax.set_xlim(centre[0] - half, centre[0] + half)
    ax.set_ylim(centre[1] - half, centre[1] + half)
    ax.set_zlim(centre[2] - half, centre[2] + half)
    ax.set_box_aspect((1, 1, 1), zoom=1.35)
    ax.view_init(elev=elev, azim=azim)
    ax.set_axis_off()


def _engine(engine: str) -> str:
    if engine not in ENGINES:
        raise ValueError(f"engine must be one of {ENGINES}, got {engine!r}")
    if engine == "auto":
        return "pyvista" if installed("pyvista") else "matplotlib"
    return engine


def render_pyvista(mesh: TriangleMesh, *, elev: float = 30, azim: float = -60,
                   window_size: tuple[int, int] = (660, 550)) -> NDArray[np.uint8]:
    """The mesh rendered offscreen by pyvista (VTK), coloured by face component.

    Returns
    -------
    ndarray of uint8, shape (height, width, 3)

    Raises
    ------
    ImportError
        pyvista is not installed.
    RuntimeError
        VTK cannot render here (no offscreen OpenGL).
    """
    pv = require("pyvista", extra="pyvista")
    poly = to_pyvista(mesh, color_by="component")
    # VTK logs "bad X server connection" to stderr without a display, then renders offscreen
    # anyway (EGL/OSMesa): noise a user cannot act on, so VTK's log is off while we render.
    quiet = pv.vtk_verbosity("off") if hasattr(pv, "vtk_verbosity") else contextlib.nullcontext()
    with quiet:
        return _render(pv, mesh, poly, elev, azim, window_size)


def _render(pv: Any, mesh: TriangleMesh, poly: Any, elev: float, azim: float,
            window_size: tuple[int, int]) -> NDArray[np.uint8]:
    plotter = pv.Plotter(off_screen=True, window_size=list(window_size))
    try:
        plotter.set_background("white")
        if mesh.n_faces:
            plotter.add_mesh(poly, scalars=np.asarray(poly.cell_data["colors"]),
                             preference="cell", rgb=True, lighting=True, smooth_shading=False)
            centre = np.asarray(poly.center)
            radius = max(float(np.ptp(np.asarray(mesh.vertices), axis=0).max()), 1e-12)
            plotter.camera.focal_point = centre
            plotter.camera.position = centre + 3.0 * radius * _view_vector(elev, azim)
            plotter.camera.up = (0.0, 0.0, 1.0)
            plotter.reset_camera()
        img = plotter.screenshot(return_img=True)
    except Exception as exc:  # noqa: BLE001  VTK/OpenGL failures have many types
        raise RuntimeError(f"pyvista could not render offscreen ({exc})") from exc
    finally:
        plotter.close()
    return np.asarray(img, dtype=np.uint8)[..., :3]


def plot_shape(shape: AlphaShape | TriangleMesh, path: str | os.PathLike[str] | None = None,
               *, mode: str = "regularized", max_faces: int | None = None, elev: float = 30,
               azim: float = -60, title: str | None = None, dpi: int = 110,
               figsize: tuple[float, float] = (6, 5), engine: str = "auto") -> Figure:
    """The boundary of an alpha shape, coloured by component (a PNG when ``path`` is given).

    Parameters
    ----------
    shape : AlphaShape or TriangleMesh
        An AlphaShape is meshed with ``mode`` (manifold repair on).
    max_faces : int, optional
        Draw at most this many faces (decimated by vertex clustering beyond). Default: all
        faces with pyvista, :data:`MAX_FACES` with matplotlib.
    engine : {"auto", "pyvista", "matplotlib"}
        ``"auto"``: pyvista offscreen when it is installed and can render, else matplotlib.
    """
    mesh = _as_mesh(shape, mode)
    used = _engine(engine)
    labels = np.asarray(mesh.face_component)
    n_comp = len(np.unique(labels[labels >= 0]))
    head = title or (f"alpha {mesh.alpha:g}" if mesh.alpha is not None else "mesh")
    total = mesh.n_faces
    fig = _figure(figsize)
    image = None
    if used == "pyvista":
        drawn, decimated = total, False
        pic = mesh
        if max_faces is not None and total > max_faces:
            v, f, kept = decimate(mesh.vertices, mesh.faces, max_faces)
            pic = TriangleMesh(v, f, face_component=labels[kept])
            drawn, decimated = len(f), True
        try:
            image = render_pyvista(pic, elev=elev, azim=azim,
                                   window_size=(int(figsize[0] * dpi), int(figsize[1] * dpi)))
        except RuntimeError as exc:
            if engine == "pyvista":
                raise
            log.warning("%s; drawing with matplotlib instead", exc)
    if image is not None:
        ax = fig.add_subplot()
        ax.imshow(image)
        ax.set_axis_off()
    else:
        ax = fig.add_subplot(projection="3d")
        drawn, total, decimated = _draw_mesh(
            ax, mesh, max_faces=MAX_FACES if max_faces is None else max_faces, elev=elev,
            azim=azim)
        pts = np.asarray(mesh.vertices) if len(mesh.vertices) else np.zeros((1, 3))
        _frame(ax, pts, elev, azim)
    note = f"{total} faces"
    if decimated:
        note += f", decimated to {drawn} for the picture"
        log.info("%s: drew %d of %d faces (decimated for the picture)", head, drawn, total)
    fig.suptitle(f"{head}: {n_comp} component(s), {note}", fontsize=10)
    _save(fig, path, dpi)
    return fig


def plot_membership(shapes: list[AlphaShape], queries: NDArray[np.float64],
                    inside: list[NDArray[np.bool_]],
                    path: str | os.PathLike[str] | None = None, *, max_faces: int = 20_000,
                    elev: float = 35, azim: float = -50, dpi: int = 110,
                    title: str | None = None) -> Figure:
    """Query points inside (filled) and outside (hollow) each shape, over the translucent
    shape: one panel per shape (the paper's Figure 7 for points on a line)."""
    q = np.asarray(queries, dtype=np.float64).reshape(-1, 3)
    fig = _figure((5.0 * len(shapes), 4.8))
    for k, (shape, ins) in enumerate(zip(shapes, inside, strict=True)):
        ax = fig.add_subplot(1, len(shapes), k + 1, projection="3d")
        mesh = shape.mesh()
        _draw_mesh(ax, mesh, max_faces=max_faces, elev=elev, azim=azim, face_alpha=0.12,
                   colors=np.tile([0.45, 0.55, 0.7], (len(mesh.faces), 1)))
        ins = np.asarray(ins, dtype=bool)
        ax.scatter(*q[ins].T, s=22, c="#d62728", depthshade=False,
                   label=f"inside ({int(ins.sum())})")
        ax.scatter(*q[~ins].T, s=22, facecolors="none", edgecolors="#1f77b4", linewidths=1.0,
                   depthshade=False, label=f"outside ({int((~ins).sum())})")
        _frame(ax, np.vstack([mesh.vertices, q]), elev, azim)
        ax.set_title(f"alpha {shape.alpha:g}", fontsize=10)
        ax.legend(loc="lower left", fontsize=8, frameon=False)
    if title:
        fig.suptitle(title, fontsize=10)
    _save(fig, path, dpi)
    return fig


def plot_spectrum(spectrum: AlphaSpectrum, path: str | os.PathLike[str] | None = None, *,
                  marks: dict[str, float] | None = None, samples: int = 200, dpi: int = 110,
                  title: str | None = None) -> Figure:
    """Volume, number of components and Betti numbers against alpha (log scale), with the
    chosen alphas ``marks`` ({label: alpha}) drawn as vertical lines."""
    marks = dict(marks or {})
    c = spectrum_curves(spectrum, samples=samples, alphas=list(marks.values()) or None)
    a = c["alpha"]
    fig = _figure((6.4, 7.0))
    axes = fig.subplots(3, 1, sharex=True)
    axes[0].plot(a, c["volume"], color="#1f77b4")
    axes[0].set_ylabel("volume")
    axes[1].plot(a, c["n_components"], color="#ff7f0e", drawstyle="steps-post")
    axes[1].set_yscale("symlog", linthresh=1)
    axes[1].set_ylabel("components")
    for j, (name, col) in enumerate(zip(("b0", "b1", "b2"), ("#2ca02c", "#d62728", "#9467bd"),
                                                   strict=True)):
        axes[2].plot(a, c["betti"][:, j], label=name, color=col, drawstyle="steps-post")
    axes[2].set_yscale("symlog", linthresh=1)
    axes[2].set_ylabel("Betti numbers")
    axes[2].legend(fontsize=8, frameon=False)
    axes[2].set_xscale("log")
    axes[2].set_xlabel("alpha (radius)")
    for ax in axes:
        ax.grid(True, which="major", alpha=0.3)
        for k, value in enumerate(marks.values()):
            ax.axvline(value, color="k", ls="--" if k % 2 == 0 else ":", lw=0.9)
    for label, value in marks.items():
        axes[0].annotate(label, (value, 1.0), xycoords=("data", "axes fraction"),
                         xytext=(3, -12), textcoords="offset points", fontsize=8)
    fig.suptitle(title or f"alpha spectrum of {spectrum.n_points} points", fontsize=10)
    _save(fig, path, dpi)
    return fig


def plot_classes(shape: AlphaShape, path: str | os.PathLike[str] | None = None, *,
                 elev: float = 25, azim: float = -65, dpi: int = 110,
                 title: str | None = None) -> Figure:
    """The Edelsbrunner–Mücke classes at one alpha: regular triangles (the boundary of the
    solid), singular triangles (sheets), singular edges (strands) and singular vertices
    (isolated points); interior simplices are not drawn."""
    from mpl_toolkits.mplot3d.art3d import Line3DCollection, Poly3DCollection

    pts = shape.points
    fig = _figure((6.4, 5.2))
    ax = fig.add_subplot(projection="3d")
    tri_state = shape.triangles.state
    tv = shape.triangles.vertices
    light = _LIGHT / np.linalg.norm(_LIGHT)
    for state, rgb, label, alpha in ((REGULAR, (0.35, 0.55, 0.85), "regular triangles", 0.55),
                                     (SINGULAR, (1.0, 0.6, 0.1), "singular triangles", 0.9)):
        rows = tv[tri_state == state]
        if not len(rows):
            continue
        t = pts[rows]
        n = np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0])
        n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-300)
        shade = 0.45 + 0.55 * np.abs(n @ light)
        rgba = np.c_[np.clip(np.outer(shade, rgb), 0, 1), np.full(len(t), alpha)]
        ax.add_collection3d(Poly3DCollection(t, facecolors=rgba, edgecolors=(0, 0, 0, 0.15),
                                             linewidths=0.2, label=f"{label} ({len(t)})"))
    edges = shape.edges.vertices[shape.edges.state == SINGULAR]
    if len(edges):
        ax.add_collection3d(Line3DCollection(pts[edges], colors="#d62728", linewidths=1.6,
                                             label=f"singular edges ({len(edges)})"))
    lonely = np.flatnonzero(shape.vertices.state == SINGULAR)
    if len(lonely):
        ax.scatter(*pts[lonely].T, s=18, c="k", depthshade=False,
                   label=f"singular vertices ({len(lonely)})")
    n_solid = int(np.count_nonzero(shape.tetrahedra.state == INTERIOR))
    _frame(ax, pts, elev, azim)
    ax.legend(loc="upper left", fontsize=8, frameon=False)
    fig.suptitle(title or f"classes at alpha {shape.alpha:g} ({n_solid} interior tetrahedra)",
                 fontsize=10)
    _save(fig, path, dpi)
    return fig
