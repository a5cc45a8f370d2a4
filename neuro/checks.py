"""Strict readers of config values and the did-you-mean hint: the one validator set of the project.

Every config section is checked with these (``topology`` by :mod:`neuro.topology`, NEAT's ``params`` by
:mod:`neuro.neat`, ``algorithm`` and ``world`` by :mod:`swarm2d.config`), so that the same mistake gives
the same one-line message wherever it is made::

    topology.dt: expected a number > 0.0, got 0
    world.objects.robotA.num_instances: expected an integer >= 1, got 0
    algorithm.name: expected one of ['NEAT', 'GA', 'CMAES', 'XNES', 'SNES'], got 'NEET' (did you mean 'NEAT'?)
    world.widht: unknown key (did you mean 'width'?)

A :class:`Checks` raises the error class it was made with (``Checks(TopologyError)``, and in swarm2d
``Checks(ConfigError)``, :mod:`swarm2d.checks`), always as ``error(path, message)``; every such class
derives from :class:`CheckError`. This module imports nothing of the project (``neuro`` never imports
``swarm2d``).
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Iterable, Mapping
from typing import Any

import numpy as np

__all__ = ["CheckError", "Checks", "did_you_mean"]

#: the Python types a JSON number may arrive as (configs built in Python may hold numpy scalars)
_NUMBER = (int, float, np.integer, np.floating)
_INTEGER = (int, np.integer)


class CheckError(ValueError):
    """A bad config value: ``path`` (JSON path, e.g. ``topology.ensembles.H.n``) and ``message``.

    ``str(error)`` is ``"path: message"``. Built from one string (``CheckError("path: message")``), the
    path is the text before the first ``": "``.
    """

    def __init__(self, path: str, message: str | None = None):
        if message is None:
            path, sep, rest = str(path).partition(": ")
            path, message = (path, rest) if sep else ("", path)
        self.path = str(path)
        self.message = str(message)
        super().__init__(f"{self.path}: {self.message}" if self.path else self.message)


def did_you_mean(word: Any, options: Iterable[Any], *, fallback: bool = True) -> str:
    """The hint appended to an unknown name: ``" (did you mean 'x'?)"`` for the closest option
    (:func:`difflib.get_close_matches`, cutoff 0.6), else ``" (expected one of: a, b)"`` listing the options
    in sorted order (``""`` with ``fallback=False``, for messages that list them already, or none given)."""
    names = sorted(str(o) for o in options)
    close = difflib.get_close_matches(str(word), names, n=1)
    if close:
        return f" (did you mean {close[0]!r}?)"
    return f" (expected one of: {', '.join(names)})" if names and fallback else ""


class Checks:
    """The validators, each returning the checked value or raising ``error(path, message)``.

    Args:
        error: the exception class raised (a :class:`CheckError` subclass taking ``(path, message)``).
    """

    def __init__(self, error: type[CheckError] = CheckError):
        self.error = error

    def fail(self, path: str, message: str) -> CheckError:
        """The error to raise for ``path`` (``raise check.fail(path, "...")``)."""
        return self.error(path, message)

    def obj(self, value: Any, path: str) -> Mapping:
        """``value`` if it is a JSON object (a Mapping)."""
        if not isinstance(value, Mapping):
            raise self.error(path, f"expected an object, got {type(value).__name__} {value!r}")
        return value

    def keys(self, value: Any, path: str, allowed: Iterable[str], required: Iterable[str] = ()) -> Mapping:
        """``value`` is an object whose keys are all in ``allowed`` (``unknown key`` with a did-you-mean
        otherwise) and that has every ``required`` key (``missing required key``; a set is checked in
        sorted order). Returns ``value``."""
        self.obj(value, path)
        allowed = tuple(allowed)
        for key in value:
            if key not in allowed:
                raise self.error(f"{path}.{key}" if path else str(key),
                                 f"unknown key{did_you_mean(key, allowed)}")
        for key in sorted(required) if isinstance(required, (set, frozenset)) else required:
            if key not in value:
                raise self.error(f"{path}.{key}" if path else key, "missing required key")
        return value

    def num(self, value: Any, path: str, lo: float | None = None, hi: float | None = None,
            integer: bool = False, lo_open: bool = False) -> Any:
        """A finite number (not a boolean) in ``[lo, hi]`` (``(lo, hi]`` with ``lo_open``).

        ``integer``: an integral number (``2.0`` is accepted), returned as an ``int``; else a ``float``.
        """
        kind = "an integer" if integer else "a number"
        if isinstance(value, (bool, np.bool_)) or not isinstance(value, _NUMBER):
            raise self.error(path, f"expected {kind}, got {value!r}")
        if not math.isfinite(value):
            raise self.error(path, f"expected {kind if integer else 'a finite number'}, got {value!r}")
        if integer and not isinstance(value, _INTEGER) and not float(value).is_integer():
            raise self.error(path, f"expected an integer, got {value!r}")
        if lo is not None and (value < lo or (lo_open and value == lo)):
            raise self.error(path, f"expected {kind} {'>' if lo_open else '>='} {lo}, got {value!r}")
        if hi is not None and value > hi:
            raise self.error(path, f"expected {kind} <= {hi}, got {value!r}")
        return int(value) if integer else float(value)

    def boolean(self, value: Any, path: str) -> bool:
        """``true`` or ``false`` (not 0 or 1)."""
        if not isinstance(value, bool):
            raise self.error(path, f"expected true or false, got {value!r}")
        return value

    def string(self, value: Any, path: str, nonempty: bool = True, what: str | None = None) -> str:
        """A string (non-empty unless ``nonempty=False``); ``what`` names it in the message (default
        ``a non-empty string`` / ``a string``)."""
        if not isinstance(value, str) or (nonempty and not value):
            what = what or ("a non-empty string" if nonempty else "a string")
            raise self.error(path, f"expected {what}, got {value!r}")
        return value

    def choice(self, value: Any, path: str, options: Iterable[Any]) -> Any:
        """One of ``options`` (listed in the message in their order, with a did-you-mean)."""
        options = tuple(options)
        if value not in options:
            raise self.error(path, f"expected one of {list(options)}, got {value!r}"
                                   f"{did_you_mean(value, options, fallback=False)}")
        return value
