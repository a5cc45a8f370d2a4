"""Strict readers of config values: each returns the value or raises :class:`ConfigError` with the JSON path.

Shared by the world-config parser (:mod:`swarm2d.objects`) and the sensor kinds' ``parse``
(:mod:`swarm2d.sensing`), so that both give the same one-line messages (``world.objects.robotA.sensors.
distance_sensor3D.range: expected a value > 0.0, got -1``).
"""

from __future__ import annotations

import math
from collections.abc import Mapping

from swarm2d.errors import ConfigError, did_you_mean

#: values of the ``preset`` keys: the thesis's constants (default) or the original code's.
PRESETS = ("thesis", "original")


def obj(d, path: str) -> Mapping:
    """``d`` if it is a JSON object."""
    if not isinstance(d, Mapping):
        raise ConfigError(path, f"expected an object, got {type(d).__name__} {d!r}")
    return d


def keys(d: Mapping, path: str, allowed, required=()) -> None:
    """Every key of ``d`` is in ``allowed`` (did-you-mean otherwise) and every ``required`` one is there."""
    for key in d:
        if key not in allowed:
            raise ConfigError(f"{path}.{key}", "unknown key" + did_you_mean(str(key), allowed))
    for key in required:
        if key not in d:
            raise ConfigError(f"{path}.{key}", "missing required key")


def num(v, path: str, lo=None, hi=None, integer=False, lo_open=False) -> float:
    """A finite number (not a bool) in ``[lo, hi]`` (``(lo, hi]`` with ``lo_open``); an int if ``integer``."""
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise ConfigError(path, f"expected a number, got {v!r}")
    if not math.isfinite(v):
        raise ConfigError(path, f"expected a finite number, got {v!r}")
    if integer and float(v) != int(v):
        raise ConfigError(path, f"expected an integer, got {v!r}")
    if lo is not None and (v < lo or (lo_open and v == lo)):
        raise ConfigError(path, f"expected a value {'>' if lo_open else '>='} {lo}, got {v!r}")
    if hi is not None and v > hi:
        raise ConfigError(path, f"expected a value <= {hi}, got {v!r}")
    return int(v) if integer else float(v)


def boolean(v, path: str) -> bool:
    """``true`` or ``false`` (not 0/1)."""
    if not isinstance(v, bool):
        raise ConfigError(path, f"expected true or false, got {v!r}")
    return v


def choice(v, path: str, options) -> str:
    """One of the strings ``options``."""
    if not isinstance(v, str) or v not in options:
        raise ConfigError(
            path,
            f"expected one of {', '.join(map(str, options))}, got {v!r}"
            + (did_you_mean(v, options) if isinstance(v, str) else ""),
        )
    return v


def color(v, path: str) -> str:
    """A non-empty colour name."""
    if not isinstance(v, str) or not v:
        raise ConfigError(path, f"expected a colour name, got {v!r}")
    return v


def preset(d: Mapping, path: str, default: str) -> str:
    """The block's own ``preset`` key (one of :data:`PRESETS`), else ``default``."""
    return choice(d["preset"], f"{path}.preset", PRESETS) if "preset" in d else default


__all__ = ["PRESETS", "obj", "keys", "num", "boolean", "choice", "color", "preset"]
