"""The thesis's ``"world"`` config block (Appendix A): object groups, sensors, actuators, presets.

``WorldConfig.from_dict(d)`` parses the ``world`` block into frozen dataclasses, raising
:class:`swarm2d.errors.ConfigError` with the JSON path for a bad value or an unknown key. Object groups:

* ``robot`` (exactly one group): ``num_instances``, ``controller`` (``neural_controller``), ``sensors``,
  ``actuators``, ``initializers``, ``perturbations`` (``stimuli_inhibition``), ``params``;
* ``light_source``: ``params`` ``{range, color, height, orbit}``, optional ``light_orbit_controller``;
* ``cube``: ``params`` ``{mass, side_len, color}``;
* ``ground_area``: ``params`` ``{radius, color}``;
* ``task_scheduler``: ``params`` ``{num_tasks, num_slots, total_timesteps, slot_mode, repeat}``.

The world-level key ``preset`` (``thesis``, the default, or ``original``) picks the defaults of every
sensor, actuator, orbit and scheduler constant (docs/world.md); each of those blocks may also set its own
``preset``, and explicit keys override both. Initializers and the episode layout are in
:mod:`swarm2d.config.placement`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from neuro.checks import did_you_mean
from swarm2d import checks
from swarm2d.actuators import COOLDOWN_MODES, GraspParams, LEDParams, TransmitterParams, WheelParams
from swarm2d.config.bounds import bound
from swarm2d.config.perturbations import (
    TASK_VALUE,
    TRANSMITTER,
    Clamp,
    Perturbation,
    TransmitterOverride,
    parse_perturbations,
    parse_transmitter_overrides,
)
from swarm2d.config.placement import Initializer, parse_initializer
from swarm2d.errors import ConfigError
from swarm2d.scheduler import (
    ORBIT_ORIGINAL,
    RADIUS_MODES,
    REPEAT_MODES,
    SLOT_MODES,
    START_MODES,
    OrbitParams,
    SchedulerParams,
)
from swarm2d.sensing import parse_sensor

OBJECT_TYPES = ("robot", "light_source", "cube", "ground_area", "task_scheduler")
ACTUATOR_KEYS = ("joint_velocity_actuator", "grasp_actuator", "led_actuator", "wireless_transmitter")


# ---------------------------------------------------------------------------------------------------------
# actuators (sensors: swarm2d.sensing.parse_sensor)
# ---------------------------------------------------------------------------------------------------------

def parse_actuator(key: str, d, path: str, preset: str):
    """Parse one entry of a robot group's ``actuators`` block into its params dataclass."""
    d = checks.obj(d, path)
    if key == "joint_velocity_actuator":
        checks.keys(d, path, ("joint_ids", "max_velocity", "max_acceleration"))
        kw = {}
        if "joint_ids" in d:
            ids = d["joint_ids"]
            numbers = isinstance(ids, list) and all(isinstance(i, (int, float)) for i in ids)
            if not numbers or sorted(ids) != [0, 1] or any(isinstance(i, bool) for i in ids):
                raise ConfigError(f"{path}.joint_ids", f"expected a permutation of [0, 1], got {ids!r}")
            kw["joint_ids"] = tuple(int(i) for i in ids)
        if "max_velocity" in d:
            kw["max_velocity"] = checks.num(d["max_velocity"], f"{path}.max_velocity", lo=0.0, lo_open=True)
        if d.get("max_acceleration") is not None:  # null: the thesis's instantaneous wheels
            kw["max_acceleration"] = checks.num(d["max_acceleration"], f"{path}.max_acceleration", lo=0.0,
                                                lo_open=True)
        return WheelParams(**kw)
    if key == "grasp_actuator":
        checks.keys(d, path, ("reach", "drop_distance", "cooldown", "cooldown_mode", "preset"))
        original = checks.preset(d, path, preset) == "original"
        kw = {"cooldown_mode": "attempts"} if original else {}
        for k in ("reach", "drop_distance"):
            if k in d:
                kw[k] = checks.num(d[k], f"{path}.{k}", lo=0.0, lo_open=True)
        if "cooldown" in d:
            kw["cooldown"] = checks.num(d["cooldown"], f"{path}.cooldown", lo=0, integer=True)
        if "cooldown_mode" in d:
            kw["cooldown_mode"] = checks.choice(d["cooldown_mode"], f"{path}.cooldown_mode", COOLDOWN_MODES)
        return GraspParams(**kw)
    if key == "led_actuator":
        checks.keys(d, path, ("num_colors",))
        kw = {}
        if "num_colors" in d:
            kw["num_colors"] = checks.num(d["num_colors"], f"{path}.num_colors", lo=1, integer=True)
        return LEDParams(**kw)
    if key == "wireless_transmitter":
        checks.keys(d, path, ("quantize", "range", "msg_length", "levels", "temperature"))
        kw = {}
        if "quantize" in d:
            kw["quantize"] = checks.boolean(d["quantize"], f"{path}.quantize")
        if "range" in d:
            kw["range"] = checks.num(d["range"], f"{path}.range", lo=0.0, lo_open=True)
        if "msg_length" in d:
            kw["msg_length"] = checks.num(d["msg_length"], f"{path}.msg_length", lo=1, integer=True)
        if "levels" in d:
            kw["levels"] = checks.num(d["levels"], f"{path}.levels", lo=2, integer=True)
        if "temperature" in d:
            kw["temperature"] = checks.num(d["temperature"], f"{path}.temperature", lo=0.0, lo_open=True)
        params = TransmitterParams(**kw)
        if params.quantize and params.levels**params.msg_length > 4096:
            raise ConfigError(
                path,
                f"levels ** msg_length = {params.levels**params.msg_length} grid "
                "symbols; at most 4096 are supported",
            )
        return params
    raise ConfigError(path, "unknown actuator" + did_you_mean(key, ACTUATOR_KEYS))


