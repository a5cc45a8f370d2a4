"""A SIGTERM that lands in a callback of C code (the way llvmlite calls numba while it compiles) is not
lost: terminate_as_interrupt defers it until the stack has left the callback and raises it there."""

from __future__ import annotations

import ctypes
import ctypes.util
import os
import signal
import sys
import time

import pytest

from swarm2d.commands import interrupts

CALLBACK_MODULE = '''
import os, signal, time

def compare(a, b):
    """qsort's comparison: the first call sends SIGTERM to this process and keeps running Python code
    in the callback for 0.1 s (the handler runs meanwhile, in this frame)."""
    global sent
    if not sent:
        sent = True
        os.kill(os.getpid(), signal.SIGTERM)
        end = time.monotonic() + 0.1
        while time.monotonic() < end:
            time.sleep(0.001)
    return a[0] - b[0]

sent = False
'''


@pytest.fixture
def foreign(tmp_path, monkeypatch):
    """A package ``foreignpkg`` whose ``compare`` runs as qsort's ctypes callback (``foreignpkg.dropped``
    collects the exceptions the interpreter reports as ignored, "Exception ignored on calling ctypes
    callback function"); the process's SIGINT and SIGTERM handlers restored afterwards (an interrupt
    leaves them ignored, as a CLI run ends)."""
    pkg = tmp_path / "foreignpkg"
    pkg.mkdir()
    (pkg / "__init__.py").write_text(CALLBACK_MODULE)
    monkeypatch.syspath_prepend(str(tmp_path))
    saved = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM, signal.SIGALRM)}
    import foreignpkg
    foreignpkg.sent = False
    foreignpkg.dropped = []
    monkeypatch.setattr(sys, "unraisablehook", lambda u: foreignpkg.dropped.append(u.exc_type))
    yield foreignpkg
    for s, h in saved.items():
        signal.signal(s, h)
    sys.modules.pop("foreignpkg", None)


def _sort_through_c(compare) -> list[int]:
    libc = ctypes.CDLL(ctypes.util.find_library("c"))
    cmp_t = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.POINTER(ctypes.c_int), ctypes.POINTER(ctypes.c_int))
    values = (ctypes.c_int * 5)(5, 1, 4, 2, 3)
    libc.qsort(values, len(values), ctypes.sizeof(ctypes.c_int), cmp_t(compare))
    return list(values)


def test_sigterm_in_a_c_callback_is_raised_after_the_callback(foreign, monkeypatch):
    monkeypatch.setattr(interrupts, "_FOREIGN_PACKAGES", ("foreignpkg",))
    reached = []
    with pytest.raises(KeyboardInterrupt), interrupts.terminate_as_interrupt():
        reached.append(_sort_through_c(foreign.compare))  # the whole sort completes, uninterrupted
        deadline = time.monotonic() + 5.0
        while time.monotonic() < deadline:  # where the interrupt arrives: within one poll interval
            time.sleep(0.001)
        reached.append("not interrupted")
    assert foreign.sent
    assert reached == [[1, 2, 3, 4, 5]]
    assert foreign.dropped == []
    assert signal.getsignal(signal.SIGTERM) is signal.SIG_IGN  # the run is ending: further signals ignored


def test_without_the_deferral_the_interrupt_is_lost_in_the_callback(foreign, monkeypatch):
    """What the deferral is for: raised inside the callback, KeyboardInterrupt is printed as ignored and
    dropped (the callback's result with it: the sort may come out wrong), and the code goes on."""
    monkeypatch.setattr(interrupts, "_FOREIGN_PACKAGES", ())
    with interrupts.terminate_as_interrupt():
        out = _sort_through_c(foreign.compare)
    assert foreign.sent and sorted(out) == [1, 2, 3, 4, 5]
    assert foreign.dropped == [KeyboardInterrupt]


def test_in_foreign_callback_walks_the_callers():
    here = sys._getframe()
    assert interrupts.in_foreign_callback(here, (os.path.dirname(__file__),))
    assert not interrupts.in_foreign_callback(here, ("/nonexistent/",))
    prefixes = interrupts._package_dirs(("pymunk", "no_such_package_here"))
    assert len(prefixes) == 1 and prefixes[0].endswith(os.sep) and "pymunk" in prefixes[0]
