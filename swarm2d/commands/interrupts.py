"""SIGTERM as Ctrl-C for ``swarm2d evolve``, raised only where Python can unwind it.

A signal's Python handler runs in whatever Python frame the main thread is executing. When that frame
is inside a callback that foreign C code invoked (llvmlite's object-cache hooks while numba compiles,
pymunk's collision callbacks through cffi), an exception raised there cannot cross the C frames: the
interpreter prints "Exception ignored on calling ctypes callback function" and drops it, and the
compilation or the physics step goes on as if nothing happened. So the handler defers: while such a
frame is on the stack it only records the interrupt and polls (a 20 ms interval timer) until the stack is
back in code that can unwind, then raises ``KeyboardInterrupt`` there.
"""

from __future__ import annotations

import contextlib
import importlib.util
import os
import signal
import threading

POLL_S = 0.02
"""Interval (s) at which a deferred interrupt checks whether the stack has left foreign callbacks."""

_FOREIGN_PACKAGES = ("llvmlite", "pymunk", "cffi")
"""Packages whose Python code runs as callbacks of C code (no exception crosses back)."""


def _package_dirs(names) -> tuple[str, ...]:
    dirs = []
    for name in names:
        spec = importlib.util.find_spec(name)  # a top-level spec: the package is not imported
        if spec is not None and spec.submodule_search_locations:
            dirs.extend(os.path.join(d, "") for d in spec.submodule_search_locations)
    return tuple(dirs)


def in_foreign_callback(frame, prefixes: tuple[str, ...]) -> bool:
    """Whether ``frame`` or one of its callers runs code from a file under one of ``prefixes``."""
    while frame is not None:
        if frame.f_code.co_filename.startswith(prefixes):
            return True
        frame = frame.f_back
    return False


@contextlib.contextmanager
def terminate_as_interrupt():
    """While active, SIGTERM (``kill PID``, a cluster scheduler's notice before the end of a job) stops
    the run as Ctrl-C does: ``KeyboardInterrupt``, so a checkpoint of the last completed generation, then
    exit code 130. A run started in the background by a non-interactive shell ignores SIGINT, so this is
    its way to stop cleanly. Worker processes forked meanwhile keep SIGTERM's default (they just end).

    The interrupt is raised at once unless the main thread is inside a foreign callback (module
    docstring); then it is raised at the first moment, polled every :data:`POLL_S`, when it is not. A
    deferred interrupt re-sends itself to the process rather than raising from the timer, so that code
    which blocks SIGINT and SIGTERM (a checkpoint write) still receives it only when it unblocks them.
    From the raise on, SIGINT and SIGTERM are ignored: the run is already ending, and a second Ctrl-C (a
    double press, or a terminal's SIGINT to the whole process group twice) must neither interrupt the
    interruption's message nor kill the interpreter's exit (death by SIGINT instead of exit code 130).
    A body that ends while an interrupt is still deferred raises it on exit."""
    main_pid = os.getpid()
    main_thread = threading.main_thread().ident
    timers = hasattr(signal, "setitimer")  # POSIX; elsewhere the interrupt is raised where it lands
    foreign = _package_dirs(_FOREIGN_PACKAGES) if timers else ()
    state = {"pending": None, "raised": False}

    def poll(on: bool) -> None:
        if timers:
            signal.setitimer(signal.ITIMER_REAL, POLL_S if on else 0.0, POLL_S if on else 0.0)

    def handler(signum, frame):
        if os.getpid() != main_pid:  # a forked worker: die as if no handler were installed
            signal.signal(signum, signal.SIG_DFL)
            os.kill(os.getpid(), signum)
            return
        if state["raised"]:
            return
        if in_foreign_callback(frame, foreign):
            if state["pending"] is None:
                state["pending"] = signum
            poll(True)  # (again, when the re-sent signal lands in a callback once more)
            return
        state["raised"] = True
        state["pending"] = None
        poll(False)
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        signal.signal(signal.SIGTERM, signal.SIG_IGN)
        raise KeyboardInterrupt

    def retry(signum, frame):
        if os.getpid() != main_pid:
            return
        pending = state["pending"]
        if pending is None or state["raised"] or in_foreign_callback(frame, foreign):
            return
        poll(False)
        signal.pthread_kill(main_thread, pending)  # through the main thread's signal mask, to the handler

    try:
        previous = signal.signal(signal.SIGTERM, handler)
    except ValueError:  # not the main thread of the interpreter: leave signals alone
        yield
        return
    previous_alarm = signal.signal(signal.SIGALRM, retry) if timers else None
    previous_int = signal.getsignal(signal.SIGINT)
    own_int = previous_int is signal.default_int_handler  # not when SIGINT is ignored (a background run)
    if own_int:
        signal.signal(signal.SIGINT, handler)
    completed = False
    try:
        yield
        completed = True
    finally:
        poll(False)
        if timers:
            signal.signal(signal.SIGALRM, previous_alarm)
        if not state["raised"]:
            if state["pending"] is not None and completed:
                state["raised"] = True
                signal.signal(signal.SIGINT, signal.SIG_IGN)
                signal.signal(signal.SIGTERM, signal.SIG_IGN)
                raise KeyboardInterrupt
            signal.signal(signal.SIGTERM, previous)
            if own_int:
                signal.signal(signal.SIGINT, previous_int)

