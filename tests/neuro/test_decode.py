"""Decoding the motor activities into wheel, grasp and message actions (thesis section 3.1.3, 4.3.1)."""

from __future__ import annotations

import numpy as np
import pytest

from neuro.controller import CTRNNController
from neuro.examples import exp1_config, exp2_config
from neuro.topology import Topology, init_params


def test_experiment_1_decodes_wheels_and_grasp():
    topo = Topology.from_config(exp1_config())
    rng = np.random.default_rng(0)
    params = [init_params(topo, rng) for _ in range(3)]
    ctrl = CTRNNController(params, topo, rows_per_genome=4)
    for _ in range(20):
        ctrl.step(rng.random((12, 19)))
    act = ctrl.decode(rng)
    assert set(act) == {"outA", "outD"}
    assert act["outA"].shape == (12, 2) and act["outA"].dtype == np.float64
    assert np.all(np.abs(act["outA"]) <= 1.0)
    np.testing.assert_array_equal(act["outA"], ctrl.activities[:, 5:7])
    assert act["outD"].shape == (12,) and act["outD"].dtype == np.int64
    assert set(np.unique(act["outD"])) <= {0, 1, 2}
    by_act = ctrl.decode(np.random.default_rng(1), by="actuator")
    assert set(by_act) == {"joint_velocity_actuator", "grasp_actuator"}
    with pytest.raises(ValueError, match="SoftmaxDecoding"):
        ctrl.decode(None)


def test_experiment_2_decodes_wheels_and_message():
    topo = Topology.from_config(exp2_config())
    rng = np.random.default_rng(2)
    ctrl = CTRNNController([init_params(topo, rng)], topo, rows_per_genome=4)
    for _ in range(10):
        ctrl.step(rng.random((4, 17)))
    act = ctrl.decode()
    assert act["outTX"].shape == (4, 1) and np.all((act["outTX"] >= 0) & (act["outTX"] <= 1))
    assert act["outA"].shape == (4, 2) and np.all(np.abs(act["outA"]) <= 1)


@pytest.mark.parametrize("temperature", [1.0, 0.2])
def test_softmax_samples_with_the_softmax_probabilities(temperature):
    cfg = exp1_config()
    cfg["decoding"]["outD"]["params"]["temperature"] = temperature
    topo = Topology.from_config(cfg)
    p = init_params(topo, np.random.default_rng(3))
    # before any step the activities are u(0) = F(g b): fixed and known
    R = 40000
    ctrl = CTRNNController([p], topo, rows_per_genome=R)
    u = ctrl.activities[0, 7:10]
    np.testing.assert_allclose(u, 1 / (1 + np.exp(-p.gain[7:10] * p.bias[7:10])))
    probs = np.exp(u / temperature) / np.exp(u / temperature).sum()
    cat = ctrl.decode(np.random.default_rng(4))["outD"]
    freq = np.bincount(cat, minlength=3) / R
    assert np.all(np.abs(freq - probs) < 4 * np.sqrt(probs * (1 - probs) / R))
    # same generator state, same actions
    np.testing.assert_array_equal(cat, ctrl.decode(np.random.default_rng(4))["outD"])


def test_heaviside_decoding():
    cfg = exp1_config()
    cfg["decoding"]["outD"] = {"scheme": "HeavisideDecoding", "params": {"threshold": 0.6}}
    topo = Topology.from_config(cfg)
    rng = np.random.default_rng(5)
    ctrl = CTRNNController([init_params(topo, rng) for _ in range(5)], topo, rows_per_genome=2)
    ctrl.step(rng.random((10, 19)))
    out = ctrl.decode()["outD"]
    np.testing.assert_array_equal(out, (ctrl.activities[:, 7:10] >= 0.6).astype(np.int64))


@pytest.mark.parametrize("temperature, floor", [(0.2, 1 / (1 + 2 * np.exp(5.0))), (1.0, 1 / (1 + 2 * np.e))])
def test_grasp_drop_rate_floor(temperature, floor):
    """A robot whose drop neuron is at 0 and the other two at 1 (the least likely drop with sigmoid
    activities) still drops with probability 1 / (1 + 2 e^(1/T)): 0.34 % per tick at the original's T = 1/5,
    15.5 % at T = 1 (docs/world.md, grasp decision)."""
    cfg = exp1_config()
    if temperature != 0.2:
        cfg["decoding"]["outD"]["params"]["temperature"] = temperature
    else:
        cfg["decoding"]["outD"]["params"].pop("temperature", None)   # the default is the original's 1/5
    topo = Topology.from_config(cfg)
    assert topo.outputs[1].decoder.temperature == temperature
    R = 200000
    ctrl = CTRNNController([init_params(topo, np.random.default_rng(0))], topo, rows_per_genome=R)
    ctrl._u[:, 7:10] = [1.0, 1.0, 0.0]          # skip, grasp at 1; drop at 0
    cat = ctrl.decode(np.random.default_rng(9))["outD"]
    rate = np.mean(cat == 2)
    assert abs(rate - floor) < 4 * np.sqrt(floor * (1 - floor) / R)
    assert floor == pytest.approx({0.2: 0.00336, 1.0: 0.1554}[temperature], abs=5e-5)


def test_experiment_1_configs_sample_grasps_at_one_fifth():
    from swarm2d.config import load_experiment
    for name in ("task_switching", "quick_task_switching"):
        exp = load_experiment(name)
        dec = {o.actuator: o.decoder for o in exp.topology.outputs}
        assert dec["grasp_actuator"].temperature == 0.2
