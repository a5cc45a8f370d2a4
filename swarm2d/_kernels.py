"""Per-tick sensor and IR-medium kernels (numba) with their plain-numpy twins (``*_ref``).

Private: numeric arguments only, outputs written into preallocated arrays, no allocation in the loops,
``cache=True``. Each kernel ``f`` has a twin ``f_ref`` with the same signature written in numpy, and
``tests/world/test_kernels.py`` binds every pair (also under ``NUMBA_DISABLE_JIT=1``).

Shapes: ``N`` robots, ``S`` sectors, ``K`` targets (robots, cubes, walls, lights or senders), ``M`` message
length, ``W`` walls, ``G`` ground areas. Angles in radians, lengths in config units.

Sector model (thesis Eq. 3.1, 3.3-3.5). Sector ``j`` of robot ``i`` points at ``theta_i + j 2 pi / S``
(Eq. 3.1, ``j`` counted from 0). For a target at ``x_k``::

    rho_ik    = sqrt(|x_k - x_i|^2 + h_k^2)                       (h_k: light height, 0 otherwise)
    phi_ijk   = min(|theta_ij - angle(x_k - x_i)|, 2 pi - |...|)  (Eq. 3.4)
    value_ijk = exp(-lambda_rho rho_ik - lambda_phi phi_ijk ** p)  (Eq. 3.3 / 3.5, p = 2 thesis, 1 original)

A target is a *candidate* of sector ``j`` when it is valid, within range, within the half-aperture and
(with self-occlusion on) in front of the sector's IR device, i.e. ``(x_k - d_ij) . u_ij > 0`` with the
device ``d_ij = x_i + radius u_ij`` on the body perimeter and ``u_ij`` the sector's unit vector: a ray from
the device to a target behind that plane would pass through the robot's own body.

``SECTOR_PARAMS`` layout of the ``params`` vector of :func:`sector_candidates`:
``[n_sectors, lambda_rho, lambda_phi, phi_exponent, half_aperture, self_occlusion (0/1)]``.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from backends._rays import _SQRT2 as SQRT2
from backends._rays import (
    KIND_CUBE,
    KIND_ROBOT,
    KIND_WALL,
    _misses_box,
    _ray_bounds,
    _ray_box,
    _ray_capsule,
    _ray_circle,
    boxes_of,
    cast_rays_ref,
    circles_of,
)

TWO_PI = 2.0 * math.pi

#: Target codes of the ray table (the first three equal ``backends.base.BodyKind``). A light is a point:
#: it is visible when the ray reaches it without hitting anything.
TARGET_LIGHT = 0
TARGET_WALL = 1
TARGET_ROBOT = 2
TARGET_CUBE = 3


# ---------------------------------------------------------------------------------------------------------
# geometry
# ---------------------------------------------------------------------------------------------------------
@nb.njit(cache=True)
def task_reading(task, num_tasks):
    """The task sensor's value: ``task / (num_tasks - 1)``, 0 without a task or with a single one."""
    return max(task, 0) / max(num_tasks - 1, 1)


@nb.njit(cache=True, inline="always")
def _misalignment(tj, ang):
    """Eq. 3.4: ``phi = min(|tj - ang| mod 2 pi, 2 pi - ...)``; the modulo without ``fmod`` for
    ``|tj - ang| < 4 pi`` (exact: Sterbenz)."""
    d = abs(tj - ang)
    if d >= TWO_PI:
        d = d - TWO_PI if d < 2.0 * TWO_PI else d % TWO_PI
    return min(d, TWO_PI - d)


@nb.njit(cache=True, inline="always")
def _strength(rho, phi, lam_rho, lam_phi, p_exp):
    """Eq. 3.3 / 3.5: ``exp(-lambda_rho rho - lambda_phi phi ** p)`` (``p`` 2 thesis, 1 original)."""
    if p_exp == 2.0:
        mis = phi * phi
    elif p_exp == 1.0:
        mis = phi
    else:
        mis = phi ** p_exp
    return math.exp(-lam_rho * rho - lam_phi * mis)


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
                phi = _misalignment(tj, ang)
                if phi > half_ap:
                    continue
                ux = math.cos(tj)
                uy = math.sin(tj)
                if self_occ and (dx - radius * ux) * ux + (dy - radius * uy) * uy <= 0.0:
                    continue
                out_value[i, j, k] = _strength(rho, phi, lam_rho, lam_phi, p_exp)
                out_cand[i, j, k] = True


def sector_candidates_ref(poses, radius, targets, valid, height2, max_range, params, out_value, out_cand):
    """Numpy twin of :func:`sector_candidates`."""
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


@nb.njit(cache=True, inline="always")
def _closest_on_segment(px, py, ax, ay, bx, by):
    """Closest point to ``(px, py)`` on the segment ``(ax, ay) - (bx, by)`` (scalars only: an inlined
    helper with array arguments costs atomic reference counts per call)."""
    ex = bx - ax
    ey = by - ay
    ll = ex * ex + ey * ey
    u = 0.0
    if ll > 0.0:
        u = ((px - ax) * ex + (py - ay) * ey) / ll
        u = min(max(u, 0.0), 1.0)
    return ax + u * ex, ay + u * ey


@nb.njit(cache=True)
def wall_closest_points(poses, walls, out_points):
    """Closest point of each wall segment ``(W, 4)`` to each robot centre; ``out_points`` ``(N, W, 2)``."""
    for i in range(poses.shape[0]):
        px = poses[i, 0]
        py = poses[i, 1]
        for w in range(walls.shape[0]):
            out_points[i, w, 0], out_points[i, w, 1] = _closest_on_segment(
                px, py, walls[w, 0], walls[w, 1], walls[w, 2], walls[w, 3])


def wall_closest_points_ref(poses, walls, out_points):
    """Numpy twin of :func:`wall_closest_points`."""
    a = walls[None, :, 0:2]
    e = walls[None, :, 2:4] - a
    ll = np.sum(e * e, axis=-1)
    p = poses[:, None, :2]
    u = np.where(ll > 0, np.sum((p - a) * e, axis=-1) / np.where(ll > 0, ll, 1.0), 0.0)
    u = np.clip(u, 0.0, 1.0)
    out_points[...] = a + u[..., None] * e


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
            out_ends[i, n + m + w, 0], out_ends[i, n + m + w, 1] = _closest_on_segment(
                px, py, walls[w, 0], walls[w, 1], walls[w, 2], walls[w, 3])
            out_valid[i, n + m + w] = True


def distance_targets_ref(poses, cubes, cube_free, walls, out_ends, out_valid):
    """Numpy twin of :func:`distance_targets`."""
    n, m = poses.shape[0], cubes.shape[0]
    out_ends[:, :n] = poses[None, :, :2]
    out_ends[:, n:n + m] = cubes[None, :, :2]
    wall_closest_points_ref(poses, walls, out_ends[:, n + m:])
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


def device_points_ref(poses, radius, n_sectors, out_points):
    """Numpy twin of :func:`device_points`."""
    tj = poses[:, 2, None] + np.arange(n_sectors)[None, :] * (TWO_PI / n_sectors)
    out_points[..., 0] = poses[:, 0, None] + radius * np.cos(tj)
    out_points[..., 1] = poses[:, 1, None] + radius * np.sin(tj)


# ---------------------------------------------------------------------------------------------------------
# ray table: gather the needed rays, scatter the hits back
# ---------------------------------------------------------------------------------------------------------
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

    Target ``k`` has code ``codes[k]`` (``TARGET_*``) and backend index ``index[k]``. It is visible when its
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


# ---------------------------------------------------------------------------------------------------------
# reductions (one per sensor type)
# ---------------------------------------------------------------------------------------------------------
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


def reduce_sum_ref(value, visible, noise, clip, out):
    """Numpy twin of :func:`reduce_sum`."""
    s = np.sum(np.where(visible, value, 0.0), axis=2) + noise
    out[...] = np.clip(s, 0.0, 1.0) if clip else s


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


