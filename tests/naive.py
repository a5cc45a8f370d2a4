"""The naive per-sensor reference path of the fused sensor pass (as STUMPY keeps its naive versions here).

What the world computed before the fusion, one object per sensor: each sensor's ``request`` registers
its occlusion rays with the tick's :class:`RayTable`, which casts the whole tick's rays in **one**
backend ``cast_rays`` call when the first sensor asks for visibility; each ``read`` then reduces its
candidates with a small numba kernel (:mod:`tests.naive_kernels`; their numpy twins are the building
blocks of :func:`swarm2d.sensing.fused_ref.sense_worlds_ref`). The IR medium's
links are found at routing (:meth:`NaiveTick.route`). ``tests/sensing/test_fused.py`` requires the fused
pass to equal this path bit for bit, noise included: both draw the same standard normals in the same
(layout) order.

Use: ``tick = NaiveTick(world, view)``; ``obs = tick.sense()``; ``tick.route(messages, rng)``.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from backends.base import RayHits
from backends.rays import KIND_CUBE, KIND_ROBOT, KIND_WALL
from swarm2d.sensing import kind_of
from swarm2d.sensing.base import SectorParams
from swarm2d.sensing.ir import IRMedium
from swarm2d.sensing.tables import TARGET_LIGHT, task_reading
from swarm2d.sensing.view import WorldView
from tests.naive_kernels import (
    device_points,
    distance_targets,
    gather_rays,
    ground_reading,
    reduce_any,
    reduce_max,
    reduce_sum,
    scatter_visibility,
    sector_candidates,
    strongest_sender,
)

FloatArray = np.ndarray


# ---------------------------------------------------------------------------------------------------------
# one tick's ray table
# ---------------------------------------------------------------------------------------------------------
class RayTable:
    """One tick's occlusion queries, resolved in a single ``cast_rays`` call.

    A client (sensor or medium) registers ``need[i, j, k]``: "is target ``k`` visible from the IR device of
    sector ``j`` of robot ``i``?" with the devices ``(N, S, 2)``, target points ``(N, K, 2)`` and per-target
    codes (``backends.rays.KIND_*``, ``TARGET_LIGHT`` for a light, with the target's index in the
    backend). The first
    :meth:`visible` call gathers every pending request into one ray batch (:func:`gather_rays`),
    casts it, and scatters the hits back (:func:`scatter_visibility`).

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
            off = gather_rays(need, dev, ends, off, start, end, ignore)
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
            off = scatter_visibility(need, kind, index, off, codes, idx, vis)
            self._done[id(client)] = vis


# ---------------------------------------------------------------------------------------------------------
# the sensors
# ---------------------------------------------------------------------------------------------------------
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

    def request(self, tick) -> None:
        view = tick.view
        shape = self._shape_of(view)
        if shape != self._shape:
            self._setup(view)
            self._shape = shape
        self._fill(view)
        sector_candidates(view.poses, view.radius, self._ends, self._valid, self._height2, self._range,
                            self._pvec, self._value, self._cand)
        if self.sp.occlusion:
            tick.rays.request(self, tick.devices(self.sp.n_sectors), self._ends, self._cand, self._codes,
                              self._index)

    def _visible(self, tick) -> np.ndarray:
        return tick.rays.visible(self) if self.sp.occlusion else self._cand


class LightSensor(_SectorSensor):
    """Light sensor of one colour, thesis Eq. 3.5.

    ``phi_LS,j = clip(sum_l c_l (exp(-lambda_rho rho_rl - lambda_phi phi_rl,j^p) + eps), 0, 1)`` with
    ``rho_rl = sqrt(|x_l - x_r|^2 + h_l^2)`` (the light's height ``h_l`` above the floor included) and
    ``c_l`` = 1 for lights of the sensor's colour within both the sensor's and the light's range. Each
    light of the colour adds its own ``N(0, sigma^2)`` noise, i.e. ``sigma sqrt(L_c)`` in total.
    """

    def __init__(self, params):
        super().__init__(params.sector)
        self.params = params
        self.key = f"{params.color}_light_sensor"

    def _setup(self, view):
        self._sel = np.flatnonzero(view.light_colors == view.color_code(self.params.color))
        self._alloc(view.n_robots, self._sel.size)
        self._height2[:] = view.light_heights[self._sel] ** 2
        self._range[:] = np.minimum(view.light_ranges[self._sel], self.sp.range)[None, :]
        self._codes[:] = TARGET_LIGHT
        self._index[:] = self._sel
        self._noise_scale = math.sqrt(self._sel.size)

    def _fill(self, view):
        self._ends[:] = view.lights[self._sel][None]

    def read(self, tick, rng, out):
        view = tick.view
        vis = self._visible(tick)
        noise = _noise(rng, self.sp.noise_sigma, (view.n_robots, self.sp.n_sectors), self._noise_scale)
        reduce_sum(self._value, vis, noise, self.sp.clip, out)


