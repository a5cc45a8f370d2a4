"""Whole batched episodes in one compiled call, on the ``numba2d`` world (docs/world.md section 2).

When every world of a :class:`swarm2d.batch.WorldBatch` is on the ``numba2d`` backend, whose state is
``(B, ...)`` numba arrays (:mod:`backends.numba2d`, "Compiled interface"), :class:`CompiledEpisode` runs
all ticks of the batch's episodes inside numba: :func:`run_ticks` loops over the ticks and, per tick,
calls exactly the kernels the per-tick path (:meth:`WorldBatch.tick` driven by
:class:`swarm2d.episode.EpisodeRunner`) calls, in its order:

1. :func:`~swarm2d.tick_kernels.scripted_batch`: light orbits (Eq. 4.1-4.2) and the task of tick ``t``;
2. :func:`~swarm2d.sensing.fused.sense_worlds` (``SENSE_CAST`` on the backend's footprints): every sensor
   reading, the perturbations and the IR links, with this tick's standard normals;
3. :func:`neuro._kernels.ctrnn_step`: the CTRNN Euler step and the Hebbian update of all ``B * N`` rows;
   the decoders of :meth:`neuro.controller.CTRNNController.decode` (identity, Heaviside,
   :func:`neuro._kernels.softmax_sample` with this tick's uniforms, outputs in topology order);
4. :func:`~swarm2d.tick_kernels.wheel_commands` and :func:`~swarm2d.tick_kernels.tx_commands` (clip, and the
   quantization with this tick's uniforms);
5. :func:`~swarm2d.sensing.ir.deliver_batch` (cyclic or random sector, with this tick's uniforms);
6. :func:`~swarm2d.tick_kernels.grasp_prepare_batch`, then in the worlds where something can happen
   :func:`~swarm2d.tick_kernels.grasp_drops` / :func:`backends.numba2d.release_world`,
   :func:`~swarm2d.tick_kernels.grasp_candidates` / :func:`~swarm2d.tick_kernels.grasp_pick` /
   :func:`backends.numba2d.grasp_world` (as :meth:`swarm2d.actuators.GraspActuator.resolve`); then
   :func:`backends.numba2d.step_worlds` and :func:`~swarm2d.tick_kernels.cube_free_batch`;
7. :func:`~swarm2d.tick_kernels.store_xy_batch` and the task: the ``(B, T, ...)`` arrays the fitness reads.

Draws: each world's generators are the per-tick path's (``sensor_noise``, ``medium``,
``actuator_noise`` of its trial seed, and ``decoder``). A numpy Generator fills an array sequentially, so
drawing ``C * k`` values at once gives exactly the values of ``C`` consecutive draws of ``k`` (what
:class:`swarm2d.batch.BlockDraws` relies on too). Before each chunk of ``C`` ticks (:data:`CHUNK`), the
``(B, C, k)`` blocks of every stream the per-tick path draws from are filled from the worlds' generators
(in numpy); tick ``t`` of the chunk then reads row ``t`` of each block. Each stream has a single consumer,
so the order across streams does not matter, and each stream's order is the per-tick path's: the scores
equal the per-tick path's bit for bit (``tests/world/test_compiled.py``). Python runs once per chunk,
never per tick.

Not carried into the compiled loop (the per-tick path still has them): the LED states (never sensed,
not scored) and per-tick records.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from backends.numba2d import Numba2DWorlds, grasp_world, release_world, step_worlds
from backends.numba_cache import refresh_cache
from neuro import _kernels as NK
from swarm2d import tick_kernels as K
from swarm2d.seeding import draw_streams
from swarm2d.sensing.fused import sense_worlds
from swarm2d.sensing.ir import deliver_batch
from swarm2d.sensing.tables import SENSE_CAST, SenseOutputs, WorldArrays

#: ticks per compiled call (the draw blocks of one call: ``B * CHUNK * k`` values per stream)
CHUNK = 256

#: output rows of the decoder table ``out_i``: ``[scheme, start, stop, actuator, softmax index]``
DEC_IDENTITY, DEC_HEAVISIDE, DEC_SOFTMAX = 0, 1, 2
ACT_WHEELS, ACT_GRASP, ACT_LED, ACT_TX = 0, 1, 2, 3
_SCHEMES = {"IdentityDecoding": DEC_IDENTITY, "HeavisideDecoding": DEC_HEAVISIDE,
            "SoftmaxDecoding": DEC_SOFTMAX}
_ACTUATORS = {"joint_velocity_actuator": ACT_WHEELS, "grasp_actuator": ACT_GRASP, "led_actuator": ACT_LED,
              "wireless_transmitter": ACT_TX}
#: ``flags`` vector of :func:`run_ticks`
F_NOISE, F_WHEELS, F_GRASP, F_TX, F_QUANTIZE, F_MEDIUM, F_CYCLIC, F_CYCLES = range(8)
NUM_FLAGS = 8


@nb.njit(cache=True)
def decode_outputs(u, out_i, out_f, dec_u, uni, cat, wheel_a, grasp_a, tx_a):
    """The decoders of :meth:`neuro.controller.CTRNNController.decode` into the actuators' action rows.

    Args:
        u: ``(R, Hm)`` activities (the controller state's ``u`` block).
        out_i: ``(O, 5)`` int64 ``[scheme, start, stop, actuator, softmax index]`` per output, in
            topology order (``DEC_*``, ``ACT_*``).
        out_f: ``(O, 2)`` ``[threshold, 1 / temperature]``.
        dec_u: ``(B, S * N)`` this tick's decoder uniforms of each world (softmax output ``j`` reads
            ``[j N, (j + 1) N)``); ``uni`` ``(R,)``, ``cat`` ``(R,)`` scratch.
        wheel_a: ``(R, 2)``, ``grasp_a`` ``(R,)`` int64, ``tx_a`` ``(R, M)``: written for the outputs
            that drive them (an integer category or bit as the float the per-tick path's
            ``np.asarray(a, float64)`` gives; a float action to the grasp actuator truncated as
            ``np.asarray(a, int64)``).
    """
    R = u.shape[0]
    B = dec_u.shape[0]
    n = R // B
    for o in range(out_i.shape[0]):
        scheme = out_i[o, 0]
        start = out_i[o, 1]
        stop = out_i[o, 2]
        act = out_i[o, 3]
        if scheme == DEC_SOFTMAX:
            j = out_i[o, 4]
            for b in range(B):
                for i in range(n):
                    uni[b * n + i] = dec_u[b, j * n + i]
            NK.softmax_sample(u, start, stop, out_f[o, 1], uni, cat)
        for r in range(R):
            for k in range(stop - start if scheme != DEC_SOFTMAX else 1):
                if scheme == DEC_IDENTITY:
                    v = u[r, start + k]
                elif scheme == DEC_HEAVISIDE:
                    v = 1.0 if u[r, start + k] >= out_f[o, 0] else 0.0
                else:
                    v = float(cat[r])
                if act == ACT_WHEELS:
                    wheel_a[r, k] = v
                elif act == ACT_GRASP:
                    grasp_a[r] = int(v)
                elif act == ACT_TX:
                    tx_a[r, k] = v


def decode_outputs_ref(u, out_i, out_f, dec_u, uni, cat, wheel_a, grasp_a, tx_a):
    """Numpy twin of :func:`decode_outputs`."""
    R, B = u.shape[0], dec_u.shape[0]
    n = R // B
    for (scheme, start, stop, act, j), (thr, inv_t) in zip(out_i, out_f, strict=True):
        if scheme == DEC_IDENTITY:
            a = u[:, start:stop].copy()
        elif scheme == DEC_HEAVISIDE:
            a = (u[:, start:stop] >= thr).astype(np.float64)
        else:
            uni[:] = dec_u[:, j * n:(j + 1) * n].reshape(-1)
            NK.softmax_sample_ref(u, start, stop, inv_t, uni, cat)
            a = cat.astype(np.float64)[:, None]
        if act == ACT_WHEELS:
            wheel_a[:, :a.shape[1]] = a
        elif act == ACT_GRASP:
            grasp_a[:] = a[:, 0].astype(np.int64)
        elif act == ACT_TX:
            tx_a[:, :a.shape[1]] = a


@nb.njit(cache=True)
def grasp_world_pass(b, act, poses, cubes, carried, blocked, cooldown, reach, drop_distance, cooldown_value,
                     robots, cube_pose, cube_vel, carried_s, holder, params, scratch_i, drop_poses, dist,
                     held):
    """:meth:`swarm2d.actuators.GraspActuator.resolve` in world ``b`` of the numba2d state.

    ``act``, ``blocked``, ``cooldown`` ``(N,)`` of world ``b``; ``poses`` ``(N, 3)``, ``cubes`` ``(M, 3)``,
    ``carried`` ``(N,)``: copies of the state before the pass (the per-tick path's batch arrays, which
    the backend's releases and grasps do not touch); the numba2d state ``robots .. params`` is changed
    through :func:`backends.numba2d.release_world` and :func:`backends.numba2d.grasp_world`.
    ``scratch_i`` ``(4, N)`` int64 (dropped, want, order, grasped), ``drop_poses`` ``(N, 3)``, ``dist``
    ``(N, M)``, ``held`` ``(M,)`` scratch.
    """
    n = act.shape[0]
    dropped = scratch_i[0]
    want = scratch_i[1]
    order = scratch_i[2]
    for i in range(n):
        dropped[i] = -1
    if K.grasp_drops(act, poses, carried, drop_distance, cooldown_value, cooldown, dropped, drop_poses):
        for i in range(n):
            if dropped[i] >= 0:
                release_world(robots, cube_pose, cube_vel, carried_s, holder, b, i, drop_poses[i, 0],
                              drop_poses[i, 1], drop_poses[i, 2])
    k = K.grasp_candidates(act, carried, blocked, poses, cubes, reach, want, dist, order, held)
    for q in range(k):
        row = order[q]
        c = K.grasp_pick(dist, row, held)
        if c < 0:
            continue
        if grasp_world(robots, cube_pose, cube_vel, carried_s, holder, params, b, want[row], c):
            held[c] = True


@nb.njit(cache=True)
def run_ticks(t0, t1, flags, sc, se, net, dec, act, med, gr, ph, out):
    """Ticks ``t0 .. t1 - 1`` of ``B`` numba2d worlds, in place (module docstring: steps 1-7).

    The argument tuples hold the arrays of :class:`CompiledEpisode` (its ``_args``): ``sc`` scripted
    objects, ``se`` the sensor pass, ``net`` the CTRNN, ``dec`` the decoders, ``act`` the actuators,
    ``med`` the IR medium, ``gr`` the grasp pass, ``ph`` the numba2d state, ``out`` the episode arrays;
    row ``t - t0`` of the draw blocks (``(B, C, k)``) holds tick ``t``'s draws.
    """
    orbit_of, oparams, angle, r, lights, sched, orders, task = sc
    world, tables, rays, sensed, noise_blk, noise = se  # the sensor pass's argument groups: plain tuples
    cube_free = world[2]  # WorldArrays fields: poses, cubes, cube_free, lights, walls, carried, ground, held
    held = world[7]
    obs, sender, _rays = sensed  # SenseOutputs
    kargs, u_lo, u_hi = net  # ctrnn_step's arguments after obs, as the controller passes them
    state = kargs[5]
    opts = kargs[8]
    out_i, out_f, dec_blk, dec_u, uni, cat = dec
    (max_v, wheel_step, wheel_cols, wheel_a, speeds, grasp_a, tx_a, tx_scratch, messages, tx_blk, tx_u,
     levels, temperature, ov_robots, ov_values, ov_to_task, ov_on, num_tasks) = act
    med_blk, med_u, selected, cycle = med
    (cooldown, blocked, gflags, reach, drop_distance, cooldown_value, g_act, g_poses, g_cubes, g_carried,
     g_scratch, g_drop, g_dist, g_held) = gr
    robots, cubes, cube_vel, carried, holder, wheels, walls_p, params = ph
    robot_xy, cube_xy, light_xy, task_out = out
    B = robots.shape[0]
    N = robots.shape[1]
    R = B * N
    obs2 = obs.reshape(R, obs.shape[2])
    u = state[:, u_lo:u_hi]
    for t in range(t0, t1):
        tt = t - t0
        K.scripted_batch(t, orbit_of, oparams, angle, r, lights, sched, orders, task)  # 1
        if flags[F_NOISE]:  # 2
            noise[:, :] = noise_blk[:, tt, :]
        sense_worlds(SENSE_CAST, world, tables, rays, noise, sensed)
        opts[3] += 1  # 3
        NK.ctrnn_step(obs2, *kargs)
        dec_u[:, :] = dec_blk[:, tt, :]
        decode_outputs(u, out_i, out_f, dec_u, uni, cat, wheel_a, grasp_a, tx_a)
        sp = speeds.reshape(R, 2)  # 4
        if flags[F_WHEELS]:
            K.wheel_commands(wheel_a, max_v, wheel_step, wheel_cols, sp)
        else:
            sp[:, :] = 0.0
        msg = messages.reshape(R, messages.shape[2])
        if flags[F_TX]:
            if flags[F_QUANTIZE]:
                for b in range(B):
                    for i in range(N):
                        tx_u[b * N + i] = tx_blk[b, tt, i]
            K.tx_commands(tx_a, flags[F_QUANTIZE] != 0, levels, temperature, tx_u, tx_scratch, msg)
            if ov_robots.shape[0] > 0:
                K.override_messages(messages, ov_robots, ov_values, ov_to_task, ov_on, task, num_tasks)
        if flags[F_MEDIUM]:  # 5
            if not flags[F_TX]:
                sender[:, :, :] = -1
                msg[:, :] = 0.0
            if flags[F_CYCLIC]:
                cyc = cycle[0]
                cycle[0] += 1
            else:
                cyc = -1
                med_u[:, :] = med_blk[:, tt, :]
            deliver_batch(sender, messages, med_u, cyc, held, selected)
        if flags[F_GRASP]:  # 6
            for b in range(B):
                for i in range(N):
                    g_act[b, i] = grasp_a[b * N + i]
            if K.grasp_prepare_batch(g_act, carried, cooldown, flags[F_CYCLES] != 0, reach, robots, cubes,
                                     blocked, gflags):
                for b in range(B):
                    if gflags[b]:
                        g_poses[:, :] = robots[b]
                        g_cubes[:, :] = cubes[b]
                        g_carried[:] = carried[b]
                        grasp_world_pass(b, g_act[b], g_poses, g_cubes, g_carried, blocked[b], cooldown[b],
                                         reach, drop_distance, cooldown_value, robots, cubes, cube_vel,
                                         carried, holder, params, g_scratch, g_drop, g_dist, g_held)
        wheels[:, :, :] = speeds
        step_worlds(robots, cubes, cube_vel, carried, holder, wheels, walls_p, params)
        K.cube_free_batch(carried, cube_free)
        K.store_xy_batch(t, robots, cubes, lights, robot_xy, cube_xy, light_xy)  # 7
        for b in range(B):
            task_out[t, b] = task[b]


# -- numba's on-disk cache of the functions above ---------------------------------------------------------
#: source files whose compiled code the functions above contain (numba links the kernels they call into
#: their own cached code, and keys that cache by this module's source alone)
_DEPENDENCIES = ("backends/numba2d/params.py", "backends/numba2d/contacts.py", "backends/numba2d/solver.py",
                 "backends/numba2d/step.py", "backends/kinematic.py", "backends/geometry.py",
                 "backends/rays.py", "backends/base.py", "swarm2d/tick_kernels.py",
                 "swarm2d/sensing/tables.py", "swarm2d/sensing/fused.py", "swarm2d/sensing/ir.py",
                 "neuro/_kernels.py", "backends/nrt.py")


def _refresh_cache() -> None:
    """Drop the cached machine code of this module's kernels when a kernel they call has changed.

    Numba keys a function's cache by its own source file only, so after an edit of, say,
    ``backends/numba2d/solver.py`` the cached :func:`run_ticks` would keep running the old ``step_worlds``;
    :func:`backends.numba_cache.refresh_cache` keeps a SHA-1 of :data:`_DEPENDENCIES` next to the cache
    (``compiled.dependencies.sha1``) and empties the caches of :func:`run_ticks`,
    :func:`grasp_world_pass` and :func:`decode_outputs` when it differs (recompiled on first use).
    """
    refresh_cache((run_ticks, grasp_world_pass, decode_outputs), _DEPENDENCIES, "compiled.dependencies.sha1")


_refresh_cache()


def supports(batch, ctrl) -> bool:
    """Whether :class:`CompiledEpisode` can run ``batch`` with the controller ``ctrl`` (a
    :class:`neuro.controller.CTRNNController`): every world on numba2d (joined to one ``(B, ...)`` state),
    the backends' ray footprints, and one output per driven actuator (a single-column one for the grasp
    actuator)."""
    if getattr(batch, "joined", None) is None or batch.footprints is None:
        return False
    if not isinstance(batch.joined, Numba2DWorlds):
        return False
    seen = set()
    for o in ctrl.topology.outputs:
        if o.actuator in seen or o.decoder.scheme not in _SCHEMES or o.actuator not in _ACTUATORS:
            return False
        seen.add(o.actuator)
        width = 1 if o.decoder.scheme == "SoftmaxDecoding" else o.stop - o.start
        if o.actuator == "grasp_actuator" and width != 1:
            return False
        if o.actuator == "joint_velocity_actuator" and width != batch.worlds[0].wheels.width:
            return False
        if o.actuator == "wireless_transmitter" and width != batch.worlds[0].transmitter.width:
            return False
    return True


class CompiledEpisode:
    """Episodes of a loaded :class:`~swarm2d.batch.WorldBatch` on numba2d, all ticks in numba.

    Args:
        batch: the batch, after :meth:`~swarm2d.batch.WorldBatch.reset` (its worlds' generators seeded).
        ctrl: the :class:`neuro.controller.CTRNNController` of its ``B * N`` rows, reset.
        decoder_gens: ``B`` Generators of the softmax decoders (one per episode).
        steps: ticks ``T`` of the episode.

    After :meth:`run`: ``robot_xy`` ``(B, T, N, 2)``, ``cube_xy`` ``(B, T, M, 2)``, ``light_xy``
    ``(B, T, L, 2)`` and ``task`` ``(T, B)``, the arrays the fitness reads (as the per-tick path's).
    """

    def __init__(self, batch, ctrl, decoder_gens, steps: int):
        if not supports(batch, ctrl):
            raise ValueError("CompiledEpisode needs a numba2d WorldBatch and a supported controller")
        self.batch, self.ctrl, self.steps = batch, ctrl, int(steps)
        self.decoder_gens = list(decoder_gens)
        w0 = batch.worlds[0]
        B, N = batch.size, batch.n
        R = B * N
        M, L = batch.cubes.shape[1], batch.lights.shape[1]
        plan = batch.plan
        jb = batch.joined
        # the numba2d state is the batch's state: copy the batch's loaded arrays into it
        jb.robots[...] = batch.poses
        jb.cubes[...] = batch.cubes
        jb.carried[...] = batch.carried
        self.robot_xy = np.empty((B, self.steps, N, 2))
        self.cube_xy = np.empty((B, self.steps, M, 2))
        self.light_xy = np.empty((B, self.steps, L, 2))
        self.task = np.empty((self.steps, B), dtype=np.int64)
        outputs = ctrl.topology.outputs
        soft = [o for o in outputs if o.decoder.scheme == "SoftmaxDecoding"]
        self.n_soft = len(soft)
        out_i = np.zeros((len(outputs), 5), dtype=np.int64)
        out_f = np.zeros((len(outputs), 2))
        keys = set()
        for k, o in enumerate(outputs):
            d = o.decoder
            out_i[k] = (_SCHEMES[d.scheme], o.start, o.stop, _ACTUATORS[o.actuator],
                        soft.index(o) if o in soft else 0)
            if d.scheme == "HeavisideDecoding":
                out_f[k, 0] = d.threshold
            if d.scheme == "SoftmaxDecoding":
                out_f[k, 1] = 1.0 / d.temperature
            keys.add(o.actuator)
        tx = w0.transmitter
        Mm = tx.width if tx is not None else 0
        med = w0.medium
        flags = np.zeros(NUM_FLAGS, dtype=np.int64)
        flags[F_NOISE] = bool(batch.noise_on and batch.noise.shape[1])
        flags[F_WHEELS] = "joint_velocity_actuator" in keys
        flags[F_GRASP] = w0.grasp is not None
        flags[F_TX] = "wireless_transmitter" in keys
        flags[F_QUANTIZE] = bool(flags[F_TX] and tx.params.quantize)
        flags[F_MEDIUM] = med is not None
        flags[F_CYCLIC] = bool(med is not None and med.params.selection_scheme == "cyclic")
        gp = w0.grasp.params if w0.grasp is not None else None
        flags[F_CYCLES] = bool(gp is not None and gp.cooldown_mode == "cycles")
        self.flags = flags
        Z = batch.noise.shape[1]
        C = min(CHUNK, max(self.steps, 1))
        self._blocks = {
            "noise": np.zeros((B, C, Z if flags[F_NOISE] else 0)),
            "decoder": np.zeros((B, C, self.n_soft * N)),
            "tx": np.zeros((B, C, N if flags[F_QUANTIZE] else 0)),
            "medium": np.zeros((B, C, N if (flags[F_MEDIUM] and not flags[F_CYCLIC]) else 0)),
        }
        self._gens = {
            "noise": [r.sensors for r in batch.rngs],
            "decoder": self.decoder_gens,
            "tx": [r.actuators for r in batch.rngs],
            "medium": [r.medium for r in batch.rngs],
        }
        self._kind = {"noise": "standard_normal", "decoder": "random", "tx": "random", "medium": "random"}
        Hm, Lm = ctrl.max_neurons, ctrl._w0.shape[1]
        sc = (batch.orbit_of, batch.orbit_params, batch.orbit_angle, batch.orbit_r, batch.lights, batch.sched,
              batch._orders, batch.task)
        # the sensor pass reads the joined numba2d state (robots, cubes, carried) and the batch's arrays
        world = WorldArrays(jb.robots, jb.cubes, batch.cube_free, batch.lights, w0.walls, jb.carried,
                            batch.ground, batch.held, batch.task)
        se = (tuple(world), tuple(plan.tables), tuple(plan.ray_args(batch.footprints)),
              tuple(SenseOutputs(batch.obs, batch.sender, batch.rays)), self._blocks["noise"], batch.noise)
        if not flags[F_NOISE]:
            batch.noise[...] = 0.0
        opts = ctrl._opts
        opts[3] = ctrl.steps
        kargs = (ctrl.genome_index, ctrl._net_i, ctrl._pre, ctrl._neu_f, ctrl._syn_f, ctrl._state, ctrl._xbuf,
                 float(ctrl._eta), opts, float(ctrl._decay))
        net = (kargs, Lm + Hm, Lm + 2 * Hm)
        dec = (out_i, out_f, self._blocks["decoder"], np.zeros((B, self.n_soft * N)), np.zeros(R),
               np.zeros(R, dtype=np.int64))
        wheels = w0.wheels
        self.messages = np.zeros((B, N, Mm))
        act = (float(wheels.params.max_velocity) if wheels is not None else 0.0, batch.wheel_step,
               batch._wheel_cols, np.zeros((R, wheels.width if wheels is not None else 2)), batch.speeds,
               np.zeros(R, dtype=np.int64), np.zeros((R, Mm)),
               np.zeros((R, Mm)), self.messages, self._blocks["tx"], np.zeros(R),
               int(tx.params.levels) if tx is not None else 2,
               float(tx.params.temperature) if tx is not None else 1.0, *w0.tx_override, batch.tx_on,
               int(batch._num_tasks))
        self._cycle = np.array([batch._cycle], dtype=np.int64)
        medium = (self._blocks["medium"], np.zeros((B, N)), batch.selected, self._cycle)
        gr = (batch.cooldown, batch._blocked, batch._flags, float(gp.reach) if gp else 0.0,
              float(gp.drop_distance) if gp else 0.0, int(gp.cooldown) if gp else 0,
              np.zeros((B, N), dtype=np.int64), np.zeros((N, 3)), np.zeros((M, 3)),
              np.zeros(N, dtype=np.int64), np.zeros((4, N), dtype=np.int64), np.zeros((N, 3)),
              np.zeros((N, M)), np.zeros(M, dtype=np.bool_))
        ph = (jb.robots, jb.cubes, jb.cube_vel, jb.carried, jb.holder, jb.wheels, jb.walls, jb.params)
        out = (self.robot_xy, self.cube_xy, self.light_xy, self.task)
        self._args = (sc, se, net, dec, act, medium, gr, ph, out)

    def _fill(self, c: int) -> None:
        """Draw the next ``c`` ticks of every stream into the blocks (each world's generator in turn; the
        worlds of one trial seed draw once: :func:`swarm2d.seeding.draw_streams`)."""
        for name, blk in self._blocks.items():
            if blk.shape[2] != 0:
                draw_streams(self._gens[name], self._kind[name], blk[:, :c])

    def run(self) -> None:
        """All ``T`` ticks: one :func:`run_ticks` call per chunk of :data:`CHUNK` ticks."""
        T = self.steps
        C = self._blocks["decoder"].shape[1]
        t = 0
        while t < T:
            c = min(C, T - t)
            self._fill(c)
            run_ticks(t, t + c, self.flags, *self._args)
            t += c
        b = self.batch
        b.t = T
        b._cycle = int(self._cycle[0])
        b.poses[...] = b.joined.robots
        b.cubes[...] = b.joined.cubes
        b.carried[...] = b.joined.carried
        self.ctrl.steps = int(self.ctrl._opts[3])


__all__ = ["CompiledEpisode", "run_ticks", "supports", "decode_outputs", "decode_outputs_ref",
           "grasp_world_pass", "CHUNK"]
