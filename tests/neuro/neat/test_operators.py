"""NEAT operators against known answers (thesis section 2.2, Eq. 2.10-2.12, Algorithm 1)."""

from __future__ import annotations

import json

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from neuro.neat import (
    KIND_HIDDEN,
    Genome,
    InnovationHistory,
    NeatParams,
    Species,
    adjusted_fitness,
    compile_genome,
    crossover,
    distance,
    init_genome,
    mutate_add_connection,
    mutate_add_node,
    mutate_parameters,
    offspring_counts,
    speciate,
    tournament_select,
    tournament_win_probability,
)
from tests.neuro.neat.helpers import make_genome, small_spec

# ----------------------------------------------------------------------------------------------------
# Innovation numbers


def test_initial_numbering_is_a_function_of_the_spec():
    spec = small_spec()
    h = InnovationHistory.initial(spec)
    assert h.next_id == 9
    assert h.connections == {(0, 2): 4, (1, 2): 5, (2, 3): 6, (0, 3): 7, (1, 3): 8}
    g = init_genome(spec, np.random.default_rng(0), history=h)
    assert g.node_id.tolist() == [2, 3]
    assert g.conn_innov.tolist() == [4, 5, 6, 7, 8]
    assert g.conn_pre.tolist() == [0, 1, 2, 0, 1] and g.conn_post.tolist() == [2, 2, 3, 3, 3]


def test_rediscovered_connection_keeps_its_number():
    """Two genomes filling their free pairs in different random orders give each pair the same number."""
    spec = small_spec()
    h = InnovationHistory.initial(spec)
    maps = []
    for seed in (1, 2):
        g = init_genome(spec, np.random.default_rng(seed), history=h)
        rng = np.random.default_rng(seed + 10)
        added = []
        while (innov := mutate_add_connection(g, spec, h, rng)) is not None:
            added.append(innov)
        assert len(added) == 3  # 2 x 4 pairs, 5 initial: 2->2, 3->2, 3->3 (self-connections allowed)
        maps.append({(int(a), int(b)): int(i) for a, b, i in zip(g.conn_pre, g.conn_post, g.conn_innov,
                                                                   strict=True)})
        assert np.all(np.diff(g.conn_innov) > 0)
    assert maps[0] == maps[1]
    assert {maps[0][(2, 2)], maps[0][(3, 2)], maps[0][(3, 3)]} == {9, 10, 11}
    assert h.next_id == 12


def _only_enabled(g: Genome, innov: int) -> Genome:
    g.conn_enabled[:] = g.conn_innov == innov
    return g


def test_same_split_same_ids_across_genomes_and_generations():
    spec = small_spec()
    h = InnovationHistory.initial(spec)
    rng = np.random.default_rng(0)
    a = _only_enabled(init_genome(spec, rng, history=h), 6)
    b = _only_enabled(init_genome(spec, rng, history=h), 6)
    na = mutate_add_node(a, spec, h, rng)
    nb = mutate_add_node(b, spec, h, rng)
    assert na == nb == 9
    assert a.conn_innov.tolist() == b.conn_innov.tolist() == [4, 5, 6, 7, 8, 10, 11]
    assert h.connections[(2, 9)] == 10 and h.connections[(9, 3)] == 11
    # a genome that already holds node 9 and splits connection 6 again gets a new node
    c = a.copy()
    c.conn_enabled[c.conn_innov == 6] = True
    _only_enabled(c, 6)
    assert mutate_add_node(c, spec, h, rng) == 12
    assert h.splits[6] == [9, 12]
    # the history survives JSON (a later generation, a resumed run): the first split id is reused
    h2 = InnovationHistory.from_dict(json.loads(json.dumps(h.to_dict())))
    d = _only_enabled(init_genome(spec, rng, history=h2), 6)
    assert mutate_add_node(d, spec, h2, rng) == 9
    assert h2.to_dict() == h.to_dict()


# ----------------------------------------------------------------------------------------------------
# Mutation


