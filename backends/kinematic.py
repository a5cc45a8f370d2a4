"""Exact differential-drive kinematics: the reference every other backend is checked against.

Each robot follows the unicycle model with its wheel speeds held constant over a step, integrated in
closed form (a straight line when ``omega = 0``, otherwise a circular arc)::

    v = r (w_r + w_l) / 2,   omega = r (w_r - w_l) / b
    theta' = theta + omega dt
    x' = x + (v / omega) (sin theta' - sin theta),   y' = y - (v / omega) (cos theta' - cos theta)

Nothing collides except robots with walls: a robot that would overlap a wall is pushed back out along the
wall's normal (it slides along it). Cubes do not move unless carried; a carried cube rides on its robot.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from backends import rays
from backends.base import Backend, BodyKind, FloatArray, IntArray, RayHits, RobotSpec, as_poses, wrap_angle
from backends.geometry import STRAIGHT_LIMIT, ray_shapes, unicycle_arc, wrap_theta

try:  # the clip ufunc itself: np.clip's Python wrapper costs ~1 us per call (same function, same numbers)
    from numpy._core.umath import clip as _clip
except ImportError:  # pragma: no cover - numpy < 2
    _clip = np.clip


def unicycle_step(poses: FloatArray, v: FloatArray, omega: FloatArray, dt: float) -> FloatArray:
    """Closed-form pose after ``dt`` s at constant ``v`` (units/s) and ``omega`` (rad/s); ``(N, 3)``."""
    x, y, th = poses[:, 0], poses[:, 1], poses[:, 2]
    dth = omega * dt
    th1 = th + dth
    small = np.abs(dth) < STRAIGHT_LIMIT
    safe = np.where(small, 1.0, omega)
    arc_x = (v / safe) * (np.sin(th1) - np.sin(th))
    arc_y = -(v / safe) * (np.cos(th1) - np.cos(th))
    mid = th + 0.5 * dth
    line_x = v * dt * np.cos(mid)
    line_y = v * dt * np.sin(mid)
    out = np.empty_like(poses)
    out[:, 0] = x + np.where(small, line_x, arc_x)
    out[:, 1] = y + np.where(small, line_y, arc_y)
    out[:, 2] = wrap_angle(th1)
    return out


def push_out_of_segments(xy: FloatArray, radius: float, segments: FloatArray) -> FloatArray:
    """Move discs of ``radius`` centred at ``xy`` ``(N, 2)`` out of capsules ``segments`` ``(W, 5)``."""
    xy = xy.copy()
    for x0, y0, x1, y1, r in segments:
        a = np.array([x0, y0])
        e = np.array([x1 - x0, y1 - y0])
        ll = float(e @ e)
        u = np.clip(((xy - a) @ e) / ll, 0.0, 1.0) if ll > 0 else np.zeros(len(xy))
        closest = a + u[:, None] * e
        d = xy - closest
        dist = np.hypot(d[:, 0], d[:, 1])
        need = radius + r
        hit = dist < need
        if np.any(hit):
            normal = np.array([-e[1], e[0]]) / np.sqrt(ll) if ll > 0 else np.array([1.0, 0.0])
            dirs = np.where(dist[:, None] > 1e-12, d / np.maximum(dist, 1e-12)[:, None], normal)
            xy[hit] = closest[hit] + dirs[hit] * need
    return xy


# -- numba twins of unicycle_step + push_out_of_segments (the numpy functions above are their references) --
@nb.njit(cache=True)
def unicycle_chords(poses, v, omega, dt, out):
    """``out`` ``(N, 2)``: the chord velocity ``(p(t + dt) - p(t)) / dt`` of each robot's exact arc
    (:func:`unicycle_step`); pymunk2d's drive. Twin: ``(unicycle_step(...)[:, :2] - poses[:, :2]) / dt``."""
    for i in range(poses.shape[0]):
        x1, y1, _th1 = unicycle_arc(poses[i, 0], poses[i, 1], poses[i, 2], v[i], omega[i], dt)
        out[i, 0] = (x1 - poses[i, 0]) / dt
        out[i, 1] = (y1 - poses[i, 1]) / dt


def unicycle_chords_ref(poses, v, omega, dt, out):
    """Numpy twin of :func:`unicycle_chords`."""
    out[...] = (unicycle_step(poses, v, omega, dt)[:, :2] - poses[:, :2]) / dt


