"""The NEAT strategy: ask/tell, elitism, Eq. 2.12 population bookkeeping, JSON state, config parsing."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from neuro.neat import (
    NEAT,
    NeatConfigError,
    NeatParams,
    NeatSpec,
    adjusted_fitness,
    compile_genome,
    init_genome,
    offspring_counts,
)
from neuro.strategy import Strategy, get_strategy_class
from neuro.topology import Topology
from tests.neuro.neat.helpers import small_spec

APPENDIX_A = Path(__file__).resolve().parents[2] / "data" / "appendix_a.json"


def _fitness(genomes: list[dict]) -> np.ndarray:
    """A deterministic, structure-sensitive fitness: distinct values, no ties."""
    return np.array([sum(g["connections"]["params"]["weight"]) + 0.1 * len(g["nodes"]["id"]) + 1e-6 * i
                     for i, g in enumerate(genomes)])


def _neat(pop: int = 40, **kw) -> NEAT:
    params = NeatParams(population_size=pop, p_conn_mut=0.5, p_node_mut=0.3, compatib_thresh=2.0, **kw)
    return NEAT(small_spec(), params)


def test_registered_and_conforms():
    assert get_strategy_class("NEAT") is NEAT
    assert isinstance(_neat(), Strategy)


def test_elites_survive_bit_identical_and_counts_follow_eq_2_12():
    neat = NEAT(small_spec(), NeatParams(population_size=60, p_conn_mut=0.5, p_node_mut=0.3,
                                         compatib_thresh=4.0, init="uniform", p_weight_mut=0.5))
    rng = np.random.default_rng(0)
    for _ in range(4):
        genomes = neat.ask(rng)
        assert len(genomes) == 60
        fit = _fitness(genomes)
        fit[3] = np.nan  # a failed episode
        neat.tell(fit)
    species = [list(s.members) for s in neat.species]
    assert len(species) > 1
    old = [json.dumps(g) for g in genomes]
    adj = adjusted_fitness(neat.fitness)
    counts = offspring_counts(np.array([adj[m].mean() for m in species]), 60)
    new = [json.dumps(g) for g in neat.ask(rng)]
    assert len(new) == 60
    ranked_fit = np.where(np.isnan(fit), -np.inf, fit)
    pos = n_elites = 0
    for members, n in zip(species, counts.tolist(), strict=True):
        ranked = sorted(members, key=lambda i: -ranked_fit[i])
        n_el = min(2, n, len(members))
        # the species' block of the new population starts with its elites, untouched
        assert new[pos:pos + n_el] == [old[i] for i in ranked[:n_el]]
        pos += n
        n_elites += n_el
    assert pos == 60
    # everything else went through crossover + mutation: (nearly) all differ from every old genome
    assert sum(g not in set(old) for g in new) >= 0.9 * (60 - n_elites)


def test_elite_min_size():
    params = NeatParams(population_size=20, compatib_thresh=100.0, species_elites=2, elite_min_size=21,
                        p_weight_mut=1.0)
    neat = NEAT(small_spec(), params)
    rng = np.random.default_rng(1)
    old = neat.ask(rng)
    neat.tell(_fitness(old))
    assert not set(map(json.dumps, neat.ask(rng))) & set(map(json.dumps, old))  # 20 < 21: no elite


def test_no_elites_when_E_is_zero():
    neat = _neat(pop=30, species_elites=0, p_weight_mut=1.0)
    rng = np.random.default_rng(1)
    old = neat.ask(rng)
    neat.tell(_fitness(old))
    new = neat.ask(rng)
    assert not set(map(json.dumps, new)) & set(map(json.dumps, old))


def test_nan_is_never_best_and_best_is_best_ever():
    neat = _neat(pop=10)
    rng = np.random.default_rng(2)
    g = neat.ask(rng)
    neat.tell([np.nan] * 9 + [-3.0])
    assert neat.best() == (g[9], -3.0)
    g2 = neat.ask(rng)
    neat.tell([np.nan] * 5 + [-4.0] * 5)
    assert neat.best()[1] == -3.0
    neat.ask(rng)
    with pytest.raises(ValueError, match="fitness values"):
        neat.tell([1.0] * 3)
    assert g2


def test_ask_tell_order_is_enforced():
    neat = _neat(pop=5)
    rng = np.random.default_rng(0)
    with pytest.raises(RuntimeError):
        neat.tell([0.0] * 5)
    neat.ask(rng)
    with pytest.raises(RuntimeError):
        neat.ask(rng)
    with pytest.raises(RuntimeError):
        neat.state_dict()


def test_state_round_trip_continues_bit_for_bit():
    neat = _neat(pop=30)
    rng = np.random.default_rng(3)
    for gen in range(3):
        gs = neat.ask(rng)
        f = _fitness(gs)
        f[gen] = np.nan
        neat.tell(f)
    text = json.dumps(neat.state_dict(), allow_nan=False)  # strict JSON
    twin = NEAT.from_state(json.loads(text))
    assert json.dumps(twin.state_dict(), allow_nan=False) == text
    rng2 = np.random.default_rng()
    rng2.bit_generator.state = rng.bit_generator.state
    for _ in range(3):
        a, b = neat.ask(rng), twin.ask(rng2)
        assert a == b
        neat.tell(_fitness(a))
        twin.tell(_fitness(b))
    assert json.dumps(neat.state_dict()) == json.dumps(twin.state_dict())
    with pytest.raises(ValueError, match="strategy"):
        NEAT.from_state({**json.loads(text), "strategy": "SNES"})


def test_from_topology_with_the_appendix_a_config():
    cfg = json.loads(APPENDIX_A.read_text())
    topo = Topology.from_config(cfg["topology"])
    alg = cfg["algorithm"]
    neat = NEAT.from_topology(topo, alg["populations"]["p1"], alg["population_size"])
    p = neat.params
    assert (p.population_size, p.p_weight_mut, p.p_node_mut, p.p_conn_mut, p.compatib_thresh) == \
        (300, 0.1, 0.02, 0.15, 0.35)
    assert (p.c1, p.c2, p.c3, p.species_elites, p.sigma_w, p.sel_fraction) == (1.0, 1.0, 0.6, 2, 0.1, 0.3)
    spec = neat.spec
    assert spec.n_inputs == 19 and spec.n_initial_neurons == 10 and len(spec.synapses) == 120
    assert spec.bounds_map == {"weight": (-4.0, 4.0), "bias": (-3.0, 3.0), "tau": (-0.9, 1.2),
                               "hebbian": (-2.0, 2.0)}
    rng = np.random.default_rng(0)
    genomes = neat.ask(rng)
    assert len(genomes) == 300 and len(neat.species) == 1  # identical structure, near-identical values
    net = neat.decode(genomes[0])
    net.validate()
    assert net.n_neurons == 10 and net.mask.sum() == 120 and net.plastic.sum() == 120
    np.testing.assert_array_equal(net.activation, topo.activation_codes())
    mask, plastic = topo.full_structure()
    np.testing.assert_array_equal(net.mask, mask)
    assert NeatSpec.from_dict(json.loads(json.dumps(spec.to_dict()))) == spec


def test_config_errors_name_the_path():
    with pytest.raises(NeatConfigError, match=r"p_weight_mutt: unknown key \(did you mean 'p_weight_mut'"):
        NeatParams.from_config({"p_weight_mutt": 0.1})
    with pytest.raises(NeatConfigError, match=r"params\.c3: expected a number, got 'big'"):
        NeatParams.from_config({"c3": "big"})
    with pytest.raises(NeatConfigError, match=r"params\.p_node_mut: expected a probability"):
        NeatParams.from_config({"p_node_mut": 2})
    with pytest.raises(NeatConfigError, match=r"species_elites: expected an integer"):
        NeatParams.from_config({"species_elites": 1.5})
    base = {"objects": ["synapses:weights:all"], "max_vals": [1], "min_vals": [-1]}
    assert NeatSpec.parse_objects(base) == (("weight", -1.0, 1.0),)
    with pytest.raises(NeatConfigError, match=r"objects\[0\]: unknown query 'synapses:weight:all'"):
        NeatSpec.parse_objects({**base, "objects": ["synapses:weight:all"]})
    with pytest.raises(NeatConfigError, match="not supported by NEAT"):
        NeatSpec.parse_objects({**base, "objects": ["synapses:weights:sensory"]})
    with pytest.raises(NeatConfigError, match="min < max"):
        NeatSpec.parse_objects({**base, "min_vals": [2]})
    with pytest.raises(NeatConfigError, match="needs 'synapses:weights:all'"):
        NeatSpec.parse_objects({"objects": ["neurons:bias:all"], "max_vals": [1], "min_vals": [-1]})


def test_evolving_topologies_is_a_capability_of_the_strategy_class():
    """swarm2d asks the class (``evolves_topology``), not the name: NEAT builds, compiles and samples its
    genomes from the topology; the ES family does not (their class methods refuse)."""
    assert get_strategy_class("NEAT").evolves_topology is True
    for name in ("GA", "CMAES", "XNES", "SNES"):
        cls = get_strategy_class(name)
        assert issubclass(cls, Strategy) and cls.evolves_topology is False
        with pytest.raises(NotImplementedError, match="does not evolve topologies"):
            cls.sample_genome(None, {}, np.random.default_rng(0))
        assert cls(dim=3).generation_stats() == {}
    cfg = json.loads(APPENDIX_A.read_text())
    topo = Topology.from_config(cfg["topology"])
    pop = cfg["algorithm"]["populations"]["p1"]
    spec = NeatSpec.from_topology(topo, pop)
    genome = NEAT.sample_genome(topo, pop, np.random.default_rng(3))
    assert genome == init_genome(spec, np.random.default_rng(3)).to_dict()
    got, want = NEAT.genome_compiler(topo, pop)(genome), compile_genome(genome, spec)
    assert got.W.shape == (10, 29) and np.array_equal(got.W, want.W) and np.array_equal(got.tau, want.tau)
    neat = _neat(pop=30)
    neat.tell(_fitness(neat.ask(np.random.default_rng(0))))
    neat.ask(np.random.default_rng(1))
    assert neat.generation_stats() == {"species": len(neat.species)} and len(neat.species) >= 1
    NEAT.check_params(pop["params"], "algorithm.populations.p1.params")
    with pytest.raises(NeatConfigError, match=r"^algorithm\.populations\.p1\.params\.c1: expected >= 0"):
        NEAT.check_params({"c1": -1.0}, "algorithm.populations.p1.params")