def test_node_mutation_copies_the_split_connection():
    spec = small_spec()
    h = InnovationHistory.initial(spec)
    rng = np.random.default_rng(3)
    g = init_genome(spec, rng, init="uniform", history=h)
    before = g.copy()
    nid = mutate_add_node(g, spec, h, rng)
    split = int(np.flatnonzero(~g.conn_enabled)[0])
    innov = int(g.conn_innov[split])
    old = int(np.flatnonzero(before.conn_innov == innov)[0])
    pre, post = int(before.conn_pre[old]), int(before.conn_post[old])
    i_in = int(np.flatnonzero((g.conn_pre == pre) & (g.conn_post == nid))[0])
    i_out = int(np.flatnonzero((g.conn_pre == nid) & (g.conn_post == post))[0])
    assert g.conn_keys == ("weight", "A", "B", "C", "D")
    np.testing.assert_array_equal(g.conn_x[i_out], before.conn_x[old])  # all five parameters copied
    np.testing.assert_array_equal(g.conn_x[split], before.conn_x[old])  # disabled, unchanged
    assert g.conn_x[i_in, 0] == (1.0 + 4.0) / 8.0  # weight 1 in [-4, 4]
    assert g.conn_enabled[i_in] and g.conn_enabled[i_out] and g.conn_trainable[[i_in, i_out]].all()
    assert g.node_id.tolist() == [2, 3, nid] and g.node_kind[2] == KIND_HIDDEN
    assert g.n_enabled == before.n_enabled + 1


def test_node_mutation_thesis_variant_draws_the_in_weight():
    spec = small_spec()
    h = InnovationHistory.initial(spec)
    g = init_genome(spec, np.random.default_rng(0), history=h)
    _only_enabled(g, 6)
    mutate_add_node(g, spec, h, np.random.default_rng(1), split_in_weight=None)
    w_in = spec.denormalize("weight", g.conn_x[g.conn_innov == 10, 0])[0]
    assert w_in != 1.0 and abs(w_in) < 0.5  # N(0, 0.1^2)


def test_parameter_mutation():
    spec = small_spec(trainable=False)
    g = init_genome(spec, np.random.default_rng(0), init="uniform")
    m = g.copy()
    n = mutate_parameters(m, 1.0, 0.1, np.random.default_rng(1))
    assert n == m.node_x.size + m.n_connections  # Hebbian genes of non-trainable synapses are inert
    assert np.all(m.node_x != g.node_x) and np.all(m.conn_x[:, 0] != g.conn_x[:, 0])
    np.testing.assert_array_equal(m.conn_x[:, 1:], g.conn_x[:, 1:])
    assert np.all((m.conn_x >= 0) & (m.conn_x <= 1)) and np.all((m.node_x >= 0) & (m.node_x <= 1))
    z = g.copy()
    assert mutate_parameters(z, 0.0, 0.1, np.random.default_rng(1)) == 0
    np.testing.assert_array_equal(z.conn_x, g.conn_x)
    # clipping: a huge sigma sends values to the faces of the box
    c = g.copy()
    mutate_parameters(c, 1.0, 1e6, np.random.default_rng(2))
    assert set(np.unique(c.conn_x[:, 0])) <= {0.0, 1.0}


def test_parameter_mutation_rate_is_p():
    spec = small_spec()
    g = init_genome(spec, np.random.default_rng(0), init="uniform")
    rng = np.random.default_rng(5)
    counts = [mutate_parameters(g.copy(), 0.1, 0.05, rng) for _ in range(2000)]
    cells = g.node_x.size + g.conn_x.size
    assert abs(np.mean(counts) / cells - 0.1) < 0.01


def _has_cycle(g: Genome, n_inputs: int) -> bool:
    edges = {(int(a), int(b)) for a, b in zip(g.conn_pre, g.conn_post, strict=True) if a >= n_inputs}
    nodes = set(g.node_id.tolist())
    indeg = {n: 0 for n in nodes}
    for _, b in edges:
        indeg[b] += 1
    todo = [n for n in nodes if indeg[n] == 0]
    seen = 0
    while todo:
        n = todo.pop()
        seen += 1
        for a, b in edges:
            if a == n:
                indeg[b] -= 1
                if indeg[b] == 0:
                    todo.append(b)
    return seen < len(nodes)


