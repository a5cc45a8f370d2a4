"""Config files: the bundled experiments, reading JSON, ``--set`` overrides (thesis section 3.1.5).

A config is read (a JSON syntax error names its line and column), translated from the original
implementation's spelling if it uses it (:mod:`swarm2d.legacy`), and then ``--set path=value`` overrides are
applied (:func:`load_raw`); validation follows in :class:`swarm2d.config.Experiment`.
"""

from __future__ import annotations

import copy
import json
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from neuro.checks import did_you_mean
from swarm2d.errors import ConfigError


def _experiments_dir() -> Path:
    """The bundled experiments as package data: ``swarm2d/experiments`` (in the repository a symlink to the
    top-level ``experiments/`` folder, the source of truth; in a wheel the copied files), found through
    :mod:`importlib.resources`, so a name resolves from any directory in editable and wheel installs."""
    from importlib.resources import files
    return Path(str(files("swarm2d") / "experiments"))


#: folder of the bundled experiments (configs given by name are looked up here).
EXPERIMENTS_DIR = _experiments_dir()


def type_name(value: Any) -> str:
    """The JSON name of ``value``'s type with its article (``an object``, ``a list``, ``null``, ...)."""
    return {dict: "an object", list: "a list", str: "a string", bool: "a boolean", int: "an integer",
            float: "a number", type(None): "null"}.get(type(value), type(value).__name__)


def bundled_experiments() -> dict[str, str]:
    """``{name: description}`` of the bundled experiment configs (``swarm2d experiments``), sorted."""
    out = {}
    for f in sorted(EXPERIMENTS_DIR.glob("*.json")):
        if f.stem != "schema":
            desc = read_json(f).get("description", "")
            out[f.stem] = desc if isinstance(desc, str) else ""
    return out


def resolve_config_path(name_or_path: str) -> Path:
    """A path as given, or a bundled experiment by name (``communication`` -> experiments/communication.json).
    """
    p = Path(name_or_path)
    if p.is_file():
        return p
    for candidate in (p.with_suffix(".json"), EXPERIMENTS_DIR / p.name, EXPERIMENTS_DIR / f"{p.name}.json"):
        if candidate.is_file():
            return candidate
    known = sorted(f.stem for f in EXPERIMENTS_DIR.glob("*.json") if not f.stem.endswith("schema"))
    raise ConfigError("config", f"no config file {name_or_path!r}{did_you_mean(p.stem, known)}")


