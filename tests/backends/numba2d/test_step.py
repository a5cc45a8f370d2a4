"""numba2d's step with known answers: pushing, Coulomb friction, head-on, sliding along walls, overlaps
corrected as position (bias), not momentum; the kernel against its numpy twin; batches against single
worlds; the numba cache's dependency lists. The narrow phase: test_contacts.py."""

from __future__ import annotations

import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from backends import numba2d as nb2
from backends.base import RobotSpec, arena_walls
from backends.numba2d import (
    Numba2DBackend,
    box_box,
    grasp_world,
    make_params,
    release_world,
    step_worlds,
    step_worlds_ref,
)

R = 0.16   # robot radius
H = 0.1    # cube half side
MU_G = 0.5 * 9.81


def _world(robots, cubes=None, **kw):
    b = Numba2DBackend(**kw)
    b.add_robots(RobotSpec(), np.asarray(robots, dtype=np.float64).reshape(-1, 3))
    if cubes is not None:
        b.add_cubes(0.2, 0.1, np.asarray(cubes, dtype=np.float64).reshape(-1, 3))
    b.add_walls(arena_walls(10, 10))
    return b


# -- motion with known answers ---------------------------------------------------------------------------
@pytest.mark.parametrize("substeps", [1, 2, 4])
def test_robot_pushes_cube_straight_at_its_speed(substeps):
    """Once in contact the cube moves with the robot; the robot loses exactly the friction's share.

    Steady state of one sub-step ``h``: friction takes ``dv = mu g h`` from the cube, the projection
    shares the overlap by inverse mass, so both move at ``v - dv m_cube / m_robot`` and never overlap.
    """
    b = _world([[0.0, 0.0, 0.0]], [[0.4, 0.0, 0.0]], substeps=substeps)
    b.set_wheel_speeds(np.array([[10.0, 10.0]]))
    v = 0.077 * 10.0
    lag = MU_G * (b.dt / substeps) * 0.1 / 0.3
    prev_r, prev_c, gaps = b.robot_poses()[0], b.cube_poses()[0], []
    for _ in range(100):
        b.step()
        r, c = b.robot_poses()[0], b.cube_poses()[0]
        gaps.append(c[0] - r[0] - (R + H))
        speed_r, speed_c = (r[0] - prev_r[0]) / b.dt, (c[0] - prev_c[0]) / b.dt
        prev_r, prev_c = r, c
    assert min(gaps) >= -1e-12                     # no penetration at the end of any step
    assert speed_c == pytest.approx(speed_r, abs=1e-9)
    assert speed_r == pytest.approx(v - lag, abs=1e-9)
    assert abs(c[1]) < 1e-12 and abs(c[2]) < 1e-12  # pushed face-on through its centre: no turn
    assert b.cube_velocities()[0, 0] == pytest.approx(speed_c, abs=1e-9)


def test_off_centre_push_turns_the_cube_counter_clockwise():
    b = _world([[0.0, -0.08, 0.0]], [[0.4, 0.0, 0.0]])
    b.set_wheel_speeds(np.array([[10.0, 10.0]]))
    for _ in range(25):
        b.step()
    assert b.cube_poses()[0, 2] > 0.05   # pushed below its centre towards +x: turns counter-clockwise


