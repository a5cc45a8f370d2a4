"""The controller protocol the world talks to, and scripted controllers for tests and benchmarks.

A controller maps the observation matrix ``obs`` ``(N, I)`` (rows = robots, columns = the observation
layout of :class:`swarm2d.world.World`) to a dict of action blocks keyed by actuator name:

* ``"joint_velocity_actuator"``: ``(N, 2)`` float in [-1, 1], ``[right, left]``;
* ``"grasp_actuator"``: ``(N,)`` int, 0 skip, 1 grasp, 2 drop;
* ``"wireless_transmitter"``: ``(N, M)`` float in [0, 1];
* ``"led_actuator"``: ``(N,)`` int, 0 off or a colour 1..C.

A key may be left out: the actuator idles that tick (wheels stop, no grasp, LED off, transmitter silent).
The neural controller (``neuro``) implements the same protocol; the world never imports it.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Protocol, runtime_checkable

import numpy as np

ACTUATOR_KEYS = ("joint_velocity_actuator", "grasp_actuator", "wireless_transmitter", "led_actuator")

Actions = dict[str, np.ndarray]


@runtime_checkable
class Controller(Protocol):
    """What the world needs from a controller."""

    def reset(self) -> None:
        """Restore the initial internal state (called by ``World.reset``)."""

    def step(self, obs: np.ndarray) -> Actions:
        """Actions for this tick from ``obs`` ``(N, I)`` float64."""


class ConstantController:
    """Returns the same actions every tick.

    Args:
        actions: actuator key -> block, broadcast to ``n`` robots (a ``(2,)`` wheel action becomes
            ``(n, 2)``, a scalar grasp action ``(n,)``).
        n: number of robots.
    """

    def __init__(self, actions: Mapping[str, object], n: int):
        self.n = n
        self.actions = {k: _broadcast(k, v, n) for k, v in actions.items()}

    def reset(self) -> None:
        return None

    def step(self, obs: np.ndarray) -> Actions:
        return {k: v.copy() for k, v in self.actions.items()}


class FunctionController:
    """Actions from a function ``fn(t, obs) -> dict`` of the tick count since reset and the observations.

    Records every observation it is given in :attr:`seen` when ``record`` is True (tests inspect them).
    """

    def __init__(self, fn: Callable[[int, np.ndarray], Mapping[str, object]], n: int, record: bool = False):
        self.fn = fn
        self.n = n
        self.t = 0
        self.record = record
        self.seen: list[np.ndarray] = []

    def reset(self) -> None:
        self.t = 0
        self.seen = []

    def step(self, obs: np.ndarray) -> Actions:
        if self.record:
            self.seen.append(np.array(obs, copy=True))
        out = {k: _broadcast(k, v, self.n) for k, v in self.fn(self.t, obs).items()}
        self.t += 1
        return out


def _broadcast(key: str, value, n: int) -> np.ndarray:
    if key not in ACTUATOR_KEYS:
        raise KeyError(f"unknown actuator key {key!r}; expected one of {ACTUATOR_KEYS}")
    arr = np.asarray(value)
    if key in ("grasp_actuator", "led_actuator"):
        return np.broadcast_to(arr.astype(np.int64), (n,)).copy()
    arr = arr.astype(np.float64)
    if arr.ndim <= 1:
        arr = np.broadcast_to(arr.reshape(1, -1), (n, max(arr.size, 1)))
    return np.array(arr, copy=True)


__all__ = ["Controller", "ConstantController", "FunctionController", "ACTUATOR_KEYS", "Actions"]