# ---------------------------------------------------------------------------------------------------------
# groups
# ---------------------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class RobotGroup:
    """The robot group: sensors and actuators by config key (values are params dataclasses)."""

    name: str
    num_instances: int
    controller: str
    sensors: dict = field(default_factory=dict)
    actuators: dict = field(default_factory=dict)
    positions: Initializer = Initializer("fixed")
    orientations: Initializer = Initializer("random_uniform", low=(0.0,), high=(2 * math.pi,), dims=1)
    perturbations: tuple[Perturbation, ...] = ()
    params: dict = field(default_factory=dict)
    tx_overrides: tuple[TransmitterOverride, ...] = ()


@dataclass(frozen=True)
class LightGroup:
    """Light sources: point lights of ``color`` at ``height`` above the floor, sensed within ``range``."""

    name: str
    num_instances: int
    color: str
    range: float
    height: float
    positions: Initializer
    orbit: OrbitParams | None = None


@dataclass(frozen=True)
class CubeGroup:
    """Cubes of side ``side_len`` and ``mass`` (kg)."""

    name: str
    num_instances: int
    color: str
    side_len: float
    mass: float
    positions: Initializer
    orientations: Initializer


@dataclass(frozen=True)
class GroundGroup:
    """Circular ground areas of ``radius`` and ``color`` (intangible)."""

    name: str
    num_instances: int
    color: str
    radius: float
    positions: Initializer


@dataclass(frozen=True)
class SchedulerGroup:
    """The task scheduler object."""

    name: str
    params: SchedulerParams


_GROUP_KEYS = (
    "type",
    "num_instances",
    "controller",
    "sensors",
    "actuators",
    "initializers",
    "perturbations",
    "params",
)


