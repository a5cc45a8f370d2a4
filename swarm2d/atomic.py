"""Atomic file writes: a file is replaced whole or not at all, and durably (fsync of the file and of its
directory). Every file a command writes goes through :func:`write_bytes_atomic` (run files: through
:mod:`swarm2d.runfiles`, which re-exports both functions; traces: :meth:`swarm2d.trace.Trace.save`)."""

from __future__ import annotations

import os
from pathlib import Path

__all__ = ["write_bytes_atomic", "write_text_atomic"]


def write_bytes_atomic(path: str | os.PathLike, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically: a temporary file in the same directory, flush, ``fsync``,
    ``os.replace``, ``fsync`` of the directory.

    Raises:
        OSError: naming ``path`` (a failed flush or fsync has no file name of its own); ``path`` is then
            untouched and no temporary file is left.
    """
    path = Path(path)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        with open(tmp, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
        if hasattr(os, "O_DIRECTORY"):  # make the rename itself durable
            fd = os.open(path.parent, os.O_RDONLY | os.O_DIRECTORY)
            try:
                os.fsync(fd)
            finally:
                os.close(fd)
    except OSError as exc:
        if exc.filename is None:
            raise OSError(exc.errno, exc.strerror or str(exc), str(path)) from None
        raise
    finally:
        if tmp.exists():
            tmp.unlink()
    return path


def write_text_atomic(path: str | os.PathLike, text: str) -> Path:
    """``text`` as UTF-8, verbatim (no newline translation), through :func:`write_bytes_atomic`."""
    return write_bytes_atomic(path, text.encode("utf-8"))
