"""Recorded episodes: what the analysis figures, ``swarm2d render`` and the transfer report read.

A :class:`Trace` holds one episode, ticks on the first axis, and is stored as an ``.npz`` file of plain
arrays (strings as unicode arrays, metadata as a JSON string), loaded with ``allow_pickle=False``.

Array fields and shapes (``T`` ticks, ``N`` robots, ``M`` cubes, ``L`` lights, ``G`` ground areas,
``H`` neurons, ``K`` message length, ``S`` slots):

============================  ===================  ==========================================================
field                         shape / dtype        meaning
============================  ===================  ==========================================================
``robot_pose``                (T, N, 3) float64    ``[x, y, theta]`` after each tick's physics step
``cube_pose``                 (T, M, 3) float64    cube poses (a carried cube is at its carrier)
``light_xy``                  (T, L, 2) float64    light positions
``light_colors``              (L,) str             colour name of each light
``ground``                    (G, 3) float64       ground areas ``[x, y, radius]``
``ground_colors``             (G,) str             their colours
``nest``                      () int64             index of the nest ground area (cube transport), -1 if none
``task``                      (T,) int64           task index in force at each tick
``slots``                     (S, 3) int64         ``[task, t0, t1)`` per slot
``informed``                  (N,) bool            robots that sense the task (False: task input replaced)
``messages``                  (T, N, K) float64    IR message each robot sent (K = 0 without IR)
``activity``                  (T, N, H) float64    firing rates ``u`` of the network (H = 0 if not recorded)
``carried``                   (T, N) int64         cube each robot carries, -1 for none
``per_task_fitness``          (n_tasks,) float64   each task's score over its slots
``fitness``                   () float64           the combined fitness (Eq. 4.8)
============================  ===================  ==========================================================

``meta`` (a dict, stored as JSON) holds at least ``dt_s`` (seconds per tick), ``backend``, ``seed`` and
``config_name``.
"""

from __future__ import annotations

import io
import json
import os
from dataclasses import dataclass, field, fields
from pathlib import Path

import numpy as np

from swarm2d.atomic import write_bytes_atomic
from swarm2d.errors import Swarm2DError

TRACE_VERSION = 1


class TraceError(Swarm2DError):
    """A trace file that is missing, corrupted or of another version."""


@dataclass
class Trace:
    """One recorded episode (see the module docstring for the fields)."""

    robot_pose: np.ndarray
    cube_pose: np.ndarray
    light_xy: np.ndarray
    light_colors: np.ndarray
    ground: np.ndarray
    ground_colors: np.ndarray
    nest: int
    task: np.ndarray
    slots: np.ndarray
    informed: np.ndarray
    messages: np.ndarray
    activity: np.ndarray
    carried: np.ndarray
    per_task_fitness: np.ndarray
    fitness: float
    meta: dict = field(default_factory=dict)

    @property
    def n_ticks(self) -> int:
        return int(self.robot_pose.shape[0])

    @property
    def n_robots(self) -> int:
        return int(self.robot_pose.shape[1])

    @property
    def dt_s(self) -> float:
        return float(self.meta.get("dt_s", 0.02))

    def light(self, color: str) -> np.ndarray:
        """``(T, 2)`` track of the first light of ``color``."""
        idx = np.flatnonzero(self.light_colors == color)
        if idx.size == 0:
            have = ", ".join(map(str, self.light_colors))
            raise TraceError(f"trace has no {color!r} light (lights: {have})")
        return self.light_xy[:, idx[0], :]

    def save(self, path: str | os.PathLike) -> Path:
        """Write to ``path`` (``.npz``) atomically (:func:`swarm2d.atomic.write_bytes_atomic`: temporary
        file, fsync, rename)."""
        path = Path(path)
        arrays = {}
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name == "meta":
                arrays["meta"] = np.array(json.dumps({**value, "trace_version": TRACE_VERSION}))
            else:
                arrays[f.name] = np.asarray(value)
        buf = io.BytesIO()
        np.savez_compressed(buf, **arrays)
        return write_bytes_atomic(path, buf.getvalue())

    @classmethod
    def load(cls, path: str | os.PathLike) -> Trace:
        """Read a trace written by :meth:`save`; a bad file raises :class:`TraceError` (one line)."""
        path = Path(path)
        try:
            with np.load(path, allow_pickle=False) as data:
                raw = {k: data[k] for k in data.files}
        except FileNotFoundError:
            raise TraceError(f"{path}: no such trace file") from None
        except Exception as exc:  # zipfile/npz errors come in many types
            raise TraceError(f"{path}: not a readable trace file ({type(exc).__name__}: {exc})") from None
        missing = [f.name for f in fields(cls) if f.name not in raw]
        if missing:
            raise TraceError(f"{path}: trace is missing {', '.join(missing)}")
        meta = json.loads(str(raw.pop("meta")))
        if meta.get("trace_version") != TRACE_VERSION:
            raise TraceError(f"{path}: trace version {meta.get('trace_version')!r}, expected {TRACE_VERSION}")
        raw["nest"] = int(raw["nest"])
        raw["fitness"] = float(raw["fitness"])
        return cls(meta=meta, **raw)
