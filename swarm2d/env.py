"""Multi-agent reinforcement-learning environments over any experiment config and backend (docs/env.md).

* :class:`SwarmParallelEnv` -- a PettingZoo ``ParallelEnv``: one agent per robot (``robot_0`` ...),
  observations a Gymnasium ``Dict`` of one ``Box`` per stimulus of the topology's layout (in layout order,
  the values the network would read), actions a ``Dict`` of the robot's actuators
  (``joint_velocity_actuator``: ``Box(-1, 1, (2,))``, ``grasp_actuator``: ``Discrete(3)``,
  ``led_actuator``: ``Discrete(C + 1)``, ``wireless_transmitter``: ``Box(0, 1, (M,))``).
* :class:`SwarmVecEnv` -- ``B`` worlds stepped in lockstep as the evaluator runs them
  (:class:`swarm2d.batch.WorldBatch`): observations ``(B, N, I)``, actions ``{actuator: (B, N, ...)}``,
  rewards ``(B, N)``; for RL throughput.
* :class:`GenomePolicy` -- an evolved genome's CTRNN as a policy of either environment, drawing its
  stochastic decoders exactly as :class:`swarm2d.episode.EpisodeRunner` does.

One env step is one world tick (docs/world.md section 2) split at the controller: the observation returned by
``reset``/``step`` is step 2 of the next tick (scripted objects advanced, sensors read, noise drawn); the
actions given to ``step`` are step 3; ``step`` then runs steps 4-6 (decoders, IR medium, grasps,
physics). The same seed and the same actions give exactly the episode ``EpisodeRunner.run`` plays.

Reward (a decision, the thesis's fitness is per episode, Eq. 4.3-4.8): with ``S(t)`` the experiment's
fitness function evaluated on the episode so far (ticks ``0 .. t``, the slots cut at ``t``), every agent
gets ``r(t) = S(t) - S(t - 1)``, ``S(-1) = 0``, so an agent's return is ``S(T - 1)``, the episode's score
(to rounding, |error| < 1e-12; ``infos[agent]["score"]`` holds ``S(t)`` itself, and on the last step it
is exactly ``EpisodeRunner``'s score). ``reward="final"`` gives 0 until the last tick and then ``S(T - 1)``
(same return, no per-tick fitness evaluation). The increment is not a shaped reward: ``S`` is a geometric
mean over the tasks scheduled so far, so it drops when a new task's slot begins.
"""

from __future__ import annotations

import functools
from collections import OrderedDict
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

try:
    from gymnasium import spaces
    from pettingzoo import ParallelEnv
except ImportError as exc:  # pragma: no cover - the optional dependency group
    raise ImportError("swarm2d.env needs the 'rl' extra: pip install 'swarm2d[rl]' (pettingzoo, gymnasium)"
                      ) from exc

from neuro.controller import CTRNNController
from swarm2d.actuators import GRASP_DROP
from swarm2d.batch import BlockDraws, WorldBatch
from swarm2d.config import Experiment, load_experiment
from swarm2d.episode import EpisodeRunner, genome_compiler, world_rngs
from swarm2d.fitness import EpisodeArrays
from swarm2d.reward import TASK_KINDS, RunningScore
from swarm2d.seeding import rng_from_seed
from swarm2d.sensing.ir import IRReceiverParams
from swarm2d.sensing.kinds.color import ColorSensorParams
from swarm2d.sensing.kinds.distance import DistanceSensorParams
from swarm2d.sensing.kinds.ground import GroundSensorParams
from swarm2d.sensing.kinds.light import LightSensorParams
from swarm2d.trace import Trace
from swarm2d.world import IR_MSG_KEY

REWARD_MODES = ("increment", "final")


