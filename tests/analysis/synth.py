"""Synthetic episodes for the analysis tests and timing: plausible motion, known structure."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from swarm2d.trace import Trace


def orbit(T: int, phase: float = 0.0, radius: float = 1.5, step: float = 0.01,
          grow: bool = False) -> np.ndarray:
    """``(T, 2)`` light orbit of Eq. 4.1-4.2 (clockwise, ``step`` rad per tick)."""
    t = np.arange(T)
    r = radius * (1 - (49 / 50) ** t) if grow else np.full(T, radius)
    th = phase - step * t
    return np.stack([r * np.cos(th), r * np.sin(th)], axis=1)


def slots_for(order: Sequence[int], T: int) -> np.ndarray:
    """Equal slots ``[task, t0, t1)`` of an order over ``T`` ticks."""
    edges = np.linspace(0, T, len(order) + 1).round().astype(int)
    return np.array([[k, edges[j], edges[j + 1]] for j, k in enumerate(order)], dtype=np.int64)


def task_per_tick(slots: np.ndarray, T: int) -> np.ndarray:
    task = np.zeros(T, np.int64)
    for k, t0, t1 in slots:
        task[t0:t1] = k
    return task


def follow(target: np.ndarray, start: np.ndarray, gain: float, rng: np.random.Generator,
           noise: float = 0.02) -> np.ndarray:
    """``(T, 2)`` first-order lag toward a moving target, with noise."""
    T = len(target)
    out = np.empty((T, 2))
    p = np.asarray(start, dtype=np.float64).copy()
    steps = rng.normal(0.0, noise, (T, 2))
    for t in range(T):
        p += gain * (target[t] - p) + steps[t]
        out[t] = p
    return out


def _pose(xy: np.ndarray) -> np.ndarray:
    v = np.diff(xy, axis=0, prepend=xy[:1])
    th = np.arctan2(v[:, 1], v[:, 0])
    return np.concatenate([xy, th[:, None]], axis=1)


def _activity(task: np.ndarray, n: int, H: int, rng: np.random.Generator) -> np.ndarray:
    """``(T, n, H)`` rates from a rank-3 latent signal that depends on the task."""
    T = len(task)
    mix = rng.normal(0, 1, (3, H))
    t = np.arange(T)[:, None]
    lat = np.stack([np.where(task == 0, -1.0, 1.0)[:, None].repeat(n, 1),
                    np.sin(0.01 * t + np.arange(n)), np.cos(0.013 * t + np.arange(n))], axis=2)
    return 1 / (1 + np.exp(-(lat @ mix))) + rng.normal(0, 0.01, (T, n, H))


def communication_trace(rng: np.random.Generator, order: Sequence[int] = (0, 1), T: int = 2000, N: int = 4,
                        H: int = 13, K: int = 1, n_informed: int = 1) -> Trace:
    """Experiment 2: red and yellow lights in counterphase; robots follow the task's light (uninformed ones
    slower); informed robots send the task (0 for A2, 1 for B2), uninformed ones ~0."""
    slots = slots_for(order, T)
    task = task_per_tick(slots, T)
    lights = np.stack([orbit(T, 0.0), orbit(T, np.pi)], axis=1)
    target = lights[np.arange(T), task]
    informed = np.zeros(N, bool)
    informed[:n_informed] = True
    pose = np.stack([_pose(follow(target, rng.uniform(-1, 1, 2), 0.05 if informed[i] else 0.02, rng))
                     for i in range(N)], axis=1)
    msg = np.where(informed[None, :], task[:, None].astype(float), 0.03)
    msg = np.clip(msg + rng.normal(0, 0.02, (T, N)), 0, 1)[:, :, None].repeat(K, axis=2)
    per = rng.uniform(0.4, 0.9, 2)
    return Trace(robot_pose=pose, cube_pose=np.zeros((T, 0, 3)), light_xy=lights,
                 light_colors=np.array(["red", "yellow"]), ground=np.zeros((0, 3)),
                 ground_colors=np.zeros(0, dtype=str), nest=-1, task=task, slots=slots, informed=informed,
                 messages=msg, activity=_activity(task, N, H, rng), carried=np.full((T, N), -1),
                 per_task_fitness=per, fitness=float(np.sqrt(per.prod())),
                 meta={"dt_s": 0.02, "backend": "synthetic", "seed": 0, "config_name": "exp2"})


def task_switching_trace(rng: np.random.Generator, order: Sequence[int] = (0, 1), T: int = 2000, N: int = 2,
                         M: int = 3, H: int = 10, collect: int | None = None) -> Trace:
    """Experiment 1: a red light orbit (task 0) and cubes carried to the yellow-lit nest (task 1).

    ``collect`` cubes (default random) reach the nest during the first cube slot, the others stop halfway.
    """
    slots = slots_for(order, T)
    task = task_per_tick(slots, T)
    ground = np.array([[0.0, 2.5, 0.6], [-2.5, 0.0, 0.6], [2.5, 0.0, 0.6]])
    nest = int(rng.integers(3))
    red = orbit(T, 0.0, grow=True)
    lights = np.stack([red, np.repeat(ground[nest:nest + 1, :2], T, 0)], axis=1)
    n_ok = int(rng.integers(M + 1)) if collect is None else collect
    cubes = np.zeros((T, M, 3))
    start = rng.uniform(-0.5, 0.5, (M, 2))
    carried = np.full((T, N), -1)
    cube_slots = [(t0, t1) for k, t0, t1 in slots if k == 1]
    pos = start.copy()
    for c in range(M):
        cubes[:, c, :2] = start[c]
    for j, (t0, t1) in enumerate(cube_slots):
        for c in range(M):
            goal = ground[nest, :2] if (c < n_ok or j > 0) else (pos[c] + ground[nest, :2]) / 2
            s = np.clip((np.arange(t0, T) - t0) / (0.8 * (t1 - t0)), 0, 1)[:, None]
            cubes[t0:, c, :2] = pos[c] + s * (goal - pos[c])
            pos[c] = goal
        carried[t0: t0 + (t1 - t0) // 2, 0] = 0
    robot_target = np.where((task == 0)[:, None], red, cubes[:, 0, :2])
    pose = np.stack([_pose(follow(robot_target, rng.uniform(-1, 1, 2), 0.05, rng)) for _ in range(N)], axis=1)
    per = rng.uniform(0.3, 0.9, 2)
    return Trace(robot_pose=pose, cube_pose=cubes, light_xy=lights, light_colors=np.array(["red", "yellow"]),
                 ground=ground, ground_colors=np.array(["grey"] * 3), nest=nest, task=task, slots=slots,
                 informed=np.ones(N, bool), messages=np.zeros((T, N, 0)),
                 activity=_activity(task, N, H, rng), carried=carried, per_task_fitness=per,
                 fitness=float(np.sqrt(per.prod())),
                 meta={"dt_s": 0.02, "backend": "synthetic", "seed": 0, "config_name": "exp1"})


def history(G: int = 30) -> list[dict]:
    g = np.arange(G)
    best = 1 - np.exp(-g / 10)
    return [{"generation": int(i), "best": float(b), "mean": float(b / 2), "median": float(b / 2.2),
             "best_ever": float(np.max(best[: i + 1])), "n_failed": 0, "evaluations": int(20 * (i + 1)),
             "wall_time_s": 0.5 * i, "evals_per_s": 40.0} for i, b in zip(g, best, strict=True)]
