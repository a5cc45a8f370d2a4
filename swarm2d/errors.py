"""Errors users see: one line saying what is wrong, where (JSON path, file, line) and what was expected."""

from __future__ import annotations

from neuro.checks import CheckError

ECHO_LIMIT = 80
"""User input (keys, values) echoed in a ConfigError is cut to this many characters."""


def _cut(text: str, limit: int) -> str:
    """Every run of more than ``limit`` non-blank characters of ``text`` cut with ``...``."""
    import re
    return re.sub(r"\S{%d,}" % (limit + 1), lambda m: m.group(0)[: limit - 3] + "...", text)


class Swarm2DError(Exception):
    """Base of every error the CLI reports as one line (exit code 2) instead of a traceback."""


class ConfigError(Swarm2DError, CheckError):
    """A bad configuration value (the :class:`neuro.checks.CheckError` of swarm2d, with the file).

    Args:
        path: JSON path of the offending value, e.g. ``world.objects.robotA.num_instances``.
        message: what is wrong and what was expected.
        source: optional file name the config came from.
    """

    def __init__(self, path: str, message: str, source: str | None = None):
        # user input echoed in the path or the message (a key, a value) is cut to ~80 characters
        path, message = _cut(str(path), ECHO_LIMIT), _cut(str(message), ECHO_LIMIT)
        self.path = path
        self.message = message
        self.source = source
        where = f"{source}: " if source else ""
        Exception.__init__(self, f"{where}{path}: {message}")


# -- the error boundary of every command ---------------------------------------------------------------

import errno as _errno  # noqa: E402
import os as _os  # noqa: E402
import re as _re  # noqa: E402
import sys as _sys  # noqa: E402

MAX_TOKEN = 200
"""Longest run of non-blank characters shown in an error line (longer ones are cut with an ellipsis;
values echoed by :class:`ConfigError` are already cut at :data:`ECHO_LIMIT`)."""
MAX_LINE = 600
"""Longest error line (longer ones are cut with an ellipsis)."""
REPORT_TO = "the swarm2d maintainers"
"""Where internal errors are to be reported (printed with the traceback's file); the project has no public
tracker address yet: set one here when it has."""

_LONG_TOKEN = _re.compile(r"\S{%d,}" % (MAX_TOKEN + 1))


def shorten(text: object, limit: int = MAX_TOKEN) -> str:
    """``text`` on one line, cut to ``limit`` characters with ``...`` (for echoing user input)."""
    s = " ".join(str(text).split())
    return s if len(s) <= limit else s[: max(0, limit - 3)] + "..."


def one_line(text: str) -> str:
    """An error message as one line: newlines folded, any run of more than :data:`MAX_TOKEN` non-blank
    characters cut, the whole cut at :data:`MAX_LINE` characters."""
    s = " ".join(str(text).split())
    s = _LONG_TOKEN.sub(lambda m: m.group(0)[: MAX_TOKEN - 3] + "...", s)
    return s if len(s) <= MAX_LINE else s[: MAX_LINE - 3] + "..."


class InputTooLarge(Swarm2DError):
    """A size beyond what the program can hold in memory (raised for MemoryError at a user's request)."""


def _user_error_types() -> tuple[type, ...]:
    """Exception classes that always mean bad input (defined in modules the boundary does not import
    eagerly: only those already imported are looked up)."""
    found: list[type] = [Swarm2DError, CheckError]  # CheckError: TopologyError, NeatConfigError, ...
    for module, name in (("swarm2d.checkpoint", "CheckpointError"), ("backends", "UnknownBackendError")):
        mod = _sys.modules.get(module)
        cls = getattr(mod, name, None) if mod is not None else None
        if isinstance(cls, type):
            found.append(cls)
    return tuple(found)