def test_connection_mutation_targets_neurons_only_and_allows_self_loops():
    spec = small_spec()
    h = InnovationHistory.initial(spec)
    rng = np.random.default_rng(0)
    selfloops = 0
    for _ in range(60):
        g = init_genome(spec, rng, history=h)
        for _ in range(3):
            mutate_add_node(g, spec, h, rng)
        for _ in range(4):
            mutate_add_connection(g, spec, h, rng)
        assert np.all(np.isin(g.conn_post, g.node_id))
        assert np.all(np.isin(g.conn_pre, np.concatenate([[0, 1], g.node_id])))
        assert len(set(zip(g.conn_pre.tolist(), g.conn_post.tolist(), strict=True))) == g.n_connections
        selfloops += int(np.sum(g.conn_pre == g.conn_post))
    assert selfloops > 0


def test_connection_mutation_feed_forward_option_never_closes_a_cycle():
    spec = small_spec()
    h = InnovationHistory.initial(spec)
    rng = np.random.default_rng(1)
    for _ in range(60):
        g = init_genome(spec, rng, history=h)
        for _ in range(4):
            mutate_add_node(g, spec, h, rng)
            mutate_add_connection(g, spec, h, rng, recurrent=False)
        assert not _has_cycle(g, spec.n_inputs)


# ----------------------------------------------------------------------------------------------------
# Crossover


def _parents():
    # p1: nodes 2, 3; connections 4, 5, 6, 8
    p1 = make_genome({2: [0.1], 3: [0.2]},
                     [(4, 0, 2, True, [0.11]), (5, 1, 2, True, [0.12]), (6, 2, 3, True, [0.13]),
                      (8, 1, 3, True, [0.14])])
    # p2: nodes 2, 3, 10; connections 4, 6, 7, 11, 12 (10 split 0 -> 3)
    p2 = make_genome({2: [0.9], 3: [0.8], 10: [0.7]},
                     [(4, 0, 2, True, [0.91]), (6, 2, 3, True, [0.93]), (7, 0, 3, False, [0.97]),
                      (11, 0, 10, True, [0.95]), (12, 10, 3, True, [0.96])])
    return p1, p2


@pytest.mark.parametrize("order", ["fit_second", "fit_first"])
def test_crossover_alignment_and_inheritance(order):
    p1, p2 = _parents()
    rng = np.random.default_rng(0)
    from_p1 = np.zeros(4)  # matching genes: nodes 2, 3, connections 4, 6
    n = 2000
    for _ in range(n):
        if order == "fit_second":
            c = crossover(p1, 1.0, p2, 2.0, rng)
        else:
            c = crossover(p2, 2.0, p1, 1.0, rng)
        assert c.node_id.tolist() == [2, 3, 10]  # the fitter parent's topology
        assert c.conn_innov.tolist() == [4, 6, 7, 11, 12]
        assert c.node_x[2, 0] == 0.7 and c.conn_x[2:, 0].tolist() == [0.97, 0.95, 0.96]  # disjoint/excess
        assert c.node_x[0, 0] in (0.1, 0.9) and c.node_x[1, 0] in (0.2, 0.8)
        assert c.conn_x[0, 0] in (0.11, 0.91) and c.conn_x[1, 0] in (0.13, 0.93)
        assert c.conn_enabled[[0, 1, 3, 4]].all()  # enabled in both (or in the fitter only): enabled
        from_p1 += [c.node_x[0, 0] == 0.1, c.node_x[1, 0] == 0.2, c.conn_x[0, 0] == 0.11,
                    c.conn_x[1, 0] == 0.13]
    np.testing.assert_allclose(from_p1 / n, 0.5, atol=0.05)


def test_crossover_does_not_touch_the_parents():
    p1, p2 = _parents()
    d1, d2 = json.dumps(p1.to_dict()), json.dumps(p2.to_dict())
    crossover(p1, 1.0, p2, 2.0, np.random.default_rng(0))
    assert json.dumps(p1.to_dict()) == d1 and json.dumps(p2.to_dict()) == d2


def test_disabled_in_either_parent_stays_disabled_with_p_075():
    p1, p2 = _parents()
    p1.conn_enabled[p1.conn_innov == 4] = False  # matching gene 4 disabled in the less fit parent only
    rng = np.random.default_rng(7)
    n = 4000
    dis4 = dis7 = 0
    for _ in range(n):
        c = crossover(p1, 1.0, p2, 2.0, rng)
        dis4 += not c.conn_enabled[0]
        dis7 += not c.conn_enabled[2]  # disjoint gene 7, disabled in the fitter parent
        assert c.conn_enabled[1]  # gene 6 enabled in both
    se = np.sqrt(0.75 * 0.25 / n)
    assert abs(dis4 / n - 0.75) < 5 * se
    assert abs(dis7 / n - 0.75) < 5 * se


