"""The host registry: the ONE place that decides which host library an object comes from, and
what each host's adapter does in each direction.

Every adapter module (``convert/open3d.py``, ``trimesh.py``, ``pymeshlab.py``, ``pyvista.py``)
ends with one :class:`Host` entry; ``convert/__init__.py`` registers them in one line. Nothing
else in the package (the input door, the front ends, ``convert()``) tests module names or
branches on a host name: they call :func:`host_of` / :func:`get`. Adding a host is one new
adapter module plus its name in that line (see ``docs/convert.md``).

No host library is imported here: an object is recognised by the top-level module of its type
(``open3d.cpu.pybind.geometry.PointCloud`` -> ``"open3d"``), so recognising it costs nothing
and works whether or not the other hosts are installed.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..mesh import TriangleMesh

__all__ = ["Host", "register", "registered", "get", "host_of", "is_host_object",
           "supported_types"]


@dataclass(frozen=True)
class Host:
    """One host library's adapter, split by direction.

    Attributes
    ----------
    name : str
        What users pass as ``convert(..., to=name)``.
    extra : str
        The pip extra that installs the library (``pip install "alphashape3d-plugins[extra]"``).
    modules : tuple of str
        Top-level modules whose objects belong to this host (``("open3d",)``).
    types : str
        The supported object types, for error messages ("an open3d PointCloud / ...").
    to_mesh, to_cloud : callable
        To host: ``f(mesh: TriangleMesh, **options) -> host object`` for a mesh with faces and
        for a point cloud (a neutral mesh read from a cloud).
    from_object : callable
        From host: ``f(obj) -> TriangleMesh`` (a cloud gives a mesh with no faces and
        ``extra["point_cloud"] = True``).
    points : callable
        From host: ``f(obj) -> ndarray of float64, shape (n, 3)``, the input door's cloud.
    """

    name: str
    extra: str
    modules: tuple[str, ...]
    types: str
    to_mesh: Callable[..., Any]
    to_cloud: Callable[..., Any]
    from_object: Callable[[Any], TriangleMesh]
    points: Callable[[Any], NDArray[np.float64]]

    def owns(self, obj: Any) -> bool:
        """True when ``obj``'s type is defined in one of :attr:`modules`."""
        top = (type(obj).__module__ or "").split(".", 1)[0]
        return top in self.modules


_REGISTRY: dict[str, Host] = {}


def register(*hosts: Host) -> dict[str, Host]:
    """Add ``hosts`` to the registry (a later entry of the same name replaces the earlier);
    return the registry (read it, do not change it)."""
    for host in hosts:
        _REGISTRY[host.name] = host
    return _REGISTRY


def registered() -> tuple[str, ...]:
    """Names of the registered hosts, in registration order."""
    return tuple(_REGISTRY)


def get(name: str) -> Host:
    """The registered host ``name``.

    Raises
    ------
    ValueError
        An unknown name (the message lists the registered ones and ``"neutral"``).
    """
    try:
        return _REGISTRY[name]
    except KeyError:
        raise ValueError(f"to must be one of {(*_REGISTRY, 'neutral')}, got {name!r}") from None


def host_of(obj: Any) -> Host | None:
    """The host ``obj`` comes from, or None (a neutral mesh, an array, anything else)."""
    if isinstance(obj, (np.ndarray, TriangleMesh, list, tuple)):
        return None
    for host in _REGISTRY.values():
        if host.owns(obj):
            return host
    return None


def is_host_object(obj: Any) -> bool:
    """True for an object of a registered host library."""
    return host_of(obj) is not None


def supported_types() -> str:
    """The supported object types, in words (for error messages)."""
    return ", ".join(["an alphashape3d_plugins TriangleMesh",
                      *(h.types for h in _REGISTRY.values())])
