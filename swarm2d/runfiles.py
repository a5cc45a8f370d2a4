"""The run directory: its files, how each is written (atomically) and read back.

A run directory (``swarm2d evolve --out DIR``, default ``runs/<config name>``) holds::

    config.json         {"seed": ..., "experiment": <the config as run>[, "init_from": {...}]}: what ``-r``
                        resumes; also a CONFIG for every command (its experiment:
                        :func:`swarm2d.config.files.run_file_experiment`)
    history.csv         one row per completed generation (columns: :data:`HISTORY_FIELDS`, then others)
    best_genome.json    the best genome so far, self-contained (format :data:`GENOME_FORMAT`)
    log.txt             the run's log
    checkpoints/        ckpt_g<generation:06d>.json (:class:`CheckpointManager`; format: swarm2d.checkpoint)

Every file is written by :func:`write_text_atomic`: a temporary file ``.<name>.<pid>.tmp`` in the same
directory, flushed and ``fsync``-ed, ``os.replace``-d over the final name, then the directory ``fsync``-ed,
so a crash or ``kill -9`` leaves the old file or the new one, never half a file (a killed write leaves at
most a ``.*.tmp`` file, removed by :meth:`RunDir.remove_stale_temporaries`).
"""

from __future__ import annotations

import csv
import errno
import io
import json
import math
import os
import re
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from swarm2d.atomic import write_bytes_atomic, write_text_atomic
from swarm2d.errors import Swarm2DError

__all__ = [
    "CONFIG_FILE", "HISTORY_FILE", "BEST_GENOME_FILE", "LOG_FILE", "CHECKPOINT_DIR", "GENOME_FORMAT",
    "HISTORY_FIELDS", "RunFileError", "RunDir", "default_run_dir", "write_bytes_atomic", "write_text_atomic",
    "write_json_atomic", "write_csv_atomic", "save_genome", "load_genome", "write_history_csv",
    "read_history_csv", "save_checkpoint", "load_checkpoint", "CheckpointManager",
]

CONFIG_FILE = "config.json"
HISTORY_FILE = "history.csv"
BEST_GENOME_FILE = "best_genome.json"
LOG_FILE = "log.txt"
CHECKPOINT_DIR = "checkpoints"
GENOME_FORMAT = "swarm2d-genome"

#: the columns of a generation's record (``history.csv``, :func:`swarm2d.evolution.run`'s history), in
#: order; NEAT adds ``species``
HISTORY_FIELDS = ("generation", "best", "mean", "median", "best_ever", "n_failed", "evaluations",
                  "wall_time_s", "evals_per_s", "species")

_CKPT_NAME = re.compile(r"^(?P<prefix>.+)_g(?P<gen>\d{6,})\.json$")


class RunFileError(Swarm2DError):
    """A run file a command needs is missing (one line naming it)."""


# -- writing -----------------------------------------------------------------------------------------------

def write_json_atomic(path: str | os.PathLike, obj: Any) -> Path:
    """``obj`` as JSON (indent 1, keys in their order, a final newline) through :func:`write_text_atomic`."""
    return write_text_atomic(path, json.dumps(obj, indent=1) + "\n")


def write_csv_atomic(path: str | os.PathLike, header: Sequence[str], rows: Iterable[Sequence | Mapping]
                     ) -> Path:
    """A CSV (the :mod:`csv` module's default dialect, ``\\r\\n`` line ends) through
    :func:`write_text_atomic`: ``rows`` are sequences in ``header`` order, or mappings keyed by it."""
    buf = io.StringIO(newline="")
    rows = list(rows)
    if rows and isinstance(rows[0], Mapping):
        w = csv.DictWriter(buf, fieldnames=list(header))
        w.writeheader()
        w.writerows(rows)
    else:
        w = csv.writer(buf)
        w.writerow(list(header))
        w.writerows(rows)
    return write_text_atomic(path, buf.getvalue())


# -- the directory ---------------------------------------------------------------------------------------

def default_run_dir(config_name: str) -> Path:
    """``runs/<config name>``: where ``swarm2d evolve`` writes without ``--out``."""
    return Path("runs") / config_name


@dataclass(frozen=True)
class RunDir:
    """The files of one run directory ``path`` (see the module docstring)."""

    path: Path

    def __post_init__(self) -> None:
        object.__setattr__(self, "path", Path(self.path))

    @property
    def config(self) -> Path:
        return self.path / CONFIG_FILE

    @property
    def history(self) -> Path:
        return self.path / HISTORY_FILE

    @property
    def best_genome(self) -> Path:
        return self.path / BEST_GENOME_FILE

    @property
    def log(self) -> Path:
        return self.path / LOG_FILE

    @property
    def checkpoints(self) -> Path:
        return self.path / CHECKPOINT_DIR

    def holds_checkpoints(self) -> bool:
        """Whether ``checkpoints/`` exists and is not empty (a run was started here)."""
        return self.checkpoints.is_dir() and any(self.checkpoints.iterdir())

    def newest_checkpoint(self) -> tuple[int, Path] | None:
        """``(completed generations, file)`` of the newest checkpoint on disk, or ``None``."""
        found = _checkpoint_files(self.checkpoints, "ckpt") if self.checkpoints.is_dir() else []
        return found[-1] if found else None

    def remove_stale_temporaries(self) -> None:
        """Delete the ``.*.tmp`` files a killed write left in the directory and in ``checkpoints/``."""
        for stale in [*self.path.glob(".*.tmp"), *self.checkpoints.glob(".*.tmp")]:
            stale.unlink(missing_ok=True)

    def write_config(self, seed: int, experiment_raw: Mapping, init_from: Mapping | None = None) -> Path:
        """``config.json``: the run's seed and the experiment config as run (and, for a run started with
        ``--init-from``, ``init_from``: ``{"checkpoint": file, "generation": the source's}``)."""
        doc = {"seed": seed, "experiment": experiment_raw}
        if init_from is not None:
            doc["init_from"] = dict(init_from)
        return write_json_atomic(self.config, doc)


