"""The reward of the environments (:mod:`swarm2d.env`): ``S(t)``, the experiment's fitness of the episode
so far, kept up to date tick by tick (docs/env.md, "Reward").
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from swarm2d.fitness import FitnessParams, steady_term

__all__ = ["TASK_KINDS", "RunningScore"]

#: the task kinds of the thesis's fitness functions (swarm2d.fitness): light pursuit of a colour (Eq.
#: 4.3-4.4) or cube transport to the nest under the yellow light (Eq. 4.5-4.7), per task index.
TASK_KINDS = {"task_switching": (("light", "red"), ("cubes", "yellow")),
               "communication": (("light", "red"), ("light", "yellow")),
               "light_switching": (("light", "red"), ("light", "yellow"))}


class RunningScore:
    """``S(t)`` of ``B`` episodes after every tick in O(B (N + M) S) numpy work per tick: the fitness of the
    episode so far, without re-reading the episode.

    Keeps, per world and task slot, the Eq. 4.3 transit sum and steady-state sum of the ticks so far and
    the slot's start and latest cube positions; ``S(t)`` is then Eq. 4.3-4.8 of those (the formulas of
    :func:`swarm2d.fitness.light_pursuit`, :func:`~swarm2d.fitness.cube_transport` and
    :func:`~swarm2d.fitness.geometric_mean` with the experiment's ``algorithm.fitness_params``), equal to
    the fitness function evaluated on the truncated episode to rounding (tests/test_reward.py). For the
    fitness names of :data:`TASK_KINDS`; other fitness functions are re-evaluated on the episode every
    tick.
    """

    def __init__(self, name: str, B: int, n_slots: int, light_colors: Sequence[str],
                 params: FitnessParams | None = None):
        kinds = TASK_KINDS[name]
        params = params or FitnessParams()
        self.lp, self.cp = params.light, params.cubes
        self.is_light = np.array([k == "light" for k, _c in kinds])
        self.light_of_task = np.array([light_colors.index(c) if k == "light" else 0 for k, c in kinds])
        self.yellow = light_colors.index("yellow") if "yellow" in light_colors else -1
        self.B, self.S, self.n_tasks = B, n_slots, len(kinds)

    def reset(self, cube_start: np.ndarray, ground: np.ndarray) -> None:
        """``cube_start`` ``(B, M, 2)`` before the first tick; ``ground`` ``(B, G, 3)``."""
        B, S = self.B, self.S
        self.transit = np.zeros((B, S))
        self.steady = np.zeros((B, S))
        self.length = np.zeros(S, dtype=np.int64)
        self.slot_task = np.zeros((B, S), dtype=np.int64)
        self.cube_prev = cube_start.copy()
        self.cube_start = np.repeat(cube_start[:, None], S, axis=1)
        self.cube_end = self.cube_start.copy()
        self.ground = ground
        self.nest_xy = np.zeros((B, 2))
        self.nest_r = np.zeros(B)

    def update(self, slot: int, task: np.ndarray, robot_xy: np.ndarray, light_xy: np.ndarray,
               cube_xy: np.ndarray) -> np.ndarray:
        """Add one tick (slot index ``slot``, tasks ``(B,)``, robot positions after the tick ``(B, N, 2)``,
        lights as sensed ``(B, L, 2)``, cubes after the tick ``(B, M, 2)``); returns ``S`` ``(B,)``."""
        lp, B = self.lp, self.B
        rows = np.arange(B)
        if self.length.sum() == 0 and self.yellow >= 0 and self.ground.shape[1]:  # the nest, at tick 0
            beacon = light_xy[:, self.yellow]
            k = np.argmin(np.linalg.norm(self.ground[:, :, :2] - beacon[:, None], axis=2), axis=1)
            self.nest_xy, self.nest_r = self.ground[rows, k, :2], self.ground[rows, k, 2]
        if self.length[slot] == 0:
            self.slot_task[:, slot] = task
            self.cube_start[:, slot] = self.cube_prev
        t = int(self.length[slot])
        self.length[slot] = t + 1
        light = self.is_light[task]
        if light.any():
            target = light_xy[rows, self.light_of_task[task]]
            d = np.linalg.norm(lp.counted(robot_xy) - target[:, None], axis=2)
            if t < lp.transit_steps:
                rho = max(lp.rho_start - lp.rho_slope * t, lp.rho_min)
                self.transit[:, slot] += np.where(light, np.maximum(1.0 - d / rho, 0.0).sum(axis=1), 0.0)
            else:
                self.steady[:, slot] += np.where(light, steady_term(d, lp).sum(axis=1), 0.0)
        self.cube_end[:, slot] = cube_xy
        self.cube_prev = cube_xy.copy()
        return self.score(len(lp.robots) or robot_xy.shape[1])

    def score(self, R: int) -> np.ndarray:
        """``S`` ``(B,)`` of the ticks added so far (and :attr:`per_task` ``(B, n_tasks)``, NaN where a task
        has not been scheduled yet)."""
        lp, cp = self.lp, self.cp
        L = self.length.astype(np.float64)
        active = self.length > 0
        n_tr = lp.transit_steps
        transit = self.transit / (n_tr * R)
        with np.errstate(divide="ignore", invalid="ignore"):
            short = transit * n_tr / np.maximum(L, 1.0)
            full = transit + self.steady / (np.maximum(L - n_tr, 1.0) * R)
        f_light = np.where(L <= n_tr, short, full)
        f_light = f_light / 2.0 if lp.normalize else f_light
        M = self.cube_start.shape[2]
        if M:
            nest = self.nest_xy[:, None, None]
            end_to_nest = np.linalg.norm(self.cube_end - nest, axis=3)
            start_to_nest = np.linalg.norm(self.cube_start - nest, axis=3)
            n_c = np.sum(self.nest_r[:, None, None] - end_to_nest > 0, axis=2)
            moved = np.linalg.norm(self.cube_end - self.cube_start, axis=3)
            d_c = np.where(end_to_nest < start_to_nest, np.minimum(moved / cp.displacement_norm, 1.0), 0.0)
            f_cube = np.maximum((n_c + d_c.sum(axis=2)) / (2.0 * M if cp.normalize else float(M)), 0.0)
        else:
            f_cube = np.zeros_like(f_light)
        f = np.where(self.is_light[self.slot_task], f_light, f_cube)
        out = np.zeros(self.B)
        per = np.zeros((self.B, self.n_tasks))
        self.per_task = per
        scheduled = np.zeros((self.B, self.n_tasks), dtype=bool)
        for k in range(self.n_tasks):
            mask = (self.slot_task == k) & active
            count = mask.sum(axis=1)
            scheduled[:, k] = count > 0
            per[:, k] = np.where(count > 0, (f * mask).sum(axis=1) / np.maximum(count, 1), 1.0)
        per[~scheduled] = np.nan  # as TaskScores.per_task: NaN for a task not scheduled yet
        for b in range(self.B):  # Eq. 4.8 over the scheduled tasks (swarm2d.fitness.geometric_mean)
            p = per[b, scheduled[b]]
            out[b] = 0.0 if p.size == 0 or np.any(p <= 0) else float(np.exp(np.mean(np.log(p))))
        return out
