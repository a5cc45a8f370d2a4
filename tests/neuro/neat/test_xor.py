"""NEAT solves XOR through the public API: the docs example runs as written; tools/bench_neat.py runs 100."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from neuro.benchmarks import XOR_X, XOR_Y, xor_fitness
from neuro.neat import NEAT, compile_genome, init_genome
from neuro.networks import FeedForwardNetwork

DOCS = Path(__file__).resolve().parents[3] / "docs" / "neat.md"


def _docs_example() -> str:
    text = DOCS.read_text(encoding="utf-8")
    m = re.search(r"<!-- example: xor -->\s*```python\n(.*?)```", text, re.S)
    assert m, "docs/neat.md lost its XOR example"
    return m.group(1)


def test_the_docs_xor_example_runs_and_solves(capsys):
    code = _docs_example()
    assert len(code.strip().splitlines()) <= 20
    ns: dict = {}
    exec(compile(code, str(DOCS), "exec"), ns)  # noqa: S102 - our own docs
    net = ns["net"]
    o = net.activate(XOR_X)[:, 0]
    assert np.array_equal(o > 0.5, XOR_Y > 0.5)
    assert ns["generation"] < 150
    assert "solved in" in capsys.readouterr().out


def test_hand_weighted_minimal_genome_gives_the_analytic_outputs():
    """The initial genome (x1, x2, bias -> output, gain 4.9) with weights set by hand: an OR-like unit
    gets 3 of 4 patterns right, outputs sigma(4.9 (3 x1 + 3 x2 - 1.5))."""
    neat = NEAT.for_network(2, 1, bias="input")
    g = init_genome(neat.spec, np.random.default_rng(0), "uniform", neat.history)
    order = np.argsort(g.conn_pre)
    g.conn_x[order, 0] = neat.spec.normalize("weight", np.array([3.0, 3.0, -1.5]))
    net = FeedForwardNetwork(compile_genome(g, neat.spec), [0], bias_input=True)
    o = net.activate(XOR_X)[:, 0]
    np.testing.assert_allclose(o, 1.0 / (1.0 + np.exp(-4.9 * (np.array([0, 3, 3, 6]) - 1.5))), rtol=1e-14)
    f, solved = xor_fitness(o)
    assert not solved and f == pytest.approx((4.0 - np.abs(o - XOR_Y).sum()) ** 2)
    assert neat.network(g).activate(XOR_X[2]) == pytest.approx(o[2:3])


@pytest.mark.parametrize("seed", [1, 5])
def test_neat_solves_xor_with_a_hidden_neuron(seed):
    neat = NEAT.for_network(2, 1)
    rng = np.random.default_rng(seed)
    for _ in range(150):
        genomes = neat.ask(rng)
        results = [xor_fitness(neat.network(g).activate(XOR_X)[:, 0]) for g in genomes]
        neat.tell([f for f, _ in results])
        solved = [i for i, (_, ok) in enumerate(results) if ok]
        if solved:
            break
    assert solved
    assert neat.population[solved[0]].n_hidden >= 1  # XOR needs a hidden neuron


@pytest.mark.parametrize("bias", ["gene", "input", "both"])
def test_network_fast_path_equals_the_compiled_genome(bias):
    """neat.network builds feed-forward nets straight from the genes: same outputs as compile_genome."""
    neat = NEAT.for_network(3, 2, bias=bias, p_node_mut=0.5, p_conn_mut=0.5, output_activation="tanh")
    rng = np.random.default_rng(2)
    for _ in range(8):
        genomes = neat.ask(rng)
        neat.tell(rng.random(len(genomes)))
    X = rng.normal(size=(6, 3))
    for g in genomes:
        net = neat.network(g)
        slow = FeedForwardNetwork(compile_genome(g, neat.spec), [0, 1], bias_input=neat.spec.bias_input)
        np.testing.assert_allclose(net.activate(X), slow.activate(X), rtol=1e-13, atol=1e-15)
    assert max(g.n_hidden for g in neat.population) > 0  # hidden neurons were compared too
