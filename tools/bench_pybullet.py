"""pybullet 3D backend benchmark: us per physics tick and per robot-step, and where the time goes.

Usage: ``python tools/bench_pybullet.py``. Figures go into issue notes and docs/pybullet.md, never into
timed tests. Worlds are the 10 x 10 arena (walls at +-5) with ``N`` robots on a grid and 10 cubes. Rows:

* ``stepSimulation``: the bare pybullet step (physics floor);
* ``tick (bench_physics)``: ``set_wheel_speeds`` every 50 steps + ``step`` + ``robot_poses``, as
  ``tools/bench_physics.py`` times the 2D backends;
* ``tick (world-like)``: new wheel speeds every tick (a CTRNN changes them every step) + ``step`` +
  ``robot_poses`` + ``cube_poses`` + ``cast_rays`` with 16 rays per robot (4 sectors x 4 targets, own
  body ignored), roughly what ``swarm2d.world`` asks of a backend per tick; once with the bullet rays
  (``rayTestBatch``), once with ``rays="numba"``.

Each figure is the best of 4 chunks (the machine may be shared).
"""

from __future__ import annotations

import time

import numpy as np
import pybullet as p

from backends.base import RobotSpec, arena_walls
from backends.pybullet3d import PyBullet3DBackend

SIZES = (4, 30)
RAYS_PER_ROBOT = 16


def _world(n: int, rng: np.random.Generator) -> PyBullet3DBackend:
    backend = PyBullet3DBackend()
    side = int(np.ceil(np.sqrt(n)))
    g = np.linspace(-4.2, 4.2, side)
    xy = np.array([(x, y) for y in g for x in g][:n])
    backend.add_robots(RobotSpec(), np.column_stack([xy, rng.uniform(-np.pi, np.pi, n)]))
    backend.add_cubes(0.2, 0.1, np.column_stack([rng.uniform(-4, 4, (10, 2)) + 0.21, np.zeros(10)]))
    backend.add_walls(arena_walls(10, 10))
    return backend


def _best(fn, steps: int) -> float:
    """Best-of-4 seconds per call of ``fn(t)`` over ``steps`` calls."""
    best = np.inf
    chunk = steps // 4
    for c in range(4):
        t0 = time.perf_counter()
        for t in range(c * chunk, (c + 1) * chunk):
            fn(t)
        best = min(best, (time.perf_counter() - t0) / chunk)
    return best


def bench_size(n: int, steps: int = 2000) -> list[tuple[str, int, float]]:
    """``[(row label, n, us per tick)]`` for the three rows with ``n`` robots."""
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

    rows = [("stepSimulation", n, 1e6 * _best(bare, steps)),
            ("tick (bench_physics)", n, 1e6 * _best(tick_physics, steps)),
            (f"tick (world-like, {RAYS_PER_ROBOT} bullet rays/robot)", n, 1e6 * _best(tick_world, steps))]
    backend.rays = "numba"
    rows.append((f"tick (world-like, {RAYS_PER_ROBOT} numba rays/robot)", n, 1e6 * _best(tick_world, steps)))
    backend.close()
    return rows


def bench(steps: int = 2000) -> list[tuple[str, int, float]]:
    """``[(row label, N, us per tick)]`` for every row and size."""
    return [row for n in SIZES for row in bench_size(n, steps)]


def main() -> None:
    """Print the table: us per tick and per robot-step for each row and robot count."""
    rows = bench()
    print(f"{'row':<42} {'N':>4} {'us/tick':>10} {'us/robot-step':>14}")
    for label, n, us in rows:
        print(f"{label:<42} {n:>4} {us:>10.0f} {us / n:>14.1f}")
    print("original (thesis code, pybullet): ~1300 us per robot-step for the whole experiment")


if __name__ == "__main__":
    main()