@pytest.mark.parametrize(("v0", "angle", "substeps"), [(1.0, 0.0, 2), (0.6, 2.0, 1), (1.3, -0.7, 4)])
def test_cube_given_a_speed_stops_after_the_coulomb_distance(v0, angle, substeps):
    """Speed drops by ``mu g h`` per sub-step: the distance is ``h sum_k (v0 - k mu g h)``, within ``v0 h``
    of the continuous ``v0^2 / (2 mu g)``; the cube keeps its direction and stops for good."""
    p = make_params(substeps=substeps)
    h = p[nb2.P_DT] / substeps
    robots = np.zeros((1, 0, 3))
    cubes = np.zeros((1, 1, 3))
    vel = np.array([[[v0 * math.cos(angle), v0 * math.sin(angle), 0.0]]])
    carried, holder = np.zeros((1, 0), dtype=np.int64), np.full((1, 1), -1)
    for _ in range(100):
        step_worlds(robots, cubes, vel, carried, holder, np.zeros((1, 0, 2)), np.zeros((0, 5)), p)
    dv = MU_G * h
    exact, speed = 0.0, v0
    while speed > dv:
        speed -= dv
        exact += speed * h
    dist = math.hypot(cubes[0, 0, 0], cubes[0, 0, 1])
    assert dist == pytest.approx(exact, abs=1e-12)
    assert abs(dist - v0 * v0 / (2 * MU_G)) <= v0 * h
    assert math.atan2(cubes[0, 0, 1], cubes[0, 0, 0]) == pytest.approx(angle, abs=1e-12)
    assert np.all(vel == 0.0)


def test_spinning_cube_stops_at_the_torque_limit():
    """Torque limit mu m g side / 3 over the moment m side^2 / 6: omega drops by mu g / h_side per second."""
    p = make_params(substeps=1)
    cubes = np.zeros((1, 1, 3))
    vel = np.array([[[0.0, 0.0, 8.0]]])
    step_worlds(np.zeros((1, 0, 3)), cubes, vel, np.zeros((1, 0), dtype=np.int64), np.full((1, 1), -1),
                np.zeros((1, 0, 2)), np.zeros((0, 5)), p)
    assert vel[0, 0, 2] == pytest.approx(8.0 - MU_G / H * 0.02, abs=1e-12)
    assert cubes[0, 0, 2] == pytest.approx(vel[0, 0, 2] * 0.02, abs=1e-15)


def test_cube_turn_rate_is_capped_at_the_robots_top_edge_speed():
    """No cube edge turns faster than a robot drives (0.077 * 15 / 0.1 = 11.55 rad/s; docs/numba2d.md)."""
    p = make_params(substeps=1)
    vel = np.array([[[0.0, 0.0, 40.0]]])
    step_worlds(np.zeros((1, 0, 3)), np.zeros((1, 1, 3)), vel, np.zeros((1, 0), dtype=np.int64),
                np.full((1, 1), -1), np.zeros((1, 0, 2)), np.zeros((0, 5)), p)
    assert vel[0, 0, 2] == pytest.approx(0.077 * 15.0 / H, abs=1e-12)


def test_head_on_robots_stop_without_passing():
    b = _world([[-1.0, 0.0, 0.0], [1.0, 0.0, math.pi]])
    b.set_wheel_speeds(np.full((2, 2), 15.0))
    gaps = []
    for _ in range(150):
        b.step()
        p = b.robot_poses()
        gaps.append(p[1, 0] - p[0, 0])
    assert min(gaps) >= 2 * R - 1e-12
    np.testing.assert_allclose(b.robot_poses()[:, 0], [-R, R], atol=1e-9)  # met in the middle, stopped
    # the head-on balance is unstable (frictionless discs): rounding's 1e-17 sideways offset grows by
    # (1 + depth / 2R) per sub-step, to ~1e-9 here; they would slide round each other, never through
    np.testing.assert_allclose(b.robot_poses()[:, 1], 0.0, atol=1e-6)