class DistanceSensor(_SectorSensor):
    """Distance sensor ``distance_sensor3D``, thesis Eq. 3.3.

    ``phi_DS,j = max_o exp(-lambda_rho rho_ro - lambda_phi phi_ro,j^p) + eps`` over the other robots
    (centres), the free cubes (centres) and the walls (their point closest to the robot centre), counting
    a candidate only if the ray from sector ``j``'s IR device first hits that very object. 0 when nothing is
    sensed; clipped to [0, 1] (thesis; the original code did not clip).
    """

    key = "distance_sensor3D"

    def __init__(self, params, key: str = "distance_sensor3D"):
        super().__init__(params.sector)
        self.params = params
        self.key = key

    def _setup(self, view):
        n, m, w = view.n_robots, len(view.cubes), len(view.walls)
        self._alloc(n, n + m + w)
        self._codes[:] = np.concatenate([np.full(n, KIND_ROBOT), np.full(m, KIND_CUBE),
                                         np.full(w, KIND_WALL)])
        self._index[:] = np.concatenate([np.arange(n), np.arange(m), np.arange(w)])

    def _fill(self, view):
        distance_targets(view.poses, view.cubes, view.cube_free, view.walls, self._ends, self._valid)

    def read(self, tick, rng, out):
        view = tick.view
        vis = self._visible(tick)
        noise = _noise(rng, self.sp.noise_sigma, (view.n_robots, self.sp.n_sectors))
        reduce_max(self._value, vis, noise, self.sp.clip, out)


class ColorSensor(_SectorSensor):
    """Colour sensor (thesis 3.2.3): ``1`` in sector ``j`` if a free cube of the colour is within range
    and the half-aperture of the sector and visible from its device, else ``0``. Carried cubes are not
    seen. No noise (binary reading)."""

    key = "color_sensor"

    def __init__(self, params):
        super().__init__(params.sector())
        self.params = params

    def _setup(self, view):
        self._alloc(view.n_robots, len(view.cubes))
        self._codes[:] = KIND_CUBE
        self._match = view.cube_colors == view.color_code(self.params.color)

    def _fill(self, view):
        self._ends[:] = view.cubes[None, :, :2]
        self._valid[:] = (view.cube_free & self._match)[None, :]

    def read(self, tick, rng, out):
        reduce_any(self._visible(tick), out)


class GroundSensor:
    """Ground sensor, thesis Eq. 3.6: ``c_gs H(rho_gs - |x_gs - x_r|)``, 1 when the robot centre is inside
    (or on the border of) a ground area of the sensor's colour; every area when ``color`` is None."""

    key = "ground_sensor"
    width = 1

    def __init__(self, params):
        self.params = params

    def request(self, tick):
        return None

    def read(self, tick, rng, out):
        view = tick.view
        if self.params.color is None:
            match = np.ones(len(view.ground), dtype=np.bool_)
        else:
            match = view.ground_colors == view.color_code(self.params.color)
        ground_reading(view.poses, view.ground, np.ascontiguousarray(match), out[:, 0])


class _ScalarSensor:
    """A one-column sensor of the robots' own state, read from the view (no rays)."""

    width = 1

    def __init__(self, params=None):
        self.params = params

    def request(self, tick):
        return None


class ObjectGraspedSensor(_ScalarSensor):
    """1 while the robot carries a cube, else 0."""

    key = "object_grasped_sensor"

    def read(self, tick, rng, out):
        view = tick.view
        out[:, 0] = (view.carried >= 0).astype(np.float64)


class TaskSensor(_ScalarSensor):
    """Current task as ``task / (num_tasks - 1)`` (0 with a single task); the world's
    ``stimuli_inhibition`` perturbation replaces it (e.g. by -1) for uninformed robots."""

    key = "task_sensor"

    def read(self, tick, rng, out):
        view = tick.view
        out[:, 0] = task_reading(view.task, view.num_tasks)


