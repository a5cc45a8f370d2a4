"""Numpy twin of the fused sensor pass (:func:`sense_worlds_ref`) and the numpy sector model it is built of.

The twin computes what :func:`swarm2d.sensing.fused.sense_worlds` computes, the obvious way: dense
``(N, S, K)`` candidate blocks per client (:func:`sector_candidates_ref`, Eq. 3.1-3.5), one ray per
occluded candidate cast by :func:`backends.rays.cast_rays_ref`, then one reduction per client
(:func:`reduce_sum_ref` Eq. 3.5, :func:`reduce_max_ref` Eq. 3.3, :func:`reduce_any_ref`,
:func:`strongest_sender_ref`) and the scalar readings (:func:`ground_reading_ref` Eq. 3.6). The numba
forms of these helpers are the per-sensor reference path of ``tests/naive.py``, which the tests bind to
them. Shapes as in :mod:`swarm2d.sensing.tables`.
"""

from __future__ import annotations

import numpy as np

from backends.rays import KIND_CUBE, KIND_NONE, KIND_ROBOT, boxes_of, cast_rays_ref, circles_of
from swarm2d.sensing.tables import (
    READ_GRASPED,
    READ_GROUND,
    READ_TASK,
    REDUCE_ANY,
    REDUCE_MAX,
    REDUCE_SENDER,
    REDUCE_SUM,
    SECTOR_CLIP,
    SECTOR_COLUMN,
    SECTOR_COUNT,
    SECTOR_FIRST_TARGET,
    SECTOR_NOISE,
    SECTOR_OCCLUDED,
    SECTOR_REDUCE,
    SECTOR_SCALE,
    SECTOR_SIGMA,
    SECTOR_TARGETS,
    SECTOR_VALUE_BASE,
    SENSE_CAST,
    SENSE_COLLECT,
    TARGET_HEIGHT2,
    TARGET_INDEX,
    TARGET_KIND,
    TARGET_LIGHT,
    TARGET_RANGE,
    TARGET_VALID,
    TWO_PI,
    RayArgs,
    SenseOutputs,
    SensorTables,
    WorldArrays,
    task_reading,
)


def sector_candidates_ref(poses, radius, targets, valid, height2, max_range, params, out_value, out_cand):
    """Eq. 3.3-3.5 sector strengths ``out_value`` and candidate flags ``out_cand`` ``(N, S, K)`` of all
    robots, sectors and targets (``targets`` ``(N, K, 2)``, ``valid`` ``(N, K)``, ``height2`` ``(K,)``,
    ``max_range`` ``(N, K)``, ``params`` the 6-vector of :meth:`SectorParams.vector`)."""
    n_sec = int(params[0])
    lam_rho, lam_phi, p_exp, half_ap = params[1], params[2], params[3], params[4]
    self_occ = params[5] > 0.5
    d = targets - poses[:, None, :2]                                      # (N, K, 2)
    rho = np.sqrt(d[..., 0] ** 2 + d[..., 1] ** 2 + height2[None, :])    # (N, K)
    ang = np.arctan2(d[..., 1], d[..., 0])
    tj = poses[:, 2, None] + np.arange(n_sec)[None, :] * (TWO_PI / n_sec)  # (N, S)
    diff = np.mod(np.abs(tj[:, :, None] - ang[:, None, :]), TWO_PI)
    phi = np.minimum(diff, TWO_PI - diff)                                  # (N, S, K)
    ok = (valid & (rho <= max_range))[:, None, :] & (phi <= half_ap)
    if self_occ:
        ux, uy = np.cos(tj)[:, :, None], np.sin(tj)[:, :, None]
        front = (d[:, None, :, 0] - radius * ux) * ux + (d[:, None, :, 1] - radius * uy) * uy
        ok &= front > 0.0
    value = np.exp(-lam_rho * rho[:, None, :] - lam_phi * phi ** p_exp)
    out_value[...] = np.where(ok, value, 0.0)
    out_cand[...] = ok


def wall_closest_points_ref(poses, walls, out_points):
    """Closest point of each wall segment ``(W, 4)`` to each robot centre; ``out_points`` ``(N, W, 2)``."""
    a = walls[None, :, 0:2]
    e = walls[None, :, 2:4] - a
    ll = np.sum(e * e, axis=-1)
    p = poses[:, None, :2]
    u = np.where(ll > 0, np.sum((p - a) * e, axis=-1) / np.where(ll > 0, ll, 1.0), 0.0)
    u = np.clip(u, 0.0, 1.0)
    out_points[...] = a + u[..., None] * e


