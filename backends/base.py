"""The Backend contract: what a physics world must offer to swarm2d (numpy only).

Every physics world (the exact kinematic integrator, pymunk 2D, pybullet 3D) implements :class:`Backend`.
Sensors, the IR medium and the grasp actuator are written against this contract, never against engine
calls, so the same experiment runs unchanged on every backend; ``swarm2d.testing.check_backend`` is the
conformance suite each implementation passes (and checks that its declared capabilities are true).

Frames and units (docs/model.md):

* Lengths in config units (the thesis's Appendix A arena is 10 x 10, walls at +-5), time in seconds,
  angles in radians, theta wrapped to (-pi, pi].
* A robot pose is ``[x, y, theta]``; the robot's front is its local +x axis.
* Wheel speeds are ``[right, left]`` in rad/s (joint 0 = right wheel, joint 1 = left wheel). With wheel
  radius ``r`` and wheel separation ``b`` the body moves with ``v = r (w_r + w_l) / 2`` and turns at
  ``omega = r (w_r - w_l) / b`` (counter-clockwise positive).
"""

from __future__ import annotations

import enum
from collections.abc import Sequence
from dataclasses import dataclass
from typing import ClassVar

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]


class BodyKind(enum.IntEnum):
    """What a ray hit. Stored as int8 in :class:`RayHits`."""

    NONE = 0
    WALL = 1
    ROBOT = 2
    CUBE = 3


