"""Physics benchmark: us per tick and per robot-step per backend, and ray-kernel speed vs pymunk queries.

Usage: ``python tools/bench_physics.py`` (or ``python tools/bench.py physics``). Figures go into issue
notes, never into timed tests. A tick is ``set_wheel_speeds`` (every 50 steps) + ``step`` +
``robot_poses``, in the 10 x 10 arena (walls at +-5) with 10 cubes and random wheel commands; each
figure is the best of 4 chunks of 500 ticks.
"""

from __future__ import annotations

import time

import numpy as np
import pymunk

from backends import make_backend
from backends.base import RobotSpec, arena_walls

SIZES = (4, 30, 100)
BACKENDS = (("kinematic", {}), ("kinematic", {"use_numba": False}), ("numba2d", {}), ("pymunk2d", {}),
            ("pymunk2d", {"batch": False}), ("pymunk2d", {"drive": "joints"}), ("pymunk2d", {"substeps": 1}))


def _world(name: str, kw: dict, n: int, rng: np.random.Generator):
    backend = make_backend(name, **kw)
    side = int(np.ceil(np.sqrt(n)))
    g = np.linspace(-4.2, 4.2, side)
    xy = np.array([(x, y) for y in g for x in g][:n])
    backend.add_robots(RobotSpec(), np.column_stack([xy, rng.uniform(-np.pi, np.pi, n)]))
    backend.add_cubes(0.2, 0.1, np.column_stack([rng.uniform(-4, 4, (10, 2)) + 0.21, np.zeros(10)]))
    backend.add_walls(arena_walls(10, 10))
    return backend


def bench_ticks(steps: int = 2000) -> list[tuple[str, int, float]]:
    """``[(label, N, us per tick)]`` for every backend configuration and size."""
    rows = []
    for name, kw in BACKENDS:
        label = name + "".join(f" {k}={v}" for k, v in kw.items())
        for n in SIZES:
            rng = np.random.default_rng(n)
            backend = _world(name, kw, n, rng)
            limit = backend.spec.max_wheel_speed_rad_s
            commands = rng.uniform(-limit, limit, (steps // 50 + 2, n, 2))
            for _ in range(100):  # warm-up (numba, contact caches)
                backend.set_wheel_speeds(commands[0])
                backend.step()
                backend.robot_poses()
            best = np.inf
            chunk = steps // 4
            for c in range(4):  # best of 4 chunks: the machine may be shared
                t0 = time.perf_counter()
                for t in range(c * chunk, (c + 1) * chunk):
                    if t % 50 == 0:
                        backend.set_wheel_speeds(commands[t // 50 + 1])
                    backend.step()
                    backend.robot_poses()
                best = min(best, (time.perf_counter() - t0) / chunk)
            rows.append((label, n, best * 1e6))
    return rows


def bench_rays(n_rays: int = 2000, repeats: int = 7) -> dict:
    """Numba kernel (through ``cast_rays``) vs pymunk's ``segment_query_first`` on the same world."""
    rng = np.random.default_rng(5)
    backend = _world("pymunk2d", {}, 30, rng)
    for _ in range(50):
        backend.step()
    start = rng.uniform(-4.8, 4.8, (n_rays, 2))
    ang = rng.uniform(-np.pi, np.pi, n_rays)
    end = start + 3.0 * np.column_stack([np.cos(ang), np.sin(ang)])  # range-3 distance sensors
    backend.cast_rays(start, end)  # compile / warm
    every = pymunk.ShapeFilter()
    query = backend.space.segment_query_first
    pairs = list(zip(map(tuple, start.tolist()), map(tuple, end.tolist()), strict=True))
    kernel = slow = np.inf
    for _ in range(repeats):  # best of `repeats`: the machine may be shared
        t0 = time.perf_counter()
        backend.cast_rays(start, end)
        kernel = min(kernel, (time.perf_counter() - t0) / n_rays)
        t0 = time.perf_counter()
        for s, e in pairs:
            query(s, e, 0.0, every)
        slow = min(slow, (time.perf_counter() - t0) / n_rays)
    return {"kernel_us_per_ray": kernel * 1e6, "pymunk_us_per_ray": slow * 1e6, "speedup": slow / kernel,
            "rays_per_call": n_rays, "shapes": "30 robots, 10 cubes, 4 walls"}


def main() -> None:
    print(f"{'backend':<28} {'N':>4} {'us/tick':>10} {'us/robot-step':>14}")
    for label, n, us in bench_ticks():
        print(f"{label:<28} {n:>4} {us:>10.1f} {us / n:>14.2f}")
    r = bench_rays()
    print(f"\nrays ({r['rays_per_call']} rays of length 3 per call; {r['shapes']}):")
    print(f"  numba kernel (cast_rays)       {r['kernel_us_per_ray']:8.3f} us/ray")
    print(f"  pymunk segment_query_first     {r['pymunk_us_per_ray']:8.3f} us/ray")
    print(f"  speedup                        {r['speedup']:8.1f} x")


if __name__ == "__main__":
    main()
