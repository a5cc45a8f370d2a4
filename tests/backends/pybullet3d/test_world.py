"""pybullet 3D backend, its world: conformance, 2D/3D calibration, grasp, isolation (rays, URDF and frames:
test_rays.py, test_urdf.py, test_render.py beside this file).

The whole module needs pybullet (the optional ``bullet`` extra); CI installs it. The 10^5-step x 30-robot
no-escape run takes ~3 minutes here (wall, loaded VM), so the suite runs 10^4 steps; docs/pybullet.md
gives the figure of the full run.
"""

from __future__ import annotations

import subprocess
import sys
import textwrap

import numpy as np
import pytest

pb = pytest.importorskip("pybullet", reason="pybullet (the optional 'bullet' extra) is not installed")

from backends import make_backend  # noqa: E402
from backends.base import BodyKind, RobotSpec, arena_walls  # noqa: E402
from backends.kinematic import KinematicBackend  # noqa: E402
from backends.pybullet3d import PyBullet3DBackend  # noqa: E402
from swarm2d import testing  # noqa: E402
from swarm2d.testing import check_backend  # noqa: E402

#: 3D tolerances for check_backend (docs/pybullet.md): a dynamic robot lags each abrupt command jump by a
#: traction-limited spin-up (up to a few tenths of a radian), so the kinematic comparison restarts the
#: reference from the robot's pose ``AGREE_SETTLE`` steps (0.2 s) after each command switch and then
#: bounds the steady-state drive over the remaining 0.8 s of each segment (measured: 0.022 units,
#: 0.015 rad with 10 solver iterations).
AGREE_TOL = 0.03
AGREE_SETTLE = 10
ESCAPE_STEPS = 10_000


def _backend(**kw) -> PyBullet3DBackend:
    return PyBullet3DBackend(**kw)


def _unwrap_rate(thetas: np.ndarray, dt: float) -> float:
    return float(np.sum(np.mod(np.diff(thetas) + np.pi, 2 * np.pi) - np.pi) / ((len(thetas) - 1) * dt))


def test_check_backend_passes():
    report = check_backend(_backend, agree_tol=AGREE_TOL, agree_settle_steps=AGREE_SETTLE,
                           escape_steps=ESCAPE_STEPS)
    assert set(report) == set(testing.CHECKS)
    # default 2D tolerances hold for everything but the cumulative kinematic comparison
    assert report["drive_straight"]["relative_position_error"] < 0.005
    assert report["spin_in_place"]["relative_omega_error"] < 0.01
    assert report["rays_analytic"]["max_fraction_error"] < 1e-9
    assert report["no_escape"]["max_wall_overlap"] < 0.0
    assert report["determinism"]["max_difference"] == 0.0
    assert report["agrees_with_kinematic"]["position_error"] < AGREE_TOL


def test_settle_option_leaves_the_default_kinematic_check_alone():
    """agree_settle_steps=0 is the cumulative comparison (1e-6 for kinematic); N must be < switch_every."""
    report = testing.check_agrees_with_kinematic(KinematicBackend, steps=200)
    assert report["position_error"] <= 1e-6
    report = testing.check_agrees_with_kinematic(KinematicBackend, steps=200, settle_steps=10)
    assert report["position_error"] <= 1e-6
    with pytest.raises(ValueError, match="settle_steps"):
        testing.check_agrees_with_kinematic(KinematicBackend, steps=10, settle_steps=50)


def test_cumulative_kinematic_check_bounds_gross_errors():
    """Without the settle restart the 3D lags add up (measured ~0.6 units, ~1 rad), but stay bounded."""
    report = testing.check_agrees_with_kinematic(_backend, steps=300, tol=1.5)
    assert report["position_error"] > AGREE_TOL        # the restart is what makes the tight check possible


def test_check_backend_passes_with_numba_rays():
    check_backend(lambda: PyBullet3DBackend(rays="numba"), checks=["rays_analytic", "ray_inside", "grasp"])


def test_registry_and_alias():
    for name in ("pybullet3d", "3D"):
        b = make_backend(name)
        try:
            assert isinstance(b, PyBullet3DBackend)
        finally:
            b.close()


@pytest.mark.parametrize("cmd", [(10.0, 10.0), (10.0, -10.0), (15.0, 5.0), (-8.0, -8.0), (15.0, 15.0),
                                 (3.0, 3.0), (-13.0, 13.0)])
def test_calibration_matches_the_2d_world(cmd):
    """Forward speed and turn rate after 1 s of spin-up, over 3 s, are within 2 % of the 2D world's."""
    spec = RobotSpec()
    b = _backend()
    b.add_robots(spec, np.array([[0.0, 0.0, 0.3]]))
    b.set_wheel_speeds(np.array([cmd]))
    for _ in range(50):
        b.step()
    poses = [b.robot_poses()[0]]
    for _ in range(150):
        b.step()
        poses.append(b.robot_poses()[0])
    poses = np.array(poses)
    heading = np.column_stack([np.cos(poses[:-1, 2]), np.sin(poses[:-1, 2])])
    v = float(np.sum(np.diff(poses[:, :2], axis=0) * heading) / (150 * b.dt))
    omega = _unwrap_rate(poses[:, 2], b.dt)
    v_2d, omega_2d = (float(a[0]) for a in spec.body_velocity(np.array([cmd])))
    scale_v = max(abs(v_2d), 1e-9)
    scale_w = max(abs(omega_2d), 1e-9)
    if v_2d:
        assert abs(v / v_2d - 1) < 0.02, (v, v_2d)
    else:
        assert abs(v) < 0.02 * spec.wheel_radius * spec.max_wheel_speed_rad_s
    if omega_2d:
        assert abs(omega / omega_2d - 1) < 0.02, (omega, omega_2d)
    else:
        assert abs(omega) < 0.02 * scale_w + 1e-3, omega
    assert scale_v > 0 and scale_w > 0
    b.close()


