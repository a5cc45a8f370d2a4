"""A whole experiment config, validated before any work starts (thesis section 3.1.5, Appendix A).

:class:`Experiment` holds a config file's sections parsed (``topology`` by :mod:`neuro.topology`,
``algorithm`` by :mod:`swarm2d.config.algorithm`, ``world`` by :mod:`swarm2d.config.world`) and checks the
rules across them: a sensor the topology reads exists on the robot with that width, an output's actuator
exists, the task scheduler's length is the episode's, the fitness function finds the objects it needs
(:func:`check_fitness_objects`, from its registry entry), and the sizes are within :data:`BOUNDS`.
:func:`load_experiment` reads, overrides and validates a config given by path or bundled name.
"""

from __future__ import annotations

import copy
import json
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from neuro.checks import CheckError, did_you_mean
from neuro.query import ParamSpace
from neuro.topology import Topology, init_params
from swarm2d import checks
from swarm2d.config.algorithm import AlgorithmConfig, parse_algorithm
from swarm2d.config.bounds import BOUNDS, bound
from swarm2d.config.files import RUN_FILE_PREFIX, apply_override, read_config
from swarm2d.config.world import TASK_VALUE, TRANSMITTER, Clamp, WorldConfig
from swarm2d.errors import ConfigError
from swarm2d.fitness import FITNESS_FUNCTIONS, FitnessParams

TOP_LEVEL_KEYS = ("checkpoint_file", "topology", "algorithm", "world", "description", "analysis")

