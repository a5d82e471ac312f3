"""Atomic file writes: a file is either the old one or the complete new one, never a part.

:func:`atomic_write` is what every writer of the package uses (mesh and point files, the CLI's
reports and pictures, the tiled writer). Its guarantees, and what it does on the way:

* The data go to a temporary file in the destination's own folder, named
  ``.NAME.alphashape3d-XXXXXXXX.part`` (hidden, recognisable, :data:`PART_GLOB` matches it),
  created with ``O_EXCL`` so two writers never share one.
* The file is flushed and ``fsync``-ed, renamed over the destination (``os.replace``: atomic on
  POSIX and Windows), then the folder is ``fsync``-ed so the rename itself survives a crash.
* On any Python-level failure (an exception, ``KeyboardInterrupt``) the temporary file is
  removed and the destination is left as it was.
* Permissions: overwriting keeps the destination's mode bits (a ``0600`` file stays ``0600``);
  a new file gets ``0666`` minus the process umask, applied by the kernel at ``open`` (the
  umask is never changed: ``os.umask`` is process-wide and races with other threads).
  Owner and group are those of the writing user.
* Symbolic links are **followed**: writing to ``link -> data/real.ply`` replaces
  ``data/real.ply`` (the temporary file is made beside the real file) and ``link`` stays a
  link, as ``open(link, "w")`` would do. A dangling link creates its target. A symlink loop
  raises ``OSError`` (``ELOOP``).
* Stale temporary files: a SIGKILL or a power cut cannot run any clean-up, so a ``.part`` file
  may stay behind. While a write runs its ``.part`` file holds an exclusive ``flock``; every
  :func:`atomic_write` removes, in the folder it writes to, the ``.part`` files of this
  pattern that are older than :data:`STALE_AFTER_S` (6 hours) and not locked
  (:func:`clean_stale_parts`, also callable on its own); one process scans one folder at most
  every 10 minutes, so writing many files into one folder stays linear.
"""

from __future__ import annotations

import contextlib
import errno
import logging
import os
import secrets
import stat
import threading
import time
from collections.abc import Iterator
from pathlib import Path
from typing import IO, Any

try:  # POSIX only; on Windows the age alone decides what is stale
    import fcntl
except ImportError:  # pragma: no cover - Windows
    fcntl = None  # type: ignore[assignment]

__all__ = ["atomic_write", "clean_stale_parts", "resolve_output", "PART_GLOB", "STALE_AFTER_S"]

log = logging.getLogger(__name__)

#: The glob matching our temporary files (in the destination's folder).
PART_GLOB = ".*.alphashape3d-*.part"
#: A temporary file older than this (seconds) and not locked is a leftover of a killed write.
STALE_AFTER_S = 6 * 3600.0
_TAG = ".alphashape3d-"
#: Seconds between two automatic clean-ups of one folder by one process (a folder of n files
#: written one by one would otherwise cost n scans of n names).
_RESCAN_S = 600.0
_last_scan: dict[str, float] = {}
_scan_lock = threading.Lock()


def resolve_output(path: str | os.PathLike[str]) -> Path:
    """The file a write to ``path`` replaces: ``path`` itself, or the end of its symlinks.

    Raises
    ------
    OSError
        ``ELOOP`` for a symbolic link loop.
    IsADirectoryError
        ``path`` is a folder.
    """
    target = Path(path)
    if target.is_symlink():
        try:
            os.stat(target)
        except FileNotFoundError:
            pass  # dangling: the write creates the target
        except OSError as exc:
            if exc.errno == errno.ELOOP:
                raise OSError(errno.ELOOP, "symbolic link loop", str(target)) from None
            raise
        target = Path(os.path.realpath(target))
    if target.is_dir():
        raise IsADirectoryError(errno.EISDIR, "is a folder, not a file", str(target))
    return target


def _part_name(target: Path) -> Path:
    return target.with_name(f".{target.name}{_TAG}{secrets.token_hex(4)}.part")


