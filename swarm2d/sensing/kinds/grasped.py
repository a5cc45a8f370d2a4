"""``object_grasped_sensor``: 1 while the robot carries a cube, else 0 (no parameters)."""

from __future__ import annotations

from swarm2d import checks
from swarm2d.sensing.base import ScalarSensorParams, SensorKind
from swarm2d.sensing.tables import READ_GRASPED


def parse(key, d, path, preset):
    checks.keys(d, path, ())
    return ScalarSensorParams()


KIND = SensorKind(name="object_grasped", keys=("object_grasped_sensor",), params=ScalarSensorParams,
                  presets={"thesis": ScalarSensorParams(), "original": ScalarSensorParams()}, parse=parse,
                  width=lambda p: 1, add_rows=lambda p, column, plan: plan.scalar(READ_GRASPED, column))

__all__ = ["KIND"]
