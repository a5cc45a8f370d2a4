"""pybullet 3D backend benchmark: us per physics tick and per robot-step, and where the time goes.

Usage: ``python tools/bench_pybullet.py [--quick]``. Figures go into issue notes and docs/pybullet.md,
never into timed tests. Physics worlds are the 10 x 10 arena (walls at +-5) with ``N`` robots on a grid
and 10 cubes. Rows:

* ``stepSimulation``: the bare pybullet step (physics floor);
* ``tick (bench_physics)``: ``set_wheel_speeds`` every 50 steps + ``step`` + ``robot_poses``, as
  ``tools/bench_physics.py`` times the 2D backends;
* ``tick (world-like)``: new wheel speeds every tick (a CTRNN changes them every step) + ``step`` +
  ``robot_poses`` + ``cube_poses`` + ``cast_rays`` with 16 rays per robot (4 sectors x 4 targets, own
  body ignored), roughly what ``swarm2d.world`` asks of a backend per tick; once with the bullet rays
  (``rayTestBatch``), once with ``rays="numba"``;
* ``episode``: one whole episode of each quick experiment on pybullet3d (sensors, communication,
  network, physics, fitness) through :class:`swarm2d.episode.EpisodeRunner` (numba rays, its default),
  the figure issue 7 aims at (<= 130 us per robot-step, 10x the original's ~1300).

Each figure is the best of 4 chunks (episodes: of 3 episodes), as wall time and as this process's CPU
time: on a shared machine the wall figure includes waiting for a core, the CPU figure does not.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import pybullet as p

from backends.base import RobotSpec, arena_walls
from backends.pybullet3d import PyBullet3DBackend

SIZES = (3, 4, 30)
RAYS_PER_ROBOT = 16
EXPERIMENTS = ("quick_task_switching", "quick_communication")


def _world(n: int, rng: np.random.Generator) -> PyBullet3DBackend:
    backend = PyBullet3DBackend()
    side = int(np.ceil(np.sqrt(n)))
    g = np.linspace(-4.2, 4.2, side)
    xy = np.array([(x, y) for y in g for x in g][:n])
    backend.add_robots(RobotSpec(), np.column_stack([xy, rng.uniform(-np.pi, np.pi, n)]))
    backend.add_cubes(0.2, 0.1, np.column_stack([rng.uniform(-4, 4, (10, 2)) + 0.21, np.zeros(10)]))
    backend.add_walls(arena_walls(10, 10))
    return backend


def _best(fn, steps: int) -> tuple[float, float]:
    """Best-of-4 (wall, CPU) seconds per call of ``fn(t)`` over ``steps`` calls."""
    best_wall = best_cpu = np.inf
    chunk = steps // 4
    for c in range(4):
        t0, c0 = time.perf_counter(), time.process_time()
        for t in range(c * chunk, (c + 1) * chunk):
            fn(t)
        best_wall = min(best_wall, (time.perf_counter() - t0) / chunk)
        best_cpu = min(best_cpu, (time.process_time() - c0) / chunk)
    return best_wall, best_cpu


def bench_size(n: int, steps: int = 2000) -> list[tuple[str, int, float, float]]:
    """``[(row label, n, wall us per tick, CPU us per tick)]`` for the physics rows with ``n`` robots."""
    rng = np.random.default_rng(n)
    backend = _world(n, rng)
    limit = backend.spec.max_wheel_speed_rad_s
    commands = rng.uniform(-limit, limit, (steps + 2, n, 2))
    for t in range(100):  # warm-up: contacts settle
        backend.set_wheel_speeds(commands[t])
        backend.step()
    cid = backend.client
    angles = np.linspace(-np.pi, np.pi, RAYS_PER_ROBOT, endpoint=False)
    owner = np.repeat(np.arange(n), RAYS_PER_ROBOT)

    def bare(_t: int) -> None:
        p.stepSimulation(physicsClientId=cid)

    def tick_physics(t: int) -> None:
        if t % 50 == 0:
            backend.set_wheel_speeds(commands[t // 50 + 1])
        backend.step()
        backend.robot_poses()

    def tick_world(t: int) -> None:
        backend.set_wheel_speeds(commands[t])
        backend.step()
        poses = backend.robot_poses()
        backend.cube_poses()
        a = poses[owner, 2] + np.tile(angles, n)
        start = poses[owner, :2]
        end = start + 3.0 * np.column_stack([np.cos(a), np.sin(a)])
        backend.cast_rays(start, end, owner)

    def us(fn) -> tuple[float, float]:
        wall, cpu = _best(fn, steps)
        return 1e6 * wall, 1e6 * cpu

    rows = [("stepSimulation", n, *us(bare)),
            ("tick (bench_physics)", n, *us(tick_physics)),
            (f"tick (world-like, {RAYS_PER_ROBOT} bullet rays/robot)", n, *us(tick_world))]
    backend.rays = "numba"
    rows.append((f"tick (world-like, {RAYS_PER_ROBOT} numba rays/robot)", n, *us(tick_world)))
    backend.close()
    return rows


def bench_episodes(repeats: int = 3) -> list[tuple[str, int, float, float]]:
    """``[(row label, robots, wall us per tick, CPU us per tick)]``: one whole episode of each quick
    experiment on pybullet3d (best of ``repeats`` seeds, after one warm-up episode for numba)."""
    from neuro.topology import init_params
    from swarm2d.config import load_experiment
    from swarm2d.episode import EpisodeRunner

    rows = []
    for name in EXPERIMENTS:
        ex = load_experiment(name)
        runner = EpisodeRunner(ex, "pybullet3d")
        params = init_params(ex.topology, np.random.default_rng(1))
        runner.run(params=params, seed=(1, 0))
        best_wall = best_cpu = np.inf
        for k in range(repeats):
            t0, c0 = time.perf_counter(), time.process_time()
            runner.run(params=params, seed=(1, 1 + k))
            best_wall = min(best_wall, time.perf_counter() - t0)
            best_cpu = min(best_cpu, time.process_time() - c0)
        per_tick = 1e6 / runner.steps
        rows.append((f"episode {name}", runner.n, per_tick * best_wall, per_tick * best_cpu))
    return rows


def bench(steps: int = 2000, sizes: tuple[int, ...] = SIZES) -> list[tuple[str, int, float, float]]:
    """Every physics row for every size, then the episode rows."""
    return [row for n in sizes for row in bench_size(n, steps)] + bench_episodes()


def main() -> None:
    """Print the table: wall and CPU us per tick and per robot-step for each row and robot count."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="3 and 4 robots only, 1000 ticks per row")
    args = ap.parse_args()
    rows = bench(1000, (3, 4)) if args.quick else bench()
    print(f"{'row':<42} {'N':>4} {'us/tick':>9} {'us/robot-step':>14} {'CPU us/tick':>12} {'CPU us/r-s':>11}")
    for label, n, wall, cpu in rows:
        print(f"{label:<42} {n:>4} {wall:>9.0f} {wall / n:>14.1f} {cpu:>12.0f} {cpu / n:>11.1f}")
    print("original (thesis code, pybullet): ~1300 us per robot-step for the whole experiment")


if __name__ == "__main__":
    main()