class _SplitBatch(WorldBatch):
    """A :class:`WorldBatch` whose tick is split at the controller.

    :meth:`observe` runs steps 1-2 of the tick (scripted objects, sensors); :meth:`act` runs the rest
    through :meth:`WorldBatch.tick` with the given actions, its own steps 1-2 skipped (they already ran),
    so the tick computes exactly what an unsplit :meth:`WorldBatch.tick` computes.
    """

    _observed = False

    def observe(self) -> np.ndarray:
        """Steps 1-2 of the next tick: ``(B, N, I)`` observations."""
        WorldBatch.advance_scripted(self)
        obs = WorldBatch.sense(self)
        self._observed = True
        return obs

    def advance_scripted(self) -> None:  # inside tick(): already run by observe()
        if not self._observed:
            WorldBatch.advance_scripted(self)

    def sense(self) -> np.ndarray:
        if not self._observed:
            return WorldBatch.sense(self)
        return self.obs

    def act(self, actions: Mapping[str, np.ndarray]) -> None:
        """Steps 3-6 with ``actions`` ``{actuator: (B * N, ...)}`` (rows world-major)."""
        if not self._observed:
            raise RuntimeError("act() before observe()")
        try:
            self.tick(_Given(actions))
        finally:
            self._observed = False


class _Given:
    """A controller returning the actions it was given."""

    def __init__(self, actions):
        self.actions = actions

    def step(self, obs):
        return self.actions


def _sensor_bounds(key: str, params: Any, noise: bool) -> tuple[float, float]:
    """Bounds of one sensor's readings (``-inf``/``inf`` where noise is added and nothing clips)."""
    if key == IR_MSG_KEY and isinstance(params, IRReceiverParams):
        clip, sigma = params.clip, params.noise_sigma
    elif isinstance(params, (LightSensorParams, DistanceSensorParams)):
        clip, sigma = params.sector.clip, params.sector.noise_sigma
    elif isinstance(params, (ColorSensorParams, GroundSensorParams)) or key == "object_grasped_sensor":
        return 0.0, 1.0
    else:  # task sensor: index / (num_tasks - 1)
        return 0.0, 1.0
    if clip or not noise or sigma == 0:
        return 0.0, 1.0
    return -np.inf, np.inf