def test_crossover_ties_and_nan():
    p1, p2 = _parents()
    rng = np.random.default_rng(0)
    assert crossover(p1, 1.0, p2, 1.0, rng).conn_innov.tolist() == [4, 5, 6, 8]  # tie: fewer genes
    assert crossover(p1, float("nan"), p2, -5.0, rng).conn_innov.tolist() == [4, 6, 7, 11, 12]
    assert crossover(p2, float("nan"), p1, -5.0, rng).conn_innov.tolist() == [4, 5, 6, 8]


# ----------------------------------------------------------------------------------------------------
# Speciation, Eq. 2.11


def test_distance_by_hand():
    p1, p2 = _parents()
    # genes of p1: 2 3 4 5 6 8 (max 8); of p2: 2 3 4 6 7 10 11 12 (max 12). Common: 2 3 4 6.
    # p1's 5 and 8 and p2's 7 are disjoint (<= 8): D = 3; p2's 10 11 12 are excess (> 8): E = 3.
    # theta (common): |0.1-0.9| + |0.2-0.8| + |0.11-0.91| + |0.13-0.93| = 3.0 over d_c = 4.
    assert distance(p1, p2, 1.0, 0.5, 2.0) == pytest.approx(1.0 * 3 + 0.5 * 3 + 2.0 * 3.0 / 4)
    assert distance(p2, p1, 1.0, 0.5, 2.0) == pytest.approx(6.0)
    assert distance(p1, p1, 1.0, 1.0, 1.0) == 0.0
    # NEAT-paper option: E and D divided by the larger genome's gene count, N = 8
    assert distance(p1, p2, 1.0, 0.5, 2.0, normalize=True) == pytest.approx((3 + 1.5) / 8 + 1.5)


def test_distance_parameters_of_trainable_synapses_include_abcd():
    keys = ("weight", "A", "B", "C", "D")
    a = make_genome({2: [], 3: []}, [(4, 0, 2, True, [0.5] * 5), (6, 2, 3, True, [0.5] * 5)],
                    node_keys=(), conn_keys=keys)
    b = make_genome({2: [], 3: []}, [(4, 0, 2, True, [0.6] * 5), (6, 2, 3, True, [0.8, 0.1, 0.1, 0.1, 0.1])],
                    node_keys=(), conn_keys=keys)
    a.conn_trainable[1] = b.conn_trainable[1] = False  # gene 6: only its weight counts
    # |diff|: gene 4 -> 5 x 0.1; gene 6 -> 0.3. d_c = 6.
    assert distance(a, b, 1.0, 1.0, 3.0) == pytest.approx(3.0 * (0.5 + 0.3) / 6)


def test_speciation_assignment_representatives_and_extinction():
    params = NeatParams(compatib_thresh=1.0, c1=1.0, c2=1.0, c3=1.0)
    base = [(4, 0, 2, True, [0.5]), (6, 2, 3, True, [0.5])]
    rep_a = make_genome({2: [0.5], 3: [0.5]}, base)
    rep_b = make_genome({2: [0.5], 3: [0.5]}, base + [(7, 0, 3, True, [0.5]), (8, 1, 3, True, [0.5])])
    rep_c = make_genome({2: [0.0], 3: [0.0]}, [(5, 1, 2, True, [0.0])])  # no member will be near it
    species = [Species(0, rep_a, [0]), Species(1, rep_b, [1]), Species(2, rep_c, [2])]
    near_a1 = make_genome({2: [0.6], 3: [0.5]}, base)  # delta = 0.1 / 4
    near_a2 = make_genome({2: [0.5], 3: [0.52]}, base)  # delta = 0.02 / 4 (nearest to rep_a)
    near_b = make_genome({2: [0.5], 3: [0.5]}, base + [(7, 0, 3, True, [0.5]), (8, 1, 3, True, [0.9])])
    far = make_genome({2: [0.5], 3: [0.5]}, base + [(9, 1, 2, True, [0.5]), (10, 1, 3, True, [0.5])])
    far2 = make_genome({2: [0.5], 3: [0.5]}, base + [(9, 1, 2, True, [0.5]), (10, 1, 3, True, [0.6])])
    pop = [near_a1, near_b, far, near_a2, far2]
    out, next_id = speciate(pop, species, params, next_id=3, generation=7)
    assert [s.id for s in out] == [0, 1, 3]  # species 2 extinct, species 3 founded by `far`
    assert [s.members for s in out] == [[0, 3], [1], [2, 4]]
    assert out[0].representative is near_a2  # nearest member to the previous representative
    assert out[1].representative is near_b
    assert out[2].representative is far and out[2].born == 7
    assert next_id == 4