@pytest.mark.parametrize(("hold", "substeps"), [(0.0, 1), (0.5, 1), (0.68, 2), (0.9, 1)])
def test_a_robot_pushing_an_idle_one_moves_the_pair_at_the_held_share_of_its_speed(hold, substeps):
    """Motors that hold (``robot_hold``): a robot driving head-on into an idle one takes ``1 / (2 - hold)``
    of each correction, so the touching pair moves at ``(1 - hold) / (2 - hold)`` of its free speed ``r w``
    (1/2 at hold 0: two free discs); they stay in contact, on the axis, unturned."""
    w = 15.0
    v = RobotSpec().wheel_radius * w
    b = _world([[-2.0, 0.0, 0.0], [-1.6, 0.0, 0.0]], robot_hold=hold, substeps=substeps)
    b.set_wheel_speeds(np.array([[w, w], [0.0, 0.0]]))
    for _ in range(20):  # 0.4 s: contact made (the gap 0.08 closes in 0.07 s)
        b.step()
    p0 = b.robot_poses().copy()
    for _ in range(50):
        b.step()
    p1 = b.robot_poses()
    speed = (p1[:, 0] - p0[:, 0]) / (50 * 0.02)
    np.testing.assert_allclose(speed, (1 - hold) / (2 - hold) * v, rtol=1e-9)
    np.testing.assert_allclose(p1[1, 0] - p1[0, 0], 2 * R, atol=1e-9)
    np.testing.assert_allclose(p1[:, 1:], 0.0, atol=1e-12)


def test_holding_changes_nothing_between_robots_driving_into_each_other():
    """Both drive into the contact (each weighs 1): the equal split, to the last bit of hold 0's run."""
    runs = []
    for hold in (0.0, 0.68):
        b = _world([[-1.0, 0.05, 0.0], [1.0, 0.0, math.pi]], robot_hold=hold)
        b.set_wheel_speeds(np.full((2, 2), 15.0))
        for _ in range(100):
            b.step()
        runs.append(b.robot_poses().copy())
    np.testing.assert_array_equal(runs[0], runs[1])
    with pytest.raises(ValueError, match="robot_hold"):
        Numba2DBackend(robot_hold=1.0)


@pytest.mark.parametrize("angle", [math.pi / 4, math.pi / 6])
def test_robot_against_a_wall_at_an_angle_slides_along_it(angle):
    """Driving into the bottom wall at ``angle`` without contact friction: pinned at the wall's face,
    sliding at ``v cos(angle)``, heading kept."""
    b = _world([[0.0, -4.6, -angle]], contact_friction=0.0)
    b.set_wheel_speeds(np.full((1, 2), 15.0))
    v = 0.077 * 15.0
    xs = []
    for _ in range(100):
        b.step()
        xs.append(b.robot_poses()[0, 0])
    face = -5.0 + 0.05 + R
    assert b.robot_poses()[0, 1] == pytest.approx(face, abs=1e-12)
    assert (xs[-1] - xs[-2]) / b.dt == pytest.approx(v * math.cos(angle), rel=1e-9)
    assert b.robot_poses()[0, 2] == pytest.approx(-angle, abs=1e-12)


@pytest.mark.parametrize("angle", [math.pi / 4, math.pi / 6, 0.2])
def test_wall_friction_turns_a_robot_to_face_the_wall_as_pymunk2d(angle):
    """With contact friction (default 0.2) the wall's friction turns a robot driving into it at an angle
    until it faces the wall and stops sliding, along pymunk2d's path (its friction 0.3; docs/numba2d.md):
    headings after 0.2, 0.5 and 2 s within 0.03 rad, distance slid within 0.05 units."""
    from backends.pymunk2d import Pymunk2DBackend

    paths = []
    for make in (Numba2DBackend, Pymunk2DBackend):
        b = make()
        b.add_robots(RobotSpec(), np.array([[0.0, -4.7, -angle]]))
        b.add_walls(arena_walls(10, 10))
        b.set_wheel_speeds(np.full((1, 2), 15.0))
        poses = []
        for _ in range(100):
            b.step()
            poses.append(b.robot_poses()[0])
        paths.append(np.array(poses))
    ours, theirs = paths
    np.testing.assert_allclose(ours[[9, 24, 99], 2], theirs[[9, 24, 99], 2], atol=0.03)
    assert abs(ours[-1, 0] - theirs[-1, 0]) < 0.05
    if angle > 0.5:
        assert ours[-1, 2] == pytest.approx(-math.pi / 2, abs=0.01)   # facing the wall
    assert ours[:, 1].min() >= -5.0 + 0.05 + R - 1e-12               # never inside it


