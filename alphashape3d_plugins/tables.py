"""The simplex tables of a spectrum and the Edelsbrunner–Mücke classification at one alpha."""

from __future__ import annotations

import enum
from dataclasses import dataclass, fields
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .util.arrays import readonly

#: The tables' index columns: int32, or int64 past 2**31 - 1 of any count (one dtype per
#: spectrum; ``backends.contract.index_dtype``). Widen before arithmetic that can pass 2**31
#: (``util.arrays.pair_key``, ``flat_index``).
IndexArray = NDArray[np.signedinteger[Any]]

__all__ = [
    "State", "EXTERIOR", "SINGULAR", "REGULAR", "INTERIOR", "R_CODES",
    "TetrahedronTable", "TriangleTable", "EdgeTable", "VertexTable",
    "classify_tetrahedra", "classify_faces", "classify_vertices",
]


class State(enum.IntEnum):
    """Edelsbrunner–Mücke class of a simplex at one alpha; nondecreasing in alpha.

    R alphashape3d's ``fc:`` codes differ: see :data:`R_CODES`.
    """

    EXTERIOR = 0
    SINGULAR = 1
    REGULAR = 2
    INTERIOR = 3


EXTERIOR, SINGULAR, REGULAR, INTERIOR = State

#: Our state -> R's code. Tetrahedra: 1 in / 0 out; triangles and edges: 0 exterior,
#: 3 singular, 2 regular, 1 interior; vertices: 3 singular, 2 regular, 1 interior.
R_CODES = np.array([0, 3, 2, 1], dtype=np.int8)


class _Table:
    def __post_init__(self) -> None:
        for f in fields(self):  # type: ignore[arg-type]
            object.__setattr__(self, f.name, readonly(getattr(self, f.name)))

    def __len__(self) -> int:
        return len(getattr(self, fields(self)[0].name))  # type: ignore[arg-type]

    def as_dict(self) -> dict[str, NDArray]:
        """The fields as a plain dict of (read-only) arrays."""
        return {f.name: getattr(self, f.name) for f in fields(self)}  # type: ignore[arg-type]


@dataclass(frozen=True, eq=False)
class TetrahedronTable(_Table):
    """Delaunay tetrahedra.

    Index columns of every table are int32 while each count (points, cells, triangles,
    edges) is at most 2**31 - 1, else int64: see docs/concepts.md, "Index dtypes".

    Attributes
    ----------
    vertices : ndarray of int32 or int64, shape (T, 4)
        Input point indices (0-based), positively oriented.
    neighbors : ndarray of int32 or int64, shape (T, 4)
        Row of the cell across the face opposite each vertex; -1 on the convex hull.
    rho : ndarray of float64, shape (T,)
        Circumradius (R's ``rhoT``). The cell is in the shape for ``alpha > rho``.
    """

    vertices: IndexArray
    neighbors: IndexArray
    rho: NDArray[np.float64]

    @property
    def low(self) -> NDArray[np.float64]:
        """Entry alpha (= ``rho``)."""
        return self.rho


@dataclass(frozen=True, eq=False)
class TriangleTable(_Table):
    """Delaunay triangles and their intervals.

    Attributes
    ----------
    vertices : ndarray of int32 or int64, shape (F, 3)
        Input point indices, ascending in each row.
    tetrahedra : ndarray of int32 or int64, shape (F, 2)
        Incident tetrahedra (rows of the tetrahedron table); the second is -1 on the hull.
    opposite : ndarray of int32 or int64, shape (F, 2)
        The vertex of each incident tetrahedron opposite the triangle (-1 where none).
    on_hull : ndarray of bool, shape (F,)
        Triangle of the convex hull (R's ``on.ch``).
    attached : ndarray of bool, shape (F,)
        An opposite vertex lies strictly inside the triangle's smallest circumsphere.
    rho, mu, Mu : ndarray of float64, shape (F,)
        Circumradius; min and max circumradius of the incident tetrahedra (R's ``rhoT``,
        ``muT``, ``MuT``; E–M's rho_T, mu_T, Mu_T).
    """

    vertices: IndexArray
    tetrahedra: IndexArray
    opposite: IndexArray
    on_hull: NDArray[np.bool_]
    attached: NDArray[np.bool_]
    rho: NDArray[np.float64]
    mu: NDArray[np.float64]
    Mu: NDArray[np.float64]

    @property
    def low(self) -> NDArray[np.float64]:
        """Entry alpha: ``rho`` if unattached, else ``mu``."""
        return np.where(self.attached, self.mu, self.rho)