class _Core:
    """What both environments share: the experiment, its worlds in a split batch, spaces, fitness."""

    def __init__(self, experiment: Experiment | str, backend: str | None, num_envs: int, noise: bool,
                 reward: str, overrides: Sequence[str]):
        if isinstance(experiment, str):
            experiment = load_experiment(experiment, overrides)
        elif overrides:
            raise ValueError("overrides apply to a config given by name or path")
        if reward not in REWARD_MODES:
            raise ValueError(f"reward must be one of {REWARD_MODES}, got {reward!r}")
        if num_envs < 1:
            raise ValueError(f"num_envs must be >= 1, got {num_envs}")
        self.experiment = experiment
        self.runner = EpisodeRunner(experiment, backend, noise=noise)
        self.backend = self.runner.backend_name
        self.reward_mode = reward
        worlds = [self.runner.world] + [self.runner.make_world() for _ in range(num_envs - 1)]
        self.batch = _SplitBatch(worlds)
        w0 = worlds[0]
        self.B, self.n, self.T = num_envs, w0.n, experiment.algorithm.evaluation_steps
        self.layout = [(key, n, sl) for key, n, sl in w0.layout]
        sensors = experiment.world.robots.sensors
        lo, hi = np.empty(w0.obs_size), np.empty(w0.obs_size)
        for key, _n, sl in self.layout:
            params = sensors["IR_receiver" if key == IR_MSG_KEY else key]
            lo[sl], hi[sl] = _sensor_bounds(key, params, noise)
        for pert in experiment.world.robots.perturbations:  # e.g. the uninformed robots' task input -1
            for key, _n, sl in self.layout:
                if key in pert.stimuli or (key == IR_MSG_KEY and "IR_receiver" in pert.stimuli):
                    low, high = pert.value_range()
                    lo[sl] = np.minimum(lo[sl], low)
                    hi[sl] = np.maximum(hi[sl], high)
        self.obs_low, self.obs_high = lo, hi
        acts = experiment.world.robots.actuators
        self.actuators: OrderedDict[str, spaces.Space] = OrderedDict()
        for key in ("joint_velocity_actuator", "grasp_actuator", "led_actuator", "wireless_transmitter"):
            if key not in acts:
                continue
            if key == "joint_velocity_actuator":
                sp = spaces.Box(-1.0, 1.0, (len(acts[key].joint_ids),), dtype=np.float64)
            elif key == "grasp_actuator":
                sp = spaces.Discrete(GRASP_DROP + 1)
            elif key == "led_actuator":
                sp = spaces.Discrete(acts[key].num_colors + 1)
            else:
                sp = spaces.Box(0.0, 1.0, (acts[key].msg_length,), dtype=np.float64)
            self.actuators[key] = sp
        self.fitness = self.runner.fitness
        name = experiment.algorithm.fitness_function
        sched = experiment.world.scheduler
        self.running = (RunningScore(name, num_envs, sched.params.num_slots if sched else 1,
                                     list(self.runner.light_colors), experiment.algorithm.fitness_params)
                        if name in TASK_KINDS and reward == "increment" else None)
        self.informed = self.runner.informed
        self.light_colors = list(self.runner.light_colors)
        self.ground_colors = list(self.runner.ground_colors)
        self._seed_base: Any = 0
        self._episode = 0
        self.seeds: list[Any] = []

    # -- episodes ---------------------------------------------------------------------------------------
    def next_seeds(self, seed) -> list[Any]:
        """Trial seeds of the ``B`` worlds: ``seed`` (int or tuple) -> world ``b`` gets ``seed`` for
        ``B = 1`` and ``(*seed, b)`` otherwise; a list gives one per world; None continues the stream of
        the last explicit seed (``(*base, k)`` for the ``k``-th episode since)."""
        if seed is None:
            self._episode += 1
            base = self._seed_base
            seed = (*np.atleast_1d(base).tolist(), self._episode)
        else:
            self._seed_base, self._episode = seed, 0
        if isinstance(seed, list):
            if len(seed) != self.B:
                raise ValueError(f"{len(seed)} seeds for {self.B} worlds")
            return list(seed)
        if self.B == 1:
            return [seed]
        base = tuple(int(s) for s in np.atleast_1d(seed))
        return [(*base, b) for b in range(self.B)]

    def reset(self, seed) -> np.ndarray:
        self.seeds = self.next_seeds(seed)
        b, T, n = self.batch, self.T, self.n
        b.reset([world_rngs(s) for s in self.seeds])
        B = self.B
        M, L = b.cubes.shape[1], b.lights.shape[1]
        self.cube_start = b.cubes[:, :, :2].copy()
        self.poses = np.empty((B, T, n, 3))
        self.cube_pose = np.empty((B, T, M, 3))
        self.light_xy = np.empty((B, T, L, 2))
        self.carried = np.empty((B, T, n), dtype=np.int64)
        self.task = np.empty((B, T), dtype=np.int64)
        K = self.actuators["wireless_transmitter"].shape[0] if "wireless_transmitter" in self.actuators else 0
        self.messages = np.zeros((B, T, n, K))
        self.t = 0
        self.score = np.zeros(B)
        sched = b.scheduler
        self.slot_of_tick = sched.slots(T) if sched is not None else np.zeros(T, dtype=np.int64)
        if self.running is not None:
            self.running.reset(self.cube_start, np.array(b.ground))
        return b.observe()

    def step(self, actions: Mapping[str, np.ndarray]) -> tuple[np.ndarray | None, np.ndarray, bool]:
        """One tick with ``{actuator: (B * N, ...)}`` actions; returns (next observations or None at the
        end, rewards ``(B,)``, done)."""
        b, t = self.batch, self.t
        if t >= self.T:
            raise RuntimeError("the episode is over: call reset()")
        task = b.task.copy()
        lights = b.lights.copy()
        b.act(actions)
        self.poses[:, t] = b.poses
        self.cube_pose[:, t] = b.cubes
        self.light_xy[:, t] = lights
        self.carried[:, t] = b.carried
        self.task[:, t] = task
        if "wireless_transmitter" in actions:
            self.messages[:, t] = np.clip(np.asarray(actions["wireless_transmitter"], dtype=np.float64),
                                          0.0, 1.0).reshape(self.B, self.n, -1)
        self.t = t + 1
        done = self.t == self.T
        if done or (self.reward_mode == "increment" and self.running is None):  # the fitness function itself
            scores = [self.fitness(self.arrays(k, self.t)) for k in range(self.B)]
            new = np.array([sc.total for sc in scores])
            if done:
                self.per_task = np.array([sc.per_task for sc in scores])
        elif self.reward_mode == "increment":  # the same S(t), updated from this tick alone
            new = self.running.update(int(self.slot_of_tick[t]), task, b.poses[:, :, :2], lights,
                                      b.cubes[:, :, :2])
        else:
            new = self.score
        reward = new - self.score if self.reward_mode == "increment" else (new if done else np.zeros(self.B))
        self.score = new
        return (None if done else b.observe()), reward, done

    def arrays(self, k: int, t: int) -> EpisodeArrays:
        """World ``k``'s :class:`EpisodeArrays` over ticks ``0 .. t - 1`` (what the fitness reads)."""
        task = self.task[k, :t]
        key = self.slot_of_tick[:t]
        cuts = np.flatnonzero(np.diff(key)) + 1
        starts, ends = np.concatenate([[0], cuts]), np.concatenate([cuts, [t]])
        slots = [(int(task[s]), int(s), int(e)) for s, e in zip(starts, ends, strict=True)] if t else []
        ground = self.batch.ground[k]
        return EpisodeArrays(robot_xy=self.poses[k, :t, :, :2], light_xy=self.light_xy[k, :t],
                             light_colors=self.light_colors, cube_xy=self.cube_pose[k, :t, :, :2],
                             ground_xy=ground[:, :2], ground_radius=ground[:, 2],
                             ground_colors=self.ground_colors, slots=slots, informed=self.informed,
                             cube_xy_start=self.cube_start[k])

    # -- rendering ----------------------------------------------------------------------------------------
    def trace(self, k: int = 0) -> Trace:
        """World ``k``'s episode so far as a :class:`Trace` (the state after reset when no tick ran)."""
        b, t = self.batch, self.t
        if t == 0:
            poses, cubes, lights = b.poses[k][None], b.cubes[k][None], b.lights[k][None]
            carried, task = b.carried[k][None], b.task[k][None]
            messages = self.messages[k, :1] * 0
        else:
            poses, cubes, lights = self.poses[k, :t], self.cube_pose[k, :t], self.light_xy[k, :t]
            carried, task, messages = self.carried[k, :t], self.task[k, :t], self.messages[k, :t]
        ground = np.array(b.ground[k])
        nest = -1
        if len(ground) and "yellow" in self.light_colors and cubes.shape[1]:
            beacon = lights[0, self.light_colors.index("yellow")]
            nest = int(np.argmin(np.linalg.norm(ground[:, :2] - beacon, axis=1)))
        w = self.runner.world
        return Trace(robot_pose=poses, cube_pose=cubes, light_xy=lights,
                     light_colors=np.array(self.light_colors), ground=ground,
                     ground_colors=np.array(self.ground_colors), nest=nest, task=task,
                     slots=np.zeros((0, 3), dtype=np.int64), informed=self.informed.copy(), messages=messages,
                     activity=np.zeros((len(poses), self.n, 0)), carried=carried,
                     per_task_fitness=np.zeros(0), fitness=float(self.score[k]),
                     meta={"dt_s": float(w.backend.dt), "backend": self.backend, "seed": [],
                           "config_name": self.experiment.name, "width": w.config.width,
                           "height": w.config.height, "robot_radius": w.spec.radius,
                           "cube_side": w.cube_side})

    def render(self, k: int = 0, size_in: float = 4.0, trail: int = 200) -> np.ndarray:
        """World ``k`` now as an ``(H, W, 3)`` uint8 RGB array: the 2D frame of
        :func:`swarm2d.plots.draw_frame` (whole arena, trails of the last ``trail`` ticks)."""
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure

        from swarm2d.plots import draw_frame
        tr = self.trace(k)
        fig = Figure(figsize=(size_in, size_in), dpi=100)
        canvas = FigureCanvasAgg(fig)
        ax = fig.add_axes((0.0, 0.0, 1.0, 0.93))
        draw_frame(ax, tr, tr.n_ticks - 1, trail=trail, view="arena")
        canvas.draw()
        return np.asarray(canvas.buffer_rgba())[..., :3].copy()

    def close(self) -> None:
        self.runner.close()
        for w in self.batch.worlds[1:]:
            w.backend.close()


