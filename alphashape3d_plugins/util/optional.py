"""The one helper for optional imports, used by the core, ``open3d_ext`` and ``meshlab_filter``.

Its ``ImportError`` tells "not installed" from "installed but failed to import" (a missing
shared library, a binary built for another numpy) and names the ``pip install`` of the extra,
as pyvista's optional readers do.
"""

from __future__ import annotations

import importlib
import importlib.util
from types import ModuleType

__all__ = ["require", "installed"]


def installed(module: str) -> bool:
    """True when ``module``'s top-level package can be found (nothing is imported)."""
    top = module.split(".", 1)[0]
    try:
        return importlib.util.find_spec(top) is not None
    except (ImportError, ValueError):  # ``sys.modules[top] is None`` or a broken parent
        return False


def require(module: str, *, extra: str) -> ModuleType:
    """Import an optional library on use, or raise an ``ImportError`` that says what to do.

    Parameters
    ----------
    module : str
        Module to import, e.g. ``"open3d"`` or ``"pymeshlab"``.
    extra : str
        The package extra that installs it (``pip install "alphashape3d-plugins[<extra>]"``).

    Returns
    -------
    module
        The imported module.

    Raises
    ------
    ImportError
        ``"<module> is not installed"`` when it cannot be found, or ``"<module> is installed
        but failed to import"`` (with the original error chained) when importing it raises,
        e.g. a missing shared library or a binary built for another numpy. Both name the
        ``pip install`` command of the extra.

    Examples
    --------
    >>> np = require("numpy", extra="core")
    >>> np.__name__
    'numpy'
    """
    hint = f'pip install "alphashape3d-plugins[{extra}]"'
    if not installed(module):
        raise ImportError(
            f"{module} is not installed; this feature needs it: {hint}", name=module)
    try:
        return importlib.import_module(module)
    except Exception as exc:  # noqa: BLE001  any failure inside the library's own import
        raise ImportError(
            f"{module} is installed but failed to import ({type(exc).__name__}: {exc}); "
            f"reinstalling it may help: {hint}", name=module) from exc
