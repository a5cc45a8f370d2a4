"""Shared configs for the world tests: the thesis's Appendix A world block and small hand layouts."""

from __future__ import annotations

import copy

import pytest

APPENDIX_A_WORLD = {
    "engine": "3D",
    "world_delay": 1,
    "height": 10,
    "width": 10,
    "objects": {
        "robotA": {
            "type": "robot",
            "num_instances": 3,
            "controller": "neural_controller",
            "sensors": {
                "color_sensor": {"n_sectors": 4, "range": 3},
                "yellow_light_sensor": {"n_sectors": 4, "range": 20},
                "red_light_sensor": {"n_sectors": 4, "range": 20},
                "IR_receiver": {"n_sectors": 4, "range": 4, "msg_length": 2, "selection_scheme": "random"},
                "distance_sensor3D": {"n_sectors": 4, "range": 3},
                "object_grasped_sensor": {},
                "ground_sensor": {},
                "task_sensor": {},
            },
            "actuators": {
                "joint_velocity_actuator": {"joint_ids": [0, 1], "max_velocity": 15},
                "wireless_transmitter": {"quantize": True, "range": 4, "msg_length": 2},
                "grasp_actuator": {},
            },
            "initializers": {
                "positions": {
                    "name": "random_uniform",
                    "params": {"low": [-1, -3], "high": [1, -2], "size": 2},
                },
                "orientations": {"name": "random_uniform", "params": {"low": 0, "high": 6.28, "size": 1}},
            },
            "perturbations": {},
            "params": {"trainable": True},
        },
        "light_yellow": {
            "type": "light_source",
            "num_instances": 1,
            "initializers": {
                "positions": {
                    "name": "fixed_random",
                    "params": {"possible_values": [[0, 3.5], [3.5, 0], [-3.5, 0]]},
                }
            },
            "params": {"range": 20, "color": "yellow"},
        },
        "ground_area_grey": {
            "type": "ground_area",
            "num_instances": 3,
            "initializers": {
                "positions": {"name": "fixed", "params": {"fixed_values": [[0, 3.5], [3.5, 0], [-3.5, 0]]}}
            },
            "params": {"radius": 1.5, "color": "grey"},
        },
        "cube_blue": {
            "type": "cube",
            "num_instances": 2,
            "initializers": {
                "positions": {
                    "name": "random_uniform",
                    "params": {"low": [-1, -1], "high": [1, 2], "size": 2},
                }
            },
            "params": {"mass": 0.1, "side_len": 0.2, "color": "blue"},
        },
        "light_red": {
            "type": "light_source",
            "num_instances": 1,
            "controller": "light_orbit_controller",
            "initializers": {
                "positions": {"name": "random_uniform", "params": {"low": -1, "high": 1, "size": 2}}
            },
            "params": {"range": 20, "color": "red"},
        },
        "task_scheduler": {
            "type": "task_scheduler",
            "num_instances": 1,
            "params": {"num_tasks": 2, "num_slots": 2, "total_timesteps": 4000},
        },
    },
}

EXP1_LAYOUT = [
    ("yellow_light_sensor", 4),
    ("red_light_sensor", 4),
    ("distance_sensor3D", 4),
    ("color_sensor", 4),
    ("ground_sensor", 1),
    ("object_grasped_sensor", 1),
    ("task_sensor", 1),
]


def fixed(points):
    """A ``fixed`` positions initializer."""
    return {"name": "fixed", "params": {"fixed_values": [list(p) for p in points]}}


def fixed_theta(values):
    """A ``fixed`` orientations initializer."""
    return {"name": "fixed", "params": {"fixed_values": [[v] for v in values]}}


def robot_world(
    poses,
    sensors,
    actuators=None,
    cubes=None,
    lights=None,
    grounds=None,
    scheduler=None,
    perturbations=None,
    width=10,
    height=10,
):
    """A world dict with robots at ``poses`` [(x, y, theta)], and optional cubes/lights/ground areas.

    ``cubes``: [(x, y)] blue cubes; ``lights``: [(x, y, color)] static lights (range 20, height 0.8);
    ``grounds``: [(x, y, radius, color)].
    """
    objects = {
        "robots": {
            "type": "robot",
            "num_instances": len(poses),
            "sensors": sensors,
            "actuators": actuators or {},
            "initializers": {
                "positions": fixed([p[:2] for p in poses]),
                "orientations": fixed_theta([p[2] for p in poses]),
            },
        }
    }
    if perturbations:
        objects["robots"]["perturbations"] = perturbations
    if cubes:
        objects["cubes"] = {
            "type": "cube",
            "num_instances": len(cubes),
            "initializers": {"positions": fixed(cubes)},
            "params": {"mass": 0.1, "side_len": 0.2, "color": "blue"},
        }
    for k, (x, y, color) in enumerate(lights or []):
        objects[f"light{k}"] = {
            "type": "light_source",
            "num_instances": 1,
            "initializers": {"positions": fixed([(x, y)])},
            "params": {"range": 20, "color": color},
        }
    for k, (x, y, r, color) in enumerate(grounds or []):
        objects[f"ground{k}"] = {
            "type": "ground_area",
            "num_instances": 1,
            "initializers": {"positions": fixed([(x, y)])},
            "params": {"radius": r, "color": color},
        }
    if scheduler:
        objects["sched"] = {"type": "task_scheduler", "num_instances": 1, "params": scheduler}
    return {"engine": "2D", "width": width, "height": height, "objects": objects}


@pytest.fixture
def appendix_a():
    return copy.deepcopy(APPENDIX_A_WORLD)