class SwarmParallelEnv(ParallelEnv):
    """A PettingZoo ``ParallelEnv`` of one experiment: one agent per robot (module docstring).

    Args:
        experiment: an :class:`Experiment`, or a config path or bundled name (e.g. ``"quick_communication"``).
        backend: backend name (default: the config's ``engine``).
        overrides: ``path=value`` overrides of a config given by name or path (as ``--set``).
        noise: False turns the sensors' noise off.
        reward: ``"increment"`` (per-tick increment of the fitness) or ``"final"``.
        render_mode: ``"rgb_array"`` or None.

    An episode lasts ``algorithm.evaluation_steps`` steps; every agent is truncated at its last step
    (no agent terminates earlier). ``reset(seed=s)`` plays the episode of trial seed ``s`` (an int or a
    tuple of ints, as :meth:`EpisodeRunner.run` takes it); ``reset()`` continues from the last seed.
    """

    metadata = {"name": "swarm2d_v0", "render_modes": ["rgb_array"], "is_parallelizable": True,
                "render_fps": 50}  # one tick is 0.02 s of simulated time

    def __init__(self, experiment: Experiment | str = "quick_communication", backend: str | None = None, *,
                 overrides: Sequence[str] = (), noise: bool = True, reward: str = "increment",
                 render_mode: str | None = None):
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        self.core = _Core(experiment, backend, 1, noise, reward, overrides)
        self.experiment = self.core.experiment
        self.render_mode = render_mode
        self.possible_agents = [f"robot_{i}" for i in range(self.core.n)]
        self.agents: list[str] = []
        self.agent_index = {a: i for i, a in enumerate(self.possible_agents)}
        c = self.core
        self._obs_space = spaces.Dict(OrderedDict(
            (key, spaces.Box(c.obs_low[sl], c.obs_high[sl], (n,), dtype=np.float64))
            for key, n, sl in c.layout))
        self._act_space = spaces.Dict(OrderedDict(c.actuators))
        self.max_steps = c.T

    @functools.lru_cache(maxsize=None)  # noqa: B019 - one space object per agent (the API test asks it)
    def observation_space(self, agent: str) -> spaces.Dict:
        return self._obs_space

    @functools.lru_cache(maxsize=None)  # noqa: B019
    def action_space(self, agent: str) -> spaces.Dict:
        return self._act_space

    def _obs(self, flat: np.ndarray) -> dict[str, OrderedDict]:
        return {a: OrderedDict((key, flat[i, sl].copy()) for key, _n, sl in self.core.layout)
                for i, a in enumerate(self.possible_agents)}

    def reset(self, seed: int | Sequence[int] | None = None, options: dict | None = None):
        flat = self.core.reset(tuple(seed) if isinstance(seed, list) else seed)[0]
        self.agents = list(self.possible_agents)
        self.last_obs = flat
        return self._obs(flat), {a: {"t": 0, "task": int(self.core.batch.task[0]), "score": 0.0}
                                 for a in self.agents}

    def step(self, actions: Mapping[str, Mapping[str, Any]]):
        if not self.agents:
            raise RuntimeError("the episode is over: call reset()")
        n = self.core.n
        for agent, act in actions.items():
            unknown = set(act) - set(self.core.actuators)
            if unknown:
                raise KeyError(f"{agent}: no actuator {sorted(unknown)} (the robots have: "
                               f"{', '.join(self.core.actuators)})")
        block: dict[str, np.ndarray] = {}
        for key, sp in self.core.actuators.items():
            if isinstance(sp, spaces.Discrete):
                col = np.zeros(n, dtype=np.int64)
            else:
                col = np.zeros((n, sp.shape[0]), dtype=np.float64)
            for agent, act in actions.items():
                if agent not in self.agent_index:
                    raise KeyError(f"unknown agent {agent!r}")
                if key in act:
                    col[self.agent_index[agent]] = act[key]
            block[key] = col
        obs, reward, done = self.core.step(block)
        task = int(self.core.task[0, self.core.t - 1])
        r = float(reward[0])
        score = float(self.core.score[0])
        rewards = {a: r for a in self.agents}
        infos = {a: {"t": self.core.t, "task": task, "score": score} for a in self.agents}
        if done:  # each task's score over its slots (Eq. 4.3-4.7), as EpisodeRunner's TaskScores.per_task
            for a in self.agents:
                infos[a]["per_task"] = self.core.per_task[0].copy()
        terminations = {a: False for a in self.agents}
        truncations = {a: done for a in self.agents}
        if done:
            observations = self._obs(self.last_obs)  # the last observation stands for the final state
            self.agents = []
        else:
            self.last_obs = obs[0]
            observations = self._obs(obs[0])
        return observations, rewards, terminations, truncations, infos

    def render(self) -> np.ndarray | None:
        """The 2D frame of the current state as an RGB array (``render_mode="rgb_array"``)."""
        if self.render_mode is None:
            return None
        return self.core.render(0)

    def flat_observation(self, observations: Mapping[str, Mapping[str, np.ndarray]]) -> np.ndarray:
        """``(N, I)``: the agents' observations in robot order, each flattened in layout order (the
        network's input vector)."""
        keys = [key for key, _n, _sl in self.core.layout]
        return np.stack([np.concatenate([np.asarray(observations[a][k], dtype=np.float64).reshape(-1)
                                         for k in keys]) for a in self.possible_agents])

    def close(self) -> None:
        self.core.close()


