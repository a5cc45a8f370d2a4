"""The backends' fast paths equal their references: numba kinematics vs numpy, pymunk.batch vs per-body."""

from __future__ import annotations

import math

import numpy as np
import pytest

from backends.base import RobotSpec, arena_walls
from backends.kinematic import (
    KinematicBackend,
    kinematic_step,
    kinematic_step_ref,
    unicycle_chords,
    unicycle_chords_ref,
)
from backends.pymunk2d import Pymunk2DBackend


def _poses(rng, n, spread=4.9):
    return np.column_stack([rng.uniform(-spread, spread, (n, 2)), rng.uniform(-math.pi, math.pi, n)])


@pytest.mark.parametrize("seed", range(5))
def test_kinematic_step_twin(seed):
    """Random poses (many touching the walls), random wheel speeds incl. straight lines and spins."""
    rng = np.random.default_rng(seed)
    n = 64
    poses = _poses(rng, n)
    speeds = rng.uniform(-15, 15, (n, 2))
    speeds[:8, 1] = speeds[:8, 0]          # straight
    speeds[8:16, 1] = -speeds[8:16, 0]     # spin in place
    speeds[16:20] = 0.0
    walls = np.column_stack([arena_walls(10, 10), np.full(4, rng.choice([0.0, 0.05]))])
    walls = np.vstack([walls, [0.0, 0.0, 0.0, 0.0, 0.1]])  # a degenerate (point) capsule
    params = np.array([0.077, 0.24, 0.02, 0.16])
    a, b = poses.copy(), poses.copy()
    for _ in range(50):
        kinematic_step(a, speeds, params, walls)
        kinematic_step_ref(b, speeds, params, walls)
        np.testing.assert_array_equal(a, b)
    assert np.all(np.abs(a[:, :2]) <= 5.0 - 0.16 + 1e-9)


@pytest.mark.parametrize("seed", range(3))
def test_unicycle_chords_twin(seed):
    rng = np.random.default_rng(seed)
    n = 40
    poses = _poses(rng, n)
    v = rng.uniform(-1, 1, n)
    omega = rng.uniform(-5, 5, n)
    omega[:10] = 0.0
    omega[10:15] = 1e-12
    a, b = np.zeros((n, 2)), np.zeros((n, 2))
    unicycle_chords(poses, v, omega, 0.02, a)
    unicycle_chords_ref(poses, v, omega, 0.02, b)
    np.testing.assert_array_equal(a, b)


def _drive(backend, rng, steps, grasp=False):
    out = []
    for t in range(steps):
        backend.set_wheel_speeds(rng.uniform(-15, 15, (len(backend.robot_poses()), 2)))
        if grasp and t % 7 == 0:
            r = int(rng.integers(0, len(backend.robot_poses())))
            d = np.hypot(*(backend.cube_poses()[:, :2] - backend.robot_poses()[r, :2]).T)
            c = int(np.argmin(d))
            if rng.random() < 0.6:
                backend.grasp(r, c)
            else:
                p = backend.robot_poses()[r]
                backend.release(r, p + np.array([0.3 * math.cos(p[2]), 0.3 * math.sin(p[2]), 0.0]))
        backend.step()
        start = rng.uniform(-5, 5, (12, 2))
        hits = backend.cast_rays(start, rng.uniform(-5, 5, (12, 2)), rng.integers(-1, 3, 12))
        out.append((backend.robot_poses(), backend.cube_poses(), backend.carried(), hits.fraction, hits.kind,
                    hits.index))
    return out


def _world(backend, rng):
    robots = np.column_stack([rng.uniform(-1.5, 1.5, (4, 2)), rng.uniform(-3, 3, 4)])
    robots[:, 0] += np.array([-3.0, -1.0, 1.0, 3.0])
    backend.add_robots(RobotSpec(), robots)
    cubes = robots[:3] + np.array([0.4, 0.0, 0.0])
    backend.add_cubes(0.2, 0.1, cubes)
    backend.add_walls(arena_walls(10, 10))
    return backend


@pytest.mark.parametrize("seed", range(3))
def test_pymunk_batch_equals_per_body(seed):
    """The pymunk.batch read/drive path gives exactly the per-body path's poses, rays and grasps."""
    fast = _world(Pymunk2DBackend(batch=True), np.random.default_rng(seed))
    slow = _world(Pymunk2DBackend(batch=False), np.random.default_rng(seed))
    assert fast._use_batch and not slow._use_batch
    ra = _drive(fast, np.random.default_rng(100 + seed), 400, grasp=True)
    rb = _drive(slow, np.random.default_rng(100 + seed), 400, grasp=True)
    for a, b in zip(ra, rb, strict=True):
        for x, y in zip(a, b, strict=True):
            np.testing.assert_array_equal(x, y)
    assert any(np.any(r[2] >= 0) for r in ra)  # grasps happened
    fast.set_robot_poses(np.array([[0.0, 0.0, 100.0], [1, 1, 0], [2, 2, 0], [3, 3, 0]]))
    assert abs(fast.robot_poses()[0, 2]) <= math.pi


def test_kinematic_numba_and_numpy_backends_agree():
    rng = np.random.default_rng(3)
    a = _world(KinematicBackend(), rng)
    b = _world(KinematicBackend(use_numba=False), np.random.default_rng(3))
    ra = _drive(a, np.random.default_rng(9), 300, grasp=True)
    rb = _drive(b, np.random.default_rng(9), 300, grasp=True)
    for x, y in zip(ra, rb, strict=True):
        for p, q in zip(x, y, strict=True):
            np.testing.assert_array_equal(p, q)


@pytest.mark.parametrize("seed", range(3))
def test_pymunk2d_step_with_equals_the_contract_calls(seed):
    """step_with (one call per world and tick in swarm2d.batch) == set_wheel_speeds + step + the reads,
    through collisions, grasps and releases (which leave work pending in the space: the slow path)."""
    rng = np.random.default_rng(seed)

    def build():
        be = Pymunk2DBackend()
        be.add_robots(RobotSpec(), _poses(np.random.default_rng(seed), 5, spread=1.5))
        be.add_cubes(0.2, 0.1, _poses(np.random.default_rng(seed + 10), 4, spread=1.5))
        be.add_walls(arena_walls(4, 4))
        return be

    a, b = build(), build()
    poses, cubes, carried = np.zeros((5, 3)), np.zeros((4, 3)), np.zeros(5, dtype=np.int64)
    carrying = 0
    for t in range(300):
        speeds = rng.uniform(-15, 15, (5, 2))
        if t % 50 == 10:
            for be in (a, b):
                for robot in range(5):
                    for cube in range(4):
                        be.grasp(robot, cube)
        if t % 50 == 30:
            for be in (a, b):
                for robot in range(5):
                    be.release(robot, be.robot_poses()[robot] + [0.3, 0.0, 0.0])
        a.set_wheel_speeds(speeds)
        a.step()
        b.step_with(speeds, poses, cubes, carried)
        np.testing.assert_array_equal(poses, a.robot_poses())
        np.testing.assert_array_equal(cubes, a.cube_poses())
        np.testing.assert_array_equal(carried, a.carried())
        carrying += int((carried >= 0).sum())
    assert carrying > 0, "some robot should have carried a cube"
