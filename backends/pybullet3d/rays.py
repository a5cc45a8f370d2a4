"""pybullet3d's rays: ``rayTestBatch`` at the sensor plane (``rays="bullet"``, with 2D containment and
exact footprint fractions) or the shared 2D kernel on the same footprints (``rays="numba"``, the
``ray_footprints`` capability of :class:`backends.base.Backend`).
"""

from __future__ import annotations

import numpy as np
import pybullet as p

from backends import rays
from backends.base import Backend, BodyKind, FloatArray, IntArray, RayHits
from backends.pybullet3d.urdf import RAY_MASK

__all__ = ["PyBulletRays"]

#: Largest batch ``rayTestBatch`` accepts (pybullet's MAX_RAY_INTERSECTION_BATCH_SIZE is 16384).
_RAY_CHUNK = 16384
#: Rays whose start is moved past an ignored robot start this far beyond its disc (config units).
_EXIT_EPS = 1e-9


class PyBulletRays(Backend):
    """The ray queries of :class:`~backends.pybullet3d.world.PyBullet3DBackend` (its state: ``rays``,
    ``spec``, ``sensor_height``, ``_cid``, ``_robots``, ``_cubes``, ``_holder``, ``_cube_side``,
    ``_segments``, ``_wall_rects``, ``_lookup``, the pose caches; set up by its constructor)."""

    # -- queries --------------------------------------------------------------------------------
    def ray_footprints(self):
        """The ray footprints (:meth:`backends.base.Backend.ray_footprints`)."""
        if self.rays != "numba":
            return None
        return (self.spec.radius, 0.5 * self._cube_side, self._segments)

    def cast_rays(self, start: FloatArray, end: FloatArray, ignore_robot: IntArray | None = None) -> RayHits:
        if self.rays == "numba":
            return self.cast_rays_numba(start, end, ignore_robot)
        return self.cast_rays_bullet(start, end, ignore_robot)

    def cast_rays_numba(self, start: FloatArray, end: FloatArray, ignore_robot: IntArray | None = None
                        ) -> RayHits:
        """The numba kernel of :mod:`backends.rays` on the bodies' footprints at the sensor plane.

        Robots are discs, free cubes squares, walls capsules of ``wall_radius`` (the boxes' rectangles
        differ only beyond the segments' ends); poses are read from pybullet.
        """
        robots = self._robot_state()
        if self._circles_of is not robots:      # shapes are rebuilt once per pose read, not per call
            self._circles, self._circles_of = rays.circles_of(robots, self.spec.radius), robots
        cubes = self._cube_state()
        if self._boxes_of is not cubes:
            self._boxes, self._boxes_of = rays.boxes_of(cubes, 0.5 * self._cube_side), cubes
        return RayHits(*rays.cast_rays(start, end, self._circles, self._boxes, self._holder < 0,
                                        self._segments, ignore_robot))

    def cast_rays_bullet(self, start: FloatArray, end: FloatArray, ignore_robot: IntArray | None = None
                         ) -> RayHits:
        """pybullet ``rayTestBatch`` at the sensor plane; 2D containment, exact footprint fractions."""
        start, end, ignore = rays.ray_args(start, end, ignore_robot)
        n = len(start)
        fraction = np.ones(n)
        kind = np.zeros(n, dtype=np.int8)
        index = np.full(n, -1, dtype=np.int64)
        if n == 0:
            return RayHits(fraction, kind, index)
        robots = self._robot_state()
        d = end - start
        inside_kind, inside_index = self._containment(start, ignore, robots)
        done = inside_kind != BodyKind.NONE
        fraction[done] = 0.0
        kind[done] = inside_kind[done]
        index[done] = inside_index[done]

        # rays that pass through an ignored robot start where they leave its disc
        t0 = np.zeros(n)
        t_exit = np.full(n, np.inf)
        has = (ignore >= 0) & ~done
        if np.any(has):
            k = np.flatnonzero(has)
            t_in, t_out = _disc_interval(start[k], d[k], robots[ignore[k], :2], self.spec.radius)
            t_exit[k] = t_out
            starts_in = (t_in <= 0.0) & (t_out > 0.0)
            t0[k[starts_in]] = t_out[starts_in]
        live = ~done & (t0 < 1.0) & (np.hypot(d[:, 0], d[:, 1]) > 0)
        t0 = np.where(live & (t0 > 0), t0 + _EXIT_EPS / np.maximum(np.hypot(d[:, 0], d[:, 1]), 1e-300), t0)
        todo = np.flatnonzero(live)
        for _ in range(2):
            if len(todo) == 0:
                break
            f, kd, ix = self._ray_batch(start[todo] + t0[todo, None] * d[todo], end[todo])
            total = t0[todo] + (1.0 - t0[todo]) * f
            again = (kd == BodyKind.ROBOT) & (ix == ignore[todo]) & np.isfinite(t_exit[todo])
            keep = ~again
            fraction[todo[keep]] = total[keep]
            kind[todo[keep]] = kd[keep]
            index[todo[keep]] = ix[keep]
            # entered the ignored robot from outside: cast again from where the ray leaves it
            todo = todo[again]
            lens = np.maximum(np.hypot(d[todo, 0], d[todo, 1]), 1e-300)
            t0[todo] = t_exit[todo] + _EXIT_EPS / lens
            todo = todo[t0[todo] < 1.0]
        return RayHits(fraction, kind, index)

    def _containment(self, start: FloatArray, ignore: IntArray, robots: FloatArray
                     ) -> tuple[IntArray, IntArray]:
        """Kind and index of the body each ray start lies inside (2D footprints; ties: wall, robot, cube)."""
        n = len(start)
        kind = np.zeros(n, dtype=np.int8)
        index = np.full(n, -1, dtype=np.int64)
        if len(self._cubes):
            cubes = self._cube_state()
            free = np.flatnonzero(self._holder < 0)
            if len(free):
                c = cubes[free]
                rel = start[:, None, :] - c[None, :, :2]
                ct, st = np.cos(c[:, 2]), np.sin(c[:, 2])
                px = ct * rel[..., 0] + st * rel[..., 1]
                py = -st * rel[..., 0] + ct * rel[..., 1]
                h = 0.5 * self._cube_side
                inside = (np.abs(px) <= h) & (np.abs(py) <= h)
                _mark(kind, index, inside, free, BodyKind.CUBE)
        if len(self._robots):
            rel = start[:, None, :] - robots[None, :, :2]
            inside = np.einsum("rnk,rnk->rn", rel, rel) <= self.spec.radius ** 2
            inside &= np.arange(len(self._robots))[None, :] != ignore[:, None]
            _mark(kind, index, inside, np.arange(len(self._robots)), BodyKind.ROBOT)
        if len(self._wall_rects):
            wr = self._wall_rects
            rel = start[:, None, :] - wr[None, :, :2]
            along = rel[..., 0] * wr[:, 2] + rel[..., 1] * wr[:, 3]
            across = -rel[..., 0] * wr[:, 3] + rel[..., 1] * wr[:, 2]
            inside = (along >= -wr[:, 5]) & (along <= wr[:, 4] + wr[:, 5]) & (np.abs(across) <= wr[:, 5])
            _mark(kind, index, inside, np.arange(len(wr)), BodyKind.WALL)
        return kind, index

    def _ray_batch(self, s: FloatArray, e: FloatArray) -> tuple[FloatArray, IntArray, IntArray]:
        """pybullet ``rayTestBatch`` at sensor height: fraction, kind, index per ray."""
        z = self.sensor_height
        n = len(s)
        frac = np.ones(n)
        kind = np.zeros(n, dtype=np.int8)
        index = np.full(n, -1, dtype=np.int64)
        s3 = np.column_stack([s, np.full(n, z)]).tolist()
        e3 = np.column_stack([e, np.full(n, z)]).tolist()
        uids = np.full(n, -1, dtype=np.int64)
        for lo in range(0, n, _RAY_CHUNK):
            res = p.rayTestBatch(s3[lo:lo + _RAY_CHUNK], e3[lo:lo + _RAY_CHUNK], numThreads=1,
                                 collisionFilterMask=RAY_MASK, physicsClientId=self._cid)
            for j, hit in enumerate(res):
                if hit[0] >= 0:
                    uids[lo + j] = hit[0]
                    frac[lo + j] = hit[2]
        hit = uids >= 0
        kind[hit] = self._lookup[uids[hit], 0]
        index[hit] = self._lookup[uids[hit], 1]
        frac[~hit] = 1.0
        self._refine(s, e - s, frac, kind, index)
        return frac, kind, index

    def _refine(self, s: FloatArray, d: FloatArray, frac: FloatArray, kind: np.ndarray, index: np.ndarray
                ) -> None:
        """Replace Bullet's fractions by the exact entry of each ray into the footprint of the body it hit.

        Bullet's convex ray cast stops within ~1e-3 units of a cylinder and rounds box corners by its
        collision margin; the bodies are upright extrusions of discs, squares and rectangles, so the exact
        entry at the sensor plane is closed-form. Where the closed form misses (a grazing hit) Bullet's
        fraction is kept.
        """
        exact = np.full(len(s), np.nan)
        sel = np.flatnonzero(kind == BodyKind.ROBOT)
        if len(sel):
            c = self._robot_state()[index[sel], :2]
            t_in, _t_out = _disc_interval(s[sel], d[sel], c, self.spec.radius)
            exact[sel] = t_in
        sel = np.flatnonzero(kind == BodyKind.CUBE)
        if len(sel):
            c = self._cube_state()[index[sel]]
            h = 0.5 * self._cube_side
            exact[sel] = _box_entry(s[sel], d[sel], c[:, :2], c[:, 2], np.full(len(sel), h),
                                    np.full(len(sel), h))
        sel = np.flatnonzero(kind == BodyKind.WALL)
        if len(sel):
            wr = self._wall_rects[index[sel]]
            centre = wr[:, :2] + 0.5 * wr[:, 4:5] * wr[:, 2:4]
            exact[sel] = _box_entry(s[sel], d[sel], centre, np.arctan2(wr[:, 3], wr[:, 2]),
                                    0.5 * wr[:, 4] + wr[:, 5], wr[:, 5])
        ok = np.isfinite(exact) & (exact >= 0.0) & (exact <= 1.0)
        frac[ok] = exact[ok]