@dataclass(frozen=True)
class Experiment:
    """A validated experiment config (thesis schema: ``topology``, ``algorithm``, ``world``).

    Attributes:
        raw: the config as a JSON-able dict (after overrides); what checkpoints hash and workers receive.
        topology: the parsed network topology.
        algorithm: the parsed algorithm section.
        world: the parsed world section.
        name: config name (file stem).
        source: file it came from (None when built from a dict).
    """

    raw: Mapping[str, Any]
    topology: Topology
    algorithm: AlgorithmConfig
    world: WorldConfig
    name: str = "experiment"
    source: str | None = None

    @classmethod
    def from_dict(cls, cfg: Mapping, name: str = "experiment", source: str | None = None) -> Experiment:
        """Validate every section and the rules across them; raises :class:`ConfigError` (one line)."""
        from swarm2d.world import build_sensors  # the sensors' widths (swarm2d.world imports this package)
        try:
            checks.keys(cfg, "", TOP_LEVEL_KEYS, {"topology", "algorithm", "world"})
            topology = Topology.from_config(cfg["topology"])
            world = WorldConfig.from_dict(cfg["world"])
            algorithm = parse_algorithm(cfg["algorithm"])
            build_sensors({s.name: {"n": s.n, "sensor": s.sensor} for s in topology.stimuli},
                          world.robots.sensors, "topology.stimuli")
            for out in topology.outputs:
                if out.actuator not in world.robots.actuators:
                    raise ConfigError(f"topology.outputs.{out.name}.actuator",
                                      f"the robot group {world.robots.name!r} has no actuator "
                                      f"{out.actuator!r} "
                                      f"(it has: {', '.join(world.robots.actuators) or 'none'})")
            if algorithm.evolvable_object and algorithm.evolvable_object != world.robots.name:
                raise ConfigError("algorithm.evolvable_object",
                                  f"{algorithm.evolvable_object!r} is not the robot group (expected "
                                  f"{world.robots.name!r})")
            sched = world.scheduler
            if sched is not None and sched.params.total_timesteps != algorithm.evaluation_steps:
                raise ConfigError("algorithm.evaluation_steps",
                                  f"{algorithm.evaluation_steps} differs from the task scheduler's "
                                  f"total_timesteps {world.scheduler.params.total_timesteps}")
            check_fitness_objects(algorithm.fitness_function, world, algorithm.fitness_params)
            check_bounds(topology, algorithm, world)
        except ConfigError as exc:
            if exc.source is None and source is not None:
                raise ConfigError(exc.path, exc.message, source=source) from None
            raise
        except CheckError as exc:  # the topology's TopologyError
            raise ConfigError(exc.path or "topology", exc.message, source=source) from None
        return cls(raw=copy.deepcopy(dict(cfg)), topology=topology, algorithm=algorithm, world=world,
                   name=name, source=source)

    def with_overrides(self, **changes: Any) -> Experiment:
        """A copy with dotted-path changes, e.g. ``{"algorithm.evaluation_steps": 8000}``, re-validated."""
        return self.with_assignments([f"{path}={json.dumps(value)}" for path, value in changes.items()])

    def with_assignments(self, assignments: Sequence[str]) -> Experiment:
        """A copy with ``PATH=VALUE`` assignments applied in order (``--set``'s spelling: the value is
        JSON, else a string; :func:`~swarm2d.config.files.apply_override`), re-validated."""
        if not assignments:
            return self
        raw = copy.deepcopy(dict(self.raw))
        for assignment in assignments:
            apply_override(raw, assignment)
        return Experiment.from_dict(raw, self.name, self.source)

    def with_clamps(self, clamps: Sequence[Clamp]) -> Experiment:
        """A copy whose robots read the clamped stimuli at fixed values (lesions, ``--clamp``): each
        :class:`~swarm2d.config.world.Clamp` is appended to the robot group's ``stimuli_inhibition`` list
        (after the config's own, so a clamp wins where both replace a reading), or for the
        ``wireless_transmitter`` to its ``transmitter_override`` list (the robots send the value);
        re-validated."""
        if not clamps:
            return self
        group = self.world.robots
        for c in clamps:
            if c.stimulus == TRANSMITTER:
                if TRANSMITTER not in group.actuators:
                    raise ConfigError("--clamp", f"{c}: {group.name} has no {TRANSMITTER} to send the value")
            elif c.stimulus.split(":")[0] not in group.sensors:
                known = [*group.sensors, *([TRANSMITTER] if TRANSMITTER in group.actuators else [])]
                raise ConfigError("--clamp", f"{c.stimulus!r} is not a sensor of {group.name}"
                                  + (f" (nor its {TRANSMITTER})" if TRANSMITTER in group.actuators else "")
                                  + did_you_mean(c.stimulus, known))
            bad = [r for r in c.robots or () if r >= group.num_instances]
            if bad:
                raise ConfigError("--clamp", f"{c}: robot {bad[0]} does not exist ({group.name} has "
                                  f"{group.num_instances} robots, 0..{group.num_instances - 1})")
        raw = copy.deepcopy(dict(self.raw))
        perts = raw["world"]["objects"][group.name].setdefault("perturbations", {})
        listed = perts.get("stimuli_inhibition", [])
        listed = list(listed) if isinstance(listed, list) else [listed]
        sent = perts.get("transmitter_override", [])
        sent = list(sent) if isinstance(sent, list) else [sent]
        for c in clamps:
            robots = list(range(group.num_instances)) if c.robots is None else list(c.robots)
            if c.stimulus == TRANSMITTER:
                sent.append({"affected_robots": robots, "value": c.value})
            else:
                listed.append({"affected_robots": robots, "stimuli": c.stimulus, "replace_value": c.value})
        perts["stimuli_inhibition"] = listed
        if sent:
            perts["transmitter_override"] = sent
        return Experiment.from_dict(raw, self.name, self.source)

    def with_schedule(self, steps: int | None = None, slots: int | None = None) -> Experiment:
        """Episodes of ``steps`` ticks split into ``slots`` task slots (e.g. A-B-A-B: 8000 steps, 4 slots)."""
        changes: dict[str, Any] = {}
        objects = self.raw["world"]["objects"]
        sched = next((k for k, g in objects.items() if g.get("type") == "task_scheduler"), None)
        if steps is not None:
            changes["algorithm.evaluation_steps"] = int(steps)
            if sched:
                changes[f"world.objects.{sched}.params.total_timesteps"] = int(steps)
        if slots is not None:
            if not sched:
                raise ConfigError("world.objects", "--slots needs a task_scheduler object")
            changes[f"world.objects.{sched}.params.num_slots"] = int(slots)
        return self.with_overrides(**changes) if changes else self

    @property
    def informed(self) -> np.ndarray:
        """``(N,)`` bool: robots whose task input is not replaced by a perturbation (or is, by the task
        itself: ``replace_value: "task"``; the later perturbation wins)."""
        out = np.ones(self.world.n_robots, dtype=bool)
        for pert in self.world.robots.perturbations:
            if "task_sensor" in pert.stimuli:
                out[list(pert.affected_robots)] = pert.replace_value == TASK_VALUE
        return out


def check_fitness_objects(name: str, world: WorldConfig, params: FitnessParams | None = None) -> None:
    """The objects the fitness function ``name`` needs (its :class:`~swarm2d.fitness.FitnessEntry`:
    light colours, object types, a task scheduler) are in ``world``, and the robots its light term counts
    (``params.light.robots``) are in the swarm; else a :class:`ConfigError` naming what is missing."""
    n = world.robots.num_instances
    bad = [r for r in (params or FitnessParams()).light.robots if r >= n]
    if bad:
        raise ConfigError("algorithm.fitness_params.light.robots",
                          f"robot {bad[0]} is not in the swarm of {n} robots (indices 0-{n - 1})")
    need = FITNESS_FUNCTIONS[name]
    missing = set(need.light_colors) - {g.color for g in world.lights}
    if missing:
        raise ConfigError("world.objects", f"fitness function {name!r} needs light_source objects of colour "
                          f"{', '.join(sorted(missing))}")
    present = {"cube": bool(world.cubes), "ground_area": bool(world.grounds)}
    if not all(present[kind] for kind in need.object_types):
        raise ConfigError("world.objects", f"fitness function {name!r} needs "
                          f"{' and '.join(need.object_types)} objects")
    if need.scheduler and world.scheduler is None:
        raise ConfigError("world.objects", f"fitness function {name!r} needs a task_scheduler object")