def test_cube_collision_conserves_momentum_without_floor_friction():
    """Projection shares each correction by inverse mass, so cube-cube contacts conserve momentum."""
    p = make_params(cube_friction=0.0)
    cubes = np.array([[[0.0, 0.0, 0.0], [0.35, 0.05, 0.3]]])
    vel = np.array([[[1.0, 0.0, 0.0], [0.0, 0.0, 0.0]]])
    total = vel[0, :, :2].sum(axis=0)
    for _ in range(30):
        step_worlds(np.zeros((1, 0, 3)), cubes, vel, np.zeros((1, 0), dtype=np.int64), np.full((1, 2), -1),
                    np.zeros((1, 0, 2)), np.zeros((0, 5)), p)
    assert vel[0, 1, 0] > 0.3                          # the second cube was hit and moves on
    np.testing.assert_allclose(vel[0, :, :2].sum(axis=0), total, atol=1e-12)
    assert box_box(*cubes[0, 0, :2], math.cos(cubes[0, 0, 2]), math.sin(cubes[0, 0, 2]), *cubes[0, 1, :2],
                   math.cos(cubes[0, 1, 2]), math.sin(cubes[0, 1, 2]), H)[0] <= 1e-12


def test_cubes_pushed_into_a_corner_stay_inside():
    """A robot shoving three cubes into the arena's corner for 10 s: nothing passes a wall's face."""
    b = _world([[3.5, 3.5, math.pi / 4]], [[3.9, 3.9, 0.0], [4.2, 4.0, 0.4], [4.0, 4.3, -0.3]])
    b.set_wheel_speeds(np.full((1, 2), 15.0))
    worst = 0.0
    for _ in range(500):
        b.step()
        worst = max(worst, float(np.max(np.abs(b.cube_poses()[:, :2]))))
    assert worst <= 5.0 - 0.05 - H + 1e-6


# -- the kernel, its twin, batches -------------------------------------------------------------------------
def _random_state(rng, nw, n, m, side=3.0):
    rob = np.concatenate([rng.uniform(-0.45 * side, 0.45 * side, (nw, n, 2)), rng.uniform(-3, 3, (nw, n, 1))],
                         axis=2)
    cub = np.concatenate([rng.uniform(-0.45 * side, 0.45 * side, (nw, m, 2)), rng.uniform(-3, 3, (nw, m, 1))],
                         axis=2)
    vel = rng.normal(0.0, 0.3, (nw, m, 3))
    return rob, cub, vel, np.full((nw, n), -1, dtype=np.int64), np.full((nw, m), -1, dtype=np.int64)


@pytest.mark.parametrize(("seed", "substeps", "hold"), [(0, 2, 0.0), (1, 1, 0.0), (2, 3, 0.0), (3, 2, 0.68)])
def test_step_worlds_equals_its_numpy_twin(seed, substeps, hold):
    """Crowded worlds (12 robots, 8 cubes in 3 x 3, one cube carried, one released mid-run): every step
    of the kernel equals the twin's from the same state, to the last bit (also with motors that hold)."""
    rng = np.random.default_rng(seed)
    state = list(_random_state(rng, 3, 12, 8))
    walls = np.vstack([np.column_stack([arena_walls(3, 3), np.full(4, 0.05)]), [0.0, -0.5, 0.3, 0.4, 0.02]])
    p = make_params(substeps=substeps, iterations=4, robot_hold=hold)
    p[nb2.P_REACH] = 10.0
    assert grasp_world(*state, p, 0, 0, 0)
    assert grasp_world(*state, p, 2, 3, 5)
    contacts = 0
    for t in range(120):
        if t == 60:
            release_world(*state, 2, 3, 0.2, 0.3, 4.0)
        wheels = rng.uniform(-16, 16, (3, 12, 2))
        a = [x.copy() for x in state]
        b = [x.copy() for x in state]
        step_worlds(*a, wheels, walls, p)
        step_worlds_ref(*b, wheels, walls, p)
        for x, y in zip(a, b, strict=True):
            np.testing.assert_array_equal(x, y)
        contacts += int(np.any(np.abs(a[2] - state[2]) > 0.5))
        state = a
    assert contacts > 10  # the run did exercise collisions
    assert state[3][0, 0] >= 0 and state[3][2, 3] == -1


