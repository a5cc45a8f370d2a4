"""The sensor registry: :data:`SENSORS` ``{config key: SensorKind}``, found in :mod:`swarm2d.sensing.kinds`.

Every module of :mod:`swarm2d.sensing.kinds` with a module-level ``KIND`` (a
:class:`~swarm2d.sensing.base.SensorKind`) is a sensor kind; nothing else lists them.
"""

from __future__ import annotations

import importlib
import pkgutil
import re
from collections.abc import Mapping

from neuro.checks import did_you_mean
from swarm2d import checks
from swarm2d.errors import ConfigError
from swarm2d.sensing import kinds
from swarm2d.sensing.base import SensorKind


def _discover() -> dict[str, SensorKind]:
    found = {}
    for info in sorted(pkgutil.iter_modules(kinds.__path__), key=lambda m: m.name):
        kind = getattr(importlib.import_module(f"{kinds.__name__}.{info.name}"), "KIND", None)
        if isinstance(kind, SensorKind):
            for key in kind.keys:
                if key in found:
                    raise RuntimeError(f"two sensor kinds claim the key {key!r}")
                found[key] = kind
    return found


#: ``{config key: kind}`` (a kind with a ``pattern`` appears under its key template, e.g.
#: ``"<color>_light_sensor"``).
SENSORS: dict[str, SensorKind] = _discover()
#: the config keys of every kind, templates included.
SENSOR_KEYS = tuple(SENSORS)
_PATTERNS = [(re.compile(k.pattern), k) for k in dict.fromkeys(SENSORS.values()) if k.pattern]
#: example keys shown for the templates in "unknown sensor" messages.
_EXAMPLES = ("red_light_sensor", "yellow_light_sensor")


def kind_of(key: str) -> SensorKind | None:
    """The kind of config key ``key`` (a layout key ``IR_receiver:msg`` counts as ``IR_receiver``), None
    for none."""
    key = key.split(":")[0]
    kind = SENSORS.get(key)
    if kind is None:
        kind = next((k for pattern, k in _PATTERNS if pattern.match(key)), None)
    return kind


def parse_sensor(key: str, d, path: str, preset: str):
    """Parse one entry of a robot group's ``sensors`` block (JSON path ``path``) into its kind's params;
    ``preset`` is the world's (the block's own ``preset`` key wins)."""
    d = checks.obj(d, path)
    preset = checks.preset(d, path, preset)
    kind = kind_of(key) if ":" not in key else None
    if kind is None:
        raise ConfigError(path, "unknown sensor" + did_you_mean(
            key, [k for k in SENSOR_KEYS if "<" not in k] + list(_EXAMPLES)))
    return kind.parse(key, d, path, preset)


def stimuli_of(sensors: Mapping[str, object]) -> list[str]:
    """The layout keys a robot with the config keys ``sensors`` offers (``IR_receiver`` offers
    ``IR_receiver:msg``), the plain ones first."""
    plain, suffixed = [], []
    for key in sensors:
        for suffix in kind_of(key).stimuli:
            (suffixed if suffix else plain).append(key + suffix)
    return plain + suffixed


__all__ = ["SENSORS", "SENSOR_KEYS", "kind_of", "parse_sensor", "stimuli_of"]
