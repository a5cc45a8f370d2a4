"""pybullet 3D backend: conformance, 2D/3D calibration, rays vs the numba kernel, grasp, frames, isolation.

The whole module needs pybullet (the optional ``bullet`` extra); CI installs it. The 10^5-step x 30-robot
no-escape run takes ~3 minutes here (wall, loaded VM), so the suite runs 10^4 steps; docs/pybullet.md
gives the figure of the full run.
"""

from __future__ import annotations

import math
import subprocess
import sys
import textwrap
import xml.etree.ElementTree as ET
from importlib import resources

import numpy as np
import pytest

pb = pytest.importorskip("pybullet", reason="pybullet (the optional 'bullet' extra) is not installed")

from backends import make_backend  # noqa: E402
from backends.base import BodyKind, RobotSpec, arena_walls  # noqa: E402
from backends.kinematic import KinematicBackend  # noqa: E402
from backends.pybullet3d import IR_SHAPES, LED_SHAPE, PyBullet3DBackend, robot_urdf  # noqa: E402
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


def _random_world(rng: np.random.Generator, rays: str) -> PyBullet3DBackend:
    b = PyBullet3DBackend(rays=rays)
    n, m = 12, 8
    b.add_robots(RobotSpec(), np.column_stack([testing._grid(n, 3.5) + rng.uniform(-0.2, 0.2, (n, 2)),
                                               rng.uniform(-np.pi, np.pi, n)]))
    b.add_cubes(0.2, 0.1, np.column_stack([rng.uniform(-4.5, 4.5, (m, 2)), rng.uniform(-np.pi, np.pi, m)]))
    b.add_walls(arena_walls(10, 10))
    return b


def test_bullet_rays_agree_with_the_numba_kernel():
    """rayTestBatch (+ containment, exact fractions) and the numba kernel agree on random crowded arenas."""
    rng = np.random.default_rng(5)
    total = agree = 0
    for _ in range(3):
        b = _random_world(rng, "bullet")
        b.set_wheel_speeds(rng.uniform(-15, 15, (12, 2)))
        for _ in range(30):
            b.step()
        b.grasp(0, int(np.argmin(np.hypot(*(b.cube_poses()[:, :2] - b.robot_poses()[0, :2]).T))))
        start = rng.uniform(-4.8, 4.8, (400, 2))
        end = start + rng.uniform(-4, 4, (400, 2))
        ignore = rng.integers(-1, 12, 400)
        robots = b.robot_poses()
        own = ignore >= 0
        start[own] = robots[ignore[own], :2] + 0.05 * rng.standard_normal((int(own.sum()), 2))
        hb = b.cast_rays_bullet(start, end, ignore)
        hn = b.cast_rays_numba(start, end, ignore)
        same = (hb.kind == hn.kind) & (hb.index == hn.index)
        total += len(start)
        agree += int(same.sum())
        assert np.max(np.abs(hb.fraction[same] - hn.fraction[same])) < 1e-9
        inside = hn.fraction == 0.0
        assert np.array_equal(hb.fraction[inside & same], hn.fraction[inside & same])
        b.close()
    assert agree >= 0.995 * total, f"{total - agree} of {total} rays disagree"


def test_rays_ignore_own_body_and_see_robots_from_inside():
    b = _backend()
    b.add_robots(RobotSpec(), np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [3.0, 0.0, 0.0]]))
    b.add_walls(arena_walls(10, 10))
    r = b.spec.radius
    start = np.array([[0.0, 0.0], [0.0, 0.0], [-0.5, 0.0], [1.0, 0.0]])
    end = np.array([[2.0, 0.0], [2.0, 0.0], [2.0, 0.0], [3.0, 0.0]])
    h = b.cast_rays(start, end, np.array([0, -1, 0, -1]))
    assert (int(h.kind[0]), int(h.index[0])) == (BodyKind.ROBOT, 1)
    assert h.fraction[0] == pytest.approx((1.0 - r) / 2.0, abs=1e-12)
    assert (float(h.fraction[1]), int(h.index[1])) == (0.0, 0)   # inside robot 0, not ignored
    # enters robot 0 from outside, passes through it (ignored), hits robot 1
    assert (int(h.index[2]), h.fraction[2]) == (1, pytest.approx((1.5 - r) / 2.5, abs=1e-12))
    assert (float(h.fraction[3]), int(h.index[3])) == (0.0, 1)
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