def _parse_robot(name, d, path, n, preset) -> RobotGroup:
    controller = checks.choice(
        d.get("controller", "neural_controller"), f"{path}.controller", ("neural_controller",)
    )
    sensors = {
        k: parse_sensor(k, v, f"{path}.sensors.{k}", preset)
        for k, v in checks.obj(d.get("sensors", {}), f"{path}.sensors").items()
    }
    actuators = {
        k: parse_actuator(k, v, f"{path}.actuators.{k}", preset)
        for k, v in checks.obj(d.get("actuators", {}), f"{path}.actuators").items()
    }
    if "IR_receiver" in sensors and "wireless_transmitter" in actuators:
        rx, tx = sensors["IR_receiver"].msg_length, actuators["wireless_transmitter"].msg_length
        if rx != tx:
            raise ConfigError(
                f"{path}.sensors.IR_receiver.msg_length",
                f"{rx} differs from wireless_transmitter.msg_length {tx}",
            )
    init = checks.keys(d.get("initializers", {}), f"{path}.initializers", ("positions", "orientations"),
                       required=("positions",))
    positions = parse_initializer(init["positions"], f"{path}.initializers.positions", n, 2)
    orientations = RobotGroup.__dataclass_fields__["orientations"].default
    if "orientations" in init:
        orientations = parse_initializer(init["orientations"], f"{path}.initializers.orientations", n, 1)
    pd = checks.keys(d.get("perturbations", {}), f"{path}.perturbations",
                     ("stimuli_inhibition", "transmitter_override"))
    perts = parse_perturbations(pd.get("stimuli_inhibition", []), f"{path}.perturbations.stimuli_inhibition",
                                name, n, sensors)
    overrides = parse_transmitter_overrides(pd.get("transmitter_override", []),
                                            f"{path}.perturbations.transmitter_override", n, actuators)
    params = dict(checks.obj(d.get("params", {}), f"{path}.params"))
    checks.keys(params, f"{path}.params", ("trainable",))
    return RobotGroup(name, n, controller, sensors, actuators, positions, orientations, perts, params,
                      overrides)


def _parse_orbit(d, path, preset) -> OrbitParams:
    d = checks.keys(
        d,
        path,
        (
            "direction",
            "angular_step",
            "target_radius",
            "radius_mode",
            "radius_rate",
            "radius_step",
            "start",
            "centre",
            "preset",
        ),
    )
    kw = dict(ORBIT_ORIGINAL) if checks.preset(d, path, preset) == "original" else {}
    if "direction" in d:
        v = d["direction"]
        if v in ("ccw", 1):
            kw["direction"] = 1
        elif v in ("cw", -1):
            kw["direction"] = -1
        else:
            raise ConfigError(f"{path}.direction", f"expected 'ccw', 'cw', 1 or -1, got {v!r}")
    for k in ("angular_step", "target_radius", "radius_rate", "radius_step"):
        if k in d:
            kw[k] = checks.num(d[k], f"{path}.{k}", lo=0.0)
    if "radius_mode" in d:
        kw["radius_mode"] = checks.choice(d["radius_mode"], f"{path}.radius_mode", RADIUS_MODES)
    if "start" in d:
        kw["start"] = checks.choice(d["start"], f"{path}.start", START_MODES)
    if "centre" in d:
        c = d["centre"]
        if not isinstance(c, list) or len(c) != 2:
            raise ConfigError(f"{path}.centre", f"expected [x, y], got {c!r}")
        kw["centre_xy"] = (checks.num(c[0], f"{path}.centre[0]"), checks.num(c[1], f"{path}.centre[1]"))
    return OrbitParams(**kw)


#: the :data:`~swarm2d.config.bounds.BOUNDS` key of each object type's count
_COUNT_BOUND = {"robot": "robots", "cube": "cubes", "light_source": "lights", "ground_area": "ground_areas"}


