"""numba2d's narrow phase: penetration depth, contact normal and contact point of each shape pair.

Discs (robots), square boxes (cubes, given by centre, the cosine and sine of their angle and the half
side) and capsules (walls, a segment and a radius), all in world coordinates (config units). Each function
is ``@njit`` and returns a tuple of floats; a depth ``<= 0`` means apart. tests/backends/numba2d binds
them to closed-form answers.
"""

from __future__ import annotations

import math

import numba as nb

#: two incident corners whose depths differ by less than this (units) touch together (a face contact)
_TIE = 1e-9
_TINY = 1e-12


@nb.njit(cache=True, inline="always")
def cross(ax, ay, bx, by):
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
