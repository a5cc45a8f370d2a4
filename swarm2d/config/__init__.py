"""Experiment configuration: files, the ``algorithm`` and ``world`` sections, placement, the experiment.

A config is JSON in the thesis's schema (Appendix A): ``checkpoint_file``, ``topology``, ``algorithm``,
``world``. It is loaded and validated completely before any work starts; every problem is reported as one
line naming the file, the JSON path, the offending value and what was expected::

    experiments/x.json: algorithm.population_size: expected an integer >= 2, got -3

The rooms:

* :mod:`swarm2d.config.files`: bundled experiments, reading JSON, ``--set path=value`` overrides;
* :mod:`swarm2d.config.algorithm`: the ``algorithm`` section (strategy, sizes, populations, evaluation);
* :mod:`swarm2d.config.world`: the ``world`` section (object groups, sensors, actuators, presets);
* :mod:`swarm2d.config.placement`: initializers and an episode's initial layout;
* :mod:`swarm2d.config.experiment`: the whole config, the rules across sections, size bounds.

Every section is checked with the shared validators of :mod:`neuro.checks` (:mod:`swarm2d.checks` binds
them to :class:`~swarm2d.errors.ConfigError`). The names below are those modules' public API.
"""

from swarm2d.config.algorithm import (
    STRATEGY_NAMES,
    AlgorithmConfig,
    EvaluationConfig,
    PopulationConfig,
    parse_algorithm,
    parse_evaluation,
)
from swarm2d.config.experiment import (
    BOUNDS,
    TOP_LEVEL_KEYS,
    Experiment,
    check_bounds,
    check_fitness_objects,
    load_experiment,
    param_space,
    population_config,
    run_experiment,
)
from swarm2d.config.files import (
    EXPERIMENTS_DIR,
    apply_override,
    bundled_experiments,
    load_raw,
    read_json,
    resolve_config_path,
    type_name,
)
from swarm2d.config.placement import Initializer, Placement, parse_initializer, place
from swarm2d.config.world import (
    TASK_VALUE,
    Clamp,
    CubeGroup,
    GroundGroup,
    LightGroup,
    Perturbation,
    RobotGroup,
    SchedulerGroup,
    WorldConfig,
)

__all__ = [
    "BOUNDS", "EXPERIMENTS_DIR", "STRATEGY_NAMES", "TOP_LEVEL_KEYS", "AlgorithmConfig", "Clamp", "CubeGroup",
    "EvaluationConfig", "Experiment", "GroundGroup", "Initializer", "LightGroup", "Perturbation",
    "TASK_VALUE", "Placement", "PopulationConfig", "RobotGroup", "SchedulerGroup", "WorldConfig",
    "apply_override",
    "bundled_experiments", "check_bounds", "check_fitness_objects", "load_experiment", "load_raw",
    "param_space", "parse_algorithm", "parse_evaluation", "parse_initializer", "place", "population_config",
    "read_json", "resolve_config_path", "run_experiment", "type_name",
]