def test_batch_equals_single_worlds_and_rows_stay_bound():
    rng = np.random.default_rng(4)
    starts = [(_random_state(rng, 1, 6, 3, side=2.0)) for _ in range(3)]

    def make(k):
        b = _world(starts[k][0][0], starts[k][1][0])
        return b

    alone = [make(k) for k in range(3)]
    joined = [make(k) for k in range(3)]
    batch = Numba2DBackend.join_batch(joined)
    assert joined[1].grasp(0, 0) == alone[1].grasp(0, 0)
    poses, cubes, carried = np.zeros((3, 6, 3)), np.zeros((3, 3, 3)), np.zeros((3, 6), dtype=np.int64)
    for t in range(80):
        speeds = rng.uniform(-15, 15, (3, 6, 2))
        for k in range(3):
            alone[k].set_wheel_speeds(speeds[k])
            alone[k].step()
        batch.step_with(speeds, poses, cubes, carried)
        for k in range(3):
            np.testing.assert_array_equal(poses[k], alone[k].robot_poses())
            np.testing.assert_array_equal(cubes[k], alone[k].cube_poses())
            np.testing.assert_array_equal(joined[k].robot_poses(), alone[k].robot_poses())
        if t == 40:  # a reset through the contract writes the shared row
            joined[2].set_poses(starts[0][0][0], starts[0][1][0])
            alone[2].set_poses(starts[0][0][0], starts[0][1][0])
    with pytest.raises(RuntimeError, match="batch"):
        joined[0].add_walls(arena_walls(2, 2))


def test_arrays_are_the_backends_state_for_the_compiled_step():
    """Stepping ``arrays()`` with step_worlds is the backend's own step (writes land in the backend)."""
    a, b = _world([[0, 0, 0], [0.3, 0.1, 1.0]], [[0.5, 0.0, 0.2]]), _world(
        [[0, 0, 0], [0.3, 0.1, 1.0]], [[0.5, 0.0, 0.2]])
    speeds = np.array([[15.0, 12.0], [-5.0, 15.0]])
    st = a.arrays()
    assert st["robots"].shape == (1, 2, 3) and st["holder"].shape == (1, 1)
    st["wheels"][0] = speeds
    b.set_wheel_speeds(speeds)
    for _ in range(20):
        step_worlds(st["robots"], st["cubes"], st["cube_vel"], st["carried"], st["holder"], st["wheels"],
                    st["walls"], st["params"])
        b.step()
    np.testing.assert_array_equal(a.robot_poses(), b.robot_poses())
    np.testing.assert_array_equal(a.cube_poses(), b.cube_poses())


def test_backend_on_the_twin_equals_the_kernel():
    a, b = _world([[0, 0, 0], [0.3, 0.1, 1.0]], [[0.5, 0.0, 0.2]]), _world(
        [[0, 0, 0], [0.3, 0.1, 1.0]], [[0.5, 0.0, 0.2]], use_numba=False)
    for wld in (a, b):
        wld.set_wheel_speeds(np.array([[15.0, 12.0], [-5.0, 15.0]]))
        for _ in range(30):
            wld.step()
    np.testing.assert_array_equal(a.robot_poses(), b.robot_poses())
    np.testing.assert_array_equal(a.cube_poses(), b.cube_poses())