class SwarmVecEnv:
    """``B`` worlds of one experiment stepped in lockstep (one :class:`WorldBatch`), arrays in, arrays out.

    ``reset(seed)`` -> ``obs`` ``(B, N, I)`` (layout order); ``step(actions)`` with ``{actuator: (B, N, w)``
    or ``(B, N)`` for discrete ones``}`` -> ``(obs, rewards (B, N), done, info)``; every world ends after
    ``evaluation_steps`` steps (``done`` True, ``obs`` None): call ``reset`` again. World ``b`` of seed
    ``s`` plays the episode of trial seed ``(*s, b)`` (or ``seeds[b]`` for a list), exactly what
    :meth:`EpisodeRunner.run` plays for that seed and the same actions.

    Args: as :class:`SwarmParallelEnv`, plus ``num_envs`` ``B``.
    """

    def __init__(self, experiment: Experiment | str = "quick_communication", num_envs: int = 16,
                 backend: str | None = None, *, overrides: Sequence[str] = (), noise: bool = True,
                 reward: str = "increment"):
        self.core = _Core(experiment, backend, num_envs, noise, reward, overrides)
        self.experiment = self.core.experiment
        self.num_envs, self.n_agents = self.core.B, self.core.n
        c = self.core
        self.observation_space = spaces.Box(np.broadcast_to(c.obs_low, (c.B, c.n, c.obs_low.size)),
                                            np.broadcast_to(c.obs_high, (c.B, c.n, c.obs_low.size)),
                                            dtype=np.float64)
        self.action_spaces = dict(c.actuators)
        self.layout = [(key, n) for key, n, _sl in c.layout]

    def reset(self, seed: Any = None) -> np.ndarray:
        return self.core.reset(seed).copy()

    def step(self, actions: Mapping[str, np.ndarray]):
        B, n = self.num_envs, self.n_agents
        block = {}
        for key, sp in self.core.actuators.items():
            if key not in actions:
                continue
            a = np.asarray(actions[key])
            block[key] = a.reshape(B * n) if isinstance(sp, spaces.Discrete) else \
                a.reshape(B * n, sp.shape[0]).astype(np.float64, copy=False)
        obs, reward, done = self.core.step(block)
        info = {"t": self.core.t, "score": self.core.score.copy(), "task": self.core.task[:, self.core.t - 1]}
        if done:
            info["per_task"] = self.core.per_task.copy()
        return (None if obs is None else obs.copy()), np.repeat(reward[:, None], n, axis=1), done, info

    def render(self, index: int = 0) -> np.ndarray:
        """World ``index`` now as an RGB array (the 2D frame)."""
        return self.core.render(index)

    def close(self) -> None:
        self.core.close()


