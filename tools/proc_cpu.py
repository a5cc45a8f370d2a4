"""Run a command and report its wall time and the CPU time (user + sys) of it and all its descendants,
sampled from /proc every 0.2 s (worker processes of a pool are not always waited for, so the rusage that
``/usr/bin/time`` reports can miss them). Linux only. Usage: ``python tools/proc_cpu.py CMD ARGS...``
"""

from __future__ import annotations

import os
import subprocess
import sys
import time

TICK = os.sysconf("SC_CLK_TCK")


def _tree(root: int) -> dict[int, float]:
    """CPU seconds (utime + stime) of ``root`` and its descendants now, per pid."""
    stats = {}
    for d in os.listdir("/proc"):
        if not d.isdigit():
            continue
        try:
            with open(f"/proc/{d}/stat") as fh:
                s = fh.read()
        except OSError:
            continue
        rest = s[s.rindex(")") + 2:].split()
        stats[int(d)] = (int(rest[1]), (int(rest[11]) + int(rest[12])) / TICK)  # ppid, cpu
    keep, frontier = {}, [root]
    while frontier:
        p = frontier.pop()
        if p in stats:
            keep[p] = stats[p][1]
        frontier += [c for c, (pp, _) in stats.items() if pp == p]
    return keep


def main() -> int:
    t0 = time.perf_counter()
    proc = subprocess.Popen(sys.argv[1:])
    seen: dict[int, float] = {}
    while proc.poll() is None:
        for pid, cpu in _tree(proc.pid).items():
            seen[pid] = max(cpu, seen.get(pid, 0.0))
        time.sleep(0.2)
    wall = time.perf_counter() - t0
    per = sorted(seen.values(), reverse=True)
    print(f"proc_cpu: rc={proc.returncode} wall={wall:.1f} s cpu={sum(per):.1f} s over {len(per)} processes "
          f"(largest: {', '.join(f'{c:.1f}' for c in per[:4])} s)", file=sys.stderr)
    return proc.returncode


if __name__ == "__main__":
    sys.exit(main())
