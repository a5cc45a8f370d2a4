"""Ground sensor ``ground_sensor``, thesis Eq. 3.6: ``c_gs H(rho_gs - |x_gs - x_r|)``, 1 when the robot
centre is inside (or on the border of) a ground area of the sensor's colour; every area when ``color`` is
None (the original code)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from swarm2d import checks
from swarm2d.sensing.base import SensorKind
from swarm2d.sensing.tables import READ_GROUND


@dataclass(frozen=True)
class GroundSensorParams:
    """Ground sensor (Eq. 3.6); ``color`` None senses every ground area (the original code)."""

    color: str | None = "grey"


PRESETS = {"thesis": GroundSensorParams("grey"), "original": GroundSensorParams(None)}


def parse(key, d, path, preset):
    checks.keys(d, path, ("color", "preset"))
    color = PRESETS[preset].color
    if "color" in d:
        color = None if d["color"] in (None, "any") else checks.color(d["color"], f"{path}.color")
    return GroundSensorParams(color)


def add_rows(p: GroundSensorParams, column, plan):
    """One ``READ_GROUND`` scalar over the areas of the colour (all of them for None)."""
    if p.color is None:
        match = np.ones(len(plan.ground_colors), dtype=np.bool_)
    else:
        match = plan.ground_colors == plan.color_code(p.color)
    plan.scalar(READ_GROUND, column, ground_match=match)


KIND = SensorKind(name="ground", keys=("ground_sensor",), params=GroundSensorParams, presets=PRESETS,
                  parse=parse, width=lambda p: 1, add_rows=add_rows)

__all__ = ["GroundSensorParams", "KIND"]