def _mark(kind: np.ndarray, index: np.ndarray, inside: np.ndarray, ids: np.ndarray, code: BodyKind) -> None:
    """Overwrite ``kind``/``index`` where ``inside`` ``(R, K)`` has a hit (lowest column wins)."""
    any_in = np.any(inside, axis=1)
    if np.any(any_in):
        first = np.argmax(inside, axis=1)
        kind[any_in] = int(code)
        index[any_in] = ids[first[any_in]]


def _disc_interval(s: FloatArray, d: FloatArray, c: FloatArray, r: float) -> tuple[FloatArray, FloatArray]:
    """Entry and exit ``t`` of rays ``s + t d`` through discs at ``c`` of radius ``r`` (inf when missed)."""
    f = s - c
    a = np.einsum("ij,ij->i", d, d)
    b = np.einsum("ij,ij->i", f, d)
    cc = np.einsum("ij,ij->i", f, f) - r * r
    disc = b * b - a * cc
    ok = (disc >= 0) & (a > 0)
    root = np.sqrt(np.where(ok, disc, 0.0))
    safe = np.where(a > 0, a, 1.0)
    t_in = np.where(ok, (-b - root) / safe, np.inf)
    t_out = np.where(ok, (-b + root) / safe, np.inf)
    return t_in, t_out


