"""Topology parsing, strict validation and initial networks (thesis Appendix A, section 4.3.1)."""

from __future__ import annotations

import numpy as np
import pytest

from neuro.examples import exp1_config, exp2_config
from neuro.network import ACT_SIGMOID, ACT_TANH
from neuro.topology import Topology, TopologyError, init_params
from neuro.topology_parts import InitBounds


def test_appendix_a_builds_the_thesis_network():
    t = Topology.from_config(exp1_config())
    assert (t.n_inputs, t.n_neurons) == (19, 10)
    assert [(s.name, s.sensor, s.start, s.stop) for s in t.stimuli][:3] == [
        ("I1", "yellow_light_sensor", 0, 4), ("I2", "red_light_sensor", 4, 8),
        ("I3", "distance_sensor3D", 8, 12)]
    assert t.stimulus("I7").columns == slice(18, 19)
    assert [(e.name, e.start, e.stop, e.is_motor) for e in t.ensembles] == [
        ("H", 0, 5, False), ("OUT_MOT", 5, 7, True), ("OUT_GRASP", 7, 10, True)]
    assert t.n_candidate_synapses == 120 == 19 * 5 + 5 * 2 + 5 * 3
    p = init_params(t, np.random.default_rng(0))
    assert int(p.mask.sum()) == 120 and int(p.plastic.sum()) == 120
    np.testing.assert_array_equal(p.activation, [ACT_SIGMOID] * 5 + [ACT_TANH] * 2 + [ACT_SIGMOID] * 3)
    assert t.output("outD").decoder.scheme == "SoftmaxDecoding" and t.output("outD").neurons == slice(7, 10)
    assert t.learning_rule.eta == 5e-3 and t.learning_rule.weight_bound == 6.0
    assert t.bias_mode == "thesis" and t.learning_rule.timing == "thesis"


def test_experiment_2_network():
    t = Topology.from_config(exp2_config())
    assert (t.n_inputs, t.n_neurons, t.n_candidate_synapses) == (17, 13, 115)
    assert t.stimulus("I_RX").sensor == "IR_receiver:msg"
    p = init_params(t, np.random.default_rng(1))
    comm = t.ensemble("OUT_COMM")
    np.testing.assert_array_equal(p.tau[comm.neurons], [0.5])
    assert np.all((p.tau >= 2 * 10 ** -0.8) & (p.tau <= 2 * 10 ** 1.2))
    # HB (neurons 5..9) hears the IR receiver (columns 13..16) and the task (column 12) only
    assert p.mask[5:10, 12:17].all() and not p.mask[5:10, :12].any()
    assert p.mask[10, 17 + 5:17 + 10].all() and not p.mask[10, 17:17 + 5].any()


def test_nodes_and_candidates_for_neat():
    t = Topology.from_config(exp1_config())
    nodes = t.nodes
    assert len(nodes) == 29
    assert nodes[0].kind == "input" and nodes[0].group == "I1" and nodes[0].neuron == -1
    assert nodes[19 + 5].kind == "motor" and nodes[19 + 5].activation == ACT_TANH and nodes[24].neuron == 5
    c = t.candidate_synapses()
    assert len(c) == 120 and (c[0].pre_column, c[0].post_neuron, c[0].block) == (0, 0, "I1-H")
    assert (c[-1].pre_column, c[-1].post_neuron, c[-1].block) == (23, 9, "H-GRASP")


def test_connection_probability_and_fixed_draws():
    cfg = exp1_config()
    for s in cfg["synapses"].values():
        s["p"] = 0.5
    cfg["synapses"]["H-MOT"]["trainable"] = False
    t = Topology.from_config(cfg)
    counts = [int(init_params(t, np.random.default_rng(k)).mask.sum()) for k in range(40)]
    assert 50 < np.mean(counts) < 70                       # binomial(120, 0.5): mean 60, sd 5.5 / sqrt(40)
    p = init_params(t, np.random.default_rng(3), InitBounds(weight=(-1, 1), hebbian=(0.5, 0.5)))
    assert np.all(np.abs(p.W) <= 1) and not p.plastic[5:7].any()
    np.testing.assert_array_equal(p.A[p.plastic], 0.5)
    assert np.all(p.A[~p.plastic] == 0)
    a, b = init_params(t, np.random.default_rng(7)), init_params(t, np.random.default_rng(7))
    np.testing.assert_array_equal(a.W, b.W)


