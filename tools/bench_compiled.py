"""Whole batched episodes in one compiled call (numba2d) against the per-tick path on the same backend.

The thesis's experiment 1 (``task_switching``: 3 robots, 3 cubes, 4000 ticks) and experiment 2
(``communication``: 4 robots, IR, 2000 ticks) on ``numba2d``, ``B`` episodes in lockstep through
:meth:`swarm2d.episode.EpisodeRunner.run_batch` with ``compiled=True`` (every tick inside numba,
:mod:`swarm2d.compiled`) and ``compiled=False`` (``WorldBatch.tick`` from Python each tick); random genomes,
sensor noise on. Figures: microseconds of thread CPU time (``time.thread_time``) per robot-step, best of
``--repeats`` after a warm-up run (numba compilation), the fitness included. The two paths give the same
scores bit for bit (``tests/world/test_compiled.py``).

Run ``python tools/bench_compiled.py`` (or ``python tools/bench.py compiled``).
"""

from __future__ import annotations

import argparse

from bench_episode import measure

CONFIGS = ("task_switching", "communication")


def main(argv: list[str] | None = None) -> list[dict]:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=2, help="timed runs per cell (best is reported)")
    ap.add_argument("--configs", nargs="*", default=list(CONFIGS))
    ap.add_argument("--batch", default="32,64", help="episodes in lockstep per run")
    ap.add_argument("--paths", default="compiled,per-tick")
    args = ap.parse_args(argv if argv is not None else [])
    rows = []
    print(f"{'config':16s} {'path':9s} {'B':>3s} {'N':>2s} {'ticks':>5s} {'us/robot-step':>14s} "
          f"{'episodes/s':>10s} {'wall us/r-s':>11s}")
    for config in args.configs:
        for batch in (int(b) for b in args.batch.split(",")):
            for path in args.paths.split(","):
                r = measure(config, "numba2d", args.repeats, batch=batch, compiled=path == "compiled")
                rows.append({**r, "path": path})
                print(f"{config:16s} {path:9s} {batch:3d} {r['robots']:2d} {r['ticks']:5d} "
                      f"{r['us_per_robot_step']:14.2f} {r['episodes_per_s']:10.2f} "
                      f"{r['wall_us_per_robot_step']:11.2f}", flush=True)
    return rows


if __name__ == "__main__":
    import sys

    sys.path.insert(0, __import__("os").path.dirname(__file__))
    main(sys.argv[1:])
