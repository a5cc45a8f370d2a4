"""numba2d's narrow phase (backends/numba2d/contacts.py) against closed-form depths, normals and contact
points."""

from __future__ import annotations

import math

import numpy as np
import pytest

from backends.numba2d import box_box, box_capsule, disc_box, disc_capsule, disc_disc

R = 0.16   # robot radius
H = 0.1    # cube half side


def test_disc_disc_and_disc_capsule():
    np.testing.assert_allclose(disc_disc(0.0, 0.0, 0.3, 0.0, R, R), (0.02, 1.0, 0.0), atol=1e-12)
    np.testing.assert_allclose(disc_disc(0.0, 0.0, 0.0, -0.4, R, R), (-0.08, 0.0, -1.0), atol=1e-12)
    # the bottom wall y = -5 (radius 0.05), a disc centred 0.2 above it: 0.01 deep, pushed up
    np.testing.assert_allclose(disc_capsule(1.0, -4.8, R, -5, -5, 5, -5, 0.05), (0.01, 0.0, 1.0), atol=1e-12)
    # beyond the segment's end: the end cap, along the diagonal
    d, nx, ny = disc_capsule(5.1, -5.1, R, -5, -5, 5, -5, 0.05)
    assert d == pytest.approx(0.21 - 0.1 * math.sqrt(2), abs=1e-12)
    np.testing.assert_allclose((nx, ny), (1 / math.sqrt(2), -1 / math.sqrt(2)), atol=1e-12)


def test_disc_box():
    c, s = 1.0, 0.0
    # face contact: disc 0.2 right of the centre, 0.06 deep, contact at the face's middle
    np.testing.assert_allclose(disc_box(0.2, 0.0, R, 0.0, 0.0, c, s, H), (0.06, 1.0, 0.0, 0.1, 0.0),
                               atol=1e-12)
    # a box turned 45 degrees shows its corner (h sqrt 2 from the centre) to a disc on the x axis
    c = s = math.sqrt(0.5)
    d, nx, ny, px, py = disc_box(0.28, 0.0, R, 0.0, 0.0, c, s, H)
    assert d == pytest.approx(R - (0.28 - H * math.sqrt(2)), abs=1e-12)
    np.testing.assert_allclose((nx, ny, px, py), (1.0, 0.0, H * math.sqrt(2), 0.0), atol=1e-12)
    # centre inside: leaves through the nearest face (here the top one, 0.03 away)
    d, nx, ny, px, py = disc_box(0.01, 0.07, R, 0.0, 0.0, 1.0, 0.0, H)
    np.testing.assert_allclose((d, nx, ny, px, py), (R + 0.03, 0.0, 1.0, 0.01, 0.1), atol=1e-12)


def test_box_box():
    # aligned, 0.15 apart: 0.05 deep along x; face against face: the middle of the shared face
    np.testing.assert_allclose(box_box(0, 0, 1, 0, 0.15, 0.0, 1, 0, H), (0.05, 1, 0, 0.05, 0.0), atol=1e-12)
    # offset by 0.05 in y: the incident face [-0.05, 0.15] clipped to the reference face [-0.1, 0.1]
    np.testing.assert_allclose(box_box(0, 0, 1, 0, 0.15, 0.05, 1, 0, H), (0.05, 1, 0, 0.05, 0.025),
                               atol=1e-12)
    # B turned 45 degrees, its corner 0.02 into A's right face: contact at that corner
    q = math.sqrt(0.5)
    bx = H + H * math.sqrt(2) - 0.02
    d, nx, ny, px, py = box_box(0, 0, 1, 0, bx, 0.0, q, q, H)
    np.testing.assert_allclose((d, nx, ny, px, py), (0.02, 1.0, 0.0, H - 0.02, 0.0), atol=1e-12)
    # the same from B's side: the normal still points from the first box to the second
    d, nx, ny, px, py = box_box(bx, 0.0, q, q, 0, 0, 1, 0, H)
    np.testing.assert_allclose((d, nx, ny, px, py), (0.02, -1.0, 0.0, H - 0.02, 0.0), atol=1e-12)
    assert box_box(0, 0, 1, 0, 0.25, 0.0, 1, 0, H)[0] == pytest.approx(-0.05)


def test_box_capsule():
    wall = (-1.0, 0.0, 1.0, 0.0, 0.05)
    # aligned box 0.12 above the wall line: 0.03 deep, pushed up, contact at the bottom face's middle
    np.testing.assert_allclose(box_capsule(0.0, 0.12, 1.0, 0.0, H, *wall), (0.03, 0, 1, 0.0, 0.02),
                               atol=1e-12)
    # turned 45 degrees: its lowest corner
    q = math.sqrt(0.5)
    low = 0.15 - H * math.sqrt(2)
    np.testing.assert_allclose(box_capsule(0.0, 0.15, q, q, H, *wall), (0.05 - low, 0, 1, 0.0, low),
                               atol=1e-12)
    # deep (the segment crosses the box): out along the wall normal by h + radius - 0.05
    d, nx, ny, _px, _py = box_capsule(0.0, 0.05, 1.0, 0.0, H, *wall)
    np.testing.assert_allclose((d, nx, ny), (0.1, 0.0, 1.0), atol=1e-12)
    # a segment's end pointing at the box's right face
    np.testing.assert_allclose(box_capsule(0.0, 0.0, 1.0, 0.0, H, 0.12, 0.0, 1.0, 0.0, 0.05),
                               (0.03, -1.0, 0.0, 0.1, 0.0), atol=1e-12)
    assert box_capsule(0.0, 0.2, 1.0, 0.0, H, *wall)[0] == pytest.approx(-0.05)
