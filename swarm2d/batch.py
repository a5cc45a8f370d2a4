"""Many worlds of one configuration stepped in lockstep: the batched hot path (docs/world.md section 8).

``WorldBatch(worlds)`` takes ``B`` :class:`swarm2d.world.World` objects built from the same config and
observation layout (each with its own backend) and runs the tick of docs/world.md section 2 for all of them
at once. Every stage that the single world pays per call runs once for the whole batch:

1. light orbits (Eq. 4.1-4.2) and the task of tick ``t`` of every world from its scheduler's slot order:
   one :func:`~swarm2d.tick_kernels.scripted_batch`;
2. sensors and IR links: **one** :func:`~swarm2d.sensing.fused.sense_worlds` call for all worlds (candidates,
   rays, readings), the rays a reading needs cast against the backends' footprints
   (:meth:`backends.base.Backend.ray_footprints`); a backend without footprints (pybullet with
   ``rays="bullet"``) gets its own ``cast_rays`` call per world;
3. the controller steps the ``B * N`` rows at once (rows world-major: row ``b * N + i`` is robot ``i`` of
   world ``b``);
4. decoders over all rows (:func:`~swarm2d.tick_kernels.wheel_commands`, the LED,
   :func:`~swarm2d.tick_kernels.tx_commands`; the quantization's uniforms drawn per world);
5. the IR medium of all worlds in one :func:`~swarm2d.sensing.ir.deliver_batch`;
6. grasps: one :func:`~swarm2d.tick_kernels.grasp_prepare_batch`, the full grasp pass
   (:meth:`~swarm2d.actuators.GraspActuator.resolve`) only in the worlds where something can happen;
   then each backend steps its physics (the only per-world calls left, with the state read back into
   the batch's ``(B, ...)`` arrays), or one call for all worlds when their backends share one
   ``(B, ...)`` state (the ``join_batch`` capability of :class:`backends.base.Backend`, numba2d's:
   :attr:`WorldBatch.joined`).

On numba2d, :class:`swarm2d.compiled.CompiledEpisode` runs the same kernels for whole episodes inside
numba (:meth:`swarm2d.episode.EpisodeRunner.run_batch`).

Equality: world ``b`` of a batch computes exactly the numbers the same world computes alone with
:meth:`World.tick` from the same seed (same kernels, same draws from the same generators in the same
order), so results do not depend on which other episodes share the batch, nor on its size
(``tests/world/test_batch.py``). The member worlds are only driven through their backends while they are
in a batch: reset one before using it alone again.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import numpy as np

from neuro.checks import did_you_mean
from swarm2d import tick_kernels as K
from swarm2d.controller import ACTUATOR_KEYS
from swarm2d.seeding import draw_streams
from swarm2d.sensing.fused import sense_worlds
from swarm2d.sensing.ir import deliver_batch
from swarm2d.sensing.tables import SENSE_CAST, SenseOutputs, WorldArrays


class BlockDraws:
    """Each world's draws from its own Generator, prefetched many ticks at a time.

    ``take(k)`` returns the next ``k`` values of every world's stream as a ``(B, k)`` view (valid until the
    next ``take``): exactly the
    values ``B`` separate ``gen.<kind>(k)`` calls would give (numpy Generators fill arrays sequentially,
    so one draw of ``64 k`` values equals 64 draws of ``k``), for ``B`` calls per 64 ticks instead of per
    tick. Values drawn ahead and not taken are discarded with the object (an episode's streams end with
    it). Worlds whose generators are in the same state draw once (:func:`swarm2d.seeding.draw_streams`).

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
            size = max(k * self.ticks, k + rest)
            if rest == 0 and self.buf.shape[1] == size:
                new = self.buf  # refilled in place (a take is read before the next one)
            else:
                new = np.empty((len(self.gens), size))
                new[:, :rest] = self.buf[:, self.pos:]
            draw_streams(self.gens, self.kind, new[:, rest:])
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
        worlds: the :class:`swarm2d.world.World` objects; all built from the same config and layout
            (their first one's plan, actuators and scheduler parameters serve the batch).
        prefetch: ticks of noise and uniforms drawn ahead per refill (:class:`BlockDraws`); 1 draws
            exactly one tick's values per tick, so the worlds' generators stay where a tick leaves them
            (what a :class:`~swarm2d.world.World` ticking through its own one-world batch needs).
        fresh_obs: a new ``obs`` array every tick (the controller and the tick records may keep it);
            otherwise one buffer, overwritten by the next tick.
        join: bind backends that can share one ``(B, ...)`` state (the ``join_batch`` capability, e.g.
            numba2d) into it at every :meth:`load`, stepped by one call per tick (:attr:`joined`).

    Attributes:
        size: ``B``.
        n: robots per world ``N``.
        t: ticks since :meth:`reset`.
        poses: ``(B, N, 3)`` robot poses after the last tick; ``cubes`` ``(B, M, 3)``, ``carried``
            ``(B, N)``, ``cube_free`` ``(B, M)``, ``lights`` ``(B, L, 2)`` (this tick's, as sensed),
            ``ground`` ``(B, G, 3)``, ``task`` ``(B,)``, ``held`` ``(B, N, S, M)`` the IR hold buffers,
            ``obs`` ``(B, N, I)`` the last observations, ``leds`` ``(B, N)``; of the last tick also
            ``speeds`` ``(B, N, 2)`` the decoded wheel speeds, ``messages`` ``(B, N, M)`` the decoded
            messages (None: no transmitter driven), ``grasped`` / ``dropped`` ``(B, N)`` the cube each
            robot grasped / dropped (-1 none).
    """

    def __init__(self, worlds: Sequence, prefetch: int = 64, fresh_obs: bool = False,
                 join: bool = True):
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
        self.plan = w0.plan
        self.noise_on = w0.noise
        self.prefetch = int(prefetch)
        self.fresh_obs = bool(fresh_obs)
        self._join = bool(join)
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
        # step 1's kernel: orbit group of each light (-1 fixed), the groups' parameters, angle/radius state
        self.orbit_of = np.full(L, -1, dtype=np.int64)
        self.orbit_params = np.zeros((len(w0.orbits), 7))
        for g, (sl, orbit) in enumerate(w0.orbits):
            self.orbit_of[sl] = g
            self.orbit_params[g] = orbit.kparams
        self.orbit_angle = np.zeros((B, L))
        self.orbit_r = np.zeros((B, L))
        self.scheduler = w0.scheduler
        sp = self.scheduler.params if self.scheduler else None
        self.sched = (np.array([sp.num_slots, sp.total_timesteps, 0 if sp.slot_mode == "equal" else 1, 1],
                               dtype=np.int64) if sp else np.array([1, 1, 0, 0], dtype=np.int64))
        self._orders = np.zeros((B, sp.num_slots if sp else 1), dtype=np.int64)
        self._num_tasks = w0.num_tasks
        self.speeds = np.zeros((B, N, 2))
        #: the largest change of a wheel speed in one tick, rad/s (``max_acceleration * dt``; inf: none)
        self.wheel_step = (float(w0.wheels.params.max_acceleration) * float(w0.backend.dt)
                           if w0.wheels is not None else math.inf)
        self.messages: np.ndarray | None = None
        self.grasped = np.full((B, N), -1, dtype=np.int64)
        self._wheel_cols = (np.asarray(w0.wheels.params.joint_ids, dtype=np.int64) if w0.wheels is not None
                            else np.zeros(0, dtype=np.int64))
        self._tx_scratch = np.zeros((B * N, w0.transmitter.width if w0.transmitter is not None else 0))
        #: ``(B, P)`` whether row ``p`` of the worlds' transmitter overrides is on in world ``b``'s trial
        self.tx_on = np.ones((B, w0.tx_override[0].size), dtype=np.bool_)
        self._no_u = np.zeros(B * N)
        self.dropped = np.full((B, N), -1, dtype=np.int64)
        self.resolved = False
        """Whether the last tick ran the full grasp pass in some world (else :attr:`grasped` and
        :attr:`dropped` are all -1)."""
        # the sensor pass's arguments, as plain tuples (swarm2d.sensing.tables)
        self._world_arrays = tuple(WorldArrays(self.poses, self.cubes, self.cube_free, self.lights, w0.walls,
                                               self.carried, self.ground, self.held, self.task))
        self._tables = tuple(self.plan.tables)
        self._bind_backends()
        self.t = 0

    def _bind_backends(self) -> None:
        """The backends' ray footprints (None unless every world has them) and step functions (read at
        construction and again at every :meth:`load`)."""
        fp = [w.backend.ray_footprints() for w in self.worlds]
        self.footprints = fp[0] if all(f is not None for f in fp) else None
        """The worlds' :meth:`~backends.base.Backend.ray_footprints` when every world has them (the fused
        pass then casts the rays itself), else None."""
        self._ray_args = (tuple(self.plan.ray_args(self.footprints)) if self.footprints is not None
                          else None)
        self.joined = None
        cls = type(self.worlds[0].backend)
        if (self._join and "join_batch" in cls.capabilities
                and all(type(w.backend) is cls for w in self.worlds)):
            self.joined = cls.join_batch([w.backend for w in self.worlds])
        self._steppers = [w.backend.step_with for w in self.worlds]

    # ---------------------------------------------------------------------------------------------------
    def reset(self, seeds: Sequence) -> None:
        """Start an episode in every world: ``seeds[b]`` as :meth:`World.reset` takes it."""
        if len(seeds) != self.size:
            raise ValueError(f"{len(seeds)} seeds for {self.size} worlds")
        for w, seed in zip(self.worlds, seeds, strict=True):
            w.reset(seed)
        self.load()

    def load(self) -> None:
        """Take every world's state after its :meth:`World.reset` (poses, cubes, lights, ground, orbits,
        scheduler order, generators) and start the batch's own state (IR buffers, cooldowns, LEDs) afresh:
        the batch's tick 0."""
        for b, w in enumerate(self.worlds):
            v = w.view
            self.poses[b] = v.poses
            self.cubes[b] = v.cubes
            self.carried[b] = v.carried
            self.cube_free[b] = v.cube_free
            self.lights[b] = v.lights
            self.ground[b] = v.ground
            for sl, orbit in w.orbits:
                self.orbit_angle[b, sl] = orbit.angle
                self.orbit_r[b, sl] = orbit.r
            if self.scheduler is not None:
                self._orders[b] = w.scheduler.order
            self.tx_on[b] = w.tx_override_on
        self.rngs = [w.rngs for w in self.worlds]
        self._bind_backends()
        k = self.prefetch
        self._draw_noise = BlockDraws([r.sensors for r in self.rngs], "standard_normal", k)
        self._draw_medium = BlockDraws([r.medium for r in self.rngs], "random", k)
        self._draw_tx = BlockDraws([r.actuators for r in self.rngs], "random", k)
        self.held[...] = 0.0
        self.sender[...] = -1
        self.selected[...] = 0
        self._cycle = 0
        self.cooldown[...] = 0
        self.speeds = np.zeros_like(self.speeds)  # the wheels start at rest
        self.leds[...] = 0
        self.grasped[...] = -1
        self.dropped[...] = -1
        self.resolved = False
        self.messages = None
        self.t = 0
        if self.scheduler is not None:
            self.task[:] = self._orders[:, self.scheduler.slot(0)]

    # ---------------------------------------------------------------------------------------------------
    def advance_scripted(self) -> None:
        """Step 1 in every world: light orbits at ``x_l(t)``, the task of tick ``t``."""
        K.scripted_batch(self.t, self.orbit_of, self.orbit_params, self.orbit_angle, self.orbit_r,
                         self.lights, self.sched, self._orders, self.task)

    def sense(self) -> np.ndarray:
        """Step 2 in every world: ``obs`` ``(B, N, I)`` (and the IR links) for the current state."""
        plan, w0 = self.plan, self.worlds[0]
        if self.fresh_obs:
            self.obs = np.empty_like(self.obs)
        if self.noise_on and self.noise.shape[1]:
            self.noise[...] = self._draw_noise.take(self.noise.shape[1])
        else:
            self.noise[...] = 0.0
        if self.footprints is not None:
            sense_worlds(SENSE_CAST, self._world_arrays, self._tables, self._ray_args, self.noise,
                         tuple(SenseOutputs(self.obs, self.sender, self.rays)))
        else:
            for b, w in enumerate(self.worlds):
                plan.run_arrays(self.poses[b], self.cubes[b], self.cube_free[b], self.lights[b], w0.walls,
                                int(self.task[b]), self.carried[b], self.ground[b], self.held[b],
                                self.noise[b], w.backend, self.obs[b], self.sender[b])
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
        deliver_batch(self.sender, messages, self._u_medium, cycle, self.held, self.selected)

    def tick(self, controller) -> dict[str, np.ndarray]:
        """One tick of every world (module docstring); returns the controller's actions (``B * N`` rows).

        ``controller.step(obs)`` gets ``(B * N, I)`` observations (rows world-major) and returns action
        blocks keyed by actuator, as the :class:`swarm2d.controller.Controller` protocol with ``B * N``
        robots. The decoded commands stay in :attr:`speeds`, :attr:`messages`, :attr:`grasped` and
        :attr:`dropped`.
        """
        w0 = self.worlds[0]
        B, N = self.size, self.n
        R = B * N
        self.advance_scripted()  # 1
        obs = self.sense()  # 2
        actions = dict(controller.step(obs.reshape(R, -1)))  # 3
        check_action_keys(actions, w0.actuator_of)  # 4
        a = actions.get("joint_velocity_actuator")
        # a new array each tick (a TickRecord keeps the last one), starting from the last tick's speeds (the
        # wheel acceleration limit ramps from them; zero at the episode's start)
        self.speeds = speeds = self.speeds.copy()
        if a is None:
            speeds[...] = 0.0
        else:
            a = np.ascontiguousarray(a, dtype=np.float64)
            if a.shape != (R, w0.wheels.width):
                raise ValueError(f"joint_velocity_actuator actions must be ({R}, 2), got {a.shape}")
            K.wheel_commands(a, w0.wheels.params.max_velocity, self.wheel_step, self._wheel_cols,
                             speeds.reshape(R, 2))
        if "led_actuator" in actions:
            self.leds[...] = w0.led.decode(actions["led_actuator"]).reshape(B, N)
        else:
            self.leds[...] = 0
        messages = None
        if "wireless_transmitter" in actions:
            tx = w0.transmitter
            m = np.ascontiguousarray(actions["wireless_transmitter"], dtype=np.float64)
            if m.shape != (R, tx.width):
                raise ValueError(f"wireless_transmitter actions must be ({R}, {tx.width}), got {m.shape}")
            tp = tx.params
            u = self._draw_tx.random(R) if tp.quantize else self._no_u
            messages = np.empty((B, N, tx.width))
            K.tx_commands(m, tp.quantize, tp.levels, tp.temperature, u, self._tx_scratch,
                          messages.reshape(R, -1))
            if w0.tx_override[0].size:
                K.override_messages(messages, *w0.tx_override, self.tx_on, self.task, self._num_tasks)
        self.messages = messages
        if w0.medium is not None:  # 5
            self.deliver(messages)
        if self.resolved:
            self.grasped[...] = -1
            self.dropped[...] = -1
            self.resolved = False
        if w0.grasp is not None:  # 6
            g = actions.get("grasp_actuator")
            if g is not None:
                g = np.asarray(g)
                if g.size != R:
                    raise ValueError(f"grasp_actuator actions must be ({R},), got {g.shape}")
            act = (np.asarray(g, dtype=np.int64).reshape(B, N) if g is not None else self._no_grasp)
            p = w0.grasp.params
            if K.grasp_prepare_batch(act, self.carried, self.cooldown, p.cooldown_mode == "cycles", p.reach,
                                     self.poses, self.cubes, self._blocked, self._flags):
                self.resolved = True
                for b in np.flatnonzero(self._flags):
                    self.grasped[b], self.dropped[b] = w0.grasp.resolve(
                        act[b], self.worlds[b].backend, self.poses[b], self.cubes[b], self.carried[b],
                        self._blocked[b], self.cooldown[b])
        if self.joined is not None:
            self.joined.step_with(speeds, self.poses, self.cubes, self.carried)
        else:
            for b, step in enumerate(self._steppers):
                step(speeds[b], self.poses[b], self.cubes[b], self.carried[b])
        K.cube_free_batch(self.carried, self.cube_free)
        self.t += 1
        return actions


def check_action_keys(actions: Mapping[str, object], actuator_of: Mapping[str, object]) -> None:
    """``ValueError`` for an action block keyed by no known actuator or by one the robots lack."""
    for key in actions:
        if key not in ACTUATOR_KEYS:
            raise ValueError(f"unknown action key {key!r}" + did_you_mean(key, ACTUATOR_KEYS))
        if actuator_of.get(key) is None:
            raise ValueError(f"action {key!r} given but the robots have no such actuator")


__all__ = ["WorldBatch", "BlockDraws", "check_action_keys"]
