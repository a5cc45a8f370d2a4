"""Experiments end to end: genomes -> controllers, episodes -> fitness and traces.

An :class:`~swarm2d.config.Experiment` (a whole config file, validated before any work starts by
:func:`swarm2d.config.load_experiment`) runs here: :class:`EpisodeRunner` builds the world once (on the
chosen backend) and runs episodes of a homogeneous swarm: every robot gets the same genome (thesis section
3.1.4), the task scheduler's slots run in order, and the fitness function of the config scores each task
on its own slots (Eq. 4.3-4.8).

One episode, tick ``t = 0 .. T-1``: the world tick of :mod:`swarm2d.world` (scripted objects, sensors,
controller, actuators, IR, physics); after it, the robots', cubes' and lights' positions go into
preallocated ``(T, ...)`` arrays from which the fitness is computed at the end (and a :class:`Trace` is
assembled when recording).

Seeds: an episode takes one trial seed of the run's :class:`~swarm2d.seeding.SeedTree`; its components
``init``, ``sensor_noise``, ``medium``, ``actuator_noise`` feed the world and ``decoder`` the stochastic
decoders (the softmax grasp action), so an episode is a pure function of (genome, seed, backend).
"""

from __future__ import annotations

import atexit
import json
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from backends import backend_class
from neuro.controller import CTRNNController
from neuro.network import NetworkParams
from swarm2d import tick_kernels
from swarm2d.batch import BlockDraws, WorldBatch
from swarm2d.config import Experiment, param_space, population_config
from swarm2d.config.placement import PlacementCache
from swarm2d.fitness import EpisodeArrays, TaskScores, make_fitness
from swarm2d.seeding import rng_from_seed
from swarm2d.trace import Trace
from swarm2d.world import World, WorldRngs


def genome_compiler(experiment: Experiment):
    """``f(genome) -> NetworkParams`` for the experiment's strategy (NEAT dicts or ES vectors in [0, 1])."""
    from neuro.strategy import get_strategy_class
    cls = get_strategy_class(experiment.algorithm.name)
    if cls.evolves_topology:
        return cls.genome_compiler(experiment.topology, population_config(experiment))
    space, template = param_space(experiment)
    return lambda genome: space.set(template, np.asarray(genome, dtype=np.float64), clip=True)


# -- episodes ---------------------------------------------------------------------------------------------

class SwarmController:
    """Adapts the batched CTRNN to the world's controller protocol (actions keyed by actuator); the
    decoders draw from ``rng`` (a trial seed's ``decoder`` component)."""

    def __init__(self, ctrl: CTRNNController, rng: np.random.Generator):
        self.ctrl = ctrl
        self.rng = rng

    def reset(self) -> None:
        self.ctrl.reset()

    def step(self, obs: np.ndarray) -> dict[str, np.ndarray]:
        self.ctrl.step(obs)
        return self.ctrl.decode(self.rng, by="actuator")


@dataclass(frozen=True)
class EpisodeResult:
    """Fitness of one episode (and its trace when recorded).

    Attributes:
        scores: per-task scores and the combined fitness.
        trace: the recorded episode, or None.
        wall_s: wall-clock time of the episode, s.
    """

    scores: TaskScores
    trace: Trace | None
    wall_s: float