def read_json(path: str | os.PathLike) -> Any:
    """Parse a JSON file; a syntax error becomes one line with the file, line and column."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise ConfigError("config", f"cannot read {path}: {exc.strerror}", source=str(path)) from None
    except UnicodeDecodeError as exc:
        raise ConfigError(f"byte {exc.start}", f"not UTF-8 text ({exc.reason}); save the file as UTF-8",
                          source=str(path)) from None
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise ConfigError(f"line {exc.lineno} column {exc.colno}", f"invalid JSON: {exc.msg}",
                          source=str(path)) from None
    except RecursionError:
        raise ConfigError("(top level)", "JSON nested too deeply (more than ~1000 levels)",
                          source=str(path)) from None


#: the config blocks whose sections ``--set`` makes when missing: the per-backend physics options and the
#: fitness constants (every key below them optional, and checked when the config is parsed).
ON_DEMAND = ("world.physics", "algorithm.fitness_params")


def apply_override(cfg: dict, assignment: str) -> None:
    """Apply one ``path=value`` override in place; ``value`` is parsed as JSON, else taken as a string.

    ``path`` is dot-separated (``algorithm.population_size=50``); list items by index (``a.b.0=1``). A
    missing section is an error (a misspelt path), except under the optional blocks of
    :data:`ON_DEMAND`, which are made on demand (``world.physics.numba2d.robot_hold=0.68``,
    ``algorithm.fitness_params.light.steady=linear``).
    """
    if "=" not in assignment:
        raise ConfigError("--set", f"expected path=value, got {assignment!r}")
    path, _, raw = assignment.partition("=")
    keys = [k for k in path.strip().split(".") if k]
    if not keys:
        raise ConfigError("--set", f"empty path in {assignment!r}")
    try:
        value = json.loads(raw)
    except json.JSONDecodeError:
        value = raw
    node: Any = cfg
    for depth, key in enumerate(keys[:-1]):
        where = ".".join(keys[: depth + 1])
        if isinstance(node, list):
            node = node[_list_index(key, node, where)]
        elif isinstance(node, dict):
            if key not in node:
                if not any(where == o or where.startswith(o + ".") for o in ON_DEMAND):
                    raise ConfigError(where, f"--set names a missing section{did_you_mean(key, node)}")
                node[key] = {}  # an optional block of optional sections: made on demand
            node = node[key]
        else:
            raise ConfigError(where, f"--set cannot descend into {type_name(node)}")
    last = keys[-1]
    if isinstance(node, list):
        node[_list_index(last, node, path)] = value
    elif isinstance(node, dict):
        node[last] = value
    else:
        raise ConfigError(path, f"--set cannot assign inside {type_name(node)}")


def _list_index(key: str, node: list, where: str) -> int:
    try:
        idx = int(key)
    except ValueError:
        raise ConfigError(where, f"expected a list index, got {key!r}") from None
    if not -len(node) <= idx < len(node):
        raise ConfigError(where, f"index {idx} out of range for a list of {len(node)}")
    return idx


RUN_FILE_KEYS = frozenset({"seed", "experiment"})
"""The keys of a run directory's ``config.json`` (``swarm2d evolve`` writes it; ``init_from`` optional)."""
RUN_FILE_PREFIX = "experiment."
"""The JSON path of the experiment inside a run directory's ``config.json``, prefixed to its errors."""


def run_file_experiment(cfg: Any) -> dict | None:
    """The experiment config inside a run directory's ``config.json`` (``{"seed", "experiment"[,
    "init_from"]}``), or None when ``cfg`` is not one (an experiment config has neither key)."""
    if (isinstance(cfg, dict) and RUN_FILE_KEYS <= cfg.keys() and cfg.keys() <= RUN_FILE_KEYS | {"init_from"}
            and isinstance(cfg["experiment"], dict)):
        return cfg["experiment"]
    return None


def read_config(name_or_path: str, overrides: Sequence[str] = ()) -> tuple[dict, Path, str]:
    """:func:`load_raw`, and the JSON path of the experiment in the file: ``""``, or
    :data:`RUN_FILE_PREFIX` for a run directory's ``config.json`` (whose experiment is read, so that every
    command takes a run's config as it takes a bundled one; errors then name ``experiment.world...``)."""
    path = resolve_config_path(name_or_path)
    cfg = read_json(path)
    if not isinstance(cfg, dict):
        raise ConfigError("(top level)", f"expected an object, got {type_name(cfg)}", source=str(path))
    prefix = ""
    inner = run_file_experiment(cfg)
    if inner is not None:
        cfg, prefix = inner, RUN_FILE_PREFIX
    from swarm2d.legacy import from_original_if_needed  # the original implementation's spelling
    cfg = from_original_if_needed(copy.deepcopy(cfg), source=str(path))
    for assignment in overrides:
        try:
            apply_override(cfg, assignment)
        except ConfigError as exc:
            raise ConfigError(prefix + exc.path, exc.message, source=str(path)) from None
    return cfg, path, prefix


def load_raw(name_or_path: str, overrides: Sequence[str] = ()) -> tuple[dict, Path]:
    """Read a config (by path or bundled name, or a run directory's ``config.json``: its experiment) and
    apply overrides; returns the dict and its path."""
    cfg, path, _prefix = read_config(name_or_path, overrides)
    return cfg, path
