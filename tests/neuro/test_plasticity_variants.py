"""The opt-in Hebbian variants (docs/neuro.md section 3): learning off, weight decay, soft bound.

Hand-computed single updates and closed forms of repeated updates, the numba kernel and its numpy twin
on random networks, and the defaults giving the thesis rule exactly.
"""

from __future__ import annotations

import numpy as np
import pytest

from neuro.controller import CTRNNController
from neuro.topology import Topology, TopologyError

from .helpers import network, random_network, tiny_topology
from .test_kernels import _run_pair


def sigmoid(z):
    return 1.0 / (1.0 + np.exp(-z))


def _one_step_expected(W, plastic, A, B, C, D, phi, eta, bound, mode, decay):
    """Step 1 (thesis timing) of the network of :func:`_net`, by hand: Eq. 2.8-2.9 then the rule."""
    u0 = sigmoid(0.0 * np.ones(2))                       # bias 0, gain 1: u(0) = 0.5
    cur = W[:, :1] @ phi + W[:, 1:] @ u0
    u1 = sigmoid(0.1 / 1.0 * cur)                        # dt 0.1, tau 1
    x = np.concatenate([phi, u1])
    y = u1
    dw = eta * (A * np.outer(y, x) + B * x[None, :] + C * y[:, None] + D)
    if mode == "bounded":
        dw = np.where(dw > 0, dw * (1 - W / bound), dw * (1 + W / bound))
    wn = np.clip(W + dw - decay * W, -bound, bound)
    return np.where(plastic, wn, W), u1


def _net():
    W = np.array([[0.8, 1.5, -2.0],
                  [-1.0, 0.0, 2.5]])
    plastic = W != 0
    plastic[1, 0] = False                                # one fixed synapse
    A = np.array([[0.5, -1.0, 2.0], [0.0, 0.0, 1.0]])
    B = np.array([[1.0, 0.5, -0.5], [0.0, 0.0, -2.0]])
    C = np.array([[-0.5, 1.0, 0.25], [0.0, 0.0, 0.5]])
    D = np.array([[0.2, -2.0, 1.0], [0.0, 0.0, -1.5]])
    return W, plastic, A, B, C, D


@pytest.mark.parametrize("mode,decay", [("clip", 0.0), ("clip", 0.05), ("bounded", 0.0), ("bounded", 0.05)])
@pytest.mark.parametrize("use_numba", [True, False])
def test_one_update_by_hand(mode, decay, use_numba):
    """``w <- clip(w + dw (1 - sign(dw) w / b) - lambda w)``, on plastic synapses only; dw of both signs."""
    W, plastic, A, B, C, D = _net()
    eta, bound = 0.5, 3.0
    p = network(W, 1, A=A, B=B, C=C, D=D, plastic=plastic)
    topo = tiny_topology(1, 2, eta=eta, bound=bound, mode=mode, decay=decay)
    ctrl = CTRNNController([p], topo, rows_per_genome=2, use_numba=use_numba)
    phi = np.array([0.7])
    expected, u1 = _one_step_expected(W, plastic, A, B, C, D, phi, eta, bound, mode, decay)
    ctrl.step(np.tile(phi, (2, 1)))
    np.testing.assert_allclose(ctrl.activities[0], u1, atol=1e-15)
    for row in range(2):
        np.testing.assert_allclose(ctrl.weights(row), expected, rtol=0, atol=1e-15)
    assert ctrl.weights(0)[1, 0] == -1.0                 # the fixed synapse neither learns nor decays
    assert ctrl.weights(0)[1, 1] == 0.0                  # no synapse appears


def _constant_drive(mode, decay, eta, d, w0, bound, steps, use_numba):
    """One plastic synapse with A = B = C = 0, D = d: dw = eta d at every step; its weight per step."""
    p = network([[w0, 0.0]], 1, D=d)              # input -> neuron only
    ctrl = CTRNNController([p], tiny_topology(1, 1, eta=eta, bound=bound, mode=mode, decay=decay),
                           rows_per_genome=1, use_numba=use_numba)
    out = []
    for _ in range(steps):
        ctrl.step(np.array([[0.3]]))
        out.append(ctrl.weights(0)[0, 0])
    return np.array(out)


