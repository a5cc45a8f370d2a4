"""Errors users see: one line saying what is wrong, where (JSON path, file, line) and what was expected."""

from __future__ import annotations

import difflib
from collections.abc import Iterable


class Swarm2DError(Exception):
    """Base of every error the CLI reports as one line (exit code 2) instead of a traceback."""


class ConfigError(Swarm2DError, ValueError):
    """A bad configuration value.

    Args:
        path: JSON path of the offending value, e.g. ``world.objects.robotA.num_instances``.
        message: what is wrong and what was expected.
        source: optional file name the config came from.
    """

    def __init__(self, path: str, message: str, source: str | None = None):
        self.path = path
        self.message = message
        self.source = source
        where = f"{source}: " if source else ""
        super().__init__(f"{where}{path}: {message}")


def did_you_mean(name: str, options: Iterable[str]) -> str:
    """`` (did you mean 'x'?)`` for the closest option, or a list of the valid ones."""
    options = sorted(options)
    close = difflib.get_close_matches(name, options, n=1)
    if close:
        return f" (did you mean {close[0]!r}?)"
    return f" (expected one of: {', '.join(options)})" if options else ""