class EpisodeRunner:
    """Runs episodes of one experiment on one backend, reusing the world between episodes.

    Args:
        experiment: the validated experiment.
        backend: backend name (default: the config's ``engine``).
        noise: False turns the sensors' noise off.
        backend_kwargs: keyword arguments of the backend (over the config's ``world.physics`` options for it,
            which are over the backend's :attr:`~backends.base.Backend.episode_kwargs`).
    """

    def __init__(self, experiment: Experiment, backend: str | None = None, noise: bool = True,
                 backend_kwargs: Mapping | None = None):
        self.experiment = experiment
        self.backend_name = backend or experiment.world.engine
        stimuli = {s.name: {"n": s.n, "sensor": s.sensor} for s in experiment.topology.stimuli}
        cls = backend_class(self.backend_name)
        kwargs = {**cls.episode_kwargs, **experiment.world.backend_options(self.backend_name),
                  **dict(backend_kwargs or {})}
        self._world_args = (stimuli, noise, kwargs)
        self._placements: PlacementCache | None = None  # shared by every world of the runner
        self.world = self.make_world()
        self._batch_worlds: list[World] = []  # the worlds of run_batch (built on first use, then reused)
        self.max_batch = cls.max_batch
        """Episodes per :meth:`run_batch` call of :meth:`EpisodeFitness.batch` (the backend's
        :attr:`~backends.base.Backend.max_batch`: pybullet3d 1, 64 otherwise)."""
        self.fitness = make_fitness(experiment.algorithm.fitness_function,
                                    params=experiment.algorithm.fitness_params)
        self.steps = experiment.algorithm.evaluation_steps
        self.n = experiment.world.n_robots
        self.informed = experiment.informed
        self._compile = None
        world = self.world
        self.light_colors, self.ground_colors = (np.array(c) for c in _colors(world))

    def close(self) -> None:
        """Release the backends (pybullet holds a physics client per world)."""
        for world in [self.world, *self._batch_worlds]:
            world.backend.close()

    @property
    def compile(self):
        if self._compile is None:
            self._compile = genome_compiler(self.experiment)
        return self._compile

    def make_world(self) -> World:
        """A new :class:`~swarm2d.world.World` of the experiment on the runner's backend, observations in
        the topology's stimulus order (the runner's own is :attr:`world`; :class:`swarm2d.batch.WorldBatch`
        takes several)."""
        stimuli, noise, kwargs = self._world_args
        world = World(self.experiment.world, stimuli, backend=self.backend_name, noise=noise,
                      backend_kwargs=kwargs)
        if self._placements is None:
            self._placements = PlacementCache(world.config, world.spec.radius)
        world.placements = self._placements
        self._add_visuals(world)
        return world

    @staticmethod
    def _add_visuals(world: World) -> None:
        """The 3D visuals (lights, ground areas) in a backend that draws them, in every world alike: in
        pybullet3d even collision-free visual bodies change the solver's results (measured: a
        post-evaluation trial scored 0.284 with them and 0.325 without), so a recorded or rendered
        episode must run in the same world as an evaluated one."""
        be = world.backend
        if "visuals" not in be.capabilities:
            return
        lights, grounds = _colors(world)
        if lights:
            be.add_lights(np.asarray(world.view.lights), lights)
        if grounds:
            be.add_ground_areas(np.asarray(world.view.ground), grounds)

    def run(self, genome: Any = None, seed: Any = 0, *, params: NetworkParams | None = None,
            record: bool = False, record_activity: bool = True) -> EpisodeResult:
        """One episode of the homogeneous swarm.

        Args:
            genome: a strategy genome (compiled with :func:`genome_compiler`), or
            params: an already compiled network.
            seed: a trial seed (``SeedTree.trial_seeds``), an int, or a tuple of ints.
            record: also return a :class:`Trace`.
            record_activity: include the network's firing rates in the trace.

        Returns:
            :class:`EpisodeResult`.
        """
        t_start = time.perf_counter()
        if params is None:
            params = self.compile(genome)
        world, n, T = self.world, self.n, self.steps
        ctrl = CTRNNController([params], self.experiment.topology, rows_per_genome=n)
        swarm = SwarmController(ctrl, rng_from_seed(seed, "decoder"))
        start = world.reset(world_rngs(seed), controller=swarm)
        cube_start = np.array(start.cubes[:, :2])  # x_c before the first tick (Eq. 4.7 of a slot at t = 0)
        L, M = len(world.light_colors), world.config.n_cubes
        robot_xy = np.empty((T, n, 2))
        cube_xy = np.empty((T, M, 2))
        light_xy = np.empty((T, L, 2))
        task = np.empty(T, dtype=np.int64)
        if record:
            poses = np.empty((T, n, 3))
            cube_pose = np.empty((T, M, 3))
            carried = np.empty((T, n), dtype=np.int64)
            K = world.transmitter.width if world.transmitter is not None else 0
            messages = np.zeros((T, n, K))
            H = ctrl.max_neurons if record_activity else 0
            activity = np.zeros((T, n, H))
        for t in range(T):
            rec = world.tick(swarm)
            state = rec.state
            world.store_xy(t, state.poses, state.cubes, rec.sensed.lights, robot_xy, cube_xy, light_xy)
            task[t] = rec.task
            if record:
                poses[t] = state.poses
                cube_pose[t] = state.cubes
                carried[t] = state.carried
                if K:
                    messages[t] = rec.messages
                if H:
                    activity[t] = ctrl.activities
        ground = np.asarray(world.view.ground)
        ep = self._episode_arrays(robot_xy, cube_xy, light_xy, task, ground, cube_start)
        slots = ep.slots
        scores = self.fitness(ep)
        trace = None
        if record:
            nest = -1
            if len(ground) and "yellow" in set(self.light_colors) and M:
                beacon = ep.light("yellow")[0]
                nest = int(np.argmin(np.linalg.norm(ground[:, :2] - beacon, axis=1)))
            trace = Trace(robot_pose=poses, cube_pose=cube_pose, light_xy=light_xy,
                          light_colors=self.light_colors, ground=ground, ground_colors=self.ground_colors,
                          nest=nest, task=task, slots=np.array(slots, dtype=np.int64).reshape(-1, 3),
                          informed=self.informed.copy(), messages=messages, activity=activity,
                          carried=carried, per_task_fitness=scores.per_task, fitness=scores.total,
                          meta={"dt_s": float(world.backend.dt), "backend": self.backend_name,
                                "seed": [int(s) for s in np.atleast_1d(seed)],
                                "config_name": self.experiment.name,
                                "width": world.config.width, "height": world.config.height,
                                "robot_radius": world.spec.radius, "cube_side": world.cube_side,
                                "n_tasks": int(len(scores.per_task))})
        return EpisodeResult(scores, trace, time.perf_counter() - t_start)

    def _episode_arrays(self, robot_xy, cube_xy, light_xy, task, ground, cube_start) -> EpisodeArrays:
        """What the fitness functions read of one episode (``(T, ...)`` position arrays, its slots)."""
        sched = self.world.scheduler
        T = task.size
        slot_of_tick = sched.slots(T) if sched is not None else np.zeros(T)
        return EpisodeArrays(robot_xy=robot_xy, light_xy=light_xy, light_colors=list(self.light_colors),
                             cube_xy=cube_xy, ground_xy=ground[:, :2], ground_radius=ground[:, 2],
                             ground_colors=list(self.ground_colors), slots=_slots(task, slot_of_tick),
                             informed=self.informed, cube_xy_start=cube_start)

    def run_batch(self, genomes: Sequence[Any] | None = None, seeds: Sequence[Any] = (), *,
                  params: Sequence[NetworkParams] | None = None,
                  compiled: bool | None = None) -> list[TaskScores]:
        """Episodes ``(genomes[b], seeds[b])`` in lockstep on a :class:`swarm2d.batch.WorldBatch`.

        Episode ``b`` scores exactly what :meth:`run` gives for ``(genomes[b], seeds[b])`` (same numbers,
        whatever the other episodes of the batch; ``tests/world/test_batch.py``), at a fraction of the
        cost per robot-step: the sensor pass, the IR medium, the network and the decoders run once per
        tick for the whole batch.

        On ``numba2d`` the whole episode runs in numba (:class:`swarm2d.compiled.CompiledEpisode`: the
        same kernels and draws as the per-tick path, so the same scores bit for bit).

        Args:
            genomes: ``B`` strategy genomes, or
            params: ``B`` compiled networks.
            seeds: ``B`` trial seeds.
            compiled: run all ticks in one compiled call per chunk (default: whenever the batch supports
                it, :func:`swarm2d.compiled.supports`); False: the per-tick path; True: the compiled
                path or ``ValueError``.

        Returns:
            ``B`` :class:`TaskScores`.
        """
        if params is None:
            params = [self.compile(g) for g in (genomes or ())]
        arrays = self.batch_arrays(list(params), seeds, compiled=compiled)
        return [self.fitness(self._episode_arrays(*(x[b] for x in arrays))) for b in range(len(arrays[0]))]

    def batch_arrays(self, params: Sequence[NetworkParams], seeds: Sequence[Any], *,
                     compiled: bool | None = None):
        """The episodes of :meth:`run_batch` up to what the fitness reads: ``(robot_xy (B, T, N, 2),
        cube_xy (B, T, M, 2), light_xy (B, T, L, 2), task (B, T), ground (B, G, 3), cube_start (B, M, 2))``
        (``compiled`` as :meth:`run_batch`)."""
        params = list(params)
        B, n, T = len(params), self.n, self.steps
        if B != len(seeds):
            raise ValueError(f"{B} genomes for {len(seeds)} seeds")
        M, L = self.experiment.world.n_cubes, len(self.world.light_colors)
        if B == 0:
            return (np.zeros((0, T, n, 2)), np.zeros((0, T, M, 2)), np.zeros((0, T, L, 2)),
                    np.zeros((0, T), dtype=np.int64), np.zeros((0, len(self.world.ground_colors), 3)),
                    np.zeros((0, M, 2)))
        while len(self._batch_worlds) < B:
            self._batch_worlds.append(self.make_world())
        batch = WorldBatch(self._batch_worlds[:B])
        ctrl = CTRNNController(params, self.experiment.topology, rows_per_genome=n)
        decoder_gens = [rng_from_seed(s, "decoder") for s in seeds]
        swarm = SwarmController(ctrl, BlockDraws(decoder_gens, "random"))
        batch.reset([world_rngs(s) for s in seeds])
        ctrl.reset()
        cube_start = batch.cubes[:, :, :2].copy()
        if compiled is not False and T > 0:
            from swarm2d.compiled import CompiledEpisode, supports
            if supports(batch, ctrl):
                ep = CompiledEpisode(batch, ctrl, decoder_gens, T)
                ep.run()
                return ep.robot_xy, ep.cube_xy, ep.light_xy, ep.task.T, batch.ground.copy(), cube_start
        if compiled:
            raise ValueError("compiled=True needs every world on numba2d and a supported topology")
        robot_xy = np.empty((B, T, n, 2))
        cube_xy = np.empty((B, T, M, 2))
        light_xy = np.empty((B, T, L, 2))
        task = np.empty((T, B), dtype=np.int64)
        store = tick_kernels.store_xy_batch
        for t in range(T):
            batch.tick(swarm)
            store(t, batch.poses, batch.cubes, batch.lights, robot_xy, cube_xy, light_xy)
            task[t] = batch.task
        return robot_xy, cube_xy, light_xy, task.T, batch.ground.copy(), cube_start


