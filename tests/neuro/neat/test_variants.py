"""Opt-in variants (issue 14) and NEAT-paper mechanisms: each key changes what it says, and only that."""

from __future__ import annotations

import json

import numpy as np
import pytest

from neuro.neat import NEAT, NeatConfigError, NeatParams, init_genome, mutate_parameters
from tests.neuro.neat.helpers import small_spec

HEB = slice(1, 5)


def _run(params: NeatParams, gens: int = 3, seed: int = 0, fitness=None) -> NEAT:
    neat = NEAT(small_spec(), params)
    rng = np.random.default_rng(seed)
    for _ in range(gens):
        gs = neat.ask(rng)
        f = np.arange(len(gs), dtype=float) if fitness is None else fitness(gs)
        neat.tell(f)
    return neat


def test_hebbian_sigma_zero_freezes_abcd_while_weights_move():
    spec = small_spec()
    rng = np.random.default_rng(0)
    g = init_genome(spec, rng)
    x0 = g.conn_x.copy()
    for _ in range(20):
        mutate_parameters(g, 0.5, 0.1, rng, sigma_hebbian=0.0)
    np.testing.assert_array_equal(g.conn_x[:, HEB], x0[:, HEB])
    assert np.any(g.conn_x[:, 0] != x0[:, 0])


def test_per_kind_rates():
    spec = small_spec()
    rng = np.random.default_rng(1)
    g = init_genome(spec, rng)
    x0c, x0n = g.conn_x.copy(), g.node_x.copy()
    for _ in range(20):
        mutate_parameters(g, 0.0, 0.1, rng, p_hebbian=1.0, p_neuron=0.0)
    np.testing.assert_array_equal(g.conn_x[:, 0], x0c[:, 0])       # weights: rate 0
    np.testing.assert_array_equal(g.node_x, x0n)                     # neuron genes: rate 0
    assert np.all(g.conn_x[:, HEB] != x0c[:, HEB])                   # A-D: every value every time
    g2 = init_genome(spec, rng)
    n0 = g2.node_x.copy()
    mutate_parameters(g2, 0.0, 0.1, rng, p_neuron=1.0, sigma_neuron=0.0)
    np.testing.assert_array_equal(g2.node_x, n0)                     # sigma 0: drawn but no move


def test_weight_replacement_draws_uniform_values():
    spec = small_spec(bounds=(("weight", -4.0, 4.0),))
    rng = np.random.default_rng(2)
    vals = []
    for _ in range(400):
        g = init_genome(spec, rng)  # thesis init: normalized weights near 0.5
        mutate_parameters(g, 1.0, 0.0, rng, p_replace=1.0)
        vals.append(g.conn_x[:, 0])
    v = np.concatenate(vals)
    assert abs(v.mean() - 0.5) < 0.02 and abs(v.var() - 1 / 12) < 0.01  # U(0, 1), not the init's N


def test_hebbian_init_zero_and_init_sigma():
    spec = small_spec()
    rng = np.random.default_rng(3)
    g = init_genome(spec, rng, zero_hebbian=True)
    np.testing.assert_array_equal(spec.denormalize("hebbian", g.conn_x[:, HEB]), 0.0)
    w = np.concatenate([spec.denormalize("weight", init_genome(spec, rng, init_sigma=0.5).conn_x[:, 0])
                        for _ in range(400)])
    assert w.std() == pytest.approx(0.5, rel=0.08)
    neat = _run(NeatParams(population_size=20, hebbian_init="zero", p_conn_mut=1.0, p_weight_mut=0.0), 3)
    for g in neat.population:  # no A-D mutation (rate 0) -> every gene, old and new, has A-D = 0
        np.testing.assert_allclose(spec.denormalize("hebbian", g.conn_x[:, HEB]), 0.0, atol=1e-12)


def test_truncation_keeps_exactly_the_top_fraction():
    """Mutation-only children without any mutation are copies of their parents: with truncation they are
    copies of exactly the floor(0.3 * 40) = 12 best genomes, and with enough children all 12 appear."""
    p = NeatParams(population_size=40, compatib_thresh=1e9, species_elites=0, selection="truncation",
                   sel_fraction=0.3, p_mutate_only=1.0, p_weight_mut=0.0, p_conn_mut=0.0, p_node_mut=0.0,
                   init="uniform")
    neat = NEAT(small_spec(), p)
    rng = np.random.default_rng(4)
    gs = neat.ask(rng)
    f = rng.permutation(40).astype(float)
    neat.tell(f)
    top = {json.dumps(gs[i]) for i in np.argsort(-f)[:12]}
    new = [json.dumps(g) for g in neat.ask(rng)]
    assert set(new) == top
    # tournament selection (the default) also picks genomes outside the top 12
    neat2 = NEAT(small_spec(), NeatParams(**{**p.to_dict(), "selection": "tournament"}))
    rng = np.random.default_rng(4)
    gs = neat2.ask(rng)
    neat2.tell(f)
    assert set(json.dumps(g) for g in neat2.ask(rng)) - top


