"""The read-only snapshot of a world at one tick (:class:`WorldView`): what fitness, tools and the
reference sensors of the tests look at."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from backends.base import RayHits

FloatArray = np.ndarray


@dataclass(frozen=True, eq=False)
class WorldView:
    """Read-only snapshot of the world at one tick: what sensors, the medium and fitness may look at.

    All arrays are read-only copies. Colours are integer codes into ``palette``.

    Attributes:
        t: tick index (0 at the first tick after reset).
        poses: ``(N, 3)`` robot poses ``[x, y, theta]``.
        radius: robot body radius.
        carried: ``(N,)`` index of the cube each robot carries, -1 for none.
        cubes: ``(M, 3)`` cube poses (carried cubes at their carrier).
        cube_free: ``(M,)`` bool, the cube is on the floor (not carried).
        cube_colors: ``(M,)`` colour codes.
        cube_side: cube side length.
        lights: ``(L, 2)`` light positions (ground projection).
        light_heights: ``(L,)`` height above the floor.
        light_ranges: ``(L,)`` range of coverage.
        light_colors: ``(L,)`` colour codes.
        ground: ``(G, 3)`` ground areas ``[x, y, radius]``.
        ground_colors: ``(G,)`` colour codes.
        walls: ``(W, 4)`` wall segments ``[x0, y0, x1, y1]``.
        task: current task index (-1 without a scheduler).
        num_tasks: number of tasks of the scheduler (0 without one).
        ir_heard: ``(N, S, M)`` IR receiver hold buffer (messages routed at the previous tick).
        leds: ``(N,)`` LED state (0 off, c = colour c); never sensed by robots.
        palette: colour names by code.
        cast_rays: the backend's ``cast_rays(start, end, ignore_robot) -> RayHits`` at this state.
    """

    t: int
    poses: FloatArray
    radius: float
    carried: np.ndarray
    cubes: FloatArray
    cube_free: np.ndarray
    cube_colors: np.ndarray
    cube_side: float
    lights: FloatArray
    light_heights: FloatArray
    light_ranges: FloatArray
    light_colors: np.ndarray
    ground: FloatArray
    ground_colors: np.ndarray
    walls: FloatArray
    task: int
    num_tasks: int
    ir_heard: FloatArray
    leds: np.ndarray
    palette: tuple[str, ...]
    cast_rays: Callable[..., RayHits]

    @classmethod
    def from_fields(cls, fields: dict) -> WorldView:
        """Construct from a dict of every field without the frozen dataclass's per-field ``__setattr__``
        (same object, several times cheaper; the world builds two views per tick)."""
        view = object.__new__(cls)
        object.__setattr__(view, "__dict__", fields)
        return view

    @property
    def n_robots(self) -> int:
        """Number of robots ``N``."""
        return int(self.poses.shape[0])

    def color_code(self, name: str) -> int:
        """Code of colour ``name`` (-1 if no object of the world has it)."""
        return self.palette.index(name) if name in self.palette else -1


def freeze(a, dtype=None) -> np.ndarray:
    """A read-only contiguous copy of ``a``."""
    out = np.array(a, dtype=dtype, copy=True, order="C")
    out.setflags(write=False)
    return out


__all__ = ["WorldView", "freeze"]