def device_points_ref(poses, radius, n_sectors, out_points):
    """IR device of each sector on the body perimeter, ``out_points`` ``(N, S, 2)`` (Eq. 3.1 headings)."""
    tj = poses[:, 2, None] + np.arange(n_sectors)[None, :] * (TWO_PI / n_sectors)
    out_points[..., 0] = poses[:, 0, None] + radius * np.cos(tj)
    out_points[..., 1] = poses[:, 1, None] + radius * np.sin(tj)


def reduce_sum_ref(value, visible, noise, clip, out):
    """Light sensor, Eq. 3.5: ``out[i, j] = sum_k visible * value + noise[i, j]``, clipped to [0, 1]."""
    s = np.sum(np.where(visible, value, 0.0), axis=2) + noise
    out[...] = np.clip(s, 0.0, 1.0) if clip else s


def reduce_max_ref(value, visible, noise, clip, out):
    """Distance sensor, Eq. 3.3: ``out[i, j] = max_k visible * value + noise[i, j]`` (0 with no target)."""
    if value.shape[2] == 0:
        m = np.zeros(value.shape[:2])
    else:
        m = np.max(np.where(visible, value, 0.0), axis=2)
    m = m + noise
    out[...] = np.clip(m, 0.0, 1.0) if clip else m


def reduce_any_ref(visible, out):
    """Colour sensor: ``out[i, j] = 1.0`` if any target of sector ``j`` is visible, else 0.0."""
    out[...] = np.any(visible, axis=2).astype(np.float64)


def ground_reading_ref(poses, areas, match, out):
    """Ground sensor, Eq. 3.6: 1.0 if the robot centre is inside (``<=`` radius) a ground area ``(G, 3)``
    with ``match`` ``(G,)``; ``out`` ``(N,)``."""
    d2 = np.sum((poses[:, None, :2] - areas[None, :, :2]) ** 2, axis=-1)
    inside = (d2 <= areas[None, :, 2] ** 2) & match[None, :]
    out[...] = np.any(inside, axis=1).astype(np.float64)


def strongest_sender_ref(value, visible, out_sender):
    """Per receiver sector the visible sender with the largest signal (first index on ties), -1 if none;
    ``value``/``visible`` ``(N, S, N)``, ``out_sender`` ``(N, S)``."""
    v = np.where(visible, value, -1.0)
    if v.shape[2] == 0:
        out_sender[...] = -1
        return
    who = np.argmax(v, axis=2)
    out_sender[...] = np.where(np.any(visible, axis=2), who, -1)


def _client_targets_ref(c, tables, poses, cubes, cube_free, lights, walls):
    """Client ``c``'s ``(N, K, 2)`` end points, valid mask, squared heights and ranges."""
    rows, tr, tg = tables.sector_rows, tables.target_rows, tables.target_geometry
    n = poses.shape[0]
    t0, kk = rows[c, SECTOR_FIRST_TARGET], rows[c, SECTOR_TARGETS]
    code, idx = tr[t0:t0 + kk, TARGET_KIND], tr[t0:t0 + kk, TARGET_INDEX]
    static = tr[t0:t0 + kk, TARGET_VALID] != 0
    ends = np.zeros((n, kk, 2))
    wall_pts = np.zeros((n, len(walls), 2))
    if len(walls):
        wall_closest_points_ref(poses, walls, wall_pts)
    for k in range(kk):
        if code[k] == KIND_ROBOT:
            ends[:, k] = poses[idx[k], :2]
        elif code[k] == KIND_CUBE:
            ends[:, k] = cubes[idx[k], :2]
        elif code[k] == TARGET_LIGHT:
            ends[:, k] = lights[idx[k], :2]
        else:
            ends[:, k] = wall_pts[:, idx[k]]
    valid = np.repeat(static[None, :], n, axis=0)
    robot = code == KIND_ROBOT
    valid[:, robot] &= idx[robot][None, :] != np.arange(n)[:, None]
    cube = code == KIND_CUBE
    if np.any(cube):
        valid[:, cube] &= cube_free[idx[cube]][None, :]
    rng_ = np.repeat(tg[t0:t0 + kk, TARGET_RANGE][None, :], n, axis=0)
    return ends, valid, tg[t0:t0 + kk, TARGET_HEIGHT2].copy(), rng_


