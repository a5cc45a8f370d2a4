"""Activations, feed-forward and recurrent evaluation on plain arrays (neuro.networks), kernels vs twins."""

from __future__ import annotations

import math

import numpy as np
import pytest

from neuro import _kernels
from neuro._net_kernels import ff_activate, ff_activate_ref
from neuro.network import ACTIVATIONS, NetworkParams
from neuro.networks import FeedForwardNetwork, RecurrentNetwork, topological_order

Z = np.array([-2.5, -1.0, -0.3, 0.0, 0.4, 1.0, 3.0])
EXPECTED = {
    "sigmoid": [1 / (1 + math.exp(-z)) for z in Z],
    "tanh": [math.tanh(z) for z in Z],
    "identity": list(Z),
    "relu": [0, 0, 0, 0, 0.4, 1.0, 3.0],
    "sin": [math.sin(z) for z in Z],
    "gauss": [math.exp(-z * z) for z in Z],
    "abs": [2.5, 1.0, 0.3, 0.0, 0.4, 1.0, 3.0],
    "clamped": [-1.0, -1.0, -0.3, 0.0, 0.4, 1.0, 1.0],
}


@pytest.mark.parametrize("name", sorted(ACTIVATIONS))
def test_activation_kernel_and_twin_match_hand_values(name):
    code = float(ACTIVATIONS[name])
    got = [_kernels.activate(code, float(z)) for z in Z]
    np.testing.assert_allclose(got, EXPECTED[name], rtol=1e-15, atol=0)
    np.testing.assert_allclose(_kernels.activate_ref(np.full(Z.shape, code), Z), EXPECTED[name], rtol=1e-15)


def _net(W, I, act=None, gain=None, bias=None):
    H = W.shape[0]
    mask = W != 0
    z = np.zeros_like(W)
    return NetworkParams(W=W, mask=mask, tau=np.ones(H), gain=np.ones(H) if gain is None else gain,
                         bias=np.zeros(H) if bias is None else bias,
                         activation=np.zeros(H, np.int8) if act is None else np.asarray(act, np.int8),
                         A=z, B=z, C=z, D=z, plastic=np.zeros_like(mask), n_inputs=I)


def _xor_net():
    """A hand-made XOR: neuron 0 (output) = relu-free sigmoid of h1 - h2 style units.
    Inputs x1, x2, bias(1); neuron 1 = OR (sigmoid(10 x1 + 10 x2 - 5)), neuron 2 = AND
    (sigmoid(10 x1 + 10 x2 - 15)); output = sigmoid(10 h1 - 20 h2 - 5)."""
    W = np.zeros((3, 6))
    W[1, :3] = [10.0, 10.0, -5.0]
    W[2, :3] = [10.0, 10.0, -15.0]
    W[0, 2], W[0, 4], W[0, 5] = -5.0, 10.0, -20.0
    return _net(W, 3)


def test_feed_forward_hand_made_xor_and_twin():
    net = _xor_net()
    assert topological_order(net).tolist() == [1, 2, 0]
    X = np.array([[0, 0], [0, 1], [1, 0], [1, 1]], float)
    sig = lambda z: 1 / (1 + np.exp(-z))  # noqa: E731
    h1 = sig(10 * X.sum(1) - 5)
    h2 = sig(10 * X.sum(1) - 15)
    expected = sig(10 * h1 - 20 * h2 - 5)
    y = FeedForwardNetwork(net, [0], bias_input=True).activate(X)
    np.testing.assert_allclose(y[:, 0], expected, rtol=1e-14)
    assert np.array_equal(y[:, 0] > 0.5, [False, True, True, False])
    y_ref = FeedForwardNetwork(net, [0], bias_input=True, use_numba=False).activate(X)
    np.testing.assert_allclose(y, y_ref, rtol=1e-14)
    np.testing.assert_allclose(FeedForwardNetwork(net, [0], True).activate(X[1]), expected[1:2])


def test_ff_kernel_twin_random_dag_all_activations():
    rng = np.random.default_rng(0)
    H, I = 8, 3
    W = rng.normal(size=(H, I + H)) * (rng.random((H, I + H)) < 0.6)
    perm = rng.permutation(H)
    for a in range(H):  # keep only edges pre -> post with pre earlier in perm: acyclic
        for b in range(H):
            if np.flatnonzero(perm == b)[0] >= np.flatnonzero(perm == a)[0]:
                W[a, I + b] = 0.0
    act = rng.integers(0, 8, H).astype(np.float64)
    gain, bias = rng.uniform(0.5, 2, H), rng.normal(size=H)
    order = topological_order(_net(W, I))
    X = rng.normal(size=(5, I))
    out, out_ref = np.empty((5, H)), np.empty((5, H))
    ff_activate(X, W, gain, bias, act, order, out)
    ff_activate_ref(X, W, gain, bias, act, order, out_ref)
    np.testing.assert_allclose(out, out_ref, rtol=1e-12, atol=1e-14)


