"""numba2d physics benchmark: microseconds per robot-step (thread CPU time), by world size and batch.

Usage: ``python tools/bench_numba2d.py`` (or ``python tools/bench.py numba2d``). Figures go into docs and
issue notes, never into timed tests.

Two tables:

* **Scale**: one world of ``N`` = 4, 30, 100 robots (and N / 3 cubes) in the 10 x 10 arena, random wheel
  commands (60 % full ahead, changing every 50 steps, as ``check_no_escape``), stepped ``T`` times by one
  compiled loop around :func:`backends.numba2d.step_worlds` (no Python per step: what a whole-episode
  kernel pays), and by ``Numba2DBackend.step`` from Python (one call per step). Issue 13.6 asks 100 robots
  to cost at most 2x per robot-step what 4 cost.
* **Batches**: ``B`` = 64 worlds of the bundled experiments' layouts (exp 1 ``task_switching``: 3 robots,
  3 cubes; exp 2 ``communication``: 4 robots), reset from seeded placements, joined
  (``Numba2DBackend.join_batch``) and stepped by one ``step_worlds`` call per tick.

Each figure is the best of ``--repeats`` runs (the machine is shared; the best run is the least disturbed).
"""

from __future__ import annotations

import argparse
import time

import numba as nb
import numpy as np

from backends.base import RobotSpec, arena_walls
from backends.numba2d import Numba2DBackend, step_worlds


@nb.njit  # not cache=True: numba's cache would not notice a change of step_worlds in another module
def _run(robots, cubes, cube_vel, carried, holder, commands, walls, params, every):
    """``commands.shape[0] * every`` steps, the wheel command switching every ``every`` steps."""
    wheels = np.empty((robots.shape[0], robots.shape[1], 2))
    for k in range(commands.shape[0]):
        wheels[...] = commands[k]
        for _ in range(every):
            step_worlds(robots, cubes, cube_vel, carried, holder, wheels, walls, params)


def _commands(rng, shape, limit, count):
    out = np.empty((count,) + shape)
    for k in range(count):
        cmd = rng.choice([-limit, limit], size=shape)
        ahead = rng.random(shape[:-1]) < 0.6
        cmd[ahead] = limit
        out[k] = cmd
    return out


def _world(n: int, m: int, rng, **kw) -> Numba2DBackend:
    b = Numba2DBackend(**kw)
    side = int(np.ceil(np.sqrt(n)))
    g = np.linspace(-4.2, 4.2, side)
    xy = np.array([(x, y) for y in g for x in g][:n])
    b.add_robots(RobotSpec(), np.column_stack([xy, rng.uniform(-np.pi, np.pi, n)]))
    b.add_cubes(0.2, 0.1, np.column_stack([rng.uniform(-4, 4, (m, 2)), rng.uniform(-np.pi, np.pi, m)]))
    b.add_walls(arena_walls(10, 10))
    return b


def bench_scale(sizes=(4, 30, 100), steps: int = 4000, repeats: int = 3, **kw) -> list[dict]:
    rows = []
    for n in sizes:
        rng = np.random.default_rng(n)
        b = _world(n, max(n // 3, 1), rng, **kw)
        cmds = _commands(rng, (1, n, 2), b.spec.max_wheel_speed_rad_s, steps // 50)
        state = b._rows()[:5]
        _run(*state, cmds[:1], b._walls, b._params, 50)  # compile, settle
        best = np.inf
        for _ in range(repeats):
            t0 = time.thread_time()
            _run(*state, cmds, b._walls, b._params, 50)
            best = min(best, time.thread_time() - t0)
        compiled = best * 1e6 / (steps * n)
        best = np.inf
        for _ in range(repeats):
            t0 = time.thread_time()
            for k in range(steps // 4):
                if k % 50 == 0:
                    b.set_wheel_speeds(cmds[(k // 50) % len(cmds), 0])
                b.step()
            best = min(best, time.thread_time() - t0)
        python = best * 1e6 / (steps // 4 * n)
        rows.append({"robots": n, "cubes": max(n // 3, 1), "compiled_us": compiled, "python_us": python})
    return rows


def bench_batches(configs=("task_switching", "communication"), batch: int = 64, ticks: int = 2000,
                  repeats: int = 3, **kw) -> list[dict]:
    from swarm2d.config import load_experiment
    from swarm2d.episode import EpisodeRunner

    rows = []
    for name in configs:
        runner = EpisodeRunner(load_experiment(name), "numba2d", backend_kwargs=kw)
        worlds = [runner.make_world() for _ in range(batch)]
        for k, w in enumerate(worlds):
            w.reset((5, k))
        joined = Numba2DBackend.join_batch([w.backend for w in worlds])
        n = joined.robots.shape[1]
        rng = np.random.default_rng(1)
        cmds = _commands(rng, (batch, n, 2), worlds[0].backend.spec.max_wheel_speed_rad_s, ticks // 50)
        state = (joined.robots, joined.cubes, joined.cube_vel, joined.carried, joined.holder)
        _run(*state, cmds[:1], joined.walls, joined.params, 50)
        best = np.inf
        for _ in range(repeats):
            t0 = time.thread_time()
            _run(*state, cmds, joined.walls, joined.params, 50)
            best = min(best, time.thread_time() - t0)
        rows.append({"config": name, "worlds": batch, "robots": n, "cubes": joined.cubes.shape[1],
                     "us_per_robot_step": best * 1e6 / (ticks * n * batch)})
    return rows


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--substeps", type=int, default=None)
    ap.add_argument("--iterations", type=int, default=None)
    args = ap.parse_args(argv if argv is not None else [])
    kw = {k: v for k, v in (("substeps", args.substeps), ("iterations", args.iterations)) if v is not None}
    print(f"numba2d {kw or '(defaults)'}; thread CPU time, best of {args.repeats}")
    print(f"{'robots':>6} {'cubes':>5} {'compiled us/robot-step':>23} {'Backend.step us/robot-step':>27}")
    rows = bench_scale(repeats=args.repeats, **kw)
    for r in rows:
        print(f"{r['robots']:>6} {r['cubes']:>5} {r['compiled_us']:>23.3f} {r['python_us']:>27.3f}")
    ratio = rows[-1]["compiled_us"] / rows[0]["compiled_us"]
    print(f"   100 vs 4 robots, compiled: {ratio:.2f} x per robot-step")
    print(f"\n{'layout':>16} {'B':>3} {'N':>2} {'M':>2} {'us/robot-step':>14}")
    for r in bench_batches(repeats=args.repeats, **kw):
        print(f"{r['config']:>16} {r['worlds']:>3} {r['robots']:>2} {r['cubes']:>2} "
              f"{r['us_per_robot_step']:>14.3f}")


if __name__ == "__main__":
    import sys

    main(sys.argv[1:])