def reduce_max_ref(value, visible, noise, clip, out):
    """Numpy twin of :func:`reduce_max`."""
    if value.shape[2] == 0:
        m = np.zeros(value.shape[:2])
    else:
        m = np.max(np.where(visible, value, 0.0), axis=2)
    m = m + noise
    out[...] = np.clip(m, 0.0, 1.0) if clip else m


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


def reduce_any_ref(visible, out):
    """Numpy twin of :func:`reduce_any`."""
    out[...] = np.any(visible, axis=2).astype(np.float64)


@nb.njit(cache=True, inline="always")
def _on_ground(w, px, py, areas, match):
    """Eq. 3.6: 1.0 if ``(px, py)`` lies inside an area of a sensed colour of world ``w`` (``areas``
    ``(B, G, 3)``), else 0.0."""
    for g in range(areas.shape[1]):
        if not match[g]:
            continue
        dx = px - areas[w, g, 0]
        dy = py - areas[w, g, 1]
        if dx * dx + dy * dy <= areas[w, g, 2] * areas[w, g, 2]:
            return 1.0
    return 0.0


@nb.njit(cache=True)
def ground_reading(poses, areas, match, out):
    """Ground sensor, Eq. 3.6: 1.0 if the robot centre is inside (``<=`` radius) a matching ground area.

    ``areas`` ``(G, 3)`` ``[x, y, radius]``; ``match`` ``(G,)`` bool colour selectivity ``c_gs``;
    ``out`` ``(N,)``.
    """
    areas3 = areas.reshape(1, areas.shape[0], 3)
    for i in range(poses.shape[0]):
        out[i] = _on_ground(0, poses[i, 0], poses[i, 1], areas3, match)


def ground_reading_ref(poses, areas, match, out):
    """Numpy twin of :func:`ground_reading`."""
    d2 = np.sum((poses[:, None, :2] - areas[None, :, :2]) ** 2, axis=-1)
    inside = (d2 <= areas[None, :, 2] ** 2) & match[None, :]
    out[...] = np.any(inside, axis=1).astype(np.float64)


# ---------------------------------------------------------------------------------------------------------
# IR medium
# ---------------------------------------------------------------------------------------------------------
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


def strongest_sender_ref(value, visible, out_sender):
    """Numpy twin of :func:`strongest_sender`."""
    v = np.where(visible, value, -1.0)
    if v.shape[2] == 0:
        out_sender[...] = -1
        return
    who = np.argmax(v, axis=2)
    out_sender[...] = np.where(np.any(visible, axis=2), who, -1)


@nb.njit(cache=True)
def pick_random_sector(sender, u, out_selected):
    """Random selection scheme: a uniform choice among the sectors that have a sender.

    ``u`` ``(N,)`` uniforms in [0, 1); a receiver with no sender at all picks any sector (which then reads
    zeros). ``out_selected`` ``(N,)`` int64.
    """
    n_sec = sender.shape[1]
    for i in range(sender.shape[0]):
        c = 0
        for j in range(n_sec):
            if sender[i, j] >= 0:
                c += 1
        if c == 0:
            out_selected[i] = min(int(u[i] * n_sec), n_sec - 1)
            continue
        pick = min(int(u[i] * c), c - 1)
        for j in range(n_sec):
            if sender[i, j] >= 0:
                if pick == 0:
                    out_selected[i] = j
                    break
                pick -= 1


def pick_random_sector_ref(sender, u, out_selected):
    """Numpy twin of :func:`pick_random_sector`."""
    n_sec = sender.shape[1]
    for i in range(sender.shape[0]):
        have = np.flatnonzero(sender[i] >= 0)
        if have.size == 0:
            out_selected[i] = min(int(u[i] * n_sec), n_sec - 1)
        else:
            out_selected[i] = have[min(int(u[i] * have.size), have.size - 1)]


@nb.njit(cache=True)
def hold_update(sender, messages, selected, held):
    """Sample-and-hold: sector ``selected[i]`` of receiver ``i`` takes its sender's message (zeros if none).

    ``sender`` ``(N, S)``; ``messages`` ``(N, M)``; ``selected`` ``(N,)``; ``held`` ``(N, S, M)`` updated in
    place (the other sectors keep their last value).
    """
    for i in range(held.shape[0]):
        j = selected[i]
        s = sender[i, j]
        for m in range(held.shape[2]):
            held[i, j, m] = messages[s, m] if s >= 0 else 0.0


def hold_update_ref(sender, messages, selected, held):
    """Numpy twin of :func:`hold_update`."""
    rows = np.arange(held.shape[0])
    s = sender[rows, selected]
    held[rows, selected] = np.where((s >= 0)[:, None], messages[np.maximum(s, 0)], 0.0)


@nb.njit(cache=True, inline="always")
def _symbol_logit(messages, i, q, levels, step, norm, temperature):
    """``(1 - |m_i - g_q| / sqrt(M)) / temperature`` for grid symbol ``q`` (component 0 = lowest digit)."""
    code = q
    d2 = 0.0
    for c in range(messages.shape[1]):
        diff = messages[i, c] - (code % levels) * step
        code //= levels
        d2 += diff * diff
    return (1.0 - math.sqrt(d2) / norm) / temperature


@nb.njit(cache=True)
def quantize_messages(messages, levels, temperature, u, out):
    """Original transmitter quantization: sample one of ``levels ** M`` grid symbols per robot.

    Symbol ``q`` (components on ``linspace(0, 1, levels)``) has probability
    ``softmax((1 - |m - q| / sqrt(M)) / temperature)``; drawn by inverting the CDF at ``u[i]``.
    ``messages``/``out`` ``(N, M)``; ``u`` ``(N,)`` uniforms in [0, 1).
    """
    n, m_len = messages.shape
    n_sym = levels ** m_len
    step = 1.0 / (levels - 1)
    norm = math.sqrt(m_len)
    for i in range(n):
        # pass 1: the max logit, for a stable softmax; pass 2: the normaliser; pass 3: invert the CDF
        best = -math.inf
        for q in range(n_sym):
            best = max(best, _symbol_logit(messages, i, q, levels, step, norm, temperature))
        total = 0.0
        for q in range(n_sym):
            total += math.exp(_symbol_logit(messages, i, q, levels, step, norm, temperature) - best)
        target = u[i] * total
        acc = 0.0
        chosen = n_sym - 1
        for q in range(n_sym):
            acc += math.exp(_symbol_logit(messages, i, q, levels, step, norm, temperature) - best)
            if acc > target:
                chosen = q
                break
        code = chosen
        for c in range(m_len):
            out[i, c] = (code % levels) * step
            code //= levels


