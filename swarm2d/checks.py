"""The validators of swarm2d's config parsers: :mod:`neuro.checks` bound to :class:`ConfigError`.

The same readers check the ``topology`` (in :mod:`neuro.topology`), NEAT's ``params`` and every swarm2d
section, so a mistake reads the same wherever it is made (``world.objects.robotA.sensors.
distance_sensor3D.range: expected a number > 0.0, got -1``). Each returns the checked value or raises a
one-line :class:`ConfigError` naming the JSON path:

* :func:`obj` (a JSON object), :func:`keys` (unknown keys with a did-you-mean, missing required keys);
* :func:`num` (finite, bounded, ``integer=True`` for counts), :func:`boolean`, :func:`string`,
  :func:`color`, :func:`choice`, :func:`robot_indices`;
* :func:`preset`: a block's own ``preset`` key (:data:`PRESETS`, docs/world.md).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from neuro.checks import Checks
from swarm2d.errors import ConfigError

_CHECKS = Checks(ConfigError)

obj = _CHECKS.obj
keys = _CHECKS.keys
num = _CHECKS.num
boolean = _CHECKS.boolean
string = _CHECKS.string
choice = _CHECKS.choice

#: values of the ``preset`` keys: the thesis's constants (the default) or the original code's.
PRESETS = ("thesis", "original")


def color(value: Any, path: str) -> str:
    """A non-empty colour name."""
    return string(value, path, what="a colour name")


def preset(d: Mapping, path: str, default: str) -> str:
    """The block's own ``preset`` key (one of :data:`PRESETS`), else ``default`` (the world's)."""
    return choice(d["preset"], f"{path}.preset", PRESETS) if "preset" in d else default


def robot_indices(value: Any, path: str, n: int | None = None) -> tuple[int, ...]:
    """A list of distinct robot indices ``0 .. n - 1`` (no upper bound when ``n`` is None)."""
    if not isinstance(value, list):
        raise ConfigError(path, f"expected a list of robot indices, e.g. [1, 2, 3], got {value!r}")
    hi = None if n is None else n - 1
    out = tuple(int(num(v, f"{path}[{i}]", lo=0, hi=hi, integer=True)) for i, v in enumerate(value))
    if len(set(out)) != len(out):
        raise ConfigError(path, f"a robot is listed twice in {value!r}")
    return out


__all__ = ["PRESETS", "boolean", "choice", "color", "keys", "num", "obj", "preset", "robot_indices", "string"]