def test_set_poses_and_bad_arguments():
    b = _world([[0.0, 0.0, 0.0]], [[0.3, 0.0, 0.0], [2.0, 2.0, 0.0]])
    assert b.grasp(0, 0)
    b.set_wheel_speeds(np.array([[15.0, 10.0]]))
    b.set_robot_poses(np.array([[1.0, -1.0, 7.0]]))
    np.testing.assert_allclose(b.robot_poses(), [[1.0, -1.0, 7.0 - 2 * math.pi]])
    np.testing.assert_allclose(b.cube_poses()[0], b.robot_poses()[0])  # still carried, moved along
    b.step()  # commands were reset to zero
    np.testing.assert_allclose(b.robot_poses(), [[1.0, -1.0, 7.0 - 2 * math.pi]], atol=1e-12)
    b.set_cube_poses(np.array([[3.0, 3.0, 0.5], [2.0, 2.0, 0.0]]))
    assert b.carried().tolist() == [-1]
    with pytest.raises(IndexError, match="cube index 3"):
        b.grasp(0, 3)
    with pytest.raises(ValueError, match="substeps"):
        Numba2DBackend(substeps=0)
    with pytest.raises(ValueError, match="one side and mass"):
        b.add_cubes(0.3, 0.1, np.zeros((1, 3)))


@pytest.mark.skipif(os.environ.get("NUMBA_DISABLE_JIT") == "1", reason="already without JIT")
def test_without_jit():
    """The known answers and one twin case hold with NUMBA_DISABLE_JIT=1 (the kernels as plain Python)."""
    root = Path(__file__).resolve().parents[3]
    env = dict(os.environ, NUMBA_DISABLE_JIT="1")
    cmd = [sys.executable, "-m", "pytest", "-q", "-x", "-p", "no:cacheprovider", str(Path(__file__).parent),
           "-k", "not without_jit and (not twin or 1-1)"]
    res = subprocess.run(cmd, env=env, cwd=root, capture_output=True, text=True, timeout=600)
    assert res.returncode == 0, res.stdout[-3000:] + res.stderr[-3000:]


@pytest.mark.parametrize(("overlap", "use_numba"), [(0.05, True), (0.10, True), (0.10, False)])
def test_an_overlap_found_at_a_step_start_is_position_not_momentum(overlap, use_numba):
    """Two aligned cubes placed ``overlap`` into each other (a drop onto a cube): the overlap is position
    error, corrected as Chipmunk's bias velocity, never kept as velocity. Each step of ``h`` removes the
    fraction ``beta = 1 - collision_bias^h`` of the depth beyond the slop (pymunk2d's 1e-30 and 1e-3:
    beta = 0.749 per 0.02 s), shared equally, the cubes at rest all the while; after 2 s each has moved
    ``(overlap - slop) / 2`` (pymunk2d 0.0245 / 0.0495 for 0.05 / 0.10; before this fix, with position
    corrections kept as velocity, 0.65 / 2.57, and 0.150 / 0.175 under the cube speed cap)."""
    slop, beta = 1e-3, 1.0 - 1e-30 ** 0.02
    x = 2 * H - overlap
    b = _world([[3.0, 3.0, 0.0]], [[0.0, 0.0, 0.0], [x, 0.0, 0.0]], use_numba=use_numba)
    for k in range(1, 101):
        b.step()
        cubes = b.cube_poses()
        assert np.max(np.abs(b.cube_velocities())) < 1e-12   # rounding of d0 - (d0 - bias) only
        depth = 2 * H - (cubes[1, 0] - cubes[0, 0])
        assert depth == pytest.approx(slop + (1 - beta) ** k * (overlap - slop), abs=1e-12)
    np.testing.assert_allclose([-cubes[0, 0], cubes[1, 0] - x], (overlap - slop) / 2, atol=1e-12)
    np.testing.assert_allclose(cubes[:, 1:], 0.0, atol=1e-15)     # along the normal only, no turn


