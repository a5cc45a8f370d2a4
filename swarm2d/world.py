"""The world tick (docs/world.md section 2): scripted objects, sensors, controller, actuators, IR, physics.

``World(config, layout, backend="kinematic")`` builds one robot group's world on any backend of the
:mod:`backends` registry. One :meth:`World.tick` is exactly::

    1. scripted objects advance: light orbit controllers set x_l(t) (Eq. 4.1-4.2), the scheduler the task;
    2. sensors read a read-only WorldView -> obs (N, I) in layout order; perturbations apply
       (stimuli_inhibition: e.g. the uninformed robots' task_sensor reads -1);
    3. the controller steps: obs -> actions (dict by actuator key);
    4. decoders/actuators turn actions into commands: wheel speeds, grasp/drop, LED, IR message;
    5. the IR medium routes this tick's messages into the receivers' hold buffers (read at tick t + 1);
    6. commands go to the backend (wheel speeds, grasp/release), the backend steps physics once;
    7. hooks (task/fitness accumulators) get a TickRecord with the new state.

The tick is written once, as :meth:`swarm2d.batch.WorldBatch.tick`: a ``World`` ticks as a one-world
batch (drawing exactly one tick's noise and uniforms per tick from its own generators) and turns the
batch's state into its :class:`TickRecord` and views. :meth:`advance_scripted`, :meth:`sense`,
and :meth:`decode` are the single-world forms of steps 1, 2 and 4 (references for tests and tools; the
tick does not call them; ``tests/naive.py`` has the per-sensor reference of step 2).

A light moved at tick ``t`` is therefore sensed at tick ``t``; the task of tick ``t`` is sensed at ``t``;
a message sent at ``t`` is heard at ``t + 1``; a cube grasped at ``t`` is reported by the
``object_grasped_sensor`` at ``t + 1``.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np

from backends import ALIASES, make_backend
from backends.base import Backend, RobotSpec, arena_walls
from neuro.checks import did_you_mean
from swarm2d import tick_kernels as K
from swarm2d.actuators import GraspActuator, LEDActuator, Transmitter, WheelActuator
from swarm2d.batch import WorldBatch, check_action_keys
from swarm2d.config.placement import PlacementCache, place
from swarm2d.config.world import TASK_VALUE, WorldConfig
from swarm2d.controller import Controller
from swarm2d.errors import ConfigError
from swarm2d.scheduler import LightOrbitController, TaskScheduler
from swarm2d.sensing.ir import IR_MSG_KEY, IRMedium
from swarm2d.sensing.plan import SensePlan
from swarm2d.sensing.registry import kind_of, stimuli_of
from swarm2d.sensing.view import WorldView, freeze

RNG_STREAMS = ("init", "sensors", "medium", "actuators")


def make_configured_backend(cfg: WorldConfig, name: str, backend_kwargs: Mapping | None = None) -> Backend:
    """Backend ``name`` built with the world's ``physics`` options for it (``cfg.backend_options``)
    under the explicit ``backend_kwargs``; a value the backend refuses is reported at
    ``world.physics.<backend>``."""
    options = cfg.backend_options(name)
    try:
        return make_backend(name, **{**options, **dict(backend_kwargs or {})})
    except (TypeError, ValueError) as exc:
        if not options:
            raise
        raise ConfigError(f"world.physics.{ALIASES.get(name, name)}", str(exc)) from exc


@dataclass(frozen=True)
class WorldRngs:
    """Independent generators of the world's random components.

    Attributes:
        init: initial layout, fixed_random choices, scheduler order.
        sensors: sensor noise.
        medium: the IR random selection scheme.
        actuators: transmitter quantization sampling.
    """

    init: np.random.Generator
    sensors: np.random.Generator
    medium: np.random.Generator
    actuators: np.random.Generator

    @classmethod
    def from_seed(cls, seed) -> WorldRngs:
        """From a ``WorldRngs``, a ``SeedSequence``, an int or a ``Generator`` (four spawned children)."""
        if isinstance(seed, WorldRngs):
            return seed
        if isinstance(seed, np.random.Generator):
            return cls(*seed.spawn(len(RNG_STREAMS)))
        if isinstance(seed, Mapping):
            return cls(**{k: seed[k] for k in RNG_STREAMS})
        ss = seed if isinstance(seed, np.random.SeedSequence) else np.random.SeedSequence(seed)
        return cls(*(np.random.default_rng(s) for s in ss.spawn(len(RNG_STREAMS))))


@dataclass(frozen=True)
class TickRecord:
    """What happened in one tick (handed to every hook).

    Attributes:
        t: tick index.
        task: task index active at this tick (-1 without a scheduler).
        obs: ``(N, I)`` observations fed to the controller.
        actions: the controller's action blocks.
        wheel_speeds: ``(N, 2)`` commanded ``[right, left]`` rad/s.
        grasped: ``(N,)`` cube grasped by each robot this tick (-1 none).
        dropped: ``(N,)`` cube dropped by each robot this tick (-1 none).
        messages: ``(N, M)`` transmitted messages (None: no transmitter driven).
        sensed: the :class:`WorldView` the sensors read (before physics).
        state: the :class:`WorldView` after the physics step (what fitness terms use).
    """

    t: int
    task: int
    obs: np.ndarray
    actions: dict
    wheel_speeds: np.ndarray
    grasped: np.ndarray
    dropped: np.ndarray
    messages: np.ndarray | None
    sensed: WorldView
    state: WorldView


def parse_layout(layout, sensors: Mapping[str, object], path: str = "topology.stimuli"):
    """Normalise an observation layout to ``[(key, n, where), ...]`` and check it against the robot's sensors.

    ``layout`` is a sequence of ``(sensor_key, n)`` or the topology's ``stimuli`` mapping
    ``{name: {"n": n, "sensor": key}}``. A layout key is a stimulus of one of the robot's sensors
    (:func:`swarm2d.sensing.registry.stimuli_of`: the config key itself, or ``IR_receiver:msg``).
    """
    if isinstance(layout, Mapping):
        items = []
        for name, entry in layout.items():
            if not isinstance(entry, Mapping) or "sensor" not in entry or "n" not in entry:
                raise ConfigError(f"{path}.{name}", f'expected {{"n": ..., "sensor": ...}}, got {entry!r}')
            items.append((f"{path}.{name}", entry["sensor"], entry["n"]))
    else:
        items = [(f"{path}[{i}]", *entry) for i, entry in enumerate(layout)]
    options = stimuli_of(sensors)
    seen = set()
    out = []
    for where, key, n in items:
        if key not in options:
            raise ConfigError(
                f"{where}.sensor" if isinstance(layout, Mapping) else where,
                f"the robot has no sensor {key!r}" + did_you_mean(str(key), options),
            )
        if key in seen:
            raise ConfigError(where, f"sensor {key!r} appears twice in the layout")
        seen.add(key)
        out.append((key, n, where))
    return out


def build_sensors(layout, sensors: Mapping[str, object], path: str = "topology.stimuli"):
    """``[(key, n, params), ...]`` for a layout (``params``: the sensor's parsed parameters), checking each
    ``n`` against the sensor kind's width (``n_sectors`` for directional sensors, 1 for scalar ones,
    ``n_sectors * msg_length`` for ``IR_receiver:msg``).

    Needs no backend, so configs are validated completely before any world is built.
    """
    out = []
    for key, n, where in parse_layout(layout, sensors, path):
        params = sensors[key.split(":")[0]]
        width = kind_of(key).width(params)
        if isinstance(n, bool) or not isinstance(n, int) or n != width:
            raise ConfigError(where, f"{key} gives {width} value(s) per robot, layout says {n!r}")
        out.append((key, n, params))
    return out


class World:
    """One robot group, its objects and a backend, ticked per docs/world.md section 2.

    Args:
        config: the parsed world block (or a dict, parsed with :meth:`WorldConfig.from_dict`).
        layout: observation layout, ``[(sensor_key, n), ...]`` or the topology's ``stimuli`` mapping.
        backend: backend registry name (default: the config's ``engine``) or a ready backend instance.
        spec: robot geometry; its wheel-speed limit is replaced by ``max_velocity`` of the
            ``joint_velocity_actuator``.
        backend_kwargs: keyword arguments of the backend constructor (e.g. ``dt``).
        record: keep per-tick trace arrays (:meth:`trace`).
        noise: False turns every noise source of the sensors off (for tests and analysis).

    Attributes:
        hooks: callables ``hook(record: TickRecord)`` called at step 7 of every tick, in order.
        layout: ``((key, n, slice), ...)`` column block of each stimulus in ``obs``.
    """

    def __init__(
        self,
        config: WorldConfig | Mapping,
        layout,
        backend: str | Backend | None = None,
        spec: RobotSpec | None = None,
        backend_kwargs: Mapping | None = None,
        record: bool = False,
        noise: bool = True,
    ):
        self.config = config if isinstance(config, WorldConfig) else WorldConfig.from_dict(config)
        #: a :class:`~swarm2d.config.placement.PlacementCache` of this config shared with other worlds
        #: (EpisodeRunner gives its worlds one), or None: every reset draws its placement
        self.placements: PlacementCache | None = None
        cfg = self.config
        group = cfg.robots
        self.n = cfg.n_robots
        acts = group.actuators
        spec = spec or RobotSpec()
        if "joint_velocity_actuator" in acts:
            spec = dataclasses.replace(
                spec, max_wheel_speed_rad_s=acts["joint_velocity_actuator"].max_velocity
            )
        if "grasp_actuator" in acts:
            spec = dataclasses.replace(spec, grasp_reach=acts["grasp_actuator"].reach)
        self.spec = spec
        self.noise = noise
        self.record = record
        self.hooks: list[Callable[[TickRecord], None]] = []
        self.palette = cfg.palette()

        # sensors in layout order
        entries = []
        sensing = []
        col = 0
        for key, n, params in build_sensors(layout, group.sensors):
            entries.append((key, n, slice(col, col + n)))
            sensing.append((key, params, slice(col, col + n)))
            col += n
        self.layout = tuple(entries)
        self.obs_size = col
        self._perturb = []
        for pert in group.perturbations:
            cols = [
                np.arange(sl.start, sl.stop)
                for key, _n, sl in self.layout
                if key in pert.stimuli or (key == IR_MSG_KEY and "IR_receiver" in pert.stimuli)
            ]
            if cols:
                self._perturb.append(
                    (np.array(pert.affected_robots, dtype=np.int64), np.concatenate(cols), pert.replace_value)
                )

        # actuators
        if backend is None:
            backend = cfg.engine
        self.wheels = None
        if "joint_velocity_actuator" in acts:
            wheel = acts["joint_velocity_actuator"]
            on = backend if isinstance(backend, str) else getattr(backend, "name", None)
            ramp = cfg.wheel_acceleration(on)
            if ramp is not None:  # this backend's own spin-up (world.physics.<backend>.wheel_acceleration)
                wheel = dataclasses.replace(wheel, max_acceleration=float(ramp))
            self.wheels = WheelActuator(wheel)
        self.grasp = GraspActuator(acts["grasp_actuator"], self.n) if "grasp_actuator" in acts else None
        self.led = LEDActuator(acts["led_actuator"]) if "led_actuator" in acts else None
        self.transmitter = (
            Transmitter(acts["wireless_transmitter"]) if "wireless_transmitter" in acts else None
        )
        # transmitter_override (a scaffold): robots, values, to_task for tick_kernels.override_messages, one
        # row per robot of each override; tx_override_on[row]: whether its override is on in this trial
        # (drawn at reset by each override's share)
        ov = [(i, q, o) for q, o in enumerate(group.tx_overrides) for i in o.affected_robots]
        self.tx_override = (np.array([i for i, _q, _o in ov], dtype=np.int64),
                            np.array([0.0 if o.value == TASK_VALUE else float(o.value) for *_, o in ov]),
                            np.array([o.value == TASK_VALUE for *_, o in ov], dtype=np.bool_))
        self._tx_override_of = np.array([q for _i, q, _o in ov], dtype=np.int64)
        self._tx_shares = np.array([o.share for o in group.tx_overrides])
        self.tx_override_on = np.ones(len(ov), dtype=np.bool_)
        rx = group.sensors.get("IR_receiver")
        self.medium = None
        if rx is not None:
            send = self.transmitter.params.range if self.transmitter else 0.0
            self.medium = IRMedium(rx, np.full(self.n, send))

        # scripted objects
        self.scheduler = TaskScheduler(cfg.scheduler.params) if cfg.scheduler else None
        self._orbits = []
        start = 0
        for g in cfg.lights:
            if g.orbit is not None:
                self._orbits.append(
                    (slice(start, start + g.num_instances), LightOrbitController(g.orbit, g.num_instances))
                )
            start += g.num_instances
        self.light_colors = freeze(
            [self.palette.index(g.color) for g in cfg.lights for _ in range(g.num_instances)], np.int64
        )
        self.light_heights = freeze(
            [g.height for g in cfg.lights for _ in range(g.num_instances)], np.float64
        )
        self.light_ranges = freeze([g.range for g in cfg.lights for _ in range(g.num_instances)], np.float64)
        self.cube_colors = freeze(
            [self.palette.index(c.color) for c in cfg.cubes for _ in range(c.num_instances)], np.int64
        )
        self.ground_colors = freeze(
            [self.palette.index(g.color) for g in cfg.grounds for _ in range(g.num_instances)], np.int64
        )
        self.cube_side = cfg.cubes[0].side_len if cfg.cubes else 0.2
        self.walls = freeze(arena_walls(cfg.width, cfg.height))

        # backend: bodies are added once, on a valid layout; reset() teleports them
        first = place(cfg, spec.radius, np.random.default_rng(0))
        if isinstance(backend, str):
            self.backend: Backend = make_configured_backend(cfg, backend, backend_kwargs)
        else:
            self.backend = backend
        self.backend.add_robots(spec, first.robots)
        start = 0
        for c in cfg.cubes:
            self.backend.add_cubes(c.side_len, c.mass, first.cubes[start : start + c.num_instances])
            start += c.num_instances
        self.backend.add_walls(np.array(self.walls))

        self.t = 0
        self.rngs = WorldRngs.from_seed(0)
        self._lights = first.lights.copy()
        self._lights_frozen = freeze(self._lights)
        self._ground = freeze(first.ground)
        self._leds = np.zeros(self.n, dtype=np.int64)
        self._task = -1
        self._trace: dict[str, list] = {}
        self._view: WorldView | None = None

        # the fused sensor pass and what every tick reuses
        self._num_tasks = self.scheduler.params.num_tasks if self.scheduler else 0
        self._plan = SensePlan(sensing, self.medium, self.n, cfg.n_cubes, self.light_colors,
                               self.light_heights, self.light_ranges, self.cube_colors, self.ground_colors,
                               len(self.walls), self.palette, self._perturb, radius=self.spec.radius,
                               num_tasks=self._num_tasks)
        self._no_heard = freeze(np.zeros((self.n, 0, 0)))
        self._none = freeze(np.full(self.n, -1, dtype=np.int64))
        self._no_grasp = freeze(np.zeros(self.n, dtype=np.int64))
        self._all_free = freeze(np.ones(cfg.n_cubes, dtype=np.bool_))
        self._zero_leds = freeze(self._leds)
        self._leds_frozen = self._zero_leds  # read-only copy of _leds for the views
        self._static_view = {
            "radius": self.spec.radius,
            "cube_colors": self.cube_colors,
            "cube_side": self.cube_side,
            "light_heights": self.light_heights,
            "light_ranges": self.light_ranges,
            "light_colors": self.light_colors,
            "ground": self._ground,
            "ground_colors": self.ground_colors,
            "walls": self.walls,
            "num_tasks": self._num_tasks,
            "palette": self.palette,
        }
        self.store_xy = K.store_xy
        """``store_xy(t, poses, cubes, lights, robot_xy, cube_xy, light_xy)``: one tick's rows of an
        episode's position arrays in one call (:func:`swarm2d.tick_kernels.store_xy`)."""
        self._actuator_of = {
            "joint_velocity_actuator": self.wheels,
            "grasp_actuator": self.grasp,
            "led_actuator": self.led,
            "wireless_transmitter": self.transmitter,
        }
        # what a WorldBatch of this world's config reads (public names of the same objects)
        self.plan: SensePlan = self._plan
        """The fused sensor pass of this layout (:class:`swarm2d.sensing.plan.SensePlan`)."""
        self.orbits = self._orbits
        """``[(slice, LightOrbitController), ...]``: the light groups driven by an orbit controller."""
        self.actuator_of = self._actuator_of
        """Actuator object of each action key (None: the robots lack it)."""
        self.num_tasks = self._num_tasks
        """Tasks of the scheduler (0 without one)."""

        # the tick exists once, in batch form: this world ticks as a one-world batch that draws exactly
        # one tick's noise and uniforms per tick (so its generators stay where the tick leaves them)
        self._batch = WorldBatch([self], prefetch=1, fresh_obs=True, join=False)
        self._batch.load()


    @property
    def view(self) -> WorldView:
        """The current state as a :class:`WorldView` (after the last tick, or after reset)."""
        if self._view is None:
            self._view = self._make_view()
        return self._view

    def reset(self, seed=0, controller: Controller | None = None) -> WorldView:
        """Start an episode: place every object, reset scripted objects, actuators, medium and trace.

        Args:
            seed: a :class:`WorldRngs`, ``SeedSequence``, int, ``Generator`` or mapping of the four
                generators (``init``, ``sensors``, ``medium``, ``actuators``).
            controller: reset too, if given.

        Returns:
            the initial view (tick 0, before its scripted step).
        """
        self.rngs = WorldRngs.from_seed(seed)
        cache = self.placements
        if cache is not None and cache.config is self.config and cache.robot_radius == self.spec.radius:
            pl = cache.place(self.rngs.init)
        else:
            pl = place(self.config, self.spec.radius, self.rngs.init)
        # both at once, with or without cubes: the set_poses capability starts an episode afresh
        # (pymunk2d and pybullet3d rebuild their bodies), so that an episode's score
        # does not depend on the episodes that ran before it in the same world
        self.backend.set_poses(pl.robots, pl.cubes)
        self._lights = pl.lights.copy()
        self._ground = freeze(pl.ground)
        for sl, orbit in self._orbits:
            self._lights[sl] = orbit.reset(pl.lights[sl])
        self._lights_frozen = freeze(self._lights)
        self._static_view["ground"] = self._ground
        if self.scheduler is not None:
            self.scheduler.reset(self.rngs.init)
        self.tx_override_on = override_switches(self._tx_shares, self.rngs.init)[self._tx_override_of]
        if self.medium is not None:
            self.medium.reset()
        if self.grasp is not None:
            self.grasp.reset()
        self._leds[:] = 0
        self._leds_frozen = self._zero_leds
        self._task = self.scheduler.task(0) if self.scheduler else -1
        self.t = 0
        self._trace = {}
        if controller is not None:
            controller.reset()
        self._view = self._make_view()
        self._batch.load()
        return self._view

    def _make_view(self) -> WorldView:
        """A fresh snapshot of the backend and the world's state (the backend's copies, read-only)."""
        be = self.backend
        poses = _readonly(be.robot_poses())
        carried = _readonly(be.carried())
        cubes = _readonly(be.cube_poses())
        free = self._all_free
        for c in carried.tolist():  # N is small: a loop beats fancy indexing here
            if c >= 0:
                if free is self._all_free:
                    free = np.ones(len(cubes), dtype=np.bool_)
                free[c] = False
        if free is not self._all_free:
            free.setflags(write=False)
        heard = freeze(self.medium.held) if self.medium is not None else self._no_heard
        return self._view_of(self.t, poses, carried, cubes, free, self._lights_frozen, self._task, heard,
                             self._leds_frozen)

    def _view_of(self, t, poses, carried, cubes, free, lights, task, heard, leds) -> WorldView:
        """A :class:`WorldView` from ready read-only arrays (the static fields are the world's)."""
        return WorldView.from_fields({
            **self._static_view,
            "t": t,
            "poses": poses,
            "carried": carried,
            "cubes": cubes,
            "cube_free": free,
            "lights": lights,
            "task": task,
            "ir_heard": heard,
            "leds": leds,
            "cast_rays": self.backend.cast_rays,
        })

    def _sensed_view(self) -> WorldView:
        """Step 2's view: the last state snapshot with this tick's scripted state (lights, task).

        Only the world writes to the backend, so the state after tick ``t - 1`` (:attr:`view`) is exactly
        what a fresh snapshot would read at tick ``t``; only steps 1's lights and task are new.
        """
        v = self.view
        return self._view_of(self.t, v.poses, v.carried, v.cubes, v.cube_free, self._lights_frozen,
                             self._task, v.ir_heard, v.leds)

    # ---------------------------------------------------------------------------------------------------
    def advance_scripted(self) -> None:
        """Step 1: light orbits set ``x_l(t)``, the scheduler the task of tick ``t``."""
        if self._orbits:
            for sl, orbit in self._orbits:
                orbit.advance_into(self.t, self._lights[sl])
            self._lights_frozen = freeze(self._lights)
        if self.scheduler is not None:
            self._task = self.scheduler.task(self.t)

    def sense(self, view: WorldView) -> np.ndarray:
        """Step 2: the observation matrix ``(N, I)`` for ``view`` (one kernel; rays on the backend's
        footprints, or one ``cast_rays`` call for all rays).

        The fused pass of :class:`swarm2d.sensing.plan.SensePlan`; it also sets the IR medium's links
        (``medium.sender``) for this view, which step 5 delivers through. ``tests/naive.py`` computes the
        same matrix sensor by sensor.
        """
        obs = np.empty((self.n, self.obs_size))
        self._plan.run(view, self.backend, self.rngs.sensors if self.noise else None, obs)
        return obs

    def decode(self, actions: Mapping[str, np.ndarray]):
        """Step 4: ``(wheel_speeds (N, 2), grasp (N,) | None, leds (N,), messages (N, M) | None)``."""
        check_action_keys(actions, self._actuator_of)
        n = self.n
        if "joint_velocity_actuator" in actions:
            a = np.asarray(actions["joint_velocity_actuator"], dtype=np.float64)
            if a.shape != (n, self.wheels.width):
                raise ValueError(f"joint_velocity_actuator actions must be ({n}, 2), got {a.shape}")
            speeds = self.wheels.decode(a)
        else:
            speeds = np.zeros((n, 2))
        grasp = None
        if "grasp_actuator" in actions:
            grasp = np.asarray(actions["grasp_actuator"]).reshape(-1)
            if grasp.shape != (n,):
                raise ValueError(f"grasp_actuator actions must be ({n},), got {grasp.shape}")
        leds = self.led.decode(actions["led_actuator"]) if "led_actuator" in actions else self._no_grasp
        messages = None
        if "wireless_transmitter" in actions:
            m = np.asarray(actions["wireless_transmitter"], dtype=np.float64)
            if m.shape != (n, self.transmitter.width):
                raise ValueError(
                    f"wireless_transmitter actions must be ({n}, {self.transmitter.width}), got {m.shape}"
                )
            messages = self.transmitter.decode(m, self.rngs.actuators)
            if self.tx_override[0].size:  # decode returns a new array: overridden in place
                K.override_messages(messages[None], *self.tx_override, self._batch.tx_on[:1],
                                    self._batch.task[:1], self.num_tasks)
        return speeds, grasp, leds, messages

    def tick(self, controller: Controller) -> TickRecord:
        """Advance one tick (module docstring: steps 1-7) and return its :class:`TickRecord`.

        The tick is :meth:`swarm2d.batch.WorldBatch.tick` of this world alone (the world is a one-world
        batch); the world then takes the batch's new state into its views, medium, grasp actuator and
        orbits, so that :attr:`view`, :attr:`medium` and the step methods above see what the tick did.
        """
        bt = self._batch
        prev = self.view
        actions = bt.tick(controller)  # 1-6
        lights = freeze(bt.lights[0])
        task = int(bt.task[0])
        sensed = self._view_of(self.t, prev.poses, prev.carried, prev.cubes, prev.cube_free, lights, task,
                               prev.ir_heard, prev.leds)
        self._lights[:] = lights
        self._lights_frozen = lights
        self._task = task
        for sl, orbit in self._orbits:
            orbit.angle[:] = bt.orbit_angle[0, sl]
            orbit.r[:] = bt.orbit_r[0, sl]
        self._plan.rays = int(bt.rays[0])
        if self.medium is not None:
            self.medium.held[...] = bt.held[0]
            self.medium.sender[...] = bt.sender[0]
            self.medium.selected[...] = bt.selected[0]
        if self.grasp is not None:
            self.grasp.cooldown[:] = bt.cooldown[0]
        if "led_actuator" in actions or self._leds_frozen is not self._zero_leds:
            self._leds[:] = bt.leds[0]
            self._leds_frozen = freeze(self._leds)
        self.t += 1
        free = bt.cube_free[0]
        state = self._view_of(self.t, freeze(bt.poses[0]), freeze(bt.carried[0]), freeze(bt.cubes[0]),
                              self._all_free if free.all() else freeze(free), lights, task,
                              freeze(bt.held[0]) if self.medium is not None else self._no_heard,
                              self._leds_frozen)  # 7
        self._view = state
        grasped = dropped = self._none
        if bt.resolved:
            grasped = freeze(bt.grasped[0]) if (bt.grasped[0] >= 0).any() else self._none
            dropped = freeze(bt.dropped[0]) if (bt.dropped[0] >= 0).any() else self._none
        messages = bt.messages[0] if bt.messages is not None else None
        record = object.__new__(TickRecord)  # the frozen dataclass without its per-field __setattr__
        object.__setattr__(record, "__dict__", {
            "t": sensed.t, "task": sensed.task, "obs": bt.obs[0], "actions": actions,
            "wheel_speeds": bt.speeds[0], "grasped": grasped, "dropped": dropped, "messages": messages,
            "sensed": sensed, "state": state})
        if self.record:
            self._append(record)
        for hook in self.hooks:
            hook(record)
        return record

    def run(self, controller: Controller, steps: int) -> TickRecord | None:
        """``steps`` ticks; returns the last record."""
        record = None
        for _ in range(steps):
            record = self.tick(controller)
        return record

    # ---------------------------------------------------------------------------------------------------
    def _append(self, rec: TickRecord) -> None:
        s = rec.sensed
        rows = {
            "t": rec.t,
            "task": rec.task,
            "poses": s.poses,
            "cubes": s.cubes,
            "carried": s.carried,
            "lights": s.lights,
            "obs": rec.obs,
            "wheel_speeds": rec.wheel_speeds,
            "grasped": rec.grasped,
            "dropped": rec.dropped,
            "leds": self._leds.copy(),
            "heard": s.ir_heard,
            "poses_after": rec.state.poses,
        }
        if rec.messages is not None:
            rows["messages"] = rec.messages
        for key, value in rec.actions.items():
            rows[f"action:{key}"] = np.asarray(value)
        for key, value in rows.items():
            self._trace.setdefault(key, []).append(np.array(value, copy=True))

    def trace(self) -> dict[str, np.ndarray]:
        """Stacked per-tick arrays (``record=True``), ready for ``np.savez``.

        Row ``t`` holds the state the sensors read at tick ``t`` (``poses`` ``(T, N, 3)``, ``cubes``,
        ``carried``, ``lights`` ``(T, L, 2)``, ``heard`` ``(T, N, S, M)``), what was decided from it
        (``obs`` ``(T, N, I)``, ``action:<key>``, ``wheel_speeds``, ``grasped``, ``dropped``, ``leds``,
        ``messages`` ``(T, N, M)``), the ``task`` and the poses after the physics step (``poses_after``).
        Static arrays: ``ground`` ``(G, 3)``, ``walls`` ``(W, 4)``.
        """
        if not self.record:
            raise RuntimeError("World(record=True) keeps a trace")
        out = {k: np.stack(v) for k, v in self._trace.items()}
        out["ground"] = np.array(self._ground)
        out["walls"] = np.array(self.walls)
        return out


def override_switches(shares: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """``(Q,)`` bool: whether each transmitter override is on in this trial, with probability its share
    (:class:`~swarm2d.config.perturbations.TransmitterOverride`). One uniform draw from ``rng`` per share
    below 1, in order, and none otherwise: a config without such a share draws nothing, so every other
    number of its episodes stays what it was."""
    on = np.ones(len(shares), dtype=np.bool_)
    for q, share in enumerate(shares):
        if share < 1.0:
            on[q] = rng.random() < share
    return on


def _readonly(a: np.ndarray) -> np.ndarray:
    """Mark a backend's fresh copy read-only (copying only if it is not contiguous float/int)."""
    if not a.flags.c_contiguous:
        a = np.ascontiguousarray(a)
    a.setflags(write=False)
    return a


__all__ = ["World", "WorldRngs", "override_switches", "TickRecord", "WorldConfig", "WorldView",
           "parse_layout", "build_sensors", "IR_MSG_KEY"]
