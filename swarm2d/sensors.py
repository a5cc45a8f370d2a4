"""Robot sensors (thesis section 3.2): sectorized readings for all robots at once from a read-only view.

Every sensor is ``read(view, rng, out)`` filling an ``(N, k)`` block of the observation matrix. Directional
sensors have ``N_s`` sectors pointing at ``theta + j 2 pi / N_s`` (Eq. 3.1). Occlusion is decided by rays from
the sector's IR device (on the body perimeter) to the target, cast through the backend's ``cast_rays``;
all sensors (and the IR medium) first *request* their rays from the view's :class:`RayTable`, which casts
the whole tick's rays in one backend call when the first sensor asks for visibility.

The numeric work is in :mod:`swarm2d._kernels` (numba, with numpy twins). Constants are parameters with
the thesis values as defaults; :meth:`SectorParams.original` gives the original code's (docs/world.md).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from backends.base import RayHits
from swarm2d import _kernels as K

FloatArray = np.ndarray


# ---------------------------------------------------------------------------------------------------------
# the read-only view and its ray table
# ---------------------------------------------------------------------------------------------------------
class RayTable:
    """One tick's occlusion queries, resolved in a single ``cast_rays`` call.

    A client (sensor or medium) registers ``need[i, j, k]``: "is target ``k`` visible from the IR device of
    sector ``j`` of robot ``i``?" with the devices ``(N, S, 2)``, target points ``(N, K, 2)`` and per-target
    codes (:data:`swarm2d._kernels.TARGET_ROBOT` ... with the target's index in the backend). The first
    :meth:`visible` call gathers every pending request into one ray batch (:func:`_kernels.gather_rays`),
    casts it, and scatters the hits back (:func:`_kernels.scatter_visibility`).

    Args:
        cast_rays: the backend's ``cast_rays(start, end, ignore_robot) -> RayHits``.
    """

    def __init__(self, cast_rays: Callable[..., RayHits]):
        self._cast = cast_rays
        self._pending: list[tuple[object, tuple]] = []
        self._done: dict[int, np.ndarray] = {}
        self.calls = 0
        """Number of ``cast_rays`` calls made (one per tick in the world)."""
        self.rays = 0
        """Number of rays cast."""

    def request(self, client: object, devices: FloatArray, ends: FloatArray, need: np.ndarray,
                codes: np.ndarray, index: np.ndarray) -> None:
        """Register ``need`` ``(N, S, K)`` bool for ``client`` (its result replaces any earlier one)."""
        self._done.pop(id(client), None)
        self._pending.append((client, (devices, ends, need, codes, index)))

    def visible(self, client: object) -> np.ndarray:
        """``(N, S, K)`` bool visibility for ``client``'s request (resolving pending requests first)."""
        if self._pending:
            self.resolve()
        return self._done[id(client)]

    def resolve(self) -> None:
        """Cast all pending requests in one batch."""
        pending, self._pending = self._pending, []
        total = sum(int(np.count_nonzero(req[2])) for _, req in pending)
        start = np.empty((total, 2))
        end = np.empty((total, 2))
        ignore = np.empty(total, dtype=np.int64)
        off = 0
        for _, (dev, ends, need, _c, _i) in pending:
            off = K.gather_rays(need, dev, ends, off, start, end, ignore)
        if total:
            hits = self._cast(start, end, ignore)
            kind = np.asarray(hits.kind, dtype=np.int8)
            index = np.asarray(hits.index, dtype=np.int64)
            self.calls += 1
            self.rays += total
        else:
            kind = np.zeros(0, dtype=np.int8)
            index = np.zeros(0, dtype=np.int64)
        off = 0
        for client, (_d, _e, need, codes, idx) in pending:
            vis = np.empty(need.shape, dtype=np.bool_)
            off = K.scatter_visibility(need, kind, index, off, codes, idx, vis)
            self._done[id(client)] = vis


@dataclass(frozen=True, eq=False)
class WorldView:
    """Read-only snapshot of the world at one tick: what sensors, the medium and fitness may look at.

    All arrays are read-only copies. Colours are integer codes into ``palette``.

    Attributes:
        t: tick index (0 at the first tick after reset).
        poses: ``(N, 3)`` robot poses ``[x, y, theta]``.
        radius: robot body radius.
        carried: ``(N,)`` index of the cube each robot carries, -1 for none.
        cubes: ``(M, 3)`` cube poses (carried cubes at their carrier).
        cube_free: ``(M,)`` bool, the cube is on the floor (not carried).
        cube_colors: ``(M,)`` colour codes.
        cube_side: cube side length.
        lights: ``(L, 2)`` light positions (ground projection).
        light_heights: ``(L,)`` height above the floor.
        light_ranges: ``(L,)`` range of coverage.
        light_colors: ``(L,)`` colour codes.
        ground: ``(G, 3)`` ground areas ``[x, y, radius]``.
        ground_colors: ``(G,)`` colour codes.
        walls: ``(W, 4)`` wall segments ``[x0, y0, x1, y1]``.
        task: current task index (-1 without a scheduler).
        num_tasks: number of tasks of the scheduler (0 without one).
        ir_heard: ``(N, S, M)`` IR receiver hold buffer (messages routed at the previous tick).
        leds: ``(N,)`` LED state (0 off, c = colour c); never sensed by robots.
        palette: colour names by code.
        rays: the tick's :class:`RayTable` (a memo of occlusion queries; the only mutable part).
    """

    t: int
    poses: FloatArray
    radius: float
    carried: np.ndarray
    cubes: FloatArray
    cube_free: np.ndarray
    cube_colors: np.ndarray
    cube_side: float
    lights: FloatArray
    light_heights: FloatArray
    light_ranges: FloatArray
    light_colors: np.ndarray
    ground: FloatArray
    ground_colors: np.ndarray
    walls: FloatArray
    task: int
    num_tasks: int
    ir_heard: FloatArray
    leds: np.ndarray
    palette: tuple[str, ...]
    rays: RayTable
    _memo: dict = field(default_factory=dict, repr=False)

    @classmethod
    def _from_fields(cls, fields: dict) -> WorldView:
        """Construct from a dict of every field without the frozen dataclass's per-field ``__setattr__``
        (same object, several times cheaper; the world builds two views per tick). ``rays`` may be given
        as ``_cast`` (the backend's ``cast_rays``): the :class:`RayTable` is then made on first use."""
        view = object.__new__(cls)
        fields.setdefault("_memo", {})
        object.__setattr__(view, "__dict__", fields)
        return view

    def __getattr__(self, name):
        # only reached for a missing attribute: the lazily made RayTable of a view built with ``_cast``
        if name == "rays" and "_cast" in self.__dict__:
            table = self.__dict__["rays"] = RayTable(self.__dict__["_cast"])
            return table
        raise AttributeError(f"{type(self).__name__!r} object has no attribute {name!r}")

    @property
    def n_robots(self) -> int:
        """Number of robots ``N``."""
        return int(self.poses.shape[0])

    def color_code(self, name: str) -> int:
        """Code of colour ``name`` (-1 if no object of the world has it)."""
        return self.palette.index(name) if name in self.palette else -1

    def devices(self, n_sectors: int) -> FloatArray:
        """``(N, S, 2)`` IR device positions of an ``S``-sector sensor (cached per view)."""
        key = ("devices", n_sectors)
        if key not in self._memo:
            out = np.empty((self.n_robots, n_sectors, 2))
            K.device_points(self.poses, self.radius, n_sectors, out)
            self._memo[key] = out
        return self._memo[key]


def freeze(a, dtype=None) -> np.ndarray:
    """A read-only contiguous copy of ``a``."""
    out = np.array(a, dtype=dtype, copy=True, order="C")
    out.setflags(write=False)
    return out


# ---------------------------------------------------------------------------------------------------------
# parameters
# ---------------------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class SectorParams:
    """Constants of a sectorized exponential sensor (Eq. 3.3 / 3.5).

    Attributes:
        n_sectors: number of sectors ``N_s`` (Eq. 3.1).
        range: largest distance ``rho`` sensed (config units).
        lambda_rho: distance decay ``lambda^rho``.
        lambda_phi: misalignment decay ``lambda^phi``.
        phi_exponent: exponent ``p`` on the misalignment (thesis 2, original code 1).
        half_aperture: a target further than this from the sector's heading is not sensed (rad; ``pi``
            means no limit: the thesis; the original code used 67.5 deg for the distance sensor).
        noise_sigma: standard deviation of the additive Gaussian noise (0 disables noise).
        occlusion: targets count only if the ray from the sector's IR device reaches them first.
        self_occlusion: the robot's own body blocks targets behind the device's tangent plane.
        clip: clip the reading to [0, 1].
    """

    n_sectors: int = 4
    range: float = 3.0
    lambda_rho: float = 0.5
    lambda_phi: float = 1.5
    phi_exponent: float = 2.0
    half_aperture: float = math.pi
    noise_sigma: float = 0.1
    occlusion: bool = True
    self_occlusion: bool = True
    clip: bool = True

    def vector(self) -> np.ndarray:
        """The ``(6,)`` params vector of :func:`swarm2d._kernels.sector_candidates`."""
        return np.array([self.n_sectors, self.lambda_rho, self.lambda_phi, self.phi_exponent,
                         self.half_aperture, 1.0 if self.self_occlusion else 0.0])


#: thesis (default) and original-code constants per sensor kind; docs/world.md lists them.
DISTANCE_THESIS = SectorParams()
DISTANCE_ORIGINAL = SectorParams(lambda_rho=0.7, lambda_phi=1.0, phi_exponent=1.0,
                                 half_aperture=math.radians(67.5), noise_sigma=0.05, clip=False)
LIGHT_THESIS = SectorParams(range=20.0, lambda_rho=0.15, lambda_phi=0.75, phi_exponent=2.0,
                            half_aperture=math.pi, noise_sigma=0.1, occlusion=False, self_occlusion=False)
LIGHT_ORIGINAL = SectorParams(range=20.0, lambda_rho=0.1, lambda_phi=1.0, phi_exponent=1.0,
                              half_aperture=math.radians(135.0), noise_sigma=0.05, occlusion=True,
                              self_occlusion=True)


@dataclass(frozen=True)
class LightSensorParams:
    """Light sensor of one colour (Eq. 3.5); ``color`` from the config key ``<color>_light_sensor``."""

    color: str
    sector: SectorParams = LIGHT_THESIS


@dataclass(frozen=True)
class DistanceSensorParams:
    """Distance sensor ``distance_sensor3D`` (Eq. 3.3)."""

    sector: SectorParams = DISTANCE_THESIS


@dataclass(frozen=True)
class ColorSensorParams:
    """Colour sensor: binary per sector, a free cube of ``color`` within ``range`` and ``half_aperture``.

    ``half_aperture`` None means the sector's own area, ``pi / n_sectors`` (thesis: "within the sector
    area"); the original code used 67.5 deg.
    """

    color: str = "blue"
    n_sectors: int = 4
    range: float = 3.0
    half_aperture: float | None = None
    occlusion: bool = True
    self_occlusion: bool = True

    @property
    def aperture(self) -> float:
        """Effective half-aperture, rad."""
        return math.pi / self.n_sectors if self.half_aperture is None else self.half_aperture


@dataclass(frozen=True)
class GroundSensorParams:
    """Ground sensor (Eq. 3.6); ``color`` None senses every ground area (the original code)."""

    color: str | None = "grey"


@dataclass(frozen=True)
class ScalarSensorParams:
    """Parameterless sensors (``object_grasped_sensor``, ``task_sensor``)."""


# ---------------------------------------------------------------------------------------------------------
# sensors
# ---------------------------------------------------------------------------------------------------------
class Sensor(Protocol):
    """A sensor fills ``out`` ``(N, width)`` from a :class:`WorldView`."""

    key: str
    width: int

    def request(self, view: WorldView) -> None:
        """Register this tick's occlusion rays with ``view.rays`` (no-op for sensors without rays)."""

    def read(self, view: WorldView, rng: np.random.Generator | None, out: FloatArray) -> None:
        """Write the readings ``(N, width)`` into ``out``; ``rng`` None means no noise."""


def _noise(rng, sigma: float, shape, scale=None) -> np.ndarray:
    if rng is None or sigma <= 0.0:
        return np.zeros(shape)
    z = rng.standard_normal(shape) * sigma
    return z if scale is None else z * scale


class _SectorSensor:
    """Shared request/read plumbing of the exponential sector sensors.

    Subclasses define ``_setup(view)`` (static buffers, once per world shape) and ``_fill(view)`` (the
    per-tick target points into ``self._ends``); :meth:`request` then computes the Eq. 3.3-3.5 candidates
    and registers their rays.
    """

    key = ""
    width = 0

    def __init__(self, params: SectorParams):
        self.sp = params
        self.width = params.n_sectors
        self._pvec = params.vector()
        self._view: WorldView | None = None
        self._shape: tuple | None = None

    def _alloc(self, n: int, k: int) -> None:
        s = self.sp.n_sectors
        self._ends = np.zeros((n, k, 2))
        self._valid = np.ones((n, k), dtype=np.bool_)
        self._height2 = np.zeros(k)
        self._range = np.full((n, k), self.sp.range)
        self._codes = np.zeros(k, dtype=np.int64)
        self._index = np.arange(k, dtype=np.int64)
        self._value = np.zeros((n, s, k))
        self._cand = np.zeros((n, s, k), dtype=np.bool_)

    def _shape_of(self, view: WorldView) -> tuple:
        return (view.n_robots, len(view.cubes), len(view.lights), len(view.walls))

    def request(self, view: WorldView) -> None:
        shape = self._shape_of(view)
        if shape != self._shape:
            self._setup(view)
            self._shape = shape
        self._fill(view)
        K.sector_candidates(view.poses, view.radius, self._ends, self._valid, self._height2, self._range,
                            self._pvec, self._value, self._cand)
        if self.sp.occlusion:
            view.rays.request(self, view.devices(self.sp.n_sectors), self._ends, self._cand, self._codes,
                              self._index)
        self._view = view

    def _visible(self, view: WorldView) -> np.ndarray:
        if self._view is not view:
            self.request(view)
        return view.rays.visible(self) if self.sp.occlusion else self._cand


class LightSensor(_SectorSensor):
    """Light sensor of one colour, thesis Eq. 3.5.

    ``phi_LS,j = clip(sum_l c_l (exp(-lambda_rho rho_rl - lambda_phi phi_rl,j^p) + eps), 0, 1)`` with
    ``rho_rl = sqrt(|x_l - x_r|^2 + h_l^2)`` (the light's height ``h_l`` above the floor included) and
    ``c_l`` = 1 for lights of the sensor's colour within both the sensor's and the light's range. Each
    light of the colour adds its own ``N(0, sigma^2)`` noise, i.e. ``sigma sqrt(L_c)`` in total.
    """

    def __init__(self, params: LightSensorParams):
        super().__init__(params.sector)
        self.params = params
        self.key = f"{params.color}_light_sensor"

    def _setup(self, view):
        self._sel = np.flatnonzero(view.light_colors == view.color_code(self.params.color))
        self._alloc(view.n_robots, self._sel.size)
        self._height2[:] = view.light_heights[self._sel] ** 2
        self._range[:] = np.minimum(view.light_ranges[self._sel], self.sp.range)[None, :]
        self._codes[:] = K.TARGET_LIGHT
        self._index[:] = self._sel
        self._noise_scale = math.sqrt(self._sel.size)

    def _fill(self, view):
        self._ends[:] = view.lights[self._sel][None]

    def read(self, view, rng, out):
        vis = self._visible(view)
        noise = _noise(rng, self.sp.noise_sigma, (view.n_robots, self.sp.n_sectors), self._noise_scale)
        K.reduce_sum(self._value, vis, noise, self.sp.clip, out)


class DistanceSensor(_SectorSensor):
    """Distance sensor ``distance_sensor3D``, thesis Eq. 3.3.

    ``phi_DS,j = max_o exp(-lambda_rho rho_ro - lambda_phi phi_ro,j^p) + eps`` over the other robots
    (centres), the free cubes (centres) and the walls (their point closest to the robot centre), counting
    a candidate only if the ray from sector ``j``'s IR device first hits that very object. 0 when nothing is
    sensed; clipped to [0, 1] (thesis; the original code did not clip).
    """

    key = "distance_sensor3D"

    def __init__(self, params: DistanceSensorParams, key: str = "distance_sensor3D"):
        super().__init__(params.sector)
        self.params = params
        self.key = key

    def _setup(self, view):
        n, m, w = view.n_robots, len(view.cubes), len(view.walls)
        self._alloc(n, n + m + w)
        self._codes[:] = np.concatenate([np.full(n, K.TARGET_ROBOT), np.full(m, K.TARGET_CUBE),
                                         np.full(w, K.TARGET_WALL)])
        self._index[:] = np.concatenate([np.arange(n), np.arange(m), np.arange(w)])

    def _fill(self, view):
        K.distance_targets(view.poses, view.cubes, view.cube_free, view.walls, self._ends, self._valid)

    def read(self, view, rng, out):
        vis = self._visible(view)
        noise = _noise(rng, self.sp.noise_sigma, (view.n_robots, self.sp.n_sectors))
        K.reduce_max(self._value, vis, noise, self.sp.clip, out)


class ColorSensor(_SectorSensor):
    """Colour sensor (thesis 3.2.3): ``1`` in sector ``j`` if a free cube of the colour is within range
    and the half-aperture of the sector and visible from its device, else ``0``. Carried cubes are not
    seen. No noise (binary reading)."""

    key = "color_sensor"

    def __init__(self, params: ColorSensorParams):
        super().__init__(SectorParams(n_sectors=params.n_sectors, range=params.range, lambda_rho=0.0,
                                      lambda_phi=0.0, phi_exponent=1.0, half_aperture=params.aperture,
                                      noise_sigma=0.0, occlusion=params.occlusion,
                                      self_occlusion=params.self_occlusion, clip=True))
        self.params = params

    def _setup(self, view):
        self._alloc(view.n_robots, len(view.cubes))
        self._codes[:] = K.TARGET_CUBE
        self._match = view.cube_colors == view.color_code(self.params.color)

    def _fill(self, view):
        self._ends[:] = view.cubes[None, :, :2]
        self._valid[:] = (view.cube_free & self._match)[None, :]

    def read(self, view, rng, out):
        K.reduce_any(self._visible(view), out)


class GroundSensor:
    """Ground sensor, thesis Eq. 3.6: ``c_gs H(rho_gs - |x_gs - x_r|)``, 1 when the robot centre is inside
    (or on the border of) a ground area of the sensor's colour; every area when ``color`` is None."""

    key = "ground_sensor"
    width = 1

    def __init__(self, params: GroundSensorParams):
        self.params = params

    def request(self, view):
        return None

    def read(self, view, rng, out):
        if self.params.color is None:
            match = np.ones(len(view.ground), dtype=np.bool_)
        else:
            match = view.ground_colors == view.color_code(self.params.color)
        K.ground_reading(view.poses, view.ground, np.ascontiguousarray(match), out[:, 0])


class _ScalarSensor:
    """A one-column sensor of the robots' own state, read from the view (no rays)."""

    width = 1

    def __init__(self, params: ScalarSensorParams | None = None):
        self.params = params or ScalarSensorParams()

    def request(self, view):
        return None


class ObjectGraspedSensor(_ScalarSensor):
    """1 while the robot carries a cube, else 0."""

    key = "object_grasped_sensor"

    def read(self, view, rng, out):
        out[:, 0] = (view.carried >= 0).astype(np.float64)


class TaskSensor(_ScalarSensor):
    """Current task as ``task / (num_tasks - 1)`` (0 with a single task); the world's
    ``stimuli_inhibition`` perturbation replaces it (e.g. by -1) for uninformed robots."""

    key = "task_sensor"

    def read(self, view, rng, out):
        out[:, 0] = K.task_reading(view.task, view.num_tasks)


# ---------------------------------------------------------------------------------------------------------
# the fused pass: all sensors of a layout and the IR medium in one kernel
# ---------------------------------------------------------------------------------------------------------
class SensePlan:
    """The whole sensor pass of one world (layout + IR medium) compiled into the client tables of the
    fused kernel :func:`swarm2d._kernels.sense_worlds`.

    One :meth:`run` is: the tick's standard normals in one draw (layout order, exactly the per-sensor
    draws of the reference path), then one kernel for the candidates of every sector client (light,
    distance and colour sensors in layout order, then the IR medium), their rays, every observation
    column, the perturbations and the medium's strongest senders. The rays are cast inside the kernel
    against the backend's footprints (only the rays a reading needs), or, for a backend without
    footprints, all in **one** ``cast_rays`` call between two kernel calls. The per-sensor objects
    (:meth:`LightSensor.read`, ...) compute the same numbers one sensor at a time and are its reference
    (``tests/world/test_fused.py``).

    Args:
        entries: ``[(sensor, slice), ...]`` the layout's sensors and their ``obs`` columns.
        medium: the :class:`swarm2d.medium.IRMedium` or None.
        n: robots ``N``; m: cubes ``M``.
        light_colors, light_heights, light_ranges: ``(L,)`` static light data; cube_colors ``(M,)``;
        ground_colors ``(G,)``; n_walls: ``W``; palette: colour names by code.
        perturbations: ``[(robots, cols, value), ...]`` (``stimuli_inhibition``).
    """

    def __init__(self, entries, medium, n, m, light_colors, light_heights, light_ranges, cube_colors,
                 ground_colors, n_walls, palette, perturbations=()):
        code = {name: c for c, name in enumerate(palette)}
        ci, cf, ti, tf = [], [], [], []
        self.n = n
        vbase = 0
        noise = 0
        si = np.full(7, -1, dtype=np.int64)
        sf = np.zeros(1)
        gmatch = np.zeros(len(ground_colors), dtype=np.bool_)
        self._noise_plan = []

        def client(sp, targets, reduce, col, noise_off, scale):
            nonlocal vbase
            t0 = len(ti)
            for tcode, idx, valid, h2, rng_ in targets:
                ti.append((tcode, idx, 1 if valid else 0))
                tf.append((h2, rng_))
            k = len(ti) - t0
            ci.append((sp.n_sectors, t0, k, vbase, reduce, 1 if sp.occlusion else 0, col, noise_off,
                       1 if sp.clip else 0))
            cf.append((*sp.vector(), sp.noise_sigma, scale))
            vbase += n * sp.n_sectors * k

        for sensor, sl in entries:
            col = sl.start
            if isinstance(sensor, LightSensor):
                sp = sensor.sp
                want = code.get(sensor.params.color, -1)
                sel = [li for li, c in enumerate(light_colors) if c == want]
                off = -1
                if sp.noise_sigma > 0:
                    off, noise = noise, noise + n * sp.n_sectors
                client(sp, [(K.TARGET_LIGHT, li, True, float(light_heights[li]) ** 2,
                             min(float(light_ranges[li]), sp.range)) for li in sel],
                       K.REDUCE_SUM, col, off, math.sqrt(len(sel)))
            elif isinstance(sensor, DistanceSensor):
                sp = sensor.sp
                off = -1
                if sp.noise_sigma > 0:
                    off, noise = noise, noise + n * sp.n_sectors
                targets = ([(K.TARGET_ROBOT, k, True, 0.0, sp.range) for k in range(n)]
                           + [(K.TARGET_CUBE, k, True, 0.0, sp.range) for k in range(m)]
                           + [(K.TARGET_WALL, k, True, 0.0, sp.range) for k in range(n_walls)])
                client(sp, targets, K.REDUCE_MAX, col, off, 1.0)
            elif isinstance(sensor, ColorSensor):
                sp = sensor.sp
                want = code.get(sensor.params.color, -1)
                client(sp, [(K.TARGET_CUBE, k, cube_colors[k] == want, 0.0, sp.range) for k in range(m)],
                       K.REDUCE_ANY, col, -1, 1.0)
            elif isinstance(sensor, GroundSensor):
                si[K.SI_GROUND] = col
                if sensor.params.color is None:
                    gmatch[:] = True
                else:
                    gmatch[:] = np.asarray(ground_colors) == code.get(sensor.params.color, -1)
            elif isinstance(sensor, ObjectGraspedSensor):
                si[K.SI_GRASPED] = col
            elif isinstance(sensor, TaskSensor):
                si[K.SI_TASK] = col
            elif getattr(sensor, "key", "") == "IR_receiver:msg":
                si[K.SI_IR] = col
                si[K.SI_IR_W] = sensor.width
                si[K.SI_IR_CLIP] = 1 if sensor.params.clip else 0
                sf[K.SF_IR_SIGMA] = sensor.params.noise_sigma
                if sensor.params.noise_sigma > 0:
                    si[K.SI_IR_NOISE] = noise
                    noise += n * sensor.width
            else:  # pragma: no cover - every sensor kind of the config is handled above
                raise TypeError(f"no fused reading for sensor {sensor!r}")
        self.medium = medium
        if medium is not None:
            sp = medium.sp
            rmax = np.minimum(medium.params.range, medium.send_range)
            client(sp, [(K.TARGET_ROBOT, k, medium.send_range[k] > 0, 0.0, float(rmax[k]))
                        for k in range(n)], K.REDUCE_SENDER, -1, -1, 1.0)
            self._sender = medium.sender
        else:
            self._sender = np.zeros((n, 0), dtype=np.int64)
        self.ci = np.array(ci, dtype=np.int64).reshape(-1, 9)
        self.cf = np.array(cf, dtype=np.float64).reshape(-1, 8)
        self.ti = np.array(ti, dtype=np.int64).reshape(-1, 3)
        self.tf = np.array(tf, dtype=np.float64).reshape(-1, 2)
        self.si = si
        self.sf = sf
        self.ground_match = gmatch
        n_rays = int(sum(n * row[0] * row[2] for row in ci if row[5]))
        self.start = np.zeros((n_rays, 2))
        self.end = np.zeros((n_rays, 2))
        self.ignore = np.zeros(n_rays, dtype=np.int64)
        self.noise = np.zeros(noise)
        self._zeros = np.zeros(noise)
        rows, cols, vals = [], [], []
        for robots, pcols, value in perturbations:
            for r in np.asarray(robots).tolist():
                for c in np.asarray(pcols).tolist():
                    rows.append(r)
                    cols.append(c)
                    vals.append(value)
        self.pert_i = np.array([rows, cols], dtype=np.int64).T.reshape(-1, 2).copy()
        self.pert_f = np.array(vals, dtype=np.float64)
        self._no_kind = np.zeros(0, dtype=np.int8)
        self._no_index = np.zeros(0, dtype=np.int64)
        self._no_segments = np.zeros((0, 5))
        self._task = np.zeros(1, dtype=np.int64)
        self._rays = np.zeros(1, dtype=np.int64)
        self.rays = 0
        """Rays cast by the last :meth:`run`."""

    def run(self, view: WorldView, backend, rng: np.random.Generator | None, obs: FloatArray) -> None:
        """Fill ``obs`` ``(N, I)`` for ``view`` (and the medium's ``sender``); ``rng`` None: no noise.

        ``backend``: the world's backend; its rays are cast in the kernel on its
        :meth:`~backends.base.Backend.ray_footprints`, or with one call of its ``cast_rays`` when it has
        none (:meth:`run_arrays`).
        """
        if rng is not None and self.noise.size:
            rng.standard_normal(out=self.noise)
            noise = self.noise
        else:
            noise = self._zeros
        self.run_arrays(view.poses, view.cubes, view.cube_free, view.lights, view.walls, view.radius,
                        view.task, view.num_tasks, view.carried, view.ground, view.ir_heard, noise, backend,
                        obs, self._sender)

    def run_arrays(self, poses, cubes, cube_free, lights, walls, radius, task, num_tasks, carried, ground,
                   held, noise, backend, obs, sender) -> None:
        """:meth:`run` on plain arrays: one world's state, its tick's standard normals ``noise`` ``(Z,)``
        (zeros: no noise); writes ``obs`` ``(N, I)`` and ``sender`` ``(N, S)``.

        With the backend's footprints, one :func:`~swarm2d._kernels.sense_worlds` call casts the rays the
        readings need; without, ``SENSE_COLLECT`` writes every candidate's ray, the backend's
        ``cast_rays`` casts them in one call (none when no ray is needed), and ``SENSE_LOOKUP`` reads.
        """
        fp = getattr(backend, "ray_footprints", None)
        fp = fp() if fp is not None else None
        self._task[0] = task
        one = (poses[None], cubes[None], cube_free[None], lights[None], walls, radius, self.ci, self.cf,
               self.ti, self.tf)
        rest = (noise[None], carried[None], ground[None], self.ground_match, held[None], self.si, self.sf,
                self._task, num_tasks, self.pert_i, self.pert_f, obs[None], sender[None], self._rays)
        if fp is not None:
            ray_r, half, segments = fp
            K.sense_worlds(K.SENSE_CAST, *one, ray_r, half, segments, self.start, self.end, self.ignore,
                           self._no_kind, self._no_index, *rest)
            self.rays = int(self._rays[0])
            return
        no_fp = (0.0, 0.0, self._no_segments, self.start, self.end, self.ignore)
        K.sense_worlds(K.SENSE_COLLECT, *one, *no_fp, self._no_kind, self._no_index, *rest)
        r = self.rays = int(self._rays[0])
        kind, index = self._no_kind, self._no_index
        if r:
            hits = backend.cast_rays(self.start[:r], self.end[:r], self.ignore[:r])
            kind = np.asarray(hits.kind, dtype=np.int8)
            index = np.asarray(hits.index, dtype=np.int64)
        K.sense_worlds(K.SENSE_LOOKUP, *one, *no_fp, kind, index, *rest)

__all__ = ["WorldView", "RayTable", "SectorParams", "LightSensorParams", "DistanceSensorParams",
           "ColorSensorParams", "GroundSensorParams", "ScalarSensorParams", "Sensor", "SensePlan",
           "LightSensor", "DistanceSensor", "ColorSensor", "GroundSensor", "ObjectGraspedSensor",
           "TaskSensor", "freeze", "DISTANCE_THESIS", "DISTANCE_ORIGINAL", "LIGHT_THESIS", "LIGHT_ORIGINAL"]
