"""The plain-numpy twin of :func:`backends.numba2d.step.step_worlds` (tests bind them bit for bit)."""

from __future__ import annotations

import math

import numpy as np

from backends.base import wrap_angle
from backends.numba2d.contacts import box_box, box_capsule, disc_box, disc_capsule, disc_disc
from backends.numba2d.params import (
    P_COLLISION_BIAS,
    P_CONTACT_MU,
    P_CUBE_HALF,
    P_CUBE_MASS,
    P_DT,
    P_GRAVITY,
    P_ITERATIONS,
    P_MARGIN,
    P_MAX_WHEEL,
    P_MU,
    P_ROBOT_HOLD,
    P_ROBOT_MASS,
    P_ROBOT_RADIUS,
    P_SLOP,
    P_SPIN_CAP,
    P_SUBSTEPS,
    P_WHEEL_RADIUS,
    P_WHEEL_SEP,
    SINC,
    WALL_MARGIN,
    WALL_REPEATS,
)
from backends.numba2d.solver import contact_friction, target_depth


def step_worlds_ref(robots, cubes, cube_vel, carried, holder, wheels, walls, params):
    """Plain-numpy twin of :func:`step_worlds`: the same model, written independently where it can be.

    Differences in the writing (not the numbers): wheel commands, arcs (:func:`backends.kinematic.
    unicycle_step`) and floor friction are vectorised numpy; the broad phase tests every pair (no sweep),
    so the twin also checks that the sweep drops no pair; the projection sweeps visit the same pairs in
    the same (ascending) order, through the narrow-phase functions run as plain Python (``py_func``; they
    are bound to analytic answers in tests/backends/numba2d/test_contacts.py).
    """
    disc_disc_py = getattr(disc_disc, "py_func", disc_disc)
    disc_box_py = getattr(disc_box, "py_func", disc_box)
    box_box_py = getattr(box_box, "py_func", box_box)
    disc_capsule_py = getattr(disc_capsule, "py_func", disc_capsule)
    box_capsule_py = getattr(box_capsule, "py_func", box_capsule)
    friction_py = getattr(contact_friction, "py_func", contact_friction)
    target_py = getattr(target_depth, "py_func", target_depth)
    dt = params[P_DT]
    sub = max(int(params[P_SUBSTEPS]), 1)
    iters = max(int(params[P_ITERATIONS]), 1)
    h_t = dt / sub
    r = params[P_ROBOT_RADIUS]
    h = params[P_CUBE_HALF]
    inv_mr = 1.0 / params[P_ROBOT_MASS]
    inv_mc = 1.0 / params[P_CUBE_MASS]
    inv_ic = 1.0 / (params[P_CUBE_MASS] * (2.0 * h) * (2.0 * h) / 6.0)
    inv_ir = 2.0 / (params[P_ROBOT_MASS] * r * r)
    mu = params[P_CONTACT_MU]
    dv = params[P_MU] * params[P_GRAVITY] * h_t
    dw = dv / h
    lim = params[P_MAX_WHEEL]
    hr = h * math.sqrt(2.0)
    margin = params[P_MARGIN]
    slop = float(params[P_SLOP])
    robot_hold = float(params[P_ROBOT_HOLD])
    beta = 1.0 - float(params[P_COLLISION_BIAS]) ** h_t
    n = robots.shape[1]
    m = cubes.shape[1]

    def fric(rob, r0, cub, old, a, c, px, py, nx, ny, depth):
        if mu > 0.0:
            friction_py(a, c, n, rob, r0, cub, old, px, py, nx, ny, depth, mu, inv_mr, inv_ir, inv_mc, inv_ic)

    def split(pair, depth):
        """The correction of a candidate now ``depth`` deep and its bias part (:func:`target_depth`):
        ``pair`` is its ``[target, bias left]``, set at its first overlap of the sub-step."""
        corr = depth - pair[0]
        if corr <= 0.0:
            return 0.0, 0.0
        bias = min(corr, pair[1])
        pair[1] -= bias
        return corr, bias

    def first(state, key, start_depth):
        """``state[key]``, set from the candidate's depth at the sub-step's start on its first overlap."""
        if key not in state:
            state[key] = list(target_py(start_depth, slop, beta))
        return state[key]

    def push_box(cub, old, k, nx, ny, px, py, depth, bias, w_other):
        rn = (px - cub[k, 0]) * ny - (py - cub[k, 1]) * nx
        den = w_other + inv_mc + rn * rn * inv_ic
        lam = depth / den
        cub[k, 0] += lam * inv_mc * nx
        cub[k, 1] += lam * inv_mc * ny
        cub[k, 2] += lam * inv_ic * rn
        lb = 0.0
        if bias > 0.0:
            lb = bias / den
            old[k, 0] += lb * inv_mc * nx
            old[k, 1] += lb * inv_mc * ny
            old[k, 2] += lb * inv_ic * rn
        return lam, lb

    for b in range(robots.shape[0]):
        rob, cub, vel, hold = robots[b], cubes[b], cube_vel[b], holder[b]
        sp = np.clip(wheels[b], -lim, lim)
        v = 0.5 * params[P_WHEEL_RADIUS] * (sp[:, 0] + sp[:, 1])
        om = params[P_WHEEL_RADIUS] * (sp[:, 0] - sp[:, 1]) / params[P_WHEEL_SEP]
        half = 0.5 * om * h_t
        sh, ch = np.sin(half), np.cos(half)
        big = np.abs(half) > SINC
        sinc = np.where(big, sh / np.where(big, half, 1.0), 1.0 - half * half / 6.0)
        chord = v * h_t * sinc
        cd, sd = ch * ch - sh * sh, 2.0 * sh * ch
        cth, sth = np.cos(rob[:, 2]), np.sin(rob[:, 2])
        free = hold < 0
        for _ in range(sub):
            r0 = rob.copy()   # reference poses: the start, moved by the bias corrections
            rs = rob.copy()   # the start poses
            if n:  # the chord of the exact arc at the sub-step's mid-heading; then turn by omega h
                rob[:, 0] += chord * (cth * ch - sth * sh)
                rob[:, 1] += chord * (sth * ch + cth * sh)
                rob[:, 2] += om * h_t
                cth, sth = cth * cd - sth * sd, sth * cd + cth * sd

            speed = np.sqrt(vel[:, 0] * vel[:, 0] + vel[:, 1] * vel[:, 1])
            stop = speed <= dv
            f = np.where(stop, 0.0, (speed - dv) / np.where(stop, 1.0, speed))
            lin = free & stop
            vel[lin, 0] = 0.0
            vel[lin, 1] = 0.0
            slide = free & ~stop
            vel[slide, 0] *= f[slide]
            vel[slide, 1] *= f[slide]
            w = vel[:, 2]
            vel[free, 2] = np.where(np.abs(w) <= dw, 0.0, np.where(w > 0.0, w - dw, w + dw))[free]
            old = cub.copy()
            cs = cub.copy()
            cub[free] += vel[free] * h_t
            # broad phase: every pair of bodies (robots i, free cubes n + k) whose grown boxes overlap
            ids = list(range(n)) + [n + k for k in range(m) if free[k]]
            ctr = np.array([rob[i, :2] if i < n else cub[i - n, :2] for i in ids]).reshape(-1, 2)
            ext = np.array([r + margin if i < n else hr + margin for i in ids])
            pairs = []
            for s in range(len(ids)):
                for t in range(s + 1, len(ids)):
                    if (ctr[t, 0] - ext[t] <= ctr[s, 0] + ext[s] and ctr[s, 0] - ext[s] <= ctr[t, 0] + ext[t]
                            and ctr[t, 1] - ext[t] <= ctr[s, 1] + ext[s]
                            and ctr[s, 1] - ext[s] <= ctr[t, 1] + ext[t]):
                        pairs.append((min(ids[s], ids[t]), max(ids[s], ids[t])))
            pairs.sort()
            # wall candidates: bodies (in the same order) whose grown boxes overlap a wall capsule's box
            wlo_x = np.minimum(walls[:, 0], walls[:, 2]) - walls[:, 4]
            whi_x = np.maximum(walls[:, 0], walls[:, 2]) + walls[:, 4]
            wlo_y = np.minimum(walls[:, 1], walls[:, 3]) - walls[:, 4]
            whi_y = np.maximum(walls[:, 1], walls[:, 3]) + walls[:, 4]
            wext = np.array([r + WALL_MARGIN * margin if i < n else hr + WALL_MARGIN * margin for i in ids])
            wall_pairs = [(i, w) for s, i in enumerate(ids) for w in range(len(walls))
                          if not (ctr[s, 0] - wext[s] > whi_x[w] or ctr[s, 0] + wext[s] < wlo_x[w]
                                  or ctr[s, 1] - wext[s] > whi_y[w] or ctr[s, 1] + wext[s] < wlo_y[w])]
            state = {}
            for _it in range(iters):
                moved = False
                for a, c in pairs:
                    if c < n:
                        depth, nx, ny = disc_disc_py(rob[a, 0], rob[a, 1], rob[c, 0], rob[c, 1], r, r)
                        if depth <= 0.0:
                            continue
                        pair = first(state, (a, c), disc_disc_py(
                            rs[a, 0], rs[a, 1], rs[c, 0], rs[c, 1], r, r)[0])
                        corr, bias = split(pair, depth)
                        if corr > 0.0:
                            # motors that hold: who drove into the contact weighs 1, the other 1 - hold
                            into_a = np.dot(rob[a, :2] - rs[a, :2], (nx, ny)) > 0.0
                            into_c = np.dot(rob[c, :2] - rs[c, :2], (nx, ny)) < 0.0
                            wa = 1.0 if into_a or robot_hold == 0.0 else 1.0 - robot_hold
                            wc = 1.0 if into_c or robot_hold == 0.0 else 1.0 - robot_hold
                            fa = wa / (wa + wc)
                            rob[a, 0] -= fa * corr * nx
                            rob[a, 1] -= fa * corr * ny
                            rob[c, 0] += (corr - fa * corr) * nx
                            rob[c, 1] += (corr - fa * corr) * ny
                            if bias > 0.0:
                                r0[a, 0] -= fa * bias * nx
                                r0[a, 1] -= fa * bias * ny
                                r0[c, 0] += (bias - fa * bias) * nx
                                r0[c, 1] += (bias - fa * bias) * ny
                            moved = True
                            fric(rob, r0, cub, old, a, c, rob[a, 0] + r * nx, rob[a, 1] + r * ny, nx, ny,
                                 corr - bias)
                        continue
                    cb = c - n
                    cbc, cbs = math.cos(cub[cb, 2]), math.sin(cub[cb, 2])
                    if a < n:
                        depth, nx, ny, px, py = disc_box_py(rob[a, 0], rob[a, 1], r, cub[cb, 0], cub[cb, 1],
                                                            cbc, cbs, h)
                        if depth <= 0.0:
                            continue
                        pair = first(state, (a, c), disc_box_py(
                            rs[a, 0], rs[a, 1], r, cs[cb, 0], cs[cb, 1], math.cos(cs[cb, 2]),
                            math.sin(cs[cb, 2]), h)[0])
                        corr, bias = split(pair, depth)
                        if corr > 0.0:
                            lam, lb = push_box(cub, old, cb, -nx, -ny, px, py, corr, bias, inv_mr)
                            rob[a, 0] += lam * inv_mr * nx
                            rob[a, 1] += lam * inv_mr * ny
                            if lb > 0.0:
                                r0[a, 0] += lb * inv_mr * nx
                                r0[a, 1] += lb * inv_mr * ny
                            moved = True
                            fric(rob, r0, cub, old, c, a, rob[a, 0] - r * nx, rob[a, 1] - r * ny, nx, ny,
                                 corr - bias)
                        continue
                    ca = a - n
                    depth, nx, ny, px, py = box_box_py(cub[ca, 0], cub[ca, 1], math.cos(cub[ca, 2]),
                                                       math.sin(cub[ca, 2]), cub[cb, 0], cub[cb, 1], cbc, cbs,
                                                       h)
                    if depth <= 0.0:
                        continue
                    pair = first(state, (a, c), box_box_py(
                        cs[ca, 0], cs[ca, 1], math.cos(cs[ca, 2]), math.sin(cs[ca, 2]), cs[cb, 0], cs[cb,
                        1], math.cos(cs[cb, 2]), math.sin(cs[cb, 2]), h)[0])
                    corr, bias = split(pair, depth)
                    if corr > 0.0:
                        ran = (px - cub[ca, 0]) * ny - (py - cub[ca, 1]) * nx
                        rbn = (px - cub[cb, 0]) * ny - (py - cub[cb, 1]) * nx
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
                        moved = True
                        fric(rob, r0, cub, old, a, c, px, py, nx, ny, corr - bias)
                for i, w in wall_pairs:  # walls: robots, then free cubes
                    x0, y0, x1, y1, rw = walls[w]
                    if i < n:
                        depth, nx, ny = disc_capsule_py(rob[i, 0], rob[i, 1], r, x0, y0, x1, y1, rw)
                        if depth <= 0.0:
                            continue
                        pair = first(state, (i, -1 - w), disc_capsule_py(
                            rs[i, 0], rs[i, 1], r, *walls[w])[0])
                        corr, bias = split(pair, depth)
                        if corr > 0.0:
                            rob[i, 0] += corr * nx
                            rob[i, 1] += corr * ny
                            if bias > 0.0:
                                r0[i, 0] += bias * nx
                                r0[i, 1] += bias * ny
                            moved = True
                            fric(rob, r0, cub, old, -1, i, rob[i, 0] - r * nx, rob[i, 1] - r * ny, nx, ny,
                                 corr - bias)
                        continue
                    k = i - n
                    for _rep in range(WALL_REPEATS):
                        depth, nx, ny, px, py = box_capsule_py(cub[k, 0], cub[k, 1], math.cos(cub[k, 2]),
                                                               math.sin(cub[k, 2]), h, x0, y0, x1, y1, rw)
                        if depth <= 0.0:
                            break
                        pair = first(state, (i, -1 - w), box_capsule_py(
                            cs[k, 0], cs[k, 1], math.cos(cs[k, 2]), math.sin(cs[k, 2]), h, *walls[w])[0])
                        corr, bias = split(pair, depth)
                        if corr <= 0.0:
                            break
                        push_box(cub, old, k, nx, ny, px, py, corr, bias, 0.0)
                        moved = True
                        fric(rob, r0, cub, old, -1, i, px, py, nx, ny, corr - bias)
                if not moved:
                    break
            turned = rob[:, 2] != r0[:, 2] + om * h_t
            cth = np.where(turned, np.cos(rob[:, 2]), cth)
            sth = np.where(turned, np.sin(rob[:, 2]), sth)
            new = (cub - old) / h_t
            vel[free] = new[free]
            vel[free, 2] = np.clip(vel[free, 2], -params[P_SPIN_CAP], params[P_SPIN_CAP])
            cub[free, 2] = wrap_angle(cub[free, 2])
        rob[:, 2] = wrap_angle(rob[:, 2])
        held = carried[b] >= 0
        cub[carried[b][held]] = rob[held]
