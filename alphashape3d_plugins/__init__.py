"""alphashape3d-plugins: Edelsbrunner–Mücke 3D alpha shapes for open3d, pymeshlab and trimesh.

The core needs numpy and scipy only; ecosystem adapters import their library on use.

Public API
----------
AlphaSpectrum   every simplex of the Delaunay complex and its alpha interval, computed once
AlphaShape      the shape at one alpha (``AlphaSpectrum.at``): measures, queries, meshes
alpha_shape     one-shot ``AlphaSpectrum(points).at(alpha)``
TriangleMesh    the neutral boundary mesh
State           EXTERIOR, SINGULAR, REGULAR, INTERIOR
check_alpha     validate one alpha (a positive finite radius), as every entry point does
"""

from ._validate import check_alpha, check_alphas
from ._version import __version__
from .backends import kernel_available
from .mesh import TriangleMesh
from .shape import AlphaShape, alpha_shape
from .spectrum import AlphaSpectrum
from .tables import (
    EXTERIOR,
    INTERIOR,
    R_CODES,
    REGULAR,
    SINGULAR,
    EdgeTable,
    State,
    TetrahedronTable,
    TriangleTable,
    VertexTable,
)

__all__ = [
    "AlphaSpectrum", "AlphaShape", "alpha_shape", "TriangleMesh", "State",
    "EXTERIOR", "SINGULAR", "REGULAR", "INTERIOR", "R_CODES",
    "TetrahedronTable", "TriangleTable", "EdgeTable", "VertexTable", "kernel_available",
    "check_alpha", "check_alphas",
    "__version__",
]
