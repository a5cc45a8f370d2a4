"""JSON checkpoints: atomic, checksummed, tied to the run's configuration, never overwritten.

A checkpoint file (``ckpt_g000012.json``: the state after 12 completed generations) is strict JSON::

    {
      "format": "swarm2d-checkpoint",
      "version": 1,
      "generation": 12,                 # completed generations; the next one to run
      "config_hash": "9f2c...",         # sha256 of the canonical JSON of the run configuration
      "payload_sha256": "41ab...",      # sha256 of the canonical JSON of "payload"
      "written_unix": 1734080000.1,     # metadata only
      "payload": {...}                  # strategy state, RNG states, history (see swarm2d.evolution)
    }

The payload goes through :func:`neuro.strategy.encode_state`: numpy arrays as ``{"__ndarray__": ...,
"dtype": ..., "shape": ...}`` with floats as shortest round-trip numbers, non-finite floats as strings,
so every value comes back bit for bit. Files are written to a temporary file in the same directory,
flushed and ``fsync``-ed, then ``os.replace``-d over the final name (and the directory fsync-ed): a crash
or ``kill -9`` leaves either the old set of files or the new one, never half a file. Loading checks, in
order: JSON syntax, format and version, the payload checksum, the config hash; any failure raises
:class:`CheckpointError` with one line naming the file and the problem. Nothing here ever deletes or
rewrites a file that failed to load (only :meth:`CheckpointManager.prune` deletes, and only files older
than the newest ``keep``).
"""

from __future__ import annotations

import errno
import hashlib
import json
import os
import re
import time
from pathlib import Path
from typing import Any

from neuro.strategy import decode_state, encode_state

__all__ = [
    "FORMAT",
    "VERSION",
    "CheckpointError",
    "config_hash",
    "canonical_json",
    "write_json_atomic",
    "save_checkpoint",
    "load_checkpoint",
    "CheckpointManager",
]

FORMAT = "swarm2d-checkpoint"
VERSION = 1
_NAME = re.compile(r"^(?P<prefix>.+)_g(?P<gen>\d{6,})\.json$")


class CheckpointError(Exception):
    """A checkpoint cannot be used (corrupted, foreign, from another configuration, or would be clobbered)."""