class GenomePolicy:
    """An evolved genome's network as a policy: ``actions = policy(obs)``, stochastic decoders drawn from
    the trial seed's ``decoder`` stream, as :meth:`EpisodeRunner.run` draws them.

    Args:
        experiment: the experiment (its topology and strategy compile the genome).
        genome: a strategy genome, or ``params``: a compiled :class:`neuro.network.NetworkParams`; a list
            of them for :class:`SwarmVecEnv` (one per world) is allowed, one is shared by all worlds.
        num_envs: worlds ``B`` of the environment driven.
    """

    def __init__(self, experiment: Experiment, genome: Any = None, *, params: Any = None, num_envs: int = 1):
        if params is None:
            params = genome_compiler(experiment)(genome)
        plist = list(params) if isinstance(params, (list, tuple)) else [params] * num_envs
        if len(plist) != num_envs:
            raise ValueError(f"{len(plist)} networks for {num_envs} worlds")
        self.n = experiment.world.n_robots
        self.B = num_envs
        self.ctrl = CTRNNController(plist, experiment.topology, rows_per_genome=self.n)
        self.rng: Any = None

    def reset(self, seeds: Sequence[Any] | SwarmParallelEnv | SwarmVecEnv) -> None:
        """Start an episode (after ``env.reset``): ``seeds`` are the worlds' trial seeds, or the env whose
        current episode's seeds to take."""
        if hasattr(seeds, "core"):
            seeds = seeds.core.seeds
        self.ctrl.reset()
        gens = [rng_from_seed(s, "decoder") for s in seeds]
        self.rng = gens[0] if self.B == 1 else BlockDraws(gens, "random")

    def act(self, flat_obs: np.ndarray) -> dict[str, np.ndarray]:
        """``{actuator: (B * N, ...)}`` for ``(B * N, I)`` (or ``(B, N, I)``) observations."""
        self.ctrl.step(np.asarray(flat_obs, dtype=np.float64).reshape(self.B * self.n, -1))
        return self.ctrl.decode(self.rng, by="actuator")

    def __call__(self, env: SwarmParallelEnv, observations) -> dict[str, dict[str, np.ndarray]]:
        """Actions of every agent of a :class:`SwarmParallelEnv` for its ``observations``."""
        a = self.act(env.flat_observation(observations))
        return {agent: {key: v[i] for key, v in a.items()} for i, agent in enumerate(env.possible_agents)}


