"""Opt-in, reversible replacement of open3d's ``TriangleMesh.create_from_point_cloud_alpha_shape``.

open3d's Python classes are pybind11 types, which accept new class attributes: the original
``staticmethod`` object is kept and put back by :func:`uninstall`. Importing ``open3d_ext``
patches nothing.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator
from typing import Any

from alphashape3d_plugins.util.optional import require

from ._shapes import create_from_point_cloud_alpha_shape

__all__ = ["install", "uninstall", "is_installed", "installed", "open3d_alpha_shape"]

NAME = "create_from_point_cloud_alpha_shape"
_original: Any = None


def _patched(pcd: Any, alpha: float, tetra_mesh: Any = None, pt_map: Any = None,
             **kwargs: Any) -> Any:
    return create_from_point_cloud_alpha_shape(pcd, alpha, tetra_mesh, pt_map, **kwargs)


_patched.__doc__ = ("open3d_ext's alpha shape, installed in place of open3d's (see "
                    "open3d_ext.create_from_point_cloud_alpha_shape; open3d_ext.uninstall() "
                    "restores the original).\n\n" + (create_from_point_cloud_alpha_shape.__doc__
                                                     or ""))
_PATCH = staticmethod(_patched)


def _cls() -> Any:
    return require("open3d", extra="open3d").geometry.TriangleMesh


def install() -> None:
    """Make ``o3d.geometry.TriangleMesh.create_from_point_cloud_alpha_shape`` call
    :func:`open3d_ext.create_from_point_cloud_alpha_shape` (same arguments, plus the keywords
    ``mode``, ``manifold``, ``backend``). Idempotent; undo with :func:`uninstall`."""
    global _original
    cls = _cls()
    if _original is None:
        _original = cls.__dict__[NAME]
    setattr(cls, NAME, _PATCH)


def uninstall() -> None:
    """Put open3d's own function back (no-op when not installed)."""
    global _original
    if _original is None:
        return
    setattr(_cls(), NAME, _original)
    _original = None


def is_installed() -> bool:
    """True while :func:`install` is in effect."""
    return _cls().__dict__.get(NAME) is _PATCH


@contextlib.contextmanager
def installed() -> Iterator[None]:
    """Context manager: :func:`install` inside the block, the previous state after it."""
    was = is_installed()
    install()
    try:
        yield
    finally:
        if not was:
            uninstall()


def open3d_alpha_shape(pcd: Any, alpha: float, tetra_mesh: Any = None,
                       pt_map: Any = None) -> Any:
    """open3d's own built-in alpha shape, also while :func:`install` is in effect."""
    fn = (_original if _original is not None else _cls().__dict__[NAME]).__func__
    if tetra_mesh is None:
        return fn(pcd, alpha)
    return fn(pcd, alpha, tetra_mesh, pt_map)
