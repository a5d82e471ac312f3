"""Progress reporting: one tiny callback protocol, and a tqdm bar when tqdm is installed.

Long-running functions take ``progress=`` (a :class:`ProgressCallback`, or None for quiet)
and call it as ``progress(label, done, total)``: ``done`` units of ``total`` (None when
unknown) finished for the step named ``label``; ``done == total`` ends the step. The
callback must be cheap; call it a few hundred times per step at most.

:func:`default_progress` returns a tqdm-backed callback on a terminal when tqdm is
installed, else None; the command line draws its own bar (``alphashape3d_plugins.cli``).

Examples
--------
>>> seen = []
>>> for _ in steps(range(3), lambda label, done, total: seen.append((label, done, total)),
...                "work"):
...     pass
>>> seen
[('work', 0, 3), ('work', 1, 3), ('work', 2, 3), ('work', 3, 3)]
"""

from __future__ import annotations

import sys
from collections.abc import Iterable, Iterator
from typing import Any, Protocol, TypeVar

__all__ = ["ProgressCallback", "TqdmProgress", "default_progress", "steps"]

T = TypeVar("T")


class ProgressCallback(Protocol):
    """``progress(label, done, total)``: see the module docstring."""

    def __call__(self, label: str, done: float, total: float | None) -> None: ...


class TqdmProgress:
    """A :class:`ProgressCallback` drawing one tqdm bar per step label (on stderr)."""

    def __init__(self, tqdm: Any, **options: Any) -> None:
        self._tqdm = tqdm
        self._options = {"leave": False, "file": sys.stderr, **options}
        self._bars: dict[str, Any] = {}

    def __call__(self, label: str, done: float, total: float | None) -> None:
        bar = self._bars.get(label)
        if bar is None:
            bar = self._bars[label] = self._tqdm(total=total, desc=label, **self._options)
        bar.n = done
        bar.refresh()
        if total is not None and done >= total:
            bar.close()
            del self._bars[label]


def default_progress(*, stream: Any = None) -> ProgressCallback | None:
    """A tqdm callback when tqdm is installed and ``stream`` (stderr) is a terminal, else None."""
    stream = sys.stderr if stream is None else stream
    if not getattr(stream, "isatty", lambda: False)():
        return None
    try:
        from tqdm.auto import tqdm  # optional dependency: progress bars only
    except ImportError:
        return None
    return TqdmProgress(tqdm, file=stream)


def steps(items: Iterable[T], progress: ProgressCallback | None, label: str,
          total: int | None = None) -> Iterator[T]:
    """Yield ``items``, reporting each one done to ``progress`` (if any)."""
    if total is None:
        total = len(items) if hasattr(items, "__len__") else None  # type: ignore[arg-type]
    if progress is not None:
        progress(label, 0, total)
    done = 0
    for item in items:
        yield item
        done += 1
        if progress is not None:
            progress(label, done, total)
