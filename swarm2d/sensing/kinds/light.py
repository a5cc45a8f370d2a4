"""Light sensor of one colour, thesis Eq. 3.5 (config key ``<color>_light_sensor``).

``phi_LS,j = clip(sum_l c_l (exp(-lambda_rho rho_rl - lambda_phi phi_rl,j^p) + eps), 0, 1)`` with
``rho_rl = sqrt(|x_l - x_r|^2 + h_l^2)`` (the light's height ``h_l`` above the floor included) and ``c_l`` =
1 for lights of the sensor's colour within both the sensor's and the light's range. Each light of the
colour adds its own ``N(0, sigma^2)`` noise, i.e. ``sigma sqrt(L_c)`` in total.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

from swarm2d import checks
from swarm2d.sensing.base import SECTOR_KEYS, SectorParams, SensorKind, parse_sector
from swarm2d.sensing.tables import REDUCE_SUM, TARGET_LIGHT

#: thesis (default) and original-code constants (docs/world.md).
LIGHT_THESIS = SectorParams(range=20.0, lambda_rho=0.15, lambda_phi=0.75, phi_exponent=2.0,
                            half_aperture=math.pi, noise_sigma=0.1, occlusion=False, self_occlusion=False)
LIGHT_ORIGINAL = SectorParams(range=20.0, lambda_rho=0.1, lambda_phi=1.0, phi_exponent=1.0,
                              half_aperture=math.radians(135.0), noise_sigma=0.05, occlusion=True,
                              self_occlusion=True)
KEY = re.compile(r"^([A-Za-z]+)_light_sensor$")


@dataclass(frozen=True)
class LightSensorParams:
    """Light sensor of one colour (Eq. 3.5); ``color`` from the config key ``<color>_light_sensor``."""

    color: str
    sector: SectorParams = LIGHT_THESIS


def parse(key, d, path, preset):
    checks.keys(d, path, SECTOR_KEYS)
    base = LIGHT_ORIGINAL if preset == "original" else LIGHT_THESIS
    return LightSensorParams(KEY.match(key).group(1), parse_sector(d, path, base))


def add_rows(p: LightSensorParams, column, plan):
    """One ``REDUCE_SUM`` client over the lights of the colour, noise scaled by ``sqrt(L_c)``."""
    sp = p.sector
    want = plan.color_code(p.color)
    sel = [li for li, c in enumerate(plan.light_colors) if c == want]
    plan.sector(sp, [(TARGET_LIGHT, li, True, float(plan.light_heights[li]) ** 2,
                      min(float(plan.light_ranges[li]), sp.range)) for li in sel],
                REDUCE_SUM, column, scale=math.sqrt(len(sel)))


KIND = SensorKind(name="light", keys=("<color>_light_sensor",), params=LightSensorParams,
                  presets={"thesis": LIGHT_THESIS, "original": LIGHT_ORIGINAL}, parse=parse,
                  width=lambda p: p.sector.n_sectors, add_rows=add_rows, pattern=KEY.pattern)

__all__ = ["LightSensorParams", "LIGHT_THESIS", "LIGHT_ORIGINAL", "KIND"]
