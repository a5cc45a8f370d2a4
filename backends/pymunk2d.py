"""pymunk 2D world: differential-drive discs, pushable square cubes with planar friction, capsule walls.

Drive (``drive="velocity"``, the default): before every physics step each robot's body velocity is set to
the *chord* of its exact unicycle arc over the step, ``(p(t + dt) - p(t)) / dt`` with ``p`` from
:func:`backends.kinematic.unicycle_step`, and its angular velocity to ``omega = r (w_r - w_l) / b``. pymunk
integrates ``p += v dt``, ``theta += omega dt``, so a robot that touches nothing lands exactly on the
kinematic reference. The step is split into ``substeps`` pymunk steps: Chipmunk integrates positions
*before* it solves contacts, so only the first sub-step moves a robot unimpeded by what it touches; the
later ones use the contact-solved velocity (the solver separates bodies and pushes cubes). With 4
sub-steps a robot pushing a wall at full speed overlaps it by < 0.004 units (one sub-step: 0.03); the
next step's command overwrites the solved velocity again. Free motion is exact for any ``substeps``
because the chord velocity is constant over the step. The alternative ``drive="joints"`` (the
pymunk tank example: a kinematic control body per robot, tied to it by a pivot and a gear joint with
``max_bias = 0`` and a finite ``max_force``) is kept for comparison; it is softer in collisions but lags
its command. docs/model.md gives the conformance figures behind the choice.

Cubes are dynamic square boxes held to the static body by a pivot and a gear joint with ``max_bias = 0``
and ``max_force = mu m g`` (Coulomb planar friction, as in pymunk's tank example): they slide when pushed
and stop within ``v / (mu g)`` seconds when not. Walls are static segments with radius ``wall_radius``
(capsules). Lengths are config units (robot radius 0.16), so pymunk's pixel-scale default
``collision_slop = 0.1`` is replaced by ``1e-3``: with 0.1 robots tunnel through walls.

Rays are not pymunk queries: :meth:`Pymunk2DBackend.cast_rays` runs the numba kernel of
:mod:`backends.rays` on the same circles, boxes and capsules (tests bind it to ``segment_query_first``).
A carried cube is removed from the space (no collisions, invisible to rays) and reported at its carrier's
pose.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np
import pymunk

from backends import rays
from backends.base import (
    Backend,
    BodyKind,
    FloatArray,
    IntArray,
    RayHits,
    RobotSpec,
    as_poses,
    check_index,
    wrap_angle,
)
from backends.geometry import unicycle_arc, wrap_theta
from backends.kinematic import unicycle_step

try:  # pymunk >= 7.4: all bodies' state in one call (setup.cfg pins pymunk < 7.5 for this API)
    import pymunk.batch as _batch

    _GET = (_batch.BodyFields.BODY_ID | _batch.BodyFields.POSITION | _batch.BodyFields.ANGLE
            | _batch.BodyFields.VELOCITY | _batch.BodyFields.ANGULAR_VELOCITY)
    _SET = _batch.BodyFields.VELOCITY | _batch.BodyFields.ANGULAR_VELOCITY
    _lay, _slay = _batch.get_body_layout(_GET), _batch.get_body_layout(_SET)
    # record layouts the kernels below assume: [angle, x, y, vx, vy, w] and [vx, vy, w]
    if (_lay.float_stride, _lay[_batch.BodyFields.ANGLE][0], _lay[_batch.BodyFields.POSITION][0],
            _lay[_batch.BodyFields.VELOCITY][0], _lay[_batch.BodyFields.ANGULAR_VELOCITY][0],
            _slay.float_stride, _slay[_batch.BodyFields.VELOCITY][0],
            _slay[_batch.BodyFields.ANGULAR_VELOCITY][0], _lay.int_stride) != (6, 0, 1, 3, 5, 3, 0, 2, 1):
        raise ImportError("unexpected pymunk.batch layout")
except (ImportError, AttributeError):  # pragma: no cover - older pymunk: per-body calls
    _batch = None

try:  # Space.step's Python wrapper costs ~2 us per sub-step; step Chipmunk directly when it has nothing to do
    from pymunk._chipmunk import ffi as _ffi
    from pymunk._chipmunk import lib as _cp

    if _batch is not None:  # what pymunk.batch.get_space_bodies does, with its C arguments made once
        _GET_ITER = _ffi.addressof(_cp, "pmSpaceBodyGetIteratorFuncBatched")
        _SET_ITER = _ffi.addressof(_cp, "pmSpaceBodySetIteratorFuncBatched")

    _SPACE_STATE = ("_space", "_bodies_to_check", "_add_later", "_remove_later", "_post_step_callbacks",
                    "_removed_shapes", "threaded")
    if not all(hasattr(pymunk.Space(), a) for a in _SPACE_STATE):
        raise ImportError("unexpected pymunk.Space internals")
except (ImportError, AttributeError):  # pragma: no cover
    _cp = None

#: Collision categories (bit masks) of the three body kinds.
_CAT_ROBOT, _CAT_CUBE, _CAT_WALL = 0b001, 0b010, 0b100
#: Body angles are re-wrapped into (-pi, pi] once they drift beyond this many radians.
_REWRAP = 64.0


@nb.njit(cache=True)
def _unpack(rec, robot_rows, cube_rows, carried, radius, half_side, out_robots, out_cubes, out_circles,
            out_boxes):
    """Batch records ``(B, 6)`` ``[angle, x, y, vx, vy, w]`` -> robot poses ``(N, 3)`` (theta wrapped),
    cube poses ``(M, 3)`` (carried cubes at their carrier) and the ray shapes (circles, boxes).

    Returns the number of robots whose body angle drifted beyond ``_REWRAP`` (re-wrapped by the caller).
    """
    drift = 0
    for k in range(robot_rows.shape[0]):
        r = robot_rows[k]
        out_robots[k, 0] = rec[r, 1]
        out_robots[k, 1] = rec[r, 2]
        out_robots[k, 2] = wrap_theta(rec[r, 0])
        if abs(rec[r, 0]) > _REWRAP:
            drift += 1
        out_circles[k, 0] = rec[r, 1]
        out_circles[k, 1] = rec[r, 2]
        out_circles[k, 2] = radius
    for c in range(cube_rows.shape[0]):
        r = cube_rows[c]
        if r >= 0:
            out_cubes[c, 0] = rec[r, 1]
            out_cubes[c, 1] = rec[r, 2]
            out_cubes[c, 2] = wrap_theta(rec[r, 0])
    for k in range(carried.shape[0]):
        c = carried[k]
        if c >= 0:
            out_cubes[c, 0] = out_robots[k, 0]
            out_cubes[c, 1] = out_robots[k, 1]
            out_cubes[c, 2] = out_robots[k, 2]
    for c in range(cube_rows.shape[0]):
        out_boxes[c, 0] = out_cubes[c, 0]
        out_boxes[c, 1] = out_cubes[c, 1]
        out_boxes[c, 2] = out_cubes[c, 2]
        out_boxes[c, 3] = half_side
    return drift


@nb.njit(cache=True)
def _wheel_commands(speeds, params, out_v, out_omega):
    """``RobotSpec.body_velocity(np.clip(speeds, -limit, limit))`` into ``out_v``, ``out_omega`` ``(N,)``;
    ``params`` ``[wheel_radius, wheel_separation, limit]``."""
    r = params[0]
    b = params[1]
    lim = params[2]
    for i in range(speeds.shape[0]):
        s0 = speeds[i, 0]
        s1 = speeds[i, 1]
        s0 = -lim if s0 < -lim else (lim if s0 > lim else s0)
        s1 = -lim if s1 < -lim else (lim if s1 > lim else s1)
        out_v[i] = 0.5 * r * (s0 + s1)
        out_omega[i] = r * (s0 - s1) / b


@nb.njit(cache=True)
def _drive_arcs(rec, robot_rows, poses, v, omega, dt, out):
    """Batch set records ``(B, 3)`` ``[vx, vy, w]``: every body keeps its velocity (``rec``), robots get the
    chord velocity of their exact arc (:func:`backends.kinematic.unicycle_chords`) and their turn rate."""
    for r in range(rec.shape[0]):
        out[r, 0] = rec[r, 3]
        out[r, 1] = rec[r, 4]
        out[r, 2] = rec[r, 5]
    for k in range(robot_rows.shape[0]):
        r = robot_rows[k]
        x1, y1, _th1 = unicycle_arc(poses[k, 0], poses[k, 1], poses[k, 2], v[k], omega[k], dt)
        out[r, 0] = (x1 - poses[k, 0]) / dt
        out[r, 1] = (y1 - poses[k, 1]) / dt
        out[r, 2] = omega[k]


class Pymunk2DBackend(Backend):
    """pymunk world implementing :class:`backends.base.Backend`.

    Args:
        dt: physics step, s.
        wall_radius: half-thickness of the wall capsules (config units); walls are centred on the given
            segments, so their inner faces lie ``wall_radius`` inside them.
        collision_slop: allowed overlap between shapes (config units) before the solver corrects it.
        iterations: solver iterations per step.
        cube_friction: planar (floor) friction coefficient ``mu`` of cubes; the friction joints' force
            limit is ``mu * mass * gravity``, torque limit ``mu * mass * gravity * side / 3``.
        gravity: floor-normal gravity, units/s^2, used only for the friction limits.
        contact_friction: Coulomb friction between touching shapes (robot-robot, robot-cube, robot-wall).
        drive: ``"velocity"`` (set body velocities each step) or ``"joints"`` (control body + pivot/gear).
        drive_max_force: force limit of the drive joints (``drive="joints"`` only), N; the torque limit is
            this times the robot radius.
        substeps: pymunk steps per :meth:`step` (each ``dt / substeps`` long).
        collision_bias: pymunk's fraction of an overlap left uncorrected after 1 s (its default, 0.0018,
            is slow next to robots re-commanded every step; 1e-30 corrects ~30 % per 5 ms sub-step).
        batch: read and drive all bodies with one ``pymunk.batch`` call each per step (velocity drive,
            pymunk >= 7.4); False uses per-body property calls. Same numbers either way (tested).
    """

    capabilities = frozenset({"set_poses", "step_with", "ray_footprints"})
    """:attr:`backends.base.Backend.capabilities`."""

    name = "pymunk2d"

    def __init__(self, dt: float = 0.02, *, wall_radius: float = 0.05, collision_slop: float = 1e-3,
                 iterations: int = 20, cube_friction: float = 0.5, gravity: float = 9.81,
                 contact_friction: float = 0.3, drive: str = "velocity", drive_max_force: float = 30.0,
                 substeps: int = 4, collision_bias: float = 1e-30, batch: bool = True):
        self._init_kwargs = dict(dt=dt, wall_radius=wall_radius, collision_slop=collision_slop,
                                 iterations=iterations, cube_friction=cube_friction, gravity=gravity,
                                 contact_friction=contact_friction, drive=drive,
                                 drive_max_force=drive_max_force, substeps=substeps,
                                 collision_bias=collision_bias, batch=batch)
        self._build_log: list[tuple] = []  # the add_* calls, replayed by _rebuild
        if not dt > 0:
            raise ValueError(f"dt must be > 0, got {dt!r}")
        if drive not in ("velocity", "joints"):
            raise ValueError(f"drive must be 'velocity' or 'joints', got {drive!r}")
        if int(substeps) < 1:
            raise ValueError(f"substeps must be >= 1, got {substeps!r}")
        if not wall_radius >= 0:
            raise ValueError(f"wall_radius must be >= 0, got {wall_radius!r}")
        self.dt = float(dt)
        self.wall_radius = float(wall_radius)
        self.drive = drive
        self.substeps = int(substeps)
        self.spec = RobotSpec()
        self._cube_friction = float(cube_friction)
        self._gravity = float(gravity)
        self._contact_friction = float(contact_friction)
        self._drive_max_force = float(drive_max_force)

        self.space = pymunk.Space()
        self.space.collision_slop = float(collision_slop)
        self.space.iterations = int(iterations)
        self.space.collision_bias = float(collision_bias)
        self.space.gravity = (0.0, 0.0)
        self.space.damping = 1.0

        self._robots: list[pymunk.Body] = []
        self._controls: list[pymunk.Body] = []  # drive="joints" only
        self._cubes: list[pymunk.Body] = []
        self._cube_parts: list[tuple] = []      # (shape, pivot, gear) per cube
        self._cube_side = 0.2
        self._walls = np.zeros((0, 5))
        self._wall_shapes: list[pymunk.Segment] = []
        self._v = np.zeros(0)                   # (N,) commanded forward speed, units/s
        self._omega = np.zeros(0)               # (N,) commanded turn rate, rad/s
        self._carried = np.zeros(0, dtype=np.int64)
        self._holder = np.zeros(0, dtype=np.int64)
        self._robot_cache: FloatArray | None = None
        self._cube_cache: FloatArray | None = None
        # batched state (velocity drive): one get per step, one set per step (docs/model.md)
        self._use_batch = bool(batch) and _batch is not None and drive == "velocity"
        self._rows_dirty = True                 # bodies added/removed: rebuild the record -> body map
        self._robot_rows = np.zeros(0, dtype=np.int64)
        self._cube_rows = np.zeros(0, dtype=np.int64)
        self._rec = np.zeros((0, 6))           # last batch records [angle, x, y, vx, vy, w]
        self._set_rec = np.zeros((0, 3))
        self._circles = np.zeros((0, 3))
        self._boxes = np.zeros((0, 4))
        self._active = np.zeros(0, dtype=np.bool_)
        self._chords = np.zeros((0, 2))
        self._robot_buf = np.zeros((0, 3))
        self._cube_buf = np.zeros((0, 3))
        self._wheel_params: FloatArray | None = None
        if self._use_batch:
            self._get_buf = _batch.Buffer()
            self._set_buf = _batch.Buffer()
            self._get_data = self._set_data = None
            if _cp is not None:
                self._set_data = _ffi.new("pmBatchedData *")
                self._set_data.fields = _SET.value
                self._set_data.floatArray = self._set_buf._float_arr
                self._set_data.intArray = self._set_buf._int_arr
                self._get_data = _ffi.new("pmBatchedData *")
                self._get_data.fields = _GET.value
                self._get_data.floatArray = self._get_buf._float_arr
                self._get_data.intArray = self._get_buf._int_arr
            self._rec_ptr = None    # the float array the cached record view reads
            self._rec_view = np.zeros((0, 6))

    # -- building -------------------------------------------------------------------------------
    def add_robots(self, spec: RobotSpec, poses: FloatArray) -> None:
        poses = as_poses(poses)
        self._build_log.append(("robots", spec, len(poses)))
        self.spec = spec
        moment = pymunk.moment_for_circle(spec.mass, 0.0, spec.radius)
        for x, y, th in poses.tolist():
            body = pymunk.Body(spec.mass, moment)
            body.position = (x, y)
            body.angle = float(wrap_angle(th))
            shape = pymunk.Circle(body, spec.radius)
            shape.friction = self._contact_friction
            shape.elasticity = 0.0
            shape.filter = pymunk.ShapeFilter(categories=_CAT_ROBOT)
            self.space.add(body, shape)
            self._robots.append(body)
            if self.drive == "joints":
                control = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
                control.position = (x, y)
                pivot = pymunk.PivotJoint(control, body, (0.0, 0.0), (0.0, 0.0))
                pivot.max_bias = 0.0
                pivot.max_force = self._drive_max_force
                gear = pymunk.GearJoint(control, body, 0.0, 1.0)
                gear.max_bias = 0.0
                gear.max_force = self._drive_max_force * spec.radius
                self.space.add(control, pivot, gear)
                self._controls.append(control)
        n = len(self._robots)
        self._v = np.zeros(n)
        self._omega = np.zeros(n)
        self._carried = np.concatenate([self._carried, np.full(len(poses), -1, dtype=np.int64)])
        self._robot_cache = None
        self._rows_dirty = True

    def add_cubes(self, side: float, mass: float, poses: FloatArray) -> None:
        poses = as_poses(poses)
        self._build_log.append(("cubes", (float(side), float(mass)), len(poses)))
        self._cube_side = float(side)
        moment = pymunk.moment_for_box(mass, (side, side))
        static = self.space.static_body
        limit = self._cube_friction * mass * self._gravity
        for x, y, th in poses.tolist():
            body = pymunk.Body(mass, moment)
            body.position = (x, y)
            body.angle = th
            shape = pymunk.Poly.create_box(body, (side, side), 0.0)
            shape.friction = self._contact_friction
            shape.elasticity = 0.0
            shape.filter = pymunk.ShapeFilter(categories=_CAT_CUBE)
            pivot = pymunk.PivotJoint(static, body, (0.0, 0.0), (0.0, 0.0))
            pivot.max_bias = 0.0  # no position correction: a pure velocity-limiting friction
            pivot.max_force = limit
            gear = pymunk.GearJoint(static, body, 0.0, 1.0)
            gear.max_bias = 0.0
            gear.max_force = limit * side / 3.0  # torque of uniform friction over a square, ~ F * side / 3
            self.space.add(body, shape, pivot, gear)
            self._cubes.append(body)
            self._cube_parts.append((shape, pivot, gear))
        self._holder = np.concatenate([self._holder, np.full(len(poses), -1, dtype=np.int64)])
        self._cube_cache = None
        self._rows_dirty = True

    def add_walls(self, segments: FloatArray) -> None:
        seg = np.asarray(segments, dtype=np.float64).reshape(-1, 4)
        self._build_log.append(("walls", seg.copy(), len(seg)))
        static = self.space.static_body
        for x0, y0, x1, y1 in seg.tolist():
            shape = pymunk.Segment(static, (x0, y0), (x1, y1), self.wall_radius)
            shape.friction = self._contact_friction
            shape.elasticity = 0.0
            shape.filter = pymunk.ShapeFilter(categories=_CAT_WALL)
            self.space.add(shape)
            self._wall_shapes.append(shape)
        caps = np.column_stack([seg, np.full(len(seg), self.wall_radius)])
        self._walls = np.vstack([self._walls, caps])

    # -- state ----------------------------------------------------------------------------------
    def set_robot_poses(self, poses: FloatArray) -> None:
        """Teleport all robots (zero velocity, no wheel command); cubes stay, carried ones stay carried.

        The world is rebuilt from scratch at the new poses (:meth:`_rebuild`): Chipmunk keeps the
        contacts of the previous moment (arbiters, their cached impulses) across a plain teleport, so an
        episode started by teleporting would depend on how the previous one ended.
        """
        poses = as_poses(poses).reshape(len(self._robots), 3)
        carried = self._carried.copy()
        self._rebuild(poses, self._cube_state().copy())
        for robot in np.flatnonzero(carried >= 0).tolist():
            self.grasp(robot, int(carried[robot]))

    def set_cube_poses(self, poses: FloatArray) -> None:
        """Teleport all cubes (at rest; carried cubes are released), rebuilding the world (see above)."""
        poses = as_poses(poses).reshape(len(self._cubes), 3)
        self._rebuild(self._robot_state().copy(), poses)

    def set_poses(self, robot_poses: FloatArray, cube_poses: FloatArray) -> None:
        """``set_robot_poses(robot_poses)`` then ``set_cube_poses(cube_poses)`` in one rebuild (an
        episode's start)."""
        self._rebuild(as_poses(robot_poses).reshape(len(self._robots), 3),
                      as_poses(cube_poses).reshape(len(self._cubes), 3))

    def _rebuild(self, robot_poses: FloatArray, cube_poses: FloatArray) -> None:
        """Replace the whole state by a fresh backend built with the same calls at the given poses."""
        fresh = type(self)(**self._init_kwargs)
        r = c = 0
        for kind, arg, n in self._build_log:
            if kind == "robots":
                fresh.add_robots(arg, robot_poses[r:r + n])
                r += n
            elif kind == "cubes":
                fresh.add_cubes(arg[0], arg[1], cube_poses[c:c + n])
                c += n
            else:
                fresh.add_walls(arg)
        self.__dict__.update(fresh.__dict__)

    def set_wheel_speeds(self, speeds: FloatArray) -> None:
        speeds = np.asarray(speeds, dtype=np.float64).reshape(len(self._robots), 2)
        spec = self.spec
        limit = spec.max_wheel_speed_rad_s
        if self._use_batch:
            params = self._wheel_params
            if params is None or params[2] != limit or params[0] != spec.wheel_radius:
                params = self._wheel_params = np.array([spec.wheel_radius, spec.wheel_separation, limit])
            if self._v.shape[0] != speeds.shape[0]:
                self._v, self._omega = np.zeros(speeds.shape[0]), np.zeros(speeds.shape[0])
            _wheel_commands(speeds, params, self._v, self._omega)
            return
        self._v, self._omega = spec.body_velocity(np.clip(speeds, -limit, limit))

    def step(self) -> None:
        if self._use_batch and self._robots:
            poses = self._robot_state()  # refreshes self._rec: every body's velocity too
            _drive_arcs(self._rec, self._robot_rows, poses, self._v, self._omega, self.dt, self._set_rec)
            data = self._set_data
            if data is not None:  # set_space_bodies without its per-call cffi allocations
                farr = self._set_buf._float_arr
                num = farr.num
                farr.num = 0
                _cp.cpSpaceEachBody(self.space._space, _SET_ITER, data)
                farr.num = num
            else:
                _batch.set_space_bodies(self.space, _SET, self._set_buf)
        elif self._robots:
            poses = self._robot_state()
            # chord velocity of the exact arc: pymunk's p += v dt then lands on the closed-form pose
            chord = (unicycle_step(poses, self._v, self._omega, self.dt)[:, :2] - poses[:, :2]) / self.dt
            targets = self._controls if self._controls else self._robots
            for body, vx, vy, w in zip(targets, chord[:, 0].tolist(), chord[:, 1].tolist(),
                                       self._omega.tolist(), strict=True):
                body.velocity = (vx, vy)
                body.angular_velocity = w
        sub = self.dt / self.substeps
        space = self.space
        if self._use_batch and _cp is not None:
            k = 0
            if (space._bodies_to_check or space._add_later or space._remove_later or space.threaded
                    or space._post_step_callbacks or space._removed_shapes):
                space.step(sub)  # the wrapper has work (new bodies to check, removed shapes, ...)
                k = 1
            ptr = space._space
            for _ in range(k, self.substeps):  # nothing adds or removes bodies between sub-steps
                _cp.cpSpaceStep(ptr, sub)  # exactly what Space.step calls
        else:
            for _ in range(self.substeps):
                space.step(sub)
        self._robot_cache = None
        self._cube_cache = None

    def step_with(self, speeds: FloatArray, out_poses: FloatArray, out_cubes: FloatArray,
                  out_carried: IntArray) -> None:
        """``set_wheel_speeds(speeds)``, ``step()``, then the new :meth:`robot_poses`, :meth:`cube_poses`
        and :meth:`carried` written into the given arrays (the batched worlds' one call per tick: no
        copies of the state, three method calls fewer)."""
        self.set_wheel_speeds(speeds)
        self.step()
        out_poses[...] = self._robot_state()
        out_cubes[...] = self._cube_state()
        out_carried[...] = self._carried

    def robot_poses(self) -> FloatArray:
        return self._robot_state().copy()

    def cube_poses(self) -> FloatArray:
        return self._cube_state().copy()

    def carried(self) -> IntArray:
        return self._carried.copy()

    # -- queries --------------------------------------------------------------------------------
    def ray_footprints(self):
        """The ray footprints (:meth:`backends.base.Backend.ray_footprints`)."""
        return (self.spec.radius, 0.5 * self._cube_side, self._walls)

    def cast_rays(self, start: FloatArray, end: FloatArray, ignore_robot: IntArray | None = None) -> RayHits:
        if self._use_batch:
            self._robot_state()
            self._cube_state()
            frac, kind, index = rays.cast_rays_fast(start, end, self._circles, self._boxes, self._active,
                                                    self._walls, ignore_robot)
            return RayHits(frac, kind, index)
        circles = rays.circles_of(self._robot_state(), self.spec.radius)
        boxes = rays.boxes_of(self._cube_state(), 0.5 * self._cube_side)
        frac, kind, index = rays.cast_rays(start, end, circles, boxes, self._holder < 0, self._walls,
                                           ignore_robot)
        return RayHits(frac, kind, index)

    def grasp(self, robot: int, cube: int) -> bool:
        robot, cube = check_index(robot, len(self._robots), "robot"), check_index(cube, len(self._cubes),
                                                                                      "cube")
        if self._carried[robot] >= 0 or self._holder[cube] >= 0:
            return False
        rx, ry = self._robots[robot].position
        cx, cy = self._cubes[cube].position
        if math.hypot(cx - rx, cy - ry) > self.spec.grasp_reach:
            return False
        shape, pivot, gear = self._cube_parts[cube]
        self.space.remove(self._cubes[cube], shape, pivot, gear)
        self._carried[robot] = cube
        self._holder[cube] = robot
        self._cube_cache = None
        self._robot_cache = None
        self._rows_dirty = True
        return True

    def release(self, robot: int, pose: FloatArray) -> None:
        robot = check_index(robot, len(self._robots), "robot")
        cube = int(self._carried[robot])
        if cube < 0:
            return
        x, y, th = np.asarray(pose, dtype=np.float64).reshape(3).tolist()
        self._detach(robot)
        _teleport(self.space, self._cubes[cube], x, y, th)
        self._cube_cache = None

    def shape_identities(self) -> dict:
        """``{pymunk shape: (BodyKind, index)}`` for every shape, to read pymunk's own queries."""
        ids = {}
        for k, body in enumerate(self._robots):
            for shape in body.shapes:
                ids[shape] = (int(BodyKind.ROBOT), k)
        for k, (shape, _pivot, _gear) in enumerate(self._cube_parts):
            ids[shape] = (int(BodyKind.CUBE), k)
        for k, shape in enumerate(self._wall_shapes):
            ids[shape] = (int(BodyKind.WALL), k)
        return ids

    # -- internals ------------------------------------------------------------------------------
    def _detach(self, robot: int) -> None:
        """Put the cube carried by ``robot`` back into the space (where it was last free)."""
        cube = int(self._carried[robot])
        body = self._cubes[cube]
        shape, pivot, gear = self._cube_parts[cube]
        self.space.add(body, shape, pivot, gear)
        self._carried[robot] = -1
        self._holder[cube] = -1
        self._robot_cache = None
        self._cube_cache = None
        self._rows_dirty = True

    def _pull(self) -> None:
        """One batched read of every body: robot and cube poses, ray shapes and velocities (cached)."""
        buf = self._get_buf
        data = self._get_data
        if data is not None:  # get_space_bodies without its per-call cffi allocations
            farr = buf._float_arr
            farr.num = 0
            buf._int_arr.num = 0
            _cp.cpSpaceEachBody(self.space._space, _GET_ITER, data)
            ptr = farr.arr
            if self._rec_ptr is None or ptr != self._rec_ptr or farr.num != self._rec_view.size:
                self._rec_ptr = ptr
                self._rec_view = np.frombuffer(buf.float_buf(), dtype=np.float64).reshape(-1, 6)
            rec = self._rec_view
        else:
            buf.clear()
            _batch.get_space_bodies(self.space, _GET, buf)
            rec = np.frombuffer(buf.float_buf(), dtype=np.float64).reshape(-1, 6)
        n, m = len(self._robots), len(self._cubes)
        if self._rows_dirty or rec.shape[0] != self._set_rec.shape[0]:
            ids = np.frombuffer(buf.int_buf(), dtype=np.uintp).tolist()
            row = {body_id: r for r, body_id in enumerate(ids)}
            self._robot_rows = np.array([row[b.id] for b in self._robots], dtype=np.int64)
            self._cube_rows = np.array([row.get(b.id, -1) for b in self._cubes], dtype=np.int64)
            self._set_rec = np.zeros((len(ids), 3))
            self._set_buf.set_float_buf(self._set_rec.reshape(-1))
            if self._circles.shape[0] != n or self._boxes.shape[0] != m:
                self._circles = np.zeros((n, 3))
                self._boxes = np.zeros((m, 4))
                self._chords = np.zeros((n, 2))
                self._robot_buf = np.zeros((n, 3))
                self._cube_buf = np.zeros((m, 3))
            self._active = self._holder < 0
            self._rows_dirty = False
        self._rec = rec  # valid until the next pull (only _pull reads bodies)
        robots, cubes = self._robot_buf, self._cube_buf  # internal: robot_poses()/cube_poses() copy
        drift = _unpack(rec, self._robot_rows, self._cube_rows, self._carried, self.spec.radius,
                        0.5 * self._cube_side, robots, cubes, self._circles, self._boxes)
        if drift:  # keep body angles small (precision)
            for k in np.flatnonzero(np.abs(rec[self._robot_rows, 0]) > _REWRAP).tolist():
                self._robots[k].angle = robots[k, 2]
        self._robot_cache = robots
        self._cube_cache = cubes

    def _robot_state(self) -> FloatArray:
        """Cached ``(N, 3)`` robot poses, read from the bodies once per step; theta wrapped."""
        if self._use_batch:
            if self._robot_cache is None or self._cube_cache is None:
                self._pull()
            return self._robot_cache
        if self._robot_cache is None:
            n = len(self._robots)
            flat = np.empty((n, 3))
            for k, body in enumerate(self._robots):
                x, y = body.position
                flat[k, 0] = x
                flat[k, 1] = y
                flat[k, 2] = body.angle
            drift = np.abs(flat[:, 2]) > _REWRAP
            flat[:, 2] = wrap_angle(flat[:, 2])
            for k in np.flatnonzero(drift).tolist():  # keep body angles small (precision)
                self._robots[k].angle = flat[k, 2]
            self._robot_cache = flat
        return self._robot_cache

    def _cube_state(self) -> FloatArray:
        """Cached ``(M, 3)`` cube poses; carried cubes at their carrier's pose."""
        if self._use_batch:
            if self._robot_cache is None or self._cube_cache is None:
                self._pull()
            return self._cube_cache
        if self._cube_cache is None:
            flat = np.empty((len(self._cubes), 3))
            for k, body in enumerate(self._cubes):
                x, y = body.position
                flat[k, 0] = x
                flat[k, 1] = y
                flat[k, 2] = body.angle
            flat[:, 2] = wrap_angle(flat[:, 2])
            held = self._carried >= 0
            if np.any(held):
                flat[self._carried[held]] = self._robot_state()[held]
            self._cube_cache = flat
        return self._cube_cache


def _teleport(space: pymunk.Space, body: pymunk.Body, x: float, y: float, th: float) -> None:
    body.position = (x, y)
    body.angle = th
    body.velocity = (0.0, 0.0)
    body.angular_velocity = 0.0
    if body.space is not None:
        space.reindex_shapes_for_body(body)




__all__ = ["Pymunk2DBackend"]
