"""The numba ray kernel against its numpy twin and against pymunk's own ``segment_query_first``."""

from __future__ import annotations

import numpy as np
import pymunk
import pytest

from backends import rays
from backends.base import BodyKind, RobotSpec, arena_walls
from backends.pymunk2d import Pymunk2DBackend


def _random_shapes(rng: np.random.Generator):
    n_c, n_b, n_s = rng.integers(0, 8), rng.integers(0, 8), rng.integers(0, 6)
    circles = np.column_stack([rng.uniform(-4, 4, (n_c, 2)), rng.uniform(0.05, 0.5, n_c)])
    boxes = np.column_stack([rng.uniform(-4, 4, (n_b, 2)), rng.uniform(-np.pi, np.pi, n_b),
                             rng.uniform(0.05, 0.4, n_b)])
    active = rng.random(n_b) < 0.8
    segs = np.column_stack([rng.uniform(-5, 5, (n_s, 4)),
                            np.where(rng.random(n_s) < 0.5, 0.0, rng.uniform(0.01, 0.2, n_s))])
    return circles, boxes, active, segs


def test_kernel_matches_numpy_twin_on_random_scenes():
    rng = np.random.default_rng(2024)
    total = 0
    for _ in range(40):
        circles, boxes, active, segs = _random_shapes(rng)
        n = 60
        start = rng.uniform(-5, 5, (n, 2))
        # a third of the rays start at a shape centre (inside), the rest anywhere
        if len(circles):
            start[: n // 3] = circles[rng.integers(0, len(circles), n // 3), :2]
        end = start + rng.uniform(-6, 6, (n, 2))
        ignore = rng.integers(-1, max(len(circles), 1), n)
        fast = rays.cast_rays(start, end, circles, boxes, active, segs, ignore)
        slow = rays.cast_rays_ref(start, end, circles, boxes, active, segs, ignore)
        np.testing.assert_array_equal(fast[1], slow[1])
        np.testing.assert_array_equal(fast[2], slow[2])
        np.testing.assert_allclose(fast[0], slow[0], rtol=0, atol=1e-12)
        total += n
    assert total >= 1000


def test_kernel_known_answers():
    circles = np.array([[2.0, 0.0, 0.5]])
    boxes = np.array([[0.0, 2.0, 0.0, 0.25]])
    segs = np.array([[5.0, -5.0, 5.0, 5.0, 0.0], [-5.0, -5.0, -5.0, 5.0, 0.1]])
    start = np.array([[0.0, 0.0], [0.0, 1.0], [0.0, 0.0], [2.0, 0.0], [0.0, 0.0], [-5.0, 0.0]])
    end = np.array([[4.0, 0.0], [0.0, 3.0], [0.0, -3.0], [2.0, 3.0], [-10.0, 0.0], [0.0, 0.0]])
    frac, kind, index = rays.cast_rays(start, end, circles, boxes, np.array([True]), segs)
    np.testing.assert_allclose(frac, [1.5 / 4, 0.75 / 2, 1.0, 0.0, 4.9 / 10, 0.0], atol=1e-15)
    assert kind.tolist() == [BodyKind.ROBOT, BodyKind.CUBE, BodyKind.NONE, BodyKind.ROBOT, BodyKind.WALL,
                             BodyKind.WALL]
    assert index.tolist() == [0, 0, -1, 0, 1, 1]


def _random_arena(rng: np.random.Generator) -> Pymunk2DBackend:
    """A pymunk world with random robots, cubes (some carried), arena walls and thick inner walls."""
    backend = Pymunk2DBackend(wall_radius=float(rng.choice([0.0, 0.05, 0.2])))
    n, m = int(rng.integers(1, 12)), int(rng.integers(0, 10))
    backend.add_robots(RobotSpec(), np.column_stack([rng.uniform(-4.5, 4.5, (n, 2)),
                                                     rng.uniform(-np.pi, np.pi, n)]))
    if m:
        backend.add_cubes(float(rng.uniform(0.1, 0.5)), 0.1,
                          np.column_stack([rng.uniform(-4.5, 4.5, (m, 2)), rng.uniform(-np.pi, np.pi, m)]))
    inner = rng.uniform(-4, 4, (int(rng.integers(0, 4)), 4))
    backend.add_walls(np.vstack([arena_walls(10, 10), inner]))
    limit = backend.spec.max_wheel_speed_rad_s
    backend.set_wheel_speeds(rng.uniform(-limit, limit, (n, 2)))
    for _ in range(int(rng.integers(0, 20))):
        backend.step()
    for robot in range(n):
        if m and rng.random() < 0.3:
            backend.grasp(robot, int(rng.integers(0, m)))
    return backend


def test_kernel_agrees_with_pymunk_segment_query_first():
    """>= 1000 rays over random arenas: same first body, fraction within 1e-9 (pymunk = slow twin).

    pymunk does not report a ray that starts inside a shape, so such rays are drawn again.
    """
    rng = np.random.default_rng(77)
    every = pymunk.ShapeFilter()
    compared = hits = 0
    for _ in range(25):
        backend = _random_arena(rng)
        ids = backend.shape_identities()
        starts, ends = [], []
        while len(starts) < 60:
            s = rng.uniform(-5.5, 5.5, 2)
            if backend.space.point_query(tuple(s), 1e-9, every):
                continue
            starts.append(s)
            ends.append(s + rng.uniform(-8, 8, 2))
        start, end = np.array(starts), np.array(ends)
        got = backend.cast_rays(start, end)
        for k in range(len(start)):
            info = backend.space.segment_query_first(tuple(start[k]), tuple(end[k]), 0.0, every)
            if info is None:
                expect = (int(BodyKind.NONE), -1, 1.0)
            else:
                expect = (*ids[info.shape], info.alpha)
                hits += 1
            assert (int(got.kind[k]), int(got.index[k])) == expect[:2], (k, start[k], end[k], got, expect)
            assert abs(float(got.fraction[k]) - expect[2]) <= 1e-9, (start[k], end[k], expect)
            compared += 1
    assert compared >= 1000
    assert hits >= 0.5 * compared  # most rays hit something: the comparison is not vacuous


@pytest.mark.parametrize("backend_name", ["kinematic", "pymunk2d", "numba2d"])
def test_carried_cube_is_invisible_and_ignore_robot_passes_own_body(backend_name):
    from backends import make_backend

    backend = make_backend(backend_name)
    backend.add_robots(RobotSpec(), np.array([[0.0, 0.0, 0.0]]))
    backend.add_cubes(0.2, 0.1, np.array([[0.3, 0.0, 0.0], [1.0, 0.0, 0.0]]))
    hit = backend.cast_rays(np.array([[0.0, 0.0]]), np.array([[2.0, 0.0]]), np.array([0]))
    assert (hit.kind[0], hit.index[0]) == (BodyKind.CUBE, 0)
    np.testing.assert_allclose(hit.fraction[0], 0.2 / 2.0, atol=1e-12)
    assert backend.grasp(0, 0)
    hit = backend.cast_rays(np.array([[0.0, 0.0]]), np.array([[2.0, 0.0]]), np.array([0]))
    assert (hit.kind[0], hit.index[0]) == (BodyKind.CUBE, 1)
    np.testing.assert_allclose(hit.fraction[0], 0.9 / 2.0, atol=1e-12)