def test_carried_cube_rides_on_top_without_collisions():
    b = _backend()
    b.add_robots(RobotSpec(), np.array([[0.0, 0.0, 0.0], [1.5, 0.0, np.pi]]))
    b.add_cubes(0.2, 0.1, np.array([[0.3, 0.0, 0.0]]))
    b.add_walls(arena_walls(10, 10))
    assert b.grasp(1, 0) is False           # out of reach
    assert b.grasp(0, 0) is True
    uid = b._cubes[0]
    z = pb.getBasePositionAndOrientation(uid, physicsClientId=b.client)[0][2]
    assert z > b.geometry["led_top"] > b.sensor_height
    # robot 1 drives through where the cube was: nothing to push
    b.set_wheel_speeds(np.array([[0.0, 0.0], [10.0, 10.0]]))
    for _ in range(40):
        b.step()
    assert np.allclose(b.cube_poses()[0], b.robot_poses()[0])
    assert b.robot_heights().max() < b.geometry["com"] + 1e-3   # nobody climbed onto anything
    b.release(0, np.array([-1.0, 1.0, 0.5]))
    assert b.carried().tolist() == [-1, -1]
    h = b.cast_rays(np.array([[-2.0, 1.0]]), np.array([[0.0, 1.0]]))
    assert (int(h.kind[0]), int(h.index[0])) == (BodyKind.CUBE, 0)
    b.close()


def test_robots_stay_upright_in_a_crowd():
    """30 robots at full speed among cubes for 30 s: nobody tips over, climbs or leaves the floor."""
    rng = np.random.default_rng(3)
    b = _backend()
    b.add_robots(RobotSpec(), np.column_stack([testing._grid(30, 4.0), rng.uniform(-np.pi, np.pi, 30)]))
    b.add_cubes(0.2, 0.1, np.column_stack([rng.uniform(-4, 4, (10, 2)), rng.uniform(-np.pi, np.pi, 10)]))
    b.add_walls(arena_walls(10, 10))
    worst_tilt = worst_z = 0.0
    for t in range(1500):
        if t % 50 == 0:
            b.set_wheel_speeds(testing._random_commands(rng, 30, b.spec.max_wheel_speed_rad_s))
        b.step()
        if t % 10 == 9:
            worst_z = max(worst_z, float(np.max(np.abs(b.robot_heights() - b.geometry["com"]))))
            for uid in b._robots:
                roll, pitch, _ = pb.getEulerFromQuaternion(
                    pb.getBasePositionAndOrientation(uid, physicsClientId=b.client)[1])
                worst_tilt = max(worst_tilt, abs(roll), abs(pitch))
    assert worst_tilt < 0.2 and worst_z < 0.02, (worst_tilt, worst_z)  # measured 0.083 rad, 0.0074
    b.close()


def test_cubes_are_pushed_and_stop():
    b = _backend()
    b.add_robots(RobotSpec(), np.array([[-1.0, 0.0, 0.0]]))
    b.add_cubes(0.2, 0.1, np.array([[-0.6, 0.0, 0.0]]))
    b.set_wheel_speeds(np.array([[10.0, 10.0]]))
    for _ in range(50):
        b.step()
    pushed = b.cube_poses()[0].copy()
    assert pushed[0] > -0.2                  # pushed ahead ~0.7 units
    b.set_robot_poses(np.array([[-3.0, 0.0, 0.0]]))
    for _ in range(50):
        b.step()
    stopped = b.cube_poses()[0].copy()
    for _ in range(50):
        b.step()
    assert np.max(np.abs(b.cube_poses()[0, :2] - stopped[:2])) < 1e-4
    b.close()


def test_instances_are_isolated_and_close_disconnects():
    def run(b: PyBullet3DBackend, cmd: float, steps: int = 60) -> np.ndarray:
        b.set_wheel_speeds(np.full((1, 2), cmd))
        for _ in range(steps):
            b.step()
        return b.robot_poses()

    solo = _backend()
    solo.add_robots(RobotSpec(), np.zeros((1, 3)))
    expect = run(solo, 10.0)
    solo.close()
    a, other = _backend(), _backend()
    assert a.client != other.client
    a.add_robots(RobotSpec(), np.zeros((1, 3)))
    other.add_robots(RobotSpec(), np.zeros((1, 3)))
    a.set_wheel_speeds(np.full((1, 2), 10.0))
    other.set_wheel_speeds(np.array([[-15.0, 7.0]]))
    for _ in range(60):
        a.step()
        other.step()
        other.step()
    assert np.array_equal(a.robot_poses(), expect)
    cid = other.client
    other.close()
    other.close()  # idempotent
    assert not pb.isConnected(physicsClientId=cid)
    a.close()


def test_backends_import_without_pybullet():
    code = textwrap.dedent("""
        import sys
        sys.modules["pybullet"] = None  # as if not installed
        import backends
        from backends import make_backend, UnknownBackendError
        make_backend("pymunk2d")
        try:
            make_backend("pybullet3d")
        except UnknownBackendError as exc:
            assert "not available" in str(exc)
        else:
            raise SystemExit("pybullet3d should be unavailable")
    """)
    subprocess.run([sys.executable, "-c", code], check=True)
