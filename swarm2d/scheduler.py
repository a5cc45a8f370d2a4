"""Scripted world objects: the task scheduler and the light orbit controller (thesis 4.1).

Both advance at step 1 of the tick (docs/world.md section 2), before the sensors read, so the state they set
at tick ``t`` (task, light position) is what the robots sense at tick ``t``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from swarm2d import tick_kernels as K

SLOT_MODES = ("equal", "original")
REPEAT_MODES = ("cycle", "reshuffle", "independent")
RADIUS_MODES = ("relax", "linear")
START_MODES = ("centre", "initial")


@dataclass(frozen=True)
class SchedulerParams:
    """The ``task_scheduler`` object.

    Attributes:
        num_tasks: number of tasks ``n_T``.
        num_slots: number of time slots.
        total_timesteps: episode length ``T`` in ticks.
        slot_mode: ``equal`` (thesis: slot of tick ``t`` is ``floor(t * num_slots / T)``, e.g. [0, T/2) and
            [T/2, T)) or ``original`` (slot length ``T // num_slots + 1``).
        repeat: with more slots than tasks, ``cycle`` repeats the episode's permutation (A-B-A-B) and
            ``reshuffle`` draws a fresh permutation for every block of ``num_tasks`` slots (A-B-B-A
            possible); ``independent`` draws every slot's task uniformly and independently, with
            replacement (A-A possible even with two slots: the original implementation's
            ``"replacement": true``).
    """

    num_tasks: int = 2
    num_slots: int = 2
    total_timesteps: int = 2000
    slot_mode: str = "equal"
    repeat: str = "cycle"


class TaskScheduler:
    """Which task is active at each tick; random order without replacement per episode.

    The order is one ``rng.permutation(num_tasks)`` per episode (``repeat="cycle"``: repeated until
    ``num_slots`` slots are filled; ``"reshuffle"``: a new permutation per block); with fewer slots than
    tasks the permutation is truncated, so the slots get distinct tasks. ``"independent"``: one
    ``rng.integers(num_tasks, size=num_slots)`` draw (with replacement).
    """

    def __init__(self, params: SchedulerParams):
        for name, value, modes in (("slot_mode", params.slot_mode, SLOT_MODES),
                                   ("repeat", params.repeat, REPEAT_MODES)):
            if value not in modes:
                raise ValueError(f"task_scheduler.{name} must be one of {modes}, got {value!r}")
        self.params = params
        self.order = np.arange(params.num_slots, dtype=np.int64) % params.num_tasks
        """``(num_slots,)`` task of each slot for the current episode."""

    def reset(self, rng: np.random.Generator) -> None:
        """Draw this episode's slot order."""
        p = self.params
        blocks = -(-p.num_slots // p.num_tasks)
        if p.repeat == "cycle":
            perm = rng.permutation(p.num_tasks)
            order = np.tile(perm, blocks)
        elif p.repeat == "independent":
            order = rng.integers(0, p.num_tasks, size=p.num_slots)
        else:
            order = np.concatenate([rng.permutation(p.num_tasks) for _ in range(blocks)])
        self.order = order[:p.num_slots].astype(np.int64)

    def slot(self, t: int) -> int:
        """Slot index of tick ``t`` (clamped to the last slot past ``total_timesteps``)."""
        p = self.params
        if p.slot_mode == "equal":
            s = (t * p.num_slots) // p.total_timesteps
        else:
            s = t // (p.total_timesteps // p.num_slots + 1)
        return int(min(max(s, 0), p.num_slots - 1))

    def slots(self, steps: int) -> np.ndarray:
        """``(steps,)`` int64: :meth:`slot` of every tick ``0 .. steps - 1`` (vectorised)."""
        p = self.params
        t = np.arange(steps, dtype=np.int64)
        s = (t * p.num_slots) // p.total_timesteps if p.slot_mode == "equal" else (
            t // (p.total_timesteps // p.num_slots + 1))
        return np.clip(s, 0, p.num_slots - 1)

    def task(self, t: int) -> int:
        """Task index active at tick ``t``."""
        return int(self.order[self.slot(t)])


@dataclass(frozen=True)
class OrbitParams:
    """``light_orbit_controller`` constants (thesis Eq. 4.1-4.2).

    Attributes:
        direction: +1 counter-clockwise (experiment 1), -1 clockwise (experiment 2).
        angular_step: ``Delta vartheta`` per tick, rad (thesis 0.01; original 0.005).
        target_radius: ``R`` (thesis 1.5; the original grew up to 2.5).
        radius_mode: ``relax`` (Eq. 4.1: ``r += (R - r) * radius_rate``) or ``linear`` (original:
            ``r = min(r + radius_step, R)``).
        radius_rate: relaxation rate, thesis 1/50.
        radius_step: linear growth per tick, original 0.004.
        start: ``centre`` (thesis: ``vartheta(0) = 0, r(0) = 0``) or ``initial`` (the polar coordinates of
            the light's initial position about ``centre_xy``).
        centre_xy: orbit centre.
    """

    direction: int = 1
    angular_step: float = 0.01
    target_radius: float = 1.5
    radius_mode: str = "relax"
    radius_rate: float = 1.0 / 50.0
    radius_step: float = 0.004
    start: str = "centre"
    centre_xy: tuple[float, float] = (0.0, 0.0)


ORBIT_ORIGINAL = dict(angular_step=0.005, target_radius=2.5, radius_mode="linear", start="initial")


class LightOrbitController:
    """Moves lights on the Eq. 4.1-4.2 orbit: ``vartheta(t+1) = vartheta(t) + d Delta vartheta``,
    ``r(t+1) = r(t) + (R - r(t)) / 50``, ``x_l(t) = c + r(t) (cos vartheta(t), sin vartheta(t))``.

    At tick ``t`` the light is at ``x_l(t)``: :meth:`advance` is a no-op at ``t = 0`` and one Eq. 4.1 step
    afterwards.

    Args:
        params: :class:`OrbitParams`.
        n: number of lights driven.
    """

    def __init__(self, params: OrbitParams, n: int):
        for name, value, modes in (("radius_mode", params.radius_mode, RADIUS_MODES),
                                   ("start", params.start, START_MODES)):
            if value not in modes:
                raise ValueError(f"light_orbit_controller.{name} must be one of {modes}, got {value!r}")
        self.params = params
        self.angle = np.zeros(n)
        self.r = np.zeros(n)
        p = params
        self._kparams = np.array([p.direction * p.angular_step, p.target_radius, p.radius_rate, p.radius_step,
                                  0.0 if p.radius_mode == "relax" else 1.0, p.centre_xy[0], p.centre_xy[1]],
                                 dtype=np.float64)

    @property
    def kparams(self) -> np.ndarray:
        """The ``params`` row of :func:`swarm2d.tick_kernels.orbit_advance` for this orbit ``(7,)``."""
        return self._kparams

    def reset(self, initial_xy: np.ndarray) -> np.ndarray:
        """Start the orbit; returns the positions ``(n, 2)`` at ``t = 0``."""
        c = np.asarray(self.params.centre_xy, dtype=np.float64)
        if self.params.start == "centre":
            self.angle[:] = 0.0
            self.r[:] = 0.0
        else:
            d = np.asarray(initial_xy, dtype=np.float64).reshape(-1, 2) - c
            self.angle[:] = np.arctan2(d[:, 1], d[:, 0])
            self.r[:] = np.hypot(d[:, 0], d[:, 1])
        return self.positions()

    def advance(self, t: int) -> np.ndarray:
        """Positions ``(n, 2)`` at tick ``t`` (advancing one Eq. 4.1 step for ``t > 0``)."""
        p = self.params
        if t > 0:
            self.angle += p.direction * p.angular_step
            if p.radius_mode == "relax":
                self.r += (p.target_radius - self.r) * p.radius_rate
            else:
                self.r = np.minimum(self.r + p.radius_step, max(p.target_radius, 0.0))
        return self.positions()

    def advance_into(self, t: int, out: np.ndarray) -> None:
        """:meth:`advance` writing the positions into ``out`` ``(n, 2)`` (one numba call, same numbers:
        :func:`swarm2d.tick_kernels.orbit_advance`)."""
        K.orbit_advance(self.angle, self.r, self._kparams, t, out)

    def positions(self) -> np.ndarray:
        """Eq. 4.2: ``c + r (cos vartheta, sin vartheta)``, ``(n, 2)``."""
        c = self.params.centre_xy
        return np.column_stack([c[0] + self.r * np.cos(self.angle), c[1] + self.r * np.sin(self.angle)])


def orbit_reference(params: OrbitParams, steps: int, initial_xy=(0.0, 0.0)) -> np.ndarray:
    """Eq. 4.1-4.2 evaluated in a plain loop: positions ``(steps, 2)`` for ``t = 0 .. steps - 1``."""
    cx, cy = params.centre_xy
    if params.start == "centre":
        th, r = 0.0, 0.0
    else:
        th = math.atan2(initial_xy[1] - cy, initial_xy[0] - cx)
        r = math.hypot(initial_xy[0] - cx, initial_xy[1] - cy)
    out = np.empty((steps, 2))
    for t in range(steps):
        if t > 0:
            th += params.direction * params.angular_step
            if params.radius_mode == "relax":
                r += (params.target_radius - r) * params.radius_rate
            else:
                r = min(r + params.radius_step, params.target_radius)
        out[t] = (cx + r * math.cos(th), cy + r * math.sin(th))
    return out


__all__ = ["SchedulerParams", "TaskScheduler", "OrbitParams", "LightOrbitController", "orbit_reference",
           "SLOT_MODES", "REPEAT_MODES", "RADIUS_MODES", "START_MODES", "ORBIT_ORIGINAL"]
