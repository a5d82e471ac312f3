"""The backend contract: the one typed container of tables every backend returns.

A backend gets unique points ``(u, 3)`` and returns a :class:`SpectrumTables`; the facade
(:class:`~alphashape3d_plugins.spectrum.AlphaSpectrum`) calls :meth:`SpectrumTables.validate`
once where the backend hands the tables over, and from then on trusts them. Indices are rows of
the unique points the backend was given (``0 .. u-1``; ``-1`` means "none"). Interval names:
``rho`` is the radius of the simplex's smallest circumsphere, ``mu`` / ``Mu`` the ends of the
interval where it is on the boundary (Edelsbrunner & Mücke 1994, Table I; R's ``rhoT``, ``muT``,
``MuT``); see docs/concepts.md.

Index dtype (a contract change, issue 14; before it every index column was int64): every
index column is **int32** when each count (unique points ``u``, cells ``T``, triangles ``F``,
edges ``E``) is at most :data:`INDEX32_MAX_COUNT` (``2**31 - 1``), else **int64**; all index
columns of one set of tables share the dtype :func:`index_dtype` gives. Int32 halves the
index columns (the tables of 1e6 uniform points: 1.85 -> 1.25 GiB). Code that computes keys
from indices (``a * n + b``, ``4 * cell + col``) must widen first: NumPy 2 keeps
``int32_array * python_int`` in int32 and wraps;
:func:`alphashape3d_plugins.util.arrays.pair_key` and ``flat_index`` do it. The context manager
:func:`wide_indices` forces int64 (the tests compare both).
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from contextvars import ContextVar
from dataclasses import dataclass, fields
from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = ["SpectrumTables", "ContractError", "FIELDS", "INDEX32_MAX_COUNT", "index_dtype",
           "wide_indices", "forced_wide"]

#: The largest count (points, cells, triangles, edges) for which index columns are int32.
INDEX32_MAX_COUNT = int(np.iinfo(np.int32).max)
_WIDE: ContextVar[bool] = ContextVar("alphashape3d_plugins_wide_indices", default=False)


def forced_wide() -> bool:
    """True inside :func:`wide_indices`."""
    return _WIDE.get()


@contextmanager
def wide_indices(wide: bool = True) -> Iterator[None]:
    """Within the block, backends build int64 index columns even where int32 would do.

    For tests and for callers that want one dtype whatever the size; the results are the same
    (tests/test_index_dtype.py compares every downstream result of both).
    """
    token = _WIDE.set(bool(wide))
    try:
        yield
    finally:
        _WIDE.reset(token)


def index_dtype(*counts: int) -> type[np.signedinteger]:
    """The index dtype of tables with these counts: ``np.int32`` when every count is at most
    :data:`INDEX32_MAX_COUNT` (and :func:`wide_indices` is not in force), else ``np.int64``."""
    if forced_wide() or max((int(c) for c in counts), default=0) > INDEX32_MAX_COUNT:
        return np.int64
    return np.int32


class ContractError(RuntimeError):
    """A backend returned tables that break the contract (a bug in the backend, not in the
    user's input)."""


#: field name -> (dtype kind, shape as a tuple of symbols: T cells, F triangles, E edges,
#: u unique points, or a fixed width).
FIELDS: dict[str, tuple[str, tuple[Any, ...]]] = {
    "tetra_vertices": ("i", ("T", 4)),
    "tetra_neighbors": ("i", ("T", 4)),
    "tetra_rho": ("f", ("T",)),
    "tetra_volume": ("f", ("T",)),
    "triangle_vertices": ("i", ("F", 3)),
    "triangle_tetra": ("i", ("F", 2)),
    "triangle_opposite": ("i", ("F", 2)),
    "triangle_on_hull": ("b", ("F",)),
    "triangle_attached": ("b", ("F",)),
    "triangle_rho": ("f", ("F",)),
    "triangle_mu": ("f", ("F",)),
    "triangle_Mu": ("f", ("F",)),
    "edge_vertices": ("i", ("E", 2)),
    "edge_on_hull": ("b", ("E",)),
    "edge_attached": ("b", ("E",)),
    "edge_rho": ("f", ("E",)),
    "edge_mu": ("f", ("E",)),
    "edge_Mu": ("f", ("E",)),
    "vertex_on_hull": ("b", ("u",)),
    "vertex_mu": ("f", ("u",)),
    "vertex_Mu": ("f", ("u",)),
}
_DTYPES: dict[str, Any] = {"f": np.float64, "b": np.bool_}  # "i": index_dtype(counts)


@dataclass(frozen=True, eq=False)
class SpectrumTables:
    """Every simplex of the Delaunay complex of ``u`` unique points and its alpha interval.

    Attributes
    ----------
    All index columns have one dtype, :func:`index_dtype` of ``(u, T, F, E)``: int32 up to
    ``2**31 - 1`` of each, int64 beyond (or inside :func:`wide_indices`).

    tetra_vertices : ndarray of int32 or int64, shape (T, 4)
        Unique-point rows of every cell, positively oriented (``det(p1-p0, p2-p0, p3-p0) > 0``).
    tetra_neighbors : ndarray of int32 or int64, shape (T, 4)
        Cell across the face opposite each vertex, -1 on the hull.
    tetra_rho : ndarray of float64, shape (T,)
        Circumradius (flat cells: a stand-in radius that cannot create a surface).
    tetra_volume : ndarray of float64, shape (T,)
        Volume ``|det(p1 - p0, p2 - p0, p3 - p0)| / 6`` in double, from coordinates local to a
        vertex of the cell (the backends agree to rounding; flat cells: about 0).
    triangle_vertices : ndarray of int32 or int64, shape (F, 3)
        Unique-point rows, ascending in each row.
    triangle_tetra, triangle_opposite : ndarray of int32 or int64, shape (F, 2)
        The one or two incident cells and the vertex of each opposite the triangle; column 1
        is -1 on the hull.
    triangle_on_hull, triangle_attached : ndarray of bool, shape (F,)
    triangle_rho, triangle_mu, triangle_Mu : ndarray of float64, shape (F,)
        ``rho <= mu <= Mu``.
    edge_vertices : ndarray of int32 or int64, shape (E, 2)
        Unique-point rows, ascending in each row.
    edge_on_hull, edge_attached : ndarray of bool, shape (E,)
    edge_rho, edge_mu, edge_Mu : ndarray of float64, shape (E,)
        ``rho <= mu <= Mu``.
    vertex_on_hull : ndarray of bool, shape (u,)
    vertex_mu, vertex_Mu : ndarray of float64, shape (u,)
        ``mu <= Mu`` for every vertex of an edge; a point in no edge (merged by qhull, or
        unused by given cells) has ``mu = inf``, ``Mu = 0``.
    """

    tetra_vertices: NDArray[np.signedinteger[Any]]
    tetra_neighbors: NDArray[np.signedinteger[Any]]
    tetra_rho: NDArray[np.float64]
    tetra_volume: NDArray[np.float64]
    triangle_vertices: NDArray[np.signedinteger[Any]]
    triangle_tetra: NDArray[np.signedinteger[Any]]
    triangle_opposite: NDArray[np.signedinteger[Any]]
    triangle_on_hull: NDArray[np.bool_]
    triangle_attached: NDArray[np.bool_]
    triangle_rho: NDArray[np.float64]
    triangle_mu: NDArray[np.float64]
    triangle_Mu: NDArray[np.float64]
    edge_vertices: NDArray[np.signedinteger[Any]]
    edge_on_hull: NDArray[np.bool_]
    edge_attached: NDArray[np.bool_]
    edge_rho: NDArray[np.float64]
    edge_mu: NDArray[np.float64]
    edge_Mu: NDArray[np.float64]
    vertex_on_hull: NDArray[np.bool_]
    vertex_mu: NDArray[np.float64]
    vertex_Mu: NDArray[np.float64]

    @classmethod
    def from_mapping(cls, tables: Any) -> SpectrumTables:
        """From a mapping of arrays (the compiled kernel returns a dict); missing or extra
        keys raise :class:`ContractError`."""
        got = set(dict(tables))
        want = set(FIELDS)
        if got != want:
            raise ContractError(f"backend tables: missing {sorted(want - got)}, "
                                f"unexpected {sorted(got - want)}")
        return cls(**{k: tables[k] for k in FIELDS})

    def as_dict(self) -> dict[str, NDArray]:
        """The fields as a plain dict."""
        return {f.name: getattr(self, f.name) for f in fields(self)}

    def validate(self, n_points: int) -> SpectrumTables:
        """Check dtypes, shapes, index ranges and ``rho <= mu <= Mu``; return ``self``.

        Linear in the size of the tables, a few percent of building them. Raises
        :class:`ContractError` naming the first field that breaks the contract.
        """
        sizes = {"T": len(self.tetra_vertices), "F": len(self.triangle_vertices),
                 "E": len(self.edge_vertices), "u": int(n_points)}
        dtypes = dict(_DTYPES, i=index_dtype(*sizes.values()))
        for name, (kind, shape) in FIELDS.items():
            arr = getattr(self, name)
            if not isinstance(arr, np.ndarray) or arr.dtype != dtypes[kind]:
                raise ContractError(f"{name}: expected {np.dtype(dtypes[kind])}, got "
                                    f"{getattr(arr, 'dtype', type(arr).__name__)}")
            want = tuple(sizes.get(s, s) for s in shape)
            if arr.shape != want:
                raise ContractError(f"{name}: expected shape {want}, got {arr.shape}")
        n, n_tet = sizes["u"], sizes["T"]
        _in_range("tetra_vertices", self.tetra_vertices, 0, n)
        _in_range("triangle_vertices", self.triangle_vertices, 0, n)
        _in_range("edge_vertices", self.edge_vertices, 0, n)
        _in_range("triangle_opposite", self.triangle_opposite, -1, n)
        _in_range("tetra_neighbors", self.tetra_neighbors, -1, n_tet)
        _in_range("triangle_tetra", self.triangle_tetra, -1, n_tet)
        if n_tet and self.triangle_tetra[:, 0].min() < 0:
            raise ContractError("triangle_tetra: column 0 must name a cell")
        for simplex in ("triangle", "edge"):
            rho, mu, Mu = (getattr(self, f"{simplex}_{k}") for k in ("rho", "mu", "Mu"))
            if not ((rho <= mu).all() and (mu <= Mu).all()):  # False for NaN too
                raise ContractError(f"{simplex}: rho <= mu <= Mu is broken (or NaN)")
        if np.isnan(self.tetra_rho).any():
            raise ContractError("tetra_rho: NaN")
        if n_tet and not self.tetra_volume.min() >= 0:  # also NaN
            raise ContractError("tetra_volume: negative (or NaN)")
        used = np.isfinite(self.vertex_mu)
        if (self.vertex_mu[used] > self.vertex_Mu[used]).any():
            raise ContractError("vertex: mu <= Mu is broken")
        return self


def _in_range(name: str, arr: NDArray[np.signedinteger], lo: int, hi: int) -> None:
    if not arr.size:
        return
    if lo == 0:  # one pass: negative values are >= 2**31 (2**63) as unsigned
        bad = int(arr.view(np.dtype(f"u{arr.dtype.itemsize}")).max()) >= hi
    else:
        bad = int(arr.min()) < lo or int(arr.max()) >= hi
    if bad:
        raise ContractError(f"{name}: indices outside {lo} .. {hi - 1}")