# -- genome files ----------------------------------------------------------------------------------------

def save_genome(path: Path, experiment, strategy_name: str, genome: Any, fitness: float,
                generation: int) -> None:
    """Write a self-contained genome file (the genome, its fitness and the experiment config), atomically."""
    from neuro.strategy import encode_state
    doc = {"format": GENOME_FORMAT, "version": 1, "strategy": strategy_name,
           "fitness": fitness if math.isfinite(fitness) else None,
           "generation": generation, "genome": encode_state(genome), "config": experiment.raw}
    write_json_atomic(path, doc)


def load_genome(run_or_genome: str):
    """``(experiment, genome, info)`` from a run directory (its best_genome.json) or a genome file.

    Raises:
        RunFileError: no such directory or file, or no best_genome.json in the directory.
        ConfigError: a malformed genome file (its JSON path named).
    """
    from neuro.strategy import decode_state
    from swarm2d.config import Experiment, read_json
    from swarm2d.errors import ConfigError
    from swarm2d.validation import check_genome, check_genome_file
    p = Path(run_or_genome)
    if p.is_dir():
        p = p / BEST_GENOME_FILE
        if not p.is_file():
            raise RunFileError(f"{run_or_genome}: no {BEST_GENOME_FILE} in this run directory (has it "
                               f"finished a generation?)")
    elif not p.is_file():
        raise RunFileError(f"{run_or_genome}: no such run directory or genome file")
    d = read_json(p)
    check_genome_file(d, str(p), GENOME_FORMAT)
    name = d["config"].get("checkpoint_file", p.parent.name)
    if not isinstance(name, str):
        name = p.parent.name
    try:
        experiment = Experiment.from_dict(d["config"], name=str(name), source=str(p))
    except ConfigError as exc:  # the config inside a genome file: its JSON paths start at "config"
        raise ConfigError(f"config.{exc.path}", exc.message, source=str(p)) from None
    try:
        genome = decode_state(d["genome"])
    except (KeyError, TypeError, ValueError, AttributeError) as exc:
        raise ConfigError("genome", f"cannot decode the genome ({type(exc).__name__})",
                          source=str(p)) from None
    check_genome(experiment, genome, d["strategy"], str(p))
    return experiment, genome, d


# -- history.csv -----------------------------------------------------------------------------------------

def write_history_csv(path: Path, history: Sequence[Mapping]) -> Path:
    """``history.csv``: the columns in :data:`HISTORY_FIELDS` order (records restored from a checkpoint
    come back with their keys sorted), then any others."""
    present = {k for rec in history for k in rec}
    keys = [k for k in HISTORY_FIELDS if k in present]
    for rec in history:
        keys += [k for k in rec if k not in keys]
    return write_csv_atomic(path, keys, history)


def read_history_csv(path: Path) -> list[dict]:
    """History rows with numbers parsed (empty cells NaN); ``[]`` when there is no file."""
    if not path.is_file():
        return []
    rows = []
    with open(path, newline="", encoding="utf-8") as fh:
        for row in csv.DictReader(fh):
            rows.append({k: (float(v) if v not in ("", None) else math.nan) for k, v in row.items()})
    return rows


# -- checkpoints -----------------------------------------------------------------------------------------

def save_checkpoint(path: str | os.PathLike, payload: dict, *, generation: int, config_hash: str) -> Path:
    """Encode ``payload`` and write a checkpoint file atomically (format: :mod:`swarm2d.checkpoint`)."""
    from swarm2d.checkpoint import dump_checkpoint  # the codec imports neuro (numba): not at start-up
    return write_text_atomic(path, dump_checkpoint(payload, generation=generation, config_hash=config_hash))


def load_checkpoint(path: str | os.PathLike, *, config_hash: str | None = None) -> dict:
    """Read and validate a checkpoint (:func:`swarm2d.checkpoint.parse_checkpoint`).

    Args:
        path: the file.
        config_hash: this run's :func:`swarm2d.checkpoint.config_hash`; ``None`` skips that check.

    Returns:
        ``{"generation": int, "config_hash": str, "payload": decoded payload}``.

    Raises:
        CheckpointError: one line naming the file and what is wrong; the file is left untouched.
    """
    from swarm2d.checkpoint import CheckpointError, parse_checkpoint
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise CheckpointError(f"checkpoint {path}: cannot read ({exc.strerror or exc})") from None
    except UnicodeDecodeError:
        raise CheckpointError(f"checkpoint {path}: corrupted (not UTF-8 text)") from None
    return parse_checkpoint(text, path, config_hash=config_hash)


def _checkpoint_files(directory: Path, prefix: str) -> list[tuple[int, Path]]:
    found = []
    for p in directory.iterdir():
        m = _CKPT_NAME.match(p.name)
        if m and m.group("prefix") == prefix:
            found.append((int(m.group("gen")), p))
    return sorted(found)


class CheckpointManager:
    """The checkpoints of one run directory: ``<prefix>_g<generation:06d>.json``, every ``k``, last ``n``.

    Nothing here deletes or rewrites a file that failed to load (only :meth:`prune` deletes, and only files
    older than the newest ``keep``).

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
        return _checkpoint_files(self.directory, self.prefix)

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
            CheckpointError: a file for this generation already exists (it is never overwritten), or it
                cannot be written (the older checkpoints are untouched).
        """
        from swarm2d.checkpoint import CheckpointError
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
