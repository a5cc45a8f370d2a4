"""pybullet 3D world: e-puck-like robots on velocity-motored wheel joints, pushable cubes, box walls.

Each :class:`PyBullet3DBackend` owns one headless ``p.connect(p.DIRECT)`` physics client and passes its
``physicsClientId`` to every call, so several instances in one process never interfere; :meth:`close`
disconnects it. Lengths are config units, masses kg, gravity ``9.8`` units/s^2 along -z, ``dt = 0.02`` s
(thesis 3.1.2); one :meth:`step` is one ``stepSimulation``.

Robot (``backends/data/epuck.urdf.template``, rendered from the :class:`RobotSpec`): a cylindrical body
of radius ``spec.radius`` and height ``spec.height`` riding ``body_clearance`` above the floor, two wheel
joints about +y at ``y = -+b/2`` (joint 0 right, joint 1 left) driven by velocity motors and a caster
link (joint 2) with two frictionless spheres (front and back). The four IR devices (sector headings
0/90/180/270 deg on the body radius at sensor height) and the LED ring on top, whose colour follows
:meth:`set_led_colors`, are visual shapes of the body link (visual-only links would cost solver time
every step). Wheel collision shapes are spheres (one clean rolling contact each) that collide with the
floor only; the body collides with robots, cubes and walls; the casters with the floor only.

Drive: :meth:`set_wheel_speeds` sets the two joint motors' target velocities (``VELOCITY_CONTROL``,
force limit ``motor_force``); the body moves through wheel-floor friction, so it spins up in ~0.1 s and
then rolls at ``v = r (w_r + w_l) / 2``, ``omega = r (w_r - w_l) / b`` (docs/pybullet.md gives the
calibration figures).

Rays (:meth:`cast_rays`) are pybullet ``rayTestBatch`` queries in the horizontal plane at
``sensor_height``, filtered to robot bodies, free cubes and walls; hit body ids map back to
``(BodyKind, index)``. Bullet reports no hit for a ray that starts inside a convex shape, so containment
is tested first against the 2D footprints (robot discs, cube squares, wall rectangles) and answers
fraction 0. ``ignore_robot`` moves a ray's start to where it leaves the ignored robot's disc (and casts
again past it if the ray enters it from outside).

Grasp: a carried cube has its collisions switched off (group and mask 0: no contacts, invisible to rays)
and is teleported onto its carrier's top after every step; :meth:`cube_poses` reports it at the carrier's
pose. :meth:`release` puts it down on the floor at the given pose, at rest, collisions on.

Visual-only extras for frames: :meth:`add_lights` (translucent spheres), :meth:`add_ground_areas` (flat
discs on the floor), :meth:`set_light_positions`; :meth:`render_frame` draws an ``(H, W, 3)`` uint8 image
with the tiny (CPU) renderer. Visual state (LED colours, light positions) is only pushed to pybullet when
a frame is rendered, so it costs nothing per physics tick.
"""

from __future__ import annotations

import math
import os
import tempfile
from collections.abc import Sequence
from importlib import resources

import numpy as np
import pybullet as p

from backends import rays
from backends.base import BodyKind, FloatArray, IntArray, RayHits, RobotSpec, as_poses, check_index

#: Collision filter groups (bit masks). Bullet pairs collide when ``group_a & mask_b`` and ``group_b &
#: mask_a``; ray queries use group 1 (``_GROUND``), so anything a ray may hit includes ``_GROUND`` in its
#: mask.
_GROUND, _WHEEL, _CASTER, _BODY, _CUBE, _WALL = 1, 2, 4, 8, 16, 32
_MASK = {
    _GROUND: _WHEEL | _CASTER | _BODY | _CUBE,
    _WHEEL: _GROUND,
    _CASTER: _GROUND,
    _BODY: _GROUND | _BODY | _CUBE | _WALL,
    _CUBE: _GROUND | _BODY | _CUBE | _WALL,
    _WALL: _GROUND | _BODY | _CUBE,
}
_RAY_MASK = _BODY | _CUBE | _WALL

#: Link indices of the robot URDF (the body is the base, -1).
RIGHT_WHEEL, LEFT_WHEEL = 0, 1
CASTER_LINK = 2
#: Visual shape indices of the body link: the LED ring (colour follows set_led_colors), the IR devices.
LED_SHAPE = 1
IR_SHAPES = (2, 3, 4, 5)

