"""numba2d's step of ``B`` worlds, grasp and release: the compiled interface (docs/numba2d.md section 2).

All ``@njit(cache=True)`` on arrays with a leading world axis (shapes in the package docstring)::

    step_worlds(robots, cubes, cube_vel, carried, holder, wheels, walls, params) -> None
    grasp_world(robots, cubes, cube_vel, carried, holder, params, b, robot, cube) -> bool
    release_world(robots, cubes, cube_vel, carried, holder, b, robot, x, y, theta) -> None
    sync_carried(robots, cubes, carried) -> None

Numba keys a function's on-disk cache by its own source file, but these functions contain the compiled
code of :mod:`backends.numba2d.solver`, :mod:`~backends.numba2d.contacts`, the constants of
:mod:`~backends.numba2d.params` and :func:`backends.geometry.wrap_theta`; :func:`_refresh_cache` drops the
package's cached machine code when any of those sources changed (a SHA-1 kept next to the cache).
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from backends.geometry import wrap_theta
from backends.nrt import borrow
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
    P_REACH,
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
)
from backends.numba2d.solver import bounds, broad_phase, solve_pair, solve_walls, wall_boxes, wall_candidates
from backends.numba_cache import refresh_cache


@nb.njit(cache=True, inline="always")
def _step_world(rob, cub, vel, carried, holder, wheels, walls, params, beta, arc, om, r0, old, rs, cs, ids,
                lo_x, hi_x, lo_y, hi_y, keys, order, tgt, bud, wbox, wkeys, wtgt, wbud):
    """One world's step (see :func:`step_worlds`; ``beta`` = ``1 - collision_bias^h``); the trailing arrays
    are scratch space."""
    n = rob.shape[0]
    m = cub.shape[0]
    dt = params[P_DT]
    sub = max(int(params[P_SUBSTEPS]), 1)
    iters = max(int(params[P_ITERATIONS]), 1)
    h_t = dt / sub
    wr = params[P_WHEEL_RADIUS]
    wb = params[P_WHEEL_SEP]
    lim = params[P_MAX_WHEEL]
    r = params[P_ROBOT_RADIUS]
    h = params[P_CUBE_HALF]
    inv_mr = 1.0 / params[P_ROBOT_MASS]
    inv_mc = 1.0 / params[P_CUBE_MASS]
    inv_ic = 1.0 / (params[P_CUBE_MASS] * (2.0 * h) * (2.0 * h) / 6.0)
    inv_ir = 2.0 / (params[P_ROBOT_MASS] * r * r)
    mu = params[P_CONTACT_MU]
    dv = params[P_MU] * params[P_GRAVITY] * h_t       # speed removed by floor friction per sub-step
    dw = dv / h                                       # turn rate removed per sub-step
    margin = params[P_MARGIN]
    w_cap = params[P_SPIN_CAP]
    slop = params[P_SLOP]
    hold = params[P_ROBOT_HOLD]
    total = n + m
    for i in range(n):  # the arc of each sub-step: chord length and the rotations (4 trig per robot)
        s0 = min(max(wheels[i, 0], -lim), lim)
        s1 = min(max(wheels[i, 1], -lim), lim)
        vi = 0.5 * wr * (s0 + s1)
        om[i] = wr * (s0 - s1) / wb
        half = 0.5 * om[i] * h_t
        sh = math.sin(half)
        ch = math.cos(half)
        sinc = sh / half if abs(half) > SINC else 1.0 - half * half / 6.0
        arc[i, 0] = vi * h_t * sinc
        arc[i, 1] = ch
        arc[i, 2] = sh
        arc[i, 3] = ch * ch - sh * sh
        arc[i, 4] = 2.0 * sh * ch
        arc[i, 5] = math.cos(rob[i, 2])
        arc[i, 6] = math.sin(rob[i, 2])
    for _ in range(sub):
        for i in range(n):  # robots: the chord of the exact arc, ``v h sinc(omega h / 2)`` at mid-heading
            r0[i, 0] = rob[i, 0]
            r0[i, 1] = rob[i, 1]
            r0[i, 2] = rob[i, 2]
            rs[i, 0] = rob[i, 0]
            rs[i, 1] = rob[i, 1]
            rs[i, 2] = rob[i, 2]
            c = arc[i, 5]
            s = arc[i, 6]
            rob[i, 0] += arc[i, 0] * (c * arc[i, 1] - s * arc[i, 2])
            rob[i, 1] += arc[i, 0] * (s * arc[i, 1] + c * arc[i, 2])
            rob[i, 2] += om[i] * h_t
            arc[i, 5] = c * arc[i, 3] - s * arc[i, 4]
            arc[i, 6] = s * arc[i, 3] + c * arc[i, 4]
        for k in range(m):  # free cubes: Coulomb floor friction, then move
            if holder[k] >= 0:
                continue
            sp = math.sqrt(vel[k, 0] * vel[k, 0] + vel[k, 1] * vel[k, 1])
            if sp <= dv:
                vel[k, 0] = 0.0
                vel[k, 1] = 0.0
            else:
                f = (sp - dv) / sp
                vel[k, 0] *= f
                vel[k, 1] *= f
            w = vel[k, 2]
            if abs(w) <= dw:
                vel[k, 2] = 0.0
            elif w > 0.0:
                vel[k, 2] = w - dw
            else:
                vel[k, 2] = w + dw
            old[k, 0] = cub[k, 0]
            old[k, 1] = cub[k, 1]
            old[k, 2] = cub[k, 2]
            cs[k, 0] = cub[k, 0]
            cs[k, 1] = cub[k, 1]
            cs[k, 2] = cub[k, 2]
            cub[k, 0] += vel[k, 0] * h_t
            cub[k, 1] += vel[k, 1] * h_t
            cub[k, 2] += vel[k, 2] * h_t
        count = bounds(rob, cub, holder, r, h, margin, ids, lo_x, hi_x, lo_y, hi_y)
        npairs = broad_phase(count, ids, lo_x, hi_x, lo_y, hi_y, total, keys, order)
        while npairs < 0:  # more candidate pairs than keys holds (dense piles only)
            keys = np.empty(2 * keys.shape[0] + 1, dtype=np.int64)
            tgt = np.empty(keys.shape[0])
            bud = np.empty(keys.shape[0])
            npairs = broad_phase(count, ids, lo_x, hi_x, lo_y, hi_y, total, keys, order)
        nwc = wall_candidates(rob, cub, holder, wbox, r, h, WALL_MARGIN * margin, wkeys)
        for q in range(npairs):  # target depths: measured at each candidate's first overlap (a loop,
            tgt[q] = np.nan      # not a slice: a view costs two atomic reference counts)
        for q in range(nwc):
            wtgt[q] = np.nan
        for _it in range(iters):
            moved = False
            for q in range(npairs):
                a = keys[q] // total
                b = keys[q] - a * total
                if solve_pair(a, b, n, rob, r0, cub, old, rs, cs, q, tgt, bud, r, h, inv_mr, inv_ir, inv_mc,
                               inv_ic, mu, slop, beta, hold):
                    moved = True
            if solve_walls(wkeys, nwc, n, rob, r0, cub, old, rs, cs, wtgt, wbud, walls, r, h, inv_mr, inv_ir,
                            inv_mc, inv_ic, mu, slop, beta):
                moved = True
            if not moved:
                break
        for i in range(n):  # a robot that contacts turned: its arc's heading from its new angle
            if rob[i, 2] != r0[i, 2] + om[i] * h_t:
                arc[i, 5] = math.cos(rob[i, 2])
                arc[i, 6] = math.sin(rob[i, 2])
        for k in range(m):  # velocity = displacement over the sub-step less the bias (old holds it)
            if holder[k] >= 0:
                continue
            vel[k, 0] = (cub[k, 0] - old[k, 0]) / h_t
            vel[k, 1] = (cub[k, 1] - old[k, 1]) / h_t
            w = (cub[k, 2] - old[k, 2]) / h_t
            vel[k, 2] = min(max(w, -w_cap), w_cap)
            cub[k, 2] = wrap_theta(cub[k, 2])
    for i in range(n):
        rob[i, 2] = wrap_theta(rob[i, 2])
    for i in range(n):
        c = carried[i]
        if c >= 0:
            cub[c, 0] = rob[i, 0]
            cub[c, 1] = rob[i, 1]
            cub[c, 2] = rob[i, 2]


@nb.njit(cache=True)
def step_worlds(robots, cubes, cube_vel, carried, holder, wheels, walls, params):
    """Advance ``B`` worlds by ``params[P_DT]`` s in place (module docstring: shapes, units, the model).

    ``robots`` ``(B, N, 3)``, ``cubes`` ``(B, M, 3)``, ``cube_vel`` ``(B, M, 3)``, ``carried`` ``(B, N)``,
    ``holder`` ``(B, M)``, ``wheels`` ``(B, N, 2)`` rad/s, ``walls`` ``(W, 5)``, ``params``
    ``(NUM_PARAMS,)`` from :func:`make_params`.
    """
    nw = robots.shape[0]
    n = robots.shape[1]
    m = cubes.shape[1]
    arc = np.empty((n, 7))
    om = np.empty(n)
    r0 = np.empty((n, 3))
    old = np.empty((m, 3))
    rs = np.empty((n, 3))
    cs = np.empty((m, 3))
    ids = np.empty(n + m, dtype=np.int64)
    lo_x = np.empty(n + m)
    hi_x = np.empty(n + m)
    lo_y = np.empty(n + m)
    hi_y = np.empty(n + m)
    keys = np.empty(4 * (n + m) + 8, dtype=np.int64)
    order = np.empty(n + m, dtype=np.int64)
    tgt = np.empty(keys.shape[0])
    bud = np.empty(keys.shape[0])
    # share of an overlap found at a sub-step's start corrected per sub-step: 1 - collision_bias^h
    beta = 1.0 - params[P_COLLISION_BIAS] ** (params[P_DT] / max(int(params[P_SUBSTEPS]), 1))
    wbox = wall_boxes(walls)
    wkeys = np.empty((n + m) * walls.shape[0], dtype=np.int64)
    wtgt = np.empty(wkeys.shape[0])
    wbud = np.empty(wkeys.shape[0])
    # Views without reference counts (backends.nrt): borrowed inside the loop, where every array's own
    # variable is live (the arguments outlive the call, the scratch arrays the loop).
    for b in range(nw):
        _step_world(borrow(robots)[b], borrow(cubes)[b], borrow(cube_vel)[b], borrow(carried)[b],
                    borrow(holder)[b], borrow(wheels)[b], borrow(walls), borrow(params), beta, borrow(arc),
                    borrow(om), borrow(r0), borrow(old), borrow(rs), borrow(cs), borrow(ids), borrow(lo_x),
                    borrow(hi_x), borrow(lo_y), borrow(hi_y), borrow(keys), borrow(order), borrow(tgt),
                    borrow(bud), borrow(wbox), borrow(wkeys), borrow(wtgt), borrow(wbud))


@nb.njit(cache=True)
def sync_carried(robots, cubes, carried):
    """Carried cubes to their carriers' poses, in every world: ``cubes[b, carried[b, i]] = robots[b, i]``."""
    for b in range(robots.shape[0]):
        for i in range(robots.shape[1]):
            c = carried[b, i]
            if c >= 0:
                cubes[b, c, 0] = robots[b, i, 0]
                cubes[b, c, 1] = robots[b, i, 1]
                cubes[b, c, 2] = robots[b, i, 2]