def _colors(world: World) -> tuple[list, list]:
    """The world's light and ground-area colours as palette values (what traces and 3D visuals show)."""
    return ([world.palette[c] for c in world.light_colors], [world.palette[c] for c in world.ground_colors])


def world_rngs(seed: Any) -> WorldRngs:
    """The world's generators of one trial seed (its ``init``, ``sensor_noise``, ``medium`` and
    ``actuator_noise`` components)."""
    return WorldRngs(init=rng_from_seed(seed, "init"), sensors=rng_from_seed(seed, "sensor_noise"),
                     medium=rng_from_seed(seed, "medium"), actuators=rng_from_seed(seed, "actuator_noise"))


def _slots(task: np.ndarray, slot_of_tick: np.ndarray | None = None) -> list[tuple[int, int, int]]:
    """The scheduler's slots as ``[(task, t0, t1), ...]``, cut where the slot index changes.

    Two consecutive slots of the same task (possible with ``repeat: reshuffle``) stay two slots, each
    scored on its own (its own transit phase, its own cube start positions).
    """
    if task.size == 0:
        return []
    key = task if slot_of_tick is None else slot_of_tick
    cuts = np.flatnonzero(np.diff(key)) + 1
    starts = np.concatenate([[0], cuts])
    ends = np.concatenate([cuts, [task.size]])
    return [(int(task[s]), int(s), int(e)) for s, e in zip(starts, ends, strict=True)]


