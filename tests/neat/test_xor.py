"""NEAT solves XOR (the NEAT paper's benchmark) in a few seeded runs; tools/neat_xor.py runs 100."""

from __future__ import annotations

import numpy as np
import pytest

from neuro._neat_xor import XOR_PARAMS, XOR_Y, run_xor, xor_fitness, xor_outputs, xor_spec
from neuro.neat import NEAT, compile_genome, init_genome


def test_relaxation_is_exact_for_a_hand_made_xor_network():
    spec = xor_spec()
    neat = NEAT(spec, XOR_PARAMS)
    g = init_genome(spec, np.random.default_rng(0), "uniform", neat.history)
    net = compile_genome(g, spec)
    W = np.zeros_like(net.W)
    assert W.shape == (1, 4)
    W[0, :3] = [3.0, 3.0, -1.5]  # OR-like unit: 3 of 4 right, outputs saturated -> fitness ~ 9
    o = xor_outputs(type(net)(**{**net.__dict__, "W": W}))
    np.testing.assert_allclose(o, 1.0 / (1.0 + np.exp(-4.9 * (np.array([0, 3, 3, 6]) - 1.5))))
    f, solved = xor_fitness(type(net)(**{**net.__dict__, "W": W}))
    assert not solved and f == pytest.approx((4.0 - np.abs(o - XOR_Y).sum()) ** 2)


@pytest.mark.parametrize("seed", [1, 5])
def test_neat_solves_xor(seed):
    r = run_xor(seed)
    assert r["solved"], r
    assert r["generations"] <= 150 and r["hidden"] >= 1  # XOR needs a hidden neuron