class IRReceiverSensor:
    """The ``IR_receiver:msg`` stimulus: the hold buffer ``(N, S * M)`` (sector-major) plus noise."""

    key = "IR_receiver:msg"

    def __init__(self, params):
        self.params = params
        self.width = params.n_sectors * params.msg_length

    def request(self, tick):
        return None

    def read(self, tick, rng, out):
        view = tick.view
        out[...] = view.ir_heard.reshape(view.n_robots, -1)
        if rng is not None and self.params.noise_sigma > 0:
            out += rng.standard_normal(out.shape) * self.params.noise_sigma
        if self.params.clip:
            np.clip(out, 0.0, 1.0, out=out)


class MediumLinks:
    """The IR medium's links the naive way: candidates of every receiver sector (Eq. 3.3 strengths), their
    rays through the tick's table, the strongest visible sender per sector into ``medium.sender``."""

    def __init__(self, medium: IRMedium):
        self.medium = medium
        n = medium.send_range.size
        s = medium.params.n_sectors
        self._pvec = medium.sp.vector()
        self._value = np.zeros((n, s, n))
        self._cand = np.zeros((n, s, n), dtype=np.bool_)
        self._max_range = np.minimum(medium.params.range, medium.send_range)[None, :].repeat(n, axis=0)
        self._valid = ~np.eye(n, dtype=np.bool_) & (medium.send_range > 0)[None, :]
        self._codes = np.full(n, KIND_ROBOT, dtype=np.int64)
        self._index = np.arange(n, dtype=np.int64)
        self._ends = np.zeros((n, n, 2))
        self._height2 = np.zeros(n)

    def request(self, tick) -> None:
        view = tick.view
        self._ends[:] = view.poses[None, :, :2]
        sector_candidates(view.poses, view.radius, self._ends, self._valid, self._height2, self._max_range,
                          self._pvec, self._value, self._cand)
        if self.medium.sp.occlusion:
            tick.rays.request(self, tick.devices(self.medium.params.n_sectors), self._ends, self._cand,
                              self._codes, self._index)

    def links(self, tick) -> np.ndarray:
        """``(N, S)`` strongest visible sender per receiver sector (-1 for none)."""
        vis = tick.rays.visible(self) if self.medium.sp.occlusion else self._cand
        strongest_sender(self._value, vis, self.medium.sender)
        return self.medium.sender


#: naive sensor class of each kind (:attr:`swarm2d.sensing.base.SensorKind.name`).
NAIVE = {"light": LightSensor, "distance": DistanceSensor, "color": ColorSensor, "ground": GroundSensor,
         "object_grasped": ObjectGraspedSensor, "task": TaskSensor, "ir_receiver": IRReceiverSensor}


class NaiveTick:
    """Steps 2 and 5 of one tick of ``world`` at ``view``, sensor by sensor (module docstring)."""

    def __init__(self, world, view: WorldView):
        self.world = world
        self.view = view
        self.rays = RayTable(view.cast_rays)
        params = world.config.robots.sensors
        self.sensors = [(NAIVE[kind_of(key).name](params[key.split(":")[0]]), sl)
                        for key, _n, sl in world.layout]
        self.links = MediumLinks(world.medium) if world.medium is not None else None
        self._devices = {}

    def devices(self, n_sectors: int) -> FloatArray:
        """``(N, S, 2)`` IR device positions of an ``S``-sector sensor (Eq. 3.1 headings)."""
        if n_sectors not in self._devices:
            out = np.empty((self.view.n_robots, n_sectors, 2))
            device_points(self.view.poses, self.view.radius, n_sectors, out)
            self._devices[n_sectors] = out
        return self._devices[n_sectors]

    def sense(self) -> np.ndarray:
        """The observation matrix ``(N, I)``: every sensor's and the medium's requests, one ray batch, every
        sensor's read (noise from the world's sensor generator in layout order), the perturbations."""
        w = self.world
        for s, _sl in self.sensors:
            s.request(self)
        if self.links is not None:
            self.links.request(self)
        obs = np.empty((w.n, w.obs_size))
        rng = w.rngs.sensors if w.noise else None
        for s, sl in self.sensors:
            s.read(self, rng, obs[:, sl])
        for robots, cols, value in w._perturb:  # "task": the task sensor's reading
            obs[np.ix_(robots, cols)] = (task_reading(self.view.task, self.view.num_tasks)
                                         if value == "task" else value)
        return obs

    def route(self, messages: np.ndarray | None, rng: np.random.Generator | None) -> None:
        """Step 5: the links at this view, then the medium's delivery of ``messages``."""
        self.links.links(self)
        self.world.medium.deliver(messages, rng)
