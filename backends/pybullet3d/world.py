"""pybullet3d's world: :class:`PyBullet3DBackend` (the module docstring of :mod:`backends.pybullet3d`
describes the model); its rays are :mod:`backends.pybullet3d.rays`, its visuals
:mod:`backends.pybullet3d.render`, its robot body :mod:`backends.pybullet3d.urdf`.
"""

from __future__ import annotations

import math
import os
import tempfile
from collections.abc import Sequence

import numpy as np
import pybullet as p

from backends.base import BodyKind, FloatArray, IntArray, RobotSpec, as_poses, check_index
from backends.pybullet3d.rays import PyBulletRays
from backends.pybullet3d.render import DEFAULT_LED_PALETTE, PyBulletVisuals, rgba
from backends.pybullet3d.urdf import (
    BODY,
    CASTER,
    CASTER_LINK,
    COLLISION_MASK,
    CUBE,
    GROUND,
    LEFT_WHEEL,
    RIGHT_WHEEL,
    WALL,
    WHEEL,
    robot_geometry,
    robot_urdf,
)

__all__ = ["PyBullet3DBackend"]

#: Cubes stand on four small spheres (one exact contact each, no first-contact tilt) ``_FOOT_GAP`` below
#: their box, which therefore never touches the floor while upright.
_FOOT_RADIUS, _FOOT_GAP = 0.01, 0.001
#: A cube put down that moves more than this in its first step was pushed (not just settling).
_SETTLE_MAX = 1e-4


def _yaw_quat(theta: float) -> tuple[float, float, float, float]:
    return (0.0, 0.0, math.sin(0.5 * theta), math.cos(0.5 * theta))


