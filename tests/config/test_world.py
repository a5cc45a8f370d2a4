"""The world block of Appendix A parses; bad values and unknown keys name their JSON path."""

from __future__ import annotations

import pytest

from swarm2d.config import WorldConfig
from swarm2d.errors import ConfigError
from swarm2d.sensing.ir import IRReceiverParams
from swarm2d.sensing.kinds.distance import DISTANCE_ORIGINAL
from swarm2d.sensing.kinds.light import LIGHT_THESIS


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
        (
            lambda d: d["objects"]["robotA"].update(
                perturbations={"stimuli_inhibition": [
                    {"affected_robots": [1], "stimuli": "task_sensor", "replace_value": -1},
                    {"affected_robots": [0], "stimuli": "IR_reciever", "replace_value": 0},
                ]}
            ),
            "world.objects.robotA.perturbations.stimuli_inhibition[1].stimuli",
            "did you mean 'IR_receiver'",
        ),
        (
            lambda d: d["objects"]["robotA"].update(
                perturbations={"stimuli_inhibition": {"affected_robots": [1], "stimuli": "task_sensor",
                                                       "replace_value": "tasks"}}
            ),
            "world.objects.robotA.perturbations.stimuli_inhibition.replace_value",
            'expected a number or "task"',
        ),
        (
            lambda d: d["objects"]["robotA"].update(
                perturbations={"stimuli_inhibition": [{"affected_robots": [1], "stimuli": "task_sensor"}]}
            ),
            "world.objects.robotA.perturbations.stimuli_inhibition[0].replace_value",
            "missing",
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


def test_perturbations_are_one_object_or_a_list_in_order(appendix_a):
    one = {"affected_robots": [1, 2], "stimuli": "task_sensor", "replace_value": -1}
    appendix_a["objects"]["robotA"]["perturbations"] = {"stimuli_inhibition": one}
    (p,) = WorldConfig.from_dict(appendix_a).robots.perturbations
    assert (p.affected_robots, p.stimuli, p.replace_value) == ((1, 2), ("task_sensor",), -1.0)
    two = {"affected_robots": [0], "stimuli": ["IR_receiver", "task_sensor"], "replace_value": 0.5}
    appendix_a["objects"]["robotA"]["perturbations"] = {"stimuli_inhibition": [one, two]}
    got = WorldConfig.from_dict(appendix_a).robots.perturbations
    assert [(q.affected_robots, q.stimuli, q.replace_value) for q in got] == [
        ((1, 2), ("task_sensor",), -1.0), ((0,), ("IR_receiver", "task_sensor"), 0.5)]
    appendix_a["objects"]["robotA"]["perturbations"] = {"stimuli_inhibition": []}
    assert WorldConfig.from_dict(appendix_a).robots.perturbations == ()


def test_clamp_parse_and_with_clamps():
    from swarm2d.config import Clamp, load_experiment
    assert Clamp.parse("IR_receiver=0") == Clamp("IR_receiver", 0.0, None)
    assert Clamp.parse(" task_sensor =-1@0") == Clamp("task_sensor", -1.0, (0,))
    assert str(Clamp.parse("IR_receiver=0.5@1,2,3")) == "IR_receiver=0.5@1,2,3"
    assert Clamp.parse("IR_receiver=task@1,2,3") == Clamp("IR_receiver", "task", (1, 2, 3))
    assert str(Clamp.parse("IR_receiver=task@1,2,3")) == "IR_receiver=task@1,2,3"
    for bad in ("IR_receiver", "=1", "IR_receiver=x", "IR_receiver=Task", "IR_receiver=inf", "IR_receiver=1@",
                "IR_receiver=1@a", "IR_receiver=1@-2"):
        with pytest.raises(ValueError, match="STIMULUS=VALUE"):
            Clamp.parse(bad)
    ex = load_experiment("quick_communication")
    assert ex.with_clamps([]) is ex
    clamped = ex.with_clamps([Clamp.parse("IR_receiver=0"), Clamp.parse("task_sensor=-1@0")])
    perts = clamped.world.robots.perturbations
    assert perts[0] == ex.world.robots.perturbations[0]  # the config's own first, the clamps after it
    assert [(p.affected_robots, p.stimuli, p.replace_value) for p in perts[1:]] == [
        ((0, 1, 2, 3), ("IR_receiver",), 0.0), ((0,), ("task_sensor",), -1.0)]
    assert not clamped.informed.any() and ex.informed.tolist() == [True, False, False, False]
    told = ex.with_clamps([Clamp.parse("task_sensor=task@2"), Clamp.parse("IR_receiver=task@1,3")])
    assert told.informed.tolist() == [True, False, True, False]
    ranges = [p.value_range() for p in told.world.robots.perturbations]
    assert ranges == [(-1.0, -1.0), (0.0, 1.0), (0.0, 1.0)]
    assert "perturbations" in ex.raw["world"]["objects"]["robotA"]  # the original is not touched
    assert len(ex.world.robots.perturbations) == 1
    for bad, text in (("IR_reciever=0", "did you mean 'IR_receiver'"), ("task_sensor=0@4", "robot 4")):
        with pytest.raises(ConfigError, match=text) as err:
            ex.with_clamps([Clamp.parse(bad)])
        assert err.value.path == "--clamp"


def test_transmitter_override_parse_and_clamp():
    """``perturbations.transmitter_override`` (and ``--clamp wireless_transmitter=VALUE@ROBOTS``): the robots,
    the value (a message in [0, 1] or "task"), one line per mistake at its JSON path."""
    from swarm2d.config import Clamp, load_experiment
    from swarm2d.config.world import TransmitterOverride
    ex = load_experiment("quick_communication")
    assert ex.world.robots.tx_overrides == ()
    sent = ex.with_clamps([Clamp.parse("wireless_transmitter=task@0"), Clamp.parse("IR_receiver=0@2")])
    assert sent.world.robots.tx_overrides == (TransmitterOverride((0,), "task"),)
    assert sent.world.robots.perturbations[-1].stimuli == ("IR_receiver",)  # the sensor clamp as before
    assert sent.informed.tolist() == ex.informed.tolist()  # sending the task tells nobody's task input
    key = "world.objects.robotA.perturbations.transmitter_override"
    two = ex.with_overrides(**{key: [{"affected_robots": [1, 2], "value": 0.25}, {"affected_robots": [0],
                                                                                "value": "task"}]})
    assert two.world.robots.tx_overrides == (TransmitterOverride((1, 2), 0.25),
                                             TransmitterOverride((0,), "task"))
    shared = ex.with_overrides(**{key: {"affected_robots": [0], "value": "task", "share": 0.3}})
    assert shared.world.robots.tx_overrides == (TransmitterOverride((0,), "task", 0.3),)
    for value, text in (({"affected_robots": [0], "value": 1.5}, r"\.value: expected a message in \[0, 1\]"),
                        ({"affected_robots": [0], "value": "red"}, r'\.value: expected a number or "task"'),
                        ({"affected_robots": [4], "value": 0}, r"\.affected_robots"),
                        ({"affected_robots": [0]}, r"transmitter_override"),
                        ({"affected_robots": [0], "value": 0, "share": 1.5}, r"share: expected a number <="),
                        ({"affected_robots": [0], "value": 0, "share": "x"}, r"\.share: expected a number"),
                        ([{"affected_robots": [0], "value": 0, "x": 1}], r"transmitter_override\[0\]")):
        with pytest.raises(ConfigError, match=text):
            ex.with_overrides(**{key: value})
    no_tx = load_experiment("quick_task_switching")
    with pytest.raises(ConfigError, match="wireless_transmitter=1: robotA has no wireless_transmitter"):
        no_tx.with_clamps([Clamp.parse("wireless_transmitter=1")])
    with pytest.raises(ConfigError, match="needs a wireless_transmitter actuator"):
        no_tx.with_overrides(**{"world.objects.robotA.perturbations": {"transmitter_override": {
            "affected_robots": [0], "value": 1}}})
