"""Ray casting against the 2D shapes every backend is made of (numba kernel + numpy twin).

Shapes (config units):

* circles ``(C, 3)`` ``[x, y, radius]``: robots;
* boxes ``(B, 4)`` ``[x, y, theta, half_side]``: square cubes, with a ``(B,)`` bool ``box_active`` mask
  (carried cubes are inactive: they ride above the sensors);
* segments ``(S, 5)`` ``[x0, y0, x1, y1, radius]``: walls, as capsules of the given radius (0 = a line).

A ray ``start -> end`` is ``p(t) = start + t (end - start)``, ``t in [0, 1]``. The first hit is the
smallest ``t`` over all shapes; a ray starting inside (or on) a shape hits it at ``t = 0``. Ties are broken
by kind order wall < robot < cube, then by index, so both implementations agree exactly.

The kernel rejects shapes whose bounding box misses the ray's (padded by 1e-9, so it never drops a hit)
and computes each box's cosine and sine once per call; the numpy twin tests every shape.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from backends.base import BodyKind

#: The body-kind codes of :class:`backends.base.BodyKind` (the one table) as plain ints, for the kernels
#: (numba reads module-level ints as compile-time constants). The first-hit tie order is this order.
KIND_NONE = int(BodyKind.NONE)
KIND_WALL = int(BodyKind.WALL)
KIND_ROBOT = int(BodyKind.ROBOT)
KIND_CUBE = int(BodyKind.CUBE)

_EPS = 1e-15
_BB_PAD = 1e-9  # bounding-box rejects are padded so that they never drop a touching hit
SQRT2 = math.sqrt(2.0)


@nb.njit(cache=True, inline="always")
def ray_circle(sx, sy, dx, dy, cx, cy, r):
    """Smallest t in [0, 1] where the ray enters the disc, 0 if it starts inside, inf if it misses."""
    fx = sx - cx
    fy = sy - cy
    c = fx * fx + fy * fy - r * r
    if c <= 0.0:
        return 0.0
    a = dx * dx + dy * dy
    if a < _EPS:
        return math.inf
    b = fx * dx + fy * dy  # half of the usual b
    disc = b * b - a * c
    if disc < 0.0 or b > 0.0:
        return math.inf  # misses, or the disc is behind the start (start outside, moving away)
    t = c / (-b + math.sqrt(disc))  # the smaller root, written to avoid cancellation
    if t <= 1.0:
        return t
    return math.inf


@nb.njit(cache=True, inline="always")
def ray_box(sx, sy, dx, dy, cx, cy, ct, st, h):
    """Smallest t in [0, 1] where the ray enters the square box (slab method), 0 inside, inf on a miss.

    ``ct, st``: cosine and sine of the box's angle (computed once per call, not per ray).
    """
    rx = sx - cx
    ry = sy - cy
    px = ct * rx + st * ry
    py = -st * rx + ct * ry
    qx = ct * dx + st * dy
    qy = -st * dx + ct * dy
    if abs(px) <= h and abs(py) <= h:
        return 0.0
    t0 = 0.0
    t1 = 1.0
    for k in range(2):
        p = px if k == 0 else py
        q = qx if k == 0 else qy
        if abs(q) < _EPS:
            if abs(p) > h:
                return math.inf
        else:
            ta = (-h - p) / q
            tb = (h - p) / q
            if ta > tb:
                ta, tb = tb, ta
            if ta > t0:
                t0 = ta
            if tb < t1:
                t1 = tb
            if t0 > t1:
                return math.inf
    return t0


@nb.njit(cache=True, inline="always")
def _ray_line(sx, sy, dx, dy, ax, ay, ex, ey):
    """t in [0, 1] where the ray crosses segment a -> a + e (radius 0), inf if it does not."""
    denom = dx * ey - dy * ex
    if abs(denom) < _EPS:
        return math.inf
    wx = ax - sx
    wy = ay - sy
    t = (wx * ey - wy * ex) / denom
    u = (wx * dy - wy * dx) / denom
    if t < 0.0 or t > 1.0 or u < 0.0 or u > 1.0:
        return math.inf
    return t


@nb.njit(cache=True, inline="always")
def ray_capsule(sx, sy, dx, dy, x0, y0, x1, y1, r):
    """Smallest t in [0, 1] where the ray enters the capsule around segment (x0, y0)-(x1, y1)."""
    ex = x1 - x0
    ey = y1 - y0
    ll = ex * ex + ey * ey
    # start inside the capsule?
    if ll > _EPS:
        u = ((sx - x0) * ex + (sy - y0) * ey) / ll
        u = min(max(u, 0.0), 1.0)
    else:
        u = 0.0
    qx = x0 + u * ex - sx
    qy = y0 + u * ey - sy
    if qx * qx + qy * qy <= r * r and r > 0.0:
        return 0.0
    if r <= 0.0:
        return _ray_line(sx, sy, dx, dy, x0, y0, ex, ey)
    best = math.inf
    if ll > _EPS:
        inv = 1.0 / math.sqrt(ll)
        nx = -ey * inv * r
        ny = ex * inv * r
        t = _ray_line(sx, sy, dx, dy, x0 + nx, y0 + ny, ex, ey)
        best = min(best, t)
        t = _ray_line(sx, sy, dx, dy, x0 - nx, y0 - ny, ex, ey)
        best = min(best, t)
    best = min(best, ray_circle(sx, sy, dx, dy, x0, y0, r))
    best = min(best, ray_circle(sx, sy, dx, dy, x1, y1, r))
    return best


@nb.njit(cache=True, inline="always")
def ray_bounds(sx, sy, dx, dy):
    """``(lox, hix, loy, hiy)``: the bounding box of the ray ``(sx, sy) -> (sx + dx, sy + dy)``, padded by
    ``_BB_PAD`` so that a reject never drops a touching hit."""
    return (min(sx, sx + dx) - _BB_PAD, max(sx, sx + dx) + _BB_PAD, min(sy, sy + dy) - _BB_PAD,
            max(sy, sy + dy) + _BB_PAD)


@nb.njit(cache=True, inline="always")
def misses_box(x0, y0, x1, y1, r, lox, hix, loy, hiy):
    """True when the bounding box of segment ``(x0, y0)-(x1, y1)`` grown by ``r`` (a capsule; a disc when
    the two ends are equal) misses the box ``[lox, hix] x [loy, hiy]``: a ray inside that box cannot hit
    the shape."""
    return (min(x0, x1) - r > hix or max(x0, x1) + r < lox or min(y0, y1) - r > hiy
            or max(y0, y1) + r < loy)


@nb.njit(cache=True)
def cast_rays_kernel(start, end, circles, boxes, box_active, segments, ignore_robot,
                     out_fraction, out_kind, out_index):
    """First hit per ray (numba). See the module docstring for shapes; outputs are ``(R,)`` arrays.

    ``ignore_robot`` ``(R,)`` int64: a robot index each ray passes through (its own body), -1 for none.
    """
    n_boxes = boxes.shape[0]
    n_rays = start.shape[0]
    box_cos = np.empty(n_boxes)
    box_sin = np.empty(n_boxes)
    for b in range(n_boxes):
        box_cos[b] = math.cos(boxes[b, 2])
        box_sin[b] = math.sin(boxes[b, 2])
    for k in range(n_rays):
        sx = start[k, 0]
        sy = start[k, 1]
        dx = end[k, 0] - sx
        dy = end[k, 1] - sy
        best = math.inf
        kind = KIND_NONE
        index = -1
        # the ray's bounding box (a conservative early reject for capsules and boxes, which cost the most)
        lox, hix, loy, hiy = ray_bounds(sx, sy, dx, dy)
        for w in range(segments.shape[0]):
            rw = segments[w, 4]
            if misses_box(segments[w, 0], segments[w, 1], segments[w, 2], segments[w, 3], rw, lox, hix, loy,
                           hiy):
                continue
            t = ray_capsule(sx, sy, dx, dy, segments[w, 0], segments[w, 1], segments[w, 2],
                             segments[w, 3], segments[w, 4])
            if t < best:
                best = t
                kind = KIND_WALL
                index = w
        skip = ignore_robot[k]
        for c in range(circles.shape[0]):
            if c == skip:
                continue
            cx = circles[c, 0]
            cy = circles[c, 1]
            if misses_box(cx, cy, cx, cy, circles[c, 2], lox, hix, loy, hiy):
                continue
            t = ray_circle(sx, sy, dx, dy, cx, cy, circles[c, 2])
            if t < best:
                best = t
                kind = KIND_ROBOT
                index = c
        for b in range(n_boxes):
            if not box_active[b]:
                continue
            reach = boxes[b, 3] * SQRT2  # circumradius
            if misses_box(boxes[b, 0], boxes[b, 1], boxes[b, 0], boxes[b, 1], reach, lox, hix, loy, hiy):
                continue
            t = ray_box(sx, sy, dx, dy, boxes[b, 0], boxes[b, 1], box_cos[b], box_sin[b], boxes[b, 3])
            if t < best:
                best = t
                kind = KIND_CUBE
                index = b
        if kind == KIND_NONE:
            out_fraction[k] = 1.0
        else:
            out_fraction[k] = best
        out_kind[k] = kind
        out_index[k] = index


def ray_args(start, end, ignore_robot=None):
    """``(start, end, ignore)`` as contiguous ``(R, 2)``, ``(R, 2)`` float64 and ``(R,)`` int64 (-1: none);
    ``ValueError`` if ``start`` and ``end`` differ in shape."""
    start = np.ascontiguousarray(start, dtype=np.float64).reshape(-1, 2)
    end = np.ascontiguousarray(end, dtype=np.float64).reshape(-1, 2)
    n = start.shape[0]
    if end.shape != start.shape:
        raise ValueError(f"start {start.shape} and end {end.shape} differ")
    ignore = (np.full(n, -1, dtype=np.int64) if ignore_robot is None
              else np.ascontiguousarray(ignore_robot, dtype=np.int64).reshape(n))
    return start, end, ignore


def circles_of(poses, radius):
    """``(N, 3)`` ray circles ``[x, y, radius]`` of robots at ``poses`` ``(N, 3)``."""
    out = np.empty((len(poses), 3))
    out[:, :2] = poses[:, :2]
    out[:, 2] = radius
    return out


def boxes_of(cubes, half_side):
    """``(M, 4)`` ray boxes ``[x, y, theta, half_side]`` of cubes at ``cubes`` ``(M, 3)``."""
    out = np.empty((len(cubes), 4))
    out[:, :3] = cubes
    out[:, 3] = half_side
    return out


def cast_rays(start, end, circles, boxes, box_active, segments, ignore_robot=None):
    """Allocate outputs and run :func:`cast_rays_kernel`. Returns ``(fraction, kind, index)``."""
    start, end, ignore_robot = ray_args(start, end, ignore_robot)
    n = start.shape[0]
    fraction = np.empty(n, dtype=np.float64)
    kind = np.empty(n, dtype=np.int8)
    index = np.empty(n, dtype=np.int64)
    cast_rays_kernel(start, end, np.ascontiguousarray(circles, dtype=np.float64).reshape(-1, 3),
                     np.ascontiguousarray(boxes, dtype=np.float64).reshape(-1, 4),
                     np.ascontiguousarray(box_active, dtype=np.bool_).reshape(-1),
                     np.ascontiguousarray(segments, dtype=np.float64).reshape(-1, 5),
                     ignore_robot, fraction, kind, index)
    return fraction, kind, index


def cast_rays_fast(start, end, circles, boxes, box_active, segments, ignore_robot=None):
    """:func:`cast_rays` for callers whose shape arrays are already contiguous float64 / bool (a
    backend's own buffers): only ``start``, ``end`` and ``ignore_robot`` are checked, the rest is passed
    as is. Same results; a few microseconds less per call."""
    n = start.shape[0] if start.ndim == 2 else -1
    if (n < 0 or start.dtype != np.float64 or end.dtype != np.float64 or not start.flags.c_contiguous
            or not end.flags.c_contiguous or end.shape != start.shape or start.shape[1] != 2
            or ignore_robot is None or ignore_robot.dtype != np.int64 or ignore_robot.shape != (n,)
            or not ignore_robot.flags.c_contiguous):
        return cast_rays(start, end, circles, boxes, box_active, segments, ignore_robot)
    fraction = np.empty(n, dtype=np.float64)
    kind = np.empty(n, dtype=np.int8)
    index = np.empty(n, dtype=np.int64)
    cast_rays_kernel(start, end, circles, boxes, box_active, segments, ignore_robot, fraction, kind, index)
    return fraction, kind, index


def cast_rays_ref(start, end, circles, boxes, box_active, segments, ignore_robot=None):
    """Plain-numpy twin of :func:`cast_rays` (one ray at a time, vectorised over shapes)."""
    start = np.asarray(start, dtype=np.float64).reshape(-1, 2)
    end = np.asarray(end, dtype=np.float64).reshape(-1, 2)
    circles = np.asarray(circles, dtype=np.float64).reshape(-1, 3)
    boxes = np.asarray(boxes, dtype=np.float64).reshape(-1, 4)
    box_active = np.asarray(box_active, dtype=bool).reshape(-1)
    segments = np.asarray(segments, dtype=np.float64).reshape(-1, 5)
    n = start.shape[0]
    if ignore_robot is None:
        ignore_robot = np.full(n, -1, dtype=np.int64)
    fraction = np.ones(n)
    kind = np.zeros(n, dtype=np.int8)
    index = np.full(n, -1, dtype=np.int64)
    with np.errstate(divide="ignore", invalid="ignore"):
        for k in range(n):
            s = start[k]
            d = end[k] - s
            cands = []  # (t, kind, index), first minimum wins in kind order
            cands.append((_capsules_ref(s, d, segments), KIND_WALL))
            tc = _circles_ref(s, d, circles)
            if 0 <= ignore_robot[k] < tc.size:
                tc[ignore_robot[k]] = np.inf
            cands.append((tc, KIND_ROBOT))
            tb = _boxes_ref(s, d, boxes)
            tb[~box_active] = np.inf
            cands.append((tb, KIND_CUBE))
            best = np.inf
            for t, kd in cands:
                if t.size and np.min(t) < best:
                    best = float(np.min(t))
                    kind[k] = kd
                    index[k] = int(np.argmin(t))
            if kind[k] != KIND_NONE:
                fraction[k] = best
    return fraction, kind, index


def _circles_ref(s, d, circles, ):
    f = s[None, :] - circles[:, :2]
    c = np.einsum("ij,ij->i", f, f) - circles[:, 2] ** 2
    a = d @ d
    b = f @ d
    disc = b * b - a * c
    t = np.where((disc >= 0) & (b <= 0), c / (-b + np.sqrt(np.maximum(disc, 0.0))), np.inf)
    t = np.where(t <= 1.0, t, np.inf)
    if a < _EPS:
        t = np.full_like(c, np.inf)
    return np.where(c <= 0, 0.0, t)


def _boxes_ref(s, d, boxes):
    ct, st, h = np.cos(boxes[:, 2]), np.sin(boxes[:, 2]), boxes[:, 3]
    r = s[None, :] - boxes[:, :2]
    p = np.stack([ct * r[:, 0] + st * r[:, 1], -st * r[:, 0] + ct * r[:, 1]], axis=1)
    q = np.stack([ct * d[0] + st * d[1], -st * d[0] + ct * d[1]], axis=1)
    t0 = np.zeros(len(boxes))
    t1 = np.ones(len(boxes))
    miss = np.zeros(len(boxes), dtype=bool)
    for k in range(2):
        par = np.abs(q[:, k]) < _EPS
        miss |= par & (np.abs(p[:, k]) > h)
        ta = (-h - p[:, k]) / q[:, k]
        tb = (h - p[:, k]) / q[:, k]
        lo, hi = np.minimum(ta, tb), np.maximum(ta, tb)
        t0 = np.where(par, t0, np.maximum(t0, lo))
        t1 = np.where(par, t1, np.minimum(t1, hi))
    t = np.where(miss | (t0 > t1), np.inf, t0)
    inside = (np.abs(p[:, 0]) <= h) & (np.abs(p[:, 1]) <= h)
    return np.where(inside, 0.0, t)


def _lines_ref(s, d, a, e):
    denom = d[0] * e[:, 1] - d[1] * e[:, 0]
    w = a - s[None, :]
    t = (w[:, 0] * e[:, 1] - w[:, 1] * e[:, 0]) / denom
    u = (w[:, 0] * d[1] - w[:, 1] * d[0]) / denom
    ok = (np.abs(denom) >= _EPS) & (t >= 0) & (t <= 1) & (u >= 0) & (u <= 1)
    return np.where(ok, t, np.inf)


def _capsules_ref(s, d, segs):
    if len(segs) == 0:
        return np.zeros(0)
    a, b, r = segs[:, 0:2], segs[:, 2:4], segs[:, 4]
    e = b - a
    ll = np.einsum("ij,ij->i", e, e)
    u = np.clip(np.einsum("ij,ij->i", s[None, :] - a, e) / np.where(ll > _EPS, ll, 1.0), 0.0, 1.0)
    u = np.where(ll > _EPS, u, 0.0)
    q = a + u[:, None] * e - s[None, :]
    inside = (np.einsum("ij,ij->i", q, q) <= r * r) & (r > 0)
    thin = _lines_ref(s, d, a, e)
    n = np.stack([-e[:, 1], e[:, 0]], axis=1) / np.sqrt(np.where(ll > _EPS, ll, 1.0))[:, None] * r[:, None]
    side1 = np.where(ll > _EPS, _lines_ref(s, d, a + n, e), np.inf)
    side2 = np.where(ll > _EPS, _lines_ref(s, d, a - n, e), np.inf)
    caps0 = _circles_ref(s, d, np.column_stack([a, r]))
    caps1 = _circles_ref(s, d, np.column_stack([b, r]))
    thick = np.minimum(np.minimum(side1, side2), np.minimum(caps0, caps1))
    t = np.where(r > 0, thick, thin)
    return np.where(inside, 0.0, t)
