"""Colour sensor ``color_sensor`` (thesis 3.2.3): ``1`` in sector ``j`` if a free cube of the colour is
within range and the half-aperture of the sector and visible from its device, else ``0``. Carried cubes
are not seen. No noise (binary reading)."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

from backends.rays import KIND_CUBE
from swarm2d import checks
from swarm2d.sensing.base import SectorParams, SensorKind
from swarm2d.sensing.tables import REDUCE_ANY


@dataclass(frozen=True)
class ColorSensorParams:
    """Colour sensor: binary per sector, a free cube of ``color`` within ``range`` and ``half_aperture``.

    ``half_aperture`` None means the sector's own area, ``pi / n_sectors`` (thesis: "within the sector
    area"); the original code used 67.5 deg.
    """

    color: str = "blue"
    n_sectors: int = 4
    range: float = 3.0
    half_aperture: float | None = None
    occlusion: bool = True
    self_occlusion: bool = True

    @property
    def aperture(self) -> float:
        """Effective half-aperture, rad."""
        return math.pi / self.n_sectors if self.half_aperture is None else self.half_aperture

    def sector(self) -> SectorParams:
        """The geometric constants as :class:`SectorParams` (no decay: every candidate counts 1)."""
        return SectorParams(n_sectors=self.n_sectors, range=self.range, lambda_rho=0.0, lambda_phi=0.0,
                            phi_exponent=1.0, half_aperture=self.aperture, noise_sigma=0.0,
                            occlusion=self.occlusion, self_occlusion=self.self_occlusion, clip=True)


PRESETS = {"thesis": ColorSensorParams(), "original": ColorSensorParams(half_aperture=math.radians(67.5))}


def parse(key, d, path, preset):
    checks.keys(d, path, ("color", "n_sectors", "range", "half_aperture", "occlusion", "self_occlusion",
                          "preset"))
    kw = {}
    if "color" in d:
        kw["color"] = checks.color(d["color"], f"{path}.color")
    if "n_sectors" in d:
        kw["n_sectors"] = checks.num(d["n_sectors"], f"{path}.n_sectors", lo=1, integer=True)
    if "range" in d:
        kw["range"] = checks.num(d["range"], f"{path}.range", lo=0.0, lo_open=True)
    if "half_aperture" in d:
        kw["half_aperture"] = checks.num(d["half_aperture"], f"{path}.half_aperture", lo=0.0, hi=math.pi,
                                         lo_open=True)
    for b in ("occlusion", "self_occlusion"):
        if b in d:
            kw[b] = checks.boolean(d[b], f"{path}.{b}")
    return dataclasses.replace(PRESETS[preset], **kw)


def add_rows(p: ColorSensorParams, column, plan):
    """One ``REDUCE_ANY`` client over the cubes of the colour."""
    sp = p.sector()
    want = plan.color_code(p.color)
    plan.sector(sp, [(KIND_CUBE, k, plan.cube_colors[k] == want, 0.0, sp.range) for k in range(plan.m)],
                REDUCE_ANY, column, noisy=False)


KIND = SensorKind(name="color", keys=("color_sensor",), params=ColorSensorParams, presets=PRESETS,
                  parse=parse, width=lambda p: p.n_sectors, add_rows=add_rows)

__all__ = ["ColorSensorParams", "KIND"]
