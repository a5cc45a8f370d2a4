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
                d = abs(tj - ang) % TWO_PI
                phi = min(d, TWO_PI - d)  # Eq. 3.4
                if phi > half_ap:
                    continue
                ux = math.cos(tj)
                uy = math.sin(tj)
                if self_occ and (dx - radius * ux) * ux + (dy - radius * uy) * uy <= 0.0:
                    continue
                if p_exp == 2.0:
                    mis = phi * phi
                elif p_exp == 1.0:
                    mis = phi
                else:
                    mis = phi ** p_exp
                out_value[i, j, k] = math.exp(-lam_rho * rho - lam_phi * mis)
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


@nb.njit(cache=True)
def wall_closest_points(poses, walls, out_points):
    """Closest point of each wall segment ``(W, 4)`` to each robot centre; ``out_points`` ``(N, W, 2)``."""
    for i in range(poses.shape[0]):
        px = poses[i, 0]
        py = poses[i, 1]
        for w in range(walls.shape[0]):
            ax = walls[w, 0]
            ay = walls[w, 1]
            ex = walls[w, 2] - ax
            ey = walls[w, 3] - ay
            ll = ex * ex + ey * ey
            u = 0.0
            if ll > 0.0:
                u = ((px - ax) * ex + (py - ay) * ey) / ll
                u = min(max(u, 0.0), 1.0)
            out_points[i, w, 0] = ax + u * ex
            out_points[i, w, 1] = ay + u * ey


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
            ax = walls[w, 0]
            ay = walls[w, 1]
            ex = walls[w, 2] - ax
            ey = walls[w, 3] - ay
            ll = ex * ex + ey * ey
            u = 0.0
            if ll > 0.0:
                u = ((px - ax) * ex + (py - ay) * ey) / ll
                u = min(max(u, 0.0), 1.0)
            out_ends[i, n + m + w, 0] = ax + u * ex
            out_ends[i, n + m + w, 1] = ay + u * ey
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


@nb.njit(cache=True)
def ground_reading(poses, areas, match, out):
    """Ground sensor, Eq. 3.6: 1.0 if the robot centre is inside (``<=`` radius) a matching ground area.

    ``areas`` ``(G, 3)`` ``[x, y, radius]``; ``match`` ``(G,)`` bool colour selectivity ``c_gs``;
    ``out`` ``(N,)``.
    """
    for i in range(poses.shape[0]):
        v = 0.0
        for g in range(areas.shape[0]):
            if not match[g]:
                continue
            dx = poses[i, 0] - areas[g, 0]
            dy = poses[i, 1] - areas[g, 1]
            if dx * dx + dy * dy <= areas[g, 2] * areas[g, 2]:
                v = 1.0
                break
        out[i] = v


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
        # pass 1: the max logit, for a stable softmax
        best = -math.inf
        for q in range(n_sym):
            code = q
            d2 = 0.0
            for c in range(m_len):
                lv = (code % levels) * step
                code //= levels
                diff = messages[i, c] - lv
                d2 += diff * diff
            logit = (1.0 - math.sqrt(d2) / norm) / temperature
            if logit > best:
                best = logit
        total = 0.0
        for q in range(n_sym):
            code = q
            d2 = 0.0
            for c in range(m_len):
                lv = (code % levels) * step
                code //= levels
                diff = messages[i, c] - lv
                d2 += diff * diff
            total += math.exp((1.0 - math.sqrt(d2) / norm) / temperature - best)
        target = u[i] * total
        acc = 0.0
        chosen = n_sym - 1
        for q in range(n_sym):
            code = q
            d2 = 0.0
            for c in range(m_len):
                lv = (code % levels) * step
                code //= levels
                diff = messages[i, c] - lv
                d2 += diff * diff
            acc += math.exp((1.0 - math.sqrt(d2) / norm) / temperature - best)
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
}
