"""check_backend passes on the real backends and each check catches the breakage it exists for."""

from __future__ import annotations

import numpy as np
import pytest

from backends import make_backend
from backends.base import RayHits
from backends.kinematic import KinematicBackend, push_out_of_segments
from backends.pymunk2d import Pymunk2DBackend
from swarm2d import testing
from swarm2d.testing import BackendCheckError, check_backend


@pytest.mark.parametrize("name", ["kinematic", "pymunk2d", "numba2d"])
def test_real_backends_pass_the_full_suite(name):
    report = check_backend(lambda: make_backend(name))
    assert set(report) == set(testing.CHECKS)
    assert report["no_escape"]["steps"] == 100_000 and report["no_escape"]["robots"] == 30
    assert report["drive_straight"]["relative_position_error"] < 1e-12
    assert report["agrees_with_kinematic"]["position_error"] < 1e-9
    assert report["rays_analytic"]["max_fraction_error"] < 1e-12


# -- deliberately wrong backends (kinematic subclasses: fast) ---------------------------------------
class SwappedWheels(KinematicBackend):
    def set_wheel_speeds(self, speeds):
        super().set_wheel_speeds(np.asarray(speeds)[:, ::-1])


class FastWheels(KinematicBackend):
    def set_wheel_speeds(self, speeds):
        super().set_wheel_speeds(1.05 * np.asarray(speeds))


class ThroughWalls(KinematicBackend):
    def add_walls(self, segments):  # rays still see walls, collisions do not
        super().add_walls(segments)
        self._ray_walls, self._walls = self._walls, np.zeros((0, 5))

    def cast_rays(self, start, end, ignore_robot=None):
        walls, self._walls = self._walls, getattr(self, "_ray_walls", self._walls)
        try:
            return super().cast_rays(start, end, ignore_robot)
        finally:
            self._walls = walls


class IgnoresReach(KinematicBackend):
    def grasp(self, robot, cube):
        if self._carried[robot] >= 0 or self._holder[cube] >= 0:
            return False
        self._carried[robot], self._holder[cube] = cube, robot
        self._sync_carried()
        return True


class SharesCubes(KinematicBackend):
    def grasp(self, robot, cube):
        holder = self._holder[cube]
        if holder >= 0:
            self._holder[cube] = -1
            ok = super().grasp(robot, cube)
            self._holder[cube] = holder if not ok else robot
            return ok
        return super().grasp(robot, cube)


class DropsCarried(KinematicBackend):
    def _sync_carried(self):  # the carried cube stays where it was grasped
        pass


class Nondeterministic(KinematicBackend):
    def __init__(self, **kw):
        super().__init__(**kw)
        self._noise = np.random.default_rng()  # fresh OS entropy: differs between instances

    def step(self):
        super().step()
        self._poses[:, :2] += self._noise.normal(0.0, 1e-12, self._poses[:, :2].shape)


class LongRays(KinematicBackend):
    def cast_rays(self, start, end, ignore_robot=None):
        h = super().cast_rays(start, end, ignore_robot)
        return RayHits(np.minimum(h.fraction * 1.001, 1.0), h.kind, h.index)


class NoInsideHits(KinematicBackend):
    def cast_rays(self, start, end, ignore_robot=None):
        h = super().cast_rays(start, end, ignore_robot)
        inside = h.fraction == 0.0
        return RayHits(np.where(inside, 1.0, h.fraction), np.where(inside, 0, h.kind).astype(np.int8),
                       np.where(inside, -1, h.index))


class Unwrapped(KinematicBackend):
    def step(self):
        v, omega = self.spec.body_velocity(self._speeds)
        th = self._poses[:, 2] + omega * self.dt
        super().step()
        self._poses[:, 2] = th


class EulerIntegrator(KinematicBackend):
    def step(self):
        v, omega = self.spec.body_velocity(self._speeds)
        p = self._poses.copy()
        p[:, 0] += v * np.cos(p[:, 2]) * self.dt
        p[:, 1] += v * np.sin(p[:, 2]) * self.dt
        p[:, 2] = np.mod(p[:, 2] + omega * self.dt + np.pi, 2 * np.pi) - np.pi
        p[:, 2] = np.where(p[:, 2] == -np.pi, np.pi, p[:, 2])
        if len(self._walls):
            p[:, :2] = push_out_of_segments(p[:, :2], self.spec.radius, self._walls)
        self._poses = p
        self._sync_carried()


class TunnellingPymunk(Pymunk2DBackend):
    """pymunk with its pixel-scale default slop and thin walls: robots escape (as measured in issue 2)."""

    def __init__(self, **kw):
        super().__init__(collision_slop=0.1, wall_radius=0.0, substeps=1, **kw)