#: Largest batch ``rayTestBatch`` accepts (pybullet's MAX_RAY_INTERSECTION_BATCH_SIZE is 16384).
_RAY_CHUNK = 16384
#: Rays whose start is moved past an ignored robot start this far beyond its disc (config units).
_EXIT_EPS = 1e-9

#: LED colour of code ``k`` is ``led_palette[k - 1]``; code 0 is off.
DEFAULT_LED_PALETTE = ("red", "green", "blue", "yellow", "cyan", "magenta", "orange", "purple")
_LED_OFF = (0.25, 0.25, 0.25, 1.0)

#: Named cameras for :meth:`PyBullet3DBackend.render_frame`.
CAMERAS = {
    "top": {"target": (0.0, 0.0, 0.0), "distance": 13.0, "yaw": 0.0, "pitch": -89.99, "fov": 45.0},
    "oblique": {"target": (0.0, -0.5, 0.0), "distance": 13.0, "yaw": 0.0, "pitch": -55.0, "fov": 45.0},
}

_TEMPLATE = "epuck.urdf.template"
#: Height of the robot's centre of mass (config units): low, so braking at ``mu g`` cannot lift a wheel.
_COM_HEIGHT = 0.03
#: Casters float this far above the floor: the robot stands on its wheels and only leans on a caster
#: when it pitches (four rigid supports would share the weight arbitrarily and starve the wheels).
_CASTER_GAP = 0.002
#: Cubes stand on four small spheres (one exact contact each, no first-contact tilt) ``_FOOT_GAP`` below
#: their box, which therefore never touches the floor while upright.
_FOOT_RADIUS, _FOOT_GAP = 0.01, 0.001
#: A cube put down that moves more than this in its first step was pushed (not just settling).
_SETTLE_MAX = 1e-4


def _rgba(color, alpha: float | None = None) -> tuple[float, float, float, float]:
    """RGBA in [0, 1] of a colour name (any matplotlib name) or an RGB/RGBA sequence."""
    if isinstance(color, str):
        from matplotlib.colors import to_rgba
        rgba = to_rgba(color)
    else:
        c = [float(v) for v in color]
        if len(c) not in (3, 4):
            raise ValueError(f"a colour must be a name or 3/4 numbers, got {color!r}")
        rgba = tuple(c) if len(c) == 4 else (*c, 1.0)
    if alpha is not None:
        rgba = (*rgba[:3], float(alpha))
    return tuple(float(v) for v in rgba)


def robot_geometry(spec: RobotSpec, body_clearance: float = 0.01, sensor_height: float | None = None
                   ) -> dict[str, float]:
    """World-frame heights (config units) of the robot parts for ``spec``.

    Returns:
        ``{"axle", "com", "body_bottom", "body_top", "sensor", "led_height", "led_top", "caster_radius",
        "caster_gap"}``; ``sensor`` defaults to the body's mid-height; ``com`` is the height of the robot's
        centre of mass (low, battery-like, so that braking at full traction cannot tip it over).
    """
    bottom = float(body_clearance)
    top = bottom + spec.height
    sensor = 0.5 * (bottom + top) if sensor_height is None else float(sensor_height)
    if not bottom < sensor < top:
        raise ValueError(f"sensor_height {sensor} must lie within the body ({bottom}, {top})")
    led_height = 0.02
    return {"axle": spec.wheel_radius, "com": min(_COM_HEIGHT, spec.wheel_radius), "body_bottom": bottom,
            "body_top": top, "sensor": sensor, "led_height": led_height, "led_top": top + led_height,
            "caster_radius": min(0.025, 0.5 * spec.wheel_radius), "caster_gap": _CASTER_GAP}


