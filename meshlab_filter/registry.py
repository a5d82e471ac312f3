"""Opt-in: attach the filters to ``pymeshlab.MeshSet`` so that ``ms.generate_alphashape3d()``
works like a native filter. Importing this package never patches anything.

pymeshlab itself makes its filters ``MeshSet`` methods by ``setattr`` on the (pybind11) class
at import, so the class accepts new attributes; :func:`register` does the same for ours and
refuses to replace a name the class already has.

Registered on ``pymeshlab.MeshSet`` (the default), our filters are also reachable through
pymeshlab's own entry points, which :func:`register` wraps (and :func:`unregister` restores):
``ms.apply_filter("generate_alphashape3d", ...)``, ``pymeshlab.filter_list()``,
``pymeshlab.search("alpha")``, ``pymeshlab.print_filter_list()`` and
``pymeshlab.print_filter_parameter_list("generate_alphashape3d")``. What cannot be: MeshLab's
GUI and ``.mlx`` filter scripts (``ms.save_filter_script``) know only compiled plugins, so a
saved script does not record our filters (``docs/meshlab.md``).
"""

from __future__ import annotations

import inspect
from collections.abc import Callable
from typing import Any

from .filters import (
    compute_alphashape3d_classification,
    generate_alphashape3d,
    get_alphashape3d_measures,
    get_alphashape3d_optimal_alpha,
    require_pymeshlab,
)

__all__ = ["FILTERS", "register", "unregister", "registered", "print_parameters"]

#: The filters :func:`register` attaches, by method name.
FILTERS: dict[str, Callable[..., dict[str, Any]]] = {
    f.__name__: f for f in (generate_alphashape3d, compute_alphashape3d_classification,
                            get_alphashape3d_measures, get_alphashape3d_optimal_alpha)
}


def _summary(fn: Callable[..., Any]) -> str:
    return (inspect.getdoc(fn) or "").split("\n\n", 1)[0].replace("\n", " ")


def print_parameters(name: str) -> None:
    """Print the parameters of our filter ``name`` as
    ``pymeshlab.print_filter_parameter_list`` prints those of MeshLab's."""
    fn = FILTERS[name]
    print(f"{name} filter (meshlab_filter) - {_summary(fn)}")
    print(f"{name} filter - list of parameter names:")
    for p in inspect.signature(fn).parameters.values():
        if p.name == "ms":
            continue
        default = p.default
        shown = (f"{type(default).__name__}({default.value():g})" if hasattr(default, "value")
                 else repr(default))
        annotation = p.annotation if isinstance(p.annotation, str) else getattr(
            p.annotation, "__name__", str(p.annotation))
        print(f"\t{p.name} : {annotation} = {shown}")


#: pymeshlab functions wrapped while registered on pymeshlab.MeshSet: name -> original
_ORIGINALS: dict[str, Any] = {}


def _apply_filter(self: Any, filter_name: str, **kwargs: Any) -> Any:
    fn = FILTERS.get(filter_name)
    if fn is not None:
        return fn(self, **kwargs)
    return _ORIGINALS["apply_filter"](self, filter_name, **kwargs)


def _filter_list() -> list[str]:
    return [*_ORIGINALS["filter_list"](), *FILTERS]


def _matches(text: str) -> list[str]:
    low = text.lower()
    return [n for n, f in FILTERS.items()
            if low in n.lower() or low in (inspect.getdoc(f) or "").lower()]


def _search(text: str) -> None:
    _ORIGINALS["search"](text)
    found = _matches(text)
    width = max((len(n) for n in found), default=0)
    for n in found:
        print(f"{n:<{width}} : meshlab_filter.{n} (docs/meshlab.md)")


def _print_filter_list() -> None:
    _ORIGINALS["print_filter_list"]()
    for n, f in FILTERS.items():
        print(f"{n} : {_summary(f)} (meshlab_filter)")


def _print_filter_parameter_list(filter_name: str) -> None:
    if filter_name in FILTERS:
        print_parameters(filter_name)
        return
    _ORIGINALS["print_filter_parameter_list"](filter_name)


_WRAPPERS: dict[str, Callable[..., Any]] = {
    "filter_list": _filter_list, "search": _search, "print_filter_list": _print_filter_list,
    "print_filter_parameter_list": _print_filter_parameter_list,
}


