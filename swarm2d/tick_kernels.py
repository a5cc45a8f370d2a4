"""The tick's non-sensing kernels (numba) with their plain-numpy twins (``*_ref``): scripted objects,
commands, the grasp pass, the episode arrays.

Steps 1, 4, 6 and 7 of the tick (docs/world.md section 2) as kernels on plain arrays: both the per-tick batch
(:mod:`swarm2d.batch`) and the compiled episode (:mod:`swarm2d.compiled`) call these, so both compute the
same numbers; the single-world objects (:class:`~swarm2d.actuators.GraspActuator`,
:class:`~swarm2d.actuators.Transmitter`, :class:`~swarm2d.scheduler.LightOrbitController`) call the same
ones. Step 2 (sensors, IR links) is :mod:`swarm2d.sensing`, step 5 (IR delivery) :mod:`swarm2d.sensing.ir`.

Numeric arguments only, outputs written into preallocated arrays, no allocation in the loops,
``cache=True``. Each kernel ``f`` has a twin ``f_ref`` with the same signature written in numpy, and
``tests/world/test_tick_kernels.py`` binds every pair (also under ``NUMBA_DISABLE_JIT=1``). Shapes: ``B``
worlds, ``N`` robots, ``M`` cubes (or message length), ``L`` lights, ``R = B N`` controller rows.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from backends.nrt import borrow
from swarm2d.sensing.tables import task_reading


# ---------------------------------------------------------------------------------------------------------
# transmitter quantization
# ---------------------------------------------------------------------------------------------------------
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
    ``b``'s result goes to ``out_flags[b]``. Returns the number of worlds that need the full pass. The
    per-world views are of borrowed arrays (:func:`backends.nrt.borrow`: no atomic reference counts)."""
    full = 0
    for b in range(act.shape[0]):
        out_flags[b] = grasp_prepare(borrow(act)[b], borrow(carried)[b], borrow(cooldown)[b], cycles, reach,
                                     borrow(poses)[b], borrow(cubes)[b], borrow(out_blocked)[b])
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
    ``(B, L, 2)``. Written out rather than :func:`store_xy` per world: a per-world view costs two atomic
    reference counts per array (1 % of a compiled episode of experiment 2 with six views per world)."""
    for b in range(poses.shape[0]):
        for i in range(poses.shape[1]):
            robot_xy[b, t, i, 0] = poses[b, i, 0]
            robot_xy[b, t, i, 1] = poses[b, i, 1]
        for c in range(cubes.shape[1]):
            cube_xy[b, t, c, 0] = cubes[b, c, 0]
            cube_xy[b, t, c, 1] = cubes[b, c, 1]
        for q in range(lights.shape[1]):
            light_xy[b, t, q, 0] = lights[b, q, 0]
            light_xy[b, t, q, 1] = lights[b, q, 1]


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
def wheel_commands(a, max_velocity, max_step, cols, out):
    """Wheel speeds ``out`` ``(R, 2)`` rad/s from actions ``a`` ``(R, k)``.

    The command is ``omega_max clip(a, -1, 1)`` in column ``cols[j]`` for action column ``j``, 0 in a
    column no action drives (thesis 3.3.1); a NaN action is a wheel at rest (docs/world.md, "NaN
    commands"): a NaN network cannot make a pose NaN. On entry ``out`` holds the last tick's speeds; each
    wheel moves to its command, or by ``max_step`` rad/s toward it when the command is farther
    (``max_step = max_acceleration dt``; ``inf``: the command itself, bit for bit).
    """
    for i in range(a.shape[0]):
        w0 = out[i, 0]
        w1 = out[i, 1]
        out[i, 0] = 0.0
        out[i, 1] = 0.0
        for j in range(cols.shape[0]):
            v = a[i, j]
            out[i, cols[j]] = 0.0 if v != v else max_velocity * min(max(v, -1.0), 1.0)
        if out[i, 0] - w0 > max_step:
            out[i, 0] = w0 + max_step
        elif w0 - out[i, 0] > max_step:
            out[i, 0] = w0 - max_step
        if out[i, 1] - w1 > max_step:
            out[i, 1] = w1 + max_step
        elif w1 - out[i, 1] > max_step:
            out[i, 1] = w1 - max_step


def wheel_commands_ref(a, max_velocity, max_step, cols, out):
    """Numpy twin of :func:`wheel_commands`."""
    last = out.copy()
    out[...] = 0.0
    out[:, cols] = np.where(np.isnan(a), 0.0, max_velocity * np.clip(a, -1.0, 1.0))
    out[...] = np.where(out - last > max_step, last + max_step,
                        np.where(last - out > max_step, last - max_step, out))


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
def override_messages(messages, robots, values, to_task, on, task, num_tasks):
    """The transmitter override (a scaffold, not in the thesis; ``perturbations.transmitter_override``):
    ``messages[b, robots[p], :] = values[p]`` in every world ``b`` where ``on[b, p]``, or where
    ``to_task[p]`` the task sensor's value of world ``b``'s task, ``task_reading(task[b], num_tasks)`` (0
    in the first task, 1 in the last).

    ``messages`` ``(B, N, M)`` (after :func:`tx_commands`, before the IR medium delivers them); ``robots``
    ``(P,)`` int64, ``values`` ``(P,)``, ``to_task`` ``(P,)`` bool, ``on`` ``(B, P)`` bool (the override's
    ``share`` drawn per trial), ``task`` ``(B,)`` int64.
    """
    for b in range(messages.shape[0]):
        tv = task_reading(task[b], num_tasks)
        for p in range(robots.shape[0]):
            if not on[b, p]:
                continue
            v = tv if to_task[p] else values[p]
            for c in range(messages.shape[2]):
                messages[b, robots[p], c] = v


def override_messages_ref(messages, robots, values, to_task, on, task, num_tasks):
    """Numpy twin of :func:`override_messages`."""
    tv = np.array([task_reading(int(t), num_tasks) for t in task])      # (B,)
    for p in range(len(robots)):
        sent = tv if to_task[p] else np.full(len(task), values[p])
        messages[:, robots[p], :] = np.where(on[:, p, None], sent[:, None], messages[:, robots[p], :])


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
    "quantize_messages": (quantize_messages, quantize_messages_ref),
    "grasp_prepare": (grasp_prepare, grasp_prepare_ref),
    "orbit_advance": (orbit_advance, orbit_advance_ref),
    "store_xy": (store_xy, store_xy_ref),
    "grasp_prepare_batch": (grasp_prepare_batch, grasp_prepare_batch_ref),
    "store_xy_batch": (store_xy_batch, store_xy_batch_ref),
    "cube_free_batch": (cube_free_batch, cube_free_batch_ref),
    "slot_of": (slot_of, slot_of_ref),
    "scripted_batch": (scripted_batch, scripted_batch_ref),
    "wheel_commands": (wheel_commands, wheel_commands_ref),
    "tx_commands": (tx_commands, tx_commands_ref),
    "override_messages": (override_messages, override_messages_ref),
    "grasp_drops": (grasp_drops, grasp_drops_ref),
    "grasp_candidates": (grasp_candidates, grasp_candidates_ref),
    "grasp_pick": (grasp_pick, grasp_pick_ref),
}