def check_bounds(topology: Topology, algorithm: AlgorithmConfig, world: WorldConfig) -> None:
    """Sizes of a parsed config against :data:`BOUNDS`, its engine name against the backend registry and
    the wheel ensemble's width against the wheels.

    Raises:
        ConfigError: the JSON path, the value and the bound.
    """
    from backends import ALIASES, REGISTRY
    a = "algorithm"
    for key in ("population_size", "generations", "evaluation_steps", "num_evaluations"):
        bound(getattr(algorithm, key), key, f"{a}.{key}")
    objects = "world.objects"
    bound(world.robots.num_instances, "robots", f"{objects}.{world.robots.name}.num_instances")
    for groups, key in ((world.cubes, "cubes"), (world.lights, "lights"), (world.grounds, "ground_areas")):
        total = 0
        for g in groups:
            total += g.num_instances
            bound(total, key, f"{objects}.{g.name}.num_instances")
    total = 0
    for ens in topology.ensembles:
        bound(ens.n, "neurons_per_ensemble", f"topology.ensembles.{ens.name}.n")
        total += ens.n
        bound(total, "neurons", f"topology.ensembles.{ens.name}.n")
    for s in topology.stimuli:
        bound(s.n, "stimulus_width", f"topology.stimuli.{s.name}.n")
    positions = algorithm.evaluation_steps * (world.n_robots + world.n_cubes + world.n_lights)
    if positions > BOUNDS["episode_positions"]:
        raise ConfigError(f"{a}.evaluation_steps", f"{algorithm.evaluation_steps} steps x "
                          f"{world.n_robots + world.n_cubes + world.n_lights} objects = {positions} "
                          f"positions per episode is above the supported maximum "
                          f"{BOUNDS['episode_positions']} (episode_positions)")
    if world.engine not in REGISTRY and world.engine not in ALIASES:
        raise ConfigError("world.engine", f"unknown engine {world.engine!r}"
                          f"{did_you_mean(world.engine, [*REGISTRY, *ALIASES])}")
    wheels = world.robots.actuators.get("joint_velocity_actuator")
    if wheels is not None:
        for out in topology.outputs:
            width = out.stop - out.start
            if out.actuator == "joint_velocity_actuator" and width != len(wheels.joint_ids):
                n = len(wheels.joint_ids)
                raise ConfigError(f"topology.ensembles.{out.ensemble}.n",
                                  f"drives joint_velocity_actuator ({n} wheels): expected {n} neurons, "
                                  f"got {width}")


def load_experiment(name_or_path: str, overrides: Sequence[str] = ()) -> Experiment:
    """Read, override (``path=value``) and validate a config given by path or by bundled name, or the
    experiment of a run directory's ``config.json`` (named after the run directory)."""
    raw, path, prefix = read_config(name_or_path, list(overrides))
    if prefix:
        return run_experiment(raw, name=path.parent.name or path.stem, source=str(path))
    return Experiment.from_dict(raw, name=path.stem, source=str(path))


def run_experiment(saved: Mapping, name: str, source: str) -> Experiment:
    """The experiment object of a run directory's ``config.json`` (``source``), validated; its errors
    name the path inside that file (``experiment.algorithm...``)."""
    try:
        return Experiment.from_dict(saved, name=name, source=source)
    except ConfigError as exc:
        raise ConfigError(RUN_FILE_PREFIX + exc.path, exc.message, source=source) from None


def population_config(experiment: Experiment) -> dict:
    """The first ``algorithm.populations`` block as the plain dict NEAT and the query system take."""
    pops = experiment.algorithm.populations
    if not pops:
        raise ConfigError("algorithm.populations", "expected one population with objects/min_vals/max_vals")
    pop = next(iter(pops.values()))
    return {"objects": list(pop.objects), "min_vals": list(pop.min_vals), "max_vals": list(pop.max_vals),
            "params": dict(pop.params)}


def param_space(experiment: Experiment) -> tuple[ParamSpace, Any]:
    """``(space, template)``: the flat [0, 1] genome space of the ES strategies and the network it fills.

    The template is the topology's network drawn with a fixed seed (its structure: synapses with
    ``p < 1`` exist or not once and for all); the space is built on it, so ``space.set(template, x)``
    always matches (Table 3.1 queries, Eq. 4.10-4.11).
    """
    pop = population_config(experiment)
    template = init_params(experiment.topology, np.random.default_rng(0))
    space = ParamSpace(template, pop["objects"], pop["min_vals"], pop["max_vals"],
                       topology=experiment.topology)
    return space, template
