"""The numba kernels of the naive per-sensor path (:mod:`tests.naive`), one small kernel per step.

Their numpy twins are the building blocks of :func:`swarm2d.sensing.fused_ref.sense_worlds_ref` (or are
below); :data:`PAIRS` pairs them and ``tests/sensing/test_kernels.py`` binds every pair. Shapes: ``N``
robots, ``S`` sectors, ``K`` targets, ``W`` walls, ``G`` ground areas.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from swarm2d.sensing import fused_ref as R
from swarm2d.sensing.tables import TWO_PI, closest_on_segment, misalignment, on_ground, strength


# ---------------------------------------------------------------------------------------------------------
# the per-sensor kernels (numba; their numpy twins are swarm2d.sensing.fused_ref's or below)
# ---------------------------------------------------------------------------------------------------------
@nb.njit(cache=True)
def sector_candidates(poses, radius, targets, valid, height2, max_range, params, out_value, out_cand):
    """Eq. 3.3-3.5 sector strengths and candidate flags for all robots, sectors and targets.

    Args:
        poses: ``(N, 3)`` robot poses ``[x, y, theta]``.
        radius: robot body radius (IR devices sit on the perimeter).
        targets: ``(N, K, 2)`` target point seen by each robot (walls: the robot's closest point).
        valid: ``(N, K)`` bool, the target exists for that robot (not itself, not carried, right colour...).
        height2: ``(K,)`` squared height of the target above the sensor plane (lights), added to rho^2.
        max_range: ``(N, K)`` largest rho at which the target is sensed.
        params: ``(6,)`` :data:`SECTOR_PARAMS` vector.
        out_value: ``(N, S, K)`` float64, ``exp(-lambda_rho rho - lambda_phi phi^p)`` (0 if no candidate).
        out_cand: ``(N, S, K)`` bool candidate flags.
    """
    n = poses.shape[0]
    k_targets = targets.shape[1]
    n_sec = int(params[0])
    lam_rho = params[1]
    lam_phi = params[2]
    p_exp = params[3]
    half_ap = params[4]
    self_occ = params[5] > 0.5
    step = TWO_PI / n_sec
    for i in range(n):
        xi = poses[i, 0]
        yi = poses[i, 1]
        th = poses[i, 2]
        for k in range(k_targets):
            for j in range(n_sec):
                out_value[i, j, k] = 0.0
                out_cand[i, j, k] = False
            if not valid[i, k]:
                continue
            dx = targets[i, k, 0] - xi
            dy = targets[i, k, 1] - yi
            rho = math.sqrt(dx * dx + dy * dy + height2[k])
            if rho > max_range[i, k]:
                continue
            ang = math.atan2(dy, dx)
            for j in range(n_sec):
                tj = th + j * step
                phi = misalignment(tj, ang)
                if phi > half_ap:
                    continue
                ux = math.cos(tj)
                uy = math.sin(tj)
                if self_occ and (dx - radius * ux) * ux + (dy - radius * uy) * uy <= 0.0:
                    continue
                out_value[i, j, k] = strength(rho, phi, lam_rho, lam_phi, p_exp)
                out_cand[i, j, k] = True


@nb.njit(cache=True)
def wall_closest_points(poses, walls, out_points):
    """Closest point of each wall segment ``(W, 4)`` to each robot centre; ``out_points`` ``(N, W, 2)``."""
    for i in range(poses.shape[0]):
        px = poses[i, 0]
        py = poses[i, 1]
        for w in range(walls.shape[0]):
            out_points[i, w, 0], out_points[i, w, 1] = closest_on_segment(
                px, py, walls[w, 0], walls[w, 1], walls[w, 2], walls[w, 3])


@nb.njit(cache=True)
def distance_targets(poses, cubes, cube_free, walls, out_ends, out_valid):
    """Targets of the distance sensor: other robots | free cubes | walls' closest points.

    ``out_ends`` ``(N, N + M + W, 2)`` and ``out_valid`` ``(N, N + M + W)`` (a robot is not its own target;
    carried cubes are not targets).
    """
    n = poses.shape[0]
    m = cubes.shape[0]
    for i in range(n):
        for k in range(n):
            out_ends[i, k, 0] = poses[k, 0]
            out_ends[i, k, 1] = poses[k, 1]
            out_valid[i, k] = k != i
        for c in range(m):
            out_ends[i, n + c, 0] = cubes[c, 0]
            out_ends[i, n + c, 1] = cubes[c, 1]
            out_valid[i, n + c] = cube_free[c]
        px = poses[i, 0]
        py = poses[i, 1]
        for w in range(walls.shape[0]):
            out_ends[i, n + m + w, 0], out_ends[i, n + m + w, 1] = closest_on_segment(
                px, py, walls[w, 0], walls[w, 1], walls[w, 2], walls[w, 3])
            out_valid[i, n + m + w] = True


def distance_targets_ref(poses, cubes, cube_free, walls, out_ends, out_valid):
    """Numpy twin of :func:`distance_targets`."""
    n, m = poses.shape[0], cubes.shape[0]
    out_ends[:, :n] = poses[None, :, :2]
    out_ends[:, n:n + m] = cubes[None, :, :2]
    R.wall_closest_points_ref(poses, walls, out_ends[:, n + m:])
    out_valid[:, :n] = ~np.eye(n, dtype=bool)
    out_valid[:, n:n + m] = cube_free[None, :]
    out_valid[:, n + m:] = True


@nb.njit(cache=True)
def device_points(poses, radius, n_sectors, out_points):
    """IR device of each sector on the body perimeter, ``out_points`` ``(N, S, 2)`` (Eq. 3.1 headings)."""
    step = TWO_PI / n_sectors
    for i in range(poses.shape[0]):
        for j in range(n_sectors):
            tj = poses[i, 2] + j * step
            out_points[i, j, 0] = poses[i, 0] + radius * math.cos(tj)
            out_points[i, j, 1] = poses[i, 1] + radius * math.sin(tj)


@nb.njit(cache=True)
def gather_rays(need, devices, ends, offset, out_start, out_end, out_ignore):
    """Write one ray per ``need[i, j, k]`` (device ``(i, j)`` -> target ``ends[i, k]``) from ``offset``.

    Rays are written in ``(i, j, k)`` C order; ``out_ignore`` gets the sensing robot ``i`` (its own body is
    handled by the self-occlusion test, not by the backend). Returns the offset after the last ray.
    """
    r = offset
    for i in range(need.shape[0]):
        for j in range(need.shape[1]):
            for k in range(need.shape[2]):
                if need[i, j, k]:
                    out_start[r, 0] = devices[i, j, 0]
                    out_start[r, 1] = devices[i, j, 1]
                    out_end[r, 0] = ends[i, k, 0]
                    out_end[r, 1] = ends[i, k, 1]
                    out_ignore[r] = i
                    r += 1
    return r


def gather_rays_ref(need, devices, ends, offset, out_start, out_end, out_ignore):
    """Numpy twin of :func:`gather_rays`."""
    i, j, k = np.nonzero(need)
    r = offset + i.size
    out_start[offset:r] = devices[i, j]
    out_end[offset:r] = ends[i, k]
    out_ignore[offset:r] = i
    return r


@nb.njit(cache=True)
def scatter_visibility(need, hit_kind, hit_index, offset, codes, index, out_visible):
    """Inverse of :func:`gather_rays`: ``out_visible[i, j, k]`` for the rays written from ``offset``.

    Target ``k`` has code ``codes[k]`` (a ``BodyKind`` code, ``TARGET_LIGHT`` for a light) and backend
    index ``index[k]``. It is visible when its
    ray hits nothing, or first hits that very target (kind ``codes[k]`` with index ``index[k]``); a light
    (code 0) only when nothing is hit. Entries not in ``need`` are False. Returns the next offset.
    """
    r = offset
    for i in range(need.shape[0]):
        for j in range(need.shape[1]):
            for k in range(need.shape[2]):
                vis = False
                if need[i, j, k]:
                    kd = hit_kind[r]
                    vis = kd == 0 or (codes[k] > 0 and kd == codes[k] and hit_index[r] == index[k])
                    r += 1
                out_visible[i, j, k] = vis
    return r


def scatter_visibility_ref(need, hit_kind, hit_index, offset, codes, index, out_visible):
    """Numpy twin of :func:`scatter_visibility`."""
    i, j, k = np.nonzero(need)
    r = offset + i.size
    kd = hit_kind[offset:r]
    code = codes[k]
    vis = (kd == 0) | ((code > 0) & (kd == code) & (hit_index[offset:r] == index[k]))
    out_visible[...] = False
    out_visible[i, j, k] = vis
    return r


@nb.njit(cache=True)
def reduce_sum(value, visible, noise, clip, out):
    """Light sensor, Eq. 3.5: ``out[i, j] = sum_k visible * value + noise[i, j]``, clipped to [0, 1]."""
    for i in range(value.shape[0]):
        for j in range(value.shape[1]):
            s = 0.0
            for k in range(value.shape[2]):
                if visible[i, j, k]:
                    s += value[i, j, k]
            s += noise[i, j]
            if clip:
                s = min(max(s, 0.0), 1.0)
            out[i, j] = s


@nb.njit(cache=True)
def reduce_max(value, visible, noise, clip, out):
    """Distance sensor, Eq. 3.3: ``out[i, j] = max_k visible * value + noise[i, j]`` (0 with no target)."""
    for i in range(value.shape[0]):
        for j in range(value.shape[1]):
            m = 0.0
            for k in range(value.shape[2]):
                if visible[i, j, k] and value[i, j, k] > m:
                    m = value[i, j, k]
            m += noise[i, j]
            if clip:
                m = min(max(m, 0.0), 1.0)
            out[i, j] = m


@nb.njit(cache=True)
def reduce_any(visible, out):
    """Colour sensor: ``out[i, j] = 1.0`` if any target of sector ``j`` is visible, else 0.0."""
    for i in range(visible.shape[0]):
        for j in range(visible.shape[1]):
            hit = 0.0
            for k in range(visible.shape[2]):
                if visible[i, j, k]:
                    hit = 1.0
                    break
            out[i, j] = hit


@nb.njit(cache=True)
def ground_reading(poses, areas, match, out):
    """Ground sensor, Eq. 3.6: 1.0 if the robot centre is inside (``<=`` radius) a matching ground area.

    ``areas`` ``(G, 3)`` ``[x, y, radius]``; ``match`` ``(G,)`` bool colour selectivity ``c_gs``;
    ``out`` ``(N,)``.
    """
    areas3 = areas.reshape(1, areas.shape[0], 3)
    match2 = match.reshape(1, match.shape[0])
    for i in range(poses.shape[0]):
        out[i] = on_ground(0, poses[i, 0], poses[i, 1], areas3, match2, 0)


@nb.njit(cache=True)
def strongest_sender(value, visible, out_sender):
    """Per receiver sector the visible sender with the largest signal (first index on ties), -1 if none.

    ``value``/``visible`` ``(N, S, N)`` (receiver, sector, sender); ``out_sender`` ``(N, S)`` int64.
    """
    for i in range(value.shape[0]):
        for j in range(value.shape[1]):
            best = -1.0
            who = -1
            for k in range(value.shape[2]):
                if visible[i, j, k] and value[i, j, k] > best:
                    best = value[i, j, k]
                    who = k
            out_sender[i, j] = who


#: kernel name -> (numba kernel, numpy twin); tests/sensing/test_kernels.py binds every pair.
PAIRS = {
    "sector_candidates": (sector_candidates, R.sector_candidates_ref),
    "wall_closest_points": (wall_closest_points, R.wall_closest_points_ref),
    "device_points": (device_points, R.device_points_ref),
    "distance_targets": (distance_targets, distance_targets_ref),
    "gather_rays": (gather_rays, gather_rays_ref),
    "scatter_visibility": (scatter_visibility, scatter_visibility_ref),
    "reduce_sum": (reduce_sum, R.reduce_sum_ref),
    "reduce_max": (reduce_max, R.reduce_max_ref),
    "reduce_any": (reduce_any, R.reduce_any_ref),
    "ground_reading": (ground_reading, R.ground_reading_ref),
    "strongest_sender": (strongest_sender, R.strongest_sender_ref),
}