def quantize_messages_ref(messages, levels, temperature, u, out):
    """Numpy twin of :func:`quantize_messages`."""
    n, m_len = messages.shape
    codes = np.arange(levels ** m_len)
    digits = (codes[:, None] // levels ** np.arange(m_len)[None, :]) % levels   # (Q, M), component c first
    grid = digits / (levels - 1)
    dist = np.sqrt(np.sum((messages[:, None, :] - grid[None]) ** 2, axis=-1))     # (N, Q)
    logits = (1.0 - dist / np.sqrt(m_len)) / temperature
    w = np.exp(logits - logits.max(axis=1, keepdims=True))
    cdf = np.cumsum(w, axis=1)
    target = u * cdf[:, -1]
    chosen = np.minimum(np.sum(cdf <= target[:, None], axis=1), codes.size - 1)
    out[...] = grid[chosen]


# ---------------------------------------------------------------------------------------------------------
# the fused sensor pass: every sector client (sensors + IR medium) of B worlds in one kernel
# ---------------------------------------------------------------------------------------------------------
#: Columns of the fused pass's client tables (one row per sector client: a light, distance or colour
#: sensor of the layout, or the IR medium). ``ci`` (C, 9) int64 and ``cf`` (C, 8) float64:
CI_S, CI_T0, CI_K, CI_VBASE, CI_REDUCE, CI_OCCL, CI_COL, CI_NOISE, CI_CLIP = range(9)
CF_PARAMS, CF_SIGMA, CF_SCALE = 0, 6, 7   # cf[:, 0:6] is the SECTOR_PARAMS vector
#: ``ci[:, CI_REDUCE]`` codes: light (sum, Eq. 3.5), distance (max, Eq. 3.3), colour (any), IR medium.
REDUCE_SUM, REDUCE_MAX, REDUCE_ANY, REDUCE_SENDER = 0, 1, 2, 3
#: Target table ``ti`` (K, 3) int64 ``[code (TARGET_*), index, static valid]`` and ``tf`` (K, 2) float64
#: ``[height^2, range]``; client ``c`` owns rows ``ci[c, CI_T0] .. + ci[c, CI_K]``.
#: Scalar sensors ``si`` (7,) int64 ``[ground col, grasped col, task col, IR col, IR width, IR noise
#: offset, IR clip]`` (-1: absent) and ``sf`` (1,) float64 ``[IR sigma]``.
SI_GROUND, SI_GRASPED, SI_TASK, SI_IR, SI_IR_W, SI_IR_NOISE, SI_IR_CLIP = range(7)
SF_IR_SIGMA = 0
#: :func:`sense_worlds` modes: rays cast inside the kernel against the footprints (``CAST``), or around a
#: backend's own ``cast_rays``: first every candidate's ray written out (``COLLECT``), then the readings
#: from the hits of those rays (``LOOKUP``).
SENSE_CAST, SENSE_COLLECT, SENSE_LOOKUP = 0, 1, 2


@nb.njit(cache=True)
def sense_worlds(mode, poses, cubes, cube_free, lights, walls, radius, ci, cf, ti, tf, ray_radius,
                 ray_half_side, ray_segments, ray_start, ray_end, ray_ignore, hit_kind, hit_index, noise,
                 carried, ground, ground_match, held, si, sf, task, num_tasks, pert_i, pert_f, obs,
                 out_sender, out_rays):
    """The whole sensor pass of ``B`` worlds: every observation column and the IR medium's links.

    Per world, client (``ci`` row) and robot ``i``:

    1. candidates: every target ``k`` of the client that is valid (robots: not ``i``; cubes: not carried),
       within range, within the half-aperture of sector ``j`` and in front of its IR device (Eq. 3.1-3.5,
       module docstring), with its strength ``exp(-lambda_rho rho - lambda_phi phi^p)``;
    2. the sector's reading from its visible candidates: the sum (lights, Eq. 3.5, then clipped), the
       maximum (distance, Eq. 3.3), 1 if any (colour), or the strongest sender's index (IR medium,
       section 3.4); then ``noise[b, off + i * S + j] * sigma * scale`` and the clip;
    3. the scalar sensors of ``si``/``sf`` (ground Eq. 3.6, object grasped, task
       ``task_reading(task[b], num_tasks)``, the IR hold buffer ``held`` plus ``sf[SF_IR_SIGMA]`` noise)
       and the perturbations ``obs[b, pert_i[p, 0], pert_i[p, 1]] = pert_f[p]``.

    Visibility (occluded clients): the ray from the sector's IR device ``x_i + radius u_ij`` to the
    target point (robots, cubes and lights: their centre; walls: the closest point) shows the target
    when its first hit is the target itself or nothing at all (the rule of every backend's
    ``cast_rays``: first hit by smallest fraction, ties by kind wall < robot < cube, then index; the
    robot's own body is ignored).

    Modes:

    * ``SENSE_CAST``: the rays are cast here against the footprints (robots: circles of ``ray_radius``
      at ``poses``; cubes not carried: squares of half side ``ray_half_side``; walls: the capsules
      ``ray_segments`` ``(W, 5)``), and only the rays a reading needs: a sum needs every candidate, a
      maximum or the strongest sender the candidates in decreasing strength down to the first visible
      one, ``any`` the candidates in target order down to the first visible one. ``out_rays[b]``: the
      rays cast in world ``b``.
    * ``SENSE_COLLECT`` (``B = 1``): every occluded candidate's ray into ``ray_start``, ``ray_end``
      ``(R, 2)``, ``ray_ignore`` ``(R,)`` in ``(client, i, k, j)`` order; no reading. ``out_rays[0]``: R.
    * ``SENSE_LOOKUP`` (``B = 1``): the readings with the first hits ``hit_kind`` ``(R,)`` int8,
      ``hit_index`` ``(R,)`` of the rays ``SENSE_COLLECT`` wrote for the same state.

    Shapes: ``poses`` ``(B, N, 3)``, ``cubes`` ``(B, M, 3)``, ``cube_free`` ``(B, M)``, ``lights``
    ``(B, L, 2)``, ``walls`` ``(W, 4)``, ``noise`` ``(B, Z)`` (each world's standard normals of the tick,
    layout order), ``carried`` ``(B, N)``, ``ground`` ``(B, G, 3)``, ``held`` ``(B, N, S, M)``, ``task``
    ``(B,)``, ``obs`` ``(B, N, I)``, ``out_sender`` ``(B, N, S)``, ``out_rays`` ``(B,)``.

    Everything is written out in this one function: a helper taking array arguments (or a per-world
    view) costs atomic reference counts per call, more than the arithmetic it would hold.
    """
    n = poses.shape[1]
    n_cubes = cubes.shape[1]
    s_max = 1
    k_max = 1
    for c in range(ci.shape[0]):
        s_max = max(s_max, ci[c, CI_S])
        k_max = max(k_max, ci[c, CI_K])
    trig = np.empty((n, s_max, 3))              # [theta_ij, cos, sin] of the current client's sectors
    val = np.empty((s_max, k_max))              # robot i's candidates per sector: strength,
    slot_k = np.empty((s_max, k_max), dtype=np.int64)   # target, and ray (COLLECT/LOOKUP)
    slot_r = np.empty((s_max, k_max), dtype=np.int64)
    cnt = np.empty(s_max, dtype=np.int64)
    ends = np.empty((k_max, 2))                 # robot i's target points
    box_cos = np.empty(n_cubes)
    box_sin = np.empty(n_cubes)
    # angle(x_k - x_i) of robot and cube targets, shared by the clients of a world (the distance sensor
    # and the colour sensor see the same cubes, the distance sensor and the IR medium the same robots)
    ang_of = np.empty((n, n + n_cubes))
    ang_world = np.full((n, n + n_cubes), -1, dtype=np.int64)  # the world the angle is of
    inf = math.inf
    seg = ray_segments  # short names of the footprints for the ray tests below
    n_walls = seg.shape[0]
    rad = ray_radius
    half = ray_half_side
    reach = half * SQRT2  # a cube's circumradius
    for w in range(poses.shape[0]):
        r = 0
        boxes_ready = False
        trig_s = -1
        for c in range(ci.shape[0]):
            n_sec = ci[c, CI_S]
            t0 = ci[c, CI_T0]
            kk = ci[c, CI_K]
            red = ci[c, CI_REDUCE]
            occl = ci[c, CI_OCCL] != 0
            col = ci[c, CI_COL]
            noff = ci[c, CI_NOISE]
            clip = ci[c, CI_CLIP] != 0
            lam_rho = cf[c, 1]
            lam_phi = cf[c, 2]
            p_exp = cf[c, 3]
            half_ap = cf[c, 4]
            self_occ = cf[c, 5] > 0.5
            sigma = cf[c, CF_SIGMA]
            scale = cf[c, CF_SCALE]
            ranked = red == REDUCE_MAX or red == REDUCE_SENDER
            if n_sec != trig_s:
                step = TWO_PI / n_sec
                for i in range(n):
                    th = poses[w, i, 2]
                    for j in range(n_sec):
                        tj = th + j * step
                        trig[i, j, 0] = tj
                        trig[i, j, 1] = math.cos(tj)
                        trig[i, j, 2] = math.sin(tj)
                trig_s = n_sec
            for i in range(n):
                xi = poses[w, i, 0]
                yi = poses[w, i, 1]
                # 1. candidates of robot i
                for j in range(n_sec):
                    cnt[j] = 0
                for k in range(kk):
                    code = ti[t0 + k, 0]
                    idx = ti[t0 + k, 1]
                    if ti[t0 + k, 2] == 0:
                        continue
                    if code == TARGET_ROBOT and idx == i:
                        continue
                    if code == TARGET_CUBE and not cube_free[w, idx]:
                        continue
                    if code == TARGET_ROBOT:
                        ex = poses[w, idx, 0]
                        ey = poses[w, idx, 1]
                    elif code == TARGET_CUBE:
                        ex = cubes[w, idx, 0]
                        ey = cubes[w, idx, 1]
                    elif code == TARGET_LIGHT:
                        ex = lights[w, idx, 0]
                        ey = lights[w, idx, 1]
                    else:
                        ex, ey = _closest_on_segment(xi, yi, walls[idx, 0], walls[idx, 1], walls[idx, 2],
                                                     walls[idx, 3])
                    dx = ex - xi
                    dy = ey - yi
                    rho = math.sqrt(dx * dx + dy * dy + tf[t0 + k, 0])
                    if rho > tf[t0 + k, 1]:
                        continue
                    ends[k, 0] = ex
                    ends[k, 1] = ey
                    if code == TARGET_ROBOT or code == TARGET_CUBE:
                        slot = idx if code == TARGET_ROBOT else n + idx
                        if ang_world[i, slot] != w:
                            ang_of[i, slot] = math.atan2(dy, dx)
                            ang_world[i, slot] = w
                        ang = ang_of[i, slot]
                    else:
                        ang = math.atan2(dy, dx)
                    for j in range(n_sec):
                        phi = _misalignment(trig[i, j, 0], ang)
                        if phi > half_ap:
                            continue
                        ux = trig[i, j, 1]
                        uy = trig[i, j, 2]
                        if self_occ and (dx - radius * ux) * ux + (dy - radius * uy) * uy <= 0.0:
                            continue
                        q = cnt[j]
                        val[j, q] = 1.0 if red == REDUCE_ANY else _strength(rho, phi, lam_rho, lam_phi, p_exp)
                        slot_k[j, q] = k
                        if occl and mode != SENSE_CAST:
                            if mode == SENSE_COLLECT:
                                ray_start[r, 0] = xi + radius * ux
                                ray_start[r, 1] = yi + radius * uy
                                ray_end[r, 0] = ex
                                ray_end[r, 1] = ey
                                ray_ignore[r] = i
                            slot_r[j, q] = r
                            r += 1
                        cnt[j] = q + 1
                if mode == SENSE_COLLECT:
                    continue
                # 2. the readings of robot i's sectors
                for j in range(n_sec):
                    acc = 0.0
                    who = -1
                    left = cnt[j]
                    for pos in range(left):
                        if ranked:  # the strongest untried candidate (ties: lowest target) into slot pos
                            q = pos
                            for s in range(pos + 1, left):
                                if val[j, s] > val[j, q] or (val[j, s] == val[j, q]
                                                             and slot_k[j, s] < slot_k[j, q]):
                                    q = s
                            if q != pos:
                                v_, k_, r_ = val[j, q], slot_k[j, q], slot_r[j, q]
                                val[j, q] = val[j, pos]
                                slot_k[j, q] = slot_k[j, pos]
                                slot_r[j, q] = slot_r[j, pos]
                                val[j, pos] = v_
                                slot_k[j, pos] = k_
                                slot_r[j, pos] = r_
                        k = slot_k[j, pos]
                        code = ti[t0 + k, 0]
                        idx = ti[t0 + k, 1]
                        visible = True
                        if occl and mode == SENSE_LOOKUP:
                            rr = slot_r[j, pos]
                            kd = hit_kind[rr]
                            visible = kd == 0 or (code > 0 and kd == code and hit_index[rr] == idx)
                        elif occl:  # SENSE_CAST: this one ray
                            r += 1
                            sx = xi + radius * trig[i, j, 1]
                            sy = yi + radius * trig[i, j, 2]
                            dx = ends[k, 0] - sx
                            dy = ends[k, 1] - sy
                            # The bodies in the order of the first-hit rule (walls, robots, cubes). Once
                            # one's box meets the ray's: the target's own hit ``tt`` (inf: a light, or
                            # missed) and the ray's box cut there. A body of kind K, index q occludes when
                            # it hits at t < tt, or at t == tt with (K, q) < (code, idx).
                            lox, hix, loy, hiy = _ray_bounds(sx, sy, dx, dy)
                            tt = -1.0  # not computed yet
                            for o in range(n_walls + n + n_cubes):
                                if o < n_walls:
                                    kd = KIND_WALL
                                    q = o
                                    x0 = seg[q, 0]
                                    y0 = seg[q, 1]
                                    x1 = seg[q, 2]
                                    y1 = seg[q, 3]
                                    grow = seg[q, 4]
                                elif o < n_walls + n:
                                    kd = KIND_ROBOT
                                    q = o - n_walls
                                    if q == i:
                                        continue
                                    x0 = x1 = poses[w, q, 0]
                                    y0 = y1 = poses[w, q, 1]
                                    grow = rad
                                else:
                                    kd = KIND_CUBE
                                    q = o - n_walls - n
                                    if not cube_free[w, q]:
                                        continue
                                    x0 = x1 = cubes[w, q, 0]
                                    y0 = y1 = cubes[w, q, 1]
                                    grow = reach
                                if (kd == code and q == idx) or _misses_box(x0, y0, x1, y1, grow, lox, hix,
                                                                            loy, hiy):
                                    continue
                                if tt < 0.0:
                                    if not boxes_ready:
                                        for b in range(n_cubes):
                                            box_cos[b] = math.cos(cubes[w, b, 2])
                                            box_sin[b] = math.sin(cubes[w, b, 2])
                                        boxes_ready = True
                                    tt = inf
                                    if code == TARGET_WALL:
                                        tt = _ray_capsule(sx, sy, dx, dy, seg[idx, 0], seg[idx, 1],
                                                          seg[idx, 2], seg[idx, 3], seg[idx, 4])
                                    elif code == TARGET_ROBOT:
                                        tt = _ray_circle(sx, sy, dx, dy, poses[w, idx, 0], poses[w, idx, 1],
                                                         rad)
                                    elif code == TARGET_CUBE:
                                        tt = _ray_box(sx, sy, dx, dy, cubes[w, idx, 0], cubes[w, idx, 1],
                                                      box_cos[idx], box_sin[idx], half)
                                    tb = min(tt, 1.0)
                                    lox, hix, loy, hiy = _ray_bounds(sx, sy, tb * dx, tb * dy)
                                    if _misses_box(x0, y0, x1, y1, grow, lox, hix, loy, hiy):
                                        continue
                                if kd == KIND_WALL:
                                    t = _ray_capsule(sx, sy, dx, dy, x0, y0, x1, y1, grow)
                                elif kd == KIND_ROBOT:
                                    t = _ray_circle(sx, sy, dx, dy, x0, y0, rad)
                                else:
                                    t = _ray_box(sx, sy, dx, dy, x0, y0, box_cos[q], box_sin[q], half)
                                if t < tt or (t == tt and t < inf
                                              and (kd < code or (kd == code and q < idx))):
                                    visible = False
                                    break
                        if not visible:
                            continue
                        if red == REDUCE_SUM:
                            acc += val[j, pos]
                        elif red == REDUCE_MAX:
                            acc = val[j, pos]
                            break
                        elif red == REDUCE_ANY:
                            acc = 1.0
                            break
                        else:
                            who = idx
                            break
                    if red == REDUCE_SENDER:
                        out_sender[w, i, j] = who
                        continue
                    if noff >= 0:
                        acc += noise[w, noff + i * n_sec + j] * sigma * scale
                    if clip and red != REDUCE_ANY:
                        acc = min(max(acc, 0.0), 1.0)
                    obs[w, i, col + j] = acc
        out_rays[w] = r
        if mode == SENSE_COLLECT:
            continue
        # 3. scalar sensors and perturbations
        if si[SI_GROUND] >= 0:
            for i in range(n):
                obs[w, i, si[SI_GROUND]] = _on_ground(w, poses[w, i, 0], poses[w, i, 1], ground, ground_match)
        if si[SI_GRASPED] >= 0:
            for i in range(n):
                obs[w, i, si[SI_GRASPED]] = 1.0 if carried[w, i] >= 0 else 0.0
        if si[SI_TASK] >= 0:
            tv = task_reading(task[w], num_tasks)
            for i in range(n):
                obs[w, i, si[SI_TASK]] = tv
        if si[SI_IR] >= 0:
            col = si[SI_IR]
            width = si[SI_IR_W]
            noff = si[SI_IR_NOISE]
            m_len = held.shape[3]
            for i in range(n):
                for q in range(width):
                    v = held[w, i, q // m_len, q % m_len]
                    if noff >= 0:
                        v += noise[w, noff + i * width + q] * sf[SF_IR_SIGMA]
                    if si[SI_IR_CLIP] != 0:
                        v = min(max(v, 0.0), 1.0)
                    obs[w, i, col + q] = v
        for p in range(pert_i.shape[0]):
            obs[w, pert_i[p, 0], pert_i[p, 1]] = pert_f[p]


def _client_targets_ref(c, ci, ti, tf, poses, cubes, cube_free, lights, walls):
    """Numpy helper of the twins: client ``c``'s ``(N, K, 2)`` end points, valid mask and ranges."""
    n = poses.shape[0]
    t0, kk = ci[c, CI_T0], ci[c, CI_K]
    code, idx, static = ti[t0:t0 + kk, 0], ti[t0:t0 + kk, 1], ti[t0:t0 + kk, 2] != 0
    ends = np.zeros((n, kk, 2))
    wall_pts = np.zeros((n, len(walls), 2))
    if len(walls):
        wall_closest_points_ref(poses, walls, wall_pts)
    for k in range(kk):
        if code[k] == TARGET_ROBOT:
            ends[:, k] = poses[idx[k], :2]
        elif code[k] == TARGET_CUBE:
            ends[:, k] = cubes[idx[k], :2]
        elif code[k] == TARGET_LIGHT:
            ends[:, k] = lights[idx[k], :2]
        else:
            ends[:, k] = wall_pts[:, idx[k]]
    valid = np.repeat(static[None, :], n, axis=0)
    robot = code == TARGET_ROBOT
    valid[:, robot] &= idx[robot][None, :] != np.arange(n)[:, None]
    cube = code == TARGET_CUBE
    if np.any(cube):
        valid[:, cube] &= cube_free[idx[cube]][None, :]
    rng_ = np.repeat(tf[t0:t0 + kk, 1][None, :], n, axis=0)
    return ends, valid, tf[t0:t0 + kk, 0].copy(), rng_


def _candidates_ref(poses, cubes, cube_free, lights, walls, radius, ci, cf, ti, tf,
                         out_value, out_cand, out_rid, out_start, out_end, out_ignore):
    """Every client's candidates as dense ``(N, S, K)`` blocks (client ``c``'s at flat index
    ``ci[c, CI_VBASE] + (i * S + j) * K + k`` of ``out_value``, ``out_cand``, ``out_rid`` (its ray, -1 for
    none)) and one ray per occluded candidate in ``(c, i, k, j)`` order (:func:`sector_candidates_ref` and
    friends); returns the number of rays."""
    n = poses.shape[0]
    r = 0
    for c in range(ci.shape[0]):
        s, kk, base = ci[c, CI_S], ci[c, CI_K], ci[c, CI_VBASE]
        ends, valid, h2, rng_ = _client_targets_ref(c, ci, ti, tf, poses, cubes, cube_free, lights, walls)
        value = np.zeros((n, s, kk))
        cand = np.zeros((n, s, kk), dtype=bool)
        sector_candidates_ref(poses, radius, ends, valid, h2, rng_, cf[c, :6], value, cand)
        size = n * s * kk
        out_value[base:base + size] = value.ravel()
        out_cand[base:base + size] = cand.ravel()
        rid = np.full((n, s, kk), -1, dtype=np.int64)
        if ci[c, CI_OCCL]:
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


def _readings_ref(value, cand, rid, hit_kind, hit_index, noise, ci, cf, ti, poses, carried, ground,
                  ground_match, held, si, sf, task_value, pert_i, pert_f, obs, out_sender):
    """Every reading of one world from :func:`_candidates_ref`'s blocks and the rays' first hits (per
    client: the visibility rule and the ``reduce_*_ref``; ``task_value`` the task sensor's); returns the
    flat visibility of every candidate."""
    n = poses.shape[0]
    visible = np.zeros(cand.size, dtype=bool)
    for c in range(ci.shape[0]):
        s, t0, kk, base = ci[c, CI_S], ci[c, CI_T0], ci[c, CI_K], ci[c, CI_VBASE]
        size = n * s * kk
        val = value[base:base + size].reshape(n, s, kk)
        cnd = cand[base:base + size].reshape(n, s, kk)
        r = rid[base:base + size].reshape(n, s, kk)
        code = ti[t0:t0 + kk, 0][None, None, :]
        idx = ti[t0:t0 + kk, 1][None, None, :]
        rr = np.maximum(r, 0)
        kd = hit_kind[rr] if hit_kind.size else np.zeros(r.shape, np.int8)
        hi = hit_index[rr] if hit_index.size else np.zeros(r.shape, np.int64)
        ok = (kd == 0) | ((code > 0) & (kd == code) & (hi == idx))
        vis = cnd & ((r < 0) | ok)
        visible[base:base + size] = vis.ravel()
        red = ci[c, CI_REDUCE]
        if red == REDUCE_SENDER:
            sender = np.zeros((n, s), dtype=np.int64)
            strongest_sender_ref(val, vis, sender)
            out_sender[...] = np.where(sender >= 0, ti[t0:t0 + kk, 1][np.maximum(sender, 0)], -1)
            continue
        col = ci[c, CI_COL]
        out = np.zeros((n, s))
        if red == REDUCE_ANY:
            reduce_any_ref(vis, out)
        else:
            noff = ci[c, CI_NOISE]
            nz = np.zeros((n, s))
            if noff >= 0:
                nz = noise[noff:noff + n * s].reshape(n, s) * cf[c, CF_SIGMA] * cf[c, CF_SCALE]
            fn = reduce_sum_ref if red == REDUCE_SUM else reduce_max_ref
            fn(val, vis, nz, bool(ci[c, CI_CLIP]), out)
        obs[:, col:col + s] = out
    if si[SI_GROUND] >= 0:
        out = np.zeros(n)
        ground_reading_ref(poses, ground, ground_match, out)
        obs[:, si[SI_GROUND]] = out
    if si[SI_GRASPED] >= 0:
        obs[:, si[SI_GRASPED]] = (carried >= 0).astype(np.float64)
    if si[SI_TASK] >= 0:
        obs[:, si[SI_TASK]] = task_value
    if si[SI_IR] >= 0:
        col, width, noff = si[SI_IR], si[SI_IR_W], si[SI_IR_NOISE]
        v = held.reshape(n, -1).copy()
        if noff >= 0:
            v += noise[noff:noff + n * width].reshape(n, width) * sf[SF_IR_SIGMA]
        if si[SI_IR_CLIP]:
            v = np.clip(v, 0.0, 1.0)
        obs[:, col:col + width] = v
    if len(pert_i):
        obs[pert_i[:, 0], pert_i[:, 1]] = pert_f
    return visible

def _cast_count_ref(value, cand, visible, ci, n):
    """Rays :data:`SENSE_CAST` casts in one world: per occluded sector every candidate of a sum, else the
    candidates in reading order (strongest first, ties by target; ``any``: target order) down to the first
    visible one."""
    total = 0
    for c in range(ci.shape[0]):
        if not ci[c, CI_OCCL]:
            continue
        s, kk, base, red = ci[c, CI_S], ci[c, CI_K], ci[c, CI_VBASE], ci[c, CI_REDUCE]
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


def sense_worlds_ref(mode, poses, cubes, cube_free, lights, walls, radius, ci, cf, ti, tf, ray_radius,
                     ray_half_side, ray_segments, ray_start, ray_end, ray_ignore, hit_kind, hit_index, noise,
                     carried, ground, ground_match, held, si, sf, task, num_tasks, pert_i, pert_f, obs,
                     out_sender, out_rays):
    """Numpy twin of :func:`sense_worlds`: per world, every candidate and its ray (:func:`_candidates_ref`),
    all rays cast by :func:`backends._rays.cast_rays_ref` on the footprints (``SENSE_CAST``) or the given
    hits (``SENSE_LOOKUP``), then every reading (:func:`_readings_ref`)."""
    n = poses.shape[1]
    sizes = n * ci[:, CI_S] * ci[:, CI_K]
    size = int(sizes.sum())
    n_max = int(np.sum(sizes * (ci[:, CI_OCCL] != 0)))
    for b in range(poses.shape[0]):
        value, cand = np.zeros(size), np.zeros(size, dtype=bool)
        rid = np.full(size, -1, dtype=np.int64)
        start, end, ignore = np.zeros((n_max, 2)), np.zeros((n_max, 2)), np.zeros(n_max, dtype=np.int64)
        r = _candidates_ref(poses[b], cubes[b], cube_free[b], lights[b], walls, radius, ci, cf, ti, tf,
                            value, cand, rid, start, end, ignore)
        out_rays[b] = r
        if mode == SENSE_COLLECT:
            ray_start[:r], ray_end[:r], ray_ignore[:r] = start[:r], end[:r], ignore[:r]
            continue
        if mode == SENSE_CAST:
            _f, kind, index = cast_rays_ref(start[:r], end[:r], circles_of(poses[b], ray_radius),
                                            boxes_of(cubes[b], ray_half_side), cube_free[b], ray_segments,
                                            ignore[:r])
        else:
            kind, index = hit_kind, hit_index
        vis = _readings_ref(value, cand, rid, kind, index, noise[b], ci, cf, ti, poses[b], carried[b],
                            ground[b], ground_match, held[b], si, sf, task_reading(task[b], num_tasks),
                            pert_i, pert_f, obs[b], out_sender[b])
        if mode == SENSE_CAST:
            out_rays[b] = _cast_count_ref(value, cand, vis, ci, n)


# ---------------------------------------------------------------------------------------------------------
# batched worlds: B worlds of one configuration in one call (swarm2d.batch)
# ---------------------------------------------------------------------------------------------------------




@nb.njit(cache=True)
def deliver_batch(sender, messages, u, cycle, held, selected):
    """Step 5 of ``B`` worlds: each receiver's sector (cyclic ``cycle % S`` when ``cycle >= 0``, else
    :func:`pick_random_sector` with the uniforms ``u`` ``(B, N)``), then :func:`hold_update`.

    ``sender`` ``(B, N, S)``; ``messages`` ``(B, N, M)``; ``held`` ``(B, N, S, M)``; ``selected``
    ``(B, N)`` int64 (written).
    """
    for b in range(sender.shape[0]):
        if cycle >= 0:
            selected[b, :] = cycle % sender.shape[2]
        else:
            pick_random_sector(sender[b], u[b], selected[b])
        hold_update(sender[b], messages[b], selected[b], held[b])


def deliver_batch_ref(sender, messages, u, cycle, held, selected):
    """Numpy twin of :func:`deliver_batch`."""
    for b in range(sender.shape[0]):
        if cycle >= 0:
            selected[b, :] = cycle % sender.shape[2]
        else:
            pick_random_sector_ref(sender[b], u[b], selected[b])
        hold_update_ref(sender[b], messages[b], selected[b], held[b])


# ---------------------------------------------------------------------------------------------------------
# actuators and scripted objects
# ---------------------------------------------------------------------------------------------------------
#: :func:`grasp_prepare` results: nothing can happen this tick / the full grasp-and-drop pass must run.
GRASP_IDLE, GRASP_FULL = 0, 1
_REACH_PAD = 1e-9  # the quick reach test is padded so it never skips a grasp the full pass would make


@nb.njit(cache=True)
def grasp_prepare(act, carried, cooldown, cycles, reach, poses, cubes, out_blocked):
    """Step (1) of :class:`swarm2d.actuators.GraspActuator` and a quick test whether (2)-(3) can act.

    ``out_blocked[i] = cooldown[i] > 0`` (before this tick's count-down); the cooldown then counts down by
    one (``cycles``) or on blocked grasp attempts (``act == 1`` with nothing carried). Returns
    :data:`GRASP_FULL` if a carrying robot drops (``act == 2``) or a robot that may grasp (``act == 1``,
    carrying nothing, not blocked) has a cube not carried by anyone within ``reach`` (padded), else
    :data:`GRASP_IDLE` (then the full pass would change nothing).
    """
    n = act.shape[0]
    m = cubes.shape[0]
    full = GRASP_IDLE
    for i in range(n):
        b = cooldown[i] > 0
        out_blocked[i] = b
        if cycles:
            cooldown[i] = max(cooldown[i] - 1, 0)
        elif b and act[i] == 1 and carried[i] < 0:
            cooldown[i] -= 1
    lim = reach + _REACH_PAD
    lim2 = lim * lim
    for i in range(n):
        if act[i] == 2 and carried[i] >= 0:
            return GRASP_FULL
        if act[i] == 1 and carried[i] < 0 and not out_blocked[i]:
            for c in range(m):
                held = False
                for k in range(n):
                    if carried[k] == c:
                        held = True
                if held:
                    continue
                dx = cubes[c, 0] - poses[i, 0]
                dy = cubes[c, 1] - poses[i, 1]
                if dx * dx + dy * dy <= lim2:
                    full = GRASP_FULL
    return full


def grasp_prepare_ref(act, carried, cooldown, cycles, reach, poses, cubes, out_blocked):
    """Numpy twin of :func:`grasp_prepare`."""
    blocked = cooldown > 0
    out_blocked[...] = blocked
    if cycles:
        np.maximum(cooldown - 1, 0, out=cooldown)
    else:
        cooldown[blocked & (act == 1) & (carried < 0)] -= 1
    if np.any((act == 2) & (carried >= 0)):
        return GRASP_FULL
    want = (act == 1) & (carried < 0) & ~blocked
    if not np.any(want) or len(cubes) == 0:
        return GRASP_IDLE
    free = np.ones(len(cubes), dtype=bool)
    free[carried[carried >= 0]] = False
    d2 = (cubes[None, :, 0] - poses[want, None, 0]) ** 2 + (cubes[None, :, 1] - poses[want, None, 1]) ** 2
    lim = reach + _REACH_PAD
    return GRASP_FULL if np.any((d2 <= lim * lim) & free[None, :]) else GRASP_IDLE


@nb.njit(cache=True)
def orbit_advance(angle, r, params, t, out):
    """:meth:`swarm2d.scheduler.LightOrbitController.advance` (Eq. 4.1-4.2) writing into ``out`` ``(n, 2)``.

    ``params`` ``[direction * angular_step, target_radius, radius_rate, radius_step, linear (0/1), cx, cy]``.
    """
    if t > 0:
        for q in range(angle.shape[0]):
            angle[q] += params[0]
            if params[4] == 0.0:
                r[q] += (params[1] - r[q]) * params[2]
            else:
                r[q] = min(r[q] + params[3], max(params[1], 0.0))
    for q in range(angle.shape[0]):
        out[q, 0] = params[5] + r[q] * math.cos(angle[q])
        out[q, 1] = params[6] + r[q] * math.sin(angle[q])


def orbit_advance_ref(angle, r, params, t, out):
    """Numpy twin of :func:`orbit_advance`."""
    if t > 0:
        angle += params[0]
        if params[4] == 0.0:
            r += (params[1] - r) * params[2]
        else:
            r[...] = np.minimum(r + params[3], max(params[1], 0.0))
    out[:, 0] = params[5] + r * np.cos(angle)
    out[:, 1] = params[6] + r * np.sin(angle)


@nb.njit(cache=True)
def store_xy(t, poses, cubes, lights, robot_xy, cube_xy, light_xy):
    """Row ``t`` of an episode's position arrays: ``robot_xy[t] = poses[:, :2]``, ``cube_xy[t] =
    cubes[:, :2]``, ``light_xy[t] = lights`` (what :class:`swarm2d.episode.EpisodeRunner` keeps per tick)."""
    for i in range(poses.shape[0]):
        robot_xy[t, i, 0] = poses[i, 0]
        robot_xy[t, i, 1] = poses[i, 1]
    for c in range(cubes.shape[0]):
        cube_xy[t, c, 0] = cubes[c, 0]
        cube_xy[t, c, 1] = cubes[c, 1]
    for q in range(lights.shape[0]):
        light_xy[t, q, 0] = lights[q, 0]
        light_xy[t, q, 1] = lights[q, 1]


def store_xy_ref(t, poses, cubes, lights, robot_xy, cube_xy, light_xy):
    """Numpy twin of :func:`store_xy`."""
    robot_xy[t] = poses[:, :2]
    cube_xy[t] = cubes[:, :2]
    light_xy[t] = lights



@nb.njit(cache=True)
def grasp_prepare_batch(act, carried, cooldown, cycles, reach, poses, cubes, out_blocked, out_flags):
    """:func:`grasp_prepare` of ``B`` worlds (``(B, N)`` / ``(B, N, 3)`` / ``(B, M, 3)`` arrays); world
    ``b``'s result goes to ``out_flags[b]``. Returns the number of worlds that need the full pass."""
    full = 0
    for b in range(act.shape[0]):
        out_flags[b] = grasp_prepare(act[b], carried[b], cooldown[b], cycles, reach, poses[b], cubes[b],
                                     out_blocked[b])
        full += out_flags[b]
    return full


def grasp_prepare_batch_ref(act, carried, cooldown, cycles, reach, poses, cubes, out_blocked, out_flags):
    """Numpy twin of :func:`grasp_prepare_batch`."""
    for b in range(act.shape[0]):
        out_flags[b] = grasp_prepare_ref(act[b], carried[b], cooldown[b], cycles, reach, poses[b], cubes[b],
                                         out_blocked[b])
    return int(np.sum(out_flags))


@nb.njit(cache=True)
def store_xy_batch(t, poses, cubes, lights, robot_xy, cube_xy, light_xy):
    """:func:`store_xy` of ``B`` worlds: ``robot_xy`` ``(B, T, N, 2)``, ``cube_xy`` ``(B, T, M, 2)``,
    ``light_xy`` ``(B, T, L, 2)`` from ``poses`` ``(B, N, 3)``, ``cubes`` ``(B, M, 3)``, ``lights``
    ``(B, L, 2)``."""
    for b in range(poses.shape[0]):
        store_xy(t, poses[b], cubes[b], lights[b], robot_xy[b], cube_xy[b], light_xy[b])


def store_xy_batch_ref(t, poses, cubes, lights, robot_xy, cube_xy, light_xy):
    """Numpy twin of :func:`store_xy_batch`."""
    robot_xy[:, t] = poses[:, :, :2]
    cube_xy[:, t] = cubes[:, :, :2]
    light_xy[:, t] = lights


@nb.njit(cache=True)
def cube_free_batch(carried, out_free):
    """``out_free[b, c]``: cube ``c`` of world ``b`` is carried by no robot (``carried`` ``(B, N)``)."""
    for b in range(carried.shape[0]):
        out_free[b, :] = True
        for i in range(carried.shape[1]):
            if carried[b, i] >= 0:
                out_free[b, carried[b, i]] = False


def cube_free_batch_ref(carried, out_free):
    """Numpy twin of :func:`cube_free_batch`."""
    out_free[...] = True
    b, i = np.nonzero(carried >= 0)
    out_free[b, carried[b, i]] = False

# ---------------------------------------------------------------------------------------------------------
# the rest of the tick as kernels on ``(B, ...)`` arrays: both the per-tick batch (swarm2d.batch) and the
# compiled episode (swarm2d.compiled) call these, so both compute the same numbers
# ---------------------------------------------------------------------------------------------------------
#: layout of the scheduler vector ``sched`` of :func:`scripted_batch`:
#: ``[num_slots, total_timesteps, slot_mode (0 equal, 1 original), enabled (0/1)]``.
SCHED_SLOTS, SCHED_TOTAL, SCHED_MODE, SCHED_ON = 0, 1, 2, 3


@nb.njit(cache=True)
def slot_of(t, sched):
    """:meth:`swarm2d.scheduler.TaskScheduler.slot` of tick ``t`` (``sched`` as :func:`scripted_batch`)."""
    if sched[SCHED_MODE] == 0:
        s = (t * sched[SCHED_SLOTS]) // sched[SCHED_TOTAL]
    else:
        s = t // (sched[SCHED_TOTAL] // sched[SCHED_SLOTS] + 1)
    return min(max(s, 0), sched[SCHED_SLOTS] - 1)


def slot_of_ref(t, sched):
    """Numpy twin of :func:`slot_of`."""
    n, total = int(sched[SCHED_SLOTS]), int(sched[SCHED_TOTAL])
    s = (t * n) // total if sched[SCHED_MODE] == 0 else t // (total // n + 1)
    return int(np.clip(s, 0, n - 1))


@nb.njit(cache=True)
def scripted_batch(t, orbit_of, oparams, angle, r, lights, sched, orders, task):
    """Step 1 of the tick in ``B`` worlds: light orbits (Eq. 4.1-4.2) and the task of tick ``t``.

    Light ``q`` driven by orbit group ``g = orbit_of[q]`` (-1: a fixed light, untouched) advances as
    :func:`orbit_advance` with ``oparams[g]`` ``(G, 7)`` on ``angle`` / ``r`` ``(B, L)`` and writes
    ``lights`` ``(B, L, 2)``; with the scheduler on, ``task[b] = orders[b, slot_of(t)]``.
    """
    for b in range(angle.shape[0]):
        for q in range(orbit_of.shape[0]):
            g = orbit_of[q]
            if g < 0:
                continue
            if t > 0:
                angle[b, q] += oparams[g, 0]
                if oparams[g, 4] == 0.0:
                    r[b, q] += (oparams[g, 1] - r[b, q]) * oparams[g, 2]
                else:
                    r[b, q] = min(r[b, q] + oparams[g, 3], max(oparams[g, 1], 0.0))
            lights[b, q, 0] = oparams[g, 5] + r[b, q] * math.cos(angle[b, q])
            lights[b, q, 1] = oparams[g, 6] + r[b, q] * math.sin(angle[b, q])
    if sched[SCHED_ON]:
        s = slot_of(t, sched)
        for b in range(task.shape[0]):
            task[b] = orders[b, s]


def scripted_batch_ref(t, orbit_of, oparams, angle, r, lights, sched, orders, task):
    """Numpy twin of :func:`scripted_batch` (group by group through :func:`orbit_advance_ref`)."""
    for g in range(oparams.shape[0]):
        q = np.flatnonzero(orbit_of == g)
        if q.size == 0:
            continue
        a, rr = angle[:, q].reshape(-1), r[:, q].reshape(-1)
        out = np.zeros((a.size, 2))
        orbit_advance_ref(a, rr, oparams[g], t, out)
        angle[:, q] = a.reshape(angle.shape[0], -1)
        r[:, q] = rr.reshape(angle.shape[0], -1)
        lights[:, q] = out.reshape(angle.shape[0], -1, 2)
    if sched[SCHED_ON]:
        task[:] = orders[:, slot_of_ref(t, sched)]


@nb.njit(cache=True)
def wheel_commands(a, max_velocity, cols, out):
    """Wheel speeds ``out`` ``(R, 2)`` rad/s from actions ``a`` ``(R, k)``: ``omega_max clip(a, -1, 1)``
    in column ``cols[j]`` for action column ``j``, 0 in a column no action drives (thesis 3.3.1). A NaN
    action is a wheel at rest (docs/world.md, "NaN commands"): a NaN network cannot make a pose NaN."""
    for i in range(a.shape[0]):
        out[i, 0] = 0.0
        out[i, 1] = 0.0
        for j in range(cols.shape[0]):
            v = a[i, j]
            out[i, cols[j]] = 0.0 if v != v else max_velocity * min(max(v, -1.0), 1.0)


def wheel_commands_ref(a, max_velocity, cols, out):
    """Numpy twin of :func:`wheel_commands`."""
    out[...] = 0.0
    out[:, cols] = np.where(np.isnan(a), 0.0, max_velocity * np.clip(a, -1.0, 1.0))


@nb.njit(cache=True)
def tx_commands(a, quantize, levels, temperature, u, scratch, out):
    """Messages ``out`` ``(R, M)`` from actions ``a`` ``(R, M)``: clipped to [0, 1] (thesis 3.4), then with
    ``quantize`` one grid symbol per row drawn with the uniforms ``u`` ``(R,)`` (:func:`quantize_messages`;
    ``scratch`` ``(R, M)`` holds the clipped messages)."""
    dst = scratch if quantize else out
    for i in range(a.shape[0]):
        for c in range(a.shape[1]):
            dst[i, c] = min(max(a[i, c], 0.0), 1.0)
    if quantize:
        quantize_messages(scratch, levels, temperature, u, out)


def tx_commands_ref(a, quantize, levels, temperature, u, scratch, out):
    """Numpy twin of :func:`tx_commands`."""
    if quantize:
        scratch[...] = np.clip(a, 0.0, 1.0)
        quantize_messages_ref(scratch, levels, temperature, u, out)
    else:
        out[...] = np.clip(a, 0.0, 1.0)


@nb.njit(cache=True)
def grasp_drops(act, poses, carried, drop_distance, cooldown_value, cooldown, dropped, drop_poses):
    """Step (2) of :class:`swarm2d.actuators.GraspActuator`: every robot with ``act == 2`` that carries a
    cube drops it ``drop_distance`` ahead, ``drop_poses[i] = [x + d cos th, y + d sin th, th]``;
    ``dropped[i]`` gets the cube, ``carried[i]`` -1, ``cooldown[i]`` ``cooldown_value``. Returns the
    number of drops (the caller releases them on its backend)."""
    k = 0
    for i in range(act.shape[0]):
        if act[i] == 2 and carried[i] >= 0:
            x = poses[i, 0]
            y = poses[i, 1]
            th = poses[i, 2]
            drop_poses[i, 0] = x + drop_distance * math.cos(th)
            drop_poses[i, 1] = y + drop_distance * math.sin(th)
            drop_poses[i, 2] = th
            dropped[i] = carried[i]
            carried[i] = -1
            cooldown[i] = cooldown_value
            k += 1
    return k


def grasp_drops_ref(act, poses, carried, drop_distance, cooldown_value, cooldown, dropped, drop_poses):
    """Numpy twin of :func:`grasp_drops`."""
    idx = np.flatnonzero((act == 2) & (carried >= 0))
    for i in idx:
        x, y, th = poses[i]
        drop_poses[i] = [x + drop_distance * math.cos(th), y + drop_distance * math.sin(th), th]
        dropped[i] = carried[i]
        carried[i] = -1
        cooldown[i] = cooldown_value
    return int(idx.size)


@nb.njit(cache=True)
def grasp_candidates(act, carried, blocked, poses, cubes, reach, want, dist, order, held):
    """Step (3) set-up of :class:`swarm2d.actuators.GraspActuator` (after the drops).

    ``want[:k]``: robots with ``act == 1`` that carry nothing and are not blocked, ascending; ``held``
    ``(M,)``: cubes carried by someone; ``dist[row, c]``: the centre distance of robot ``want[row]`` to
    cube ``c`` (``inf`` when held or beyond ``reach``); ``order[:k]``: rows by nearest cube, ties by robot
    index. Returns ``k`` (0 when there are no cubes). The caller then grasps row by row in ``order``
    (:func:`grasp_pick`).
    """
    m = cubes.shape[0]
    k = 0
    for i in range(act.shape[0]):
        if act[i] == 1 and carried[i] < 0 and not blocked[i]:
            want[k] = i
            k += 1
    if k == 0 or m == 0:
        return 0
    for c in range(m):
        held[c] = False
    for i in range(carried.shape[0]):
        if carried[i] >= 0:
            held[carried[i]] = True
    for row in range(k):
        i = want[row]
        for c in range(m):
            d = math.hypot(cubes[c, 0] - poses[i, 0], cubes[c, 1] - poses[i, 1])
            if held[c] or d > reach:
                d = math.inf
            dist[row, c] = d
    # stable insertion sort of the rows by their nearest distance (== np.lexsort((want, min_dist)))
    for row in range(k):
        order[row] = row
    for a in range(1, k):
        cur = order[a]
        key = dist[cur, 0]
        for c in range(1, m):
            key = min(key, dist[cur, c])
        j = a - 1
        while j >= 0:
            prev = order[j]
            pk = dist[prev, 0]
            for c in range(1, m):
                pk = min(pk, dist[prev, c])
            if pk <= key:
                break
            order[j + 1] = prev
            j -= 1
        order[j + 1] = cur
    return k


def grasp_candidates_ref(act, carried, blocked, poses, cubes, reach, want, dist, order, held):
    """Numpy twin of :func:`grasp_candidates` (the original :meth:`GraspActuator.resolve` code)."""
    w = np.flatnonzero((act == 1) & (carried < 0) & ~blocked)
    if not w.size or not len(cubes):
        return 0
    held[...] = False
    held[carried[carried >= 0]] = True
    d = np.hypot(cubes[None, :, 0] - poses[w, None, 0], cubes[None, :, 1] - poses[w, None, 1])
    d[:, held] = np.inf
    d[d > reach] = np.inf
    k = w.size
    want[:k] = w
    dist[:k] = d
    order[:k] = np.lexsort((w, d.min(axis=1)))
    return k


@nb.njit(cache=True)
def grasp_pick(dist, row, held):
    """The nearest cube of row ``row`` of :func:`grasp_candidates` not yet ``held`` (-1: none in reach;
    ties: the lowest index)."""
    best = -1
    bd = math.inf
    for c in range(held.shape[0]):
        d = dist[row, c]
        if not held[c] and d < bd:
            bd = d
            best = c
    return best


def grasp_pick_ref(dist, row, held):
    """Numpy twin of :func:`grasp_pick`."""
    d = np.where(held, np.inf, dist[row, :held.size])
    c = int(np.argmin(d)) if d.size else 0
    return c if d.size and np.isfinite(d[c]) else -1



#: kernel name -> (numba kernel, numpy twin); the tests bind every pair.
PAIRS = {
    "sector_candidates": (sector_candidates, sector_candidates_ref),
    "wall_closest_points": (wall_closest_points, wall_closest_points_ref),
    "device_points": (device_points, device_points_ref),
    "distance_targets": (distance_targets, distance_targets_ref),
    "gather_rays": (gather_rays, gather_rays_ref),
    "scatter_visibility": (scatter_visibility, scatter_visibility_ref),
    "reduce_sum": (reduce_sum, reduce_sum_ref),
    "reduce_max": (reduce_max, reduce_max_ref),
    "reduce_any": (reduce_any, reduce_any_ref),
    "ground_reading": (ground_reading, ground_reading_ref),
    "strongest_sender": (strongest_sender, strongest_sender_ref),
    "pick_random_sector": (pick_random_sector, pick_random_sector_ref),
    "hold_update": (hold_update, hold_update_ref),
    "quantize_messages": (quantize_messages, quantize_messages_ref),
    "grasp_prepare": (grasp_prepare, grasp_prepare_ref),
    "orbit_advance": (orbit_advance, orbit_advance_ref),
    "store_xy": (store_xy, store_xy_ref),
    "sense_worlds": (sense_worlds, sense_worlds_ref),
    "deliver_batch": (deliver_batch, deliver_batch_ref),
    "grasp_prepare_batch": (grasp_prepare_batch, grasp_prepare_batch_ref),
    "store_xy_batch": (store_xy_batch, store_xy_batch_ref),
    "cube_free_batch": (cube_free_batch, cube_free_batch_ref),
    "slot_of": (slot_of, slot_of_ref),
    "scripted_batch": (scripted_batch, scripted_batch_ref),
    "wheel_commands": (wheel_commands, wheel_commands_ref),
    "tx_commands": (tx_commands, tx_commands_ref),
    "grasp_drops": (grasp_drops, grasp_drops_ref),
    "grasp_candidates": (grasp_candidates, grasp_candidates_ref),
    "grasp_pick": (grasp_pick, grasp_pick_ref),
}