@pytest.mark.parametrize("use_numba", [True, False])
def test_soft_bound_approaches_the_bound_geometrically(use_numba):
    """Bounded mode, constant dw = c > 0: ``b - w_n = (b - w_0) (1 - c / b)^n`` (never reaches b);
    c < 0: ``w_n + b = (w_0 + b) (1 + c / b)^n``. The hard clip reaches the bound in finite steps."""
    n = np.arange(1, 201)
    eta, b, w0 = 0.1, 2.0, 0.5
    w = _constant_drive("bounded", 0.0, eta, 3.0, w0, b, 200, use_numba)
    np.testing.assert_allclose(w, b - (b - w0) * (1 - 0.3 / b) ** n, rtol=0, atol=1e-12)
    assert np.all(w < b)
    w = _constant_drive("bounded", 0.0, eta, -3.0, w0, b, 200, use_numba)
    np.testing.assert_allclose(w, -b + (w0 + b) * (1 - 0.3 / b) ** n, rtol=0, atol=1e-12)
    w = _constant_drive("clip", 0.0, eta, 3.0, w0, b, 200, use_numba)
    np.testing.assert_allclose(w[:4], [0.8, 1.1, 1.4, 1.7], atol=1e-12)
    assert np.all(w[5:] == b)                            # 0.5 + 6 * 0.3 > 2: clipped from step 5 on


@pytest.mark.parametrize("use_numba", [True, False])
def test_decay_relaxes_to_eta_d_over_lambda(use_numba):
    """Clip mode with decay lambda, constant dw = c: ``w_n = w* + (w_0 - w*) (1 - lambda)^n``,
    ``w* = c / lambda``; with c = 0 the weight decays to 0 with time constant 1/lambda steps."""
    n = np.arange(1, 301)
    eta, lam, w0 = 0.01, 0.02, -1.0
    w = _constant_drive("clip", lam, eta, 2.0, w0, 6.0, 300, use_numba)
    ws = eta * 2.0 / lam
    np.testing.assert_allclose(w, ws + (w0 - ws) * (1 - lam) ** n, rtol=0, atol=1e-12)
    w = _constant_drive("clip", lam, eta, 0.0, 3.0, 6.0, 300, use_numba)
    np.testing.assert_allclose(w, 3.0 * (1 - lam) ** n, rtol=0, atol=1e-12)


def test_defaults_are_the_thesis_rule_bit_for_bit():
    """mode clip, decay 0 (the defaults): exactly ``clip(w + eta (A x y + B x + C y + D))``, and an
    explicit ``mode: clip, decay: 0`` config is the same topology as one without the keys."""
    W, plastic, A, B, C, D = _net()
    p = network(W, 1, A=A, B=B, C=C, D=D, plastic=plastic)
    phi = np.array([0.7])
    expected, _ = _one_step_expected(W, plastic, A, B, C, D, phi, 0.5, 3.0, "clip", 0.0)
    for use_numba in (True, False):
        ctrl = CTRNNController([p], tiny_topology(1, 2, eta=0.5, bound=3.0), rows_per_genome=1,
                               use_numba=use_numba)
        ctrl.step(phi[None, :])
        np.testing.assert_array_equal(ctrl.weights(0), expected)
    cfg = {"stimuli": {"S": {"n": 1, "sensor": "s"}}, "ensembles": {"N": {"n": 1}},
           "outputs": {"o": {"ensemble": "N", "actuator": "a"}},
           "synapses": {"S-N": {"pre": "S", "post": "N"}}, "learning_rule": {"rule": "generalized_hebbian"}}
    t0 = Topology.from_config(cfg)
    cfg["learning_rule"] = {"rule": "generalized_hebbian", "mode": "clip", "decay": 0}
    assert Topology.from_config(cfg) == t0
    assert t0.learning_rule.mode_code == 1


