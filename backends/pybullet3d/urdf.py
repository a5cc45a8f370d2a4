"""The pybullet3d robot as a body: its URDF (``backends/data/epuck.urdf.template`` filled in from the
:class:`~backends.base.RobotSpec`), the heights of its parts, its link and visual-shape indices, and the
collision filter groups of every body of the world (robots' parts, cubes, walls, the floor).
"""

from __future__ import annotations

import math
from importlib import resources

from backends.base import RobotSpec

__all__ = ["GROUND", "WHEEL", "CASTER", "BODY", "CUBE", "WALL", "COLLISION_MASK", "RAY_MASK", "RIGHT_WHEEL",
           "LEFT_WHEEL", "CASTER_LINK", "LED_SHAPE", "IR_SHAPES", "robot_geometry", "robot_urdf"]

#: Collision filter groups (bit masks). Bullet pairs collide when ``group_a & mask_b`` and ``group_b &
#: mask_a``; ray queries use group 1 (``GROUND``), so anything a ray may hit includes ``GROUND`` in its
#: mask.
GROUND, WHEEL, CASTER, BODY, CUBE, WALL = 1, 2, 4, 8, 16, 32
COLLISION_MASK = {
    GROUND: WHEEL | CASTER | BODY | CUBE,
    WHEEL: GROUND,
    CASTER: GROUND,
    BODY: GROUND | BODY | CUBE | WALL,
    CUBE: GROUND | BODY | CUBE | WALL,
    WALL: GROUND | BODY | CUBE,
}
RAY_MASK = BODY | CUBE | WALL

#: Link indices of the robot URDF (the body is the base, -1).
RIGHT_WHEEL, LEFT_WHEEL = 0, 1
CASTER_LINK = 2
#: Visual shape indices of the body link: the LED ring (colour follows set_led_colors), the IR devices.
LED_SHAPE = 1
IR_SHAPES = (2, 3, 4, 5)

_TEMPLATE = "epuck.urdf.template"
#: Height of the robot's centre of mass (config units): low, so braking at ``mu g`` cannot lift a wheel.
_COM_HEIGHT = 0.03
#: Casters float this far above the floor: the robot stands on its wheels and only leans on a caster
#: when it pitches (four rigid supports would share the weight arbitrarily and starve the wheels).
_CASTER_GAP = 0.002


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