class PyBullet3DBackend(PyBulletVisuals, PyBulletRays):
    """pybullet world implementing :class:`backends.base.Backend` (see the module docstring).

    Args:
        dt: physics step, s.
        gravity: gravity along -z, units/s^2 (thesis: 9.8).
        wall_radius: half-thickness of the wall boxes (config units); walls are centred on their segments
            and extended by ``wall_radius`` past both ends, so inner faces lie ``wall_radius`` inside them
            (as pymunk2d's capsules).
        wall_height: wall box height.
        sensor_height: height of the ray plane (default: the body's mid-height, 0.085 for the default
            spec); must lie within the body and below the cubes' tops.
        body_clearance: gap between the floor and the body's underside.
        motor_force: force (torque) limit of each wheel motor, N units.
        wheel_friction: lateral friction of the wheels (the floor's is 1; Bullet multiplies the two).
        caster_friction: lateral friction of the casters.
        body_friction: lateral friction of the robot bodies (robot-robot, robot-cube, robot-wall).
        cube_friction: lateral friction of cubes (cube-floor friction coefficient).
        solver_iterations: Bullet's ``numSolverIterations`` (20: calibration within 0.25 % of the 2D
            world; 50 was 0.03 % at +60 % step time; below 20 resting cubes next to robots creep).
        contact_threshold: Bullet's ``contactBreakingThreshold`` (config units; Bullet's default 0.02):
            contacts are made this close before touching. A robot hitting a wall at full speed (0.023
            units per step) overlaps it for one step by 0.028 (0.018 with 0.04, at +57 % step time);
            resting against it, by < 0.0013.
        damping: linear and angular damping of the robots (Bullet's default 0.04 is a drag the wheel
            motors must overcome through the unconverged solver: it made robots up to 0.7 % slow).
        rays: ``"bullet"`` (``rayTestBatch``, the engine's own query) or ``"numba"`` (the 2D kernel of
            :mod:`backends.rays` on the same footprints; ~10x faster, tests bind the two together).
        led_palette: colour of LED code ``k`` is ``led_palette[k - 1]`` (names or RGB); code 0 is off.
        cube_color: cube colour (name or RGB).
    """

    capabilities = frozenset({"set_poses", "ray_footprints", "close", "visuals"})
    episode_kwargs = {"rays": "numba"}
    """Episodes cast the sensor rays with the numba kernel on the same footprints (about 100x cheaper than
    ``rayTestBatch`` and equal to 1e-9, docs/pybullet.md)."""
    max_batch = 1
    """One world per batch: each world is a physics client, and its physics dominates an episode."""
    """:attr:`backends.base.Backend.capabilities`."""

    name = "pybullet3d"

    def __init__(self, dt: float = 0.02, gravity: float = 9.8, *, wall_radius: float = 0.05,
                 wall_height: float = 0.5, sensor_height: float | None = None, body_clearance: float = 0.01,
                 motor_force: float = 5.0, wheel_friction: float = 3.0, caster_friction: float = 0.0,
                 body_friction: float = 0.3, cube_friction: float = 0.5, solver_iterations: int = 20,
                 contact_threshold: float = 0.02, damping: float = 0.0, rays: str = "bullet",
                 led_palette: Sequence = DEFAULT_LED_PALETTE, cube_color="blue"):
        if not dt > 0:
            raise ValueError(f"dt must be > 0, got {dt!r}")
        if not wall_radius > 0:
            raise ValueError(f"wall_radius must be > 0 (walls are boxes), got {wall_radius!r}")
        if rays not in ("bullet", "numba"):
            raise ValueError(f"rays must be 'bullet' or 'numba', got {rays!r}")
        self.rays = rays
        self.dt = float(dt)
        self.gravity = float(gravity)
        self.wall_radius = float(wall_radius)
        self.wall_height = float(wall_height)
        self.spec = RobotSpec()
        self._sensor_height_arg = sensor_height
        self._clearance = float(body_clearance)
        self._motor_force = float(motor_force)
        self._wheel_friction = float(wheel_friction)
        self._caster_friction = float(caster_friction)
        self._body_friction = float(body_friction)
        self._cube_friction = float(cube_friction)
        self._damping = float(damping)
        self._led_palette = [rgba(c) for c in led_palette]
        self._cube_rgba = rgba(cube_color)
        self.geometry = robot_geometry(self.spec, self._clearance, sensor_height)
        self.sensor_height = self.geometry["sensor"]

        self._cid = p.connect(p.DIRECT)
        if self._cid < 0:
            raise RuntimeError("pybullet could not open a DIRECT physics client")
        self._tmp = tempfile.TemporaryDirectory(prefix="swarm2d_pybullet_")
        self._solver_iterations = int(solver_iterations)
        self._contact_threshold = float(contact_threshold)
        self._build_log: list[tuple[str, tuple]] = []  # the add_* calls, replayed by set_poses
        self._setup_world()

    def _setup_world(self) -> None:
        """An empty world in this client: engine settings, the floor, no bodies (constructor and
        :meth:`set_poses`)."""
        cid = self._cid
        p.resetSimulation(physicsClientId=cid)
        p.setGravity(0.0, 0.0, -self.gravity, physicsClientId=cid)
        p.setTimeStep(self.dt, physicsClientId=cid)
        p.setPhysicsEngineParameter(numSolverIterations=self._solver_iterations, numSubSteps=0,
                                    deterministicOverlappingPairs=1,
                                    contactBreakingThreshold=self._contact_threshold, physicsClientId=cid)
        plane = p.createCollisionShape(p.GEOM_PLANE, physicsClientId=cid)
        floor_vis = p.createVisualShape(p.GEOM_BOX, halfExtents=[30.0, 30.0, 0.005],
                                        visualFramePosition=[0.0, 0.0, -0.005],
                                        rgbaColor=[0.93, 0.93, 0.90, 1.0], physicsClientId=cid)
        self._ground = p.createMultiBody(0.0, plane, floor_vis, physicsClientId=cid)
        p.changeDynamics(self._ground, -1, lateralFriction=1.0, rollingFriction=0.0, spinningFriction=0.0,
                         restitution=0.0, physicsClientId=cid)
        p.setCollisionFilterGroupMask(self._ground, -1, GROUND, COLLISION_MASK[GROUND], physicsClientId=cid)

        self._robots: list[int] = []
        self._cubes: list[int] = []
        self._walls: list[int] = []
        self._wall_rects = np.zeros((0, 6))     # (W, 6) [ax, ay, ux, uy, length, half-thickness]
        self._segments = np.zeros((0, 5))       # (W, 5) [x0, y0, x1, y1, wall_radius] for the numba rays
        self._cube_side = 0.2
        self._cmd = np.zeros((0, 2))            # (N, 2) commanded wheel speeds, rad/s
        self._sent: list[list[float]] = []      # (N, 2) what the motors were last given
        self._carried = np.zeros(0, dtype=np.int64)
        self._n_carried = 0                     # robots carrying a cube (fast path when 0)
        self._holder = np.zeros(0, dtype=np.int64)
        self._lookup = np.zeros((0, 2), dtype=np.int64)  # body uid -> (kind, index)
        self._robot_cache: FloatArray | None = None
        self._cube_cache: FloatArray | None = None
        self._settling: dict[int, tuple[float, float, float]] = {}  # cubes put down, first step pending
        self._circles_of = self._boxes_of = None  # the pose caches the numba ray shapes were built from
        self._circles = np.zeros((0, 3))
        self._boxes = np.zeros((0, 4))
        self._leds = np.zeros(0, dtype=np.int64)
        self._leds_shown = np.zeros(0, dtype=np.int64)
        self._lights: list[int] = []
        self._light_xy = np.zeros((0, 2))
        self._light_height = 0.8
        self._lights_dirty = False
        self._grounds: list[int] = []
        self._stepped = False  # stepped since the bodies were built (set_poses rebuilds only then)

    # -- lifecycle ------------------------------------------------------------------------------
    def close(self) -> None:
        """Disconnect the physics client (idempotent)."""
        if getattr(self, "_cid", -1) >= 0:
            try:
                p.disconnect(physicsClientId=self._cid)
            except p.error:
                pass
            self._cid = -1
        tmp = getattr(self, "_tmp", None)
        if tmp is not None:
            tmp.cleanup()
            self._tmp = None

    def __enter__(self) -> PyBullet3DBackend:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __del__(self) -> None:
        try:
            self.close()
        except Exception:  # noqa: BLE001 - interpreter shutdown: pybullet may already be gone
            pass

    @property
    def client(self) -> int:
        """This instance's pybullet ``physicsClientId``."""
        return self._cid

    # -- building -------------------------------------------------------------------------------
    def add_robots(self, spec: RobotSpec, poses: FloatArray) -> None:
        poses = as_poses(poses)
        self._build_log.append(("add_robots", (spec, poses.copy())))
        if self._robots and spec != self.spec:
            raise ValueError("all robots of a backend share one RobotSpec")
        self.spec = spec
        self.geometry = robot_geometry(spec, self._clearance, self._sensor_height_arg)
        self.sensor_height = self.geometry["sensor"]
        path = os.path.join(self._tmp.name, "epuck.urdf")
        if not os.path.exists(path):
            with open(path, "w") as fh:
                fh.write(robot_urdf(spec, self._clearance, self._sensor_height_arg))
        cid = self._cid
        z = self.geometry["axle"]
        for x, y, th in poses.tolist():
            uid = p.loadURDF(path, basePosition=[x, y, z], baseOrientation=_yaw_quat(th),
                             flags=p.URDF_USE_INERTIA_FROM_FILE, physicsClientId=cid)
            p.changeDynamics(uid, -1, lateralFriction=self._body_friction, rollingFriction=0.0,
                             spinningFriction=0.0, restitution=0.0, linearDamping=self._damping,
                             angularDamping=self._damping,
                             activationState=p.ACTIVATION_STATE_DISABLE_SLEEPING, physicsClientId=cid)
            for link in (RIGHT_WHEEL, LEFT_WHEEL):
                p.changeDynamics(uid, link, lateralFriction=self._wheel_friction, rollingFriction=0.0,
                                 spinningFriction=0.0, restitution=0.0, jointDamping=0.0,
                                 physicsClientId=cid)
                p.setCollisionFilterGroupMask(uid, link, WHEEL, COLLISION_MASK[WHEEL], physicsClientId=cid)
            p.changeDynamics(uid, CASTER_LINK, lateralFriction=self._caster_friction, rollingFriction=0.0,
                             spinningFriction=0.0, restitution=0.0, physicsClientId=cid)
            p.setCollisionFilterGroupMask(uid, CASTER_LINK, CASTER, COLLISION_MASK[CASTER],
                                          physicsClientId=cid)
            p.setCollisionFilterGroupMask(uid, -1, BODY, COLLISION_MASK[BODY], physicsClientId=cid)
            p.setJointMotorControlArray(uid, [RIGHT_WHEEL, LEFT_WHEEL], p.VELOCITY_CONTROL,
                                        targetVelocities=[0.0, 0.0],
                                        forces=[self._motor_force, self._motor_force], physicsClientId=cid)
            self._register(uid, BodyKind.ROBOT, len(self._robots))
            self._robots.append(uid)
        n = len(self._robots)
        self._cmd = np.vstack([self._cmd, np.zeros((len(poses), 2))])
        self._sent = self._sent + [[0.0, 0.0] for _ in range(len(poses))]
        self._carried = np.concatenate([self._carried, np.full(len(poses), -1, dtype=np.int64)])
        self._leds = np.zeros(n, dtype=np.int64)
        self._leds_shown = np.full(n, -1, dtype=np.int64)
        self._robot_cache = None

    def add_cubes(self, side: float, mass: float, poses: FloatArray) -> None:
        poses = as_poses(poses)
        self._build_log.append(("add_cubes", (side, mass, poses.copy())))
        if not (side > 0 and mass > 0):
            raise ValueError(f"cube side and mass must be > 0, got {side!r}, {mass!r}")
        if self._cubes and float(side) != self._cube_side:
            raise ValueError("all cubes of a backend share one side length")
        self._cube_side = float(side)
        if side <= self.sensor_height:
            raise ValueError(f"cubes of side {side} are below the ray plane at {self.sensor_height}")
        cid = self._cid
        h = 0.5 * self._cube_side
        q = h - _FOOT_RADIUS
        feet = [[sx * q, sy * q, -h - _FOOT_GAP + _FOOT_RADIUS] for sx in (-1.0, 1.0) for sy in (-1.0, 1.0)]
        col = p.createCollisionShapeArray([p.GEOM_BOX] + [p.GEOM_SPHERE] * 4,
                                          halfExtents=[[h, h, h]] + [[0.0, 0.0, 0.0]] * 4,
                                          radii=[0.0] + [_FOOT_RADIUS] * 4,
                                          collisionFramePositions=[[0.0, 0.0, 0.0]] + feet,
                                          physicsClientId=cid)
        vis = p.createVisualShape(p.GEOM_BOX, halfExtents=[h, h, h], rgbaColor=self._cube_rgba,
                                  physicsClientId=cid)
        for x, y, th in poses.tolist():
            uid = p.createMultiBody(float(mass), col, vis, basePosition=[x, y, h + _FOOT_GAP],
                                    baseOrientation=_yaw_quat(th), physicsClientId=cid)
            p.changeDynamics(uid, -1, lateralFriction=self._cube_friction, rollingFriction=0.0,
                             spinningFriction=0.0, restitution=0.0,
                             activationState=p.ACTIVATION_STATE_ENABLE_SLEEPING, physicsClientId=cid)
            p.setCollisionFilterGroupMask(uid, -1, CUBE, COLLISION_MASK[CUBE], physicsClientId=cid)
            self._register(uid, BodyKind.CUBE, len(self._cubes))
            self._cubes.append(uid)
            self._put_cube(len(self._cubes) - 1, (x, y, th))
        self._holder = np.concatenate([self._holder, np.full(len(poses), -1, dtype=np.int64)])
        self._cube_cache = None

    def add_walls(self, segments: FloatArray) -> None:
        seg = np.asarray(segments, dtype=np.float64).reshape(-1, 4)
        self._build_log.append(("add_walls", (seg.copy(),)))
        cid = self._cid
        w, hz = self.wall_radius, 0.5 * self.wall_height
        rects = []
        for x0, y0, x1, y1 in seg.tolist():
            length = math.hypot(x1 - x0, y1 - y0)
            if length == 0:
                raise ValueError(f"wall segment of zero length at ({x0}, {y0})")
            ux, uy = (x1 - x0) / length, (y1 - y0) / length
            col = p.createCollisionShape(p.GEOM_BOX, halfExtents=[0.5 * length + w, w, hz],
                                         physicsClientId=cid)
            vis = p.createVisualShape(p.GEOM_BOX, halfExtents=[0.5 * length + w, w, hz],
                                      rgbaColor=[0.55, 0.55, 0.58, 1.0], physicsClientId=cid)
            uid = p.createMultiBody(0.0, col, vis, basePosition=[0.5 * (x0 + x1), 0.5 * (y0 + y1), hz],
                                    baseOrientation=_yaw_quat(math.atan2(uy, ux)), physicsClientId=cid)
            p.changeDynamics(uid, -1, lateralFriction=1.0, restitution=0.0, physicsClientId=cid)
            p.setCollisionFilterGroupMask(uid, -1, WALL, COLLISION_MASK[WALL], physicsClientId=cid)
            self._register(uid, BodyKind.WALL, len(self._walls))
            self._walls.append(uid)
            rects.append([x0, y0, ux, uy, length, w])
        if rects:
            self._wall_rects = np.vstack([self._wall_rects, np.array(rects)])
            self._segments = np.vstack([self._segments, np.column_stack([seg, np.full(len(seg), w)])])

    # -- state ----------------------------------------------------------------------------------
    def set_robot_poses(self, poses: FloatArray) -> None:
        poses = as_poses(poses).reshape(len(self._robots), 3)
        cid = self._cid
        z = self.geometry["com"]  # pybullet's base pose is the inertial (centre-of-mass) frame
        for uid, (x, y, th) in zip(self._robots, poses.tolist(), strict=True):
            p.resetBasePositionAndOrientation(uid, [x, y, z], _yaw_quat(th), physicsClientId=cid)
            p.resetBaseVelocity(uid, [0.0, 0.0, 0.0], [0.0, 0.0, 0.0], physicsClientId=cid)
            p.resetJointState(uid, RIGHT_WHEEL, 0.0, 0.0, physicsClientId=cid)
            p.resetJointState(uid, LEFT_WHEEL, 0.0, 0.0, physicsClientId=cid)
        self._cmd[:] = 0.0
        self._push_motors(force=True)
        self._robot_cache = None
        self._sync_carried()
        self._cube_cache = None

    def set_poses(self, robot_poses: FloatArray, cube_poses: FloatArray) -> None:
        """Start an episode: the bodies built anew in an empty world (if the world has been stepped since
        they were built), then ``set_robot_poses`` and ``set_cube_poses``.

        Teleporting alone leaves Bullet's history in the world (persistent contact manifolds with their
        warm-starting impulses, sleep states, the pair cache), so an episode's score depended on the
        episodes run before it in the same world: trial 3 of ``quick_task_switching``'s
        post-evaluation scored 0.229 after trials 0-2 and 0.182 in a fresh world, and ``eval -n 1``
        and ``-n 2`` disagreed. ``saveState``/``restoreState`` does not cure it (Bullet's restore is
        not exact with sleeping bodies and compound shapes, measured here too); rebuilding is what
        Bullet's author names as deterministic (~47 ms per episode start, docs/pybullet.md).
        """
        if self._stepped:
            log, lights = self._build_log, self._light_xy.copy()
            leds = self._leds.copy()
            self._build_log = []
            self._setup_world()
            for name, args in log:
                getattr(self, name)(*args)
            if len(lights):
                self.set_light_positions(lights)
            self._leds = leds
        self.set_robot_poses(robot_poses)
        self.set_cube_poses(cube_poses)

    def set_cube_poses(self, poses: FloatArray) -> None:
        poses = as_poses(poses).reshape(len(self._cubes), 3)
        for robot in np.flatnonzero(self._carried >= 0).tolist():
            self._detach(robot)
        for k, pose in enumerate(poses):
            self._put_cube(k, pose)
        self._cube_cache = None

    def set_wheel_speeds(self, speeds: FloatArray) -> None:
        speeds = np.asarray(speeds, dtype=np.float64).reshape(len(self._robots), 2)
        limit = self.spec.max_wheel_speed_rad_s
        self._cmd = np.minimum(np.maximum(speeds, -limit), limit)  # np.clip costs ~2 us more per call

    def step(self) -> None:
        self._stepped = True
        self._push_motors()
        p.stepSimulation(physicsClientId=self._cid)
        self._robot_cache = None
        self._cube_cache = None
        if self._settling:
            self._settle_cubes()
        self._sync_carried()

    def robot_poses(self) -> FloatArray:
        return self._robot_state().copy()

    def cube_poses(self) -> FloatArray:
        return self._cube_state().copy()

    def carried(self) -> IntArray:
        return self._carried.copy()

    def robot_heights(self) -> FloatArray:
        """``(N,)`` base heights (the wheel axle's z), to check that robots stay on the floor."""
        return np.array([p.getBasePositionAndOrientation(uid, physicsClientId=self._cid)[0][2]
                         for uid in self._robots])

    def grasp(self, robot: int, cube: int) -> bool:
        robot = check_index(robot, len(self._robots), "robot")
        cube = check_index(cube, len(self._cubes), "cube")
        if self._carried[robot] >= 0 or self._holder[cube] >= 0:
            return False
        rp = self._robot_state()[robot]
        cp = self._cube_state()[cube]
        if math.hypot(cp[0] - rp[0], cp[1] - rp[1]) > self.spec.grasp_reach:
            return False
        p.setCollisionFilterGroupMask(self._cubes[cube], -1, 0, 0, physicsClientId=self._cid)
        self._carried[robot] = cube
        self._n_carried += 1
        self._holder[cube] = robot
        self._sync_carried()
        self._cube_cache = None
        return True

    def release(self, robot: int, pose: FloatArray) -> None:
        robot = check_index(robot, len(self._robots), "robot")
        cube = int(self._carried[robot])
        if cube < 0:
            return
        self._detach(robot)
        self._put_cube(cube, np.asarray(pose, dtype=np.float64).reshape(3))
        self._cube_cache = None

    # -- internals ------------------------------------------------------------------------------
    def _register(self, uid: int, kind: BodyKind, index: int) -> None:
        if uid >= len(self._lookup):
            grown = np.zeros((max(2 * len(self._lookup), uid + 1), 2), dtype=np.int64)
            grown[:, 1] = -1
            grown[:len(self._lookup)] = self._lookup
            self._lookup = grown
        self._lookup[uid] = (int(kind), index)

    def _push_motors(self, force: bool = False) -> None:
        """Send changed wheel commands to the joint motors (one call per robot whose command changed)."""
        cmd = self._cmd.tolist()
        sent = self._sent
        cid = self._cid
        f = [self._motor_force, self._motor_force]
        joints = [RIGHT_WHEEL, LEFT_WHEEL]
        for k, (uid, c) in enumerate(zip(self._robots, cmd, strict=True)):
            if force or c != sent[k]:
                p.setJointMotorControlArray(uid, joints, p.VELOCITY_CONTROL, targetVelocities=c, forces=f,
                                            physicsClientId=cid)
        self._sent = cmd

    def _read_poses(self, uids: list[int]) -> FloatArray:
        """``(K, 3)`` planar poses of bodies ``uids``: base x, y and yaw in (-pi, pi].

        One ``getBasePositionAndOrientation`` per body (pybullet has no batched base-pose query); the
        yaw is computed per body in Python, which for a handful of bodies beats numpy's per-call cost.
        """
        get = p.getBasePositionAndOrientation
        atan2 = math.atan2
        cid = self._cid
        rows = []
        for uid in uids:
            (x, y, _z), (qx, qy, qz, qw) = get(uid, physicsClientId=cid)
            yaw = atan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))
            rows.append((x, y, math.pi if yaw <= -math.pi else yaw))
        return np.array(rows, dtype=np.float64).reshape(len(uids), 3)

    def _robot_state(self) -> FloatArray:
        if self._robot_cache is None:
            self._robot_cache = self._read_poses(self._robots)
        return self._robot_cache

    def _cube_state(self) -> FloatArray:
        if self._cube_cache is None:
            poses = self._read_poses(self._cubes)
            if self._n_carried:
                held = self._carried >= 0
                poses[self._carried[held]] = self._robot_state()[held]
            self._cube_cache = poses
        return self._cube_cache

    def _sync_carried(self) -> None:
        """Teleport carried cubes onto their carriers' tops, at rest."""
        if not self._n_carried:
            return
        held = np.flatnonzero(self._carried >= 0)
        robots = self._robot_state()
        z = self.geometry["led_top"] + 0.5 * self._cube_side + 0.01
        cid = self._cid
        for r in held.tolist():
            x, y, th = robots[r].tolist()
            uid = self._cubes[int(self._carried[r])]
            p.resetBasePositionAndOrientation(uid, [x, y, z], _yaw_quat(th), physicsClientId=cid)
            p.resetBaseVelocity(uid, [0.0, 0.0, 0.0], [0.0, 0.0, 0.0], physicsClientId=cid)

    def _put_cube(self, cube: int, pose: FloatArray) -> None:
        x, y, th = (float(v) for v in pose)
        uid = self._cubes[cube]
        cid = self._cid
        p.resetBasePositionAndOrientation(uid, [x, y, 0.5 * self._cube_side + _FOOT_GAP], _yaw_quat(th),
                                          physicsClientId=cid)
        p.resetBaseVelocity(uid, [0.0, 0.0, 0.0], [0.0, 0.0, 0.0], physicsClientId=cid)
        # at rest: asleep until an awake body touches it, so solver jitter cannot make it creep
        p.changeDynamics(uid, -1, activationState=p.ACTIVATION_STATE_SLEEP, physicsClientId=cid)
        self._settling[cube] = (x, y, th)

    def _settle_cubes(self) -> None:
        """Undo the first step's settling of cubes just put down (after it they sleep).

        A cube put at rest is still integrated for one step before Bullet's island manager deactivates
        it; in that step its four new foot contacts are solved from cold and (with few solver
        iterations) leave it a few micrometres off (1e-5 sinking, ~5e-6 sideways at 10 iterations).
        Moving it back onto its pose (at the settled height, velocities zero) keeps it asleep there.
        A cube that moved more than ``_SETTLE_MAX`` in that step was pushed and is left alone.
        """
        cid = self._cid
        for cube, (x, y, th) in self._settling.items():
            uid = self._cubes[cube]
            if self._holder[cube] >= 0:
                continue
            (cx, cy, cz), _orn = p.getBasePositionAndOrientation(uid, physicsClientId=cid)
            if max(abs(cx - x), abs(cy - y)) > _SETTLE_MAX:
                continue
            p.resetBasePositionAndOrientation(uid, [x, y, cz], _yaw_quat(th), physicsClientId=cid)
            p.resetBaseVelocity(uid, [0.0, 0.0, 0.0], [0.0, 0.0, 0.0], physicsClientId=cid)
        self._settling.clear()

    def _detach(self, robot: int) -> None:
        cube = int(self._carried[robot])
        p.setCollisionFilterGroupMask(self._cubes[cube], -1, CUBE, COLLISION_MASK[CUBE],
                                      physicsClientId=self._cid)
        self._carried[robot] = -1
        self._n_carried -= 1
        self._holder[cube] = -1
