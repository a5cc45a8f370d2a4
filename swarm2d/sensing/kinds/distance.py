"""Distance sensor ``distance_sensor3D`` (also ``distance_sensor``), thesis Eq. 3.3.

``phi_DS,j = max_o exp(-lambda_rho rho_ro - lambda_phi phi_ro,j^p) + eps`` over the other robots (centres),
the free cubes (centres) and the walls (their point closest to the robot centre), counting a candidate
only if the ray from sector ``j``'s IR device first hits that very object. 0 when nothing is sensed;
clipped to [0, 1] (thesis; the original code did not clip).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from backends.rays import KIND_CUBE, KIND_ROBOT, KIND_WALL
from swarm2d import checks
from swarm2d.sensing.base import SECTOR_KEYS, SectorParams, SensorKind, parse_sector
from swarm2d.sensing.tables import REDUCE_MAX

#: thesis (default) and original-code constants (docs/world.md).
DISTANCE_THESIS = SectorParams()
DISTANCE_ORIGINAL = SectorParams(lambda_rho=0.7, lambda_phi=1.0, phi_exponent=1.0,
                                 half_aperture=math.radians(67.5), noise_sigma=0.05, clip=False)


@dataclass(frozen=True)
class DistanceSensorParams:
    """Distance sensor ``distance_sensor3D`` (Eq. 3.3)."""

    sector: SectorParams = DISTANCE_THESIS


def parse(key, d, path, preset):
    checks.keys(d, path, SECTOR_KEYS)
    return DistanceSensorParams(parse_sector(d, path, DISTANCE_ORIGINAL if preset == "original"
                                             else DISTANCE_THESIS))


def add_rows(p: DistanceSensorParams, column, plan):
    """One ``REDUCE_MAX`` client over the robots, cubes and walls."""
    sp = p.sector
    targets = ([(KIND_ROBOT, k, True, 0.0, sp.range) for k in range(plan.n)]
               + [(KIND_CUBE, k, True, 0.0, sp.range) for k in range(plan.m)]
               + [(KIND_WALL, k, True, 0.0, sp.range) for k in range(plan.n_walls)])
    plan.sector(sp, targets, REDUCE_MAX, column)


KIND = SensorKind(name="distance", keys=("distance_sensor3D", "distance_sensor"), params=DistanceSensorParams,
                  presets={"thesis": DistanceSensorParams(DISTANCE_THESIS),
                           "original": DistanceSensorParams(DISTANCE_ORIGINAL)},
                  parse=parse, width=lambda p: p.sector.n_sectors, add_rows=add_rows)

__all__ = ["DistanceSensorParams", "DISTANCE_THESIS", "DISTANCE_ORIGINAL", "KIND"]