def robot_urdf(spec: RobotSpec, body_clearance: float = 0.01, sensor_height: float | None = None) -> str:
    """The robot URDF text for ``spec`` (the template in ``backends/data`` filled in)."""
    g = robot_geometry(spec, body_clearance, sensor_height)
    r, h, rw = spec.radius, spec.height, spec.wheel_radius
    if spec.wheel_separation / 2 + 0.01 > r:
        raise ValueError(f"wheel_separation {spec.wheel_separation} does not fit in a body of radius {r}")
    axle = g["axle"]
    wheel_mass = 0.05 * spec.mass
    tiny = 1e-4 * spec.mass
    body_mass = spec.mass - 2 * wheel_mass - tiny
    wheel_width = 0.02
    rc = g["caster_radius"]
    devices = []
    for heading in (0.0, 90.0, 180.0, 270.0):
        a = math.radians(heading)
        xyz = f"{r * math.cos(a):.10g} {r * math.sin(a):.10g} {g['sensor'] - axle:.10g}"
        devices.append(f"""    <visual>
      <origin xyz="{xyz}" rpy="0 0 {a:.10g}"/>
      <geometry><box size="0.02 0.04 0.025"/></geometry>
      <material name="device"/>
    </visual>
""")
    fields = {
        "radius": f"{r:.10g}", "body_height": f"{h:.10g}",
        "body_z": f"{g['body_bottom'] + 0.5 * h - axle:.10g}",
        "body_mass": f"{body_mass:.10g}",
        "body_ixx": f"{body_mass * (3 * r * r + h * h) / 12:.10g}",
        "body_izz": f"{body_mass * r * r / 2:.10g}",
        "wheel_radius": f"{rw:.10g}", "wheel_width": f"{wheel_width:.10g}",
        "wheel_mass": f"{wheel_mass:.10g}",
        "wheel_ixx": f"{wheel_mass * (3 * rw * rw + wheel_width ** 2) / 12:.10g}",
        "wheel_iyy": f"{wheel_mass * rw * rw / 2:.10g}",
        "right_y": f"{-0.5 * spec.wheel_separation:.10g}", "left_y": f"{0.5 * spec.wheel_separation:.10g}",
        "ir_devices": "".join(devices),
        "tiny_mass": f"{tiny:.10g}", "tiny_inertia": f"{tiny * 1e-4:.10g}",
        "led_radius": f"{0.75 * r:.10g}", "led_height": f"{g['led_height']:.10g}",
        "led_z": f"{g['body_top'] + 0.5 * g['led_height'] - axle:.10g}",
        "com_z": f"{g['com'] - axle:.10g}",
        "caster_radius": f"{rc:.10g}", "caster_x": f"{r - rc - 0.02:.10g}",
        "caster_z": f"{g['caster_gap'] + rc - axle:.10g}",
    }
    template = resources.files("backends").joinpath("data", _TEMPLATE).read_text()
    return template.format(**fields)


def _yaw_quat(theta: float) -> tuple[float, float, float, float]:
    return (0.0, 0.0, math.sin(0.5 * theta), math.cos(0.5 * theta))