def _wrap_pymeshlab(pml: Any) -> None:
    if "apply_filter" not in _ORIGINALS:
        _ORIGINALS["apply_filter"] = pml.MeshSet.__dict__["apply_filter"]
        pml.MeshSet.apply_filter = _apply_filter
    for n, w in _WRAPPERS.items():
        if n not in _ORIGINALS and hasattr(pml, n):
            _ORIGINALS[n] = getattr(pml, n)
            setattr(pml, n, w)


def _unwrap_pymeshlab(pml: Any) -> None:
    if "apply_filter" in _ORIGINALS:
        pml.MeshSet.apply_filter = _ORIGINALS.pop("apply_filter")
    for n in list(_ORIGINALS):
        setattr(pml, n, _ORIGINALS.pop(n))


def _pymeshlab_class(cls: type) -> Any:
    """pymeshlab when ``cls`` is ``pymeshlab.MeshSet`` (its entry points get wrapped), else None."""
    pml = require_pymeshlab()
    return pml if cls is pml.MeshSet else None


def _default_class(ms_class: type | None) -> type:
    if ms_class is None:
        return require_pymeshlab().MeshSet
    if not isinstance(ms_class, type):
        raise TypeError(f"ms_class must be a class (e.g. pymeshlab.MeshSet), got {ms_class!r}")
    return ms_class


def registered(ms_class: type | None = None) -> list[str]:
    """Names of our filters currently attached to ``ms_class`` (default ``pymeshlab.MeshSet``)."""
    cls = _default_class(ms_class)
    return [n for n, f in FILTERS.items() if cls.__dict__.get(n) is f]


def register(ms_class: type | None = None) -> list[str]:
    """Attach the filters as methods of ``ms_class`` (default ``pymeshlab.MeshSet``).

    Afterwards ``ms.generate_alphashape3d(alpha=pymeshlab.PercentageValue(2))`` and the other
    filters of :data:`FILTERS` work on every MeshSet. On ``pymeshlab.MeshSet`` they are also
    found by ``ms.apply_filter(name, ...)``, ``pymeshlab.filter_list()``,
    ``pymeshlab.search(...)``, ``pymeshlab.print_filter_list()`` and
    ``pymeshlab.print_filter_parameter_list(name)`` (module docstring). Calling it again is
    harmless.

    Returns
    -------
    list of str
        The method names now attached.

    Raises
    ------
    ValueError
        ``ms_class`` already has an attribute of one of these names that is not ours (for
        instance a future pymeshlab filter of the same name): nothing is attached then.
    TypeError
        ``ms_class`` is not a class, or does not accept new attributes.

    Examples
    --------
    >>> import pymeshlab, meshlab_filter
    >>> meshlab_filter.register()[0]
    'generate_alphashape3d'
    >>> hasattr(pymeshlab.MeshSet(), "generate_alphashape3d")
    True
    >>> len(meshlab_filter.unregister())
    4
    """
    cls = _default_class(ms_class)
    taken = [n for n, f in FILTERS.items()
             if hasattr(cls, n) and cls.__dict__.get(n) is not f]
    if taken:
        raise ValueError(
            f"{cls.__module__}.{cls.__qualname__} already has {taken}: refusing to shadow "
            "them; call the filters as functions instead, e.g. "
            "meshlab_filter.generate_alphashape3d(ms, ...)")
    done: list[str] = []
    try:
        for n, f in FILTERS.items():
            setattr(cls, n, f)
            done.append(n)
    except (TypeError, AttributeError) as exc:
        for n in done:
            delattr(cls, n)
        raise TypeError(f"{cls.__qualname__} does not accept new methods ({exc}); call the "
                        "filters as functions instead") from exc
    pml = _pymeshlab_class(cls)
    if pml is not None:
        _wrap_pymeshlab(pml)
    return done


def unregister(ms_class: type | None = None) -> list[str]:
    """Remove the methods :func:`register` attached (nothing else); return their names."""
    cls = _default_class(ms_class)
    removed = registered(cls)
    for n in removed:
        delattr(cls, n)
    pml = _pymeshlab_class(cls)
    if pml is not None:
        _unwrap_pymeshlab(pml)
    return removed