def _short(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 80 else text[:77] + "..."


def canonical_json(data: Any) -> str:
    """Canonical strict JSON of already-encoded data: sorted keys, no spaces, no NaN literals."""
    return json.dumps(data, sort_keys=True, separators=(",", ":"), allow_nan=False)


def config_hash(config: Any) -> str:
    """sha256 hex digest of the canonical JSON of ``config`` (any :func:`encode_state`-able value)."""
    return hashlib.sha256(canonical_json(encode_state(config)).encode("utf-8")).hexdigest()


def write_json_atomic(path: str | os.PathLike, text: str) -> Path:
    """Write ``text`` to ``path`` atomically (temporary file in the same directory, fsync, ``os.replace``)."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        with open(tmp, "w", encoding="utf-8") as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()
    if hasattr(os, "O_DIRECTORY"):  # make the rename itself durable
        fd = os.open(path.parent, os.O_RDONLY | os.O_DIRECTORY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)
    return path


def save_checkpoint(path: str | os.PathLike, payload: dict, *, generation: int, config_hash: str) -> Path:
    """Encode ``payload`` and write a checkpoint file atomically (see the module docstring for the format)."""
    encoded = encode_state(payload)
    body = canonical_json(encoded)
    doc = {
        "format": FORMAT,
        "version": VERSION,
        "generation": int(generation),
        "config_hash": config_hash,
        "payload_sha256": hashlib.sha256(body.encode("utf-8")).hexdigest(),
        "written_unix": time.time(),
        "payload": encoded,
    }
    return write_json_atomic(path, json.dumps(doc, sort_keys=True, allow_nan=False, indent=1))


def load_checkpoint(path: str | os.PathLike, *, config_hash: str | None = None) -> dict:
    """Read and validate a checkpoint.

    Args:
        path: the file.
        config_hash: this run's :func:`config_hash`; ``None`` skips the configuration check.

    Returns:
        ``{"generation": int, "config_hash": str, "payload": decoded payload}``.

    Raises:
        CheckpointError: one line naming the file and what is wrong; the file is left untouched.
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise CheckpointError(f"checkpoint {path}: cannot read ({exc.strerror or exc})") from None
    except UnicodeDecodeError:
        raise CheckpointError(f"checkpoint {path}: corrupted (not UTF-8 text)") from None
    try:
        doc = json.loads(text)
    except RecursionError:
        raise CheckpointError(f"checkpoint {path}: corrupted (JSON nested too deeply)") from None
    except json.JSONDecodeError as exc:
        raise CheckpointError(
            f"checkpoint {path}: corrupted (invalid JSON: {exc.msg} at line {exc.lineno} column {exc.colno})"
        ) from None
    if not isinstance(doc, dict) or doc.get("format") != FORMAT:
        raise CheckpointError(f"checkpoint {path}: not a swarm2d checkpoint (missing format {FORMAT!r})")
    if doc.get("version") != VERSION:
        raise CheckpointError(
            f"checkpoint {path}: format version {doc.get('version')!r} is not supported (expected {VERSION})"
        )
    missing = [k for k in ("generation", "config_hash", "payload_sha256", "payload") if k not in doc]
    if missing:
        raise CheckpointError(f"checkpoint {path}: corrupted (missing {', '.join(missing)})")
    gen = doc["generation"]
    if isinstance(gen, bool) or not isinstance(gen, int) or gen < 0:
        raise CheckpointError(f"checkpoint {path}: generation: expected an integer >= 0, got {_short(gen)}")
    for key in ("config_hash", "payload_sha256"):
        if not isinstance(doc[key], str):
            raise CheckpointError(f"checkpoint {path}: {key}: expected a hex string, got {_short(doc[key])}")
    if not isinstance(doc["payload"], dict):
        raise CheckpointError(f"checkpoint {path}: payload: expected an object, got {_short(doc['payload'])}")
    try:
        body = canonical_json(doc["payload"])
    except ValueError as exc:
        raise CheckpointError(f"checkpoint {path}: corrupted payload ({exc})") from None
    if hashlib.sha256(body.encode("utf-8")).hexdigest() != doc["payload_sha256"]:
        raise CheckpointError(f"checkpoint {path}: corrupted (payload does not match its sha256 checksum)")
    if config_hash is not None and doc["config_hash"] != config_hash:
        raise CheckpointError(
            f"checkpoint {path}: written for a different configuration "
            f"(config hash {doc['config_hash'][:12]}, this run has {config_hash[:12]})"
        )
    try:
        payload = decode_state(doc["payload"])
    except (KeyError, TypeError, ValueError, AttributeError) as exc:
        raise CheckpointError(f"checkpoint {path}: corrupted payload ({exc!r})") from None
    return {"generation": int(doc["generation"]), "config_hash": doc["config_hash"], "payload": payload}


class CheckpointManager:
    """The checkpoints of one run directory: ``<prefix>_g<generation:06d>.json``, every ``k``, last ``n``.

    Args:
        directory: created if missing.
        config_hash: this run's configuration hash (written into and checked against every file).
        every: save when ``generation % every == 0`` (``generation`` = completed generations).
        keep: how many of the newest checkpoints to keep (older ones are deleted after each save).
        prefix: file name prefix.
    """

    def __init__(self, directory: str | os.PathLike, *, config_hash: str, every: int = 1, keep: int = 3,
                 prefix: str = "ckpt") -> None:
        if every < 1 or keep < 1:
            raise ValueError(f"every and keep must be >= 1, got every={every}, keep={keep}")
        self.directory = Path(directory)
        self.directory.mkdir(parents=True, exist_ok=True)
        self.config_hash = config_hash
        self.every = int(every)
        self.keep = int(keep)
        self.prefix = prefix

    def path_for(self, generation: int) -> Path:
        """File name of the checkpoint after ``generation`` completed generations."""
        return self.directory / f"{self.prefix}_g{generation:06d}.json"

    def list(self) -> list[tuple[int, Path]]:
        """``[(generation, path), ...]`` of the checkpoint files, oldest first (temporary files ignored)."""
        found = []
        for p in self.directory.iterdir():
            m = _NAME.match(p.name)
            if m and m.group("prefix") == self.prefix:
                found.append((int(m.group("gen")), p))
        return sorted(found)

    def latest(self) -> Path | None:
        """The newest checkpoint file, or ``None``."""
        found = self.list()
        return found[-1][1] if found else None

    def due(self, generation: int) -> bool:
        """Whether a checkpoint is due after ``generation`` completed generations."""
        return generation % self.every == 0

    def save(self, generation: int, payload: dict) -> Path:
        """Write the checkpoint for ``generation`` and prune old ones.

        Raises:
            CheckpointError: a file for this generation already exists (it is never overwritten).
        """
        path = self.path_for(generation)
        if path.exists():
            raise CheckpointError(f"checkpoint {path}: already exists and is never overwritten")
        try:
            save_checkpoint(path, payload, generation=generation, config_hash=self.config_hash)
        except OSError as exc:  # disk full, quota, permissions: the older checkpoints are untouched
            last = self.latest()
            hint = "; free space, then resume with -r" if exc.errno == errno.ENOSPC else ""
            raise CheckpointError(
                f"checkpoint {path}: cannot write ({exc.strerror or exc}); the last good checkpoint "
                f"{'is ' + str(last) if last is not None else 'does not exist (none was written yet)'}{hint}"
            ) from None
        self.prune()
        return path

    def remove_stale_temporaries(self) -> list[Path]:
        """Delete the ``.*.tmp`` files a killed checkpoint write left behind (never a checkpoint)."""
        removed = []
        for p in self.directory.glob(".*.tmp"):
            if p.name.startswith(f".{self.prefix}_g"):
                p.unlink(missing_ok=True)
                removed.append(p)
        return removed

    def prune(self) -> None:
        """Delete all but the newest ``keep`` checkpoint files."""
        for _, p in self.list()[: -self.keep]:
            p.unlink(missing_ok=True)

    def load_latest(self) -> dict | None:
        """:func:`load_checkpoint` of the newest file (``None`` if there is none).

        Raises:
            CheckpointError: the newest file is invalid (it is not skipped silently, nor touched: move it
                away to resume from the previous one).
        """
        path = self.latest()
        if path is None:
            return None
        ckpt = load_checkpoint(path, config_hash=self.config_hash)
        ckpt["path"] = path
        return ckpt