def test_cycle_is_detected():
    W = np.zeros((2, 3))
    W[0, 0], W[1, 1 + 0], W[0, 1 + 1] = 1.0, 1.0, 1.0  # 0 -> 1 -> 0
    assert topological_order(_net(W, 1)) is None
    with pytest.raises(ValueError, match="recurrent"):
        FeedForwardNetwork(_net(W, 1))


def test_recurrent_discrete_step_by_hand_and_twin():
    """u(t) = F(g (W_I x(t) + W_N u(t-1) + b)), u(0) = F(g b)."""
    W = np.array([[0.5, 0.0, -1.0],     # neuron 0: 0.5 x - 1.0 u1
                  [0.0, 2.0, 0.3]])     # neuron 1: 2 u0 + 0.3 u1 (self loop)
    net = _net(W, 1, act=[1, 0], gain=np.array([1.0, 1.5]), bias=np.array([0.1, -0.2]))
    xs = np.array([[1.0], [-0.5], [2.0]])
    u = np.array([math.tanh(0.1), 1 / (1 + math.exp(0.3))])
    rnn, rnn_ref = RecurrentNetwork(net), RecurrentNetwork(net, use_numba=False)
    for x in xs:
        u = np.array([math.tanh(1.0 * (0.5 * x[0] - 1.0 * u[1] + 0.1)),
                      1 / (1 + math.exp(-1.5 * (2.0 * u[0] + 0.3 * u[1] - 0.2)))])
        np.testing.assert_allclose(rnn.step(x), u, rtol=1e-14)
        np.testing.assert_allclose(rnn_ref.step(x), u, rtol=1e-14)
    rnn.reset(3)
    y = rnn.step(np.ones((3, 1)))
    assert y.shape == (3, 2) and np.all(y == y[0])


def test_recurrent_ctrnn_mode_integrates_with_tau():
    """discrete=False: one Euler step v = dt/tau * I from v = 0, u = F(g (v + b))."""
    W = np.array([[2.0, 0.0]])
    net = NetworkParams(W=W, mask=W != 0, tau=np.array([0.5]), gain=np.ones(1), bias=np.zeros(1),
                        activation=np.array([2], np.int8), A=np.zeros_like(W), B=np.zeros_like(W),
                        C=np.zeros_like(W), D=np.zeros_like(W), plastic=np.zeros(W.shape, bool), n_inputs=1)
    rnn = RecurrentNetwork(net, dt=0.1, discrete=False)
    assert rnn.step(np.array([1.0]))[0] == pytest.approx(0.1 / 0.5 * 2.0)


def test_ff_compile_kernel_matches_its_twin_on_neat_genomes():
    from neuro._net_kernels import ff_compile, ff_compile_ref
    from neuro.neat import NEAT

    neat = NEAT.for_network(3, 2, p_node_mut=0.5, p_conn_mut=0.5, recurrent=True)
    rng = np.random.default_rng(5)
    for _ in range(6):
        gs = neat.ask(rng)
        neat.tell(rng.random(len(gs)))
    n_cyclic = 0
    for g in neat.population:
        H, I = g.n_nodes, neat.spec.n_inputs
        W1, W2 = np.zeros((H, I + H)), np.zeros((H, I + H))
        o1, o2 = np.empty(H, np.int64), np.empty(H, np.int64)
        args = (g.node_id, g.conn_pre, g.conn_post, g.conn_enabled, g.conn_x[:, 0], -8.0, 8.0, I)
        ok1, ok2 = ff_compile(*args, W1, o1), ff_compile_ref(*args, W2, o2)
        assert ok1 == ok2
        np.testing.assert_array_equal(W1, W2)
        if ok1:
            np.testing.assert_array_equal(o1, o2)
        n_cyclic += not ok1
    assert 0 < n_cyclic < len(neat.population)  # both outcomes were exercised


def test_ctrnn_kernel_and_twin_agree_for_every_activation():
    """RecurrentNetwork runs neuro._kernels.ctrnn_step; its numpy twin gives the same for all 8 codes."""
    rng = np.random.default_rng(9)
    H, I = 8, 2
    W = rng.normal(size=(H, I + H))
    net = _net(W, I, act=np.arange(8), gain=rng.uniform(0.5, 2, H), bias=rng.normal(size=H))
    a, b = RecurrentNetwork(net), RecurrentNetwork(net, use_numba=False)
    a.reset(3)
    b.reset(3)
    for _ in range(5):
        x = rng.normal(size=(3, I))
        np.testing.assert_allclose(a.step(x), b.step(x), rtol=1e-12, atol=1e-14)
