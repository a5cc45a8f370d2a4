"""One numba2d world behind the Backend contract (:class:`Numba2DBackend`, registry name ``numba2d``), and
``B`` of them bound to shared ``(B, ...)`` arrays (:class:`Numba2DWorlds`) so that
:class:`swarm2d.batch.WorldBatch` steps all with one :func:`backends.numba2d.step.step_worlds` call."""

from __future__ import annotations

import numpy as np

from backends import rays
from backends.base import Backend, FloatArray, IntArray, RayHits, RobotSpec, as_poses, check_index, wrap_angle
from backends.geometry import ray_shapes
from backends.numba2d.params import make_params
from backends.numba2d.step import grasp_world, release_world, step_worlds, sync_carried
from backends.numba2d.twin import step_worlds_ref


class Numba2DBackend(Backend):
    """One numba2d world implementing :class:`backends.base.Backend` (module docstring: the model).

    Args:
        dt: physics step, s.
        wall_radius: half-thickness of the wall capsules (config units), as pymunk2d's.
        cube_friction: floor friction coefficient ``mu`` of cubes (pymunk2d's ``cube_friction``).
        gravity: floor-normal gravity, units/s^2, for the friction limits only.
        substeps: sub-steps per :meth:`step`.
        iterations: most projection sweeps per sub-step (the sweeps stop when one moves nothing).
        margin: broad-phase growth of the bounding boxes, units.
        contact_friction: Coulomb friction between touching shapes (pymunk2d's ``contact_friction``).
        collision_bias: fraction of an overlap found at a sub-step's start left uncorrected after 1 s (as
            pymunk2d's; that correction is position, never velocity).
        collision_slop: overlap left uncorrected, units (pymunk2d's ``collision_slop``).
        robot_hold: in ``[0, 1)``, motors that hold against a push (pybullet3d's, not pymunk2d's): a robot
            not driving into a robot-robot contact takes ``(1 - robot_hold) / (2 - robot_hold)`` of its
            correction (0: half; docs/numba2d.md, "Motors that hold").
        use_numba: False steps with the numpy twin :func:`step_worlds_ref` (tests).
    """

    capabilities = frozenset({"set_poses", "step_with", "ray_footprints", "join_batch"})
    """:attr:`backends.base.Backend.capabilities`."""

    name = "numba2d"

    def __init__(self, dt: float = 0.02, *, wall_radius: float = 0.05, cube_friction: float = 0.5,
                 gravity: float = 9.81, substeps: int = 1, iterations: int = 4, margin: float = 0.02,
                 contact_friction: float = 0.2, collision_bias: float = 1e-30, collision_slop: float = 1e-3,
                 robot_hold: float = 0.0, use_numba: bool = True):
        if not dt > 0:
            raise ValueError(f"dt must be > 0, got {dt!r}")
        if int(substeps) < 1 or int(substeps) != substeps:
            raise ValueError(f"substeps must be a whole number >= 1, got {substeps!r}")
        if int(iterations) < 1 or int(iterations) != iterations:
            raise ValueError(f"iterations must be a whole number >= 1, got {iterations!r}")
        if not wall_radius >= 0:
            raise ValueError(f"wall_radius must be >= 0, got {wall_radius!r}")
        if not (cube_friction >= 0 and gravity >= 0 and margin >= 0 and contact_friction >= 0):
            raise ValueError("cube_friction, gravity, margin and contact_friction must be >= 0")
        if not (0 <= collision_bias <= 1 and collision_slop >= 0):
            raise ValueError("collision_bias must be in [0, 1] and collision_slop >= 0, got "
                             f"{collision_bias!r}, {collision_slop!r}")
        if not 0 <= robot_hold < 1:
            raise ValueError(f"robot_hold must be in [0, 1), got {robot_hold!r}")
        self.dt = float(dt)
        self.wall_radius = float(wall_radius)
        self.spec = RobotSpec()
        self._settings = dict(cube_friction=float(cube_friction), gravity=float(gravity),
                              substeps=int(substeps), iterations=int(iterations), margin=float(margin),
                              contact_friction=float(contact_friction), collision_bias=float(collision_bias),
                              collision_slop=float(collision_slop), robot_hold=float(robot_hold))
        self._cube_side = 0.2
        self._cube_mass = 0.1
        self._has_cubes = False
        self._step = step_worlds if use_numba else step_worlds_ref
        self._b = 0                                          # this world's row in the (B, ...) arrays
        self._robots = np.zeros((1, 0, 3))
        self._cubes = np.zeros((1, 0, 3))
        self._vel = np.zeros((1, 0, 3))
        self._carried = np.zeros((1, 0), dtype=np.int64)
        self._holder = np.zeros((1, 0), dtype=np.int64)
        self._wheels = np.zeros((1, 0, 2))
        self._walls = np.zeros((0, 5))
        self._joined = False
        self._params = self._make_params()
        self._circles = np.zeros((0, 3))
        self._boxes = np.zeros((0, 4))
        self._active = np.zeros(0, dtype=np.bool_)

    def _make_params(self) -> FloatArray:
        return make_params(self.dt, self.spec, self._cube_side, self._cube_mass, **self._settings)

    @property
    def params(self) -> FloatArray:
        """The ``(NUM_PARAMS,)`` parameters :func:`step_worlds` gets (a copy)."""
        return self._params.copy()

    # -- building -------------------------------------------------------------------------------
    def _growing(self) -> None:
        if self._joined:
            raise RuntimeError("bodies cannot be added to a numba2d world bound into a batch")

    def add_robots(self, spec: RobotSpec, poses: FloatArray) -> None:
        self._growing()
        poses = as_poses(poses).copy()
        poses[:, 2] = wrap_angle(poses[:, 2])
        self.spec = spec
        self._robots = np.concatenate([self._robots, poses[None]], axis=1)
        self._wheels = np.zeros((1, self._robots.shape[1], 2))
        self._carried = np.concatenate([self._carried, np.full((1, len(poses)), -1, dtype=np.int64)], axis=1)
        self._params = self._make_params()

    def add_cubes(self, side: float, mass: float, poses: FloatArray) -> None:
        self._growing()
        poses = as_poses(poses).copy()
        if self._has_cubes and (float(side) != self._cube_side or float(mass) != self._cube_mass):
            raise ValueError(f"numba2d: all cubes of a world share one side and mass; got side {side}, "
                             f"mass {mass} after side {self._cube_side}, mass {self._cube_mass}")
        if not (side > 0 and mass > 0):
            raise ValueError(f"cube side and mass must be > 0, got {side!r}, {mass!r}")
        self._has_cubes = True
        self._cube_side = float(side)
        self._cube_mass = float(mass)
        poses[:, 2] = wrap_angle(poses[:, 2])
        self._cubes = np.concatenate([self._cubes, poses[None]], axis=1)
        self._vel = np.zeros((1, self._cubes.shape[1], 3))
        self._holder = np.concatenate([self._holder, np.full((1, len(poses)), -1, dtype=np.int64)], axis=1)
        self._params = self._make_params()

    def add_walls(self, segments: FloatArray) -> None:
        self._growing()
        seg = np.asarray(segments, dtype=np.float64).reshape(-1, 4)
        caps = np.column_stack([seg, np.full(len(seg), self.wall_radius)])
        self._walls = np.ascontiguousarray(np.vstack([self._walls, caps]))

    # -- state ----------------------------------------------------------------------------------
    def _rows(self):
        """This world's ``(1, ...)`` slices of the state arrays (views)."""
        b = self._b
        return (self._robots[b:b + 1], self._cubes[b:b + 1], self._vel[b:b + 1], self._carried[b:b + 1],
                self._holder[b:b + 1], self._wheels[b:b + 1])

    def arrays(self) -> dict:
        """This world's state for the compiled interface: ``robots``, ``cubes``, ``cube_vel``, ``carried``,
        ``holder``, ``wheels`` as ``(1, ...)`` views (writes go to the backend), ``walls`` and ``params``
        (module docstring). After :meth:`join_batch` use the :class:`Numba2DWorlds` arrays instead."""
        names = ("robots", "cubes", "cube_vel", "carried", "holder", "wheels")
        return {**dict(zip(names, self._rows(), strict=True)), "walls": self._walls, "params": self._params}

    def set_robot_poses(self, poses: FloatArray) -> None:
        """Teleport all robots; wheel commands to zero, cubes at rest (carried ones stay carried), as
        pymunk2d's rebuild."""
        b = self._b
        poses = as_poses(poses).reshape(self._robots.shape[1], 3)
        self._robots[b] = poses
        self._robots[b, :, 2] = wrap_angle(poses[:, 2])
        self._wheels[b] = 0.0
        self._vel[b] = 0.0
        rows = self._rows()
        sync_carried(rows[0], rows[1], rows[3])

    def set_cube_poses(self, poses: FloatArray) -> None:
        """Teleport all cubes, at rest; carried cubes are released; wheel commands to zero."""
        b = self._b
        poses = as_poses(poses).reshape(self._cubes.shape[1], 3)
        self._carried[b] = -1
        self._holder[b] = -1
        self._cubes[b] = poses
        self._cubes[b, :, 2] = wrap_angle(poses[:, 2])
        self._vel[b] = 0.0
        self._wheels[b] = 0.0

    def set_poses(self, robot_poses: FloatArray, cube_poses: FloatArray) -> None:
        """``set_cube_poses(cube_poses)`` and ``set_robot_poses(robot_poses)`` (an episode's start)."""
        self.set_cube_poses(cube_poses)
        self.set_robot_poses(robot_poses)

    def set_wheel_speeds(self, speeds: FloatArray) -> None:
        speeds = np.asarray(speeds, dtype=np.float64).reshape(self._robots.shape[1], 2)
        self._wheels[self._b] = speeds  # clipped to +-max in the step

    def step(self) -> None:
        self._step(*self._rows(), self._walls, self._params)

    def step_with(self, speeds: FloatArray, out_poses: FloatArray, out_cubes: FloatArray,
                  out_carried: IntArray) -> None:
        """``set_wheel_speeds``, ``step``, then the state into the given arrays (WorldBatch's per-world
        call)."""
        b = self._b
        self._wheels[b] = speeds
        self.step()
        out_poses[...] = self._robots[b]
        out_cubes[...] = self._cubes[b]
        out_carried[...] = self._carried[b]

    def robot_poses(self) -> FloatArray:
        return self._robots[self._b].copy()

    def cube_poses(self) -> FloatArray:
        return self._cubes[self._b].copy()

    def carried(self) -> IntArray:
        return self._carried[self._b].copy()

    def cube_velocities(self) -> FloatArray:
        """``(M, 3)`` cube velocities ``[vx, vy, omega]`` (units/s, rad/s); a copy."""
        return self._vel[self._b].copy()

    # -- queries --------------------------------------------------------------------------------
    def ray_footprints(self):
        """The ray footprints (:meth:`backends.base.Backend.ray_footprints`)."""
        return (self.spec.radius, 0.5 * self._cube_side, self._walls)

    def cast_rays(self, start: FloatArray, end: FloatArray, ignore_robot: IntArray | None = None) -> RayHits:
        b = self._b
        n, m = self._robots.shape[1], self._cubes.shape[1]
        if self._circles.shape[0] != n or self._boxes.shape[0] != m:
            self._circles = np.zeros((n, 3))
            self._boxes = np.zeros((m, 4))
            self._active = np.zeros(m, dtype=np.bool_)
        ray_shapes(self._robots[b], self.spec.radius, self._cubes[b], 0.5 * self._cube_side, self._holder[b],
                    self._circles, self._boxes, self._active)
        frac, kind, index = rays.cast_rays_fast(start, end, self._circles, self._boxes, self._active,
                                                self._walls, ignore_robot)
        return RayHits(frac, kind, index)

    def grasp(self, robot: int, cube: int) -> bool:
        robot = check_index(robot, self._robots.shape[1], "robot")
        cube = check_index(cube, self._cubes.shape[1], "cube")
        return bool(grasp_world(self._robots, self._cubes, self._vel, self._carried, self._holder,
                                self._params, self._b, robot, cube))

    def release(self, robot: int, pose: FloatArray) -> None:
        robot = check_index(robot, self._robots.shape[1], "robot")
        x, y, th = np.asarray(pose, dtype=np.float64).reshape(3).tolist()
        release_world(self._robots, self._cubes, self._vel, self._carried, self._holder, self._b, robot,
                      x, y, th)

    # -- batches --------------------------------------------------------------------------------
    @classmethod
    def join_batch(cls, backends) -> Numba2DWorlds:
        """Bind ``backends`` (same bodies, walls and parameters) to shared ``(B, ...)`` arrays holding
        their current states; each backend then reads and writes its row (so grasps, releases and resets
        through the contract act on the shared state) and :meth:`Numba2DWorlds.step_with` steps all B with
        one :func:`step_worlds` call."""
        return Numba2DWorlds(backends)


