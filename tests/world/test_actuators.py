"""Actuators: wheels (omega = omega_max a), grasp/drop with cooldown, LED, transmitter quantization."""

from __future__ import annotations

import math

import numpy as np
import pytest

from swarm2d.actuators import Transmitter, TransmitterParams, WheelActuator, WheelParams
from swarm2d.controller import ConstantController, FunctionController
from swarm2d.world import World
from tests.world.conftest import robot_world

GRASP = {"grasp_actuator": {}, "joint_velocity_actuator": {"max_velocity": 10}}
SENS = {"object_grasped_sensor": {}, "color_sensor": {}}
LAYOUT = [("object_grasped_sensor", 1), ("color_sensor", 4)]


def world(poses, cubes, backend="kinematic", actuators=None):
    d = robot_world(poses, SENS, actuators or GRASP, cubes=cubes)
    return World(d, LAYOUT, backend=backend, noise=False)


def test_wheels_omega_max_times_action_and_joint_ids():
    wa = WheelActuator(WheelParams((0, 1), 15.0))
    np.testing.assert_allclose(wa.decode(np.array([[1.0, -0.5], [2.0, -3.0]])), [[15, -7.5], [15, -15]])
    swapped = WheelActuator(WheelParams((1, 0), 13.0))
    np.testing.assert_allclose(swapped.decode(np.array([[1.0, 0.0]])), [[0.0, 13.0]])


def test_wheels_drive_the_backend():
    w = world([(0, 0, 0)], [], actuators={"joint_velocity_actuator": {"max_velocity": 10}})
    w.reset(0)
    ctl = ConstantController({"joint_velocity_actuator": [0.5, 0.5]}, 1)
    w.run(ctl, 50)
    # v = r (w_r + w_l) / 2 = 0.077 * 5 = 0.385 units/s for 50 * 0.02 s
    np.testing.assert_allclose(w.view.poses[0], [0.385, 0.0, 0.0], atol=1e-12)


def test_wheel_acceleration_limit_ramps_from_rest_and_between_commands():
    # 100 rad/s^2 at dt = 0.02 s: at most 2 rad/s per tick. From rest to 10 rad/s: 2, 4, ..., 10 rad/s in
    # ticks 1-5, then 10; reversing to -10 takes 10 ticks (10 -> -10 in steps of 2)
    w = world([(0, 0, 0)], [], actuators={"joint_velocity_actuator": {"max_velocity": 10,
                                                                      "max_acceleration": 100.0}})
    w.reset(0)
    fwd = ConstantController({"joint_velocity_actuator": [1.0, 1.0]}, 1)
    got = [w.tick(fwd).wheel_speeds[0, 0] for _ in range(8)]
    assert got == [2.0, 4.0, 6.0, 8.0, 10.0, 10.0, 10.0, 10.0]
    # straight line: x = r dt sum(speeds) (kinematic arcs of the ramped speeds)
    np.testing.assert_allclose(w.view.poses[0], [0.077 * 0.02 * sum(got), 0.0, 0.0], atol=1e-12)
    back = ConstantController({"joint_velocity_actuator": [-1.0, -1.0]}, 1)
    rev = [w.tick(back).wheel_speeds[0, 1] for _ in range(11)]
    assert rev == [8.0, 6.0, 4.0, 2.0, 0.0, -2.0, -4.0, -6.0, -8.0, -10.0, -10.0]
    w.reset(1)  # a new episode starts at rest
    assert w.tick(fwd).wheel_speeds[0].tolist() == [2.0, 2.0]


@pytest.mark.parametrize("backend", ["kinematic", "pymunk2d"])
def test_grasp_within_reach_only(backend):
    w = world([(0, 0, 0), (0, 2, 0)], [(0.45, 0.0), (0.6, 2.0)], backend)
    w.reset(0)
    rec = w.tick(ConstantController({"grasp_actuator": 1}, 2))
    np.testing.assert_array_equal(rec.grasped, [0, -1])
    np.testing.assert_array_equal(w.view.carried, [0, -1])
    rec = w.tick(ConstantController({"grasp_actuator": 0}, 2))
    np.testing.assert_array_equal(rec.obs[:, 0], [1.0, 0.0])  # grasped at t, sensed at t + 1


def test_two_robots_cannot_hold_one_cube():
    w = world([(0, 0, 0), (0.7, 0, math.pi)], [(0.31, 0.0)])
    w.reset(0)
    rec = w.tick(ConstantController({"grasp_actuator": 1}, 2))
    np.testing.assert_array_equal(rec.grasped, [0, -1])  # robot 0 is nearer (0.31 vs 0.39)
    for _ in range(5):
        rec = w.tick(ConstantController({"grasp_actuator": 1}, 2))
        np.testing.assert_array_equal(rec.grasped, [-1, -1])
    np.testing.assert_array_equal(w.view.carried, [0, -1])