@pytest.mark.parametrize("rule", [{"rule": "none"}, {"rule": "generalized_hebbian", "eta": 0}])
def test_learning_off(rule):
    """``learning_rule.rule: none`` (one ``--set``) or ``eta: 0``: weights never move."""
    cfg = {"stimuli": {"S": {"n": 1, "sensor": "s"}}, "ensembles": {"N": {"n": 2}},
           "outputs": {"o": {"ensemble": "N", "actuator": "a"}},
           "synapses": {"S-N": {"pre": "S", "post": "N"}, "N-N": {"pre": "N", "post": "N"}},
           "learning_rule": rule}
    topo = Topology.from_config(cfg)
    assert not topo.learning_rule.enabled and topo.learning_rule.mode_code == 0
    W, plastic, A, B, C, D = _net()
    ctrl = CTRNNController([network(W, 1, A=A, B=B, C=C, D=D, plastic=plastic)], topo, rows_per_genome=1)
    for _ in range(20):
        ctrl.step(np.array([[0.7]]))
    np.testing.assert_array_equal(ctrl.weights(0), W)


def test_bad_variant_keys_are_one_line_errors():
    base = {"stimuli": {"S": {"n": 1, "sensor": "s"}}, "ensembles": {"N": {"n": 1}},
            "outputs": {"o": {"ensemble": "N", "actuator": "a"}},
            "synapses": {"S-N": {"pre": "S", "post": "N"}}}
    with pytest.raises(TopologyError, match=r"^topology\.learning_rule\.mode: expected one of \['clip', "
                                            r"'bounded'\], got 'bound'"):
        Topology.from_config({**base, "learning_rule": {"rule": "generalized_hebbian", "mode": "bound"}})
    with pytest.raises(TopologyError, match=r"^topology\.learning_rule\.decay: expected a number <= 1"):
        Topology.from_config({**base, "learning_rule": {"rule": "generalized_hebbian", "decay": 2}})


@pytest.mark.parametrize("mode,decay", [("bounded", 0.0), ("clip", 0.01), ("bounded", 0.03)])
def test_variant_twins_small(mode, decay):
    """numba kernel == numpy twin (1e-12) on random padded genomes with fixed synapses, both timings."""
    rng = np.random.default_rng(11)
    for I, H in ((1, 1), (3, 2), (4, 5)):
        for timing in ("thesis", "original"):
            topo = tiny_topology(I, H, eta=0.05, bound=4.0, timing=timing, mode=mode, decay=decay)
            params = [random_network(rng, I, H + extra) for extra in (0, 2, 0, 5)]
            _run_pair(params, topo, 3, 12, rng)


def test_variants_reach_the_episodes():
    """Through a whole episode (whatever path the episode uses to step the network), decay and the soft
    bound change the scores, and the explicit defaults do not."""
    from swarm2d.config import load_experiment
    from swarm2d.episode import EpisodeFitness
    from swarm2d.evolution import make_experiment_strategy
    short = ["algorithm.evaluation_steps=200", "world.objects.task_scheduler.params.total_timesteps=200"]
    exp = load_experiment("quick_communication", short)
    genome = make_experiment_strategy(exp).ask(np.random.default_rng(1))[0]
    seeds = [(7, 0, 1, 0), (7, 0, 1, 1)]

    def scores(*sets):
        exp = load_experiment("quick_communication", short + list(sets))
        return EpisodeFitness(exp).scores(genome, seeds)

    base = scores()
    defaults = scores("topology.learning_rule.mode=clip", "topology.learning_rule.decay=0")
    np.testing.assert_array_equal(defaults, base)
    assert not np.array_equal(scores("topology.learning_rule.decay=0.2"), base)
    assert not np.array_equal(scores("topology.learning_rule.mode=bounded", "topology.learning_rule.eta=1"),
                              scores("topology.learning_rule.eta=1"))
    assert not np.array_equal(scores("topology.learning_rule.rule=none"), base)