@nb.njit(cache=True)
def kinematic_step(poses, speeds, params, segments):
    """One :meth:`KinematicBackend.step` in place: ``poses`` ``(N, 3)`` from wheel ``speeds`` ``(N, 2)``.

    ``params`` ``[wheel_radius, wheel_separation, dt, body_radius]``; ``segments`` ``(W, 5)`` capsules.
    Same operations as ``RobotSpec.body_velocity`` + :func:`unicycle_step` + :func:`push_out_of_segments`
    (walls in order, each moving the disc out along the normal), so the same numbers.
    """
    r = params[0]
    b = params[1]
    dt = params[2]
    radius = params[3]
    for i in range(poses.shape[0]):
        v = 0.5 * r * (speeds[i, 0] + speeds[i, 1])
        omega = r * (speeds[i, 0] - speeds[i, 1]) / b
        x, y, th1 = unicycle_arc(poses[i, 0], poses[i, 1], poses[i, 2], v, omega, dt)
        for w in range(segments.shape[0]):
            x0 = segments[w, 0]
            y0 = segments[w, 1]
            ex = segments[w, 2] - x0
            ey = segments[w, 3] - y0
            ll = ex * ex + ey * ey
            u = 0.0
            if ll > 0:
                u = min(max(((x - x0) * ex + (y - y0) * ey) / ll, 0.0), 1.0)
            cx = x0 + u * ex
            cy = y0 + u * ey
            dx = x - cx
            dy = y - cy
            dist = math.hypot(dx, dy)
            need = radius + segments[w, 4]
            if dist < need:
                if dist > 1e-12:
                    m = max(dist, 1e-12)
                    nx = dx / m
                    ny = dy / m
                elif ll > 0:
                    sl = math.sqrt(ll)
                    nx = -ey / sl
                    ny = ex / sl
                else:
                    nx = 1.0
                    ny = 0.0
                x = cx + nx * need
                y = cy + ny * need
        poses[i, 0] = x
        poses[i, 1] = y
        poses[i, 2] = wrap_theta(th1)


def kinematic_step_ref(poses, speeds, params, segments):
    """Numpy twin of :func:`kinematic_step` (the original backend step)."""
    r, b, dt, radius = params
    v = 0.5 * r * (speeds[:, 0] + speeds[:, 1])
    omega = r * (speeds[:, 0] - speeds[:, 1]) / b
    new = unicycle_step(poses, v, omega, dt)
    if len(segments):
        new[:, :2] = push_out_of_segments(new[:, :2], radius, segments)
    poses[...] = new


@nb.njit(cache=True)
def _sync_carried(carried, poses, cubes):
    """A carried cube rides on its robot: ``cubes[carried[i]] = poses[i]``."""
    for i in range(carried.shape[0]):
        c = carried[i]
        if 0 <= c < cubes.shape[0]:
            cubes[c, 0] = poses[i, 0]
            cubes[c, 1] = poses[i, 1]
            cubes[c, 2] = poses[i, 2]