def _parse_group(name, d, path, preset):
    d = checks.keys(d, path, _GROUP_KEYS, required=("type",))
    kind = checks.choice(d["type"], f"{path}.type", OBJECT_TYPES)
    n = checks.num(d.get("num_instances", 1), f"{path}.num_instances", lo=1, integer=True)
    if kind in _COUNT_BOUND:  # before anything is sized by n (a total over groups: check_bounds)
        bound(n, _COUNT_BOUND[kind], f"{path}.num_instances")
    allowed = {
        "robot": _GROUP_KEYS,
        "light_source": ("type", "num_instances", "controller", "initializers", "params"),
        "cube": ("type", "num_instances", "initializers", "params"),
        "ground_area": ("type", "num_instances", "initializers", "params"),
        "task_scheduler": ("type", "num_instances", "params"),
    }[kind]
    checks.keys(d, path, allowed)
    if kind == "robot":
        return _parse_robot(name, d, path, n, preset)
    params = checks.obj(d.get("params", {}), f"{path}.params")
    pp = f"{path}.params"
    if kind == "task_scheduler":
        if n != 1:
            raise ConfigError(f"{path}.num_instances", f"a task scheduler has exactly 1 instance, got {n}")
        checks.keys(
            params,
            pp,
            ("num_tasks", "num_slots", "total_timesteps", "slot_mode", "repeat", "preset"),
            required=("num_tasks", "num_slots", "total_timesteps"),
        )
        kw = {"slot_mode": "original"} if checks.preset(params, pp, preset) == "original" else {}
        for k in ("num_tasks", "num_slots", "total_timesteps"):
            kw[k] = checks.num(params[k], f"{pp}.{k}", lo=1, integer=True)
        if "slot_mode" in params:
            kw["slot_mode"] = checks.choice(params["slot_mode"], f"{pp}.slot_mode", SLOT_MODES)
        if "repeat" in params:
            kw["repeat"] = checks.choice(params["repeat"], f"{pp}.repeat", REPEAT_MODES)
        return SchedulerGroup(name, SchedulerParams(**kw))
    init = checks.obj(d.get("initializers", {}), f"{path}.initializers")
    ip = f"{path}.initializers"
    if kind == "light_source":
        checks.keys(init, ip, ("positions",), required=("positions",))
        checks.keys(params, pp, ("range", "color", "height", "orbit"), required=("color",))
        controller = d.get("controller")
        if controller is not None:
            checks.choice(controller, f"{path}.controller", ("light_orbit_controller",))
        elif "orbit" in params:
            raise ConfigError(f"{pp}.orbit", 'needs "controller": "light_orbit_controller"')
        orbit = _parse_orbit(params.get("orbit", {}), f"{pp}.orbit", preset) if controller else None
        return LightGroup(
            name,
            n,
            checks.color(params["color"], f"{pp}.color"),
            checks.num(params.get("range", 20.0), f"{pp}.range", lo=0.0, lo_open=True),
            checks.num(params.get("height", 0.8), f"{pp}.height", lo=0.0),
            parse_initializer(init["positions"], f"{ip}.positions", n, 2),
            orbit,
        )
    if kind == "cube":
        checks.keys(init, ip, ("positions", "orientations"), required=("positions",))
        checks.keys(params, pp, ("mass", "side_len", "color"))
        orient = (
            parse_initializer(init["orientations"], f"{ip}.orientations", n, 1)
            if "orientations" in init
            else Initializer("fixed", values=((0.0,),) * n, dims=1)
        )
        return CubeGroup(
            name,
            n,
            checks.color(params.get("color", "blue"), f"{pp}.color"),
            checks.num(params.get("side_len", 0.2), f"{pp}.side_len", lo=0.0, lo_open=True),
            checks.num(params.get("mass", 0.1), f"{pp}.mass", lo=0.0, lo_open=True),
            parse_initializer(init["positions"], f"{ip}.positions", n, 2),
            orient,
        )
    checks.keys(init, ip, ("positions",), required=("positions",))
    checks.keys(params, pp, ("radius", "color"), required=("radius",))
    return GroundGroup(
        name,
        n,
        checks.color(params.get("color", "grey"), f"{pp}.color"),
        checks.num(params["radius"], f"{pp}.radius", lo=0.0, lo_open=True),
        parse_initializer(init["positions"], f"{ip}.positions", n, 2),
    )