@dataclass(frozen=True)
class RobotSpec:
    """Geometry and limits of the e-puck-like differential-drive robot (config units, kg, rad/s).

    Defaults follow the thesis's original configuration (shared/reference/original-implementation.md):
    body radius 0.16, wheel radius 0.077, wheel separation 0.24, ~0.3 kg (thesis 3.1.1), 15 rad/s
    (experiment 1; experiment 2 used 13 rad/s).

    Attributes:
        radius: body radius; robots are discs of this radius.
        wheel_radius: wheel radius ``r``.
        wheel_separation: distance ``b`` between the two wheels.
        mass: body mass, kg.
        max_wheel_speed_rad_s: ``omega_max`` of the joint velocity actuator.
        grasp_reach: largest centre-to-centre distance at which a cube can be grasped.
        height: body height (used by 3D backends only).
    """

    radius: float = 0.16
    wheel_radius: float = 0.077
    wheel_separation: float = 0.24
    mass: float = 0.3
    max_wheel_speed_rad_s: float = 15.0
    grasp_reach: float = 0.5
    height: float = 0.15

    def __post_init__(self) -> None:
        for name in ("radius", "wheel_radius", "wheel_separation", "mass", "max_wheel_speed_rad_s",
                     "grasp_reach", "height"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0):
                raise ValueError(f"RobotSpec.{name} must be a positive number, got {value!r}")

    def body_velocity(self, speeds: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Forward speed ``v`` (units/s) and turn rate ``omega`` (rad/s) for wheel speeds ``(N, 2)``."""
        speeds = np.asarray(speeds, dtype=np.float64)
        v = 0.5 * self.wheel_radius * (speeds[:, 0] + speeds[:, 1])
        omega = self.wheel_radius * (speeds[:, 0] - speeds[:, 1]) / self.wheel_separation
        return v, omega


@dataclass(frozen=True)
class RayHits:
    """First hits of ``R`` rays cast from ``start`` to ``end``.

    Attributes:
        fraction: ``(R,)`` float64 in [0, 1], fraction along the ray of the first hit; 1.0 when nothing
            is hit. A ray that starts inside a body hits it at fraction 0.
        kind: ``(R,)`` int8 :class:`BodyKind` codes (``NONE`` when nothing is hit).
        index: ``(R,)`` int64 index of the hit body within its kind (robot, cube or wall index); -1 if none.
    """

    fraction: FloatArray
    kind: NDArray[np.int8]
    index: IntArray


def wrap_angle(theta: FloatArray | float) -> FloatArray:
    """Wrap angles to (-pi, pi]."""
    wrapped = np.mod(np.asarray(theta, dtype=np.float64) + np.pi, 2.0 * np.pi) - np.pi
    return np.where(wrapped <= -np.pi, wrapped + 2.0 * np.pi, wrapped)


def arena_walls(width: float, height: float) -> FloatArray:
    """The four walls ``(4, 4)`` ``[x0, y0, x1, y1]`` of a ``width x height`` arena centred at the origin."""
    hx, hy = 0.5 * width, 0.5 * height
    return np.array([[-hx, -hy, hx, -hy], [hx, -hy, hx, hy], [hx, hy, -hx, hy], [-hx, hy, -hx, -hy]],
                    dtype=np.float64)


def as_poses(poses: FloatArray) -> FloatArray:
    """``poses`` as a float64 ``(N, 3)`` array; ``ValueError`` for any other shape."""
    arr = np.asarray(poses, dtype=np.float64)
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise ValueError(f"poses must have shape (N, 3), got {arr.shape}")
    return arr


def check_index(i: int, n: int, what: str) -> int:
    """``int(i)`` if ``0 <= i < n``, else ``IndexError`` naming ``what``."""
    i = int(i)
    if not 0 <= i < n:
        raise IndexError(f"{what} index {i} out of range [0, {n})")
    return i


#: Optional capabilities a backend class may declare in :attr:`Backend.capabilities` (see there).
CAPABILITIES: frozenset[str] = frozenset({"set_poses", "step_with", "ray_footprints", "join_batch", "close",
                                          "visuals"})


class Backend:
    """A physics world stepping differential-drive robots, pushable cubes and static walls.

    Every backend subclasses this class. Bodies are added once (robots, then cubes, then walls, in any
    order of calls); their indices are their identities everywhere (sensors, controller rows, rays). Only
    ``swarm2d.world`` (and :class:`swarm2d.batch.WorldBatch`, which steps the worlds of a batch) writes to
    a backend.

    **Required**: the methods below that raise ``NotImplementedError`` here (``add_robots`` ..
    ``carried``), and the attributes :attr:`dt` and :attr:`spec`.

    **Attribute with a default**: :attr:`wall_radius` (0.0: walls are lines). A backend whose walls are
    thick sets it (float, config units): walls are capsules of that radius around their segments, for
    collisions and rays alike.

    **Optional capabilities**, declared by the class in :attr:`capabilities` (a frozenset of names from
    :data:`CAPABILITIES`), never discovered by ``getattr``. The base class implements each member with the
    contract's own calls, so a caller may always call it; a class declares a capability exactly when it
    overrides the member (``swarm2d.testing.check_capabilities`` checks both directions and the
    semantics):

    ==================  =============================================================================
    capability          member and what declaring it promises
    ==================  =============================================================================
    ``set_poses``       :meth:`set_poses` of its own (both at once; pymunk2d: one rebuild), with the
                        result of ``set_robot_poses`` then ``set_cube_poses``
    ``step_with``       :meth:`step_with` of its own (no copies of the state), the same numbers as
                        ``set_wheel_speeds``, ``step``, ``robot_poses``, ``cube_poses``, ``carried``
    ``ray_footprints``  :meth:`ray_footprints` may return footprints (it may still return None for an
                        instance, e.g. pybullet3d with ``rays="bullet"``); without it, always None
    ``join_batch``      the class method :meth:`join_batch` binds several instances to one shared
                        ``(B, ...)`` state stepped by one ``step_with(speeds (B, N, 2), ...)`` call
    ``close``           :meth:`close` releases engine resources (pybullet3d: its physics client); the
                        base's close does nothing; idempotent
    ``visuals``         rendering-only bodies and images: :meth:`add_lights`,
                        :meth:`set_light_positions`, :meth:`add_ground_areas`, :meth:`set_led_colors`,
                        :meth:`render_frame`; they move no number of the simulation. Without it they
                        raise ``NotImplementedError``
    ==================  =============================================================================
    """

    capabilities: ClassVar[frozenset[str]] = frozenset()
    """The optional capabilities this class implements (names from :data:`CAPABILITIES`)."""

    episode_kwargs: ClassVar[dict] = {}
    """Constructor keyword arguments an episode runner uses by default (its own ``backend_kwargs`` win)."""

    max_batch: ClassVar[int] = 64
    """Worlds an evaluator steps in lockstep per batch (a backend whose worlds are heavy, e.g. physics
    clients, sets 1)."""

    dt: float
    """Physics step, s."""

    spec: RobotSpec
    """The robots' spec (set by :meth:`add_robots`)."""

    wall_radius: float = 0.0
    """Radius of the wall capsules around their segments, config units (0: walls are lines)."""

    # -- required ------------------------------------------------------------------------------------
    def add_robots(self, spec: RobotSpec, poses: FloatArray) -> None:
        """Add ``N`` robots at ``poses`` ``(N, 3)`` ``[x, y, theta]``, at rest."""
        raise NotImplementedError

    def add_cubes(self, side: float, mass: float, poses: FloatArray) -> None:
        """Add ``M`` cubes of side ``side`` and mass ``mass`` (kg) at ``poses`` ``(M, 3)``."""
        raise NotImplementedError

    def add_walls(self, segments: FloatArray) -> None:
        """Add static wall segments ``(W, 4)`` ``[x0, y0, x1, y1]``."""
        raise NotImplementedError

    def set_robot_poses(self, poses: FloatArray) -> None:
        """Teleport all robots to ``poses`` ``(N, 3)`` with zero velocity."""
        raise NotImplementedError

    def set_cube_poses(self, poses: FloatArray) -> None:
        """Teleport all cubes to ``poses`` ``(M, 3)`` with zero velocity; carried cubes are released."""
        raise NotImplementedError

    def set_wheel_speeds(self, speeds: FloatArray) -> None:
        """Command wheel speeds ``(N, 2)`` ``[right, left]`` rad/s, held until the next call."""
        raise NotImplementedError

    def step(self) -> None:
        """Advance the world by ``dt`` seconds."""
        raise NotImplementedError

    def robot_poses(self) -> FloatArray:
        """Robot poses ``(N, 3)``, theta wrapped to (-pi, pi]; a copy."""
        raise NotImplementedError

    def cube_poses(self) -> FloatArray:
        """Cube poses ``(M, 3)``; carried cubes report the carrier's position; a copy."""
        raise NotImplementedError

    def cast_rays(self, start: FloatArray, end: FloatArray, ignore_robot: IntArray | None = None) -> RayHits:
        """First hit of each ray ``start[k] -> end[k]`` (``(R, 2)`` each) against robots, free cubes, walls.

        Carried cubes are not hit (they ride above the sensors). ``ignore_robot`` ``(R,)`` names one robot
        per ray that the ray passes through (the sensing robot's own body), -1 for none.
        """
        raise NotImplementedError

    def grasp(self, robot: int, cube: int) -> bool:
        """Attach ``cube`` to ``robot`` if it is free and within ``spec.grasp_reach``; True on success."""
        raise NotImplementedError

    def release(self, robot: int, pose: FloatArray) -> None:
        """Put the cube carried by ``robot`` (if any) down at ``pose`` ``[x, y, theta]``."""
        raise NotImplementedError

    def carried(self) -> IntArray:
        """``(N,)`` index of the cube each robot carries, -1 for none; a copy."""
        raise NotImplementedError

    # -- optional capabilities (class docstring) ---------------------------------------------------------
    def set_poses(self, robot_poses: FloatArray, cube_poses: FloatArray) -> None:
        """Capability ``set_poses``: teleport robots ``(N, 3)`` and cubes ``(M, 3)`` at once (an episode's
        start); here ``set_robot_poses`` then ``set_cube_poses``."""
        self.set_robot_poses(robot_poses)
        self.set_cube_poses(cube_poses)

    def step_with(self, speeds: FloatArray, out_poses: FloatArray, out_cubes: FloatArray,
                  out_carried: IntArray) -> None:
        """Capability ``step_with``: ``set_wheel_speeds(speeds)`` ``(N, 2)``, ``step()``, then the new robot
        poses ``(N, 3)``, cube poses ``(M, 3)`` and carried ``(N,)`` written into the ``out_*`` arrays (a
        batched world's one call per tick); here through the contract's calls."""
        self.set_wheel_speeds(speeds)
        self.step()
        out_poses[...] = self.robot_poses()
        out_cubes[...] = self.cube_poses()
        out_carried[...] = self.carried()

    def ray_footprints(self) -> tuple[float, float, FloatArray] | None:
        """Capability ``ray_footprints``: ``(robot_radius, cube_half_side, segments)`` when
        :meth:`cast_rays` is exactly :func:`backends.rays.cast_rays_kernel` on the footprints (robots:
        circles of ``robot_radius`` at :meth:`robot_poses`; cubes not carried: squares at
        :meth:`cube_poses`; walls: the ``(W, 5)`` capsules ``segments``), so that
        :class:`swarm2d.batch.WorldBatch` may cast many worlds' rays in one kernel call; None otherwise
        (here always)."""
        return None

    @classmethod
    def join_batch(cls, backends: Sequence[Backend]):
        """Capability ``join_batch``: bind ``backends`` (instances of this class with the same bodies) to
        one shared ``(B, ...)`` state; returns an object with ``step_with(speeds (B, N, 2), out_poses
        (B, N, 3), out_cubes (B, M, 3), out_carried (B, N))``. Here: ``NotImplementedError``."""
        raise NotImplementedError(f"{cls.__name__} does not declare the 'join_batch' capability")

    def close(self) -> None:
        """Capability ``close``: release engine resources (idempotent); here nothing to release."""

    def add_lights(self, xy: FloatArray, colors: Sequence, height: float = 0.8, radius: float = 0.15) -> None:
        """Capability ``visuals``: show ``L`` lights at ``xy`` ``(L, 2)`` in ``colors`` (rendering only)."""
        raise NotImplementedError(f"{type(self).__name__} does not declare the 'visuals' capability")

    def set_light_positions(self, xy: FloatArray) -> None:
        """Capability ``visuals``: move the lights shown to ``xy`` ``(L, 2)`` (rendering only)."""
        raise NotImplementedError(f"{type(self).__name__} does not declare the 'visuals' capability")

    def add_ground_areas(self, xyr: FloatArray, colors: Sequence) -> None:
        """Capability ``visuals``: show ground discs ``[x, y, radius]`` ``(G, 3)`` in ``colors``."""
        raise NotImplementedError(f"{type(self).__name__} does not declare the 'visuals' capability")

    def set_led_colors(self, codes: IntArray) -> None:
        """Capability ``visuals``: show each robot's LED colour code ``(N,)`` (rendering only)."""
        raise NotImplementedError(f"{type(self).__name__} does not declare the 'visuals' capability")

    def render_frame(self, width: int = 320, height: int = 240, camera: str | dict = "oblique") -> np.ndarray:
        """Capability ``visuals``: an RGB image ``(height, width, 3)`` uint8 of the world."""
        raise NotImplementedError(f"{type(self).__name__} does not declare the 'visuals' capability")


#: The members each capability names (what ``check_capabilities`` compares with the base class).
CAPABILITY_MEMBERS: dict[str, tuple[str, ...]] = {
    "set_poses": ("set_poses",),
    "step_with": ("step_with",),
    "ray_footprints": ("ray_footprints",),
    "join_batch": ("join_batch",),
    "close": ("close",),
    "visuals": ("add_lights", "set_light_positions", "add_ground_areas", "set_led_colors", "render_frame"),
}