class KinematicBackend(Backend):
    """Collision-free exact integrator (walls only). Implements :class:`backends.base.Backend`.

    Args:
        dt: physics step, s.
        wall_radius: half-thickness of wall capsules.
    """

    capabilities = frozenset({"ray_footprints"})
    """:attr:`backends.base.Backend.capabilities`."""

    name = "kinematic"

    def __init__(self, dt: float = 0.02, wall_radius: float = 0.0, *, use_numba: bool = True):
        if not dt > 0:
            raise ValueError(f"dt must be > 0, got {dt!r}")
        self.dt = float(dt)
        self.use_numba = bool(use_numba)
        self._step_kernel = kinematic_step if use_numba else kinematic_step_ref
        self.wall_radius = float(wall_radius)
        self.spec = RobotSpec()
        self._poses = np.zeros((0, 3))
        self._speeds = np.zeros((0, 2))
        self._cubes = np.zeros((0, 3))
        self._cube_side = 0.2
        self._walls = np.zeros((0, 5))
        self._carried = np.zeros(0, dtype=np.int64)   # (N,) cube per robot
        self._holder = np.zeros(0, dtype=np.int64)    # (M,) robot per cube
        self._params: FloatArray | None = None        # kinematic_step's [r, b, dt, radius]
        self._circles = np.zeros((0, 3))              # ray shapes, refilled at each cast
        self._boxes = np.zeros((0, 4))
        self._active = np.zeros(0, dtype=np.bool_)

    # -- building -------------------------------------------------------------------------------
    def add_robots(self, spec: RobotSpec, poses: FloatArray) -> None:
        poses = as_poses(poses)
        self.spec = spec
        self._poses = np.vstack([self._poses, poses])
        self._speeds = np.zeros((len(self._poses), 2))
        self._carried = np.concatenate([self._carried, np.full(len(poses), -1, dtype=np.int64)])

    def add_cubes(self, side: float, mass: float, poses: FloatArray) -> None:
        poses = as_poses(poses)
        self._cube_side = float(side)
        self._cubes = np.vstack([self._cubes, poses])
        self._holder = np.concatenate([self._holder, np.full(len(poses), -1, dtype=np.int64)])

    def add_walls(self, segments: FloatArray) -> None:
        seg = np.asarray(segments, dtype=np.float64).reshape(-1, 4)
        caps = np.column_stack([seg, np.full(len(seg), self.wall_radius)])
        self._walls = np.vstack([self._walls, caps])

    # -- state ----------------------------------------------------------------------------------
    def set_robot_poses(self, poses: FloatArray) -> None:
        poses = as_poses(poses)
        self._poses = poses.copy()
        self._poses[:, 2] = wrap_angle(poses[:, 2])
        self._speeds[:] = 0.0
        self._sync_carried()

    def set_cube_poses(self, poses: FloatArray) -> None:
        self._cubes = as_poses(poses).copy()
        self._carried[:] = -1
        self._holder[:] = -1

    def set_wheel_speeds(self, speeds: FloatArray) -> None:
        speeds = np.asarray(speeds, dtype=np.float64).reshape(len(self._poses), 2)
        limit = self.spec.max_wheel_speed_rad_s
        self._speeds = _clip(speeds, -limit, limit)

    def step(self) -> None:
        spec = self.spec
        new = self._poses.copy()  # a fresh array per step, as before (subclasses may hold the old one)
        params = self._params
        if params is None or params[3] != spec.radius:
            params = self._params = np.array([spec.wheel_radius, spec.wheel_separation, self.dt, spec.radius])
        self._step_kernel(new, self._speeds, params, self._walls)
        self._poses = new
        self._sync_carried()

    def robot_poses(self) -> FloatArray:
        return self._poses.copy()

    def cube_poses(self) -> FloatArray:
        return self._cubes.copy()

    def carried(self) -> IntArray:
        return self._carried.copy()

    # -- queries --------------------------------------------------------------------------------
    def ray_footprints(self):
        """The ray footprints (:meth:`backends.base.Backend.ray_footprints`)."""
        return (self.spec.radius, 0.5 * self._cube_side, self._walls)

    def cast_rays(self, start: FloatArray, end: FloatArray, ignore_robot=None) -> RayHits:
        n, m = len(self._poses), len(self._cubes)
        circles, boxes, active = self._circles, self._boxes, self._active
        if circles.shape[0] != n or boxes.shape[0] != m:
            circles = self._circles = np.zeros((n, 3))
            boxes = self._boxes = np.zeros((m, 4))
            active = self._active = np.zeros(m, dtype=np.bool_)
        ray_shapes(self._poses, self.spec.radius, self._cubes, 0.5 * self._cube_side, self._holder, circles,
                    boxes, active)
        frac, kind, index = rays.cast_rays_fast(start, end, circles, boxes, active, self._walls,
                                                ignore_robot)
        return RayHits(frac, kind, index)

    def grasp(self, robot: int, cube: int) -> bool:
        if self._carried[robot] >= 0 or self._holder[cube] >= 0:
            return False
        d = np.hypot(*(self._cubes[cube, :2] - self._poses[robot, :2]))
        if d > self.spec.grasp_reach:
            return False
        self._carried[robot] = cube
        self._holder[cube] = robot
        self._sync_carried()
        return True

    def release(self, robot: int, pose: FloatArray) -> None:
        cube = self._carried[robot]
        if cube < 0:
            return
        self._cubes[cube] = np.asarray(pose, dtype=np.float64).reshape(3)
        self._carried[robot] = -1
        self._holder[cube] = -1

    def _sync_carried(self) -> None:
        _sync_carried(self._carried, self._poses, self._cubes)



__all__ = ["KinematicBackend", "unicycle_step", "push_out_of_segments", "BodyKind", "kinematic_step",
           "kinematic_step_ref", "unicycle_chords", "unicycle_chords_ref"]
