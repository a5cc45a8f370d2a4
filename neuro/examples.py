"""The thesis experiments' topology configs (Appendix A and section 4.3.1), for tests, benchmarks, docs.

Observation columns follow the stimuli order: experiment 1 is ``[yellow light (4), red light (4),
distance (4), colour (4), ground (1), object grasped (1), task (1)]`` (19); experiment 2 is
``[distance (4), yellow light (4), red light (4), task (1), IR receiver message per sector (4)]`` (17).
"""

from __future__ import annotations

import copy


def _exp1() -> dict:
    """Appendix A ``topology`` block, verbatim (experiment 1)."""
    syn = {f"I{i}-H": {"pre": f"I{i}", "post": "H", "trainable": True, "p": 1.0} for i in range(1, 8)}
    syn["H-MOT"] = {"pre": "H", "post": "OUT_MOT", "trainable": True, "p": 1.0}
    syn["H-GRASP"] = {"pre": "H", "post": "OUT_GRASP", "trainable": True, "p": 1.0}
    return {
        "dt": 0.1,
        "time_scale": 1,
        "stimuli": {
            "I1": {"n": 4, "sensor": "yellow_light_sensor"},
            "I2": {"n": 4, "sensor": "red_light_sensor"},
            "I3": {"n": 4, "sensor": "distance_sensor3D"},
            "I4": {"n": 4, "sensor": "color_sensor"},
            "I5": {"n": 1, "sensor": "ground_sensor"},
            "I6": {"n": 1, "sensor": "object_grasped_sensor"},
            "I7": {"n": 1, "sensor": "task_sensor"},
        },
        "neuron_model": "rate_model",
        "synapse_model": "static_synapse",
        "ensembles": {
            "H": {"n": 5, "params": {}},
            "OUT_MOT": {"n": 2, "params": {"activation": "tanh"}},
            "OUT_GRASP": {"n": 3, "params": {}},
        },
        "outputs": {
            "outA": {"ensemble": "OUT_MOT", "actuator": "joint_velocity_actuator", "enc": "real"},
            "outD": {"ensemble": "OUT_GRASP", "actuator": "grasp_actuator", "enc": "real"},
        },
        "synapses": syn,
        "decoding": {
            "outA": {"scheme": "IdentityDecoding", "params": {"is_cat": False}},
            "outD": {"scheme": "SoftmaxDecoding", "params": {"is_cat": True}},
        },
        "learning_rule": {"rule": "generalized_hebbian", "reward": None},
    }


def _exp2() -> dict:
    """Experiment 2 (thesis section 4.3.1, Fig. 4.5), 17 inputs, 13 neurons, 115 synapses.

    HA reads the distance sensor and both light sensors (4 + 4 + 4) and the task input (1): 13 x 5 = 65;
    HB reads the IR receiver's four sectors (4) and the task input: 5 x 5 = 25. Both hidden ensembles
    drive the wheels (2 x 5 + 2 x 5 = 20) and HB, the one that hears messages, drives the transmitter
    (1 x 5 = 5): 65 + 25 + 20 + 5 = 115.
    """
    def s(pre: str, post: str) -> dict:
        return {"pre": pre, "post": post, "trainable": True, "p": 1.0}

    return {
        "dt": 0.1,
        "time_scale": 1,
        "stimuli": {
            "I_DS": {"n": 4, "sensor": "distance_sensor3D"},
            "I_LY": {"n": 4, "sensor": "yellow_light_sensor"},
            "I_LR": {"n": 4, "sensor": "red_light_sensor"},
            "I_TS": {"n": 1, "sensor": "task_sensor"},
            "I_RX": {"n": 4, "sensor": "IR_receiver:msg"},
        },
        "neuron_model": "rate_model",
        "synapse_model": "static_synapse",
        "ensembles": {
            "HA": {"n": 5, "params": {}},
            "HB": {"n": 5, "params": {}},
            "OUT_COMM": {"n": 1, "params": {"tau": 0.5}},
            "OUT_MOT": {"n": 2, "params": {"activation": "tanh"}},
        },
        "outputs": {
            "outTX": {"ensemble": "OUT_COMM", "actuator": "wireless_transmitter", "enc": "real"},
            "outA": {"ensemble": "OUT_MOT", "actuator": "joint_velocity_actuator", "enc": "real"},
        },
        "synapses": {
            "DS-HA": s("I_DS", "HA"), "LY-HA": s("I_LY", "HA"), "LR-HA": s("I_LR", "HA"),
            "TS-HA": s("I_TS", "HA"), "RX-HB": s("I_RX", "HB"), "TS-HB": s("I_TS", "HB"),
            "HA-MOT": s("HA", "OUT_MOT"), "HB-MOT": s("HB", "OUT_MOT"), "HB-COMM": s("HB", "OUT_COMM"),
        },
        "decoding": {
            "outTX": {"scheme": "IdentityDecoding", "params": {"is_cat": False}},
            "outA": {"scheme": "IdentityDecoding", "params": {"is_cat": False}},
        },
        "learning_rule": {"rule": "generalized_hebbian", "reward": None},
    }


def exp1_config() -> dict:
    """A fresh copy of the experiment 1 topology config."""
    return copy.deepcopy(_exp1())


def exp2_config() -> dict:
    """A fresh copy of the experiment 2 topology config."""
    return copy.deepcopy(_exp2())