def test_urdf_layout():
    spec = RobotSpec()
    shipped = resources.files("backends").joinpath("data", "epuck.urdf").read_text()
    assert shipped == robot_urdf(spec)
    b = _backend()
    b.add_robots(spec, np.zeros((1, 3)))
    uid, cid = b._robots[0], b.client
    names = [pb.getJointInfo(uid, j, physicsClientId=cid)[1].decode() for j in
             range(pb.getNumJoints(uid, physicsClientId=cid))]
    assert names == ["right_wheel_joint", "left_wheel_joint", "casters_joint"]   # 3 links, nothing else
    states = pb.getLinkStates(uid, [0, 1], physicsClientId=cid)
    assert states[0][4][1] == pytest.approx(-spec.wheel_separation / 2, abs=1e-6)   # right wheel at -y
    assert states[1][4][1] == pytest.approx(spec.wheel_separation / 2, abs=1e-6)
    # IR devices and the LED ring are visual shapes of the body link (URDF frame: on the wheel axle)
    body = ET.fromstring(robot_urdf(spec)).find("link[@name='body']")
    visuals = body.findall("visual")
    assert len(visuals) == 2 + 4 and len(body.findall("collision")) == 1
    led = visuals[LED_SHAPE]
    assert float(led.find("geometry/cylinder").get("radius")) == pytest.approx(0.75 * spec.radius)
    assert float(led.find("origin").get("xyz").split()[2]) + spec.wheel_radius == pytest.approx(
        b.geometry["body_top"] + 0.5 * b.geometry["led_height"])
    for k, shape in enumerate(IR_SHAPES):
        x, y, z = (float(v) for v in visuals[shape].find("origin").get("xyz").split())
        a = math.radians(90 * k)
        assert (x, y) == (pytest.approx(spec.radius * math.cos(a), abs=1e-6),
                          pytest.approx(spec.radius * math.sin(a), abs=1e-6))
        assert z + spec.wheel_radius == pytest.approx(b.sensor_height, abs=1e-6)
    assert len(pb.getVisualShapeData(uid, physicsClientId=cid)) == 6 + 2 + 2     # body 6, wheels, casters 2
    total = sum(pb.getDynamicsInfo(uid, j, physicsClientId=cid)[0] for j in range(-1, 3))
    assert total == pytest.approx(spec.mass, rel=1e-9)
    b.close()


def test_render_frame_shows_leds_lights_and_ground(tmp_path):
    plt = pytest.importorskip("matplotlib.pyplot")
    b = _backend()
    b.add_robots(RobotSpec(), np.array([[0.0, 0.0, 0.0], [2.0, -2.0, 1.0]]))
    b.add_cubes(0.2, 0.1, np.array([[0.0, 2.0, 0.0]]))
    b.add_walls(arena_walls(10, 10))
    b.add_lights(np.array([[3.0, 3.0]]), ["yellow"])
    b.add_ground_areas(np.array([[-3.0, 3.0, 1.0]]), ["black"])
    w, h = 160, 120
    for camera in ("top", "oblique"):
        b.set_led_colors(np.array([1, 3]))  # red, blue
        img = b.render_frame(w, h, camera)
        assert img.shape == (h, w, 3) and img.dtype == np.uint8
        floor = img[b.pixel_of((-1.0, -3.0, 0.0), w, h, camera)].astype(int)
        led = img[b.pixel_of((0.0, 0.0, b.geometry["led_top"]), w, h, camera)].astype(int)
        assert np.abs(led - floor).sum() > 100
        assert led[0] > 150 and led[1] < 60 and led[2] < 60              # red ring
        ground = img[b.pixel_of((-3.0, 3.0, 0.0), w, h, camera)].astype(int)
        assert ground.sum() < floor.sum() - 300                          # the black area
        b.set_led_colors(np.array([3, 3]))
        led2 = img2 = b.render_frame(w, h, camera)
        led2 = img2[b.pixel_of((0.0, 0.0, b.geometry["led_top"]), w, h, camera)].astype(int)
        assert led2[2] > 150 and led2[0] < 60                            # now blue
    b.set_light_positions(np.array([[-3.0, -3.0]]))
    b.render_frame(w, h, "top")
    path = tmp_path / "frame.png"
    plt.imsave(path, img)
    back = plt.imread(path)
    assert back.shape[:2] == (h, w)
    b.close()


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