def test_one_cube_at_a_time_and_nearest_first():
    w = world([(0, 0, 0)], [(0.4, 0.0), (0.0, 0.32)])
    w.reset(0)
    ctl = ConstantController({"grasp_actuator": 1}, 1)
    rec = w.tick(ctl)
    assert rec.grasped[0] == 1
    rec = w.tick(ctl)
    assert rec.grasped[0] == -1 and w.view.carried[0] == 1


@pytest.mark.parametrize("backend", ["kinematic", "pymunk2d"])
def test_carried_cube_rides_and_is_dropped_in_front(backend):
    w = world([(0, 0, 0)], [(0.32, 0.0)], backend)
    w.reset(0)

    def fn(t, obs):
        if t == 0:
            return {"grasp_actuator": 1, "joint_velocity_actuator": [0.0, 0.0]}
        if t < 40:
            return {"grasp_actuator": 0, "joint_velocity_actuator": [1.0, 0.6]}  # arc to the left
        return {"grasp_actuator": 2, "joint_velocity_actuator": [0.0, 0.0]}

    ctl = FunctionController(fn, 1)
    for _ in range(40):
        rec = w.tick(ctl)
        np.testing.assert_allclose(rec.state.cubes[0, :2], rec.state.poses[0, :2], atol=1e-9)
        assert not rec.state.cube_free[0]
    # the colour sensor ignores the carried cube
    assert np.all(rec.obs[0, 1:] == 0.0)
    pose = w.view.poses[0].copy()
    assert pose[2] > 0.3  # it turned
    rec = w.tick(ctl)
    assert rec.dropped[0] == 0
    x, y, th = pose
    np.testing.assert_allclose(
        w.view.cubes[0, :2], [x + 0.3 * math.cos(th), y + 0.3 * math.sin(th)], atol=1e-9
    )
    assert w.view.carried[0] == -1


def _cooldown_run(mode, gap):
    """Grasp at t=0, drop at t=1, idle for ``gap`` ticks, then try to grasp every tick; first success tick."""
    act = dict(GRASP, grasp_actuator={"cooldown_mode": mode})
    w = world([(0, 0, 0)], [(0.32, 0.0)], actuators=act)
    w.reset(0)

    def fn(t, obs):
        if t == 0:
            return {"grasp_actuator": 1}
        if t == 1:
            return {"grasp_actuator": 2}
        return {"grasp_actuator": 0 if t < 2 + gap else 1}

    ctl = FunctionController(fn, 1)
    for _ in range(200):
        rec = w.tick(ctl)
        if rec.t >= 2 and rec.grasped[0] >= 0:
            return rec.t
    return None


def test_cooldown_blocks_regrasp_for_exactly_50_cycles():
    # dropped at t = 1 (0.3 ahead, within reach): grasps at t = 2 .. 51 fail, t = 52 succeeds
    assert _cooldown_run("cycles", 0) == 52
    assert _cooldown_run("cycles", 30) == 52  # counted every cycle, attempted or not
    assert _cooldown_run("cycles", 60) == 62


def test_cooldown_original_counts_attempts_only():
    assert _cooldown_run("attempts", 0) == 52
    assert _cooldown_run("attempts", 30) == 32 + 50  # 50 blocked attempts after the idle gap


def test_led_actuator_state():
    d = robot_world([(0, 0, 0), (1, 1, 0)], {"ground_sensor": {}}, {"led_actuator": {"num_colors": 2}})
    w = World(d, [("ground_sensor", 1)], backend="kinematic")
    w.reset(0)
    w.tick(FunctionController(lambda t, o: {"led_actuator": np.array([2, 5])}, 2))
    np.testing.assert_array_equal(w.view.leds, [2, 2])  # clipped to C = 2


def test_transmitter_clip_and_quantize():
    tx = Transmitter(TransmitterParams(msg_length=2))
    np.testing.assert_allclose(tx.decode(np.array([[-0.2, 1.3]]), None), [[0.0, 1.0]])
    q = Transmitter(TransmitterParams(msg_length=2, quantize=True, levels=3))
    out = q.decode(np.random.default_rng(0).random((100, 2)), np.random.default_rng(1))
    assert set(np.unique(out)) <= {0.0, 0.5, 1.0}


def test_unknown_or_missing_actuator_keys():
    w = world([(0, 0, 0)], [])
    w.reset(0)
    with pytest.raises(ValueError, match="no such actuator"):
        w.tick(FunctionController(lambda t, o: {"led_actuator": [1]}, 1))
    with pytest.raises(KeyError):
        ConstantController({"jump": 1}, 1)
