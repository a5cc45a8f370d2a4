"""XOR, the NEAT benchmark (Stanley & Miikkulainen 2002, section 4.1), on :mod:`neuro.neat`.

Setup as in the NEAT paper: 3 inputs (``x1``, ``x2`` and a constant bias input 1), one sigmoid output
neuron, initially connected to the three inputs; fitness ``(4 - sum_p |o_p - y_p|)^2``; solved when every
output rounds to its target (``o > 0.5`` iff ``y = 1``). The output neuron and the hidden neurons added by
NEAT have the steepened sigmoid of the paper, ``sigma(4.9 z)``, i.e. a fixed (not evolved) gain 4.9 and
bias 0; only synapse weights are evolved, in ``[-3, 3]`` (:data:`WEIGHT_BOUND`).

The genome is evaluated on its compiled :class:`~neuro.network.NetworkParams` by synchronous relaxation
from rest, ``u <- F(g (W_I x + W_N u + b))``, for ``H + 1`` sweeps (``H`` neurons): exact for a
feed-forward graph (its depth is at most ``H``); a recurrent genome is scored on the state it reaches.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from neuro.neat import NEAT, NeatParams, NeatSpec, NeuronSpec, SynapseSpec
from neuro.network import ACT_SIGMOID, NetworkParams

XOR_X = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 1.0], [1.0, 0.0, 1.0], [1.0, 1.0, 1.0]])
"""``(4, 3)`` patterns ``[x1, x2, bias]``."""
XOR_Y = np.array([0.0, 1.0, 1.0, 0.0])
"""``(4,)`` targets."""
GAIN = 4.9
WEIGHT_BOUND = 3.0

XOR_PARAMS = NeatParams(
    population_size=150,
    p_weight_mut=0.5,
    p_conn_mut=0.05,
    p_node_mut=0.05,
    sigma_w=0.12,
    compatib_thresh=3.0,
    c1=1.0,
    c2=1.0,
    c3=2.0,
    species_elites=1,
    elite_min_size=6,
    tournament_size=3,
    sel_fraction=0.3,
    init="uniform",
    recurrent=False,
)
"""Hyperparameters tuned for XOR (docs/neat.md). Against Table 4.2: the NEAT paper's ``delta_t = 3`` (with
unnormalized ``E + D``, Table 4.2's 0.3 makes every genome its own species at population 150), ``c3 = 2``
on normalized differences (about 0.33 per weight unit in ``[-3, 3]``), one elite only in species of more
than five members (NEAT paper; with the thesis's elites in every species the many singleton species just
copy themselves), weights uniform in the box at start, a feed-forward graph, and mutation rates of the NEAT
paper's XOR for connections (``p_mc = 0.05``), Table 4.2's ``p_mn = 0.05``, heavier weight mutation."""


def xor_spec(evolve_bias: bool = False, weight_bound: float = WEIGHT_BOUND) -> NeatSpec:
    """3 inputs -> 1 sigmoid output (gain 4.9), weights evolved in ``[-3, 3]``.

    Args:
        evolve_bias: also evolve neuron biases in the same range (else bias 0; the bias input does the job).
        weight_bound: weights (and biases) are evolved in ``[-weight_bound, weight_bound]``.
    """
    bounds: tuple[tuple[str, float, float], ...] = (("weight", -weight_bound, weight_bound),)
    if evolve_bias:
        bounds += (("bias", -weight_bound, weight_bound),)
    return NeatSpec(
        n_inputs=3,
        neurons=(NeuronSpec(ensemble="OUT", kind="motor", activation=ACT_SIGMOID,
                            values=(("bias", 0.0), ("gain", GAIN))),),
        synapses=tuple(SynapseSpec(pre=j, post=0, p=1.0, trainable=False) for j in range(3)),
        bounds=bounds,
        defaults=(("bias", 0.0), ("tau", 1.0), ("gain", GAIN)),
        hidden_activation=ACT_SIGMOID,
        new_synapse_trainable=False,
    )


def xor_outputs(net: NetworkParams) -> np.ndarray:
    """``(4,)`` output activity for the four patterns (relaxation from rest, ``H + 1`` sweeps)."""
    I, H = net.n_inputs, net.n_neurons
    drive = XOR_X @ net.W[:, :I].T  # (4, H), constant over the sweeps
    WN = net.W[:, I:].T
    u = np.zeros((4, H))
    for _ in range(H + 1):
        z = net.gain * (drive + u @ WN + net.bias)
        u = np.where(net.activation == ACT_SIGMOID, 1.0 / (1.0 + np.exp(-z)), np.tanh(z))
    return u[:, 0]


def xor_fitness(net: NetworkParams) -> tuple[float, bool]:
    """``((4 - sum |o - y|)^2, solved)``."""
    o = xor_outputs(net)
    return float((4.0 - np.abs(o - XOR_Y).sum()) ** 2), bool(np.all((o > 0.5) == (XOR_Y > 0.5)))


def run_xor(seed: int, params: NeatParams = XOR_PARAMS, generations: int = 150,
            population_size: int | None = None, evolve_bias: bool = False,
            weight_bound: float = WEIGHT_BOUND) -> dict:
    """One seeded XOR run; stops at the first generation holding a solution.

    Args:
        seed: seed of the run's ``numpy.random.default_rng``.
        params: hyperparameters.
        generations: maximum number of generations.
        population_size: overrides ``params.population_size``.
        evolve_bias, weight_bound: see :func:`xor_spec`.

    Returns:
        ``{"seed", "solved", "generations", "evaluations", "hidden", "connections", "species"}``:
        generations run, networks evaluated (whole generations, as in the NEAT paper), hidden neurons
        and enabled connections of the first solution found (``None`` if unsolved), species at the end.
    """
    if population_size is not None:
        params = replace(params, population_size=population_size)
    rng = np.random.default_rng(seed)
    neat = NEAT(xor_spec(evolve_bias, weight_bound), params)
    evaluations = 0
    for gen in range(generations):
        genomes = neat.ask(rng)
        results = [xor_fitness(neat.decode(g)) for g in genomes]
        fit = np.array([r[0] for r in results])
        neat.tell(fit)
        evaluations += len(genomes)
        solved = [i for i, r in enumerate(results) if r[1]]
        if solved:
            sol = neat.population[solved[0]]
            return {"seed": seed, "solved": True, "generations": gen + 1, "evaluations": evaluations,
                    "hidden": sol.n_hidden, "connections": sol.n_enabled, "species": len(neat.species)}
    return {"seed": seed, "solved": False, "generations": generations, "evaluations": evaluations,
            "hidden": None, "connections": None, "species": len(neat.species)}
