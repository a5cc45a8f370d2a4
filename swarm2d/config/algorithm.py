"""The ``algorithm`` section of a config (thesis section 3.1.5): strategy, sizes, populations, evaluation.

:func:`parse_algorithm` validates the section into an :class:`AlgorithmConfig` (NEAT's ``params`` are the
fields of :class:`neuro.neat.NeatParams`, Table 4.2 names, and are checked there); every problem is one
:class:`~swarm2d.errors.ConfigError` naming the JSON path::

    algorithm.population_size: expected an integer >= 2, got 1
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from neuro.checks import CheckError, did_you_mean
from swarm2d import checks
from swarm2d.errors import ConfigError
from swarm2d.fitness import FITNESS_FUNCTIONS, FitnessParams, parse_fitness_params

STRATEGY_NAMES = ("NEAT", "GA", "CMAES", "XNES", "SNES")
ES_PARAM_KEYS = ("encoding", "sigma", "elites")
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
    fitness_params: FitnessParams = FitnessParams()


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
    checks.keys(d, path, ("seeds", "reevaluate_elites", "reevaluate_trials"))
    seeds = checks.choice(d.get("seeds", "common"), f"{path}.seeds", ("common", "independent"))
    k = checks.num(d.get("reevaluate_elites", 0), f"{path}.reevaluate_elites", lo=0, integer=True)
    if k > population_size:
        raise ConfigError(f"{path}.reevaluate_elites", f"expected at most the population size "
                                                       f"{population_size}, got {k}")
    m = (checks.num(d["reevaluate_trials"], f"{path}.reevaluate_trials", lo=1, integer=True)
         if "reevaluate_trials" in d else None)
    return EvaluationConfig(seeds=seeds, reevaluate_elites=k, reevaluate_trials=m)


ALGORITHM_KEYS = ("name", "evolvable_object", "population_size", "generations", "evaluation_steps",
                  "num_evaluations", "fitness_function", "populations", "checkpoint_every", "checkpoint_keep",
                  "seed", "batch_size", "batch_timeout_s", "evaluation", "fitness_params")
ALGORITHM_REQUIRED = ("evaluation_steps", "fitness_function", "generations", "name", "num_evaluations",
                      "population_size")


def parse_population(p: Any, path: str, strategy: str) -> PopulationConfig:
    """Validate one ``algorithm.populations.NAME`` block of the strategy ``strategy``."""
    checks.keys(p, path, ("objects", "max_vals", "min_vals", "params"), {"objects", "max_vals", "min_vals"})
    objects = p["objects"]
    if not isinstance(objects, list) or not objects:
        raise ConfigError(f"{path}.objects", f"expected a non-empty list of queries, got {objects!r}")
    for k, q in enumerate(objects):
        if not isinstance(q, str) or not (q in QUERY_OBJECTS or q.startswith("synapses:weights:")):
            raise ConfigError(f"{path}.objects[{k}]", f"unknown query {q!r}{did_you_mean(q, QUERY_OBJECTS)}")
    bounds = {}
    for key in ("min_vals", "max_vals"):
        vals = p[key]
        if not isinstance(vals, list) or len(vals) != len(objects):
            raise ConfigError(f"{path}.{key}", f"expected a list of {len(objects)} numbers (one per "
                              f"object), got {vals!r}")
        bounds[key] = tuple(checks.num(v, f"{path}.{key}[{k}]") for k, v in enumerate(vals))
    for k, (lo, hi) in enumerate(zip(bounds["min_vals"], bounds["max_vals"], strict=True)):
        if not lo < hi:
            raise ConfigError(f"{path}.min_vals[{k}]", f"min {lo:g} must be < max {hi:g} (for {objects[k]})")
    params = checks.obj(p.get("params", {}), f"{path}.params")
    from neuro.strategy import get_strategy_class
    cls = get_strategy_class(strategy)
    if cls.evolves_topology:
        try:
            cls.check_params(params, f"{path}.params")
        except CheckError as exc:
            raise ConfigError(exc.path, exc.message) from None
    else:
        checks.keys(params, f"{path}.params", ES_PARAM_KEYS)
        if "sigma" in params:
            checks.num(params["sigma"], f"{path}.params.sigma", lo=0.0, lo_open=True)
        if "elites" in params:
            checks.num(params["elites"], f"{path}.params.elites", lo=0, integer=True)
    return PopulationConfig(tuple(objects), bounds["min_vals"], bounds["max_vals"], dict(params))


def parse_algorithm(d: Any, path: str = "algorithm") -> AlgorithmConfig:
    """Validate the ``algorithm`` section; raises :class:`ConfigError` on the first problem."""
    checks.keys(d, path, ALGORITHM_KEYS, ALGORITHM_REQUIRED)
    name = checks.choice(d["name"], f"{path}.name", STRATEGY_NAMES)
    pops_raw = checks.obj(d.get("populations", {}), f"{path}.populations")
    pops = {pname: parse_population(p, f"{path}.populations.{pname}", name) for pname, p in pops_raw.items()}
    fitness = checks.string(d["fitness_function"], f"{path}.fitness_function", nonempty=False)
    if fitness not in FITNESS_FUNCTIONS:
        raise ConfigError(f"{path}.fitness_function",
                          f"unknown fitness function {fitness!r}{did_you_mean(fitness, FITNESS_FUNCTIONS)}")

    def count(key: str, lo: int = 1) -> int:
        return checks.num(d[key], f"{path}.{key}", lo=lo, integer=True)

    evolvable = checks.string(d.get("evolvable_object", ""), f"{path}.evolvable_object", nonempty=False)
    sizes = {key: count(key, lo=2 if key == "population_size" else 1)
             for key in ("population_size", "generations", "evaluation_steps", "num_evaluations")}
    every = count("checkpoint_every") if "checkpoint_every" in d else 1
    keep = count("checkpoint_keep") if "checkpoint_keep" in d else 3
    extra: dict[str, Any] = {}
    if "seed" in d:
        extra["seed"] = count("seed", lo=0)
    if "batch_size" in d:
        extra["batch_size"] = count("batch_size")
    if "batch_timeout_s" in d:
        extra["batch_timeout_s"] = checks.num(d["batch_timeout_s"], f"{path}.batch_timeout_s", lo=0.0,
                                              lo_open=True)
    return AlgorithmConfig(name=name, evolvable_object=evolvable, **sizes, fitness_function=fitness,
                           populations=pops, checkpoint_every=every, checkpoint_keep=keep, extra=extra,
                           evaluation=parse_evaluation(d.get("evaluation"), f"{path}.evaluation",
                                                       sizes["population_size"]),
                           fitness_params=parse_fitness_params(d.get("fitness_params"),
                                                               f"{path}.fitness_params"))