def braitenberg_policy(env: SwarmParallelEnv, observations, light: str = "red_light_sensor",
                       gain: float = 1.0) -> dict[str, dict[str, np.ndarray]]:
    """A hand-written Braitenberg vehicle (type 2b, crossed excitation): each wheel is driven by the light
    sector on the opposite side, so the robot turns toward the light.

    With the sectors at headings 0, 90, 180, 270 degrees (front, left, back, right; Eq. 3.1) and wheel 0
    the right one: ``turn = left + back / 2 - right``, right wheel ``clip(gain (front + 0.3 + turn))``, left
    wheel ``clip(gain (front + 0.3 - turn))`` in [-1, 1] (0.3 a forward bias; a light behind turns the
    robot round to the left). Only the wheels are driven.
    """
    return {agent: {"joint_velocity_actuator": _steer(observations[agent][light], gain)}
            for agent in env.agents}


def _steer(sectors, gain: float) -> np.ndarray:
    """:func:`braitenberg_policy`'s wheels ``[right, left]`` from 4 sector readings (front, left, back,
    right)."""
    front, left, back, right = np.asarray(sectors, dtype=np.float64)[:4]
    turn = left + 0.5 * back - right
    return np.clip(gain * (front + 0.3 + np.array([turn, -turn])), -1.0, 1.0)


