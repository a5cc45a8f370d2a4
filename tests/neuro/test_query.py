"""The query system of thesis Table 3.1 and the maps of Eq. 4.10-4.11."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from neuro.examples import exp1_config, exp2_config
from neuro.query import ParamSpace
from neuro.topology import Topology, init_params

APPENDIX_A = {"objects": ["synapses:weights:all", "neurons:bias:all", "neurons:tau:all",
                          "learning_rule:params:all"],
              "max_vals": [4, 3, 1.2, 2], "min_vals": [-4, -3, -0.9, -2]}
TOPO1 = Topology.from_config(exp1_config())
TOPO2 = Topology.from_config(exp2_config())


def test_appendix_a_space_size_and_layout():
    space = ParamSpace.from_population(TOPO1, APPENDIX_A)
    assert space.size == 120 + 10 + 10 + 4 * 120
    assert space.slices["neurons:tau:all"] == slice(130, 140)
    p = space.template(np.random.default_rng(0))
    x = space.get(p)
    assert x.shape == (space.size,) and np.all((x >= -1e-12) & (x <= 1 + 1e-12))
    # pre-major synapse order: first the 5 synapses from input 0 to H, in post order
    np.testing.assert_allclose(x[:5], (p.W[0:5, 0] + 4) / 8)
    np.testing.assert_allclose(x[5:10], (p.W[0:5, 1] + 4) / 8)
    # learning-rule params: A, B, C, D of the first synapse, consecutively
    np.testing.assert_allclose(x[140:144], (np.array([p.A[0, 0], p.B[0, 0], p.C[0, 0], p.D[0, 0]]) + 2) / 4)


def test_tau_map_is_eq_4_11():
    space = ParamSpace(TOPO1, ["neurons:tau:all"], [-0.8], [1.2])
    p = space.template()
    q = space.set(p, np.linspace(0, 1, 10))
    np.testing.assert_allclose(q.tau[[0, -1]], [2 * 10 ** -0.8, 2 * 10 ** 1.2], rtol=1e-14)
    np.testing.assert_allclose(q.tau[[0, -1]], [0.3170, 31.70], rtol=2e-4)
    np.testing.assert_allclose(space.get(q), np.linspace(0, 1, 10), atol=1e-14)
    half = space.set(p, np.full(10, 0.5)).tau
    np.testing.assert_allclose(half, 2 * 10 ** 0.2)          # midpoint of the log range


def test_selectors_partition_the_weights():
    all_space = ParamSpace(TOPO2, ["synapses:weights:all"], [-5], [5])
    queries = ["synapses:weights:sensory", "synapses:weights:hidden", "synapses:weights:motor"]
    parts = ParamSpace(TOPO2, queries, [-5] * 3, [5] * 3)
    assert all_space.size == parts.size == 115
    s = parts.slices
    assert (s["synapses:weights:sensory"].stop - s["synapses:weights:sensory"].start) == 90
    assert (s["synapses:weights:hidden"].stop - s["synapses:weights:hidden"].start) == 25
    assert s["synapses:weights:motor"].start == s["synapses:weights:motor"].stop   # motor neurons feed nobody
    by_name = ParamSpace(TOPO2, ["synapses:weights:I_RX", "synapses:weights:HB"], [-5, -5], [5, 5])
    assert by_name.size == 4 * 5 + 5 * 3
    with pytest.raises(ValueError, match="already selected"):
        ParamSpace(TOPO2, ["synapses:weights:all", "synapses:weights:HB"], [-5, -5], [5, 5])
    with pytest.raises(ValueError, match="unknown selector 'HC'"):
        ParamSpace(TOPO2, ["synapses:weights:HC"], [-5], [5])
    with pytest.raises(ValueError, match="unknown query"):
        ParamSpace(TOPO2, ["neurons:decoding:all"], [0], [1])
    with pytest.raises(ValueError, match="max > min"):
        ParamSpace(TOPO2, ["neurons:bias:all"], [1], [1])


def test_template_params_source_and_structure_check():
    cfg = exp1_config()
    for s in cfg["synapses"].values():
        s["p"] = 0.7
    topo = Topology.from_config(cfg)
    p = init_params(topo, np.random.default_rng(1))
    space = ParamSpace(p, ["synapses:weights:motor", "synapses:weights:hidden", "neurons:gain:all"],
                       [-5, -5, 0.05], [5, 5, 5], topology=topo)
    assert space.size == int(p.mask[:, 19:].sum()) + 10
    other = init_params(topo, np.random.default_rng(2))
    with pytest.raises(ValueError, match="structure"):
        space.get(other)
    with pytest.raises(ValueError, match="needs the topology"):
        ParamSpace(p, ["synapses:weights:hidden"], [-5], [5])


SPACE = ParamSpace.from_population(TOPO2, {
    "objects": ["synapses:weights:all", "neurons:bias:all", "neurons:tau:all", "neurons:gain:all",
                "learning_rule:params:all"],
    "min_vals": [-5, -1.5, -0.8, 0.05, -2], "max_vals": [5, 1.5, 1.2, 5, 2]})
BASE = SPACE.template(np.random.default_rng(7))


@settings(max_examples=60, deadline=None)
@given(arrays(np.float64, SPACE.size, elements=st.floats(0, 1, allow_nan=False)))
def test_set_then_get_round_trips(x):
    q = SPACE.set(BASE, x)
    np.testing.assert_allclose(SPACE.get(q), x, rtol=0, atol=1e-12)
    # what is not selected is untouched; nothing outside the mask appears
    np.testing.assert_array_equal(q.activation, BASE.activation)
    assert np.all(q.W[~q.mask] == 0) and np.all(q.A[~q.plastic] == 0)


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_get_then_set_round_trips(seed):
    p = SPACE.template(np.random.default_rng(seed))
    q = SPACE.set(p, SPACE.get(p))
    for name in ("W", "tau", "gain", "bias", "A", "B", "C", "D"):
        np.testing.assert_allclose(getattr(q, name), getattr(p, name), rtol=1e-12, atol=1e-12)
