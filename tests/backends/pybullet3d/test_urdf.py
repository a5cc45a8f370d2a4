"""backends.pybullet3d.urdf: the robot URDF as shipped and as pybullet loads it."""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from importlib import resources

import numpy as np
import pytest

pb = pytest.importorskip("pybullet", reason="pybullet (the optional 'bullet' extra) is not installed")

from backends.base import RobotSpec  # noqa: E402
from backends.pybullet3d import PyBullet3DBackend, robot_urdf  # noqa: E402
from backends.pybullet3d.urdf import IR_SHAPES, LED_SHAPE  # noqa: E402


def _backend(**kw) -> PyBullet3DBackend:
    return PyBullet3DBackend(**kw)


def test_urdf_layout():
    spec = RobotSpec()
    shipped = resources.files("backends").joinpath("data", "epuck.urdf").read_text()
    assert shipped == robot_urdf(spec)
    b = _backend()
    b.add_robots(spec, np.zeros((1, 3)))
    uid, cid = b._robots[0], b.client
    names = [pb.getJointInfo(uid, j, physicsClientId=cid)[1].decode() for j in
             range(pb.getNumJoints(uid, physicsClientId=cid))]
    assert names == ["right_wheel_joint", "left_wheel_joint", "casters_joint"]   # 3 links, nothing else
    states = pb.getLinkStates(uid, [0, 1], physicsClientId=cid)
    assert states[0][4][1] == pytest.approx(-spec.wheel_separation / 2, abs=1e-6)   # right wheel at -y
    assert states[1][4][1] == pytest.approx(spec.wheel_separation / 2, abs=1e-6)
    # IR devices and the LED ring are visual shapes of the body link (URDF frame: on the wheel axle)
    body = ET.fromstring(robot_urdf(spec)).find("link[@name='body']")
    visuals = body.findall("visual")
    assert len(visuals) == 2 + 4 and len(body.findall("collision")) == 1
    led = visuals[LED_SHAPE]
    assert float(led.find("geometry/cylinder").get("radius")) == pytest.approx(0.75 * spec.radius)
    assert float(led.find("origin").get("xyz").split()[2]) + spec.wheel_radius == pytest.approx(
        b.geometry["body_top"] + 0.5 * b.geometry["led_height"])
    for k, shape in enumerate(IR_SHAPES):
        x, y, z = (float(v) for v in visuals[shape].find("origin").get("xyz").split())
        a = math.radians(90 * k)
        assert (x, y) == (pytest.approx(spec.radius * math.cos(a), abs=1e-6),
                          pytest.approx(spec.radius * math.sin(a), abs=1e-6))
        assert z + spec.wheel_radius == pytest.approx(b.sensor_height, abs=1e-6)
    assert len(pb.getVisualShapeData(uid, physicsClientId=cid)) == 6 + 2 + 2     # body 6, wheels, casters 2
    total = sum(pb.getDynamicsInfo(uid, j, physicsClientId=cid)[0] for j in range(-1, 3))
    assert total == pytest.approx(spec.mass, rel=1e-9)
    b.close()