def messenger_policy(env: SwarmParallelEnv, observations,
                     lights: Sequence[str] = ("red_light_sensor", "yellow_light_sensor"),
                     levels: Sequence[float] = (0.25, 0.75), neutral: float = 0.5, margin: float = 0.15,
                     silence: float = 0.12, gain: float = 1.0) -> dict[str, dict[str, np.ndarray]]:
    """A hand-written communicating swarm for experiment 2 (section 4.1.2): what the IR medium can carry.

    A robot that reads the task (``task_sensor >= 0``: ``task / (num_tasks - 1)``, task ``k`` pursues the
    light of ``lights[k]``) steers to that light (:func:`braitenberg_policy`'s vehicle) and sends
    ``levels[k]``; a robot that reads -1 (uninformed) sends ``neutral`` and takes the task from its
    receiver: the sectors whose message is more than ``margin`` from ``neutral`` and above ``silence`` (a
    sector with no sender reads 0 plus noise) are an informed robot's, their mean names the task (the
    level nearest it); while it hears none it steers toward any light (the colours' sectors summed). No
    memory: the receiver's sample-and-hold (section 3.4) is the only state. Needs the ``IR_receiver`` with
    ``msg_length`` 1 and the ``wireless_transmitter``. Measured (docs/results.md section 3): on
    experiment 2 it scores like the same vehicles all told the task, and without the messages its
    uninformed robots stay at the light they start near.
    """
    levels = np.asarray(levels, dtype=np.float64)
    out = {}
    for agent in env.agents:
        o = observations[agent]
        told = task = _told_task(o, len(lights))
        if told < 0:
            rx = np.asarray(o[IR_MSG_KEY], dtype=np.float64).ravel()
            heard = rx[(np.abs(rx - neutral) > margin) & (rx > silence)]
            task = int(np.argmin(np.abs(levels - heard.mean()))) if heard.size else -1
        sectors = _any_light(o, lights) if task < 0 else o[lights[task]]
        out[agent] = {"joint_velocity_actuator": _steer(sectors, gain),
                      "wireless_transmitter": np.array([neutral if told < 0 else levels[task]])}
    return out


def _told_task(o, n_tasks: int) -> int:
    """The task a robot's ``task_sensor`` reads (``task / (num_tasks - 1)``), -1 for an uninformed one."""
    ts = float(np.asarray(o["task_sensor"]).ravel()[0])
    return int(round(ts * (n_tasks - 1))) if ts >= 0.0 else -1


def _any_light(o, lights: Sequence[str]) -> np.ndarray:
    """The colours' sector readings summed: a vehicle steered by them goes to whichever light is nearer."""
    return sum(np.asarray(o[k], dtype=np.float64) for k in lights)


def follower_policy(env: SwarmParallelEnv, observations,
                    lights: Sequence[str] = ("red_light_sensor", "yellow_light_sensor"), beacon: float = 1.0,
                    heard: float = 0.5, gain: float = 1.0) -> dict[str, dict[str, np.ndarray]]:
    """A hand-written swarm for experiment 2 whose messages say who knows, not what: follow the informed.

    The informed robot (``task_sensor >= 0``) steers to its task's light (:func:`braitenberg_policy`'s
    vehicle) and sends ``beacon``; an uninformed robot sends 0 and steers toward the receiver sectors
    that hear more than ``heard`` (the direction of the informed robot, section 3.4: each sector holds
    its selected sender's message), or toward any light (the colours' sectors summed) while no sector
    does. The message carries no task: only the IR link's direction is used, which the thesis's
    topology (``RX -> HB -> motors``, Fig. 4.5) can map to the wheels without any gating by the lights.
    Needs the ``IR_receiver`` with ``msg_length`` 1 and the ``wireless_transmitter``.
    """
    out = {}
    for agent in env.agents:
        o = observations[agent]
        task = _told_task(o, len(lights))
        if task >= 0:
            sectors, send = o[lights[task]], beacon
        else:
            near = (np.asarray(o[IR_MSG_KEY], dtype=np.float64).ravel()[:4] > heard).astype(np.float64)
            sectors = near if near.any() else _any_light(o, lights)
            send = 0.0
        out[agent] = {"joint_velocity_actuator": _steer(sectors, gain),
                      "wireless_transmitter": np.array([send])}
    return out


__all__ = ["SwarmParallelEnv", "SwarmVecEnv", "GenomePolicy", "braitenberg_policy", "messenger_policy",
           "follower_policy", "world_rngs", "REWARD_MODES"]
