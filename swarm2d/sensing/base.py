"""What every sensor kind is made of: :class:`SensorKind` (the registry's entries), the constants of the
sectorized exponential sensors (:class:`SectorParams`, Eq. 3.3 / 3.5) and their config reader."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np

from swarm2d import checks


@dataclass(frozen=True)
class SectorParams:
    """Constants of a sectorized exponential sensor (Eq. 3.3 / 3.5).

    Attributes:
        n_sectors: number of sectors ``N_s`` (Eq. 3.1).
        range: largest distance ``rho`` sensed (config units).
        lambda_rho: distance decay ``lambda^rho``.
        lambda_phi: misalignment decay ``lambda^phi``.
        phi_exponent: exponent ``p`` on the misalignment (thesis 2, original code 1).
        half_aperture: a target further than this from the sector's heading is not sensed (rad; ``pi``
            means no limit: the thesis; the original code used 67.5 deg for the distance sensor).
        noise_sigma: standard deviation of the additive Gaussian noise (0 disables noise).
        occlusion: targets count only if the ray from the sector's IR device reaches them first.
        self_occlusion: the robot's own body blocks targets behind the device's tangent plane.
        clip: clip the reading to [0, 1].
    """

    n_sectors: int = 4
    range: float = 3.0
    lambda_rho: float = 0.5
    lambda_phi: float = 1.5
    phi_exponent: float = 2.0
    half_aperture: float = math.pi
    noise_sigma: float = 0.1
    occlusion: bool = True
    self_occlusion: bool = True
    clip: bool = True

    def vector(self) -> np.ndarray:
        """The ``(6,)`` vector ``[n_sectors, lambda_rho, lambda_phi, phi_exponent, half_aperture,
        self_occlusion (0/1)]`` of the fused pass's ``sector_consts`` rows."""
        return np.array([self.n_sectors, self.lambda_rho, self.lambda_phi, self.phi_exponent,
                         self.half_aperture, 1.0 if self.self_occlusion else 0.0])


#: the keys of a sector sensor's config block: ``key: (lower bound, upper bound, lower bound open)``.
SECTOR_NUMBERS = {
    "range": (0.0, None, True),
    "lambda_rho": (0.0, None, False),
    "lambda_phi": (0.0, None, False),
    "phi_exponent": (0.0, None, True),
    "half_aperture": (0.0, math.pi, True),
    "noise_sigma": (0.0, None, False),
}
SECTOR_BOOLS = ("occlusion", "self_occlusion", "clip")
SECTOR_KEYS = ("n_sectors", *SECTOR_NUMBERS, *SECTOR_BOOLS, "preset")


def parse_sector(d: Mapping, path: str, base: SectorParams) -> SectorParams:
    """``base`` with the sector keys that ``d`` sets (each checked; JSON path ``path.<key>``)."""
    kw = {}
    if "n_sectors" in d:
        kw["n_sectors"] = checks.num(d["n_sectors"], f"{path}.n_sectors", lo=1, integer=True)
    for key, (lo, hi, lo_open) in SECTOR_NUMBERS.items():
        if key in d:
            kw[key] = checks.num(d[key], f"{path}.{key}", lo=lo, hi=hi, lo_open=lo_open)
    for key in SECTOR_BOOLS:
        if key in d:
            kw[key] = checks.boolean(d[key], f"{path}.{key}")
    return dataclasses.replace(base, **kw)


@dataclass(frozen=True)
class ScalarSensorParams:
    """Parameterless sensors (``object_grasped_sensor``, ``task_sensor``)."""


@dataclass(frozen=True, eq=False)
class SensorKind:
    """One kind of sensor, as the registry :data:`swarm2d.sensing.SENSORS` holds it.

    Attributes:
        name: short name (``"light"``).
        keys: the config keys of the kind in a robot's ``sensors`` block (``"<color>_light_sensor"``
            stands for the keys ``pattern`` matches).
        params: the parameters dataclass.
        presets: ``{preset name: default parameters}`` (``thesis``, ``original``; a kind whose defaults
            depend on its key, the light sensor's colour, gives the defaults of its ``sector`` part).
        parse: ``parse(key, block, path, preset) -> params``: the config block at JSON path ``path``
            (errors: :class:`swarm2d.errors.ConfigError` naming ``path.<key>``), ``preset`` the world's.
        width: ``width(params) -> int``: observation columns per robot.
        add_rows: ``add_rows(params, column, plan)``: the kind's rows of the fused pass for its block of
            observation columns starting at ``column`` (:class:`swarm2d.sensing.plan.PlanBuilder`).
        pattern: regular expression of the keys (None: exactly ``keys``).
        stimuli: layout-key suffixes of the kind's stimuli (``""``: the config key itself;
            ``":msg"``: ``IR_receiver:msg``).
    """

    name: str
    keys: tuple[str, ...]
    params: type
    presets: Mapping[str, object]
    parse: Callable[[str, Mapping, str, str], object]
    width: Callable[[object], int]
    add_rows: Callable[[object, int, object], None]
    pattern: str | None = None
    stimuli: tuple[str, ...] = ("",)


__all__ = ["SectorParams", "ScalarSensorParams", "SensorKind", "parse_sector", "SECTOR_KEYS",
           "SECTOR_NUMBERS", "SECTOR_BOOLS"]
