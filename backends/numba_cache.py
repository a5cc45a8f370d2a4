"""Keep numba's on-disk cache in step with the kernels a cached function calls.

numba keys a function's cache by its own source file only: after an edit of a kernel in another file,
a cached caller would keep running the old machine code of its callee. :func:`refresh_cache` keeps a
SHA-1 of the sources a set of cached functions depends on next to their cache, and empties their caches
when it differs (they are recompiled on first use). Used by :mod:`backends.numba2d.step` and
:mod:`swarm2d.compiled`.
"""

from __future__ import annotations

import hashlib
import os
from collections.abc import Iterable, Sequence

#: the repository (or installed site-packages) root the dependency paths are relative to
ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def sources_digest(dependencies: Sequence[str], root: str = ROOT) -> str:
    """SHA-1 of the files ``dependencies`` (paths relative to ``root``); a missing file counts by name."""
    h = hashlib.sha1()
    for rel in dependencies:
        try:
            with open(os.path.join(root, rel), "rb") as f:
                h.update(f.read())
        except OSError:
            h.update(rel.encode())
    return h.hexdigest()


def refresh_cache(dispatchers: Iterable, dependencies: Sequence[str], stamp_name: str) -> None:
    """Flush the caches of ``dispatchers`` (numba ``CPUDispatcher`` objects compiled with ``cache=True``)
    when the SHA-1 of ``dependencies`` differs from the one stored as ``stamp_name`` in their cache
    directory, then store the new one (temporary file and rename). Nothing to do under
    ``NUMBA_DISABLE_JIT=1`` (no caches) or when the first dispatcher has no cache directory; a read-only
    install keeps its caches only as long as their sources."""
    dispatchers = [d for d in dispatchers if getattr(d, "_cache", None) is not None]
    path = getattr(dispatchers[0]._cache, "_cache_path", None) if dispatchers else None
    if path is None:
        return
    digest = sources_digest(dependencies)
    stamp = os.path.join(path, stamp_name)
    try:
        with open(stamp, encoding="ascii") as f:
            if f.read().strip() == digest:
                return
    except OSError:
        pass
    for d in dispatchers:
        d._cache.flush()
    try:
        os.makedirs(path, exist_ok=True)
        tmp = f"{stamp}.{os.getpid()}.tmp"
        with open(tmp, "w", encoding="ascii") as f:
            f.write(digest + "\n")
        os.replace(tmp, stamp)
    except OSError:
        pass
