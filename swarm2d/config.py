"""Experiment configuration files: loading, overrides and strict validation (thesis section 3.1.5).

A config is JSON in the thesis's schema (Appendix A): ``checkpoint_file``, ``topology``, ``algorithm``,
``world``. It is loaded and validated completely before any work starts; every problem is reported as one
line naming the file, the JSON path, the offending value and what was expected::

    experiments/x.json: algorithm.population_size: expected an integer >= 1, got -3

Loading order: read the file (a JSON syntax error names its line and column), apply ``--set path=value``
overrides, then validate each section (``topology`` by :mod:`neuro.topology`, ``world`` by
:mod:`swarm2d.objects`, ``algorithm`` here) and the cross-section rules (a sensor the topology uses must
exist on the evolvable robot).
"""

from __future__ import annotations

import copy
import json
import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from swarm2d.errors import ConfigError, did_you_mean


def _experiments_dir() -> Path:
    """The bundled experiments as package data: ``swarm2d/experiments`` (in the repository a symlink to the
    top-level ``experiments/`` folder, the source of truth; in a wheel the copied files), found through
    :mod:`importlib.resources`, so a name resolves from any directory in editable and wheel installs."""
    from importlib.resources import files
    return Path(str(files("swarm2d") / "experiments"))


#: folder of the bundled experiments (configs given by name are looked up here).
EXPERIMENTS_DIR = _experiments_dir()

TOP_LEVEL_KEYS = {"checkpoint_file", "topology", "algorithm", "world", "description", "analysis"}
STRATEGY_NAMES = ("NEAT", "GA", "CMAES", "XNES", "SNES")


# -- small typed readers: each raises a one-line ConfigError naming the path -------------------------------

def _type_name(value: Any) -> str:
    return {dict: "an object", list: "a list", str: "a string", bool: "a boolean", int: "an integer",
            float: "a number", type(None): "null"}.get(type(value), type(value).__name__)


def check_keys(obj: Mapping, path: str, allowed: set[str] | frozenset[str], required: set[str] = frozenset(),
               ) -> None:
    """Unknown keys and missing required keys are errors (with a did-you-mean)."""
    if not isinstance(obj, Mapping):
        raise ConfigError(path, f"expected an object, got {_type_name(obj)}")
    for key in obj:
        if key not in allowed:
            raise ConfigError(f"{path}.{key}" if path else key, f"unknown key{did_you_mean(key, allowed)}")
    for key in sorted(required):
        if key not in obj:
            raise ConfigError(f"{path}.{key}" if path else key, "missing required key")


def get_int(obj: Mapping, key: str, path: str, default: Any = ..., minimum: int | None = None) -> int:
    """An integer (not a bool) at ``obj[key]``, at least ``minimum``."""
    if key not in obj:
        if default is ...:
            raise ConfigError(f"{path}.{key}", "missing required key")
        return default
    value = obj[key]
    if isinstance(value, bool) or not isinstance(value, int):
        if isinstance(value, float) and value.is_integer():
            value = int(value)
        else:
            raise ConfigError(f"{path}.{key}", f"expected an integer, got {_type_name(value)} {value!r}")
    if minimum is not None and value < minimum:
        raise ConfigError(f"{path}.{key}", f"expected an integer >= {minimum}, got {value}")
    return value


def get_float(obj: Mapping, key: str, path: str, default: Any = ..., minimum: float | None = None,
              maximum: float | None = None, strict_min: bool = False) -> float:
    """A finite number at ``obj[key]`` within the given bounds."""
    if key not in obj:
        if default is ...:
            raise ConfigError(f"{path}.{key}", "missing required key")
        return default
    value = obj[key]
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ConfigError(f"{path}.{key}", f"expected a number, got {_type_name(value)} {value!r}")
    value = float(value)
    if value != value or value in (float("inf"), float("-inf")):
        raise ConfigError(f"{path}.{key}", f"expected a finite number, got {value}")
    if minimum is not None and (value <= minimum if strict_min else value < minimum):
        raise ConfigError(f"{path}.{key}", f"expected a number {'>' if strict_min else '>='} {minimum}, "
                                          f"got {value:g}")
    if maximum is not None and value > maximum:
        raise ConfigError(f"{path}.{key}", f"expected a number <= {maximum}, got {value:g}")
    return value


def get_str(obj: Mapping, key: str, path: str, default: Any = ..., choices: tuple[str, ...] | None = None
            ) -> str:
    """A string at ``obj[key]``, one of ``choices`` if given."""
    if key not in obj:
        if default is ...:
            raise ConfigError(f"{path}.{key}", "missing required key")
        return default
    value = obj[key]
    if not isinstance(value, str):
        raise ConfigError(f"{path}.{key}", f"expected a string, got {_type_name(value)} {value!r}")
    if choices is not None and value not in choices:
        raise ConfigError(f"{path}.{key}", f"unknown value {value!r}{did_you_mean(value, choices)}")
    return value


