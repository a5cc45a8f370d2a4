"""The compiled speciation (neuro.neat.kernels) against its numpy twin and the reference distance()."""

from __future__ import annotations

import numpy as np
import pytest

from neuro.neat import NEAT, NeatParams, Species, distance, init_genome, mutate, pack_genomes, speciate
from neuro.neat import kernels as K
from tests.neuro.neat.helpers import small_spec


def _population(n: int, seed: int, generations: int = 6) -> list:
    """Genomes with diverse structure: repeated structural and parameter mutation of initial genomes."""
    spec = small_spec()
    neat = NEAT(spec, NeatParams(population_size=n, p_conn_mut=0.6, p_node_mut=0.4, p_weight_mut=0.5,
                                 init="uniform"))
    rng = np.random.default_rng(seed)
    pop = [init_genome(spec, rng, "uniform", neat.history) for _ in range(n)]
    for _ in range(generations):
        for g in pop:
            mutate(g, spec, neat.params, neat.history, rng)
    pop[1] = pop[0].copy()  # an exact duplicate: distance 0
    return pop


@pytest.mark.parametrize("normalize", [False, True])
@pytest.mark.parametrize("genes", ["all", "connections"])
def test_block_distance_equals_the_reference_distance(normalize, genes):
    pop = _population(12, 0)
    keys, vals, cells, offs = pack_genomes(pop, genes)
    for a in range(len(pop)):
        for b in range(len(pop)):
            ref = distance(pop[a], pop[b], 1.0, 0.7, 0.6, normalize, genes)
            d = K.block_distance(keys, vals, cells, offs[a], offs[a + 1], offs[b], offs[b + 1],
                                 1.0, 0.7, 0.6, normalize)
            d_ref = K.block_distance_ref(keys, vals, cells, offs[a], offs[a + 1], offs[b], offs[b + 1],
                                         1.0, 0.7, 0.6, normalize)
            assert d == pytest.approx(ref, rel=1e-12, abs=1e-14)
            assert d_ref == pytest.approx(ref, rel=1e-12, abs=1e-14)
    assert distance(pop[0], pop[1], 1.0, 1.0, 0.6) == 0.0


def _python_speciate(population, species, params, next_id):
    """The pre-numba pure-Python pass (kept here as the reference): nearest representative under the
    threshold, first of equals; new representatives = member nearest the old one."""
    thr = params.compatib_thresh
    reps = [s.representative for s in species]
    members = [[] for _ in species]
    for i, g in enumerate(population):
        best, best_d = -1, thr
        for k, r in enumerate(reps):
            d = distance(g, r, params.c1, params.c2, params.c3, params.normalize_structure,
                         params.distance_genes)
            if d < best_d:
                best, best_d = k, d
        if best < 0:
            reps.append(g)
            members.append([i])
        else:
            members[best].append(i)
    out = []
    for k, m in enumerate(members):
        if not m:
            continue
        rep = reps[k]
        if k < len(species):
            d = [distance(population[i], rep, params.c1, params.c2, params.c3, params.normalize_structure,
                          params.distance_genes) for i in m]
            rep = population[m[int(np.argmin(d))]]
        out.append((m, rep))
    return out


@pytest.mark.parametrize("thr,normalize,genes", [(1.5, False, "all"), (4.0, False, "connections"),
                                                  (0.25, True, "all")])
def test_speciate_kernel_twin_and_python_reference_agree(thr, normalize, genes):
    pop = _population(30, 1)
    old = _population(30, 2)
    params = NeatParams(compatib_thresh=thr, c3=0.6, normalize_structure=normalize, distance_genes=genes)
    species = [Species(id=10 + k, representative=old[k], members=[]) for k in range(4)]
    a, nid_a = speciate(pop, species, params, 50, 3)
    b, nid_b = speciate(pop, species, params, 50, 3, use_numba=False)
    ref = _python_speciate(pop, species, params, 50)
    assert nid_a == nid_b
    assert [(s.id, s.members) for s in a] == [(s.id, s.members) for s in b]
    assert [(s.members, id(s.representative)) for s in a] == [(m, id(r)) for m, r in ref]
    assert sum(len(s.members) for s in a) == 30
    assert len(a) > 1
