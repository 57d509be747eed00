"""Atomic file writes: every file gaitlab writes appears whole or not at all (a root module).

A writer gets a temporary file beside the target, with a name unique to the call
(``.<name>.<random>.tmp``), and only when it finishes is the file renamed onto the target with
:func:`os.replace`, which is atomic on one file system. A reader, a parallel worker or a run
killed half way therefore never sees half a file, and two processes writing the same target
never share a temporary name. On an error the temporary file is removed and the target is left
as it was.

>>> import tempfile, pathlib
>>> with tempfile.TemporaryDirectory() as tmp:
...     target = pathlib.Path(tmp) / "out.csv"
...     with atomic_open(target) as f:
...         _ = f.write("a,b\\n")
...     print(target.read_text(), sorted(p.name for p in pathlib.Path(tmp).iterdir()))
a,b
 ['out.csv']
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import IO, Any

__all__ = ["TEMP_SUFFIX", "atomic_open", "atomic_path", "is_temporary", "user_cache_dir", "write_atomic"]

#: Suffix of every temporary file; a name starting with "." and ending so is a leftover.
TEMP_SUFFIX = ".tmp"

# new files get the permissions of open(): 0o666 less the process umask (mkstemp's are 0o600)
_UMASK = os.umask(0o022)
os.umask(_UMASK)


def user_cache_dir() -> Path:
    """gaitlab's folder in the user cache: ``$XDG_CACHE_HOME/gaitlab``, with ``~/.cache`` when
    ``XDG_CACHE_HOME`` is unset, empty or relative (as the XDG spec says)."""
    xdg = os.environ.get("XDG_CACHE_HOME", "")
    return (Path(xdg) if xdg and Path(xdg).is_absolute() else Path.home() / ".cache") / "gaitlab"


def is_temporary(name: str) -> bool:
    """True for the name of a temporary file that an interrupted atomic write left behind."""
    return name.startswith(".") and name.endswith(TEMP_SUFFIX)


@contextmanager
def atomic_path(path: str | os.PathLike[str]) -> Iterator[Path]:
    """A unique temporary path beside ``path`` for a writer that wants a file name.

    The writer writes the yielded path; on leaving the block it is renamed onto ``path``. The
    parent folder is created when missing.
    """
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    handle, name = tempfile.mkstemp(prefix=f".{target.name}.", suffix=TEMP_SUFFIX, dir=target.parent)
    os.close(handle)
    temp = Path(name)
    try:
        yield temp
        os.chmod(temp, 0o666 & ~_UMASK)
        os.replace(temp, target)
    finally:
        temp.unlink(missing_ok=True)


@contextmanager
def atomic_open(
    path: str | os.PathLike[str],
    mode: str = "w",
    *,
    encoding: str | None = "utf-8",
    newline: str | None = None,
    durable: bool = False,
) -> Iterator[IO[Any]]:
    """:func:`open` for writing, onto a temporary file that replaces ``path`` when closed.

    Args:
        path: the target file.
        mode: ``"w"`` (text) or ``"wb"`` (bytes).
        encoding, newline: as for :func:`open` (text mode only).
        durable: flush the bytes to the disk (:func:`os.fsync`) before the rename.
    """
    if mode not in ("w", "wb"):
        raise ValueError(f"atomic_open writes whole files: mode 'w' or 'wb', got {mode!r}")
    text = mode == "w"
    with (
        atomic_path(path) as temp,
        open(temp, mode, encoding=encoding if text else None, newline=newline if text else None) as out,
    ):
        yield out
        if durable:
            out.flush()
            os.fsync(out.fileno())


def write_atomic(path: str | os.PathLike[str], data: str | bytes, *, durable: bool = False) -> Path:
    """Write ``data`` (text as UTF-8) to ``path`` atomically; returns the path."""
    with atomic_open(path, "wb", durable=durable) as out:
        out.write(data.encode("utf-8") if isinstance(data, str) else data)
    return Path(path)