# -- the fitness function the evaluator ships to workers -------------------------------------------------

_RUNNERS: dict[tuple[str, str, str], EpisodeRunner] = {}
atexit.register(_RUNNERS.clear)  # free the engines' worlds before the interpreter tears their modules down


def cached_runner(raw_json: str, backend: str | None, name: str = "experiment") -> EpisodeRunner:
    """The worker process's :class:`EpisodeRunner` for an experiment given as JSON (built once).

    ``raw_json`` must keep the config's key order (``json.dumps`` without ``sort_keys``): object groups
    are placed in config order, so a reordered config draws other layouts from the same seeds.
    """
    key = (raw_json, backend or "", name)
    runner = _RUNNERS.get(key)
    if runner is None:
        if len(_RUNNERS) > 4:
            _RUNNERS.clear()
        runner = EpisodeRunner(Experiment.from_dict(json.loads(raw_json), name=name), backend)
        _RUNNERS[key] = runner
    return runner


class EpisodeFitness:
    """Picklable ``fn(genome, seeds) -> (trials,)`` fitness for :mod:`swarm2d.evaluation`.

    It carries the experiment as JSON; each worker process builds its :class:`EpisodeRunner` once and
    keeps it (worlds and backends are reused between episodes).

    Args:
        experiment: the experiment.
        backend: backend name (default: the config's engine).
    """

    def __init__(self, experiment: Experiment, backend: str | None = None):
        self.raw_json = json.dumps(experiment.raw)
        self.name = experiment.name
        self.backend = backend
        self.__qualname__ = f"EpisodeFitness[{backend or experiment.world.engine}]"

    def __call__(self, genome: Any, seeds: Sequence) -> np.ndarray:
        return self.batch([genome], [seeds])[0]

    def batch(self, genomes: Sequence[Any], seeds: Sequence[Sequence]) -> np.ndarray:
        """``(len(genomes), trials)``: every trial of every genome, run in lockstep batches
        (:func:`run_batched`); the same numbers as calling this object genome by genome."""
        runner = cached_runner(self.raw_json, self.backend, self.name)
        scores = run_batched(runner, genomes, seeds)
        return np.array([s.total for s in scores], dtype=np.float64).reshape(len(genomes), -1)

    def record(self, genome: Any, seed: Any) -> Trace:
        """One recorded episode (for ``analyze``)."""
        return cached_runner(self.raw_json, self.backend, self.name).run(genome, seed, record=True).trace

    def scores(self, genome: Any, seeds: Sequence) -> np.ndarray:
        """``(trials, n_tasks + 1)``: per-task scores and the combined fitness of each trial."""
        runner = cached_runner(self.raw_json, self.backend, self.name)
        return np.array([np.concatenate([s.per_task, [s.total]]) for s in run_batched(runner, [genome],
                                                                                        [seeds])])


def run_batched(runner: EpisodeRunner, genomes: Sequence[Any], seeds: Sequence[Sequence]) -> list[TaskScores]:
    """Scores of every trial ``seeds[g][k]`` of every genome ``genomes[g]`` (genome-major), run in
    :meth:`EpisodeRunner.run_batch` calls of at most :attr:`EpisodeRunner.max_batch` episodes; each genome
    is compiled once."""
    compiled = [runner.compile(g) for g in genomes]
    jobs = [(p, s) for p, ss in zip(compiled, seeds, strict=True) for s in ss]
    out: list[TaskScores] = []
    for k in range(0, len(jobs), runner.max_batch):
        chunk = jobs[k:k + runner.max_batch]
        out.extend(runner.run_batch(params=[p for p, _s in chunk], seeds=[s for _p, s in chunk]))
    return out
