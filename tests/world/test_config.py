"""The world block of Appendix A parses; bad values and unknown keys name their JSON path; initializers."""

from __future__ import annotations

import math

import numpy as np
import pytest

from swarm2d.errors import ConfigError
from swarm2d.objects import WorldConfig, place
from swarm2d.sensing.ir import IRReceiverParams
from swarm2d.sensing.kinds.distance import DISTANCE_ORIGINAL
from swarm2d.sensing.kinds.light import LIGHT_THESIS
from swarm2d.world import World
from tests.world.conftest import robot_world


def test_appendix_a_world_parses(appendix_a):
    cfg = WorldConfig.from_dict(appendix_a)
    assert cfg.engine == "3D" and cfg.width == 10 and cfg.n_robots == 3 and cfg.n_cubes == 2
    s = cfg.robots.sensors
    assert s["red_light_sensor"].color == "red" and s["red_light_sensor"].sector.range == 20
    assert s["red_light_sensor"].sector.lambda_rho == LIGHT_THESIS.lambda_rho
    assert s["IR_receiver"] == IRReceiverParams(n_sectors=4, range=4, msg_length=2, selection_scheme="random")
    assert cfg.robots.actuators["wireless_transmitter"].quantize
    assert cfg.scheduler.params.total_timesteps == 4000
    assert cfg.palette() == ("blue", "grey", "red", "yellow")
    red = [g for g in cfg.lights if g.color == "red"][0]
    assert red.orbit is not None and red.orbit.angular_step == 0.01


def test_original_preset(appendix_a):
    appendix_a["preset"] = "original"
    cfg = WorldConfig.from_dict(appendix_a)
    ds = cfg.robots.sensors["distance_sensor3D"].sector
    assert ds == DISTANCE_ORIGINAL
    assert cfg.robots.actuators["grasp_actuator"].cooldown_mode == "attempts"
    assert cfg.robots.sensors["ground_sensor"].color is None
    assert cfg.scheduler.params.slot_mode == "original"
    red = [g for g in cfg.lights if g.color == "red"][0]
    assert red.orbit.angular_step == 0.005 and red.orbit.radius_mode == "linear"


@pytest.mark.parametrize(
    "mutate,path,text",
    [
        (
            lambda d: d["objects"]["robotA"]["sensors"].update(distance_sensor3D={"rnage": 3}),
            "world.objects.robotA.sensors.distance_sensor3D.rnage",
            "did you mean 'range'",
        ),
        (
            lambda d: d["objects"]["robotA"].update(num_instances=0),
            "world.objects.robotA.num_instances",
            ">= 1",
        ),
        (
            lambda d: d["objects"]["robotA"]["sensors"].update(colour_sensor={}),
            "world.objects.robotA.sensors.colour_sensor",
            "did you mean 'color_sensor'",
        ),
        (
            lambda d: d["objects"]["robotA"]["sensors"]["IR_receiver"].update(selection_scheme="cycle"),
            "world.objects.robotA.sensors.IR_receiver.selection_scheme",
            "cyclic",
        ),
        (
            lambda d: d["objects"]["light_red"].update(type="lamp"),
            "world.objects.light_red.type",
            "light_source",
        ),
        (
            lambda d: d["objects"]["ground_area_grey"]["params"].update(radius=-1),
            "world.objects.ground_area_grey.params.radius",
            "> 0",
        ),
        (
            lambda d: d["objects"]["robotA"]["actuators"]["joint_velocity_actuator"].update(joint_ids=[0, 0]),
            "world.objects.robotA.actuators.joint_velocity_actuator.joint_ids",
            "permutation",
        ),
        (
            lambda d: d["objects"]["robotA"]["sensors"]["IR_receiver"].update(msg_length=3),
            "world.objects.robotA.sensors.IR_receiver.msg_length",
            "differs",
        ),
        (
            lambda d: d["objects"]["cube_blue"]["initializers"]["positions"]["params"].update(size=3),
            "world.objects.cube_blue.initializers.positions.params.size",
            "expected 2",
        ),
        (lambda d: d.update(widht=10), "world.widht", "did you mean 'width'"),
        (
            lambda d: d["objects"]["robotA"].update(
                perturbations={
                    "stimuli_inhibition": {
                        "affected_robots": [1, 5],
                        "stimuli": "task_sensor",
                        "replace_value": -1,
                    }
                }
            ),
            "world.objects.robotA.perturbations.stimuli_inhibition.affected_robots[1]",
            "<= 2",
        ),
    ],
)
def test_bad_values_name_their_path(appendix_a, mutate, path, text):
    mutate(appendix_a)
    with pytest.raises(ConfigError) as err:
        WorldConfig.from_dict(appendix_a)
    assert err.value.path == path
    assert text in str(err.value)
    assert "\n" not in str(err.value)