@nb.njit(cache=True)
def grasp_world(robots, cubes, cube_vel, carried, holder, params, b, robot, cube):
    """In world ``b``: attach ``cube`` to ``robot`` if the robot carries nothing, the cube is free and the
    centres are at most ``params[P_REACH]`` apart; True on success (the cube then sits at the robot's pose,
    at rest, out of contacts and rays)."""
    if carried[b, robot] >= 0 or holder[b, cube] >= 0:
        return False
    dx = cubes[b, cube, 0] - robots[b, robot, 0]
    dy = cubes[b, cube, 1] - robots[b, robot, 1]
    if math.hypot(dx, dy) > params[P_REACH]:
        return False
    carried[b, robot] = cube
    holder[b, cube] = robot
    cube_vel[b, cube, 0] = 0.0
    cube_vel[b, cube, 1] = 0.0
    cube_vel[b, cube, 2] = 0.0
    cubes[b, cube, 0] = robots[b, robot, 0]
    cubes[b, cube, 1] = robots[b, robot, 1]
    cubes[b, cube, 2] = robots[b, robot, 2]
    return True


@nb.njit(cache=True)
def release_world(robots, cubes, cube_vel, carried, holder, b, robot, x, y, theta):
    """In world ``b``: put the cube ``robot`` carries (none: nothing happens) at ``[x, y, theta]`` (theta
    wrapped), at rest; it takes part in contacts again from the next step."""
    c = carried[b, robot]
    if c < 0:
        return
    carried[b, robot] = -1
    holder[b, c] = -1
    cubes[b, c, 0] = x
    cubes[b, c, 1] = y
    cubes[b, c, 2] = wrap_theta(theta)
    cube_vel[b, c, 0] = 0.0
    cube_vel[b, c, 1] = 0.0
    cube_vel[b, c, 2] = 0.0


# -- numba's on-disk cache ---------------------------------------------------------------------------------
#: package-relative sources whose compiled code or constants the cached kernels of this module and of
#: :mod:`backends.numba2d.solver` contain (numba keys each cache by its own file only)
DEPENDENCIES = ("backends/nrt.py", "backends/numba2d/params.py", "backends/numba2d/contacts.py",
                "backends/numba2d/solver.py", "backends/numba2d/step.py", "backends/geometry.py")


def _refresh_cache() -> None:
    """Drop the cached machine code of this module's and :mod:`~backends.numba2d.solver`'s kernels when
    one of :data:`DEPENDENCIES` changed since it was compiled (:func:`backends.numba_cache.refresh_cache`,
    stamp ``numba2d.dependencies.sha1``)."""
    from backends.numba2d import solver

    dispatchers = [obj for module in (solver, __import__(__name__, fromlist=["_"]))
                   for obj in vars(module).values() if isinstance(obj, nb.core.registry.CPUDispatcher)]
    dispatchers.sort(key=lambda d: d is not step_worlds)  # step_worlds's cache directory holds the stamp
    refresh_cache(dispatchers, DEPENDENCIES, "numba2d.dependencies.sha1")


_refresh_cache()