def _fsync_dir(folder: Path) -> None:
    try:
        fd = os.open(folder, os.O_RDONLY | getattr(os, "O_DIRECTORY", 0))
    except OSError:  # pragma: no cover - Windows cannot open folders; nothing to sync
        return
    try:
        os.fsync(fd)
    except OSError:  # pragma: no cover - some file systems refuse fsync on folders
        pass
    finally:
        os.close(fd)


def clean_stale_parts(folder: str | os.PathLike[str], *,
                      older_than: float = STALE_AFTER_S) -> list[Path]:
    """Remove leftover ``.NAME.alphashape3d-XXXXXXXX.part`` files of killed writes.

    Only files matching :data:`PART_GLOB`, older (by modification time) than ``older_than``
    seconds, and not locked by a running write are removed. Never raises for a file it cannot
    remove.

    Returns
    -------
    list of Path
        The files removed.
    """
    removed: list[Path] = []
    now = time.time()
    for part in Path(folder).glob(PART_GLOB):
        try:
            st = part.lstat()
            if not stat.S_ISREG(st.st_mode) or now - st.st_mtime < older_than:
                continue
            fd = os.open(part, os.O_RDWR)
        except OSError:
            continue
        try:
            if fcntl is not None:
                try:
                    fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
                except OSError:
                    continue  # a running write holds it
            os.unlink(part)
            removed.append(part)
            log.info("removed the stale temporary file %s", part)
        except OSError:
            continue
        finally:
            os.close(fd)
    return removed


def _clean_now_and_then(folder: Path) -> None:
    key = os.path.abspath(folder)
    now = time.monotonic()
    with _scan_lock:
        last = _last_scan.get(key)
        if last is not None and now - last < _RESCAN_S:
            return
        _last_scan[key] = now
    clean_stale_parts(folder)


@contextlib.contextmanager
def atomic_write(path: str | os.PathLike[str], mode: str = "wb", *,
                 encoding: str | None = None) -> Iterator[IO[Any]]:
    """Open a temporary file for writing that replaces ``path`` when the block ends.

    Parameters
    ----------
    path : str or path-like
        The destination. Its folder must exist. Symbolic links are followed (the link's
        target is replaced, the link stays).
    mode : {"wb", "w"}
        Binary or text.
    encoding : str, optional
        Text encoding (default UTF-8) for ``mode="w"``.

    Yields
    ------
    file object
        Write to it; do not close it.

    Raises
    ------
    FileNotFoundError
        The folder does not exist.
    OSError
        A symlink loop (``ELOOP``), or any error of the write; the destination is then
        unchanged and no temporary file is left.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> from alphashape3d_plugins.util.files import atomic_write
    >>> out = pathlib.Path(tempfile.mkdtemp()) / "hello.txt"
    >>> with atomic_write(out, "w") as fh:
    ...     _ = fh.write("hello\\n")
    >>> out.read_text()
    'hello\\n'
    """
    if mode not in ("wb", "w"):
        raise ValueError(f"mode must be 'wb' or 'w', got {mode!r}")
    target = resolve_output(path)
    folder = target.parent
    if not folder.is_dir():
        raise FileNotFoundError(errno.ENOENT, "output folder does not exist", str(folder))
    keep_mode: int | None = None
    with contextlib.suppress(FileNotFoundError):
        keep_mode = stat.S_IMODE(os.stat(target).st_mode)
    _clean_now_and_then(folder)
    flags = os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_BINARY", 0)
    for _ in range(100):
        tmp = _part_name(target)
        try:
            fd = os.open(tmp, flags, 0o666)  # the kernel applies the umask
            break
        except FileExistsError:  # pragma: no cover - 32 random bits collided
            continue
    else:  # pragma: no cover
        raise FileExistsError(errno.EEXIST, "cannot create a temporary file", str(folder))
    try:
        if fcntl is not None:
            with contextlib.suppress(OSError):
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        if keep_mode is not None:
            os.chmod(fd if os.chmod in os.supports_fd else tmp, keep_mode)
        if mode == "w":
            fh: IO[Any] = open(fd, "w", encoding=encoding or "utf-8", newline="\n",
                               closefd=True)
        else:
            fh = open(fd, "wb", closefd=True)
    except BaseException:
        os.close(fd)
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise
    try:
        with fh:
            yield fh
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, target)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise
    _fsync_dir(folder)