def get_bool(obj: Mapping, key: str, path: str, default: Any = ...) -> bool:
    """A JSON boolean at ``obj[key]``."""
    if key not in obj:
        if default is ...:
            raise ConfigError(f"{path}.{key}", "missing required key")
        return default
    value = obj[key]
    if not isinstance(value, bool):
        raise ConfigError(f"{path}.{key}", f"expected true or false, got {_type_name(value)} {value!r}")
    return value


# -- the algorithm section ----------------------------------------------------------------------------

ES_PARAM_KEYS = {"encoding", "sigma", "elites"}
"""``populations.NAME.params`` keys of the ES strategies (GA, CMAES, XNES, SNES); NEAT's are the fields of
:class:`neuro.neat.NeatParams` (Table 4.2 names) and are validated there."""
QUERY_OBJECTS = ("synapses:weights:all", "synapses:weights:sensory", "synapses:weights:hidden",
                 "synapses:weights:motor", "neurons:bias:all", "neurons:tau:all", "neurons:gain:all",
                 "learning_rule:params:all")


@dataclass(frozen=True)
class PopulationConfig:
    """One evolvable subpopulation (``algorithm.populations.NAME``).

    Attributes:
        objects: Table 3.1 queries of the evolved parameters.
        min_vals, max_vals: bounds per query (Eq. 4.10-4.11; for ``neurons:tau`` the log10 exponent bounds).
        params: strategy hyperparameters (Table 4.2 names for NEAT).
    """

    objects: tuple[str, ...]
    min_vals: tuple[float, ...]
    max_vals: tuple[float, ...]
    params: Mapping[str, Any]


@dataclass(frozen=True)
class AlgorithmConfig:
    """The ``algorithm`` section (thesis 3.1.5)."""

    name: str
    evolvable_object: str
    population_size: int
    generations: int
    evaluation_steps: int
    num_evaluations: int
    fitness_function: str
    populations: Mapping[str, PopulationConfig]
    checkpoint_every: int = 1
    checkpoint_keep: int = 3
    extra: Mapping[str, Any] = field(default_factory=dict)
    evaluation: EvaluationConfig = field(default_factory=lambda: EvaluationConfig())


@dataclass(frozen=True)
class EvaluationConfig:
    """``algorithm.evaluation``: how genomes are evaluated (docs/evolution.md section 5; not in the thesis).

    Attributes:
        seeds: ``"common"`` (default: every genome of a generation on the same trial seeds, common random
            numbers, as the thesis's simulator) or ``"independent"`` (per-genome trial seeds).
        reevaluate_elites: re-evaluate the K best genomes of each generation before selection (0: off).
        reevaluate_trials: further trials per re-evaluated genome (``None``: ``num_evaluations``); their
            fitness becomes the aggregate over all of their trials.
    """

    seeds: str = "common"
    reevaluate_elites: int = 0
    reevaluate_trials: int | None = None


def parse_evaluation(d: Any, path: str, population_size: int) -> EvaluationConfig:
    """Validate ``algorithm.evaluation`` (absent: the defaults)."""
    if d is None:
        return EvaluationConfig()
    check_keys(d, path, {"seeds", "reevaluate_elites", "reevaluate_trials"})
    seeds = get_str(d, "seeds", path, default="common", choices=("common", "independent"))
    k = get_int(d, "reevaluate_elites", path, default=0, minimum=0)
    if k > population_size:
        raise ConfigError(f"{path}.reevaluate_elites", f"expected at most the population size "
                                                       f"{population_size}, got {k}")
    m = get_int(d, "reevaluate_trials", path, default=None, minimum=1)
    return EvaluationConfig(seeds=seeds, reevaluate_elites=k, reevaluate_trials=m)


ALGORITHM_KEYS = {"name", "evolvable_object", "population_size", "generations", "evaluation_steps",
                  "num_evaluations", "fitness_function", "populations", "checkpoint_every", "checkpoint_keep",
                  "seed", "batch_size", "batch_timeout_s", "evaluation"}


