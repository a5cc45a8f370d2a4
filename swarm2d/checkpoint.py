"""The checkpoint file format: strict JSON, checksummed, tied to the run's configuration.

A checkpoint file (``ckpt_g000012.json``: the state after 12 completed generations) is strict JSON::

    {
     "config_hash": "9f2c...",         # sha256 of the canonical JSON of the run configuration
     "format": "swarm2d-checkpoint",
     "generation": 12,                 # completed generations; the next one to run
     "payload_sha256": "41ab...",      # sha256 of the canonical JSON of "payload"
     "version": 1,
     "written_unix": 1734080000.1,     # metadata only
     "payload": {...}                  # strategy state, RNG states, history (see swarm2d.evolution)
    }

(the header one key per line, the payload its canonical JSON text itself, on one line.)

The payload goes through :func:`neuro.strategy.encode_state`: numpy arrays as ``{"__ndarray__": ...,
"dtype": ..., "shape": ...}`` with floats as shortest round-trip numbers, non-finite floats as strings,
so every value comes back bit for bit. :func:`dump_checkpoint` makes the text, :func:`parse_checkpoint`
checks it, in order: JSON syntax, format and version, the payload checksum, the config hash; any failure
raises :class:`CheckpointError` with one line naming the file and the problem. The files themselves (written
atomically with fsync, named, listed, pruned, never overwritten) are :mod:`swarm2d.runfiles`'
(:class:`~swarm2d.runfiles.CheckpointManager`, :func:`~swarm2d.runfiles.save_checkpoint`,
:func:`~swarm2d.runfiles.load_checkpoint`).
"""

from __future__ import annotations

import hashlib
import json
import os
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
    "dump_checkpoint",
    "parse_checkpoint",
]

FORMAT = "swarm2d-checkpoint"
VERSION = 1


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


def dump_checkpoint(payload: dict, *, generation: int, config_hash: str) -> str:
    """The text of a checkpoint file holding ``payload`` (see the module docstring for the format)."""
    body = canonical_json(encode_state(payload))
    head = {
        "config_hash": config_hash,
        "format": FORMAT,
        "generation": int(generation),
        "payload_sha256": hashlib.sha256(body.encode("utf-8")).hexdigest(),
        "version": VERSION,
        "written_unix": time.time(),
    }
    # The header one key per line, then the canonical payload text itself, spliced in: one C-encoded
    # dump of the payload (an indented dump runs json's pure-Python encoder, 3x the canonical one).
    lines = [f" {json.dumps(k)}: {json.dumps(v, allow_nan=False)}," for k, v in head.items()]
    return "{\n" + "\n".join(lines) + '\n "payload": ' + body + "\n}"


def parse_checkpoint(text: str, path: str | os.PathLike, *, config_hash: str | None = None) -> dict:
    """Validate the text of a checkpoint file (read by :func:`swarm2d.runfiles.load_checkpoint`).

    Args:
        text: the file's content.
        path: the file (named in the errors).
        config_hash: this run's :func:`config_hash`; ``None`` skips the configuration check.

    Returns:
        ``{"generation": int, "config_hash": str, "payload": decoded payload}``.

    Raises:
        CheckpointError: one line naming the file and what is wrong.
    """
    path = Path(path)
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
