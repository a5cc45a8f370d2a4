"""numba 2D world: B worlds of differential-drive discs, sliding square cubes and capsule walls, one call.

The same bodies and semantics as :mod:`backends.pymunk2d` (``drive="velocity"``), written as plain
``@njit`` functions over arrays with a leading world axis, so that one call steps ``B`` worlds and a
whole-episode numba kernel can call the step itself. The model (docs/numba2d.md):

* **Robots** are discs of ``robot_radius`` and mass ``robot_mass``. Each sub-step of ``h = dt / substeps``
  a robot moves along the exact unicycle arc of its commanded ``v = r (w_r + w_l) / 2``,
  ``omega = r (w_r - w_l) / b`` (wheel speeds clipped to ``+-max_wheel``; the arc of
  :func:`backends.kinematic.unicycle_step`), then contacts push it. Arcs at constant ``v, omega`` compose,
  so a robot that touches nothing lands on the kinematic reference whatever ``substeps`` is. The command
  is re-applied every sub-step (a robot pushed aside does not keep the push as velocity), as pymunk2d
  re-sets the chord velocity every step.
* **Cubes** are squares of half side ``cube_half`` and mass ``cube_mass`` with velocity
  ``[vx, vy, omega]``. Each sub-step Coulomb floor friction removes at most ``mu g h`` from the speed
  ``|(vx, vy)|`` and at most ``(mu g / cube_half) h`` from ``|omega|`` (force limit ``mu m g`` and torque
  limit ``mu m g side / 3`` over the square's moment ``m side^2 / 6``: pymunk2d's friction joints), then
  the cube moves ``x += v h``, ``theta += omega h``. A cube given speed ``v0`` stops after
  ``h sum_k (v0 - k mu g h) -> v0^2 / (2 mu g)``.
* **Walls** are static capsules ``[x0, y0, x1, y1, radius]``.
* **Contacts** (robot-robot, robot-cube, cube-cube, robot-wall, cube-wall) are resolved by projection
  (position-based dynamics, Gauss-Seidel): after the sub-step's motion, each overlapping pair is moved
  apart along its contact normal by the overlap, shared by inverse mass (with the cube's rotation through
  ``(r x n)^2 / I`` at the contact point, ``I = m side^2 / 6``); walls are infinitely heavy and come last
  in each sweep, so no body ends a sweep inside a wall it touches. Up to ``iterations`` sweeps, stopping
  early when a sweep moves nothing (a cube is corrected against a wall up to 4 times per sweep: its
  rotation's share is linearised). A cube's velocity is then its displacement over the sub-step
  (contacts are inelastic), its turn rate capped at ``spin_cap * v_max / cube_half``. After each
  contact's normal correction, Coulomb contact friction (``contact_friction``, 0.2: calibrated to
  pymunk2d's 0.3) undoes the contact points' tangential slip up to ``mu`` times the correction, turning
  robots through their disc moment ``m R^2 / 2`` as pymunk2d's friction does. Pairs come from a
  sort-and-sweep broad phase on x (bounding boxes grown by ``margin``), so the pair loops grow with the
  number of neighbours, not ``N^2``.
* **Grasp / release** (the Backend contract): a carried cube sits at its carrier's pose, takes no part in
  contacts or friction, and is invisible to rays (``holder >= 0``); release puts it at a pose, at rest.

Compiled interface
------------------
State (``B`` worlds, ``N`` robots and ``M`` cubes per world, ``W`` walls shared; config units, s, rad,
kg; theta wrapped to (-pi, pi] after every step)::

    robots   (B, N, 3) float64  robot poses [x, y, theta]                       (in/out)
    cubes    (B, M, 3) float64  cube poses [x, y, theta]; carried: the carrier's (in/out)
    cube_vel (B, M, 3) float64  cube velocities [vx, vy, omega], units/s, rad/s (in/out)
    carried  (B, N)    int64    cube carried by each robot, -1 none             (in/out)
    holder   (B, M)    int64    robot carrying each cube, -1 none (the inverse) (in/out)
    wheels   (B, N, 2) float64  wheel speeds [right, left], rad/s               (in)
    walls    (W, 5)    float64  capsules [x0, y0, x1, y1, radius]               (in)
    params   (NUM_PARAMS,) float64, from make_params(); indices P_* below        (in)

Functions (all ``@njit(cache=True)``, callable from other numba code)::

    step_worlds(robots, cubes, cube_vel, carried, holder, wheels, walls, params) -> None
        advance every world by params[P_DT] seconds, in place.
    grasp_world(robots, cubes, cube_vel, carried, holder, params, b, robot, cube) -> bool
        in world b: attach cube to robot if both are free and |cube - robot| <= params[P_REACH].
    release_world(robots, cubes, cube_vel, carried, holder, b, robot, x, y, theta) -> None
        in world b: put the cube robot carries (if any) at [x, y, theta], at rest.
    sync_carried(robots, cubes, carried) -> None
        carried cubes to their carriers' poses (step_worlds and grasp_world do it themselves).

``step_worlds_ref`` is the plain-numpy twin of ``step_worlds`` (tests bind them bit for bit, per step).
One world of it is :class:`Numba2DBackend` (registry name ``numba2d``); :meth:`Numba2DBackend.join_batch`
binds ``B`` of them to shared arrays so that :class:`swarm2d.batch.WorldBatch` steps all with one call.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from backends import _rays
from backends.base import FloatArray, IntArray, RayHits, RobotSpec, as_poses, check_index, wrap_angle
from backends.kinematic import _ray_shapes, _wrap

# -- parameters -----------------------------------------------------------------------------------------
P_DT = 0             #: physics step, s
P_WHEEL_RADIUS = 1   #: wheel radius r, units
P_WHEEL_SEP = 2      #: wheel separation b, units
P_MAX_WHEEL = 3      #: wheel speed limit, rad/s
P_ROBOT_RADIUS = 4   #: robot disc radius, units
P_ROBOT_MASS = 5     #: robot mass, kg
P_CUBE_HALF = 6      #: cube half side, units
P_CUBE_MASS = 7      #: cube mass, kg
P_MU = 8             #: cube floor friction coefficient
P_GRAVITY = 9        #: floor-normal gravity, units/s^2 (friction limits only)
P_SUBSTEPS = 10      #: sub-steps per step (a whole number)
P_ITERATIONS = 11    #: most projection sweeps per sub-step (a whole number)
P_MARGIN = 12        #: broad-phase growth of the bounding boxes, units
P_REACH = 13         #: grasp reach (centre to centre), units
P_SPIN_CAP = 14      #: largest cube turn rate a sub-step's contacts leave, rad/s
P_CONTACT_MU = 15    #: Coulomb friction between touching shapes (all contacts)
P_COLLISION_BIAS = 16  #: fraction of an overlap found at a sub-step's start left after 1 s (Chipmunk's)
P_SLOP = 17          #: overlap (units) an overlap found at a sub-step's start is corrected down to
NUM_PARAMS = 18

#: two incident corners whose depths differ by less than this (units) touch together (a face contact)
_TIE = 1e-9
_TINY = 1e-12
#: the broad phase sorts up to this many bodies (or pairs) by insertion, more with numpy's sort
_INSERTION = 48
#: wall candidates take bodies within this many broad-phase margins: a body pushed through a crowd
#: during the sweeps must not reach a wall it was not paired with (1 margin let a robot 0.016 in)
_WALL_MARGIN = 4.0
#: most corrections of one cube against one wall per sweep (each re-measures the contact)
_WALL_REPEATS = 4
#: below this half turn per sub-step (rad), sinc(x) = 1 - x^2 / 6 (error < 1e-17)
_SINC = 1e-4


def make_params(dt: float = 0.02, spec: RobotSpec | None = None, cube_side: float = 0.2,
                cube_mass: float = 0.1, cube_friction: float = 0.5, gravity: float = 9.81,
                substeps: int = 1, iterations: int = 4, margin: float = 0.02,
                spin_cap: float = 1.0, contact_friction: float = 0.2, collision_bias: float = 1e-30,
                collision_slop: float = 1e-3) -> FloatArray:
    """The ``(NUM_PARAMS,)`` parameter array of :func:`step_worlds` (indices ``P_*``).

    ``spin_cap``: the cube turn-rate cap in units of ``v_max / half_side`` (a cube's edge moving at the
    robots' top speed ``r w_max``). ``collision_bias`` and ``collision_slop``: an overlap a pair already
    had at a sub-step's start (a drop onto a body, a teleport) is position error, not momentum: each
    sub-step of ``h`` corrects the fraction ``1 - collision_bias^h`` of its depth beyond
    ``collision_slop``, and that correction is kept out of the velocities (Chipmunk's bias velocity; the
    defaults are pymunk2d's settings); see docs/numba2d.md.
    """
    spec = spec or RobotSpec()
    p = np.zeros(NUM_PARAMS)
    p[P_DT] = dt
    p[P_WHEEL_RADIUS] = spec.wheel_radius
    p[P_WHEEL_SEP] = spec.wheel_separation
    p[P_MAX_WHEEL] = spec.max_wheel_speed_rad_s
    p[P_ROBOT_RADIUS] = spec.radius
    p[P_ROBOT_MASS] = spec.mass
    p[P_CUBE_HALF] = 0.5 * cube_side
    p[P_CUBE_MASS] = cube_mass
    p[P_MU] = cube_friction
    p[P_GRAVITY] = gravity
    p[P_SUBSTEPS] = int(substeps)
    p[P_ITERATIONS] = int(iterations)
    p[P_MARGIN] = margin
    p[P_REACH] = spec.grasp_reach
    p[P_SPIN_CAP] = spin_cap * spec.wheel_radius * spec.max_wheel_speed_rad_s / (0.5 * cube_side)
    p[P_CONTACT_MU] = contact_friction
    p[P_COLLISION_BIAS] = collision_bias
    p[P_SLOP] = collision_slop
    return p


# -- narrow phase: penetration depth, normal and contact point of each shape pair ------------------------
@nb.njit(cache=True, inline="always")
def _cross(ax, ay, bx, by):
    return ax * by - ay * bx


@nb.njit(cache=True)
def disc_disc(x1, y1, x2, y2, r1, r2):
    """``(depth, nx, ny)``: overlap of two discs and the unit normal from disc 1 to disc 2 (depth <= 0:
    apart). Coincident centres separate along +x."""
    dx = x2 - x1
    dy = y2 - y1
    d = math.sqrt(dx * dx + dy * dy)
    depth = r1 + r2 - d
    if d > _TINY:
        return depth, dx / d, dy / d
    return depth, 1.0, 0.0


@nb.njit(cache=True)
def disc_box(x, y, r, bx, by, c, s, h):
    """``(depth, nx, ny, px, py)`` of a disc (centre ``x, y``, radius ``r``) against a square box (centre
    ``bx, by``, angle with cosine ``c`` and sine ``s``, half side ``h``): overlap, the unit normal from the
    box to the disc, and the contact point on the box's surface (world frame). A centre inside the box
    leaves through the nearest face."""
    rx = x - bx
    ry = y - by
    lx = c * rx + s * ry          # disc centre in the box frame
    ly = -s * rx + c * ry
    qx = min(max(lx, -h), h)
    qy = min(max(ly, -h), h)
    ex = lx - qx
    ey = ly - qy
    d2 = ex * ex + ey * ey
    if d2 > 0.0:
        d = math.sqrt(d2)
        nlx = ex / d
        nly = ey / d
        depth = r - d
    else:  # centre inside: the nearest face
        gx = h - abs(lx)
        gy = h - abs(ly)
        if gx <= gy:
            nlx = 1.0 if lx >= 0.0 else -1.0
            nly = 0.0
            qx = nlx * h
            depth = r + gx
        else:
            nlx = 0.0
            nly = 1.0 if ly >= 0.0 else -1.0
            qy = nly * h
            depth = r + gy
    return (depth, c * nlx - s * nly, s * nlx + c * nly, bx + c * qx - s * qy, by + s * qx + c * qy)


@nb.njit(cache=True, inline="always")
def _corner(k, bx, by, c, s, h):
    """Corner ``k`` (0..3, counter-clockwise from (+h, +h)) of a box, world frame."""
    u = h if (k == 0 or k == 3) else -h
    v = h if k < 2 else -h
    return bx + c * u - s * v, by + s * u + c * v


@nb.njit(cache=True)
def box_box(ax, ay, ac, as_, bx, by, bc, bs, h):
    """``(depth, nx, ny, px, py)`` of two square boxes of half side ``h`` (separating axis test over the
    four face normals): the least overlap, the unit normal from box A to box B along that axis, and the
    contact point: the incident box's deepest corner, or for a face against a face (two corners within
    ``_TIE``) the middle of the incident face clipped to the reference face."""
    dx = bx - ax
    dy = by - ay
    best = math.inf
    bnx = 1.0
    bny = 0.0
    ref = 0
    for k in range(4):
        if k == 0:
            ux, uy, own = ac, as_, 0
        elif k == 1:
            ux, uy, own = -as_, ac, 0
        elif k == 2:
            ux, uy, own = bc, bs, 1
        else:
            ux, uy, own = -bs, bc, 1
        if own == 0:  # extent of the other box along u
            ext = h + h * (abs(ux * bc + uy * bs) + abs(-ux * bs + uy * bc))
        else:
            ext = h + h * (abs(ux * ac + uy * as_) + abs(-ux * as_ + uy * ac))
        dd = dx * ux + dy * uy
        ov = ext - abs(dd)
        if ov < best:
            best = ov
            sg = 1.0 if dd >= 0.0 else -1.0
            bnx = sg * ux
            bny = sg * uy
            ref = own
        if ov <= 0.0:
            return ov, bnx, bny, 0.0, 0.0
    # incident box: the one whose corner dips into the reference face
    if ref == 0:   # reference A, incident B: B's corners least far along +n
        ix, iy, ic, is_ = bx, by, bc, bs
        rx, ry = ax, ay
        sgn = 1.0
    else:          # reference B, incident A: A's corners farthest along +n (least along -n)
        ix, iy, ic, is_ = ax, ay, ac, as_
        rx, ry = bx, by
        sgn = -1.0
    low = math.inf
    p1x = p1y = 0.0
    for k in range(4):
        qx, qy = _corner(k, ix, iy, ic, is_, h)
        proj = sgn * (qx * bnx + qy * bny)
        if proj < low:
            low = proj
            p1x, p1y = qx, qy
    # a second corner as deep (face against face)?
    second = False
    p2x = p2y = 0.0
    for k in range(4):
        qx, qy = _corner(k, ix, iy, ic, is_, h)
        if qx == p1x and qy == p1y:
            continue
        if sgn * (qx * bnx + qy * bny) - low <= _TIE:
            second = True
            p2x, p2y = qx, qy
    if not second:
        return best, bnx, bny, p1x, p1y
    tx = -bny
    ty = bnx
    s1 = (p1x - rx) * tx + (p1y - ry) * ty
    s2 = (p2x - rx) * tx + (p2y - ry) * ty
    lo = max(min(s1, s2), -h)
    hi = min(max(s1, s2), h)
    sm = 0.5 * (lo + hi)
    dn = 0.5 * ((p1x + p2x - 2.0 * rx) * bnx + (p1y + p2y - 2.0 * ry) * bny)
    return best, bnx, bny, rx + tx * sm + bnx * dn, ry + ty * sm + bny * dn


@nb.njit(cache=True)
def disc_capsule(x, y, r, x0, y0, x1, y1, rw):
    """``(depth, nx, ny)`` of a disc against a capsule (segment ``(x0, y0)-(x1, y1)``, radius ``rw``): the
    overlap and the unit normal from the segment to the disc (a centre on the segment leaves along the
    segment's left normal)."""
    ex = x1 - x0
    ey = y1 - y0
    ll = ex * ex + ey * ey
    u = 0.0
    if ll > 0.0:
        u = min(max(((x - x0) * ex + (y - y0) * ey) / ll, 0.0), 1.0)
    dx = x - (x0 + u * ex)
    dy = y - (y0 + u * ey)
    d = math.sqrt(dx * dx + dy * dy)
    depth = r + rw - d
    if d > _TINY:
        return depth, dx / d, dy / d
    if ll > 0.0:
        sl = math.sqrt(ll)
        return depth, -ey / sl, ex / sl
    return depth, 1.0, 0.0


@nb.njit(cache=True)
def box_capsule(bx, by, c, s, h, x0, y0, x1, y1, rw):
    """``(depth, nx, ny, px, py)`` of a square box against a capsule: overlap, unit normal from the capsule
    to the box, contact point on the box (world frame).

    Shallow contacts (the segment outside the box) use the closest points (a corner against the segment,
    or a segment end against the box; two corners equally close give the middle of their face); a segment
    that crosses the box separates along the least-overlap axis of {box x, box y, segment normal}.
    """
    # segment in the box frame
    ax_ = c * (x0 - bx) + s * (y0 - by)
    ay_ = -s * (x0 - bx) + c * (y0 - by)
    bx_ = c * (x1 - bx) + s * (y1 - by)
    by_ = -s * (x1 - bx) + c * (y1 - by)
    ex = bx_ - ax_
    ey = by_ - ay_
    ll = ex * ex + ey * ey
    # does the segment cross the box? (slab test on t in [0, 1])
    t0 = 0.0
    t1 = 1.0
    crosses = True
    for k in range(2):
        p = ax_ if k == 0 else ay_
        q = ex if k == 0 else ey
        if abs(q) < _TINY:
            if abs(p) > h:
                crosses = False
                break
        else:
            ta = (-h - p) / q
            tb = (h - p) / q
            if ta > tb:
                ta, tb = tb, ta
            t0 = max(t0, ta)
            t1 = min(t1, tb)
            if t0 > t1:
                crosses = False
                break
    if not crosses:
        best = math.inf
        nlx = 1.0
        nly = 0.0
        plx = 0.0
        ply = 0.0
        tie = False
        p2x = 0.0
        p2y = 0.0
        for k in range(4):  # corners against the segment
            ux = h if (k == 0 or k == 3) else -h
            uy = h if k < 2 else -h
            u = 0.0
            if ll > 0.0:
                u = min(max(((ux - ax_) * ex + (uy - ay_) * ey) / ll, 0.0), 1.0)
            dx = ux - (ax_ + u * ex)
            dy = uy - (ay_ + u * ey)
            d = math.sqrt(dx * dx + dy * dy)
            if d < best - _TIE:
                best = d
                nlx = dx / d if d > _TINY else 0.0
                nly = dy / d if d > _TINY else 0.0
                plx = ux
                ply = uy
                tie = False
            elif d <= best + _TIE:
                tie = True
                p2x = ux
                p2y = uy
        for k in range(2):  # segment ends against the box
            px = ax_ if k == 0 else bx_
            py = ay_ if k == 0 else by_
            qx = min(max(px, -h), h)
            qy = min(max(py, -h), h)
            dx = qx - px
            dy = qy - py
            d = math.sqrt(dx * dx + dy * dy)
            if d < best - _TIE:
                best = d
                nlx = dx / d if d > _TINY else 0.0
                nly = dy / d if d > _TINY else 0.0
                plx = qx
                ply = qy
                tie = False
        if tie:
            plx = 0.5 * (plx + p2x)
            ply = 0.5 * (ply + p2y)
        depth = rw - best
    else:
        # deep: least overlap over the box axes and the segment normal
        mx = 0.5 * (ax_ + bx_)
        my = 0.5 * (ay_ + by_)
        sl = math.sqrt(ll) if ll > 0.0 else 1.0
        depth = math.inf
        nlx = 1.0
        nly = 0.0
        for k in range(3):
            if k == 0:
                ux, uy = 1.0, 0.0
            elif k == 1:
                ux, uy = 0.0, 1.0
            else:
                if ll <= 0.0:
                    continue
                ux, uy = -ey / sl, ex / sl
            dd = -(mx * ux + my * uy)  # box centre (origin) minus segment middle, along u
            ov = h * (abs(ux) + abs(uy)) + 0.5 * abs(ex * ux + ey * uy) + rw - abs(dd)
            if ov < depth:
                depth = ov
                sg = 1.0 if dd >= 0.0 else -1.0
                nlx = sg * ux
                nly = sg * uy
        low = math.inf
        plx = ply = 0.0
        for k in range(4):  # the box's deepest corner (along -n)
            ux = h if (k == 0 or k == 3) else -h
            uy = h if k < 2 else -h
            proj = ux * nlx + uy * nly
            if proj < low - _TIE:
                low = proj
                plx = ux
                ply = uy
            elif proj <= low + _TIE:
                plx = 0.5 * (plx + ux)
                ply = 0.5 * (ply + uy)
    return (depth, c * nlx - s * nly, s * nlx + c * nly, bx + c * plx - s * ply, by + s * plx + c * ply)


# -- the solver ------------------------------------------------------------------------------------------
@nb.njit(cache=True, inline="always")
def _target(d0, slop, beta):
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
def _push_box(cub, ref, k, nx, ny, px, py, depth, bias, w_other, inv_m, inv_i):
    """Move box ``k`` by its share of ``depth`` along ``n`` (applied at ``p``) against a body of inverse
    mass ``w_other``, and its reference pose ``ref[k]`` by its share of ``bias`` (``<= depth``: the part
    that is not momentum); returns the multipliers ``(lam, lam_bias)`` (the other body moves
    ``-lam n w``, its reference ``-lam_bias n w``)."""
    rx = px - cub[k, 0]
    ry = py - cub[k, 1]
    rn = _cross(rx, ry, nx, ny)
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
def _friction(a, b, n, rob, r0, cub, old, px, py, nx, ny, depth, mu, inv_mr, inv_ir, inv_mc, inv_ic):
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
def _solve_pair(a, b, n, rob, r0, cub, old, rs, cs, q, tgt, bud, r, h, inv_mr, inv_ir, inv_mc, inv_ic, mu,
                slop, beta):
    """Project bodies ``a < b`` (robots ``0..n-1``, cubes ``n + k``; candidate ``q``) down to their target
    depth (:func:`_target`, from the sub-step's start poses ``rs`` / ``cs`` at the pair's first overlap;
    ``tgt[q]`` NaN until then, ``bud[q]`` the bias left), the bias part also moving the reference poses
    ``r0`` / ``old``; then contact friction (:func:`_friction`) on the rest. True if they were corrected."""
    if b < n:  # robot - robot
        depth, nx, ny = disc_disc(rob[a, 0], rob[a, 1], rob[b, 0], rob[b, 1], r, r)
        if depth <= 0.0:
            return False
        if tgt[q] != tgt[q]:
            tgt[q], bud[q] = _target(disc_disc(rs[a, 0], rs[a, 1], rs[b, 0], rs[b, 1], r, r)[0], slop, beta)
        corr = depth - tgt[q]
        if corr <= 0.0:
            return False
        bias = min(corr, bud[q])
        bud[q] -= bias
        half = 0.5 * corr
        rob[a, 0] -= half * nx
        rob[a, 1] -= half * ny
        rob[b, 0] += half * nx
        rob[b, 1] += half * ny
        if bias > 0.0:
            hb = 0.5 * bias
            r0[a, 0] -= hb * nx
            r0[a, 1] -= hb * ny
            r0[b, 0] += hb * nx
            r0[b, 1] += hb * ny
        if mu > 0.0:
            _friction(a, b, n, rob, r0, cub, old, rob[a, 0] + r * nx, rob[a, 1] + r * ny, nx, ny, corr - bias,
                      mu, inv_mr, inv_ir, inv_mc, inv_ic)
        return True
    cb = b - n
    cbc = math.cos(cub[cb, 2])
    cbs = math.sin(cub[cb, 2])
    if a < n:  # robot a - cube b; n from the cube to the robot
        depth, nx, ny, px, py = disc_box(rob[a, 0], rob[a, 1], r, cub[cb, 0], cub[cb, 1], cbc, cbs, h)
        if depth <= 0.0:
            return False
        if tgt[q] != tgt[q]:
            tgt[q], bud[q] = _target(disc_box(rs[a, 0], rs[a, 1], r, cs[cb, 0], cs[cb, 1], math.cos(cs[cb, 2]),
                                              math.sin(cs[cb, 2]), h)[0], slop, beta)
        corr = depth - tgt[q]
        if corr <= 0.0:
            return False
        bias = min(corr, bud[q])
        bud[q] -= bias
        lam, lb = _push_box(cub, old, cb, -nx, -ny, px, py, corr, bias, inv_mr, inv_mc, inv_ic)
        rob[a, 0] += lam * inv_mr * nx
        rob[a, 1] += lam * inv_mr * ny
        if lb > 0.0:
            r0[a, 0] += lb * inv_mr * nx
            r0[a, 1] += lb * inv_mr * ny
        if mu > 0.0:  # cube first: the normal from the cube to the robot
            _friction(b, a, n, rob, r0, cub, old, rob[a, 0] - r * nx, rob[a, 1] - r * ny, nx, ny, corr - bias,
                      mu, inv_mr, inv_ir, inv_mc, inv_ic)
        return True
    ca = a - n
    cac = math.cos(cub[ca, 2])
    cas = math.sin(cub[ca, 2])
    depth, nx, ny, px, py = box_box(cub[ca, 0], cub[ca, 1], cac, cas, cub[cb, 0], cub[cb, 1], cbc, cbs, h)
    if depth <= 0.0:
        return False
    if tgt[q] != tgt[q]:
        tgt[q], bud[q] = _target(box_box(cs[ca, 0], cs[ca, 1], math.cos(cs[ca, 2]), math.sin(cs[ca, 2]),
                                         cs[cb, 0], cs[cb, 1], math.cos(cs[cb, 2]), math.sin(cs[cb, 2]), h)[0],
                                 slop, beta)
    corr = depth - tgt[q]
    if corr <= 0.0:
        return False
    bias = min(corr, bud[q])
    bud[q] -= bias
    rax = px - cub[ca, 0]
    ray = py - cub[ca, 1]
    rbx = px - cub[cb, 0]
    rby = py - cub[cb, 1]
    ran = _cross(rax, ray, nx, ny)
    rbn = _cross(rbx, rby, nx, ny)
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
        _friction(a, b, n, rob, r0, cub, old, px, py, nx, ny, corr - bias, mu, inv_mr, inv_ir, inv_mc, inv_ic)
    return True


@nb.njit(cache=True)
def _wall_boxes(walls):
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
def _wall_candidates(rob, cub, holder, wbox, r, h, margin, out):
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
def _solve_walls(keys, count, n, rob, r0, cub, old, rs, cs, tgt, bud, walls, r, h, inv_mr, inv_ir, inv_mc,
                 inv_ic, mu, slop, beta):
    """Project each body of the wall candidates ``keys[:count]`` (:func:`_wall_candidates`) out of its
    wall down to its target depth (as :func:`_solve_pair`; walls are immovable); True if any was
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
                tgt[q], bud[q] = _target(disc_capsule(rs[body, 0], rs[body, 1], r, walls[w, 0], walls[w, 1],
                                                      walls[w, 2], walls[w, 3], walls[w, 4])[0], slop, beta)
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
                _friction(-1, body, n, rob, r0, cub, old, rob[body, 0] - r * nx, rob[body, 1] - r * ny,
                          nx, ny, corr - bias, mu, inv_mr, inv_ir, inv_mc, inv_ic)
        else:  # a cube: repeated (the rotation's share is linearised: a deep corner needs a few)
            k = body - n
            for _rep in range(_WALL_REPEATS):
                depth, nx, ny, px, py = box_capsule(cub[k, 0], cub[k, 1], math.cos(cub[k, 2]),
                                                    math.sin(cub[k, 2]), h, walls[w, 0], walls[w, 1],
                                                    walls[w, 2], walls[w, 3], walls[w, 4])
                if depth <= 0.0:
                    break
                if tgt[q] != tgt[q]:
                    tgt[q], bud[q] = _target(box_capsule(cs[k, 0], cs[k, 1], math.cos(cs[k, 2]),
                                                         math.sin(cs[k, 2]), h, walls[w, 0], walls[w, 1],
                                                         walls[w, 2], walls[w, 3], walls[w, 4])[0], slop, beta)
                corr = depth - tgt[q]
                if corr <= 0.0:
                    break
                bias = min(corr, bud[q])
                bud[q] -= bias
                _push_box(cub, old, k, nx, ny, px, py, corr, bias, 0.0, inv_mc, inv_ic)
                moved = True
                if mu > 0.0:
                    _friction(-1, body, n, rob, r0, cub, old, px, py, nx, ny, corr - bias, mu, inv_mr, inv_ir,
                              inv_mc, inv_ic)
    return moved


@nb.njit(cache=True, inline="always")
def _bounds(rob, cub, holder, r, h, margin, ids, lo_x, hi_x, lo_y, hi_y):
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


@nb.njit(cache=True)
def _broad_phase(count, ids, lo_x, hi_x, lo_y, hi_y, total, keys, scratch_order):
    """Sort-and-sweep on x: the keys ``a * total + b`` (``a < b``) of body pairs whose boxes overlap,
    sorted ascending (the projection's order); returns ``(keys, how many)`` (``keys`` grown if full)."""
    if count > _INSERTION:
        order = np.argsort(lo_x[:count])
    else:  # insertion sort (small worlds: no allocation); the same order as argsort up to ties
        order = scratch_order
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
            if p == keys.shape[0]:  # grow (dense piles only)
                grown = np.empty(2 * keys.shape[0] + 1, dtype=np.int64)
                grown[:p] = keys[:p]
                keys = grown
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
    return keys, p


@nb.njit(cache=True, inline="always")
def _step_world(rob, cub, vel, carried, holder, wheels, walls, params, arc, om, r0, old, rs, cs, ids, lo_x,
                hi_x, lo_y, hi_y, keys, order, tgt, bud, wbox, wkeys, wtgt, wbud):
    """One world's step (see :func:`step_worlds`); the trailing arrays are scratch space."""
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
    beta = 1.0 - params[P_COLLISION_BIAS] ** h_t     # share of a start overlap corrected per sub-step
    total = n + m
    for i in range(n):  # the arc of each sub-step: chord length and the rotations (4 trig per robot)
        s0 = min(max(wheels[i, 0], -lim), lim)
        s1 = min(max(wheels[i, 1], -lim), lim)
        vi = 0.5 * wr * (s0 + s1)
        om[i] = wr * (s0 - s1) / wb
        half = 0.5 * om[i] * h_t
        sh = math.sin(half)
        ch = math.cos(half)
        sinc = sh / half if abs(half) > _SINC else 1.0 - half * half / 6.0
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
        count = _bounds(rob, cub, holder, r, h, margin, ids, lo_x, hi_x, lo_y, hi_y)
        keys, npairs = _broad_phase(count, ids, lo_x, hi_x, lo_y, hi_y, total, keys, order)
        nwc = _wall_candidates(rob, cub, holder, wbox, r, h, _WALL_MARGIN * margin, wkeys)
        if tgt.shape[0] < npairs:
            tgt = np.empty(keys.shape[0])
            bud = np.empty(keys.shape[0])
        tgt[:npairs] = np.nan  # target depths: measured at each candidate's first overlap
        wtgt[:nwc] = np.nan
        for _it in range(iters):
            moved = False
            for q in range(npairs):
                a = keys[q] // total
                b = keys[q] - a * total
                if _solve_pair(a, b, n, rob, r0, cub, old, rs, cs, q, tgt, bud, r, h, inv_mr, inv_ir, inv_mc,
                               inv_ic, mu, slop, beta):
                    moved = True
            if _solve_walls(wkeys, nwc, n, rob, r0, cub, old, rs, cs, wtgt, wbud, walls, r, h, inv_mr, inv_ir,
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
            cub[k, 2] = _wrap(cub[k, 2])
    for i in range(n):
        rob[i, 2] = _wrap(rob[i, 2])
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
    wbox = _wall_boxes(walls)
    wkeys = np.empty((n + m) * walls.shape[0], dtype=np.int64)
    wtgt = np.empty(wkeys.shape[0])
    wbud = np.empty(wkeys.shape[0])
    for b in range(nw):
        _step_world(robots[b], cubes[b], cube_vel[b], carried[b], holder[b], wheels[b], walls, params, arc,
                    om, r0, old, rs, cs, ids, lo_x, hi_x, lo_y, hi_y, keys, order, tgt, bud, wbox, wkeys, wtgt,
                    wbud)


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
    cubes[b, c, 2] = _wrap(theta)
    cube_vel[b, c, 0] = 0.0
    cube_vel[b, c, 1] = 0.0
    cube_vel[b, c, 2] = 0.0


# -- the numpy twin ---------------------------------------------------------------------------------------
def _wrap_ref(theta):
    return float(wrap_angle(theta))


def step_worlds_ref(robots, cubes, cube_vel, carried, holder, wheels, walls, params):
    """Plain-numpy twin of :func:`step_worlds`: the same model, written independently where it can be.

    Differences in the writing (not the numbers): wheel commands, arcs (:func:`backends.kinematic.
    unicycle_step`) and floor friction are vectorised numpy; the broad phase tests every pair (no sweep),
    so the twin also checks that the sweep drops no pair; the projection sweeps visit the same pairs in
    the same (ascending) order, through the narrow-phase functions run as plain Python (``py_func``; they
    are bound to analytic answers in tests/backends/test_numba2d.py).
    """
    disc_disc_py = getattr(disc_disc, "py_func", disc_disc)
    disc_box_py = getattr(disc_box, "py_func", disc_box)
    box_box_py = getattr(box_box, "py_func", box_box)
    disc_capsule_py = getattr(disc_capsule, "py_func", disc_capsule)
    box_capsule_py = getattr(box_capsule, "py_func", box_capsule)
    friction_py = getattr(_friction, "py_func", _friction)
    target_py = getattr(_target, "py_func", _target)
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
    beta = 1.0 - float(params[P_COLLISION_BIAS]) ** h_t
    n = robots.shape[1]
    m = cubes.shape[1]

    def fric(rob, r0, cub, old, a, c, px, py, nx, ny, depth):
        if mu > 0.0:
            friction_py(a, c, n, rob, r0, cub, old, px, py, nx, ny, depth, mu, inv_mr, inv_ir, inv_mc, inv_ic)

    def split(state, key, depth, start_depth):
        """The correction of a candidate now ``depth`` deep and its bias part (``_target``): ``state``
        maps the sub-step's candidates to ``[target, bias left]``, filled at the first overlap."""
        if key not in state:
            state[key] = list(target_py(start_depth(), slop, beta))
        corr = depth - state[key][0]
        if corr <= 0.0:
            return 0.0, 0.0
        bias = min(corr, state[key][1])
        state[key][1] -= bias
        return corr, bias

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
        big = np.abs(half) > _SINC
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
            wext = np.array([r + _WALL_MARGIN * margin if i < n else hr + _WALL_MARGIN * margin for i in ids])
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
                        corr, bias = split(state, (a, c), depth, lambda a=a, c=c: disc_disc_py(
                            rs[a, 0], rs[a, 1], rs[c, 0], rs[c, 1], r, r)[0])
                        if corr > 0.0:
                            half = 0.5 * corr
                            rob[a, 0] -= half * nx
                            rob[a, 1] -= half * ny
                            rob[c, 0] += half * nx
                            rob[c, 1] += half * ny
                            if bias > 0.0:
                                hb = 0.5 * bias
                                r0[a, 0] -= hb * nx
                                r0[a, 1] -= hb * ny
                                r0[c, 0] += hb * nx
                                r0[c, 1] += hb * ny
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
                        corr, bias = split(state, (a, c), depth, lambda a=a, cb=cb: disc_box_py(
                            rs[a, 0], rs[a, 1], r, cs[cb, 0], cs[cb, 1], math.cos(cs[cb, 2]),
                            math.sin(cs[cb, 2]), h)[0])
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
                    corr, bias = split(state, (a, c), depth, lambda ca=ca, cb=cb: box_box_py(
                        cs[ca, 0], cs[ca, 1], math.cos(cs[ca, 2]), math.sin(cs[ca, 2]), cs[cb, 0], cs[cb, 1],
                        math.cos(cs[cb, 2]), math.sin(cs[cb, 2]), h)[0])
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
                        corr, bias = split(state, (i, -1 - w), depth, lambda i=i, w=w: disc_capsule_py(
                            rs[i, 0], rs[i, 1], r, *walls[w])[0])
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
                    for _rep in range(_WALL_REPEATS):
                        depth, nx, ny, px, py = box_capsule_py(cub[k, 0], cub[k, 1], math.cos(cub[k, 2]),
                                                               math.sin(cub[k, 2]), h, x0, y0, x1, y1, rw)
                        if depth <= 0.0:
                            break
                        corr, bias = split(state, (i, -1 - w), depth, lambda k=k, w=w: box_capsule_py(
                            cs[k, 0], cs[k, 1], math.cos(cs[k, 2]), math.sin(cs[k, 2]), h, *walls[w])[0])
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


# -- one world behind the Backend contract; B of them bound to shared arrays -------------------------------
class Numba2DBackend:
    """One numba2d world implementing :class:`backends.base.Backend` (module docstring: the model).

    Args:
        dt: physics step, s.
        wall_radius: half-thickness of the wall capsules (config units), as pymunk2d's.
        cube_friction: floor friction coefficient ``mu`` of cubes (pymunk2d's ``cube_friction``).
        gravity: floor-normal gravity, units/s^2, for the friction limits only.
        substeps: sub-steps per :meth:`step`.
        iterations: most projection sweeps per sub-step (the sweeps stop when one moves nothing).
        margin: broad-phase growth of the bounding boxes, units.
        contact_friction: Coulomb friction between touching shapes (pymunk2d's ``contact_friction``).
        use_numba: False steps with the numpy twin :func:`step_worlds_ref` (tests).
    """

    name = "numba2d"

    def __init__(self, dt: float = 0.02, *, wall_radius: float = 0.05, cube_friction: float = 0.5,
                 gravity: float = 9.81, substeps: int = 1, iterations: int = 4, margin: float = 0.02,
                 contact_friction: float = 0.2, use_numba: bool = True):
        if not dt > 0:
            raise ValueError(f"dt must be > 0, got {dt!r}")
        if int(substeps) < 1 or int(substeps) != substeps:
            raise ValueError(f"substeps must be a whole number >= 1, got {substeps!r}")
        if int(iterations) < 1 or int(iterations) != iterations:
            raise ValueError(f"iterations must be a whole number >= 1, got {iterations!r}")
        if not wall_radius >= 0:
            raise ValueError(f"wall_radius must be >= 0, got {wall_radius!r}")
        if not (cube_friction >= 0 and gravity >= 0 and margin >= 0 and contact_friction >= 0):
            raise ValueError("cube_friction, gravity, margin and contact_friction must be >= 0")
        self.dt = float(dt)
        self.wall_radius = float(wall_radius)
        self.spec = RobotSpec()
        self._settings = dict(cube_friction=float(cube_friction), gravity=float(gravity),
                              substeps=int(substeps), iterations=int(iterations), margin=float(margin),
                              contact_friction=float(contact_friction))
        self._cube_side = 0.2
        self._cube_mass = 0.1
        self._has_cubes = False
        self._step = step_worlds if use_numba else step_worlds_ref
        self._b = 0                                          # this world's row in the (B, ...) arrays
        self._robots = np.zeros((1, 0, 3))
        self._cubes = np.zeros((1, 0, 3))
        self._vel = np.zeros((1, 0, 3))
        self._carried = np.zeros((1, 0), dtype=np.int64)
        self._holder = np.zeros((1, 0), dtype=np.int64)
        self._wheels = np.zeros((1, 0, 2))
        self._walls = np.zeros((0, 5))
        self._joined = False
        self._params = self._make_params()
        self._circles = np.zeros((0, 3))
        self._boxes = np.zeros((0, 4))
        self._active = np.zeros(0, dtype=np.bool_)

    def _make_params(self) -> FloatArray:
        return make_params(self.dt, self.spec, self._cube_side, self._cube_mass, **self._settings)

    @property
    def params(self) -> FloatArray:
        """The ``(NUM_PARAMS,)`` parameters :func:`step_worlds` gets (a copy)."""
        return self._params.copy()

    # -- building -------------------------------------------------------------------------------
    def _growing(self) -> None:
        if self._joined:
            raise RuntimeError("bodies cannot be added to a numba2d world bound into a batch")

    def add_robots(self, spec: RobotSpec, poses: FloatArray) -> None:
        self._growing()
        poses = as_poses(poses).copy()
        poses[:, 2] = wrap_angle(poses[:, 2])
        self.spec = spec
        self._robots = np.concatenate([self._robots, poses[None]], axis=1)
        self._wheels = np.zeros((1, self._robots.shape[1], 2))
        self._carried = np.concatenate([self._carried, np.full((1, len(poses)), -1, dtype=np.int64)], axis=1)
        self._params = self._make_params()

    def add_cubes(self, side: float, mass: float, poses: FloatArray) -> None:
        self._growing()
        poses = as_poses(poses).copy()
        if self._has_cubes and (float(side) != self._cube_side or float(mass) != self._cube_mass):
            raise ValueError(f"numba2d: all cubes of a world share one side and mass; got side {side}, "
                             f"mass {mass} after side {self._cube_side}, mass {self._cube_mass}")
        if not (side > 0 and mass > 0):
            raise ValueError(f"cube side and mass must be > 0, got {side!r}, {mass!r}")
        self._has_cubes = True
        self._cube_side = float(side)
        self._cube_mass = float(mass)
        poses[:, 2] = wrap_angle(poses[:, 2])
        self._cubes = np.concatenate([self._cubes, poses[None]], axis=1)
        self._vel = np.zeros((1, self._cubes.shape[1], 3))
        self._holder = np.concatenate([self._holder, np.full((1, len(poses)), -1, dtype=np.int64)], axis=1)
        self._params = self._make_params()

    def add_walls(self, segments: FloatArray) -> None:
        self._growing()
        seg = np.asarray(segments, dtype=np.float64).reshape(-1, 4)
        caps = np.column_stack([seg, np.full(len(seg), self.wall_radius)])
        self._walls = np.ascontiguousarray(np.vstack([self._walls, caps]))

    # -- state ----------------------------------------------------------------------------------
    def _rows(self):
        """This world's ``(1, ...)`` slices of the state arrays (views)."""
        b = self._b
        return (self._robots[b:b + 1], self._cubes[b:b + 1], self._vel[b:b + 1], self._carried[b:b + 1],
                self._holder[b:b + 1], self._wheels[b:b + 1])

    def arrays(self) -> dict:
        """This world's state for the compiled interface: ``robots``, ``cubes``, ``cube_vel``, ``carried``,
        ``holder``, ``wheels`` as ``(1, ...)`` views (writes go to the backend), ``walls`` and ``params``
        (module docstring). After :meth:`join_batch` use the :class:`Numba2DWorlds` arrays instead."""
        names = ("robots", "cubes", "cube_vel", "carried", "holder", "wheels")
        return {**dict(zip(names, self._rows(), strict=True)), "walls": self._walls, "params": self._params}

    def set_robot_poses(self, poses: FloatArray) -> None:
        """Teleport all robots; wheel commands to zero, cubes at rest (carried ones stay carried), as
        pymunk2d's rebuild."""
        b = self._b
        poses = as_poses(poses).reshape(self._robots.shape[1], 3)
        self._robots[b] = poses
        self._robots[b, :, 2] = wrap_angle(poses[:, 2])
        self._wheels[b] = 0.0
        self._vel[b] = 0.0
        rows = self._rows()
        sync_carried(rows[0], rows[1], rows[3])

    def set_cube_poses(self, poses: FloatArray) -> None:
        """Teleport all cubes, at rest; carried cubes are released; wheel commands to zero."""
        b = self._b
        poses = as_poses(poses).reshape(self._cubes.shape[1], 3)
        self._carried[b] = -1
        self._holder[b] = -1
        self._cubes[b] = poses
        self._cubes[b, :, 2] = wrap_angle(poses[:, 2])
        self._vel[b] = 0.0
        self._wheels[b] = 0.0

    def set_poses(self, robot_poses: FloatArray, cube_poses: FloatArray) -> None:
        """``set_cube_poses(cube_poses)`` and ``set_robot_poses(robot_poses)`` (an episode's start)."""
        self.set_cube_poses(cube_poses)
        self.set_robot_poses(robot_poses)

    def set_wheel_speeds(self, speeds: FloatArray) -> None:
        speeds = np.asarray(speeds, dtype=np.float64).reshape(self._robots.shape[1], 2)
        self._wheels[self._b] = speeds  # clipped to +-max in the step

    def step(self) -> None:
        self._step(*self._rows(), self._walls, self._params)

    def step_with(self, speeds: FloatArray, out_poses: FloatArray, out_cubes: FloatArray,
                  out_carried: IntArray) -> None:
        """``set_wheel_speeds``, ``step``, then the state into the given arrays (WorldBatch's per-world
        call)."""
        b = self._b
        self._wheels[b] = speeds
        self.step()
        out_poses[...] = self._robots[b]
        out_cubes[...] = self._cubes[b]
        out_carried[...] = self._carried[b]

    def robot_poses(self) -> FloatArray:
        return self._robots[self._b].copy()

    def cube_poses(self) -> FloatArray:
        return self._cubes[self._b].copy()

    def carried(self) -> IntArray:
        return self._carried[self._b].copy()

    def cube_velocities(self) -> FloatArray:
        """``(M, 3)`` cube velocities ``[vx, vy, omega]`` (units/s, rad/s); a copy."""
        return self._vel[self._b].copy()

    # -- queries --------------------------------------------------------------------------------
    def ray_footprints(self):
        """The ray footprints (:meth:`backends.base.Backend.ray_footprints`)."""
        return (self.spec.radius, 0.5 * self._cube_side, self._walls)

    def cast_rays(self, start: FloatArray, end: FloatArray, ignore_robot: IntArray | None = None) -> RayHits:
        b = self._b
        n, m = self._robots.shape[1], self._cubes.shape[1]
        if self._circles.shape[0] != n or self._boxes.shape[0] != m:
            self._circles = np.zeros((n, 3))
            self._boxes = np.zeros((m, 4))
            self._active = np.zeros(m, dtype=np.bool_)
        _ray_shapes(self._robots[b], self.spec.radius, self._cubes[b], 0.5 * self._cube_side, self._holder[b],
                    self._circles, self._boxes, self._active)
        frac, kind, index = _rays.cast_rays_fast(start, end, self._circles, self._boxes, self._active,
                                                 self._walls, ignore_robot)
        return RayHits(frac, kind, index)

    def grasp(self, robot: int, cube: int) -> bool:
        robot = check_index(robot, self._robots.shape[1], "robot")
        cube = check_index(cube, self._cubes.shape[1], "cube")
        return bool(grasp_world(self._robots, self._cubes, self._vel, self._carried, self._holder,
                                self._params, self._b, robot, cube))

    def release(self, robot: int, pose: FloatArray) -> None:
        robot = check_index(robot, self._robots.shape[1], "robot")
        x, y, th = np.asarray(pose, dtype=np.float64).reshape(3).tolist()
        release_world(self._robots, self._cubes, self._vel, self._carried, self._holder, self._b, robot,
                      x, y, th)

    # -- batches --------------------------------------------------------------------------------
    @classmethod
    def join_batch(cls, backends) -> Numba2DWorlds:
        """Bind ``backends`` (same bodies, walls and parameters) to shared ``(B, ...)`` arrays holding
        their current states; each backend then reads and writes its row (so grasps, releases and resets
        through the contract act on the shared state) and :meth:`Numba2DWorlds.step_with` steps all B with
        one :func:`step_worlds` call."""
        return Numba2DWorlds(backends)


class Numba2DWorlds:
    """``B`` :class:`Numba2DBackend` worlds on shared arrays (:meth:`Numba2DBackend.join_batch`).

    Attributes:
        robots, cubes, cube_vel, carried, holder, wheels: the ``(B, ...)`` state of the compiled
            interface (module docstring); walls ``(W, 5)``, params ``(NUM_PARAMS,)``.
    """

    def __init__(self, backends):
        backends = list(backends)
        if not backends:
            raise ValueError("join_batch needs at least one numba2d world")
        b0 = backends[0]
        for be in backends:
            if not isinstance(be, Numba2DBackend):
                raise TypeError(f"join_batch takes numba2d worlds, got {type(be).__name__}")
            if (be._robots.shape[1:] != b0._robots.shape[1:] or be._cubes.shape[1:] != b0._cubes.shape[1:]
                    or not np.array_equal(be._walls, b0._walls) or not np.array_equal(be._params, b0._params)
                    or be._step is not b0._step):
                raise ValueError("the numba2d worlds of a batch must share bodies, walls and parameters")
        self.backends = backends
        self.robots = np.ascontiguousarray(np.concatenate([be._rows()[0] for be in backends]))
        self.cubes = np.ascontiguousarray(np.concatenate([be._rows()[1] for be in backends]))
        self.cube_vel = np.ascontiguousarray(np.concatenate([be._rows()[2] for be in backends]))
        self.carried = np.ascontiguousarray(np.concatenate([be._rows()[3] for be in backends]))
        self.holder = np.ascontiguousarray(np.concatenate([be._rows()[4] for be in backends]))
        self.wheels = np.ascontiguousarray(np.concatenate([be._rows()[5] for be in backends]))
        self.walls = b0._walls
        self.params = b0._params
        self._step = b0._step
        for b, be in enumerate(backends):
            be._robots, be._cubes, be._vel = self.robots, self.cubes, self.cube_vel
            be._carried, be._holder, be._wheels = self.carried, self.holder, self.wheels
            be._b = b
            be._joined = True

    def step(self) -> None:
        """Step every world once (one :func:`step_worlds` call)."""
        self._step(self.robots, self.cubes, self.cube_vel, self.carried, self.holder, self.wheels,
                   self.walls, self.params)

    def step_with(self, speeds: FloatArray, out_poses: FloatArray, out_cubes: FloatArray,
                  out_carried: IntArray) -> None:
        """Wheel ``speeds`` ``(B, N, 2)`` in, one step of every world, then the poses ``(B, N, 3)``, cube
        poses ``(B, M, 3)`` and carried ``(B, N)`` written into the given arrays."""
        self.wheels[...] = speeds
        self.step()
        out_poses[...] = self.robots
        out_cubes[...] = self.cubes
        out_carried[...] = self.carried


__all__ = ["Numba2DBackend", "Numba2DWorlds", "step_worlds", "step_worlds_ref", "grasp_world",
           "release_world", "sync_carried", "make_params", "disc_disc", "disc_box", "box_box",
           "disc_capsule", "box_capsule", "NUM_PARAMS"] + [k for k in dir() if k.startswith("P_")]