def parse_algorithm(d: Mapping, path: str = "algorithm") -> AlgorithmConfig:
    """Validate the ``algorithm`` section; raises :class:`ConfigError` on the first problem."""
    from swarm2d.fitness import FITNESS_FUNCTIONS

    check_keys(d, path, ALGORITHM_KEYS, {"name", "population_size", "generations", "evaluation_steps",
                                         "num_evaluations", "fitness_function"})
    name = get_str(d, "name", path, choices=STRATEGY_NAMES)
    pops_raw = d.get("populations", {})
    check_keys(pops_raw, f"{path}.populations", set(pops_raw) if isinstance(pops_raw, Mapping) else set())
    pops = {}
    for pname, p in pops_raw.items():
        ppath = f"{path}.populations.{pname}"
        check_keys(p, ppath, {"objects", "max_vals", "min_vals", "params"},
                   {"objects", "max_vals", "min_vals"})
        objects = p["objects"]
        if not isinstance(objects, list) or not objects:
            raise ConfigError(f"{ppath}.objects", f"expected a non-empty list of queries, got {objects!r}")
        for k, q in enumerate(objects):
            if not isinstance(q, str) or not (q in QUERY_OBJECTS or q.startswith("synapses:weights:")):
                raise ConfigError(f"{ppath}.objects[{k}]", f"unknown query {q!r}"
                                  f"{did_you_mean(str(q), QUERY_OBJECTS)}")
        bounds = {}
        for key in ("min_vals", "max_vals"):
            vals = p[key]
            if not isinstance(vals, list) or len(vals) != len(objects):
                raise ConfigError(f"{ppath}.{key}", f"expected a list of {len(objects)} numbers (one per "
                                  f"object), got {vals!r}")
            for k, v in enumerate(vals):
                if isinstance(v, bool) or not isinstance(v, (int, float)):
                    raise ConfigError(f"{ppath}.{key}[{k}]", f"expected a number, got {v!r}")
            bounds[key] = tuple(float(v) for v in vals)
        for k, (lo, hi) in enumerate(zip(bounds["min_vals"], bounds["max_vals"], strict=True)):
            if not lo < hi:
                raise ConfigError(f"{ppath}.min_vals[{k}]", f"min {lo:g} must be < max {hi:g} "
                                  f"(for {objects[k]})")
        params = p.get("params", {})
        from neuro.strategy import get_strategy_class
        strategy = get_strategy_class(name)
        if strategy.evolves_topology:
            try:
                strategy.check_params(params, f"{ppath}.params")
            except ValueError as exc:
                raise ConfigError(*str(exc).split(": ", 1)) from None
        else:
            check_keys(params, f"{ppath}.params", ES_PARAM_KEYS)
            for key in ("sigma",):
                if key in params:
                    get_float(params, key, f"{ppath}.params", minimum=0.0, strict_min=True)
            if "elites" in params:
                get_int(params, "elites", f"{ppath}.params", minimum=0)
        pops[pname] = PopulationConfig(tuple(objects), bounds["min_vals"], bounds["max_vals"], dict(params))
    fitness = get_str(d, "fitness_function", path)
    if fitness not in FITNESS_FUNCTIONS:
        raise ConfigError(f"{path}.fitness_function",
                          f"unknown fitness function {fitness!r}{did_you_mean(fitness, FITNESS_FUNCTIONS)}")
    return AlgorithmConfig(
        name=name,
        evolvable_object=get_str(d, "evolvable_object", path, default=""),
        population_size=get_int(d, "population_size", path, minimum=2),
        generations=get_int(d, "generations", path, minimum=1),
        evaluation_steps=get_int(d, "evaluation_steps", path, minimum=1),
        num_evaluations=get_int(d, "num_evaluations", path, minimum=1),
        fitness_function=fitness,
        populations=pops,
        checkpoint_every=get_int(d, "checkpoint_every", path, default=1, minimum=1),
        checkpoint_keep=get_int(d, "checkpoint_keep", path, default=3, minimum=1),
        extra={**({"seed": get_int(d, "seed", path, minimum=0)} if "seed" in d else {}),
               **({"batch_size": get_int(d, "batch_size", path, minimum=1)} if "batch_size" in d else {}),
               **({"batch_timeout_s": get_float(d, "batch_timeout_s", path, minimum=0.0, strict_min=True)}
                  if "batch_timeout_s" in d else {})},
        evaluation=parse_evaluation(d.get("evaluation"), f"{path}.evaluation",
                                    get_int(d, "population_size", path, minimum=2)),
    )


# -- files and overrides ------------------------------------------------------------------------------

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


def apply_override(cfg: dict, assignment: str) -> None:
    """Apply one ``path=value`` override in place; ``value`` is parsed as JSON, else taken as a string.

    ``path`` is dot-separated (``algorithm.population_size=50``); list items by index (``a.b.0=1``).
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
                raise ConfigError(where, f"--set names a missing section{did_you_mean(key, node)}")
            node = node[key]
        else:
            raise ConfigError(where, f"--set cannot descend into {_type_name(node)}")
    last = keys[-1]
    if isinstance(node, list):
        node[_list_index(last, node, path)] = value
    elif isinstance(node, dict):
        node[last] = value
    else:
        raise ConfigError(path, f"--set cannot assign inside {_type_name(node)}")


def _list_index(key: str, node: list, where: str) -> int:
    try:
        idx = int(key)
    except ValueError:
        raise ConfigError(where, f"expected a list index, got {key!r}") from None
    if not -len(node) <= idx < len(node):
        raise ConfigError(where, f"index {idx} out of range for a list of {len(node)}")
    return idx


def load_raw(name_or_path: str, overrides: list[str] = ()) -> tuple[dict, Path]:
    """Read a config (by path or bundled name) and apply overrides; returns the dict and its path."""
    path = resolve_config_path(name_or_path)
    cfg = read_json(path)
    if not isinstance(cfg, dict):
        raise ConfigError("(top level)", f"expected an object, got {_type_name(cfg)}", source=str(path))
    from swarm2d.legacy import from_original_if_needed  # the original implementation's spelling
    cfg = from_original_if_needed(copy.deepcopy(cfg), source=str(path))
    for assignment in overrides:
        try:
            apply_override(cfg, assignment)
        except ConfigError as exc:
            raise ConfigError(exc.path, exc.message, source=str(path)) from None
    return cfg, path