def _candidates_ref(poses, cubes, cube_free, lights, walls, tables, out_value, out_cand, out_rid, out_start,
                    out_end, out_ignore):
    """Every client's candidates as dense ``(N, S, K)`` blocks (client ``c``'s at flat index
    ``VALUE_BASE + (i * S + j) * K + k`` of ``out_value``, ``out_cand``, ``out_rid`` (its ray, -1 for
    none)) and one ray per occluded candidate in ``(c, i, k, j)`` order (:func:`sector_candidates_ref` and
    friends); returns the number of rays."""
    rows = tables.sector_rows
    n = poses.shape[0]
    radius = tables.radius
    r = 0
    for c in range(rows.shape[0]):
        s, kk, base = rows[c, SECTOR_COUNT], rows[c, SECTOR_TARGETS], rows[c, SECTOR_VALUE_BASE]
        ends, valid, h2, rng_ = _client_targets_ref(c, tables, poses, cubes, cube_free, lights, walls)
        value = np.zeros((n, s, kk))
        cand = np.zeros((n, s, kk), dtype=bool)
        sector_candidates_ref(poses, radius, ends, valid, h2, rng_, tables.sector_consts[c, :6], value, cand)
        size = n * s * kk
        out_value[base:base + size] = value.ravel()
        out_cand[base:base + size] = cand.ravel()
        rid = np.full((n, s, kk), -1, dtype=np.int64)
        if rows[c, SECTOR_OCCLUDED]:
            dev = np.zeros((n, s, 2))
            device_points_ref(poses, radius, s, dev)
            i, k, j = np.nonzero(cand.transpose(0, 2, 1))       # (c, i, k, j) ray order
            m = i.size
            out_start[r:r + m] = dev[i, j]
            out_end[r:r + m] = ends[i, k]
            out_ignore[r:r + m] = i
            rid[i, j, k] = np.arange(r, r + m)
            r += m
        out_rid[base:base + size] = rid.ravel()
    return r


def _readings_ref(value, cand, rid, hit_kind, hit_index, noise, tables, poses, carried, ground, held,
                  task_value, obs, out_sender):
    """Every reading of one world from :func:`_candidates_ref`'s blocks and the rays' first hits (per
    client: the visibility rule and the ``reduce_*_ref``; ``task_value`` the task sensor's); returns the
    flat visibility of every candidate."""
    rows, consts, tr = tables.sector_rows, tables.sector_consts, tables.target_rows
    n = poses.shape[0]
    visible = np.zeros(cand.size, dtype=bool)
    for c in range(rows.shape[0]):
        s, t0, kk = rows[c, SECTOR_COUNT], rows[c, SECTOR_FIRST_TARGET], rows[c, SECTOR_TARGETS]
        base = rows[c, SECTOR_VALUE_BASE]
        size = n * s * kk
        val = value[base:base + size].reshape(n, s, kk)
        cnd = cand[base:base + size].reshape(n, s, kk)
        r = rid[base:base + size].reshape(n, s, kk)
        code = tr[t0:t0 + kk, TARGET_KIND][None, None, :]
        idx = tr[t0:t0 + kk, TARGET_INDEX][None, None, :]
        rr = np.maximum(r, 0)
        kd = hit_kind[rr] if hit_kind.size else np.zeros(r.shape, np.int8)
        hi = hit_index[rr] if hit_index.size else np.zeros(r.shape, np.int64)
        ok = (kd == KIND_NONE) | ((code != TARGET_LIGHT) & (kd == code) & (hi == idx))
        vis = cnd & ((r < 0) | ok)
        visible[base:base + size] = vis.ravel()
        red = rows[c, SECTOR_REDUCE]
        if red == REDUCE_SENDER:
            sender = np.zeros((n, s), dtype=np.int64)
            strongest_sender_ref(val, vis, sender)
            out_sender[...] = np.where(sender >= 0, tr[t0:t0 + kk, TARGET_INDEX][np.maximum(sender, 0)], -1)
            continue
        col = rows[c, SECTOR_COLUMN]
        out = np.zeros((n, s))
        if red == REDUCE_ANY:
            reduce_any_ref(vis, out)
        else:
            noff = rows[c, SECTOR_NOISE]
            nz = np.zeros((n, s))
            if noff >= 0:
                nz = (noise[noff:noff + n * s].reshape(n, s) * consts[c, SECTOR_SIGMA]
                      * consts[c, SECTOR_SCALE])
            fn = reduce_sum_ref if red == REDUCE_SUM else reduce_max_ref
            fn(val, vis, nz, bool(rows[c, SECTOR_CLIP]), out)
        obs[:, col:col + s] = out
    for q, (reading, col, width, noff, clip) in enumerate(tables.scalar_rows):
        if reading == READ_GROUND:
            out = np.zeros(n)
            ground_reading_ref(poses, ground, tables.ground_match[q], out)
            obs[:, col] = out
        elif reading == READ_GRASPED:
            obs[:, col] = (carried >= 0).astype(np.float64)
        elif reading == READ_TASK:
            obs[:, col] = task_value
        else:  # READ_HELD
            v = held.reshape(n, -1).copy()
            if noff >= 0:
                v += noise[noff:noff + n * width].reshape(n, width) * tables.scalar_sigma[q]
            if clip:
                v = np.clip(v, 0.0, 1.0)
            obs[:, col:col + width] = v
    if len(tables.perturbed_cells):
        values = np.where(tables.perturbed_to_task, task_value, tables.perturbed_values)
        obs[tables.perturbed_cells[:, 0], tables.perturbed_cells[:, 1]] = values
    return visible


