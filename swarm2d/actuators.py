"""Robot actuators (thesis section 3.3 and the 3.4 transmitter): action blocks -> commands.

Action keys (the controller's ``step`` returns a dict with some of them, see :mod:`swarm2d.controller`):

* ``joint_velocity_actuator`` ``(N, 2)`` in [-1, 1]: wheel speeds ``omega = omega_max a`` (thesis 3.3.1);
  column ``k`` drives joint ``joint_ids[k]`` (joint 0 = right wheel, 1 = left wheel).
* ``grasp_actuator`` ``(N,)`` int: 0 skip, 1 grasp, 2 drop (thesis 3.3.2).
* ``led_actuator`` ``(N,)`` int in ``{0, ..., C}`` (thesis 3.3.3); never sensed by robots.
* ``wireless_transmitter`` ``(N, M)`` in [0, 1] (thesis 3.4), optionally quantized.

Only the world calls these, and only through the backend contract (``set_wheel_speeds``, ``grasp``,
``release``, ``carried``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from backends.base import Backend
from swarm2d import tick_kernels as K

try:  # the clip ufunc itself: np.clip's Python wrapper costs ~1 us per call (same function, same numbers)
    from numpy._core.umath import clip as _clip
except ImportError:  # pragma: no cover - numpy < 2
    _clip = np.clip

GRASP_SKIP, GRASP_GRASP, GRASP_DROP = 0, 1, 2
COOLDOWN_MODES = ("cycles", "attempts")


@dataclass(frozen=True)
class WheelParams:
    """``joint_velocity_actuator``.

    Attributes:
        joint_ids: a permutation of [0, 1] (which action column drives which wheel).
        max_velocity: wheel speed limit ``omega_max``, rad/s.
        max_acceleration: wheel acceleration limit, rad/s^2 (not in the thesis, whose wheels take each
            command at once: the default ``inf``). Finite, each tick's wheel speed moves from the last
            tick's toward the command by at most ``max_acceleration * dt`` (a motor controller's ramp;
            docs/world.md, "Wheel acceleration").
    """

    joint_ids: tuple[int, ...] = (0, 1)
    max_velocity: float = 15.0
    max_acceleration: float = math.inf


@dataclass(frozen=True)
class GraspParams:
    """``grasp_actuator``.

    Attributes:
        reach: largest centre-to-centre robot-cube distance for a grasp (original 0.5).
        drop_distance: a dropped cube is put this far ahead of the robot centre (original 0.3).
        cooldown: cycles after a drop during which grasping is blocked (thesis 50).
        cooldown_mode: ``cycles`` (thesis: counted down every cycle) or ``attempts`` (original code:
            counted down only on blocked grasp attempts).
    """

    reach: float = 0.5
    drop_distance: float = 0.3
    cooldown: int = 50
    cooldown_mode: str = "cycles"


@dataclass(frozen=True)
class LEDParams:
    """``led_actuator`` with ``num_colors`` colours ``C`` (action 0 = off)."""

    num_colors: int = 1


@dataclass(frozen=True)
class TransmitterParams:
    """``wireless_transmitter``.

    Attributes:
        range: sender range.
        msg_length: message length ``M``.
        quantize: map each message to one of ``levels ** M`` grid symbols (components on
            ``linspace(0, 1, levels)``), sampled with ``softmax((1 - |m - q| / sqrt(M)) / temperature)``
            (the original code's behaviour).
        levels: ``K``, levels per component.
        temperature: softmax temperature (original 0.1).
    """

    range: float = 15.0
    msg_length: int = 1
    quantize: bool = False
    levels: int = 2
    temperature: float = 0.1


class WheelActuator:
    """Joint velocity actuator: ``(N, 2)`` actions in [-1, 1] -> wheel speeds ``[right, left]`` rad/s."""

    key = "joint_velocity_actuator"

    def __init__(self, params: WheelParams):
        self.params = params
        self.width = len(params.joint_ids)
        self._cols = np.asarray(params.joint_ids, dtype=np.int64)
        self._identity = tuple(params.joint_ids) == (0, 1)

    def decode(self, actions: np.ndarray) -> np.ndarray:
        """Wheel speeds ``(N, 2)`` rad/s: ``omega_max * clip(a, -1, 1)`` placed at ``joint_ids``.

        A NaN command is a wheel at rest (0 rad/s), so a network that produces NaN cannot make a pose NaN
        (docs/world.md, "NaN commands"); +-inf clip to +-1 like any other out-of-range value.
        """
        a = _clip(np.asarray(actions, dtype=np.float64), -1.0, 1.0)
        np.copyto(a, 0.0, where=np.isnan(a))
        if self._identity and a.ndim == 2 and a.shape[1] == 2:
            return np.multiply(self.params.max_velocity, a, out=a)  # a is already a fresh array
        speeds = np.zeros((a.shape[0], 2))
        speeds[:, self._cols] = self.params.max_velocity * a
        return speeds


class GraspActuator:
    """Grasp and drop actuator (thesis 3.3.2).

    Per cycle, in this order: (1) blocked = cooldown > 0, and in ``cycles`` mode every positive cooldown
    counts down by one; (2) robots with action 2 that carry a cube put it ``drop_distance`` ahead
    (``backend.release``) and start a cooldown of ``cooldown`` cycles; (3) robots with action 1 that carry
    nothing and are not blocked grasp the nearest free cube within ``reach``; robots closer to their cube go
    first (ties by index), so a cube is taken by one robot only. A drop at tick ``t`` therefore blocks
    grasps at ticks ``t + 1 ... t + cooldown``. In ``attempts`` mode (original code) the cooldown only
    counts down on blocked grasp attempts.

    Args:
        params: :class:`GraspParams`.
        n: number of robots.
    """

    key = "grasp_actuator"
    width = 1

    def __init__(self, params: GraspParams, n: int):
        if params.cooldown_mode not in COOLDOWN_MODES:
            raise ValueError(f"cooldown_mode must be one of {COOLDOWN_MODES}, got {params.cooldown_mode!r}")
        self.params = params
        self.cooldown = np.zeros(n, dtype=np.int64)
        """``(N,)`` remaining cooldown cycles."""
        self._blocked = np.zeros(n, dtype=np.bool_)
        self._none = np.full(n, -1, dtype=np.int64)  # "nothing grasped/dropped" (read-only, shared)
        self._none.setflags(write=False)

    def reset(self) -> None:
        """Clear the cooldowns."""
        self.cooldown[:] = 0

    def apply(
        self, actions: np.ndarray, backend: Backend, poses: np.ndarray, cubes: np.ndarray, carried: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Apply grasp/drop ``actions`` ``(N,)`` at ``poses`` (``(N, 3)``) and cube poses ``(M, 3)``.

        Returns ``(grasped, dropped)``, ``(N,)`` int64 cube index per robot (-1 for none; a shared
        read-only array when nothing happened).
        """
        act = np.asarray(actions)
        if act.dtype != np.int64 or act.ndim != 1:
            act = act.astype(np.int64).reshape(-1)
        n = act.size
        p = self.params
        carried = np.asarray(carried, dtype=np.int64)
        blocked = self._blocked
        if blocked.shape != (n,):
            blocked = self._blocked = np.zeros(n, dtype=np.bool_)
            self._none = np.full(n, -1, dtype=np.int64)
            self._none.setflags(write=False)
        cubes = np.asarray(cubes, dtype=np.float64)
        # step (1) and a quick "can anything happen?" test in one kernel; usually nothing can
        if K.grasp_prepare(act, carried, self.cooldown, p.cooldown_mode == "cycles", p.reach,
                           np.asarray(poses, dtype=np.float64), cubes, blocked) == K.GRASP_IDLE:
            return self._none, self._none
        return self.resolve(act, backend, poses, cubes, carried, blocked, self.cooldown)

    def resolve(self, act: np.ndarray, backend: Backend, poses: np.ndarray, cubes: np.ndarray,
                carried: np.ndarray, blocked: np.ndarray, cooldown: np.ndarray
                ) -> tuple[np.ndarray, np.ndarray]:
        """Steps (2)-(3) after :func:`swarm2d.tick_kernels.grasp_prepare` found that something can happen.

        ``act`` ``(N,)`` int64, ``blocked`` ``(N,)`` from step (1), ``cooldown`` ``(N,)`` (this actuator's,
        or one world's row of :class:`swarm2d.batch.WorldBatch`) updated in place. Returns ``(grasped,
        dropped)`` as :meth:`apply`.
        """
        p = self.params
        n = act.size
        m = len(cubes)
        carried = np.array(carried, dtype=np.int64)
        grasped = np.full(n, -1, dtype=np.int64)
        dropped = np.full(n, -1, dtype=np.int64)
        # the same kernels as the compiled episode (swarm2d.compiled), the backend calls in between
        drop_poses = np.zeros((n, 3))
        if K.grasp_drops(act, poses, carried, p.drop_distance, p.cooldown, cooldown, dropped, drop_poses):
            for i in np.flatnonzero(dropped >= 0):
                backend.release(int(i), drop_poses[i].copy())
        want = np.zeros(n, dtype=np.int64)
        order = np.zeros(n, dtype=np.int64)
        dist = np.zeros((n, m))
        held = np.zeros(m, dtype=np.bool_)
        k = K.grasp_candidates(act, carried, blocked, poses, cubes, p.reach, want, dist, order, held)
        for row in order[:k]:
            c = K.grasp_pick(dist, row, held)
            if c < 0:
                continue
            i = int(want[row])
            if backend.grasp(i, c):
                held[c] = True
                grasped[i] = c
        return grasped, dropped


class LEDActuator:
    """LED actuator: ``(N,)`` ints in ``{0, ..., C}`` (0 off), clipped into range; visible to the
    researcher and fitness only, never to robots."""

    key = "led_actuator"
    width = 1

    def __init__(self, params: LEDParams):
        self.params = params

    def decode(self, actions: np.ndarray) -> np.ndarray:
        """LED states ``(N,)`` int64."""
        return np.clip(np.asarray(actions).astype(np.int64).reshape(-1), 0, self.params.num_colors)


class Transmitter:
    """IR transmitter (thesis 3.4): messages ``(N, M)`` clipped to [0, 1], optionally quantized."""

    key = "wireless_transmitter"

    def __init__(self, params: TransmitterParams):
        if params.quantize and params.levels < 2:
            raise ValueError("wireless_transmitter.levels must be >= 2")
        self.params = params
        self.width = params.msg_length

    def decode(self, actions: np.ndarray, rng: np.random.Generator | None,
               uniforms: np.ndarray | None = None) -> np.ndarray:
        """Messages ``(N, M)``; with ``quantize`` one grid symbol per robot sampled with ``rng`` (one
        uniform per robot), or with the given ``uniforms`` ``(N,)`` (many worlds' draws, concatenated)."""
        m = _clip(np.asarray(actions, dtype=np.float64).reshape(-1, self.params.msg_length), 0.0, 1.0)
        if not m.flags.c_contiguous:
            m = np.ascontiguousarray(m)
        if not self.params.quantize:
            return m
        if uniforms is not None:
            u = uniforms
        else:
            u = rng.random(m.shape[0]) if rng is not None else np.full(m.shape[0], 0.5)
        out = np.empty_like(m)
        K.quantize_messages(m, self.params.levels, self.params.temperature, u, out)
        return out


__all__ = [
    "WheelParams",
    "GraspParams",
    "LEDParams",
    "TransmitterParams",
    "WheelActuator",
    "GraspActuator",
    "LEDActuator",
    "Transmitter",
    "GRASP_SKIP",
    "GRASP_GRASP",
    "GRASP_DROP",
    "COOLDOWN_MODES",
]
