"""Fitness functions of the thesis experiments (chapter 4.2), computed from per-tick arrays.

The episode runner writes, every tick, the robots' and objects' positions into preallocated arrays (the
same arrays a recorded trace holds); at the end of the episode these functions turn them into scores. No
Python runs per tick here, and every term can be checked by hand on constructed arrays.

Time indices are ticks *within a task slot*: ``t = 0`` is the slot's first tick. A slot of ``T`` ticks plays
the role of the thesis's ``T_E / 2``.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, fields
from typing import Any

import numpy as np

from neuro.checks import did_you_mean
from swarm2d import checks
from swarm2d.errors import ConfigError


@dataclass(frozen=True)
class LightPursuitParams:
    """Constants of Eq. 4.3-4.4 (thesis values by default).

    Attributes:
        transit_steps: length of the transit phase (the thesis's 100 cycles).
        rho_start: ``rho_l(0)`` of Eq. 4.4, units.
        rho_min: ``rho_l(inf)``, the steady-state radius, units.
        rho_slope: decrease of ``rho_l`` per tick (the thesis's 1/100).
        normalize: halve the sum of the two terms so that ``F_1`` lies in [0, 1] (each term alone reaches
            1). The thesis's chapter 5 speaks of "the maximum fitness of 1" for this task, which Eq. 4.3 as
            printed (a sum of two unit terms) would put at 2; see docs/model.md.
        steady: the steady-state term per robot and tick: ``"step"`` (Eq. 4.3: ``H(rho_min - d)``, 1 within
            ``rho_min`` of the light, else 0) or ``"linear"`` (not in the thesis, opt-in: ``max(1 - d /
            steady_radius, 0)``, the transit term's cone held at ``steady_radius``; it pays every step
            closer, where the step term pays nothing outside ``rho_min``; docs/experiments.md).
        steady_radius: the cone's radius of ``steady="linear"``, units (default 1.5, the thesis's
            ``rho_start``).
        robots: the indices of the robots the sums over ``r`` count, and ``R`` their number (empty: every
            robot, Eq. 4.3). Not in the thesis, opt-in: ``[1, 2, 3]`` scores experiment 2 on its uninformed
            robots alone, so that a swarm earns nothing from the informed robot at its light
            (docs/experiments.md).
    """

    transit_steps: int = 100
    rho_start: float = 1.5
    rho_min: float = 0.5
    rho_slope: float = 0.01
    normalize: bool = True
    steady: str = "step"
    steady_radius: float = 1.5
    robots: tuple[int, ...] = ()

    def counted(self, robot_xy: np.ndarray) -> np.ndarray:
        """The positions ``(..., R, 2)`` of the robots the term counts (:attr:`robots`; all when empty)."""
        return robot_xy[..., list(self.robots), :] if self.robots else robot_xy


@dataclass(frozen=True)
class CubeTransportParams:
    """Constants of Eq. 4.6-4.7.

    Attributes:
        displacement_norm: the 1.5 of Eq. 4.7: a cube moved this far toward the nest earns the full ``d_c``.
        normalize: divide by ``2 N_cubes`` instead of ``N_cubes`` so that ``F_2`` lies in [0, 1]. The thesis
            reads a median of 0.66 as "2 cubes out of 3" (chapter 5), which matches ``(n_c + sum d_c) /
            (2 N)`` with collected cubes earning ``d_c = 1``, not Eq. 4.6 as printed; see docs/model.md.
    """

    displacement_norm: float = 1.5
    normalize: bool = True


def light_pursuit(robot_xy: np.ndarray, light_xy: np.ndarray,
                  params: LightPursuitParams = LightPursuitParams()) -> float:
    """Light pursuit fitness ``F_1`` of one slot, Eq. 4.3 with the shrinking radius of Eq. 4.4.

    ``F_1 = 1/(100 R) sum_{t<100} sum_r max(1 - d_r(t)/rho(t), 0)
    + 1/((T - 100) R) sum_{t>=100} sum_r H(rho(inf) - d_r(t))``, ``rho(t) = max(1.5 - t/100, 0.5)``.

    Decision (docs/model.md): the steady-state sum runs over ticks ``100 .. T-1``, i.e. exactly the
    ``T - 100`` ticks its normaliser counts, so a swarm parked on the light scores exactly 1; ``H(0) = 0``
    (the thesis: "returns 1 if its input is greater than zero").

    Args:
        robot_xy: ``(T, R, 2)`` robot positions over the slot, units.
        light_xy: ``(T, 2)`` position of the light to pursue over the slot, units.
        params: the constants.

    Returns:
        ``F_1`` in [0, 1] when ``params.normalize`` (else in [0, 2]); with ``T <= transit_steps`` only the
        transit term exists and is normalised by the ticks present.
    """
    robot_xy = np.asarray(robot_xy, dtype=np.float64)
    light_xy = np.asarray(light_xy, dtype=np.float64)
    T, R = robot_xy.shape[:2]
    if T == 0 or R == 0:
        return 0.0
    dist = np.linalg.norm(robot_xy - light_xy[:, None, :], axis=2)  # (T, R)
    n_tr = min(params.transit_steps, T)
    t = np.arange(n_tr, dtype=np.float64)
    rho = np.maximum(params.rho_start - params.rho_slope * t, params.rho_min)
    transit = np.maximum(1.0 - dist[:n_tr] / rho[:, None], 0.0).sum() / (params.transit_steps * R)
    if T <= params.transit_steps:
        transit = transit * params.transit_steps / n_tr
        return float(transit / 2.0 if params.normalize else transit)
    steady = steady_term(dist[params.transit_steps:], params).sum() / ((T - params.transit_steps) * R)
    total = transit + steady
    return float(total / 2.0 if params.normalize else total)


def steady_term(dist: np.ndarray, params: LightPursuitParams) -> np.ndarray:
    """The steady-state term of each robot-tick of the distances ``dist`` (any shape, units), as float:
    ``H(rho_min - d)`` (Eq. 4.3), or ``max(1 - d / steady_radius, 0)`` with ``steady="linear"``."""
    if params.steady == "linear":
        return np.maximum(1.0 - dist / params.steady_radius, 0.0)
    return (dist < params.rho_min).astype(np.float64)


def cube_transport(cube_start: np.ndarray, cube_end: np.ndarray, nest_xy: np.ndarray, nest_radius: float,
                   params: CubeTransportParams = CubeTransportParams()) -> float:
    """Cube transport fitness ``F_2`` of one slot, Eq. 4.5-4.7.

    ``n_c = sum_c H(rho_g - |x_c(end) - x_g|)`` (Eq. 4.5);
    ``d_c = min(|x_c(end) - x_c(0)| / 1.5, 1)`` if the cube ended nearer the nest than it started, else 0
    (Eq. 4.7); ``F_2 = max((n_c + sum_c d_c) / N_cubes, 0)`` (Eq. 4.6).

    Args:
        cube_start: ``(M, 2)`` cube positions at the slot's first tick.
        cube_end: ``(M, 2)`` cube positions at the slot's last tick.
        nest_xy: ``(2,)`` centre of the correct ground area.
        nest_radius: its radius ``rho_g``.
        params: the constants.

    Returns:
        ``F_2`` in [0, 1] when ``params.normalize`` (else in [0, 2] as Eq. 4.6 is printed).
    """
    cube_start = np.asarray(cube_start, dtype=np.float64).reshape(-1, 2)
    cube_end = np.asarray(cube_end, dtype=np.float64).reshape(-1, 2)
    n_cubes = len(cube_start)
    if n_cubes == 0:
        return 0.0
    nest_xy = np.asarray(nest_xy, dtype=np.float64).reshape(2)
    end_to_nest = np.linalg.norm(cube_end - nest_xy, axis=1)
    start_to_nest = np.linalg.norm(cube_start - nest_xy, axis=1)
    n_c = np.sum(nest_radius - end_to_nest > 0)
    moved = np.linalg.norm(cube_end - cube_start, axis=1)
    d_c = np.where(end_to_nest < start_to_nest, np.minimum(moved / params.displacement_norm, 1.0), 0.0)
    denom = 2.0 * n_cubes if params.normalize else float(n_cubes)
    return float(max((n_c + d_c.sum()) / denom, 0.0))


def cubes_in_nest(cube_xy: np.ndarray, nest_xy: np.ndarray, nest_radius: float) -> int:
    """``n_c`` of Eq. 4.5 for cube positions ``(M, 2)``."""
    d = np.linalg.norm(np.asarray(cube_xy, dtype=np.float64).reshape(-1, 2) - np.asarray(nest_xy), axis=1)
    return int(np.sum(nest_radius - d > 0))


def geometric_mean(values: Sequence[float]) -> float:
    """Eq. 4.8 generalised to K tasks: ``(prod_k F_k)^(1/K)``; 0 if any score is 0, NaN if any is NaN."""
    arr = np.asarray(values, dtype=np.float64)
    if arr.size == 0:
        return 0.0
    if np.any(np.isnan(arr)):
        return float("nan")
    if np.any(arr <= 0):
        return 0.0
    return float(np.exp(np.mean(np.log(arr))))


# -- episode-level fitness functions ----------------------------------------------------------------------

@dataclass
class EpisodeArrays:
    """What an episode recorded for fitness (and traces), ticks on the first axis.

    Attributes:
        robot_xy: ``(T, N, 2)`` robot positions after each tick's physics step.
        light_xy: ``(T, L, 2)`` light positions.
        light_colors: ``(L,)`` colour names of the lights.
        cube_xy: ``(T, M, 2)`` cube positions.
        ground_xy: ``(G, 2)`` ground-area centres; ``ground_radius`` ``(G,)``; ``ground_colors`` ``(G,)``.
        slots: ``[(task, t0, t1), ...]`` each task slot as a half-open tick range.
        informed: ``(N,)`` bool, robots that sense the task (experiment 2); all True otherwise.
        cube_xy_start: ``(M, 2)`` cube positions before the first tick (the ``x_c(0)`` of a slot starting
            at tick 0); a slot starting at ``t0 > 0`` starts from the positions after tick ``t0 - 1``.
    """

    robot_xy: np.ndarray
    light_xy: np.ndarray
    light_colors: Sequence[str]
    cube_xy: np.ndarray
    ground_xy: np.ndarray
    ground_radius: np.ndarray
    ground_colors: Sequence[str]
    slots: Sequence[tuple[int, int, int]]
    informed: np.ndarray | None = None
    cube_xy_start: np.ndarray | None = None
    extras: dict = field(default_factory=dict)

    def cubes_before(self, t0: int) -> np.ndarray:
        """``(M, 2)`` cube positions just before tick ``t0``."""
        if t0 > 0:
            return self.cube_xy[t0 - 1]
        return self.cube_xy[0] if self.cube_xy_start is None else self.cube_xy_start

    def light(self, color: str) -> np.ndarray:
        """``(T, 2)`` track of the first light of ``color``."""
        for k, c in enumerate(self.light_colors):
            if c == color:
                return self.light_xy[:, k, :]
        raise ConfigError("world.objects", f"the fitness needs a {color!r} light_source, the world has "
                          f"{sorted(set(self.light_colors)) or 'none'}")

    def nest(self, beacon_color: str = "yellow") -> tuple[np.ndarray, float]:
        """The ground area nearest the ``beacon_color`` light at the episode's start: centre and radius."""
        if len(self.ground_xy) == 0:
            raise ConfigError("world.objects", "the cube transport fitness needs a ground_area (the nest)")
        beacon = self.light(beacon_color)[0]
        k = int(np.argmin(np.linalg.norm(self.ground_xy - beacon, axis=1)))
        return self.ground_xy[k], float(self.ground_radius[k])


@dataclass(frozen=True)
class TaskScores:
    """Per-task scores of one episode and their combination.

    Attributes:
        per_task: ``(K,)`` each task's score, averaged over its slots (NaN for a task the episode's
            schedule never ran, e.g. with ``num_tasks`` = 1 or fewer slots than tasks).
        total: the combined fitness (Eq. 4.8) over the tasks that were scheduled.
    """

    per_task: np.ndarray
    total: float


SlotScore = Callable[[EpisodeArrays, int, int], float]


def _light_slot(color: str, params: LightPursuitParams) -> SlotScore:
    def score(ep: EpisodeArrays, t0: int, t1: int) -> float:
        return light_pursuit(params.counted(ep.robot_xy[t0:t1]), ep.light(color)[t0:t1], params)
    return score


def _cube_slot(beacon: str, params: CubeTransportParams) -> SlotScore:
    def score(ep: EpisodeArrays, t0: int, t1: int) -> float:
        nest_xy, nest_r = ep.nest(beacon)
        return cube_transport(ep.cubes_before(t0), ep.cube_xy[t1 - 1], nest_xy, nest_r, params)
    return score


@dataclass(frozen=True)
class TaskSwitchingFitness:
    """Each task scored on its own slots, combined by the geometric mean (Eq. 4.8).

    Attributes:
        tasks: one slot scorer per task index.
    """

    tasks: tuple[SlotScore, ...]

    def __call__(self, ep: EpisodeArrays) -> TaskScores:
        sums = np.zeros(len(self.tasks))
        counts = np.zeros(len(self.tasks))
        for task, t0, t1 in ep.slots:
            if t1 <= t0:
                continue
            sums[task] += self.tasks[task](ep, t0, t1)
            counts[task] += 1
        per_task = np.where(counts > 0, sums / np.maximum(counts, 1), np.nan)
        scheduled = per_task[counts > 0]
        return TaskScores(per_task=per_task, total=geometric_mean(scheduled) if scheduled.size else 0.0)


@dataclass(frozen=True)
class FitnessParams:
    """``algorithm.fitness_params``: the constants of the light-pursuit and cube-transport terms (absent:
    the thesis's). ``light``: :class:`LightPursuitParams`; ``cubes``: :class:`CubeTransportParams`."""

    light: LightPursuitParams = LightPursuitParams()
    cubes: CubeTransportParams = CubeTransportParams()


#: the choices of the string fields of the params blocks (every other field is a number or a bool).
_FIELD_CHOICES = {"steady": ("step", "linear")}


def parse_fitness_params(d: Any, path: str = "algorithm.fitness_params") -> FitnessParams:
    """Validate ``algorithm.fitness_params`` (``{"light": {...}, "cubes": {...}}``, each key a field of
    :class:`LightPursuitParams` / :class:`CubeTransportParams` of the same type); None: the defaults."""
    if d is None:
        return FitnessParams()
    checks.keys(d, path, ("light", "cubes"))
    blocks = {}
    for name, cls in (("light", LightPursuitParams), ("cubes", CubeTransportParams)):
        block = checks.obj(d.get(name, {}), f"{path}.{name}")
        defaults = cls()
        checks.keys(block, f"{path}.{name}", tuple(f.name for f in fields(cls)))
        values = {}
        for key, value in block.items():
            where = f"{path}.{name}.{key}"
            default = getattr(defaults, key)
            if key in _FIELD_CHOICES:
                values[key] = checks.choice(value, where, _FIELD_CHOICES[key])
            elif key == "robots":
                values[key] = checks.robot_indices(value, where)  # the swarm's size: check_fitness_objects
            elif isinstance(default, bool):
                values[key] = checks.boolean(value, where)
            elif isinstance(default, int):
                values[key] = checks.num(value, where, lo=1, integer=True)
            else:
                values[key] = float(checks.num(value, where, lo=0.0, lo_open=key != "rho_slope"))
        blocks[name] = cls(**values)
    return FitnessParams(**blocks)


def _task_switching(params: FitnessParams = FitnessParams()) -> TaskSwitchingFitness:
    """Experiment 1: task 0 = pursue the red light (A1), task 1 = cubes to the yellow-lit nest (B1)."""
    return TaskSwitchingFitness((_light_slot("red", params.light), _cube_slot("yellow", params.cubes)))


def _communication(params: FitnessParams = FitnessParams()) -> TaskSwitchingFitness:
    """Experiment 2: task 0 = pursue the red light (A2), task 1 = pursue the yellow light (B2)."""
    return TaskSwitchingFitness((_light_slot("red", params.light), _light_slot("yellow", params.light)))


@dataclass(frozen=True)
class FitnessEntry:
    """A fitness function of the registry and what it needs in the world (checked at load time by
    :func:`swarm2d.config.experiment.check_fitness_objects`, so a config that cannot be scored fails before
    generation 1).

    Attributes:
        make: builds the fitness function from a :class:`FitnessParams` (no argument: the thesis
            constants).
        light_colors: colours of the ``light_source`` objects its tasks pursue or use as a beacon.
        object_types: other object types it reads (``cube``, ``ground_area``), all needed together.
        scheduler: whether it needs a ``task_scheduler`` (the task slots it scores).
    """

    make: Callable[..., TaskSwitchingFitness]
    light_colors: tuple[str, ...] = ()
    object_types: tuple[str, ...] = ()
    scheduler: bool = True


#: the fitness functions usable in ``algorithm.fitness_function``, by name.
FITNESS_FUNCTIONS: dict[str, FitnessEntry] = {
    "task_switching": FitnessEntry(_task_switching, ("red", "yellow"), ("cube", "ground_area")),
    "communication": FitnessEntry(_communication, ("red", "yellow")),
    "light_switching": FitnessEntry(_communication, ("red", "yellow")),
}


def make_fitness(name: str, path: str = "algorithm.fitness_function",
                 params: FitnessParams = FitnessParams()) -> TaskSwitchingFitness:
    """The fitness function registered under ``name`` with the constants ``params``; a ``ConfigError``
    naming the valid ones otherwise."""
    if name not in FITNESS_FUNCTIONS:
        raise ConfigError(path, f"unknown fitness function {name!r}{did_you_mean(name, FITNESS_FUNCTIONS)}")
    return FITNESS_FUNCTIONS[name].make(params)