@dataclass(frozen=True)
class WorldConfig:
    """The parsed ``world`` block.

    Attributes:
        engine: backend name or the thesis's ``"2D"``/``"3D"`` alias.
        world_delay: rendering delay of the thesis config (s); kept, not used by the simulation.
        width, height: arena size; walls bound ``[-width/2, width/2] x [-height/2, height/2]``.
        preset: ``thesis`` or ``original`` defaults.
        robots: the robot group.
        lights, cubes, grounds: groups in config order.
        scheduler: the task scheduler or None.
        light_rotation: ``light_rotation`` (opt-in, not the thesis): an orientation initializer whose one
            draw per episode rotates every light's initial position about the origin (rad), so that the
            lights' phase on their orbits differs between trials while their relative layout (experiment
            2's counterphase) is kept; None (the thesis): the lights start where their initializers put
            them.
        physics: per-backend options, canonical backend name -> ``{keyword: value}`` (the ``physics``
            block, e.g. ``{"numba2d": {"robot_hold": 0.68, "wheel_acceleration": 180}}``): constructor
            keywords (:meth:`backend_options`; explicit ``backend_kwargs`` win) and the world's own
            :data:`WORLD_PHYSICS`, each applied only when the world runs on that backend.
    """

    engine: str
    world_delay: float
    width: float
    height: float
    preset: str
    robots: RobotGroup
    lights: tuple[LightGroup, ...] = ()
    cubes: tuple[CubeGroup, ...] = ()
    grounds: tuple[GroundGroup, ...] = ()
    scheduler: SchedulerGroup | None = None
    physics: Mapping[str, Mapping[str, Any]] = field(default_factory=dict)
    light_rotation: Initializer | None = None

    @classmethod
    def from_dict(cls, d, path: str = "world") -> WorldConfig:
        """Parse the thesis ``world`` block (Appendix A); strict about unknown keys and bad values."""
        d = checks.obj(d, path)
        checks.keys(
            d, path, ("engine", "world_delay", "height", "width", "objects", "preset", "physics",
                     "light_rotation"),
            required=("objects",)
        )
        preset = checks.preset(d, path, "thesis")
        engine = d.get("engine", "2D")
        if not isinstance(engine, str):
            raise ConfigError(f"{path}.engine", f"expected a backend name, got {engine!r}")
        delay = checks.num(d.get("world_delay", 0.0), f"{path}.world_delay", lo=0.0)
        width = checks.num(d.get("width", 10.0), f"{path}.width", lo=0.0, lo_open=True)
        height = checks.num(d.get("height", 10.0), f"{path}.height", lo=0.0, lo_open=True)
        objects = checks.obj(d["objects"], f"{path}.objects")
        robots, lights, cubes, grounds, scheduler = [], [], [], [], None
        for name, g in objects.items():
            group = _parse_group(name, g, f"{path}.objects.{name}", preset)
            if isinstance(group, RobotGroup):
                robots.append(group)
            elif isinstance(group, LightGroup):
                lights.append(group)
            elif isinstance(group, CubeGroup):
                cubes.append(group)
            elif isinstance(group, GroundGroup):
                grounds.append(group)
            else:
                if scheduler is not None:
                    raise ConfigError(f"{path}.objects.{name}", "only one task_scheduler is supported")
                scheduler = group
        if len(robots) != 1:
            raise ConfigError(f"{path}.objects", f"expected exactly one robot group, got {len(robots)}")
        sides = {c.side_len for c in cubes}
        if len(sides) > 1:
            raise ConfigError(
                f"{path}.objects", f"all cube groups must share one side_len, got {sorted(sides)}"
            )
        if "task_sensor" in robots[0].sensors and scheduler is None:
            raise ConfigError(
                f"{path}.objects.{robots[0].name}.sensors.task_sensor", "needs a task_scheduler object"
            )
        return cls(
            engine,
            delay,
            width,
            height,
            preset,
            robots[0],
            tuple(lights),
            tuple(cubes),
            tuple(grounds),
            scheduler,
            _parse_physics(d.get("physics", {}), f"{path}.physics"),
            parse_initializer(d["light_rotation"], f"{path}.light_rotation", 1, 1)
            if "light_rotation" in d else None,
        )

    def _physics_of(self, backend: str | None) -> Mapping[str, Any]:
        """The ``physics`` block of ``backend`` (a name or alias), ``{}`` if none."""
        from backends import ALIASES

        return self.physics.get(ALIASES.get(backend, backend), {}) if backend is not None else {}

    def backend_options(self, backend: str) -> dict[str, Any]:
        """The constructor keywords of ``backend`` in ``physics`` (the world-level options,
        :data:`WORLD_PHYSICS`, are not among them)."""
        return {k: v for k, v in self._physics_of(backend).items() if k not in WORLD_PHYSICS}

    def wheel_acceleration(self, backend: str | None) -> float | None:
        """``physics.<backend>.wheel_acceleration`` (rad/s^2), None where not given."""
        return self._physics_of(backend).get("wheel_acceleration")

    @property
    def n_robots(self) -> int:
        """Number of robots."""
        return self.robots.num_instances

    @property
    def n_cubes(self) -> int:
        """Number of cubes over all cube groups."""
        return sum(c.num_instances for c in self.cubes)

    @property
    def n_lights(self) -> int:
        """Number of lights over all light groups."""
        return sum(g.num_instances for g in self.lights)

    def palette(self) -> tuple[str, ...]:
        """Every colour name used by objects or sensors, sorted; a colour's code is its index."""
        names = (
            {g.color for g in self.lights} | {c.color for c in self.cubes} | {g.color for g in self.grounds}
        )
        for p in self.robots.sensors.values():
            c = getattr(p, "color", None)
            if isinstance(c, str):
                names.add(c)
        return tuple(sorted(names))


