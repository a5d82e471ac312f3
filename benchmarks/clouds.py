"""The synthetic clouds every benchmark measures on, generated one way (seeded)."""

from __future__ import annotations

import numpy as np

__all__ = ["cloud", "KINDS"]

KINDS = ("cube", "sphere", "shell")


def cloud(kind: str, n: int, seed: int = 0) -> np.ndarray:
    """``n`` points: uniform in the unit cube, uniform on the unit sphere, or on a shell of
    relative thickness 1e-6 around it (nearly cospherical: qhull's worst case)."""
    rng = np.random.default_rng(seed)
    if kind == "cube":
        return rng.random((n, 3))
    if kind not in KINDS:
        raise ValueError(f"unknown cloud {kind!r}: one of {KINDS}")
    p = rng.normal(size=(n, 3))
    p /= np.linalg.norm(p, axis=1, keepdims=True)
    if kind == "shell":
        p *= 1.0 + 1e-6 * rng.random((n, 1))
    return p