def test_a_cube_released_into_a_robot_is_moved_out_by_inverse_mass_at_rest():
    """A cube released 0.06 into an idle robot (centres 0.2 apart, contact at 0.26): both end separated
    to the slop, the cube moved ``m_r / (m_r + m_c) (0.06 - slop)`` = 0.04425, the robot the rest (pymunk2d
    0.0442 / 0.0148), neither given any speed."""
    b = _world([[0.0, 0.0, 0.0], [-3.0, -3.0, 0.0]], [[-3.0, -3.0, 0.0]])
    assert b.grasp(1, 0)
    b.release(1, np.array([0.2, 0.0, 0.0]))
    for _ in range(100):
        b.step()
        assert np.max(np.abs(b.cube_velocities())) < 1e-12
    travel = 0.06 - 1e-3
    assert b.cube_poses()[0, 0] - 0.2 == pytest.approx(0.75 * travel, abs=1e-12)
    assert b.robot_poses()[0, 0] == pytest.approx(-0.25 * travel, abs=1e-12)


def test_a_robot_driving_into_a_cube_it_overlaps_pushes_it_with_the_motion_only():
    """A cube released 0.04 into a robot that then drives on at full speed: the drive is a genuine push
    (momentum, the push lag of ``test_robot_pushes_cube_straight_at_its_speed``), the overlap is not. After
    the robot stops the cube slides the Coulomb distance of the pushing speed, not of a shot."""
    spec = RobotSpec()
    v = spec.wheel_radius * spec.max_wheel_speed_rad_s
    b = _world([[0.0, 0.0, 0.0], [-3.0, -3.0, 0.0]], [[-3.0, -3.0, 0.0]])
    assert b.grasp(1, 0)
    b.release(1, np.array([R + H - 0.04, 0.0, 0.0]))
    b.set_wheel_speeds(np.array([[15.0, 15.0], [0.0, 0.0]]))
    for _ in range(50):
        b.step()
    speed = b.cube_velocities()[0, 0]
    assert speed == pytest.approx(v - MU_G * 0.02 * 0.1 / 0.3, abs=1e-9)   # robot and cube as one push
    assert float(np.max(np.abs(b.cube_velocities()))) <= v


def test_the_cache_dependency_lists_cover_every_kernel_module():
    """numba keys a cache by one file: every numba2d module with compiled code is in the hash lists of
    backends.numba2d.step (its own cache) and swarm2d.compiled (the whole-episode kernel), and every
    listed file exists."""
    import swarm2d.compiled as compiled
    from backends.numba2d import step

    root = Path(__file__).resolve().parents[3]
    kernels = {f"backends/numba2d/{p.name}" for p in (root / "backends" / "numba2d").glob("*.py")
               if "@nb.njit" in p.read_text()}
    assert kernels == {f"backends/numba2d/{m}.py" for m in ("contacts", "solver", "step")}
    for deps in (step.DEPENDENCIES, compiled._DEPENDENCIES):
        assert kernels | {"backends/numba2d/params.py", "backends/geometry.py"} <= set(deps)
        assert all((root / rel).is_file() for rel in deps)


def test_collision_bias_zero_separates_a_start_overlap_in_one_step_at_rest():
    """``collision_bias = 0`` (nothing left after 1 s) corrects a start overlap in one step (beta = 1),
    still as position only; bad values are refused."""
    b = _world([[3.0, 3.0, 0.0]], [[0.0, 0.0, 0.0], [0.15, 0.0, 0.0]], collision_bias=0.0, collision_slop=0.0)
    b.step()
    c = b.cube_poses()
    np.testing.assert_allclose([c[0, 0], c[1, 0]], [-0.025, 0.175], atol=1e-12)
    assert np.max(np.abs(b.cube_velocities())) < 1e-12
    with pytest.raises(ValueError, match="collision_bias"):
        Numba2DBackend(collision_bias=1.5)