#: ``physics`` options the world applies itself on that backend (not constructor keywords):
#: ``wheel_acceleration`` (rad/s^2) replaces the wheel actuator's ``max_acceleration`` there, e.g. a 2D
#: world given the 3D robots' spin-up (docs/world.md, "Wheel acceleration").
WORLD_PHYSICS = ("wheel_acceleration",)


def _parse_physics(d, path: str) -> dict[str, dict[str, Any]]:
    """The ``physics`` block: backend names (or aliases) to objects of that backend's constructor keywords
    with JSON scalar values, and the world-level :data:`WORLD_PHYSICS`; the keywords are checked against
    the constructor where the backend imports (their values when a world is built:
    :func:`swarm2d.world.make_configured_backend`)."""
    import inspect

    from backends import ALIASES, REGISTRY, UnknownBackendError, backend_class

    d = checks.obj(d, path)
    out: dict[str, dict[str, Any]] = {}
    for name, opts in d.items():
        key = ALIASES.get(name, name)
        if key not in REGISTRY:
            raise ConfigError(f"{path}.{name}", f"unknown backend; expected one of "
                              f"{', '.join(sorted(REGISTRY) + sorted(ALIASES))}")
        if key in out:
            raise ConfigError(f"{path}.{name}", f"{key} is given twice (as a name and as an alias)")
        opts = dict(checks.obj(opts, f"{path}.{name}"))
        try:
            params = inspect.signature(backend_class(key).__init__).parameters
        except UnknownBackendError:  # not installed here: its options are checked where it runs
            params = None
        for k, v in opts.items():
            if k in WORLD_PHYSICS:
                opts[k] = checks.num(v, f"{path}.{name}.{k}", lo=0.0, lo_open=True)
                continue
            if params is not None and (k not in params or k in ("self", "use_numba")):
                known = sorted({p for p in params if p not in ("self", "use_numba")} | set(WORLD_PHYSICS))
                hint = did_you_mean(k, known, fallback=False)
                raise ConfigError(f"{path}.{name}.{k}", f"not an option of {key}{hint}; its options: "
                                  f"{', '.join(known)}")
            if isinstance(v, (dict, list)) or v is None:
                raise ConfigError(f"{path}.{name}.{k}", f"expected a number, string or boolean, got {v!r}")
        out[key] = dict(opts)
    return out


__all__ = [
    "WorldConfig",
    "RobotGroup",
    "LightGroup",
    "CubeGroup",
    "GroundGroup",
    "SchedulerGroup",
    "Perturbation",
    "TASK_VALUE",
    "Clamp",
    "parse_perturbations",
    "parse_transmitter_overrides",
    "TRANSMITTER",
    "TransmitterOverride",
    "parse_actuator",
    "OBJECT_TYPES",
]
