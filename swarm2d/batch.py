"""Many worlds of one configuration stepped in lockstep: the batched hot path (DESIGN.md section 3).

``WorldBatch(worlds)`` takes ``B`` :class:`swarm2d.world.World` objects built from the same config and
observation layout (each with its own backend) and runs the tick of DESIGN.md section 4 for all of them
at once. Every stage that the single world pays per call runs once for the whole batch:

1. light orbits (Eq. 4.1-4.2): one :func:`~swarm2d._kernels.orbit_advance` over all worlds' lights of a
   group; the task of tick ``t`` of every world from its scheduler's slot order;
2. sensors and IR links: **one** :func:`~swarm2d._kernels.sense_worlds` call for all worlds (candidates,
   rays, readings), the rays a reading needs cast against the backends' footprints
   (:meth:`backends.base.Backend.ray_footprints`); a backend without footprints (pybullet with
   ``rays="bullet"``) gets its own ``cast_rays`` call per world;
3. the controller steps the ``B * N`` rows at once (rows world-major: row ``b * N + i`` is robot ``i`` of
   world ``b``);
4. decoders over all rows (wheels, LED, transmitter; the quantization's uniforms drawn per world);
5. the IR medium of all worlds in one :func:`~swarm2d._kernels.deliver_batch`;
6. grasps: one :func:`~swarm2d._kernels.grasp_prepare_batch`, the full grasp pass only in the worlds
   where something can happen; then each backend steps its physics (the only per-world calls left, with
   the state read back into the batch's ``(B, ...)`` arrays).

Equality: world ``b`` of a batch computes exactly the numbers the same world computes alone with
:meth:`World.tick` from the same seed (same kernels, same draws from the same generators in the same
order), so results do not depend on which other episodes share the batch, nor on its size
(``tests/world/test_batch.py``). The member worlds are only driven through their backends while they are
in a batch: reset one before using it alone again.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from swarm2d import _kernels as K
from swarm2d.world import World, check_action_keys


class BlockDraws:
    """Each world's draws from its own Generator, prefetched many ticks at a time.

    ``take(k)`` returns the next ``k`` values of every world's stream as a ``(B, k)`` view: exactly the
    values ``B`` separate ``gen.<kind>(k)`` calls would give (numpy Generators fill arrays sequentially,
    so one draw of ``64 k`` values equals 64 draws of ``k``), for ``B`` calls per 64 ticks instead of per
    tick. Values drawn ahead and not taken are discarded with the object (an episode's streams end with
    it).

    Args:
        gens: ``B`` Generators.
        kind: ``"random"`` (uniform in [0, 1)) or ``"standard_normal"``.
        ticks: how many takes one refill covers.
    """

    def __init__(self, gens, kind: str, ticks: int = 64):
        self.gens = list(gens)
        self.kind = kind
        self.ticks = ticks
        self.buf = np.zeros((len(self.gens), 0))
        self.pos = 0

    def take(self, k: int) -> np.ndarray:
        if self.pos + k > self.buf.shape[1]:
            rest = self.buf.shape[1] - self.pos
            new = np.empty((len(self.gens), max(k * self.ticks, k + rest)))
            new[:, :rest] = self.buf[:, self.pos:]
            for b, g in enumerate(self.gens):
                getattr(g, self.kind)(out=new[b, rest:])
            self.buf, self.pos = new, 0
        out = self.buf[:, self.pos:self.pos + k]
        self.pos += k
        return out

    def random(self, n: int) -> np.ndarray:
        """``(n,)`` uniforms, ``n / B`` from each world in turn (the decoders' ``rng.random(rows)``)."""
        return self.take(n // len(self.gens)).reshape(-1)


class WorldBatch:
    """``B`` worlds of one configuration ticked together (module docstring).

    Args:
        worlds: the worlds; all built from the same config and layout (their first one's plan, actuators
            and scheduler parameters serve the batch).

    Attributes:
        size: ``B``.
        n: robots per world ``N``.
        t: ticks since :meth:`reset`.
        poses: ``(B, N, 3)`` robot poses after the last tick; ``cubes`` ``(B, M, 3)``, ``carried``
            ``(B, N)``, ``cube_free`` ``(B, M)``, ``lights`` ``(B, L, 2)`` (this tick's, as sensed),
            ``ground`` ``(B, G, 3)``, ``task`` ``(B,)``, ``held`` ``(B, N, S, M)`` the IR hold buffers,
            ``obs`` ``(B, N, I)`` the last observations, ``leds`` ``(B, N)``.
    """

    def __init__(self, worlds: Sequence[World]):
        worlds = list(worlds)
        if not worlds:
            raise ValueError("a WorldBatch needs at least one world")
        w0 = worlds[0]
        for w in worlds[1:]:
            if w.config != w0.config or w.layout != w0.layout or type(w.backend) is not type(w0.backend):
                raise ValueError("the worlds of a batch must share config, layout and backend type")
        self.worlds = worlds
        self.size = B = len(worlds)
        self.n = N = w0.n
        self.plan = w0._plan
        self.noise_on = w0.noise
        cfg = w0.config
        M, L, G = cfg.n_cubes, len(w0.light_colors), len(w0.ground_colors)
        self.poses = np.zeros((B, N, 3))
        self.cubes = np.zeros((B, M, 3))
        self.carried = np.full((B, N), -1, dtype=np.int64)
        self.cube_free = np.ones((B, M), dtype=np.bool_)
        self.lights = np.zeros((B, L, 2))
        self.ground = np.zeros((B, G, 3))
        self.task = np.full(B, -1, dtype=np.int64)
        self.obs = np.zeros((B, N, w0.obs_size))
        self.leds = np.zeros((B, N), dtype=np.int64)
        self.noise = np.zeros((B, self.plan.noise.size))
        self.rays = np.zeros(B, dtype=np.int64)
        med = w0.medium
        S, Ml = (med.params.n_sectors, med.params.msg_length) if med is not None else (0, 0)
        self.held = np.zeros((B, N, S, Ml))
        self.sender = np.full((B, N, S), -1, dtype=np.int64)
        self.selected = np.zeros((B, N), dtype=np.int64)
        self._u_medium = np.zeros((B, N))
        self._silence = np.zeros((B, N, Ml))
        self._cycle = 0
        self.cooldown = np.zeros((B, N), dtype=np.int64)
        self._blocked = np.zeros((B, N), dtype=np.bool_)
        self._flags = np.zeros(B, dtype=np.int64)
        self._no_grasp = np.zeros((B, N), dtype=np.int64)
        self._zero_speeds = np.zeros((B * N, 2))
        # light orbit groups: (slice, kernel params, angle (B * n,), r (B * n,), positions (B * n, 2))
        self._orbits = [(sl, orbit._kparams, np.zeros(B * orbit.angle.size), np.zeros(B * orbit.angle.size),
                         np.zeros((B * orbit.angle.size, 2))) for sl, orbit in w0._orbits]
        self.scheduler = w0.scheduler
        self._orders = np.zeros((B, self.scheduler.params.num_slots if self.scheduler else 0), dtype=np.int64)
        self._num_tasks = w0._num_tasks
        fp = [getattr(w.backend, "ray_footprints", lambda: None)() for w in worlds]
        self._footprints = fp[0] if all(f is not None for f in fp) else None
        self._steppers = [getattr(w.backend, "step_with", None) or _stepper(w.backend) for w in worlds]
        # a backend class with join_batch (numba2d) steps all B worlds in one call on shared arrays
        join = getattr(type(w0.backend), "join_batch", None)
        self._batch_step = join([w.backend for w in worlds]).step_with if join is not None else None
        self.t = 0

    # ---------------------------------------------------------------------------------------------------
    def reset(self, seeds: Sequence) -> None:
        """Start an episode in every world: ``seeds[b]`` as :meth:`World.reset` takes it."""
        if len(seeds) != self.size:
            raise ValueError(f"{len(seeds)} seeds for {self.size} worlds")
        for b, (w, seed) in enumerate(zip(self.worlds, seeds, strict=True)):
            v = w.reset(seed)
            self.poses[b] = v.poses
            self.cubes[b] = v.cubes
            self.carried[b] = v.carried
            self.cube_free[b] = v.cube_free
            self.lights[b] = v.lights
            self.ground[b] = v.ground
            for (_sl, _p, angle, r, _out), (_sl2, orbit) in zip(self._orbits, w._orbits, strict=True):
                k = orbit.angle.size
                angle[b * k:(b + 1) * k] = orbit.angle
                r[b * k:(b + 1) * k] = orbit.r
            if self.scheduler is not None:
                self._orders[b] = w.scheduler.order
        self.rngs = [w.rngs for w in self.worlds]
        self._draw_noise = BlockDraws([r.sensors for r in self.rngs], "standard_normal")
        self._draw_medium = BlockDraws([r.medium for r in self.rngs], "random")
        self._draw_tx = BlockDraws([r.actuators for r in self.rngs], "random")
        self.held[...] = 0.0
        self.sender[...] = -1
        self.selected[...] = 0
        self._cycle = 0
        self.cooldown[...] = 0
        self.leds[...] = 0
        self.t = 0
        if self.scheduler is not None:
            self.task[:] = self._orders[:, self.scheduler.slot(0)]

    # ---------------------------------------------------------------------------------------------------
    def advance_scripted(self) -> None:
        """Step 1 in every world: light orbits at ``x_l(t)``, the task of tick ``t``."""
        B = self.size
        for sl, params, angle, r, out in self._orbits:
            K.orbit_advance(angle, r, params, self.t, out)
            self.lights[:, sl] = out.reshape(B, -1, 2)
        if self.scheduler is not None:
            self.task[:] = self._orders[:, self.scheduler.slot(self.t)]

    def sense(self) -> np.ndarray:
        """Step 2 in every world: ``obs`` ``(B, N, I)`` (and the IR links) for the current state."""
        plan, w0 = self.plan, self.worlds[0]
        if self.noise_on and self.noise.shape[1]:
            self.noise[...] = self._draw_noise.take(self.noise.shape[1])
        else:
            self.noise[...] = 0.0
        if self._footprints is not None:
            ray_r, half, segments = self._footprints
            K.sense_worlds(K.SENSE_CAST, self.poses, self.cubes, self.cube_free, self.lights, w0.walls,
                           w0.spec.radius, plan.ci, plan.cf, plan.ti, plan.tf, ray_r, half, segments,
                           plan.start, plan.end, plan.ignore, plan._no_kind, plan._no_index, self.noise,
                           self.carried, self.ground, plan.ground_match, self.held, plan.si, plan.sf,
                           self.task, self._num_tasks, plan.pert_i, plan.pert_f, self.obs, self.sender,
                           self.rays)
        else:
            for b, w in enumerate(self.worlds):
                plan.run_arrays(self.poses[b], self.cubes[b], self.cube_free[b], self.lights[b], w0.walls,
                                w0.spec.radius, int(self.task[b]), self._num_tasks, self.carried[b],
                                self.ground[b], self.held[b], self.noise[b], w.backend, self.obs[b],
                                self.sender[b])
                self.rays[b] = plan.rays
        return self.obs

    def deliver(self, messages: np.ndarray | None) -> None:
        """Step 5 in every world: this tick's ``messages`` ``(B, N, M)`` (None: nobody transmits) through
        the links the last :meth:`sense` found, into the hold buffers :attr:`held`."""
        if messages is None:
            self.sender[...] = -1
            messages = self._silence
        if self.worlds[0].medium.params.selection_scheme == "cyclic":
            cycle = self._cycle
            self._cycle += 1
        else:
            cycle = -1
            self._u_medium[...] = self._draw_medium.take(self.n)
        K.deliver_batch(self.sender, messages, self._u_medium, cycle, self.held, self.selected)

    def tick(self, controller) -> dict[str, np.ndarray]:
        """One tick of every world (module docstring); returns the controller's actions (``B * N`` rows).

        ``controller.step(obs)`` gets ``(B * N, I)`` observations (rows world-major) and returns action
        blocks keyed by actuator, as the :class:`swarm2d.controller.Controller` protocol with ``B * N``
        robots.
        """
        w0 = self.worlds[0]
        B, N = self.size, self.n
        self.advance_scripted()  # 1
        obs = self.sense()  # 2
        actions = controller.step(obs.reshape(B * N, -1))  # 3
        check_action_keys(actions, w0._actuator_of)  # 4
        a = actions.get("joint_velocity_actuator")
        speeds = w0.wheels.decode(a).reshape(B, N, 2) if a is not None else self._zero_speeds.reshape(B, N, 2)
        if "led_actuator" in actions:
            self.leds[...] = w0.led.decode(actions["led_actuator"]).reshape(B, N)
        messages = None
        if "wireless_transmitter" in actions:
            tx = w0.transmitter
            u = None
            if tx.params.quantize:
                u = self._draw_tx.random(B * N)
            messages = tx.decode(actions["wireless_transmitter"], None, uniforms=u).reshape(B, N, -1)
        if w0.medium is not None:  # 5
            self.deliver(messages)
        if w0.grasp is not None:  # 6
            g = actions.get("grasp_actuator")
            act = (np.asarray(g, dtype=np.int64).reshape(B, N) if g is not None else self._no_grasp)
            p = w0.grasp.params
            if K.grasp_prepare_batch(act, self.carried, self.cooldown, p.cooldown_mode == "cycles", p.reach,
                                     self.poses, self.cubes, self._blocked, self._flags):
                for b in np.flatnonzero(self._flags):
                    w0.grasp.resolve(act[b], self.worlds[b].backend, self.poses[b], self.cubes[b],
                                     self.carried[b], self._blocked[b], self.cooldown[b])
        if self._batch_step is not None:
            self._batch_step(speeds, self.poses, self.cubes, self.carried)
        else:
            for b, step in enumerate(self._steppers):
                step(speeds[b], self.poses[b], self.cubes[b], self.carried[b])
        K.cube_free_batch(self.carried, self.cube_free)
        self.t += 1
        return actions


def _stepper(backend):
    """``step(speeds, out_poses, out_cubes, out_carried)`` through the contract's calls (for backends
    without a ``step_with`` of their own)."""
    def step(speeds, out_poses, out_cubes, out_carried):
        backend.set_wheel_speeds(speeds)
        backend.step()
        out_poses[...] = backend.robot_poses()
        out_cubes[...] = backend.cube_poses()
        out_carried[...] = backend.carried()
    return step


__all__ = ["WorldBatch", "BlockDraws"]