# ----------------------------------------------------------------------------------------------------
# Offspring, Eq. 2.12, and selection, Algorithm 1


def test_offspring_counts_known_answer():
    # shares 10 * [1, 2, 3] / 6 = [1.67, 3.33, 5]: floors 1, 3, 5, one left for the largest fraction
    assert offspring_counts(np.array([1.0, 2.0, 3.0]), 10).tolist() == [2, 3, 5]
    assert offspring_counts(np.array([0.0, 0.0, 0.0]), 7).tolist() == [3, 2, 2]  # F_tot = 0: equal shares
    assert offspring_counts(np.array([5.0, 0.0]), 4).tolist() == [4, 0]


@settings(max_examples=200, deadline=None)
@given(st.lists(st.floats(0.0, 1e6, allow_nan=False), min_size=1, max_size=40), st.integers(1, 500))
def test_offspring_counts_sum_to_the_population(means, lam):
    n = offspring_counts(np.array(means), lam)
    assert n.sum() == lam and np.all(n >= 0)
    share = np.array(means) / sum(means) * lam if sum(means) > 0 else np.full(len(means), lam / len(means))
    assert np.all(np.abs(n - share) < 1.0 + 1e-9)


def test_adjusted_fitness_nan_and_negative():
    np.testing.assert_array_equal(adjusted_fitness(np.array([np.nan, -2.0, 3.0, np.inf])), [0, 0, 5, 0])
    np.testing.assert_array_equal(adjusted_fitness(np.array([1.0, 2.0])), [1.0, 2.0])
    np.testing.assert_array_equal(adjusted_fitness(np.array([np.nan, np.nan])), [0.0, 0.0])


@pytest.mark.parametrize("k", [1, 2, 3, 5])
def test_tournament_pressure_matches_the_analytic_probability(k):
    n, trials = 8, 40000
    fitness = np.array([3.0, 7.0, 1.0, 8.0, 2.0, 6.0, 5.0, 4.0])
    win = tournament_select(fitness, k, trials, np.random.default_rng(k))
    freq = np.bincount(win, minlength=n) / trials
    rank_of = np.argsort(np.argsort(-fitness))  # 0 = best
    expected = tournament_win_probability(n, k)[rank_of]
    assert np.abs(freq - expected).max() < 5 * np.sqrt(0.25 / trials)
    assert tournament_win_probability(n, k).sum() == pytest.approx(1.0)


def test_tournament_edge_cases():
    rng = np.random.default_rng(0)
    assert set(tournament_select(np.array([1.0, 5.0, 2.0]), 10, 50, rng).tolist()) == {1}  # K >= n
    assert tournament_select(np.array([np.nan, -1e9]), 2, 5, rng).tolist() == [1] * 5  # NaN never wins


# ----------------------------------------------------------------------------------------------------
# Genome <-> phenotype, serialization


