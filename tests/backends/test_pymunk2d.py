"""pymunk2d physics with known answers: cube friction, pushing, wall contact depth, no overlap."""

from __future__ import annotations

import numpy as np
import pytest

from backends.base import RobotSpec, arena_walls
from backends.pymunk2d import Pymunk2DBackend


def _world(robots, cubes=None, **kw):
    b = Pymunk2DBackend(**kw)
    b.add_robots(RobotSpec(), np.asarray(robots, dtype=np.float64))
    if cubes is not None:
        b.add_cubes(0.2, 0.1, np.asarray(cubes, dtype=np.float64))
    b.add_walls(arena_walls(10, 10))
    return b


def test_robot_pushes_cube_which_stops_when_no_longer_pushed():
    b = _world([[0.0, 0.0, 0.0]], [[0.4, 0.0, 0.0]])
    b.set_wheel_speeds(np.array([[10.0, 10.0]]))  # 0.77 units/s
    for _ in range(50):
        b.step()
    pushed = b.cube_poses()[0, 0] - 0.4
    assert pushed > 0.4  # carried along ahead of the robot for most of the second
    assert b.cube_poses()[0, 0] - b.robot_poses()[0, 0] >= 0.16 + 0.1 - 0.01  # never inside the robot
    b.set_wheel_speeds(np.array([[-10.0, -10.0]]))
    for _ in range(25):
        b.step()
    rest = b.cube_poses()
    for _ in range(10):
        b.step()
    # Coulomb floor friction (mu g = 4.9 units/s^2) stops it within 0.16 s; then it does not creep
    np.testing.assert_allclose(b.cube_poses(), rest, atol=1e-12)


def test_wall_contact_depth_small_and_no_tunnelling_with_default_slop():
    """Driving straight into a wall at full speed for 4 s: overlap stays below ~3 % of the radius."""
    b = _world([[4.0, 0.0, 0.0]])
    b.set_wheel_speeds(np.full((1, 2), 15.0))
    xs = []
    for _ in range(200):
        b.step()
        xs.append(b.robot_poses()[0, 0])
    face = 5.0 - b.wall_radius - b.spec.radius
    assert max(xs) - face < 6e-3
    assert xs[-1] > face - 2e-3  # and it did reach the wall


def test_pixel_scale_slop_lets_robots_sink_into_walls():
    """The reason for collision_slop=1e-3: with pymunk's default 0.1 a pushing robot sinks ~0.1 deep."""
    b = _world([[4.0, 0.0, 0.0]], collision_slop=0.1, substeps=1)
    b.set_wheel_speeds(np.full((1, 2), 15.0))
    for _ in range(200):
        b.step()
    assert b.robot_poses()[0, 0] - (5.0 - b.wall_radius - b.spec.radius) > 0.05


def test_head_on_robots_do_not_pass_through_each_other():
    b = _world([[-1.0, 0.0, 0.0], [1.0, 0.0, np.pi]])
    b.set_wheel_speeds(np.full((2, 2), 15.0))
    gaps = []
    for _ in range(150):
        b.step()
        p = b.robot_poses()
        gaps.append(np.hypot(*(p[0, :2] - p[1, :2])))
    assert min(gaps) > 2 * 0.16 - 0.01
    assert b.robot_poses()[0, 0] < b.robot_poses()[1, 0]


def test_carried_cube_leaves_the_space_and_set_cube_poses_releases_it():
    b = _world([[0.0, 0.0, 0.0]], [[0.3, 0.0, 0.0], [2.0, 2.0, 0.0]])
    shapes = len(b.space.shapes)
    assert b.grasp(0, 0)
    assert len(b.space.shapes) == shapes - 1  # no collisions for a carried cube
    b.set_wheel_speeds(np.array([[5.0, 5.0]]))
    for _ in range(10):
        b.step()
    np.testing.assert_array_equal(b.cube_poses()[0], b.robot_poses()[0])
    b.set_cube_poses(np.array([[1.0, 1.0, 0.5], [2.0, 2.0, 0.0]]))
    assert b.carried().tolist() == [-1]
    assert len(b.space.shapes) == shapes
    np.testing.assert_allclose(b.cube_poses()[0], [1.0, 1.0, 0.5])


def test_set_robot_poses_teleports_at_rest_and_wraps():
    b = _world([[0.0, 0.0, 0.0]])
    b.set_wheel_speeds(np.array([[15.0, 10.0]]))
    b.step()
    b.set_robot_poses(np.array([[1.0, -1.0, 7.0]]))
    np.testing.assert_allclose(b.robot_poses(), [[1.0, -1.0, 7.0 - 2 * np.pi]])
    b.step()  # commands were reset to zero
    np.testing.assert_allclose(b.robot_poses(), [[1.0, -1.0, 7.0 - 2 * np.pi]], atol=1e-12)


def test_grasp_index_errors():
    b = _world([[0.0, 0.0, 0.0]], [[0.3, 0.0, 0.0]])
    with pytest.raises(IndexError, match="cube index 3"):
        b.grasp(0, 3)
