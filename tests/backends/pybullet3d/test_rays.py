"""backends.pybullet3d.rays: rayTestBatch against the numba kernel, own body ignored, hits from inside."""

from __future__ import annotations

import numpy as np
import pytest

pb = pytest.importorskip("pybullet", reason="pybullet (the optional 'bullet' extra) is not installed")

from backends.base import BodyKind, RobotSpec, arena_walls  # noqa: E402
from backends.pybullet3d import PyBullet3DBackend  # noqa: E402
from swarm2d import testing  # noqa: E402


def _backend(**kw) -> PyBullet3DBackend:
    return PyBullet3DBackend(**kw)


def _random_world(rng: np.random.Generator, rays: str) -> PyBullet3DBackend:
    b = PyBullet3DBackend(rays=rays)
    n, m = 12, 8
    b.add_robots(RobotSpec(), np.column_stack([testing._grid(n, 3.5) + rng.uniform(-0.2, 0.2, (n, 2)),
                                               rng.uniform(-np.pi, np.pi, n)]))
    b.add_cubes(0.2, 0.1, np.column_stack([rng.uniform(-4.5, 4.5, (m, 2)), rng.uniform(-np.pi, np.pi, m)]))
    b.add_walls(arena_walls(10, 10))
    return b


def test_bullet_rays_agree_with_the_numba_kernel():
    """rayTestBatch (+ containment, exact fractions) and the numba kernel agree on random crowded arenas."""
    rng = np.random.default_rng(5)
    total = agree = 0
    for _ in range(3):
        b = _random_world(rng, "bullet")
        b.set_wheel_speeds(rng.uniform(-15, 15, (12, 2)))
        for _ in range(30):
            b.step()
        b.grasp(0, int(np.argmin(np.hypot(*(b.cube_poses()[:, :2] - b.robot_poses()[0, :2]).T))))
        start = rng.uniform(-4.8, 4.8, (400, 2))
        end = start + rng.uniform(-4, 4, (400, 2))
        ignore = rng.integers(-1, 12, 400)
        robots = b.robot_poses()
        own = ignore >= 0
        start[own] = robots[ignore[own], :2] + 0.05 * rng.standard_normal((int(own.sum()), 2))
        hb = b.cast_rays_bullet(start, end, ignore)
        hn = b.cast_rays_numba(start, end, ignore)
        same = (hb.kind == hn.kind) & (hb.index == hn.index)
        total += len(start)
        agree += int(same.sum())
        assert np.max(np.abs(hb.fraction[same] - hn.fraction[same])) < 1e-9
        inside = hn.fraction == 0.0
        assert np.array_equal(hb.fraction[inside & same], hn.fraction[inside & same])
        b.close()
    assert agree >= 0.995 * total, f"{total - agree} of {total} rays disagree"


def test_rays_ignore_own_body_and_see_robots_from_inside():
    b = _backend()
    b.add_robots(RobotSpec(), np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [3.0, 0.0, 0.0]]))
    b.add_walls(arena_walls(10, 10))
    r = b.spec.radius
    start = np.array([[0.0, 0.0], [0.0, 0.0], [-0.5, 0.0], [1.0, 0.0]])
    end = np.array([[2.0, 0.0], [2.0, 0.0], [2.0, 0.0], [3.0, 0.0]])
    h = b.cast_rays(start, end, np.array([0, -1, 0, -1]))
    assert (int(h.kind[0]), int(h.index[0])) == (BodyKind.ROBOT, 1)
    assert h.fraction[0] == pytest.approx((1.0 - r) / 2.0, abs=1e-12)
    assert (float(h.fraction[1]), int(h.index[1])) == (0.0, 0)   # inside robot 0, not ignored
    # enters robot 0 from outside, passes through it (ignored), hits robot 1
    assert (int(h.index[2]), h.fraction[2]) == (1, pytest.approx((1.5 - r) / 2.5, abs=1e-12))
    assert (float(h.fraction[3]), int(h.index[3])) == (0.0, 1)
    b.close()