def test_compile_matches_the_genome():
    spec = small_spec()
    h = InnovationHistory.initial(spec)
    rng = np.random.default_rng(4)
    g = init_genome(spec, rng, init="uniform", history=h)
    assert g.node_keys == ("bias", "tau") and g.conn_keys == ("weight", "A", "B", "C", "D")
    # the hidden ensemble's tau (0.5 s) is the initial gene value, the motor neuron's is drawn
    assert g.node_x[0, 1] == pytest.approx(spec.normalize("tau", 0.5))
    _only_enabled(g, 6)  # split 2 -> 3
    g.conn_enabled[:] = True
    g.conn_enabled[g.conn_innov == 6] = True
    nid = mutate_add_node(g, spec, h, rng)  # splits one of the five, appends neuron `nid`
    mutate_add_connection(g, spec, h, rng)
    net = compile_genome(g, spec)
    net.validate()
    I, H = 2, 3
    assert net.n_inputs == I and net.n_neurons == H
    assert net.activation.tolist() == [0, 1, 0]  # hidden sigmoid, motor tanh, added sigmoid (appended)
    index = {2: 0, 3: 1, nid: 2}
    expect_mask = np.zeros((H, I + H), dtype=bool)
    for k in range(g.n_connections):
        row = index[int(g.conn_post[k])]
        pre = int(g.conn_pre[k])
        col = pre if pre < I else I + index[pre]
        if g.conn_enabled[k]:
            expect_mask[row, col] = True
            assert net.W[row, col] == pytest.approx(8.0 * g.conn_x[k, 0] - 4.0)
            for j, name in enumerate("ABCD"):
                assert getattr(net, name)[row, col] == pytest.approx(4.0 * g.conn_x[k, 1 + j] - 2.0)
        else:
            assert not net.mask[row, col] and net.W[row, col] == 0.0
    np.testing.assert_array_equal(net.mask, expect_mask)
    np.testing.assert_array_equal(net.plastic, expect_mask)  # all trainable
    np.testing.assert_allclose(net.bias, 6.0 * g.node_x[:, 0] - 3.0)
    np.testing.assert_allclose(net.tau, 2.0 * 10.0 ** (2.1 * g.node_x[:, 1] - 0.9))
    assert net.tau[0] == pytest.approx(0.5)
    np.testing.assert_array_equal(net.gain, [1.0, 1.0, 1.0])  # not evolved: default
    # the dict form compiles to the same arrays
    net2 = compile_genome(json.loads(json.dumps(g.to_dict())), spec)
    for name in ("W", "mask", "tau", "gain", "bias", "activation", "A", "B", "C", "D", "plastic"):
        np.testing.assert_array_equal(getattr(net, name), getattr(net2, name))


def test_non_trainable_synapses_are_not_plastic():
    spec = small_spec(trainable=False)
    net = compile_genome(init_genome(spec, np.random.default_rng(0), init="uniform"), spec)
    assert not net.plastic.any() and not net.A.any() and not net.D.any()
    spec_w = small_spec(bounds=(("weight", -4.0, 4.0),))
    net = compile_genome(init_genome(spec_w, np.random.default_rng(0)), spec_w)
    assert not net.A.any() and net.tau[0] == 0.5 and net.tau[1] == 1.0 and net.bias.tolist() == [0.0, 0.0]


def test_genome_dict_round_trip_is_exact():
    spec = small_spec()
    h = InnovationHistory.initial(spec)
    rng = np.random.default_rng(9)
    g = init_genome(spec, rng, init="uniform", history=h)
    mutate_add_node(g, spec, h, rng)
    d = g.to_dict()
    back = Genome.from_dict(json.loads(json.dumps(d, allow_nan=False)))
    assert back.to_dict() == d
    for name in Genome._NODE_ARRAYS + Genome._CONN_ARRAYS:
        np.testing.assert_array_equal(getattr(back, name), getattr(g, name))
    bad = json.loads(json.dumps(d))
    bad["connections"]["params"]["weight"][0] = 1.5
    with pytest.raises(ValueError, match=r"\[0, 1\]"):
        Genome.from_dict(bad)


def test_thesis_initial_distributions():
    spec = small_spec()
    rng = np.random.default_rng(0)
    gs = [init_genome(spec, rng) for _ in range(400)]
    w = spec.denormalize("weight", np.concatenate([g.conn_x[:, 0] for g in gs]))
    abcd = spec.denormalize("hebbian", np.concatenate([g.conn_x[:, 1:].ravel() for g in gs]))
    bias = spec.denormalize("bias", np.array([g.node_x[:, 0] for g in gs]).ravel())
    tau_motor = spec.denormalize("tau", np.array([g.node_x[1, 1] for g in gs]))
    assert abs(w.mean()) < 0.01 and abs(w.std() - 0.1) < 0.01
    assert abs(abcd.std() - 0.1) < 0.01 and abs(bias.std() - 0.1) < 0.01
    # Rayleigh(0.7) clipped below at 2 * 10**-0.9 = 0.25 s: median 0.7 sqrt(2 ln 2) = 0.824
    assert abs(np.median(tau_motor) - 0.824) < 0.06 and tau_motor.min() >= 0.25 - 1e-12
