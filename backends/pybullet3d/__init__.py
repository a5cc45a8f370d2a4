"""pybullet 3D world: e-puck-like robots on velocity-motored wheel joints, pushable cubes, box walls.

The backend ``"pybullet3d"`` is :class:`~backends.pybullet3d.world.PyBullet3DBackend`; the package's modules
are its world (:mod:`~backends.pybullet3d.world`), the robot's URDF and collision groups
(:mod:`~backends.pybullet3d.urdf`), its rays (:mod:`~backends.pybullet3d.rays`) and its visuals and frames
(:mod:`~backends.pybullet3d.render`).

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
force limit ``motor_force``); the body moves through wheel-floor friction, so it spins up in ~0.05 s and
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

from backends.pybullet3d.render import CAMERAS, DEFAULT_LED_PALETTE
from backends.pybullet3d.urdf import robot_geometry, robot_urdf
from backends.pybullet3d.world import PyBullet3DBackend

__all__ = ["PyBullet3DBackend", "robot_urdf", "robot_geometry", "CAMERAS", "DEFAULT_LED_PALETTE"]
