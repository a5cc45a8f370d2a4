"""swarm2d benchmarks: print us per robot-step, episodes/s and friends. Never run as timed tests.

Usage::

    python tools/bench.py                 # every section
    python tools/bench.py physics neuro   # some sections

Each section lives in ``tools/bench_<name>.py`` with a ``main()`` that prints its own table.
"""

from __future__ import annotations

import importlib
import sys
import time
from pathlib import Path

SECTIONS = ("physics", "numba2d", "pybullet", "neuro", "world", "episode", "compiled", "evolution", "workers")


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    wanted = argv or list(SECTIONS)
    unknown = [s for s in wanted if s not in SECTIONS]
    if unknown:
        print(f"bench.py: unknown section(s) {', '.join(unknown)}; valid: {', '.join(SECTIONS)}",
              file=sys.stderr)
        return 2
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    for name in wanted:
        try:
            module = importlib.import_module(f"bench_{name}")
        except ModuleNotFoundError as exc:
            if exc.name != f"bench_{name}":
                raise
            print(f"== {name}: no tools/bench_{name}.py yet\n")
            continue
        print(f"== {name}")
        t0 = time.perf_counter()
        saved, sys.argv = sys.argv, [f"bench_{name}.py"]  # each section parses its own (default) options
        try:
            module.main()
        finally:
            sys.argv = saved
        print(f"   ({time.perf_counter() - t0:.1f} s)\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
