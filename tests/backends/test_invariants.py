"""Invariants with hypothesis: angle wrapping, closed-form arcs, wrapped poses under random commands."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from backends import make_backend
from backends.base import RobotSpec, wrap_angle
from backends.kinematic import unicycle_step

finite = st.floats(-1e6, 1e6, allow_nan=False)


@given(finite)
def test_wrap_angle_range_and_equivalence(theta):
    w = float(wrap_angle(theta))
    assert -np.pi < w <= np.pi
    assert abs(np.cos(w) - np.cos(theta)) < 1e-6 and abs(np.sin(w) - np.sin(theta)) < 1e-6


def test_wrap_angle_boundaries():
    np.testing.assert_array_equal(wrap_angle(np.array([np.pi, -np.pi, 0.0, 3 * np.pi])),
                                  [np.pi, np.pi, 0.0, np.pi])


pose = st.tuples(st.floats(-5, 5), st.floats(-5, 5), st.floats(-np.pi, np.pi))
speed = st.floats(-1.2, 1.2)
turn = st.floats(-10, 10)


@given(pose, speed, turn)
@settings(max_examples=60, deadline=None)
def test_closed_form_matches_small_step_integration(p, v, omega):
    """The exact arc equals 2000 midpoint sub-steps of the unicycle ODE."""
    p0 = np.array([p], dtype=np.float64)
    exact = unicycle_step(p0, np.array([v]), np.array([omega]), 0.2)
    x, y, th = p
    h = 0.2 / 2000
    for _ in range(2000):
        mid = th + 0.5 * omega * h
        x += v * np.cos(mid) * h
        y += v * np.sin(mid) * h
        th += omega * h
    assert abs(exact[0, 0] - x) < 1e-7 and abs(exact[0, 1] - y) < 1e-7
    assert abs(np.mod(exact[0, 2] - th + np.pi, 2 * np.pi) - np.pi) < 1e-7


@given(pose, speed, turn)
@settings(max_examples=60, deadline=None)
def test_arcs_compose(p, v, omega):
    """Two steps of dt equal one step of 2 dt (constant commands); a straight line is x + v t cos(theta)."""
    p0 = np.array([p], dtype=np.float64)
    vv, ww = np.array([v]), np.array([omega])
    twice = unicycle_step(unicycle_step(p0, vv, ww, 0.05), vv, ww, 0.05)
    once = unicycle_step(p0, vv, ww, 0.1)
    np.testing.assert_allclose(twice[0, :2], once[0, :2], atol=1e-12)
    assert abs(np.mod(twice[0, 2] - once[0, 2] + np.pi, 2 * np.pi) - np.pi) < 1e-12
    line = unicycle_step(p0, vv, np.zeros(1), 0.1)
    np.testing.assert_allclose(line[0], [p[0] + 0.1 * v * np.cos(p[2]), p[1] + 0.1 * v * np.sin(p[2]),
                                         wrap_angle(p[2])], atol=1e-12)


@given(st.sampled_from(["kinematic", "pymunk2d", "numba2d"]), st.integers(0, 2**32 - 1))
@settings(max_examples=20, deadline=None)
def test_theta_always_wrapped_and_carried_cube_on_its_robot(name, seed):
    rng = np.random.default_rng(seed)
    backend = make_backend(name)
    n = int(rng.integers(1, 6))
    backend.add_robots(RobotSpec(), np.column_stack([rng.uniform(-3, 3, (n, 2)), rng.uniform(-9, 9, n)]))
    backend.add_cubes(0.2, 0.1, np.column_stack([rng.uniform(-3, 3, (3, 2)), np.zeros(3)]))
    for _ in range(4):
        backend.set_wheel_speeds(rng.uniform(-20, 20, (n, 2)))  # beyond the limit: clipped
        for _ in range(25):
            backend.step()
            th = backend.robot_poses()[:, 2]
            assert np.all(th > -np.pi) and np.all(th <= np.pi)
        for r in range(n):
            backend.grasp(r, int(rng.integers(0, 3)))
        held = backend.carried()
        mask = held >= 0
        np.testing.assert_allclose(backend.cube_poses()[held[mask], :2], backend.robot_poses()[mask, :2])
        assert len(set(held[mask].tolist())) == int(mask.sum())  # one carrier per cube
