"""World objects and the thesis's ``"world"`` config block (Appendix A): parsing, groups, initializers.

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
``preset``, and explicit keys override both.

Initializers (``positions``, ``orientations``): ``fixed`` (``fixed_values``: one value per instance),
``fixed_random`` (``possible_values``: each episode picks ``num_instances`` distinct values),
``random_uniform`` (``low``, ``high``: scalars or per-dimension lists; ``size``). Tangible objects (robots,
cubes) never overlap, across groups too, and stay inside the walls: fixed ones are checked, random ones
are drawn by rejection sampling (:func:`place`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from swarm2d.actuators import COOLDOWN_MODES, GraspParams, LEDParams, TransmitterParams, WheelParams
from swarm2d.checks import PRESETS
from swarm2d.checks import boolean as _bool
from swarm2d.checks import choice as _choice
from swarm2d.checks import color as _color
from swarm2d.checks import keys as _keys
from swarm2d.checks import num as _num
from swarm2d.checks import obj as _obj
from swarm2d.checks import preset as _preset
from swarm2d.errors import ConfigError, did_you_mean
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
INITIALIZERS = ("fixed", "fixed_random", "random_uniform")
ACTUATOR_KEYS = ("joint_velocity_actuator", "grasp_actuator", "led_actuator", "wireless_transmitter")


# ---------------------------------------------------------------------------------------------------------
# actuators (sensors: swarm2d.sensing.parse_sensor)
# ---------------------------------------------------------------------------------------------------------
def parse_actuator(key: str, d, path: str, preset: str):
    """Parse one entry of a robot group's ``actuators`` block into its params dataclass."""
    d = _obj(d, path)
    if key == "joint_velocity_actuator":
        _keys(d, path, ("joint_ids", "max_velocity"))
        kw = {}
        if "joint_ids" in d:
            ids = d["joint_ids"]
            if not isinstance(ids, list) or sorted(ids) != [0, 1] or any(isinstance(i, bool) for i in ids):
                raise ConfigError(f"{path}.joint_ids", f"expected a permutation of [0, 1], got {ids!r}")
            kw["joint_ids"] = tuple(int(i) for i in ids)
        if "max_velocity" in d:
            kw["max_velocity"] = _num(d["max_velocity"], f"{path}.max_velocity", lo=0.0, lo_open=True)
        return WheelParams(**kw)
    if key == "grasp_actuator":
        _keys(d, path, ("reach", "drop_distance", "cooldown", "cooldown_mode", "preset"))
        original = _preset(d, path, preset) == "original"
        kw = {"cooldown_mode": "attempts"} if original else {}
        for k in ("reach", "drop_distance"):
            if k in d:
                kw[k] = _num(d[k], f"{path}.{k}", lo=0.0, lo_open=True)
        if "cooldown" in d:
            kw["cooldown"] = _num(d["cooldown"], f"{path}.cooldown", lo=0, integer=True)
        if "cooldown_mode" in d:
            kw["cooldown_mode"] = _choice(d["cooldown_mode"], f"{path}.cooldown_mode", COOLDOWN_MODES)
        return GraspParams(**kw)
    if key == "led_actuator":
        _keys(d, path, ("num_colors",))
        kw = {}
        if "num_colors" in d:
            kw["num_colors"] = _num(d["num_colors"], f"{path}.num_colors", lo=1, integer=True)
        return LEDParams(**kw)
    if key == "wireless_transmitter":
        _keys(d, path, ("quantize", "range", "msg_length", "levels", "temperature"))
        kw = {}
        if "quantize" in d:
            kw["quantize"] = _bool(d["quantize"], f"{path}.quantize")
        if "range" in d:
            kw["range"] = _num(d["range"], f"{path}.range", lo=0.0, lo_open=True)
        if "msg_length" in d:
            kw["msg_length"] = _num(d["msg_length"], f"{path}.msg_length", lo=1, integer=True)
        if "levels" in d:
            kw["levels"] = _num(d["levels"], f"{path}.levels", lo=2, integer=True)
        if "temperature" in d:
            kw["temperature"] = _num(d["temperature"], f"{path}.temperature", lo=0.0, lo_open=True)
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
# initializers
# ---------------------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Initializer:
    """A ``positions`` or ``orientations`` initializer.

    Attributes:
        name: ``fixed``, ``fixed_random`` or ``random_uniform``.
        values: ``(n, dims)`` values of ``fixed`` (one per instance) or ``fixed_random`` (the choices).
        low, high: ``(dims,)`` bounds of ``random_uniform``.
        dims: 2 for positions, 1 for orientations.
    """

    name: str
    values: tuple[tuple[float, ...], ...] = ()
    low: tuple[float, ...] = ()
    high: tuple[float, ...] = ()
    dims: int = 2

    def draw(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """Values ``(n, dims)`` (``random_uniform``: one draw per instance, no overlap check)."""
        if self.name == "fixed":
            return np.array(self.values, dtype=np.float64).reshape(n, self.dims)
        if self.name == "fixed_random":
            pick = rng.choice(len(self.values), size=n, replace=False)
            return np.array(self.values, dtype=np.float64)[pick].reshape(n, self.dims)
        return rng.uniform(self.low, self.high, size=(n, self.dims))


def parse_initializer(d, path: str, n: int, dims: int) -> Initializer:
    """Parse ``{"name": ..., "params": {...}}`` for ``n`` instances of ``dims``-vectors."""
    d = _obj(d, path)
    _keys(d, path, ("name", "params"), required=("name",))
    name = _choice(d["name"], f"{path}.name", INITIALIZERS)
    p = _obj(d.get("params", {}), f"{path}.params")
    pp = f"{path}.params"

    def vectors(v, vpath):
        if not isinstance(v, list) or not v:
            raise ConfigError(vpath, f"expected a non-empty list of values, got {v!r}")
        out = []
        for i, item in enumerate(v):
            item = [item] if (dims == 1 and not isinstance(item, list)) else item
            if not isinstance(item, list) or len(item) != dims:
                raise ConfigError(f"{vpath}[{i}]", f"expected {dims} number(s), got {item!r}")
            out.append(tuple(_num(x, f"{vpath}[{i}]") for x in item))
        return tuple(out)

    if name == "fixed":
        _keys(p, pp, ("fixed_values",), required=("fixed_values",))
        values = vectors(p["fixed_values"], f"{pp}.fixed_values")
        if len(values) != n:
            raise ConfigError(
                f"{pp}.fixed_values", f"expected {n} value(s) (num_instances), got {len(values)}"
            )
        return Initializer(name, values=values, dims=dims)
    if name == "fixed_random":
        _keys(p, pp, ("possible_values",), required=("possible_values",))
        values = vectors(p["possible_values"], f"{pp}.possible_values")
        if len(values) < n:
            raise ConfigError(
                f"{pp}.possible_values", f"expected at least {n} value(s) (num_instances), got {len(values)}"
            )
        return Initializer(name, values=values, dims=dims)
    _keys(p, pp, ("low", "high", "size"), required=("low", "high"))
    if "size" in p:
        size = _num(p["size"], f"{pp}.size", lo=1, integer=True)
        if size != dims:
            raise ConfigError(f"{pp}.size", f"expected {dims} for this initializer, got {size}")

    def bound(key):
        v = p[key]
        vals = v if isinstance(v, list) else [v] * dims
        if len(vals) != dims:
            raise ConfigError(f"{pp}.{key}", f"expected a number or {dims} numbers, got {v!r}")
        return tuple(_num(x, f"{pp}.{key}") for x in vals)

    low, high = bound("low"), bound("high")
    for k in range(dims):
        if high[k] < low[k]:
            raise ConfigError(f"{pp}.high", f"high {high} is below low {low}")
    return Initializer(name, low=low, high=high, dims=dims)


# ---------------------------------------------------------------------------------------------------------
# groups
# ---------------------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Perturbation:
    """``stimuli_inhibition``: the listed stimuli of the listed robots read ``replace_value``."""

    affected_robots: tuple[int, ...]
    stimuli: tuple[str, ...]
    replace_value: float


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
    controller = _choice(
        d.get("controller", "neural_controller"), f"{path}.controller", ("neural_controller",)
    )
    sensors = {
        k: parse_sensor(k, v, f"{path}.sensors.{k}", preset)
        for k, v in _obj(d.get("sensors", {}), f"{path}.sensors").items()
    }
    actuators = {
        k: parse_actuator(k, v, f"{path}.actuators.{k}", preset)
        for k, v in _obj(d.get("actuators", {}), f"{path}.actuators").items()
    }
    if "IR_receiver" in sensors and "wireless_transmitter" in actuators:
        rx, tx = sensors["IR_receiver"].msg_length, actuators["wireless_transmitter"].msg_length
        if rx != tx:
            raise ConfigError(
                f"{path}.sensors.IR_receiver.msg_length",
                f"{rx} differs from wireless_transmitter.msg_length {tx}",
            )
    init = _obj(d.get("initializers", {}), f"{path}.initializers")
    _keys(init, f"{path}.initializers", ("positions", "orientations"), required=("positions",))
    positions = parse_initializer(init["positions"], f"{path}.initializers.positions", n, 2)
    orientations = RobotGroup.__dataclass_fields__["orientations"].default
    if "orientations" in init:
        orientations = parse_initializer(init["orientations"], f"{path}.initializers.orientations", n, 1)
    perts = []
    pd = _obj(d.get("perturbations", {}), f"{path}.perturbations")
    _keys(pd, f"{path}.perturbations", ("stimuli_inhibition",))
    if "stimuli_inhibition" in pd:
        pp = f"{path}.perturbations.stimuli_inhibition"
        si = _obj(pd["stimuli_inhibition"], pp)
        _keys(
            si,
            pp,
            ("affected_robots", "stimuli", "replace_value"),
            required=("affected_robots", "stimuli", "replace_value"),
        )
        robots = si["affected_robots"]
        if not isinstance(robots, list):
            raise ConfigError(f"{pp}.affected_robots", f"expected a list of robot indices, got {robots!r}")
        idx = tuple(
            _num(r, f"{pp}.affected_robots[{i}]", lo=0, hi=n - 1, integer=True) for i, r in enumerate(robots)
        )
        stim = si["stimuli"]
        stim = [stim] if isinstance(stim, str) else stim
        if not isinstance(stim, list) or not all(isinstance(s, str) for s in stim):
            raise ConfigError(
                f"{pp}.stimuli", f"expected a sensor name or a list of them, got {si['stimuli']!r}"
            )
        for s in stim:
            base = s.split(":")[0]
            if base not in sensors:
                raise ConfigError(
                    f"{pp}.stimuli", f"{s!r} is not a sensor of {name}" + did_you_mean(s, sensors)
                )
        perts.append(Perturbation(idx, tuple(stim), _num(si["replace_value"], f"{pp}.replace_value")))
    params = dict(_obj(d.get("params", {}), f"{path}.params"))
    _keys(params, f"{path}.params", ("trainable",))
    return RobotGroup(name, n, controller, sensors, actuators, positions, orientations, tuple(perts), params)


def _parse_orbit(d, path, preset) -> OrbitParams:
    d = _obj(d, path)
    _keys(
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
    kw = dict(ORBIT_ORIGINAL) if _preset(d, path, preset) == "original" else {}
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
            kw[k] = _num(d[k], f"{path}.{k}", lo=0.0)
    if "radius_mode" in d:
        kw["radius_mode"] = _choice(d["radius_mode"], f"{path}.radius_mode", RADIUS_MODES)
    if "start" in d:
        kw["start"] = _choice(d["start"], f"{path}.start", START_MODES)
    if "centre" in d:
        c = d["centre"]
        if not isinstance(c, list) or len(c) != 2:
            raise ConfigError(f"{path}.centre", f"expected [x, y], got {c!r}")
        kw["centre_xy"] = (_num(c[0], f"{path}.centre[0]"), _num(c[1], f"{path}.centre[1]"))
    return OrbitParams(**kw)


def _parse_group(name, d, path, preset):
    d = _obj(d, path)
    _keys(d, path, _GROUP_KEYS, required=("type",))
    kind = _choice(d["type"], f"{path}.type", OBJECT_TYPES)
    n = _num(d.get("num_instances", 1), f"{path}.num_instances", lo=1, integer=True)
    allowed = {
        "robot": _GROUP_KEYS,
        "light_source": ("type", "num_instances", "controller", "initializers", "params"),
        "cube": ("type", "num_instances", "initializers", "params"),
        "ground_area": ("type", "num_instances", "initializers", "params"),
        "task_scheduler": ("type", "num_instances", "params"),
    }[kind]
    _keys(d, path, allowed)
    if kind == "robot":
        return _parse_robot(name, d, path, n, preset)
    params = _obj(d.get("params", {}), f"{path}.params")
    pp = f"{path}.params"
    if kind == "task_scheduler":
        if n != 1:
            raise ConfigError(f"{path}.num_instances", f"a task scheduler has exactly 1 instance, got {n}")
        _keys(
            params,
            pp,
            ("num_tasks", "num_slots", "total_timesteps", "slot_mode", "repeat", "preset"),
            required=("num_tasks", "num_slots", "total_timesteps"),
        )
        kw = {"slot_mode": "original"} if _preset(params, pp, preset) == "original" else {}
        for k in ("num_tasks", "num_slots", "total_timesteps"):
            kw[k] = _num(params[k], f"{pp}.{k}", lo=1, integer=True)
        if "slot_mode" in params:
            kw["slot_mode"] = _choice(params["slot_mode"], f"{pp}.slot_mode", SLOT_MODES)
        if "repeat" in params:
            kw["repeat"] = _choice(params["repeat"], f"{pp}.repeat", REPEAT_MODES)
        return SchedulerGroup(name, SchedulerParams(**kw))
    init = _obj(d.get("initializers", {}), f"{path}.initializers")
    ip = f"{path}.initializers"
    if kind == "light_source":
        _keys(init, ip, ("positions",), required=("positions",))
        _keys(params, pp, ("range", "color", "height", "orbit"), required=("color",))
        controller = d.get("controller")
        if controller is not None:
            _choice(controller, f"{path}.controller", ("light_orbit_controller",))
        elif "orbit" in params:
            raise ConfigError(f"{pp}.orbit", 'needs "controller": "light_orbit_controller"')
        orbit = _parse_orbit(params.get("orbit", {}), f"{pp}.orbit", preset) if controller else None
        return LightGroup(
            name,
            n,
            _color(params["color"], f"{pp}.color"),
            _num(params.get("range", 20.0), f"{pp}.range", lo=0.0, lo_open=True),
            _num(params.get("height", 0.8), f"{pp}.height", lo=0.0),
            parse_initializer(init["positions"], f"{ip}.positions", n, 2),
            orbit,
        )
    if kind == "cube":
        _keys(init, ip, ("positions", "orientations"), required=("positions",))
        _keys(params, pp, ("mass", "side_len", "color"))
        orient = (
            parse_initializer(init["orientations"], f"{ip}.orientations", n, 1)
            if "orientations" in init
            else Initializer("fixed", values=((0.0,),) * n, dims=1)
        )
        return CubeGroup(
            name,
            n,
            _color(params.get("color", "blue"), f"{pp}.color"),
            _num(params.get("side_len", 0.2), f"{pp}.side_len", lo=0.0, lo_open=True),
            _num(params.get("mass", 0.1), f"{pp}.mass", lo=0.0, lo_open=True),
            parse_initializer(init["positions"], f"{ip}.positions", n, 2),
            orient,
        )
    _keys(init, ip, ("positions",), required=("positions",))
    _keys(params, pp, ("radius", "color"), required=("radius",))
    return GroundGroup(
        name,
        n,
        _color(params.get("color", "grey"), f"{pp}.color"),
        _num(params["radius"], f"{pp}.radius", lo=0.0, lo_open=True),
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

    @classmethod
    def from_dict(cls, d, path: str = "world") -> WorldConfig:
        """Parse the thesis ``world`` block (Appendix A); strict about unknown keys and bad values."""
        d = _obj(d, path)
        _keys(
            d, path, ("engine", "world_delay", "height", "width", "objects", "preset"), required=("objects",)
        )
        preset = _preset(d, path, "thesis")
        engine = d.get("engine", "2D")
        if not isinstance(engine, str):
            raise ConfigError(f"{path}.engine", f"expected a backend name, got {engine!r}")
        delay = _num(d.get("world_delay", 0.0), f"{path}.world_delay", lo=0.0)
        width = _num(d.get("width", 10.0), f"{path}.width", lo=0.0, lo_open=True)
        height = _num(d.get("height", 10.0), f"{path}.height", lo=0.0, lo_open=True)
        objects = _obj(d["objects"], f"{path}.objects")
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
        )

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


# ---------------------------------------------------------------------------------------------------------
# placement
# ---------------------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Placement:
    """Initial state of one episode: robot poses ``(N, 3)``, cube poses ``(M, 3)``, light positions
    ``(L, 2)``, ground areas ``(G, 3)`` ``[x, y, radius]``."""

    robots: np.ndarray
    cubes: np.ndarray
    lights: np.ndarray
    ground: np.ndarray


def place(
    config: WorldConfig,
    robot_radius: float,
    rng: np.random.Generator,
    max_tries: int = 10_000,
    margin: float = 0.0,
) -> Placement:
    """Draw an episode's initial layout.

    Order (so the rng stream is fixed by the config): (1) positions of ``fixed``/``fixed_random`` groups
    in config order; (2) ``random_uniform`` positions of tangible objects (robots, then cubes, each
    instance in turn) by rejection sampling: a draw is rejected if its disc (robots: ``robot_radius``;
    cubes: the half-diagonal ``side / sqrt 2``) plus ``margin`` overlaps an already placed tangible object
    or crosses a wall; (3) random positions of intangible objects; (4) orientations (robots, then cubes).

    Raises:
        ConfigError: a fixed layout overlaps or leaves the arena, or ``max_tries`` draws were rejected.
    """
    hx, hy = 0.5 * config.width, 0.5 * config.height
    base = "world.objects"
    tangible: list[tuple[str, int, float, Initializer]] = [
        (config.robots.name, config.robots.num_instances, robot_radius, config.robots.positions)
    ]
    tangible += [(c.name, c.num_instances, c.side_len / math.sqrt(2.0), c.positions) for c in config.cubes]
    placed_xy: list[np.ndarray] = []
    placed_r: list[float] = []
    pos: dict[str, np.ndarray] = {}

    def fits(xy, r):
        if abs(xy[0]) > hx - r or abs(xy[1]) > hy - r:
            return False
        for q, rq in zip(placed_xy, placed_r, strict=True):
            if (xy[0] - q[0]) ** 2 + (xy[1] - q[1]) ** 2 < (r + rq + margin) ** 2:
                return False
        return True

    intangible = [(g.name, g.num_instances, g.positions) for g in config.lights]
    intangible += [(g.name, g.num_instances, g.positions) for g in config.grounds]
    for name, n, _r, init in tangible:
        if init.name != "random_uniform":
            pos[name] = init.draw(n, rng)
    for name, n, init in intangible:
        if init.name != "random_uniform":
            pos[name] = init.draw(n, rng)
    for name, _n, r, init in tangible:
        if init.name != "random_uniform":
            for k, xy in enumerate(pos[name]):
                if not fits(xy, r):
                    raise ConfigError(
                        f"{base}.{name}.initializers.positions",
                        f"instance {k} at {tuple(float(v) for v in xy)} overlaps another object or a wall",
                    )
                placed_xy.append(xy)
                placed_r.append(r)
    for name, n, r, init in tangible:
        if init.name != "random_uniform":
            continue
        out = np.empty((n, 2))
        for k in range(n):
            for _ in range(max_tries):
                xy = rng.uniform(init.low, init.high)
                if fits(xy, r):
                    break
            else:
                raise ConfigError(
                    f"{base}.{name}.initializers.positions",
                    f"could not place instance {k} without overlap after {max_tries} draws in "
                    f"[{init.low}, {init.high}]; enlarge the area or reduce num_instances",
                )
            out[k] = xy
            placed_xy.append(xy)
            placed_r.append(r)
        pos[name] = out
    for name, n, init in intangible:
        if init.name == "random_uniform":
            pos[name] = init.draw(n, rng)
    robot_th = config.robots.orientations.draw(config.n_robots, rng)[:, 0]
    robots = np.column_stack([pos[config.robots.name], _wrap(robot_th)])
    cube_rows = []
    for c in config.cubes:
        th = c.orientations.draw(c.num_instances, rng)[:, 0]
        cube_rows.append(np.column_stack([pos[c.name], _wrap(th)]))
    cubes = np.vstack(cube_rows) if cube_rows else np.zeros((0, 3))
    lights = np.vstack([pos[g.name] for g in config.lights]) if config.lights else np.zeros((0, 2))
    ground = (
        np.vstack(
            [np.column_stack([pos[g.name], np.full(g.num_instances, g.radius)]) for g in config.grounds]
        )
        if config.grounds
        else np.zeros((0, 3))
    )
    return Placement(robots, cubes, lights, ground)


def _wrap(theta: np.ndarray) -> np.ndarray:
    wrapped = np.mod(theta + np.pi, 2.0 * np.pi) - np.pi
    return np.where(wrapped <= -np.pi, wrapped + 2.0 * np.pi, wrapped)


__all__ = [
    "WorldConfig",
    "RobotGroup",
    "LightGroup",
    "CubeGroup",
    "GroundGroup",
    "SchedulerGroup",
    "Initializer",
    "Perturbation",
    "Placement",
    "place",
    "parse_sensor",
    "parse_actuator",
    "parse_initializer",
    "PRESETS",
    "OBJECT_TYPES",
]