class PyBullet3DBackend:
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

    name = "pybullet3d"

    def __init__(self, dt: float = 0.02, gravity: float = 9.8, *, wall_radius: float = 0.05,
                 wall_height: float = 0.5, sensor_height: float | None = None, body_clearance: float = 0.01,
                 motor_force: float = 5.0, wheel_friction: float = 2.0, caster_friction: float = 0.0,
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
        self._led_palette = [_rgba(c) for c in led_palette]
        self._cube_rgba = _rgba(cube_color)
        self.geometry = robot_geometry(self.spec, self._clearance, sensor_height)
        self.sensor_height = self.geometry["sensor"]

        self._cid = p.connect(p.DIRECT)
        if self._cid < 0:
            raise RuntimeError("pybullet could not open a DIRECT physics client")
        self._tmp = tempfile.TemporaryDirectory(prefix="swarm2d_pybullet_")
        cid = self._cid
        p.resetSimulation(physicsClientId=cid)
        p.setGravity(0.0, 0.0, -self.gravity, physicsClientId=cid)
        p.setTimeStep(self.dt, physicsClientId=cid)
        p.setPhysicsEngineParameter(numSolverIterations=int(solver_iterations), numSubSteps=0,
                                    deterministicOverlappingPairs=1,
                                    contactBreakingThreshold=float(contact_threshold), physicsClientId=cid)
        plane = p.createCollisionShape(p.GEOM_PLANE, physicsClientId=cid)
        floor_vis = p.createVisualShape(p.GEOM_BOX, halfExtents=[30.0, 30.0, 0.005],
                                        visualFramePosition=[0.0, 0.0, -0.005],
                                        rgbaColor=[0.93, 0.93, 0.90, 1.0], physicsClientId=cid)
        self._ground = p.createMultiBody(0.0, plane, floor_vis, physicsClientId=cid)
        p.changeDynamics(self._ground, -1, lateralFriction=1.0, rollingFriction=0.0, spinningFriction=0.0,
                         restitution=0.0, physicsClientId=cid)
        p.setCollisionFilterGroupMask(self._ground, -1, _GROUND, _MASK[_GROUND], physicsClientId=cid)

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
                p.setCollisionFilterGroupMask(uid, link, _WHEEL, _MASK[_WHEEL], physicsClientId=cid)
            p.changeDynamics(uid, CASTER_LINK, lateralFriction=self._caster_friction, rollingFriction=0.0,
                             spinningFriction=0.0, restitution=0.0, physicsClientId=cid)
            p.setCollisionFilterGroupMask(uid, CASTER_LINK, _CASTER, _MASK[_CASTER], physicsClientId=cid)
            p.setCollisionFilterGroupMask(uid, -1, _BODY, _MASK[_BODY], physicsClientId=cid)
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
            p.setCollisionFilterGroupMask(uid, -1, _CUBE, _MASK[_CUBE], physicsClientId=cid)
            self._register(uid, BodyKind.CUBE, len(self._cubes))
            self._cubes.append(uid)
            self._put_cube(len(self._cubes) - 1, (x, y, th))
        self._holder = np.concatenate([self._holder, np.full(len(poses), -1, dtype=np.int64)])
        self._cube_cache = None

    def add_walls(self, segments: FloatArray) -> None:
        seg = np.asarray(segments, dtype=np.float64).reshape(-1, 4)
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
            p.setCollisionFilterGroupMask(uid, -1, _WALL, _MASK[_WALL], physicsClientId=cid)
            self._register(uid, BodyKind.WALL, len(self._walls))
            self._walls.append(uid)
            rects.append([x0, y0, ux, uy, length, w])
        if rects:
            self._wall_rects = np.vstack([self._wall_rects, np.array(rects)])
            self._segments = np.vstack([self._segments, np.column_stack([seg, np.full(len(seg), w)])])

    def add_lights(self, xy: FloatArray, colors: Sequence, height: float = 0.8, radius: float = 0.15) -> None:
        """Add visual-only point lights (translucent spheres, no collisions, invisible to rays).

        Args:
            xy: ``(L, 2)`` positions.
            colors: ``L`` colour names (matplotlib names) or RGB(A) tuples.
            height: height above the floor (thesis config: 0.8).
            radius: drawn sphere radius (visual only).
        """
        xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
        if len(colors) != len(xy):
            raise ValueError(f"{len(xy)} lights but {len(colors)} colours")
        self._light_height = float(height)
        for (x, y), c in zip(xy.tolist(), colors, strict=True):
            vis = p.createVisualShape(p.GEOM_SPHERE, radius=float(radius), rgbaColor=_rgba(c, alpha=0.7),
                                      physicsClientId=self._cid)
            uid = p.createMultiBody(0.0, -1, vis, basePosition=[x, y, self._light_height],
                                    physicsClientId=self._cid)
            self._lights.append(uid)
        self._light_xy = np.vstack([self._light_xy, xy])

    def set_light_positions(self, xy: FloatArray) -> None:
        """Move the lights to ``xy`` ``(L, 2)`` (applied when the next frame is rendered)."""
        xy = np.asarray(xy, dtype=np.float64).reshape(len(self._lights), 2)
        self._light_xy = xy.copy()
        self._lights_dirty = True

    def add_ground_areas(self, xyr: FloatArray, colors: Sequence) -> None:
        """Add visual-only circular ground areas ``(G, 3)`` ``[x, y, radius]`` drawn on the floor."""
        xyr = np.asarray(xyr, dtype=np.float64).reshape(-1, 3)
        if len(colors) != len(xyr):
            raise ValueError(f"{len(xyr)} ground areas but {len(colors)} colours")
        for (x, y, r), c in zip(xyr.tolist(), colors, strict=True):
            vis = p.createVisualShape(p.GEOM_CYLINDER, radius=float(r), length=0.002, rgbaColor=_rgba(c),
                                      physicsClientId=self._cid)
            uid = p.createMultiBody(0.0, -1, vis, basePosition=[x, y, 0.001], physicsClientId=self._cid)
            self._grounds.append(uid)

    def set_led_colors(self, codes: IntArray) -> None:
        """LED ring colour codes ``(N,)``: 0 off, ``k`` is ``led_palette[k - 1]`` (shown in frames)."""
        codes = np.asarray(codes, dtype=np.int64).reshape(len(self._robots))
        if np.any(codes < 0) or np.any(codes > len(self._led_palette)):
            raise ValueError(f"LED codes must lie in [0, {len(self._led_palette)}]")
        self._leds = codes.copy()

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

    # -- queries --------------------------------------------------------------------------------
    def ray_footprints(self):
        """The ray footprints (:meth:`backends.base.Backend.ray_footprints`)."""
        if self.rays != "numba":
            return None
        return (self.spec.radius, 0.5 * self._cube_side, self._segments)

    def cast_rays(self, start: FloatArray, end: FloatArray, ignore_robot: IntArray | None = None) -> RayHits:
        if self.rays == "numba":
            return self.cast_rays_numba(start, end, ignore_robot)
        return self.cast_rays_bullet(start, end, ignore_robot)

    def cast_rays_numba(self, start: FloatArray, end: FloatArray, ignore_robot: IntArray | None = None
                        ) -> RayHits:
        """The numba kernel of :mod:`backends.rays` on the bodies' footprints at the sensor plane.

        Robots are discs, free cubes squares, walls capsules of ``wall_radius`` (the boxes' rectangles
        differ only beyond the segments' ends); poses are read from pybullet.
        """
        robots = self._robot_state()
        if self._circles_of is not robots:      # shapes are rebuilt once per pose read, not per call
            self._circles, self._circles_of = rays.circles_of(robots, self.spec.radius), robots
        cubes = self._cube_state()
        if self._boxes_of is not cubes:
            self._boxes, self._boxes_of = rays.boxes_of(cubes, 0.5 * self._cube_side), cubes
        return RayHits(*rays.cast_rays(start, end, self._circles, self._boxes, self._holder < 0,
                                       self._segments, ignore_robot))

    def cast_rays_bullet(self, start: FloatArray, end: FloatArray, ignore_robot: IntArray | None = None
                         ) -> RayHits:
        """pybullet ``rayTestBatch`` at the sensor plane; 2D containment, exact footprint fractions."""
        start, end, ignore = rays.ray_args(start, end, ignore_robot)
        n = len(start)
        fraction = np.ones(n)
        kind = np.zeros(n, dtype=np.int8)
        index = np.full(n, -1, dtype=np.int64)
        if n == 0:
            return RayHits(fraction, kind, index)
        robots = self._robot_state()
        d = end - start
        inside_kind, inside_index = self._containment(start, ignore, robots)
        done = inside_kind != BodyKind.NONE
        fraction[done] = 0.0
        kind[done] = inside_kind[done]
        index[done] = inside_index[done]

        # rays that pass through an ignored robot start where they leave its disc
        t0 = np.zeros(n)
        t_exit = np.full(n, np.inf)
        has = (ignore >= 0) & ~done
        if np.any(has):
            k = np.flatnonzero(has)
            t_in, t_out = _disc_interval(start[k], d[k], robots[ignore[k], :2], self.spec.radius)
            t_exit[k] = t_out
            starts_in = (t_in <= 0.0) & (t_out > 0.0)
            t0[k[starts_in]] = t_out[starts_in]
        live = ~done & (t0 < 1.0) & (np.hypot(d[:, 0], d[:, 1]) > 0)
        t0 = np.where(live & (t0 > 0), t0 + _EXIT_EPS / np.maximum(np.hypot(d[:, 0], d[:, 1]), 1e-300), t0)
        todo = np.flatnonzero(live)
        for _ in range(2):
            if len(todo) == 0:
                break
            f, kd, ix = self._ray_batch(start[todo] + t0[todo, None] * d[todo], end[todo])
            total = t0[todo] + (1.0 - t0[todo]) * f
            again = (kd == BodyKind.ROBOT) & (ix == ignore[todo]) & np.isfinite(t_exit[todo])
            keep = ~again
            fraction[todo[keep]] = total[keep]
            kind[todo[keep]] = kd[keep]
            index[todo[keep]] = ix[keep]
            # entered the ignored robot from outside: cast again from where the ray leaves it
            todo = todo[again]
            lens = np.maximum(np.hypot(d[todo, 0], d[todo, 1]), 1e-300)
            t0[todo] = t_exit[todo] + _EXIT_EPS / lens
            todo = todo[t0[todo] < 1.0]
        return RayHits(fraction, kind, index)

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

    # -- frames ---------------------------------------------------------------------------------
    def render_frame(self, width: int = 320, height: int = 240, camera: str | dict = "oblique") -> np.ndarray:
        """An RGB frame ``(height, width, 3)`` uint8 from pybullet's tiny (CPU) renderer; no display.

        Args:
            width: image width, pixels.
            height: image height, pixels.
            camera: a name from :data:`CAMERAS` (``"top"``: zenithal, ``"oblique"``) or a dict with keys
                ``target`` (xyz), ``distance``, ``yaw``, ``pitch`` (deg), ``fov`` (deg), optional ``near``,
                ``far``.
        """
        cam = dict(CAMERAS[camera]) if isinstance(camera, str) else dict(camera)
        self._push_visuals()
        cid = self._cid
        view = p.computeViewMatrixFromYawPitchRoll(cameraTargetPosition=list(cam["target"]),
                                                   distance=float(cam["distance"]), yaw=float(cam["yaw"]),
                                                   pitch=float(cam["pitch"]), roll=0.0, upAxisIndex=2,
                                                   physicsClientId=cid)
        proj = p.computeProjectionMatrixFOV(fov=float(cam["fov"]), aspect=width / height,
                                            nearVal=float(cam.get("near", 0.1)),
                                            farVal=float(cam.get("far", 100.0)), physicsClientId=cid)
        _w, _h, rgba, _depth, _seg = p.getCameraImage(int(width), int(height), viewMatrix=view,
                                                      projectionMatrix=proj, renderer=p.ER_TINY_RENDERER,
                                                      shadow=0, lightDirection=[0.3, -0.4, 1.0],
                                                      physicsClientId=cid)
        img = np.asarray(rgba, dtype=np.uint8).reshape(int(height), int(width), 4)
        return np.ascontiguousarray(img[:, :, :3])

    def pixel_of(self, xyz: Sequence[float], width: int, height: int, camera: str | dict = "oblique"
                 ) -> tuple[int, int]:
        """``(row, col)`` of world point ``xyz`` in a :meth:`render_frame` image (for tests and overlays)."""
        cam = dict(CAMERAS[camera]) if isinstance(camera, str) else dict(camera)
        view = np.array(p.computeViewMatrixFromYawPitchRoll(
            cameraTargetPosition=list(cam["target"]), distance=float(cam["distance"]), yaw=float(cam["yaw"]),
            pitch=float(cam["pitch"]), roll=0.0, upAxisIndex=2, physicsClientId=self._cid)).reshape(4, 4).T
        proj = np.array(p.computeProjectionMatrixFOV(
            fov=float(cam["fov"]), aspect=width / height, nearVal=float(cam.get("near", 0.1)),
            farVal=float(cam.get("far", 100.0)), physicsClientId=self._cid)).reshape(4, 4).T
        clip = proj @ view @ np.array([*xyz, 1.0])
        ndc = clip[:3] / clip[3]
        col = int(round((ndc[0] + 1.0) * 0.5 * width - 0.5))
        row = int(round((1.0 - ndc[1]) * 0.5 * height - 0.5))
        return row, col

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
        p.setCollisionFilterGroupMask(self._cubes[cube], -1, _CUBE, _MASK[_CUBE], physicsClientId=self._cid)
        self._carried[robot] = -1
        self._n_carried -= 1
        self._holder[cube] = -1

    def _containment(self, start: FloatArray, ignore: IntArray, robots: FloatArray
                     ) -> tuple[IntArray, IntArray]:
        """Kind and index of the body each ray start lies inside (2D footprints; ties: wall, robot, cube)."""
        n = len(start)
        kind = np.zeros(n, dtype=np.int8)
        index = np.full(n, -1, dtype=np.int64)
        if len(self._cubes):
            cubes = self._cube_state()
            free = np.flatnonzero(self._holder < 0)
            if len(free):
                c = cubes[free]
                rel = start[:, None, :] - c[None, :, :2]
                ct, st = np.cos(c[:, 2]), np.sin(c[:, 2])
                px = ct * rel[..., 0] + st * rel[..., 1]
                py = -st * rel[..., 0] + ct * rel[..., 1]
                h = 0.5 * self._cube_side
                inside = (np.abs(px) <= h) & (np.abs(py) <= h)
                _mark(kind, index, inside, free, BodyKind.CUBE)
        if len(self._robots):
            rel = start[:, None, :] - robots[None, :, :2]
            inside = np.einsum("rnk,rnk->rn", rel, rel) <= self.spec.radius ** 2
            inside &= np.arange(len(self._robots))[None, :] != ignore[:, None]
            _mark(kind, index, inside, np.arange(len(self._robots)), BodyKind.ROBOT)
        if len(self._wall_rects):
            wr = self._wall_rects
            rel = start[:, None, :] - wr[None, :, :2]
            along = rel[..., 0] * wr[:, 2] + rel[..., 1] * wr[:, 3]
            across = -rel[..., 0] * wr[:, 3] + rel[..., 1] * wr[:, 2]
            inside = (along >= -wr[:, 5]) & (along <= wr[:, 4] + wr[:, 5]) & (np.abs(across) <= wr[:, 5])
            _mark(kind, index, inside, np.arange(len(wr)), BodyKind.WALL)
        return kind, index

    def _ray_batch(self, s: FloatArray, e: FloatArray) -> tuple[FloatArray, IntArray, IntArray]:
        """pybullet ``rayTestBatch`` at sensor height: fraction, kind, index per ray."""
        z = self.sensor_height
        n = len(s)
        frac = np.ones(n)
        kind = np.zeros(n, dtype=np.int8)
        index = np.full(n, -1, dtype=np.int64)
        s3 = np.column_stack([s, np.full(n, z)]).tolist()
        e3 = np.column_stack([e, np.full(n, z)]).tolist()
        uids = np.full(n, -1, dtype=np.int64)
        for lo in range(0, n, _RAY_CHUNK):
            res = p.rayTestBatch(s3[lo:lo + _RAY_CHUNK], e3[lo:lo + _RAY_CHUNK], numThreads=1,
                                 collisionFilterMask=_RAY_MASK, physicsClientId=self._cid)
            for j, hit in enumerate(res):
                if hit[0] >= 0:
                    uids[lo + j] = hit[0]
                    frac[lo + j] = hit[2]
        hit = uids >= 0
        kind[hit] = self._lookup[uids[hit], 0]
        index[hit] = self._lookup[uids[hit], 1]
        frac[~hit] = 1.0
        self._refine(s, e - s, frac, kind, index)
        return frac, kind, index

    def _refine(self, s: FloatArray, d: FloatArray, frac: FloatArray, kind: np.ndarray, index: np.ndarray
                ) -> None:
        """Replace Bullet's fractions by the exact entry of each ray into the footprint of the body it hit.

        Bullet's convex ray cast stops within ~1e-3 units of a cylinder and rounds box corners by its
        collision margin; the bodies are upright extrusions of discs, squares and rectangles, so the exact
        entry at the sensor plane is closed-form. Where the closed form misses (a grazing hit) Bullet's
        fraction is kept.
        """
        exact = np.full(len(s), np.nan)
        sel = np.flatnonzero(kind == BodyKind.ROBOT)
        if len(sel):
            c = self._robot_state()[index[sel], :2]
            t_in, _t_out = _disc_interval(s[sel], d[sel], c, self.spec.radius)
            exact[sel] = t_in
        sel = np.flatnonzero(kind == BodyKind.CUBE)
        if len(sel):
            c = self._cube_state()[index[sel]]
            h = 0.5 * self._cube_side
            exact[sel] = _box_entry(s[sel], d[sel], c[:, :2], c[:, 2], np.full(len(sel), h),
                                    np.full(len(sel), h))
        sel = np.flatnonzero(kind == BodyKind.WALL)
        if len(sel):
            wr = self._wall_rects[index[sel]]
            centre = wr[:, :2] + 0.5 * wr[:, 4:5] * wr[:, 2:4]
            exact[sel] = _box_entry(s[sel], d[sel], centre, np.arctan2(wr[:, 3], wr[:, 2]),
                                    0.5 * wr[:, 4] + wr[:, 5], wr[:, 5])
        ok = np.isfinite(exact) & (exact >= 0.0) & (exact <= 1.0)
        frac[ok] = exact[ok]

    def _push_visuals(self) -> None:
        """Apply LED colours and light positions to the visual shapes (before a frame is rendered)."""
        cid = self._cid
        for k in np.flatnonzero(self._leds != self._leds_shown).tolist():
            code = int(self._leds[k])
            rgba = _LED_OFF if code == 0 else self._led_palette[code - 1]
            p.changeVisualShape(self._robots[k], -1, shapeIndex=LED_SHAPE, rgbaColor=list(rgba),
                               physicsClientId=cid)
        self._leds_shown = self._leds.copy()
        if self._lights_dirty:
            for uid, (x, y) in zip(self._lights, self._light_xy.tolist(), strict=True):
                p.resetBasePositionAndOrientation(uid, [x, y, self._light_height], [0.0, 0.0, 0.0, 1.0],
                                                  physicsClientId=cid)
            self._lights_dirty = False


def _mark(kind: np.ndarray, index: np.ndarray, inside: np.ndarray, ids: np.ndarray, code: BodyKind) -> None:
    """Overwrite ``kind``/``index`` where ``inside`` ``(R, K)`` has a hit (lowest column wins)."""
    any_in = np.any(inside, axis=1)
    if np.any(any_in):
        first = np.argmax(inside, axis=1)
        kind[any_in] = int(code)
        index[any_in] = ids[first[any_in]]


def _disc_interval(s: FloatArray, d: FloatArray, c: FloatArray, r: float) -> tuple[FloatArray, FloatArray]:
    """Entry and exit ``t`` of rays ``s + t d`` through discs at ``c`` of radius ``r`` (inf when missed)."""
    f = s - c
    a = np.einsum("ij,ij->i", d, d)
    b = np.einsum("ij,ij->i", f, d)
    cc = np.einsum("ij,ij->i", f, f) - r * r
    disc = b * b - a * cc
    ok = (disc >= 0) & (a > 0)
    root = np.sqrt(np.where(ok, disc, 0.0))
    safe = np.where(a > 0, a, 1.0)
    t_in = np.where(ok, (-b - root) / safe, np.inf)
    t_out = np.where(ok, (-b + root) / safe, np.inf)
    return t_in, t_out


def _box_entry(s: FloatArray, d: FloatArray, c: FloatArray, theta: FloatArray, hx: FloatArray,
               hy: FloatArray) -> FloatArray:
    """Entry ``t`` (slab method) of rays ``s + t d`` ``(K, 2)`` into rectangles centred at ``c`` ``(K, 2)``,
    rotated by ``theta`` ``(K,)``, half-sizes ``hx, hy`` ``(K,)``; 0 inside, inf when missed."""
    ct, st = np.cos(theta), np.sin(theta)
    rx, ry = s[:, 0] - c[:, 0], s[:, 1] - c[:, 1]
    px, py = ct * rx + st * ry, -st * rx + ct * ry
    qx, qy = ct * d[:, 0] + st * d[:, 1], -st * d[:, 0] + ct * d[:, 1]
    t0 = np.zeros(len(s))
    t1 = np.full(len(s), np.inf)
    miss = np.zeros(len(s), dtype=bool)
    with np.errstate(divide="ignore", invalid="ignore"):
        for pk, qk, hk in ((px, qx, hx), (py, qy, hy)):
            flat = np.abs(qk) < 1e-15
            miss |= flat & (np.abs(pk) > hk)
            ta = np.where(flat, -np.inf, (-hk - pk) / np.where(flat, 1.0, qk))
            tb = np.where(flat, np.inf, (hk - pk) / np.where(flat, 1.0, qk))
            t0 = np.maximum(t0, np.minimum(ta, tb))
            t1 = np.minimum(t1, np.maximum(ta, tb))
    miss |= t0 > t1
    return np.where(miss, np.inf, t0)




__all__ = ["PyBullet3DBackend", "robot_urdf", "robot_geometry", "CAMERAS", "DEFAULT_LED_PALETTE"]