@dataclass(frozen=True, eq=False)
class EdgeTable(_Table):
    """Delaunay edges and their intervals (fields as :class:`TriangleTable`; ``vertices``
    (E, 2); ``rho`` is half the length; ``mu``/``Mu`` over the incident triangles)."""

    vertices: IndexArray
    on_hull: NDArray[np.bool_]
    attached: NDArray[np.bool_]
    rho: NDArray[np.float64]
    mu: NDArray[np.float64]
    Mu: NDArray[np.float64]

    @property
    def low(self) -> NDArray[np.float64]:
        """Entry alpha: ``rho`` if unattached, else ``mu``."""
        return np.where(self.attached, self.mu, self.rho)


@dataclass(frozen=True, eq=False)
class VertexTable(_Table):
    """One row per input point.

    Attributes
    ----------
    twin : ndarray of int32 or int64, shape (n,)
        The input point whose answers this one shares: itself, or the first copy of a
        duplicate (exact, or closer than qhull's precision).
    on_hull : ndarray of bool, shape (n,)
    mu, Mu : ndarray of float64, shape (n,)
        A vertex is singular (isolated) for ``alpha <= mu``, regular above, and interior
        above ``Mu`` unless on the hull.
    """

    twin: IndexArray
    on_hull: NDArray[np.bool_]
    mu: NDArray[np.float64]
    Mu: NDArray[np.float64]


def classify_tetrahedra(rho: NDArray[np.float64], alpha: float) -> NDArray[np.uint8]:
    """INTERIOR where ``alpha > rho``, else EXTERIOR."""
    return np.where(alpha > rho, np.uint8(INTERIOR), np.uint8(EXTERIOR))


def classify_faces(on_hull: NDArray[np.bool_], attached: NDArray[np.bool_],
                   rho: NDArray[np.float64], mu: NDArray[np.float64],
                   Mu: NDArray[np.float64], alpha: float) -> NDArray[np.uint8]:
    """States of triangles or edges at ``alpha`` (Edelsbrunner & Mücke 1994, Table I).

    SINGULAR if unattached and ``rho < alpha <= mu``; REGULAR if ``mu < alpha <= Mu``, or on
    the hull and ``alpha > mu``; INTERIOR if not on the hull and ``alpha > Mu``; else EXTERIOR.
    R uses ``alpha < mu`` and ``alpha < Mu``: the two differ only at alpha exactly equal to
    ``mu`` or ``Mu``, where R's rule drops the simplex to EXTERIOR for that single value
    (states would not be monotone in alpha); ours keeps the state from just below.
    """
    state = np.zeros(len(rho), dtype=np.uint8)
    state[~attached & (rho < alpha)] = SINGULAR
    state[mu < alpha] = REGULAR
    state[~on_hull & (alpha > Mu)] = INTERIOR
    return state


def classify_vertices(on_hull: NDArray[np.bool_], mu: NDArray[np.float64],
                      Mu: NDArray[np.float64], alpha: float) -> NDArray[np.uint8]:
    """SINGULAR for ``alpha <= mu``, REGULAR above, INTERIOR if not on hull and ``alpha > Mu``."""
    state = np.full(len(mu), SINGULAR, dtype=np.uint8)
    state[mu < alpha] = REGULAR
    state[~on_hull & (alpha > Mu)] = INTERIOR
    return state