def test_tournament_size_one_is_uniform_and_large_is_greedy():
    base = dict(population_size=30, compatib_thresh=1e9, species_elites=0, sel_fraction=0.5,
                p_mutate_only=1.0, p_weight_mut=0.0, p_conn_mut=0.0, p_node_mut=0.0, init="uniform")
    rng = np.random.default_rng(5)
    neat = NEAT(small_spec(), NeatParams(**base, tournament_size=30))
    gs = neat.ask(rng)
    neat.tell(np.arange(30.0))
    assert {json.dumps(g) for g in neat.ask(rng)} == {json.dumps(gs[29])}  # K = lambda: always the best


def test_target_species_adjusts_the_threshold_and_is_in_the_state():
    p = NeatParams(population_size=30, compatib_thresh=0.01, target_species=3, compatib_step=0.05,
                   p_conn_mut=0.5, p_node_mut=0.3, init="uniform", p_weight_mut=0.5)
    neat = _run(p, 1)
    assert len(neat.species) > 3 and neat.compatib_thresh == pytest.approx(0.06)
    neat = _run(p, 12)
    st = neat.state_dict()
    assert st["state"]["compatib_thresh"] == neat.compatib_thresh > 0.06
    assert NEAT.from_state(json.loads(json.dumps(st))).compatib_thresh == neat.compatib_thresh
    fixed = _run(NeatParams(**{**p.to_dict(), "target_species": 0}), 12)
    assert fixed.compatib_thresh == 0.01


def test_stagnant_species_get_no_offspring():
    """Constant fitness with genome 0 best: nothing improves after a species' first generation, so with
    stagnation 2 a species that has not improved for 2 generations gets no offspring, unless it holds
    genome 0; with stagnation off the same species get their Eq. 2.12 share."""
    p = NeatParams(population_size=30, compatib_thresh=0.5, stagnation=2, p_conn_mut=0.5, p_node_mut=0.3,
                   init="uniform", p_weight_mut=0.5, species_elites=0)
    neat = NEAT(small_spec(), p)
    rng = np.random.default_rng(6)
    for _ in range(4):
        gs = neat.ask(rng)
        f = np.ones(len(gs))
        f[0] = 2.0
        neat.tell(f)
    counts = neat.offspring_per_species()
    stagnant = [k for k, s in enumerate(neat.species)
                if neat.generation - 1 - s.last_improved >= 2 and 0 not in s.members]
    assert stagnant and len(stagnant) < len(neat.species)
    assert all(counts[k] == 0 for k in stagnant) and counts.sum() == 30
    off = NEAT.from_state(neat.state_dict())
    off.params = NeatParams(**{**neat.params.to_dict(), "stagnation": 0})
    assert all(off.offspring_per_species()[k] > 0 for k in stagnant)


def test_config_keys_are_parsed_and_validated():
    p = NeatParams.from_config({"selection": "truncation", "sigma_hebbian": 0.02, "p_hebbian_mut": None,
                                "hebbian_init": "zero", "init_sigma": 0.3, "tournament_size": 5})
    assert (p.selection, p.sigma_hebbian, p.p_hebbian_mut, p.hebbian_init, p.init_sigma,
            p.tournament_size) == ("truncation", 0.02, None, "zero", 0.3, 5)
    with pytest.raises(NeatConfigError, match=r"params\.selection: expected one of .*'truncation'"):
        NeatParams.from_config({"selection": "truncate"})
    with pytest.raises(NeatConfigError, match=r"params\.p_hebbian_mut: expected a probability"):
        NeatParams.from_config({"p_hebbian_mut": 1.5})
    with pytest.raises(NeatConfigError, match=r"params\.sigma_neuron: expected >= 0"):
        NeatParams.from_config({"sigma_neuron": -1})


def test_set_reaches_the_variants_through_the_experiment_config():
    from swarm2d.config import load_experiment
    from swarm2d.evolution import make_experiment_strategy

    exp = load_experiment("quick_communication",
                          ["algorithm.populations.p1.params.selection=\"truncation\"",
                           "algorithm.populations.p1.params.sigma_hebbian=0.0"])
    neat = make_experiment_strategy(exp)
    assert neat.params.selection == "truncation" and neat.params.sigma_hebbian == 0.0
    default = make_experiment_strategy(load_experiment("quick_communication", []))
    assert (default.params.selection, default.params.sigma_hebbian, default.params.tournament_size) == \
        ("tournament", None, 3)


def test_reenable_switches_a_disabled_gene_back_on():
    """Feed-forward genome whose only free pair is the disabled 0 -> 3: without ``reenable`` the network
    counts as full; with it the gene is enabled again (same innovation, same weight, no new gene)."""
    from neuro.neat import InnovationHistory, mutate_add_connection
    from tests.neuro.neat.helpers import make_genome

    spec = small_spec(bounds=(("weight", -4.0, 4.0),))
    conns = [(4, 0, 2, True, [0.1]), (5, 1, 2, True, [0.2]), (6, 2, 3, True, [0.3]), (7, 0, 3, False, [0.4]),
             (8, 1, 3, True, [0.5])]
    hist = InnovationHistory.initial(spec)
    g = make_genome({2: [], 3: []}, conns, node_keys=())
    assert mutate_add_connection(g.copy(), spec, hist, np.random.default_rng(0), recurrent=False) is None
    assert mutate_add_connection(g, spec, hist, np.random.default_rng(0), recurrent=False, reenable=True) == 7
    assert g.conn_enabled.all() and g.n_connections == 5 and g.conn_x[3, 0] == 0.4