class Numba2DWorlds:
    """``B`` :class:`Numba2DBackend` worlds on shared arrays (:meth:`Numba2DBackend.join_batch`).

    Attributes:
        robots, cubes, cube_vel, carried, holder, wheels: the ``(B, ...)`` state of the compiled
            interface (module docstring); walls ``(W, 5)``, params ``(NUM_PARAMS,)``.
    """

    def __init__(self, backends):
        backends = list(backends)
        if not backends:
            raise ValueError("join_batch needs at least one numba2d world")
        b0 = backends[0]
        for be in backends:
            if not isinstance(be, Numba2DBackend):
                raise TypeError(f"join_batch takes numba2d worlds, got {type(be).__name__}")
            if (be._robots.shape[1:] != b0._robots.shape[1:] or be._cubes.shape[1:] != b0._cubes.shape[1:]
                    or not np.array_equal(be._walls, b0._walls) or not np.array_equal(be._params, b0._params)
                    or be._step is not b0._step):
                raise ValueError("the numba2d worlds of a batch must share bodies, walls and parameters")
        self.backends = backends
        self.robots = np.ascontiguousarray(np.concatenate([be._rows()[0] for be in backends]))
        self.cubes = np.ascontiguousarray(np.concatenate([be._rows()[1] for be in backends]))
        self.cube_vel = np.ascontiguousarray(np.concatenate([be._rows()[2] for be in backends]))
        self.carried = np.ascontiguousarray(np.concatenate([be._rows()[3] for be in backends]))
        self.holder = np.ascontiguousarray(np.concatenate([be._rows()[4] for be in backends]))
        self.wheels = np.ascontiguousarray(np.concatenate([be._rows()[5] for be in backends]))
        self.walls = b0._walls
        self.params = b0._params
        self._step = b0._step
        for b, be in enumerate(backends):
            be._robots, be._cubes, be._vel = self.robots, self.cubes, self.cube_vel
            be._carried, be._holder, be._wheels = self.carried, self.holder, self.wheels
            be._b = b
            be._joined = True

    def step(self) -> None:
        """Step every world once (one :func:`step_worlds` call)."""
        self._step(self.robots, self.cubes, self.cube_vel, self.carried, self.holder, self.wheels,
                   self.walls, self.params)

    def step_with(self, speeds: FloatArray, out_poses: FloatArray, out_cubes: FloatArray,
                  out_carried: IntArray) -> None:
        """Wheel ``speeds`` ``(B, N, 2)`` in, one step of every world, then the poses ``(B, N, 3)``, cube
        poses ``(B, M, 3)`` and carried ``(B, N)`` written into the given arrays."""
        self.wheels[...] = speeds
        self.step()
        out_poses[...] = self.robots
        out_cubes[...] = self.cubes
        out_carried[...] = self.carried
