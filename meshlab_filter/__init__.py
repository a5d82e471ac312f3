"""meshlab_filter: the Edelsbrunner–Mücke 3D alpha shape as pymeshlab filters.

Filters take a ``pymeshlab.MeshSet`` and work on its current mesh, in pymeshlab's conventions
(``generate_*`` adds a layer, ``compute_*`` writes quality, ``get_*`` returns a dict;
``alpha`` as ``pymeshlab.PercentageValue`` of the bounding-box diagonal or ``PureValue``, a
radius). Importing patches nothing; :func:`register` makes them ``MeshSet`` methods.

Public API
----------
generate_alphashape3d                 add the alpha shape's boundary as a new layer
compute_alphashape3d_classification   per-vertex class (or component) as vertex quality
get_alphashape3d_measures             volume, area, components, Betti numbers, flags
get_alphashape3d_optimal_alpha        the smallest alpha enclosing every point
register / unregister / registered    attach / detach them (MeshSet methods, apply_filter, search)
print_parameters                      their parameters, as print_filter_parameter_list
absolute_alpha                        the radius meant by a PercentageValue / PureValue
AlphaShapeFilterError                 raised on bad input (a PyMeshLabException and ValueError)
clear_cache                           forget the kept spectrum of the last cloud

MeshLab's GUI and ``.mlx`` scripts cannot call these (pymeshlab loads compiled plugins only):
``ms.save_filter_script`` does not record them; save the layer
(``ms.save_current_mesh("shape.ply")``) and open the file in MeshLab. Defaults and why they
differ from MeshLab's own filter: ``docs/defaults.md``.
"""

from typing import Any

from . import filters as _filters
from .filters import (
    FILTERING,
    absolute_alpha,
    clear_cache,
    compute_alphashape3d_classification,
    generate_alphashape3d,
    get_alphashape3d_measures,
    get_alphashape3d_optimal_alpha,
    require_pymeshlab,
)
from .registry import FILTERS, print_parameters, register, registered, unregister

__all__ = [
    "generate_alphashape3d", "compute_alphashape3d_classification",
    "get_alphashape3d_measures", "get_alphashape3d_optimal_alpha",
    "register", "unregister", "registered", "FILTERS",
    "absolute_alpha", "AlphaShapeFilterError", "clear_cache", "require_pymeshlab",
    "print_parameters", "FILTERING",
]


def __getattr__(name: str) -> Any:
    """``AlphaShapeFilterError`` subclasses ``pymeshlab.PyMeshLabException``: it is made, and
    pymeshlab imported, on first use (``import meshlab_filter`` does not import pymeshlab)."""
    if name in ("AlphaShapeFilterError", "DEFAULT_ALPHA"):
        return getattr(_filters, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