def describe_os_error(exc: OSError, action: str = "") -> str:
    """``FILE: what failed (strerror)`` of an OSError, e.g. ``runs/x/ckpt.json: cannot write: No space
    left on device``."""
    name = exc.filename if exc.filename is not None else ""
    what = exc.strerror or type(exc).__name__
    hint = ""
    if exc.errno == _errno.ENOSPC:
        hint = " (the disk is full: free space and resume with -r)"
    elif exc.errno in (_errno.EACCES, _errno.EPERM, _errno.EROFS):
        hint = " (choose a writable place, e.g. with --out)"
    where = f"{name}: " if name else ""
    return f"{where}{action + ': ' if action else ''}{what}{hint}"


def error_line(exc: BaseException) -> tuple[int, str]:
    """``(exit code, one line)`` for an exception reaching a command's boundary; ``exit code`` 1 means an
    internal error (a bug), for which the caller writes the traceback somewhere (see :func:`run_command`).
    """
    if isinstance(exc, _user_error_types()):
        return 2, one_line(f"swarm2d: error: {exc}")
    if isinstance(exc, UnicodeDecodeError):
        return 2, one_line(f"swarm2d: error: input is not UTF-8 text ({exc.reason} at byte {exc.start}); "
                           f"save the file as UTF-8")
    if isinstance(exc, RecursionError):
        return 2, "swarm2d: error: input nested too deeply (a JSON file nested thousands of levels deep?)"
    if isinstance(exc, MemoryError):
        return 2, ("swarm2d: error: out of memory: a size in the config or the arguments is too large "
                   "(population, trials, steps, robots?)")
    if isinstance(exc, OSError) and exc.errno is not None:
        return 2, one_line(f"swarm2d: error: {describe_os_error(exc)}")
    return 1, ""


def _traceback_file() -> str | None:
    """The file of the root logger's first FileHandler (the run's log.txt), if any."""
    import logging
    for h in logging.getLogger().handlers:
        name = getattr(h, "baseFilename", None)
        if name and getattr(h, "_swarm2d", False):
            return name
    return None


def _to_log_file(level: int, message: str) -> None:
    """Write one record to the command's log file handlers only (see :func:`_traceback_file`)."""
    import logging
    rec = logging.LogRecord("swarm2d", level, __file__, 0, message, None, None)
    for h in logging.getLogger().handlers:
        if getattr(h, "baseFilename", None) and getattr(h, "_swarm2d", False):
            h.handle(rec)


def run_command(func, args) -> int:
    """Run one command ``func(args)`` behind the error boundary (what :func:`swarm2d.cli.main` does for
    every subcommand, those added later included).

    * bad input (:class:`Swarm2DError` and the other validation errors, undecodable or too deeply nested
      files, MemoryError from an absurd size, OSError of a path): one line ``swarm2d: error: ...`` on stderr,
      exit code 2;
    * Ctrl-C not handled by the command: ``swarm2d: interrupted``, exit 130;
    * anything else is an internal error: its traceback goes to the run's log.txt (when a run logs to one)
      or a temporary file, and one line says where and where to report it; exit code 1.
    """
    import logging
    import tempfile
    import traceback
    try:
        return int(func(args) or 0)
    except KeyboardInterrupt:
        if not getattr(args, "_interrupt_reported", False):  # a second Ctrl-C after the command's message
            print("swarm2d: interrupted", file=_sys.stderr)
        return 130
    except SystemExit:
        raise
    except BaseException as exc:  # noqa: BLE001 - the boundary
        code, line = error_line(exc)
        if code == 2:
            _to_log_file(logging.ERROR, line)  # the run's log.txt keeps it too (not stderr a second time)
            print(line, file=_sys.stderr)
            return 2
        tb = traceback.format_exc()
        where = _traceback_file()
        try:
            if where is not None:
                _to_log_file(logging.ERROR, f"internal error:\n{tb}")
            else:
                fd, where = tempfile.mkstemp(prefix="swarm2d-traceback-", suffix=".txt")
                with _os.fdopen(fd, "w", encoding="utf-8") as fh:
                    fh.write(tb)
        except OSError:
            where = "(could not be written)"
        print(one_line(f"swarm2d: internal error: {type(exc).__name__}: {shorten(exc, 200)}; this is a bug: "
                       f"the traceback is in {where}; please report it with that file to {REPORT_TO}"),
              file=_sys.stderr)
        return 1
