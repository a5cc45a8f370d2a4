"""backends.geometry: the shared scalar kernels against their numpy twins, and known answers."""

from __future__ import annotations

import math

import numpy as np
import pytest

from backends.base import wrap_angle
from backends.geometry import STRAIGHT_LIMIT, ray_shapes, ray_shapes_ref, unicycle_arc, wrap_theta
from backends.kinematic import unicycle_step


def test_wrap_theta_is_wrap_angle_bit_for_bit():
    theta = np.concatenate([np.linspace(-20.0, 20.0, 2001), [-math.pi, math.pi, 3 * math.pi, -3 * math.pi]])
    got = np.array([wrap_theta(t) for t in theta])
    assert np.array_equal(got, wrap_angle(theta))
    assert wrap_theta(-math.pi) == math.pi and wrap_theta(3 * math.pi) == math.pi  # (-pi, pi]


@pytest.mark.parametrize("omega", [0.0, 1e-12, 0.7, -2.5])
def test_unicycle_arc_is_unicycle_step(omega):
    rng = np.random.default_rng(1)
    poses = rng.uniform(-3, 3, (50, 3))
    v = rng.uniform(-1, 1, 50)
    om = np.full(50, omega)
    want = unicycle_step(poses, v, om, 0.02)
    got = np.array([unicycle_arc(*p, vi, omega, 0.02) for p, vi in zip(poses, v, strict=True)])
    np.testing.assert_allclose(got[:, :2], want[:, :2], rtol=0, atol=1e-15)
    np.testing.assert_allclose(wrap_angle(got[:, 2]), want[:, 2], rtol=0, atol=1e-15)


def test_unicycle_arc_known_answers():
    # a quarter circle of radius v / omega = 2 from the origin heading +x: ends at (2, 2) heading +y
    x, y, th = unicycle_arc(0.0, 0.0, 0.0, 2.0 * (math.pi / 2), math.pi / 2, 1.0)
    assert (x, y, th) == pytest.approx((2.0, 2.0, math.pi / 2), abs=1e-12)
    # straight below the limit: v dt along the mid-step heading (omega dt = 1e-10: 1.5e-10 off the +y line)
    x, y, th = unicycle_arc(1.0, 1.0, math.pi / 2, 3.0, 0.1 * STRAIGHT_LIMIT, 1.0)
    assert (x, y) == pytest.approx((1.0 - 1.5e-10, 4.0), abs=1e-15)


def test_ray_shapes_twin():
    rng = np.random.default_rng(2)
    poses, cubes = rng.uniform(-4, 4, (7, 3)), rng.uniform(-4, 4, (5, 3))
    holder = np.array([-1, 3, -1, -1, 0], dtype=np.int64)
    outs = [(np.zeros((7, 3)), np.zeros((5, 4)), np.zeros(5, dtype=np.bool_)) for _ in range(2)]
    ray_shapes(poses, 0.16, cubes, 0.1, holder, *outs[0])
    ray_shapes_ref(poses, 0.16, cubes, 0.1, holder, *outs[1])
    for a, b in zip(*outs, strict=True):
        assert np.array_equal(a, b)
    circles, boxes, active = outs[0]
    assert np.array_equal(circles, np.column_stack([poses[:, :2], np.full(7, 0.16)]))
    assert np.array_equal(boxes, np.column_stack([cubes, np.full(5, 0.1)]))
    assert active.tolist() == [True, False, True, True, False]