class UndeclaredStepWith(KinematicBackend):
    """Overrides an optional member without declaring its capability."""

    def step_with(self, speeds, out_poses, out_cubes, out_carried):
        super().step_with(speeds, out_poses, out_cubes, out_carried)


class SkippingStepWith(Pymunk2DBackend):
    """Declares step_with (inherited) but its step_with forgets to step."""

    def step_with(self, speeds, out_poses, out_cubes, out_carried):
        self.set_wheel_speeds(speeds)
        out_poses[...] = self.robot_poses()
        out_cubes[...] = self.cube_poses()
        out_carried[...] = self.carried()


class WideFootprints(KinematicBackend):
    """Declares ray footprints that are not what cast_rays casts against."""

    def ray_footprints(self):
        r, h, seg = super().ray_footprints()
        return (r * 1.5, h, seg)


class UnknownCapability(KinematicBackend):
    capabilities = frozenset({"ray_footprints", "teleport"})


class RemembersEpisodes(KinematicBackend):
    """Its wheels wear: every step slows the next ones, and teleporting does not undo it (as Bullet's
    contact caches outlived a teleport), so an episode depends on the episodes before it."""

    def __init__(self, **kw):
        super().__init__(**kw)
        self._wear = 1.0

    def set_wheel_speeds(self, speeds):
        super().set_wheel_speeds(np.asarray(speeds) * self._wear)

    def step(self):
        super().step()
        self._wear *= 0.999


BROKEN = [
    (SwappedWheels, "check_spin_in_place"),
    (FastWheels, "check_drive_straight"),
    (ThroughWalls, "check_no_escape"),
    (TunnellingPymunk, "check_no_escape"),
    (IgnoresReach, "check_grasp"),
    (SharesCubes, "check_grasp"),
    (DropsCarried, "check_grasp"),
    (Nondeterministic, "check_determinism"),
    (LongRays, "check_rays_analytic"),
    (NoInsideHits, "check_ray_inside"),
    (Unwrapped, "check_spin_in_place"),
    (EulerIntegrator, "check_agrees_with_kinematic"),
    (SwappedWheels, "check_agrees_with_kinematic"),
    (FastWheels, "check_spin_in_place"),
    (UndeclaredStepWith, "check_capabilities"),
    (SkippingStepWith, "check_capabilities"),
    (WideFootprints, "check_capabilities"),
    (UnknownCapability, "check_capabilities"),
    (ThroughWalls, "check_capabilities"),
    (RemembersEpisodes, "check_capabilities"),
]


def test_capabilities_are_declared_by_the_classes():
    """The optional capabilities of the real backends, as their classes declare them."""
    from backends import backend_class
    caps = {n: backend_class(n).capabilities for n in ("kinematic", "pymunk2d", "numba2d", "pybullet3d")}
    assert caps == {"kinematic": {"ray_footprints"},
                    "pymunk2d": {"set_poses", "step_with", "ray_footprints"},
                    "numba2d": {"set_poses", "step_with", "ray_footprints", "join_batch"},
                    "pybullet3d": {"set_poses", "ray_footprints", "close", "visuals"}}
    with pytest.raises(NotImplementedError, match="'visuals' capability"):
        KinematicBackend().render_frame()
    with pytest.raises(NotImplementedError, match="'join_batch' capability"):
        KinematicBackend.join_batch([KinematicBackend()])


@pytest.mark.parametrize(("cls", "check"), BROKEN, ids=[f"{c.__name__}-{k}" for c, k in BROKEN])
def test_each_check_catches_its_breakage(cls, check):
    func = getattr(testing, check)
    kw = {"steps": 5000} if check == "check_no_escape" else {}
    with pytest.raises(BackendCheckError) as info:
        func(cls, **kw)
    assert info.value.check == check
    assert str(info.value).startswith(check + ":")
    # and check_backend reports it by name
    with pytest.raises(AssertionError, match=check):
        check_backend(cls, quick=True, checks=[check.removeprefix("check_")])


@pytest.mark.parametrize("cls", [EulerIntegrator, ThroughWalls, Nondeterministic])
def test_breakages_pass_the_checks_they_do_not_target(cls):
    """The checks are specific: e.g. an Euler integrator still drives straight and spins correctly."""
    check_backend(cls, quick=True, checks=["drive_straight", "spin_in_place", "rays_analytic"])


def test_check_backend_lists_every_failure_with_numbers():
    with pytest.raises(AssertionError) as info:
        check_backend(FastWheels, quick=True, checks=["drive_straight", "spin_in_place", "grasp"])
    text = str(info.value)
    assert "2 of 3 checks failed" in text
    assert "check_drive_straight" in text and "5.0000%" in text
    assert "check_spin_in_place" in text and "check_grasp" not in text


def test_check_backend_rejects_unknown_check_names():
    with pytest.raises(ValueError, match="valid: drive_straight"):
        check_backend(KinematicBackend, checks=["drive_fast"])
