"""Hand-built traces with known answers for the analysis tests."""

from __future__ import annotations

import numpy as np

from swarm2d.trace import Trace


def make_trace(robot_xy: np.ndarray, *, slots=None, lights=None, light_colors=("red", "yellow"),
               cube_xy=None, ground=None, nest=-1, informed=None, messages=None, activity=None,
               per_task=(0.5, 0.5), fitness=None) -> Trace:
    """A trace from positions ``(T, N, 2)``; defaults: lights at the origin and (3, 0), one slot."""
    robot_xy = np.asarray(robot_xy, dtype=np.float64)
    T, N = robot_xy.shape[:2]
    slots = np.array([[0, 0, T]] if slots is None else slots, dtype=np.int64)
    task = np.zeros(T, np.int64)
    for k, t0, t1 in slots:
        task[t0:t1] = k
    if lights is None:
        lights = np.zeros((T, len(light_colors), 2))
        if len(light_colors) > 1:
            lights[:, 1] = [3.0, 0.0]
    cube_xy = np.zeros((T, 0, 2)) if cube_xy is None else np.asarray(cube_xy, dtype=np.float64)
    cube = np.concatenate([cube_xy, np.zeros(cube_xy.shape[:2] + (1,))], axis=2)
    pose = np.concatenate([robot_xy, np.zeros((T, N, 1))], axis=2)
    per = np.asarray(per_task, dtype=np.float64)
    return Trace(
        robot_pose=pose, cube_pose=cube, light_xy=np.asarray(lights, dtype=np.float64),
        light_colors=np.array(light_colors),
        ground=np.zeros((0, 3)) if ground is None else np.asarray(ground),
        ground_colors=np.array(["grey"] * (0 if ground is None else len(ground))), nest=nest, task=task,
        slots=slots, informed=np.ones(N, bool) if informed is None else np.asarray(informed, bool),
        messages=np.zeros((T, N, 0)) if messages is None else np.asarray(messages, dtype=np.float64),
        activity=np.zeros((T, N, 0)) if activity is None else np.asarray(activity, dtype=np.float64),
        carried=np.full((T, N), -1), per_task_fitness=per,
        fitness=float(np.sqrt(np.prod(per))) if fitness is None else fitness,
        meta={"dt_s": 0.02, "backend": "synthetic", "seed": 0, "config_name": "test"})


def at_distances(dist: np.ndarray) -> np.ndarray:
    """``(T, N)`` distances -> ``(T, N, 2)`` positions on the x axis (distance to a light at the origin)."""
    dist = np.asarray(dist, dtype=np.float64)
    return np.stack([dist, np.zeros_like(dist)], axis=2)
