"""Helpers shared by the test modules (import them from here, not from conftest).

- :data:`ROOT`, :data:`DATA`, :data:`TORI`: the repository, ``tests/data`` and the R reference
  case (``ASH3D_REFERENCE`` names another folder holding ``tori4000/``);
- :class:`RReference`: R alphashape3d 1.3.2's complete output on the paper's tori;
- :func:`row_index`: match simplex rows by their sorted vertex tuples (R's row order is not ours);
- :func:`states_by_vertices`: the class of every simplex keyed by its sorted vertex tuple;
- :func:`fibonacci_sphere`: points on the unit sphere, cospherical to rounding;
- :func:`subprocess_env`: the environment of a child interpreter (ours, plus the tree on
  ``PYTHONPATH`` and no ``__pycache__`` written into the tree).
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
DATA = Path(__file__).resolve().parent / "data"
REFERENCE = Path(os.environ.get("ASH3D_REFERENCE", DATA))
TORI = REFERENCE / "tori4000"


class RReference:
    """R alphashape3d 1.3.2's complete output on the paper's tori (see ``tori4000/README.md``).

    ``rref["tetra"]`` etc. are R's matrices (1-based point indices), ``rref.meta`` the JSON
    (columns, alphas, per-alpha volumes and component sizes).
    """

    def __init__(self, folder: Path = TORI) -> None:
        self.arrays = np.load(folder / "r_output.npz")
        self.meta = json.loads((folder / "r_output.json").read_text())
        self.points = np.load(folder / "points.npy")
        self.queries = np.load(folder / "queries.npy")
        self.alphas = self.meta["alpha"]

    def __getitem__(self, key: str) -> np.ndarray:
        return self.arrays[key]


def row_index(ours: np.ndarray, theirs: np.ndarray) -> np.ndarray:
    """For every row of ``theirs`` (vertex tuples), the row of ``ours`` with the same sorted
    tuple; -1 where none. Vectorized through a lexicographic search."""
    a = np.sort(np.asarray(ours, dtype=np.int64), axis=1)
    b = np.sort(np.asarray(theirs, dtype=np.int64), axis=1)
    k = a.shape[1]
    base = max(int(a.max(initial=0)), int(b.max(initial=0))) + 1
    key_a = np.zeros(len(a), dtype=object) if base ** k >= 2**62 else np.zeros(len(a), np.int64)
    key_b = np.zeros(len(b), dtype=key_a.dtype)
    for j in range(k):
        key_a = key_a * base + a[:, j]
        key_b = key_b * base + b[:, j]
    order = np.argsort(key_a)
    pos = np.searchsorted(key_a[order], key_b)
    pos = np.minimum(pos, len(a) - 1)
    found = key_a[order][pos] == key_b
    return np.where(found, order[pos], -1)


def states_by_vertices(spec: Any, alpha: float) -> dict[str, dict[tuple[int, ...], int]]:
    """The state of every tetrahedron, triangle and edge of ``spec.at(alpha)``, keyed by its
    sorted vertex tuple (independent of the row order of the tables)."""
    s = spec.at(alpha)
    out = {}
    for name in ("tetrahedra", "triangles", "edges"):
        t = getattr(s, name)
        keys = map(tuple, np.sort(t.vertices, axis=1).tolist())
        out[name] = dict(zip(keys, t.state.tolist(), strict=True))
    return out


def fibonacci_sphere(n: int) -> np.ndarray:
    """n points on the unit sphere, cospherical to rounding."""
    i = np.arange(n) + 0.5
    phi = np.arccos(1 - 2 * i / n)
    theta = np.pi * (1 + 5**0.5) * i
    return np.c_[np.cos(theta) * np.sin(phi), np.sin(theta) * np.sin(phi), np.cos(phi)]


def subprocess_env(**extra: str) -> dict[str, str]:
    """The environment for a child interpreter: this one's (never a from-scratch one), with the
    tree first on ``PYTHONPATH``, no bytecode written, and ``extra`` on top."""
    path = os.pathsep.join(p for p in (str(ROOT), os.environ.get("PYTHONPATH", "")) if p)
    return dict(os.environ, PYTHONPATH=path, PYTHONDONTWRITEBYTECODE="1", **extra)