def _box_entry(s: FloatArray, d: FloatArray, c: FloatArray, theta: FloatArray, hx: FloatArray,
               hy: FloatArray) -> FloatArray:
    """Entry ``t`` (slab method) of rays ``s + t d`` ``(K, 2)`` into rectangles centred at ``c`` ``(K, 2)``,
    rotated by ``theta`` ``(K,)``, half-sizes ``hx, hy`` ``(K,)``; 0 inside, inf when missed."""
    ct, st = np.cos(theta), np.sin(theta)
    rx, ry = s[:, 0] - c[:, 0], s[:, 1] - c[:, 1]
    px, py = ct * rx + st * ry, -st * rx + ct * ry
    qx, qy = ct * d[:, 0] + st * d[:, 1], -st * d[:, 0] + ct * d[:, 1]
    t0 = np.zeros(len(s))
    t1 = np.full(len(s), np.inf)
    miss = np.zeros(len(s), dtype=bool)
    with np.errstate(divide="ignore", invalid="ignore"):
        for pk, qk, hk in ((px, qx, hx), (py, qy, hy)):
            flat = np.abs(qk) < 1e-15
            miss |= flat & (np.abs(pk) > hk)
            ta = np.where(flat, -np.inf, (-hk - pk) / np.where(flat, 1.0, qk))
            tb = np.where(flat, np.inf, (hk - pk) / np.where(flat, 1.0, qk))
            t0 = np.maximum(t0, np.minimum(ta, tb))
            t1 = np.minimum(t1, np.maximum(ta, tb))
    miss |= t0 > t1
    return np.where(miss, np.inf, t0)