def test_layout_errors(appendix_a):
    with pytest.raises(ConfigError, match="no sensor 'blue_light_sensor'"):
        World(appendix_a, [("blue_light_sensor", 4)], backend="kinematic")
    with pytest.raises(ConfigError, match="gives 4 value"):
        World(appendix_a, [("red_light_sensor", 3)], backend="kinematic")
    with pytest.raises(ConfigError, match=r"topology\.stimuli\.I1\.sensor"):
        World(appendix_a, {"I1": {"n": 4, "sensor": "distance_sensor"}}, backend="kinematic")
    w = World(
        appendix_a,
        {"I1": {"n": 8, "sensor": "IR_receiver:msg"}, "I2": {"n": 1, "sensor": "task_sensor"}},
        backend="kinematic",
    )
    assert w.obs_size == 9 and w.layout[0][2] == slice(0, 8)


def test_initializers_no_overlap_and_choices(appendix_a):
    cfg = WorldConfig.from_dict(appendix_a)
    seen_yellow = set()
    for seed in range(60):
        p = place(cfg, 0.16, np.random.default_rng(seed))
        discs = [(x, y, 0.16) for x, y, _ in p.robots] + [(x, y, 0.2 / math.sqrt(2)) for x, y, _ in p.cubes]
        for a in range(len(discs)):
            for b in range(a):
                assert math.dist(discs[a][:2], discs[b][:2]) >= discs[a][2] + discs[b][2]
        assert np.all((p.robots[:, 0] >= -1) & (p.robots[:, 0] <= 1) & (p.robots[:, 1] >= -3))
        assert np.all(np.abs(p.robots[:, 2]) <= math.pi)
        np.testing.assert_array_equal(p.ground[:, 2], 1.5)
        yellow = [g for g in cfg.lights].index([g for g in cfg.lights if g.color == "yellow"][0])
        seen_yellow.add(tuple(p.lights[yellow]))
    assert seen_yellow == {(0.0, 3.5), (3.5, 0.0), (-3.5, 0.0)}
    a = place(cfg, 0.16, np.random.default_rng(5))
    b = place(cfg, 0.16, np.random.default_rng(5))
    np.testing.assert_array_equal(a.robots, b.robots)


def test_impossible_placement_is_a_clear_error():
    d = robot_world([(0, 0, 0)] * 1, {"ground_sensor": {}})
    d["objects"]["robots"]["num_instances"] = 6
    d["objects"]["robots"]["initializers"] = {
        "positions": {"name": "random_uniform", "params": {"low": [0, 0], "high": [0.3, 0.3]}}
    }
    cfg = WorldConfig.from_dict(d)
    with pytest.raises(ConfigError, match="could not place instance"):
        place(cfg, 0.16, np.random.default_rng(0), max_tries=200)
    d = robot_world([(0, 0, 0), (0.2, 0, 0)], {"ground_sensor": {}})
    with pytest.raises(ConfigError, match="overlaps"):
        place(WorldConfig.from_dict(d), 0.16, np.random.default_rng(0))