def _cast_count_ref(value, cand, visible, rows, n):
    """Rays ``SENSE_CAST`` casts in one world: per occluded sector every candidate of a sum, else the
    candidates in reading order (strongest first, ties by target; ``any``: target order) down to the first
    visible one."""
    total = 0
    for c in range(rows.shape[0]):
        if not rows[c, SECTOR_OCCLUDED]:
            continue
        s, kk, base, red = (rows[c, SECTOR_COUNT], rows[c, SECTOR_TARGETS], rows[c, SECTOR_VALUE_BASE],
                            rows[c, SECTOR_REDUCE])
        size = n * s * kk
        val = value[base:base + size].reshape(n * s, kk)
        cnd = cand[base:base + size].reshape(n * s, kk)
        vis = visible[base:base + size].reshape(n * s, kk)
        for row in range(n * s):
            ks = np.flatnonzero(cnd[row])
            if red in (REDUCE_MAX, REDUCE_SENDER):
                ks = ks[np.lexsort((ks, -val[row, ks]))]
            first = np.flatnonzero(vis[row, ks])
            total += first[0] + 1 if red != REDUCE_SUM and first.size else ks.size
    return total


def sense_worlds_ref(mode, world, tables, rays, noise, out):
    """Numpy twin of :func:`swarm2d.sensing.fused.sense_worlds` (same arguments): per world, every
    candidate and its ray (:func:`_candidates_ref`), all rays cast by :func:`backends.rays.cast_rays_ref`
    on the footprints (``SENSE_CAST``) or the given hits (``SENSE_LOOKUP``), then every reading
    (:func:`_readings_ref`). The four groups may be the NamedTuples or plain tuples of their fields."""
    world, tables, rays, out = WorldArrays(*world), SensorTables(*tables), RayArgs(*rays), SenseOutputs(*out)
    rows = tables.sector_rows
    poses = world.poses
    n = poses.shape[1]
    sizes = n * rows[:, SECTOR_COUNT] * rows[:, SECTOR_TARGETS]
    size = int(sizes.sum())
    n_max = int(np.sum(sizes * (rows[:, SECTOR_OCCLUDED] != 0)))
    for b in range(poses.shape[0]):
        value, cand = np.zeros(size), np.zeros(size, dtype=bool)
        rid = np.full(size, -1, dtype=np.int64)
        start, end, ignore = np.zeros((n_max, 2)), np.zeros((n_max, 2)), np.zeros(n_max, dtype=np.int64)
        r = _candidates_ref(poses[b], world.cubes[b], world.cube_free[b], world.lights[b], world.walls,
                            tables, value, cand, rid, start, end, ignore)
        out.rays_cast[b] = r
        if mode == SENSE_COLLECT:
            rays.start[:r], rays.end[:r], rays.ignore[:r] = start[:r], end[:r], ignore[:r]
            continue
        if mode == SENSE_CAST:
            _f, kind, index = cast_rays_ref(start[:r], end[:r], circles_of(poses[b], rays.robot_radius),
                                            boxes_of(world.cubes[b], rays.cube_half_side), world.cube_free[b],
                                            rays.wall_capsules, ignore[:r])
        else:
            kind, index = rays.hit_kind, rays.hit_index
        vis = _readings_ref(value, cand, rid, kind, index, noise[b], tables, poses[b], world.carried[b],
                            world.ground[b], world.held[b], task_reading(world.task[b], tables.num_tasks),
                            out.obs[b], out.sender[b])
        if mode == SENSE_CAST:
            out.rays_cast[b] = _cast_count_ref(value, cand, vis, rows, n)


__all__ = ["sense_worlds_ref", "sector_candidates_ref", "wall_closest_points_ref", "device_points_ref",
           "reduce_sum_ref", "reduce_max_ref", "reduce_any_ref", "ground_reading_ref", "strongest_sender_ref"]
