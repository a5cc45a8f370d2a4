"""The fused sensor pass: every sensor reading and the IR medium's links of ``B`` worlds in one kernel.

:func:`sense_worlds` is the per-tick hot path (step 2 of the tick, docs/world.md section 2); its numpy twin
:func:`swarm2d.sensing.fused_ref.sense_worlds_ref` computes the same numbers the slow, obvious way, and
``tests/sensing/test_fused.py`` binds the two (also under ``NUMBA_DISABLE_JIT=1``). The tables it reads
and the argument tuples are described in :mod:`swarm2d.sensing.tables`.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from backends.rays import (
    KIND_CUBE,
    KIND_NONE,
    KIND_ROBOT,
    KIND_WALL,
    SQRT2,
    misses_box,
    ray_bounds,
    ray_box,
    ray_capsule,
    ray_circle,
)
from swarm2d.sensing.tables import (
    READ_GRASPED,
    READ_GROUND,
    READ_TASK,
    REDUCE_ANY,
    REDUCE_MAX,
    REDUCE_SENDER,
    REDUCE_SUM,
    SCALAR_CLIP,
    SCALAR_COLUMN,
    SCALAR_NOISE,
    SCALAR_READING,
    SCALAR_WIDTH,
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
    SENSE_CAST,
    SENSE_COLLECT,
    SENSE_LOOKUP,
    TARGET_HEIGHT2,
    TARGET_INDEX,
    TARGET_KIND,
    TARGET_LIGHT,
    TARGET_RANGE,
    TARGET_VALID,
    TWO_PI,
    closest_on_segment,
    log_strength,
    misalignment,
    on_ground,
    strength,
    task_reading,
)


@nb.njit(cache=True)
def sense_worlds(mode, world, tables, rays, noise, out):
    """The whole sensor pass of ``B`` worlds: every observation column and the IR medium's links.

    Args:
        mode: ``SENSE_CAST``, ``SENSE_COLLECT`` or ``SENSE_LOOKUP`` (below).
        world: :class:`~swarm2d.sensing.tables.WorldArrays`, the worlds' state.
        tables: :class:`~swarm2d.sensing.tables.SensorTables`, what the layout senses.
        rays: :class:`~swarm2d.sensing.tables.RayArgs`, footprints, ray buffers and hits.
        noise: ``(B, Z)`` each world's standard normals of the tick, in layout order.
        out: :class:`~swarm2d.sensing.tables.SenseOutputs`, written.

    The four groups come as plain tuples of their fields (``tuple(world)``: the dispatcher types a plain
    tuple in C, a NamedTuple in Python; :mod:`swarm2d.sensing.tables`).

    Per world, sector client and robot ``i``:

    1. candidates: every target ``k`` of the client that is valid (robots: not ``i``; cubes: not carried),
       within range, within the half-aperture of sector ``j`` and in front of its IR device (Eq. 3.1-3.5),
       with its strength ``exp(-lambda_rho rho - lambda_phi phi^p)`` (a ranked reading keeps the exponent
       and ranks by it: the same order, since ``exp`` is monotone, and one ``exp`` per sector at most);
    2. the sector's reading from its visible candidates: the sum (lights, Eq. 3.5, then clipped), the
       maximum (distance, Eq. 3.3), 1 if any (colour), or the strongest sender's index (IR medium,
       section 3.4); then ``noise[b, offset + i * S + j] * sigma * scale`` and the clip;
    3. the scalar readings (ground Eq. 3.6, object grasped, task ``task_reading(task[b], num_tasks)``,
       the IR hold buffer plus ``sigma`` noise) and the perturbations.

    Visibility (occluded clients): the ray from the sector's IR device ``x_i + radius u_ij`` to the
    target point (robots, cubes and lights: their centre; walls: the closest point) shows the target
    when its first hit is the target itself or nothing at all (the rule of every backend's
    ``cast_rays``: first hit by smallest fraction, ties by kind wall < robot < cube, then index; the
    robot's own body is ignored).

    Modes:

    * ``SENSE_CAST``: the rays are cast here against the footprints, and only the rays a reading needs:
      a sum needs every candidate, a maximum or the strongest sender the candidates in decreasing
      strength down to the first visible one, ``any`` the candidates in target order down to the first
      visible one. ``rays_cast[b]``: the rays cast in world ``b``.
    * ``SENSE_COLLECT`` (``B = 1``): every occluded candidate's ray into ``start``, ``end``, ``ignore``
      in ``(client, i, k, j)`` order; no reading. ``rays_cast[0]``: their number R.
    * ``SENSE_LOOKUP`` (``B = 1``): the readings with the first hits ``hit_kind``, ``hit_index`` of the
      rays ``SENSE_COLLECT`` wrote for the same state.

    Everything is written out in this one function: a helper taking array arguments (or a per-world
    view) costs atomic reference counts per call, more than the arithmetic it would hold.
    """
    poses, cubes, cube_free, lights, walls, carried, ground, held, task = world
    (radius, num_tasks, sector_rows, sector_consts, target_rows, target_geometry, scalar_rows, scalar_sigma,
     ground_match, perturbed_cells, perturbed_values, perturbed_to_task) = tables
    ray_radius, ray_half_side, ray_segments, ray_start, ray_end, ray_ignore, hit_kind, hit_index = rays
    obs, sender, rays_cast = out
    n = poses.shape[1]
    n_cubes = cubes.shape[1]
    s_max = 1
    k_max = 1
    for c in range(sector_rows.shape[0]):
        s_max = max(s_max, sector_rows[c, SECTOR_COUNT])
        k_max = max(k_max, sector_rows[c, SECTOR_TARGETS])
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
        for c in range(sector_rows.shape[0]):
            n_sec = sector_rows[c, SECTOR_COUNT]
            t0 = sector_rows[c, SECTOR_FIRST_TARGET]
            kk = sector_rows[c, SECTOR_TARGETS]
            red = sector_rows[c, SECTOR_REDUCE]
            occl = sector_rows[c, SECTOR_OCCLUDED] != 0
            col = sector_rows[c, SECTOR_COLUMN]
            noff = sector_rows[c, SECTOR_NOISE]
            clip = sector_rows[c, SECTOR_CLIP] != 0
            lam_rho = sector_consts[c, 1]
            lam_phi = sector_consts[c, 2]
            p_exp = sector_consts[c, 3]
            half_ap = sector_consts[c, 4]
            self_occ = sector_consts[c, 5] > 0.5
            sigma = sector_consts[c, SECTOR_SIGMA]
            scale = sector_consts[c, SECTOR_SCALE]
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
                    code = target_rows[t0 + k, TARGET_KIND]
                    idx = target_rows[t0 + k, TARGET_INDEX]
                    if target_rows[t0 + k, TARGET_VALID] == 0:
                        continue
                    if code == KIND_ROBOT and idx == i:
                        continue
                    if code == KIND_CUBE and not cube_free[w, idx]:
                        continue
                    if code == KIND_ROBOT:
                        ex = poses[w, idx, 0]
                        ey = poses[w, idx, 1]
                    elif code == KIND_CUBE:
                        ex = cubes[w, idx, 0]
                        ey = cubes[w, idx, 1]
                    elif code == TARGET_LIGHT:
                        ex = lights[w, idx, 0]
                        ey = lights[w, idx, 1]
                    else:
                        ex, ey = closest_on_segment(xi, yi, walls[idx, 0], walls[idx, 1], walls[idx, 2],
                                                     walls[idx, 3])
                    dx = ex - xi
                    dy = ey - yi
                    rho = math.sqrt(dx * dx + dy * dy + target_geometry[t0 + k, TARGET_HEIGHT2])
                    if rho > target_geometry[t0 + k, TARGET_RANGE]:
                        continue
                    ends[k, 0] = ex
                    ends[k, 1] = ey
                    if code == KIND_ROBOT or code == KIND_CUBE:
                        slot = idx if code == KIND_ROBOT else n + idx
                        if ang_world[i, slot] != w:
                            ang_of[i, slot] = math.atan2(dy, dx)
                            ang_world[i, slot] = w
                        ang = ang_of[i, slot]
                    else:
                        ang = math.atan2(dy, dx)
                    for j in range(n_sec):
                        phi = misalignment(trig[i, j, 0], ang)
                        if phi > half_ap:
                            continue
                        ux = trig[i, j, 1]
                        uy = trig[i, j, 2]
                        if self_occ and (dx - radius * ux) * ux + (dy - radius * uy) * uy <= 0.0:
                            continue
                        q = cnt[j]
                        if red == REDUCE_ANY:
                            val[j, q] = 1.0
                        elif ranked:  # ranked by the exponent; exp only of the reading (below)
                            val[j, q] = log_strength(rho, phi, lam_rho, lam_phi, p_exp)
                        else:
                            val[j, q] = strength(rho, phi, lam_rho, lam_phi, p_exp)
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
                        code = target_rows[t0 + k, TARGET_KIND]
                        idx = target_rows[t0 + k, TARGET_INDEX]
                        visible = True
                        if occl and mode == SENSE_LOOKUP:
                            rr = slot_r[j, pos]
                            kd = hit_kind[rr]
                            visible = kd == KIND_NONE or (code != TARGET_LIGHT and kd == code
                                                          and hit_index[rr] == idx)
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
                            lox, hix, loy, hiy = ray_bounds(sx, sy, dx, dy)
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
                                if (kd == code and q == idx) or misses_box(x0, y0, x1, y1, grow, lox, hix,
                                                                            loy, hiy):
                                    continue
                                if tt < 0.0:
                                    if not boxes_ready:
                                        for b in range(n_cubes):
                                            box_cos[b] = math.cos(cubes[w, b, 2])
                                            box_sin[b] = math.sin(cubes[w, b, 2])
                                        boxes_ready = True
                                    tt = inf
                                    if code == KIND_WALL:
                                        tt = ray_capsule(sx, sy, dx, dy, seg[idx, 0], seg[idx, 1],
                                                          seg[idx, 2], seg[idx, 3], seg[idx, 4])
                                    elif code == KIND_ROBOT:
                                        tt = ray_circle(sx, sy, dx, dy, poses[w, idx, 0], poses[w, idx, 1],
                                                         rad)
                                    elif code == KIND_CUBE:
                                        tt = ray_box(sx, sy, dx, dy, cubes[w, idx, 0], cubes[w, idx, 1],
                                                      box_cos[idx], box_sin[idx], half)
                                    tb = min(tt, 1.0)
                                    lox, hix, loy, hiy = ray_bounds(sx, sy, tb * dx, tb * dy)
                                    if misses_box(x0, y0, x1, y1, grow, lox, hix, loy, hiy):
                                        continue
                                if kd == KIND_WALL:
                                    t = ray_capsule(sx, sy, dx, dy, x0, y0, x1, y1, grow)
                                elif kd == KIND_ROBOT:
                                    t = ray_circle(sx, sy, dx, dy, x0, y0, rad)
                                else:
                                    t = ray_box(sx, sy, dx, dy, x0, y0, box_cos[q], box_sin[q], half)
                                if t < tt or (t == tt and t < inf
                                              and (kd < code or (kd == code and q < idx))):
                                    visible = False
                                    break
                        if not visible:
                            continue
                        if red == REDUCE_SUM:
                            acc += val[j, pos]
                        elif red == REDUCE_MAX:
                            acc = math.exp(val[j, pos])
                            break
                        elif red == REDUCE_ANY:
                            acc = 1.0
                            break
                        else:
                            who = idx
                            break
                    if red == REDUCE_SENDER:
                        sender[w, i, j] = who
                        continue
                    if noff >= 0:
                        acc += noise[w, noff + i * n_sec + j] * sigma * scale
                    if clip and red != REDUCE_ANY:
                        acc = min(max(acc, 0.0), 1.0)
                    obs[w, i, col + j] = acc
        rays_cast[w] = r
        if mode == SENSE_COLLECT:
            continue
        # 3. scalar readings and perturbations
        for q in range(scalar_rows.shape[0]):
            reading = scalar_rows[q, SCALAR_READING]
            col = scalar_rows[q, SCALAR_COLUMN]
            if reading == READ_GROUND:
                for i in range(n):
                    obs[w, i, col] = on_ground(w, poses[w, i, 0], poses[w, i, 1], ground, ground_match, q)
            elif reading == READ_GRASPED:
                for i in range(n):
                    obs[w, i, col] = 1.0 if carried[w, i] >= 0 else 0.0
            elif reading == READ_TASK:
                tv = task_reading(task[w], num_tasks)
                for i in range(n):
                    obs[w, i, col] = tv
            else:  # READ_HELD: the IR hold buffer, sector-major
                width = scalar_rows[q, SCALAR_WIDTH]
                noff = scalar_rows[q, SCALAR_NOISE]
                clip = scalar_rows[q, SCALAR_CLIP] != 0
                sigma = scalar_sigma[q]
                m_len = held.shape[3]
                for i in range(n):
                    for z in range(width):
                        v = held[w, i, z // m_len, z % m_len]
                        if noff >= 0:
                            v += noise[w, noff + i * width + z] * sigma
                        if clip:
                            v = min(max(v, 0.0), 1.0)
                        obs[w, i, col + z] = v
        for p in range(perturbed_cells.shape[0]):
            v = task_reading(task[w], num_tasks) if perturbed_to_task[p] else perturbed_values[p]
            obs[w, perturbed_cells[p, 0], perturbed_cells[p, 1]] = v


__all__ = ["sense_worlds"]
