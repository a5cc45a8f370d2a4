"""numba2d's contact solver: Gauss-Seidel position projection with bias, contact friction, broad phase.

The pieces :func:`backends.numba2d.step.step_worlds` runs each sub-step (docs/numba2d.md section 1):
:func:`bounds` and :func:`broad_phase` (sort-and-sweep on x) list the candidate pairs, :func:`wall_boxes`
and :func:`wall_candidates` the candidate body-wall contacts; each sweep projects every candidate pair
(:func:`solve_pair`) and then every wall contact (:func:`solve_walls`) down to its target depth
(:func:`target_depth`: an overlap found at the sub-step's start is corrected as position error, Chipmunk's
bias, never kept as velocity), followed by Coulomb contact friction (:func:`contact_friction`). Bodies are
numbered robots ``0..n-1``, free cubes ``n + k``; ``rob`` ``(n, 3)`` and ``cub`` ``(m, 3)`` are one
world's poses, ``r0`` / ``old`` their reference poses (the sub-step's start plus the bias corrections:
a cube's velocity is ``(cub - old) / h``), ``rs`` / ``cs`` the sub-step's start poses.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from backends.numba2d.contacts import box_box, box_capsule, cross, disc_box, disc_capsule, disc_disc
from backends.numba2d.params import WALL_REPEATS

#: the broad phase sorts up to this many bodies (or pairs) by insertion, more with numpy's sort
_INSERTION = 48


@nb.njit(cache=True, inline="always")
def target_depth(d0, slop, beta):
    """``(target, bias)`` of a pair whose shapes overlapped ``d0`` at the sub-step's start (before its
    motion): the sweeps project the pair down to depth ``target`` (never deeper than it started) and the
    first ``bias`` of that correction is position error, not momentum (kept out of the velocities, as
    Chipmunk's bias velocity): ``bias = beta (d0 - slop)`` for ``d0 > slop``, else 0."""
    if d0 <= 0.0:
        return 0.0, 0.0
    if d0 <= slop:
        return d0, 0.0
    bias = beta * (d0 - slop)
    return d0 - bias, bias


@nb.njit(cache=True, inline="always")
def push_box(cub, ref, k, nx, ny, px, py, depth, bias, w_other, inv_m, inv_i):
    """Move box ``k`` by its share of ``depth`` along ``n`` (applied at ``p``) against a body of inverse
    mass ``w_other``, and its reference pose ``ref[k]`` by its share of ``bias`` (``<= depth``: the part
    that is not momentum); returns the multipliers ``(lam, lam_bias)`` (the other body moves
    ``-lam n w``, its reference ``-lam_bias n w``)."""
    rx = px - cub[k, 0]
    ry = py - cub[k, 1]
    rn = cross(rx, ry, nx, ny)
    den = w_other + inv_m + rn * rn * inv_i
    lam = depth / den
    cub[k, 0] += lam * inv_m * nx
    cub[k, 1] += lam * inv_m * ny
    cub[k, 2] += lam * inv_i * rn
    lb = 0.0
    if bias > 0.0:
        lb = bias / den
        ref[k, 0] += lb * inv_m * nx
        ref[k, 1] += lb * inv_m * ny
        ref[k, 2] += lb * inv_i * rn
    return lam, lb


@nb.njit(cache=True)
def contact_friction(a, b, n, rob, r0, cub, old, px, py, nx, ny, depth, mu, inv_mr, inv_ir, inv_mc, inv_ic):
    """Coulomb friction at the contact point ``p`` of bodies ``a`` and ``b`` (robots ``0..n-1``, cubes
    ``n + k``, ``-1`` a wall), normal ``n`` from ``a`` to ``b``, after their overlap ``depth`` was removed.

    The tangential slip of the material points at ``p`` over the sub-step (centre displacement since the
    sub-step's start ``r0`` / ``old`` plus the turn times ``z x r``) is undone, at most ``mu * depth``,
    shared by the generalised inverse masses ``1/m + (r x t)^2 / I`` (robots: disc moment ``m R^2 / 2``),
    so a touching body is slowed and turned as by a friction impulse (pymunk2d's contact friction).
    """
    tx = -ny
    ty = nx
    ua = 0.0
    ub = 0.0
    wa = 0.0
    wb = 0.0
    rta = 0.0
    rtb = 0.0
    ima = iia = imb = iib = 0.0
    for side in range(2):
        body = a if side == 0 else b
        if body < 0:
            continue
        if body < n:
            cx = rob[body, 0]
            cy = rob[body, 1]
            dth = rob[body, 2] - r0[body, 2]
            dx = cx - r0[body, 0]
            dy = cy - r0[body, 1]
            im = inv_mr
            ii = inv_ir
        else:
            k = body - n
            cx = cub[k, 0]
            cy = cub[k, 1]
            dth = cub[k, 2] - old[k, 2]
            dx = cx - old[k, 0]
            dy = cy - old[k, 1]
            im = inv_mc
            ii = inv_ic
        rx = px - cx
        ry = py - cy
        u = (dx - dth * ry) * tx + (dy + dth * rx) * ty
        rt = rx * ty - ry * tx
        w = im + rt * rt * ii
        if side == 0:
            ua, rta, wa, ima, iia = u, rt, w, im, ii
        else:
            ub, rtb, wb, imb, iib = u, rt, w, im, ii
    lim = mu * depth
    du = min(max(ua - ub, -lim), lim)  # the relative slip b - a to undo, bounded by the cone
    if du == 0.0 or wa + wb <= 0.0:
        return
    lam = du / (wa + wb)
    for side in range(2):
        body = a if side == 0 else b
        if body < 0:
            continue
        sg = -1.0 if side == 0 else 1.0
        im = ima if side == 0 else imb
        ii = iia if side == 0 else iib
        rt = rta if side == 0 else rtb
        if body < n:
            rob[body, 0] += sg * lam * im * tx
            rob[body, 1] += sg * lam * im * ty
            rob[body, 2] += sg * lam * ii * rt
        else:
            k = body - n
            cub[k, 0] += sg * lam * im * tx
            cub[k, 1] += sg * lam * im * ty
            cub[k, 2] += sg * lam * ii * rt


@nb.njit(cache=True, inline="always")
def hold_share(da, db, hold):
    """Robot ``a``'s share of a robot-robot correction along ``n`` (from ``a`` to ``b``) when motors hold
    (``P_ROBOT_HOLD``), from the robots' motions along ``n`` since the sub-step's start, ``da = (x_a -
    rs_a) . n`` and ``db = (x_b - rs_b) . n``: a robot whose motion runs into the contact (``da > 0``, ``db
    < 0``) weighs 1, any other ``1 - hold``, and ``a`` takes ``w_a / (w_a + w_b)``. A robot driving into an
    idle one therefore moves the pair at ``(1 - hold) / (2 - hold)`` of its speed (1/2 without holding);
    two robots driving into each other share equally."""
    wa = 1.0 if da > 0.0 else 1.0 - hold
    wb = 1.0 if db < 0.0 else 1.0 - hold
    return wa / (wa + wb)


@nb.njit(cache=True, inline="always")
def solve_pair(a, b, n, rob, r0, cub, old, rs, cs, q, tgt, bud, r, h, inv_mr, inv_ir, inv_mc, inv_ic, mu,
                slop, beta, hold):
    """Project bodies ``a < b`` (robots ``0..n-1``, cubes ``n + k``; candidate ``q``) down to their target
    depth (:func:`target_depth`, from the sub-step's start poses ``rs`` / ``cs`` at the pair's first overlap;
    ``tgt[q]`` NaN until then, ``bud[q]`` the bias left), the bias part also moving the reference poses
    ``r0`` / ``old``; then contact friction (:func:`contact_friction`) on the rest. Two robots share the
    correction equally, or by :func:`hold_share` when ``hold > 0``. True if they were corrected."""
    if b < n:  # robot - robot
        depth, nx, ny = disc_disc(rob[a, 0], rob[a, 1], rob[b, 0], rob[b, 1], r, r)
        if depth <= 0.0:
            return False
        if tgt[q] != tgt[q]:
            d0 = disc_disc(rs[a, 0], rs[a, 1], rs[b, 0], rs[b, 1], r, r)[0]
            tgt[q], bud[q] = target_depth(d0, slop, beta)
        corr = depth - tgt[q]
        if corr <= 0.0:
            return False
        bias = min(corr, bud[q])
        bud[q] -= bias
        fa = 0.5
        if hold > 0.0:
            fa = hold_share((rob[a, 0] - rs[a, 0]) * nx + (rob[a, 1] - rs[a, 1]) * ny,
                            (rob[b, 0] - rs[b, 0]) * nx + (rob[b, 1] - rs[b, 1]) * ny, hold)
        ca = fa * corr
        cb_ = corr - ca
        rob[a, 0] -= ca * nx
        rob[a, 1] -= ca * ny
        rob[b, 0] += cb_ * nx
        rob[b, 1] += cb_ * ny
        if bias > 0.0:
            ba = fa * bias
            bb = bias - ba
            r0[a, 0] -= ba * nx
            r0[a, 1] -= ba * ny
            r0[b, 0] += bb * nx
            r0[b, 1] += bb * ny
        if mu > 0.0:
            contact_friction(a, b, n, rob, r0, cub, old, rob[a, 0] + r * nx, rob[a, 1] + r * ny, nx, ny, corr
                             - bias, mu, inv_mr, inv_ir, inv_mc, inv_ic)
        return True
    cb = b - n
    cbc = math.cos(cub[cb, 2])
    cbs = math.sin(cub[cb, 2])
    if a < n:  # robot a - cube b; n from the cube to the robot
        depth, nx, ny, px, py = disc_box(rob[a, 0], rob[a, 1], r, cub[cb, 0], cub[cb, 1], cbc, cbs, h)
        if depth <= 0.0:
            return False
        if tgt[q] != tgt[q]:
            d0 = disc_box(rs[a, 0], rs[a, 1], r, cs[cb, 0], cs[cb, 1], math.cos(cs[cb, 2]), math.sin(cs[cb,
                          2]), h)[0]
            tgt[q], bud[q] = target_depth(d0, slop, beta)
        corr = depth - tgt[q]
        if corr <= 0.0:
            return False
        bias = min(corr, bud[q])
        bud[q] -= bias
        lam, lb = push_box(cub, old, cb, -nx, -ny, px, py, corr, bias, inv_mr, inv_mc, inv_ic)
        rob[a, 0] += lam * inv_mr * nx
        rob[a, 1] += lam * inv_mr * ny
        if lb > 0.0:
            r0[a, 0] += lb * inv_mr * nx
            r0[a, 1] += lb * inv_mr * ny
        if mu > 0.0:  # cube first: the normal from the cube to the robot
            contact_friction(b, a, n, rob, r0, cub, old, rob[a, 0] - r * nx, rob[a, 1] - r * ny, nx, ny, corr
                             - bias, mu, inv_mr, inv_ir, inv_mc, inv_ic)
        return True
    ca = a - n
    cac = math.cos(cub[ca, 2])
    cas = math.sin(cub[ca, 2])
    depth, nx, ny, px, py = box_box(cub[ca, 0], cub[ca, 1], cac, cas, cub[cb, 0], cub[cb, 1], cbc, cbs, h)
    if depth <= 0.0:
        return False
    if tgt[q] != tgt[q]:
        d0 = box_box(cs[ca, 0], cs[ca, 1], math.cos(cs[ca, 2]), math.sin(cs[ca, 2]), cs[cb, 0], cs[cb, 1],
                     math.cos(cs[cb, 2]), math.sin(cs[cb, 2]), h)[0]
        tgt[q], bud[q] = target_depth(d0, slop, beta)
    corr = depth - tgt[q]
    if corr <= 0.0:
        return False
    bias = min(corr, bud[q])
    bud[q] -= bias
    rax = px - cub[ca, 0]
    ray = py - cub[ca, 1]
    rbx = px - cub[cb, 0]
    rby = py - cub[cb, 1]
    ran = cross(rax, ray, nx, ny)
    rbn = cross(rbx, rby, nx, ny)
    den = 2.0 * inv_mc + (ran * ran + rbn * rbn) * inv_ic
    lam = corr / den
    cub[ca, 0] -= lam * inv_mc * nx
    cub[ca, 1] -= lam * inv_mc * ny
    cub[ca, 2] -= lam * inv_ic * ran
    cub[cb, 0] += lam * inv_mc * nx
    cub[cb, 1] += lam * inv_mc * ny
    cub[cb, 2] += lam * inv_ic * rbn
    if bias > 0.0:
        lb = bias / den
        old[ca, 0] -= lb * inv_mc * nx
        old[ca, 1] -= lb * inv_mc * ny
        old[ca, 2] -= lb * inv_ic * ran
        old[cb, 0] += lb * inv_mc * nx
        old[cb, 1] += lb * inv_mc * ny
        old[cb, 2] += lb * inv_ic * rbn
    if mu > 0.0:
        contact_friction(a, b, n, rob, r0, cub, old, px, py, nx, ny, corr - bias, mu, inv_mr, inv_ir, inv_mc,
                         inv_ic)
    return True


@nb.njit(cache=True)
def wall_boxes(walls):
    """``(W, 4)`` bounding boxes ``[lo_x, hi_x, lo_y, hi_y]`` of the wall capsules."""
    out = np.empty((walls.shape[0], 4))
    for w in range(walls.shape[0]):
        rw = walls[w, 4]
        out[w, 0] = min(walls[w, 0], walls[w, 2]) - rw
        out[w, 1] = max(walls[w, 0], walls[w, 2]) + rw
        out[w, 2] = min(walls[w, 1], walls[w, 3]) - rw
        out[w, 3] = max(walls[w, 1], walls[w, 3]) + rw
    return out


@nb.njit(cache=True, inline="always")
def wall_candidates(rob, cub, holder, wbox, r, h, margin, out):
    """Keys ``body * W + wall`` (robots ``i``, free cubes ``n + k``, ascending) whose bounding boxes,
    grown by ``margin``, overlap; returns how many."""
    nwall = wbox.shape[0]
    n = rob.shape[0]
    count = 0
    ext = r + margin
    for i in range(n):
        x = rob[i, 0]
        y = rob[i, 1]
        for w in range(nwall):
            if (x - ext > wbox[w, 1] or x + ext < wbox[w, 0] or y - ext > wbox[w, 3]
                    or y + ext < wbox[w, 2]):
                continue
            out[count] = i * nwall + w
            count += 1
    ext = h * 1.4142135623730951 + margin
    for k in range(cub.shape[0]):
        if holder[k] >= 0:
            continue
        x = cub[k, 0]
        y = cub[k, 1]
        for w in range(nwall):
            if (x - ext > wbox[w, 1] or x + ext < wbox[w, 0] or y - ext > wbox[w, 3]
                    or y + ext < wbox[w, 2]):
                continue
            out[count] = (n + k) * nwall + w
            count += 1
    return count


@nb.njit(cache=True, inline="always")
def solve_walls(keys, count, n, rob, r0, cub, old, rs, cs, tgt, bud, walls, r, h, inv_mr, inv_ir, inv_mc,
                 inv_ic, mu, slop, beta):
    """Project each body of the wall candidates ``keys[:count]`` (:func:`wall_candidates`) out of its
    wall down to its target depth (as :func:`solve_pair`; walls are immovable); True if any was
    corrected."""
    nwall = walls.shape[0]
    moved = False
    for q in range(count):
        body = keys[q] // nwall
        w = keys[q] - body * nwall
        if body < n:
            depth, nx, ny = disc_capsule(rob[body, 0], rob[body, 1], r, walls[w, 0], walls[w, 1], walls[w, 2],
                                         walls[w, 3], walls[w, 4])
            if depth <= 0.0:
                continue
            if tgt[q] != tgt[q]:
                d0 = disc_capsule(rs[body, 0], rs[body, 1], r, walls[w, 0], walls[w, 1], walls[w, 2],
                                  walls[w, 3], walls[w, 4])[0]
                tgt[q], bud[q] = target_depth(d0, slop, beta)
            corr = depth - tgt[q]
            if corr <= 0.0:
                continue
            bias = min(corr, bud[q])
            bud[q] -= bias
            rob[body, 0] += corr * nx
            rob[body, 1] += corr * ny
            if bias > 0.0:
                r0[body, 0] += bias * nx
                r0[body, 1] += bias * ny
            moved = True
            if mu > 0.0:
                contact_friction(-1, body, n, rob, r0, cub, old, rob[body, 0] - r * nx, rob[body, 1] - r *
                                 ny, nx, ny, corr - bias, mu, inv_mr, inv_ir, inv_mc, inv_ic)
        else:  # a cube: repeated (the rotation's share is linearised: a deep corner needs a few)
            k = body - n
            for _rep in range(WALL_REPEATS):
                depth, nx, ny, px, py = box_capsule(cub[k, 0], cub[k, 1], math.cos(cub[k, 2]),
                                                    math.sin(cub[k, 2]), h, walls[w, 0], walls[w, 1],
                                                    walls[w, 2], walls[w, 3], walls[w, 4])
                if depth <= 0.0:
                    break
                if tgt[q] != tgt[q]:
                    d0 = box_capsule(cs[k, 0], cs[k, 1], math.cos(cs[k, 2]), math.sin(cs[k, 2]), h, walls[w,
                                     0], walls[w, 1], walls[w, 2], walls[w, 3], walls[w, 4])[0]
                    tgt[q], bud[q] = target_depth(d0, slop, beta)
                corr = depth - tgt[q]
                if corr <= 0.0:
                    break
                bias = min(corr, bud[q])
                bud[q] -= bias
                push_box(cub, old, k, nx, ny, px, py, corr, bias, 0.0, inv_mc, inv_ic)
                moved = True
                if mu > 0.0:
                    contact_friction(-1, body, n, rob, r0, cub, old, px, py, nx, ny, corr - bias, mu, inv_mr,
                                     inv_ir, inv_mc, inv_ic)
    return moved


@nb.njit(cache=True, inline="always")
def bounds(rob, cub, holder, r, h, margin, ids, lo_x, hi_x, lo_y, hi_y):
    """Bounding boxes (grown by ``margin``) of the robots and free cubes; returns how many (``ids`` holds
    their body numbers: robot ``i``, cube ``n + k``)."""
    n = rob.shape[0]
    k = 0
    ext = r + margin
    for i in range(n):
        ids[k] = i
        lo_x[k] = rob[i, 0] - ext
        hi_x[k] = rob[i, 0] + ext
        lo_y[k] = rob[i, 1] - ext
        hi_y[k] = rob[i, 1] + ext
        k += 1
    hr = h * 1.4142135623730951 + margin
    for c in range(cub.shape[0]):
        if holder[c] >= 0:
            continue
        ids[k] = n + c
        lo_x[k] = cub[c, 0] - hr
        hi_x[k] = cub[c, 0] + hr
        lo_y[k] = cub[c, 1] - hr
        hi_y[k] = cub[c, 1] + hr
        k += 1
    return k


@nb.njit(cache=True, inline="always")
def broad_phase(count, ids, lo_x, hi_x, lo_y, hi_y, total, keys, order):
    """Sort-and-sweep on x: the keys ``a * total + b`` (``a < b``) of body pairs whose boxes overlap,
    sorted ascending (the projection's order) into ``keys``; returns how many, or -1 when ``keys`` is too
    short (the caller grows it and calls again). ``order`` ``(>= count,)`` is scratch. Inlined and with no
    array returned: every array a call or a rebinding hands over costs two atomic reference counts, which
    per world and sub-step were 1.5 % of a compiled episode of experiment 2."""
    if count > _INSERTION:
        order[:count] = np.argsort(lo_x[:count])
    else:  # insertion sort (small worlds: no allocation); the same order as argsort up to ties
        for s in range(count):
            order[s] = s
        for s in range(1, count):
            j = order[s]
            key = lo_x[j]
            t = s - 1
            while t >= 0 and lo_x[order[t]] > key:
                order[t + 1] = order[t]
                t -= 1
            order[t + 1] = j
    p = 0
    for s in range(count):
        i = order[s]
        for t in range(s + 1, count):
            j = order[t]
            if lo_x[j] > hi_x[i]:
                break
            if lo_y[j] > hi_y[i] or lo_y[i] > hi_y[j]:
                continue
            a = ids[i]
            b = ids[j]
            if a > b:
                a, b = b, a
            if p == keys.shape[0]:  # a dense pile: the caller grows keys
                return -1
            keys[p] = a * total + b
            p += 1
    if p > _INSERTION:
        keys[:p] = np.sort(keys[:p])
    else:
        for s in range(1, p):
            key = keys[s]
            t = s - 1
            while t >= 0 and keys[t] > key:
                keys[t + 1] = keys[t]
                t -= 1
            keys[t + 1] = key
    return p
