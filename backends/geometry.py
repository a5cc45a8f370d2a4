"""Scalar geometry kernels shared by the 2D backends (numba, ``inline="always"`` where per robot).

* :func:`wrap_theta`: :func:`backends.base.wrap_angle` of one angle;
* :func:`unicycle_arc`: one robot's exact differential-drive step (the closed-form arc of
  :func:`backends.kinematic.unicycle_step`; docs/model.md), used by kinematic, pymunk2d (its drive) and
  numba2d;
* :func:`ray_shapes`: a world's bodies as the shapes the ray kernel casts against
  (:func:`backends.rays.cast_rays_kernel`).

Their numpy twins are :func:`backends.base.wrap_angle`, :func:`backends.kinematic.unicycle_step` and the
array expressions in :func:`ray_shapes_ref` (``tests/backends/test_geometry.py`` binds them).
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

#: ``|omega dt|`` below which the straight-line limit of the arc formula is used (series to 2nd order).
STRAIGHT_LIMIT = 1e-9

PI = math.pi
TWO_PI = 2.0 * math.pi


@nb.njit(cache=True, inline="always")
def wrap_theta(theta):
    """:func:`backends.base.wrap_angle` of one angle (same operations, same numbers)."""
    w = (theta + PI) % TWO_PI - PI
    if w <= -PI:
        w += TWO_PI
    return w


@nb.njit(cache=True, inline="always")
def unicycle_arc(x, y, th, v, omega, dt):
    """One robot's :func:`backends.kinematic.unicycle_step`: ``(x', y', theta' unwrapped)``.

    ``v`` units/s, ``omega`` rad/s, ``dt`` s; a straight line when ``|omega dt| < STRAIGHT_LIMIT`` (along
    the mid-step heading), else the arc ``x' = x + (v / omega) (sin theta' - sin theta)``,
    ``y' = y - (v / omega) (cos theta' - cos theta)``.
    """
    dth = omega * dt
    th1 = th + dth
    if abs(dth) < STRAIGHT_LIMIT:
        mid = th + 0.5 * dth
        return x + v * dt * math.cos(mid), y + v * dt * math.sin(mid), th1
    k = v / omega
    return x + k * (math.sin(th1) - math.sin(th)), y + -k * (math.cos(th1) - math.cos(th)), th1


@nb.njit(cache=True)
def ray_shapes(poses, radius, cubes, half_side, holder, out_circles, out_boxes, out_active):
    """The ray kernel's shapes of one world, written into the ``out_*`` arrays.

    Args:
        poses: ``(N, 3)`` robot poses; ``radius`` their body radius.
        cubes: ``(M, 3)`` cube poses; ``half_side`` half their side.
        holder: ``(M,)`` robot carrying each cube, -1 for none.
        out_circles: ``(N, 3)`` ``[x, y, radius]``; ``out_boxes`` ``(M, 4)`` ``[x, y, theta, half_side]``;
            ``out_active`` ``(M,)`` bool, the free-cube mask ``holder < 0``.
    """
    for i in range(poses.shape[0]):
        out_circles[i, 0] = poses[i, 0]
        out_circles[i, 1] = poses[i, 1]
        out_circles[i, 2] = radius
    for c in range(cubes.shape[0]):
        out_boxes[c, 0] = cubes[c, 0]
        out_boxes[c, 1] = cubes[c, 1]
        out_boxes[c, 2] = cubes[c, 2]
        out_boxes[c, 3] = half_side
        out_active[c] = holder[c] < 0


def ray_shapes_ref(poses, radius, cubes, half_side, holder, out_circles, out_boxes, out_active):
    """Numpy twin of :func:`ray_shapes`."""
    out_circles[:, :2] = poses[:, :2]
    out_circles[:, 2] = radius
    out_boxes[:, :3] = cubes
    out_boxes[:, 3] = half_side
    out_active[:] = np.asarray(holder) < 0


__all__ = ["STRAIGHT_LIMIT", "wrap_theta", "unicycle_arc", "ray_shapes", "ray_shapes_ref"]