@pytest.mark.parametrize("mutate, message", [
    (lambda c: c["synapses"]["I1-H"].update(post="HH"),
     "topology.synapses.I1-H.post: unknown ensemble 'HH' (did you mean 'H'?)"),
    (lambda c: c["synapses"]["I1-H"].update(pre="I9"),
     "topology.synapses.I1-H.pre: unknown stimulus or ensemble"),
    (lambda c: c["stimuli"]["I1"].update(n=0), "topology.stimuli.I1.n: expected an integer >= 1, got 0"),
    (lambda c: c["ensembles"]["H"]["params"].update(activaton="tanh"),
     "topology.ensembles.H.params.activaton: unknown key (did you mean 'activation'?)"),
    (lambda c: c["ensembles"]["H"]["params"].update(activation="relu"),
     "topology.ensembles.H.params.activation: expected one of ['sigmoid', 'tanh'], got 'relu'"),
    (lambda c: c["outputs"]["outA"].update(ensemble="OUT_MOTS"),
     "topology.outputs.outA.ensemble: unknown ensemble 'OUT_MOTS' (did you mean 'OUT_MOT'?)"),
    (lambda c: c["decoding"]["outD"].update(scheme="Softmax"),
     "topology.decoding.outD.scheme: expected one of"),
    (lambda c: c["decoding"]["outD"]["params"].update(temperature=0),
     "topology.decoding.outD.params.temperature: expected a number > 0.0, got 0"),
    (lambda c: c["synapses"]["I1-H"].update(p=1.5),
     "topology.synapses.I1-H.p: expected a number <= 1.0, got 1.5"),
    (lambda c: c["synapses"]["I1-H"].update(post="I2"),
     "topology.synapses.I1-H.post: unknown ensemble 'I2' (a stimulus cannot be postsynaptic)"),
    (lambda c: c["synapses"].update(dup={"pre": "I1", "post": "H"}),
     "topology.synapses.dup: duplicates synapse block 'I1-H' (I1 -> H)"),
    (lambda c: c["learning_rule"].update(eta="fast"),
     "topology.learning_rule.eta: expected a number, got 'fast'"),
    (lambda c: c["learning_rule"].update(timing="later"), "topology.learning_rule.timing: expected one of"),
    (lambda c: c.update(dtt=0.1), "topology.dtt: unknown key (did you mean 'dt'?)"),
    (lambda c: c.update(bias_mode="inside"), "topology.bias_mode: expected one of ['thesis', 'original']"),
    (lambda c: c.pop("outputs"), "topology.outputs: missing required key"),
])
def test_errors_are_one_line_with_the_json_path(mutate, message):
    cfg = exp1_config()
    mutate(cfg)
    with pytest.raises(TopologyError) as exc:
        Topology.from_config(cfg)
    text = str(exc.value)
    assert text.startswith(message) and "\n" not in text
    assert isinstance(exc.value, ValueError)


def test_options_and_defaults():
    cfg = exp1_config()
    cfg["bias_mode"] = "original"
    cfg["learning_rule"].update(eta=0.01, weight_bound=3, timing="original")
    cfg["decoding"]["outA"] = {"scheme": "HeavisideDecoding", "params": {"threshold": 0.2}}
    t = Topology.from_config(cfg)
    rule = t.learning_rule
    assert (t.bias_mode_code, t.timing_code, rule.eta, rule.weight_bound) == (1, 1, 0.01, 3.0)
    assert t.output("outA").decoder.threshold == 0.2
    del cfg["learning_rule"], cfg["decoding"]
    t = Topology.from_config(cfg)
    assert not t.learning_rule.enabled and t.output("outD").decoder.scheme == "IdentityDecoding"


def test_neuro_imports_only_numpy_and_numba():
    import subprocess
    import sys
    code = ("import sys, neuro, neuro.controller, neuro.query, neuro.topology, neuro.examples; "
            "bad = [m for m in sys.modules "
            "       if m.split('.')[0] in ('swarm2d', 'backends', 'pymunk', 'pybullet')]; "
            "print(bad)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "[]"
