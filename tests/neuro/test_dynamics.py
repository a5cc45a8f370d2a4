"""Known answers of the CTRNN (Eq. 2.1-2.9) and the ABCD Hebbian rule (Eq. 2.13-2.14)."""

from __future__ import annotations

import numpy as np
import pytest

from neuro.controller import CTRNNController

from .helpers import network, tiny_topology


def sigmoid(z):
    return 1.0 / (1.0 + np.exp(-z))


@pytest.mark.parametrize("tau, dt", [(1.0, 0.1), (0.5, 0.1), (3.0, 0.01)])
def test_single_neuron_relaxes_with_time_constant_tau(tau, dt):
    """tau dv/dt = -v + w phi; the Euler solution is v_k = v* (1 - (1 - dt/tau)^k), v* = w phi (Eq. 2.9)."""
    w, phi = 2.0, 0.75
    topo = tiny_topology(1, 1, dt=dt, learn=False)
    ctrl = CTRNNController([network([[w, 0.0]], 1, tau=tau)], topo, rows_per_genome=1)
    k = np.arange(1, int(5 * tau / dt) + 1)
    v = np.empty(k.size)
    for n in range(k.size):
        ctrl.step(np.array([[phi]]))
        v[n] = ctrl.potentials[0, 0]
    v_star = w * phi
    np.testing.assert_allclose(v, v_star * (1 - (1 - dt / tau) ** k), rtol=0, atol=1e-12)
    # the continuous solution v* (1 - exp(-t / tau)) to first order in dt: after one tau, 63 % of the way
    i_tau = int(round(tau / dt)) - 1
    assert abs(v[i_tau] / v_star - (1 - np.exp(-1))) < dt / tau
    # u = F(g (v + b)) (Eq. 2.8)
    np.testing.assert_allclose(ctrl.activities[0, 0], sigmoid(v[-1]), atol=1e-15)


def test_bias_conventions():
    """Thesis F(g (v + b)) (Eq. 2.2) vs original F(g v + b), and u(0) = F(g (0 + b))."""
    p = network([[1.0, 0.0]], 1, gain=2.0, bias=0.5, tau=1.0)
    for mode, z0 in (("thesis", 2.0 * 0.5), ("original", 0.5)):
        topo = tiny_topology(1, 1, dt=0.5, bias_mode=mode, learn=False)
        ctrl = CTRNNController([p], topo, rows_per_genome=1)
        np.testing.assert_allclose(ctrl.activities[0, 0], sigmoid(z0), atol=1e-15)
        ctrl.step(np.array([[1.0]]))
        v = 0.5 * 1.0
        z = 2.0 * (v + 0.5) if mode == "thesis" else 2.0 * v + 0.5
        np.testing.assert_allclose(ctrl.activities[0, 0], sigmoid(z), atol=1e-15)


def test_recurrent_current_uses_previous_activities():
    """I(t) = W_N u(t-1) + W_I phi(t) (thesis 3.1.3): a neuron fed by another sees it one step late."""
    W = [[2.0, 0.0, 0.0], [0.0, 3.0, 0.0]]           # n0 <- input (2), n1 <- n0 (3); tanh, u(0) = 0
    ctrl = CTRNNController([network(W, 1, tau=1.0, act=1)], tiny_topology(1, 2, dt=1.0, learn=False),
                           rows_per_genome=1)
    u1 = ctrl.step(np.array([[1.0]])).copy()          # dt = tau: v = I exactly
    np.testing.assert_allclose(u1[0], [np.tanh(2.0), 0.0], atol=1e-15)
    u2 = ctrl.step(np.array([[1.0]])).copy()
    np.testing.assert_allclose(u2[0], [np.tanh(2.0), np.tanh(3.0 * np.tanh(2.0))], atol=1e-15)


def test_beer_two_neuron_limit_cycle():
    """Beer (1995) two-neuron oscillator: w11 = w22 = 4.5, w12 = -1, w21 = 1 (w_ji from j to i), biases
    -2.75, -1.75, tau = 1, gain 1, F(v + b). A stable limit cycle: periods constant across cycles."""
    W = [[0.0, 4.5, 1.0], [0.0, -1.0, 4.5]]           # row = post: W[0, 1+1] = w21 = 1, W[1, 1+0] = w12 = -1
    dt = 0.01
    p = network(W, 1, tau=1.0, gain=1.0, bias=[-2.75, -1.75])
    ctrl = CTRNNController([p], tiny_topology(1, 2, dt=dt, learn=False), rows_per_genome=1)
    zero = np.zeros((1, 1))
    u = np.array([ctrl.step(zero)[0, 0] for _ in range(int(250 / dt))])
    late = u[int(50 / dt):]
    assert late.max() - late.min() > 0.5              # it oscillates, not a fixed point
    up = np.nonzero((late[:-1] < 0.5) & (late[1:] >= 0.5))[0]
    # linear interpolation of the upward crossings of u = 0.5
    t_cross = (up + (0.5 - late[up]) / (late[up + 1] - late[up])) * dt
    periods = np.diff(t_cross)
    assert len(periods) >= 5
    assert 20.0 < periods.mean() < 40.0               # a slow relaxation cycle, ~29 s with these values
    assert periods.std() < 1e-4 * periods.mean()


def test_hebbian_update_equals_eq_2_14_by_hand():
    """3 neurons (2 sigmoid, 1 tanh), 1 input: one step, then W += eta (A x y + B x + C y + D), B on the
    presynaptic x_j and C on the postsynaptic y_i (Eq. 2.13), on plastic synapses only (Eq. 2.14)."""
    I, eta = 1, 0.1
    W = np.array([[0.5, 0.0, 0.3, -0.2],
                  [1.0, 0.7, 0.0, 0.0],
                  [0.0, 0.4, -0.6, 0.0]])
    plastic = (W != 0)
    plastic[1, 0] = False                            # one fixed synapse
    A = np.where(W != 0, 0.5, 0.0)
    B = np.where(W != 0, -0.25, 0.0)
    C = np.where(W != 0, 1.5, 0.0)
    D = np.where(W != 0, 0.1, 0.0)
    A[0, 2], B[2, 1] = -1.0, 2.0
    tau = np.array([1.0, 2.0, 0.5])
    gain = np.array([1.0, 0.5, 2.0])
    bias = np.array([0.1, -0.2, 0.3])
    p = network(W, I, tau=tau, gain=gain, bias=bias, act=[0, 0, 1], A=A, B=B, C=C, D=D, plastic=plastic)
    dt = 0.1
    ctrl = CTRNNController([p], tiny_topology(I, 3, dt=dt, eta=eta), rows_per_genome=1)
    phi = np.array([0.8])
    F = [sigmoid, sigmoid, np.tanh]
    u0 = np.array([F[i](gain[i] * bias[i]) for i in range(3)])
    current = W[:, :I] @ phi + W[:, I:] @ u0
    v1 = dt / tau * current
    u1 = np.array([F[i](gain[i] * (v1[i] + bias[i])) for i in range(3)])
    x = np.concatenate([phi, u1])                    # presynaptic, columns
    y = u1                                           # postsynaptic, rows
    dW = eta * (A * np.outer(y, x) + B * np.outer(np.ones(3), x) + C * np.outer(y, np.ones(4)) + D)
    expected = np.where(plastic, W + dW, W)
    ctrl.step(phi[None, :])
    np.testing.assert_allclose(ctrl.activities[0], u1, atol=1e-15)
    np.testing.assert_allclose(ctrl.weights(0), expected, atol=1e-15)
    assert ctrl.weights(0)[1, 0] == 1.0              # the fixed synapse did not move
    assert np.all(ctrl.weights(0)[W == 0] == 0)      # no synapse appears


def test_hebbian_original_timing_and_clip():
    """Original timing: no update at steps 1-2; at step k >= 3 the rule uses step k-1's activities."""
    I = 1
    W = np.array([[1.0, 0.5]])                       # neuron 0 <- input, neuron 0 <- itself
    p = network(W, I, tau=1.0, A=1.0, B=0.5, C=-0.5, D=0.2)
    dt, eta = 0.2, 0.05
    topo = tiny_topology(I, 1, dt=dt, eta=eta, timing="original")
    ctrl = CTRNNController([p], topo, rows_per_genome=1)
    phis = [0.3, 0.9, 0.1, 0.6]
    us, ws = [], []
    for phi in phis:
        ctrl.step(np.array([[phi]]))
        us.append(ctrl.activities[0, 0])
        ws.append(ctrl.weights(0).copy())
    np.testing.assert_array_equal(ws[0], W)
    np.testing.assert_array_equal(ws[1], W)
    x2 = np.array([phis[1], us[1]])
    y2 = us[1]
    w3 = W + eta * (1.0 * y2 * x2 + 0.5 * x2 - 0.5 * y2 + 0.2)
    np.testing.assert_allclose(ws[2], w3, atol=1e-15)
    x3 = np.array([phis[2], us[2]])
    np.testing.assert_allclose(ws[3], w3 + eta * (us[2] * x3 + 0.5 * x3 - 0.5 * us[2] + 0.2), atol=1e-15)
    # thesis timing updates already at step 1, with step 1's activities
    ctrl = CTRNNController([p], tiny_topology(I, 1, dt=dt, eta=eta, timing="thesis"), rows_per_genome=1)
    ctrl.step(np.array([[phis[0]]]))
    u1 = ctrl.activities[0, 0]
    x1 = np.array([phis[0], u1])
    np.testing.assert_allclose(ctrl.weights(0), W + eta * (u1 * x1 + 0.5 * x1 - 0.5 * u1 + 0.2), atol=1e-15)
    # weights are clipped to +-weight_bound after each update
    topo = tiny_topology(I, 1, eta=1.0, bound=2.0)
    ctrl = CTRNNController([network(W, I, D=50.0)], topo, rows_per_genome=1)
    ctrl.step(np.array([[0.5]]))
    np.testing.assert_array_equal(ctrl.weights(0), [[2.0, 2.0]])


def test_reset_discards_learned_weights_and_state():
    p = network([[1.0, 0.5]], 1, D=1.0)
    ctrl = CTRNNController([p], tiny_topology(1, 1, eta=0.1), rows_per_genome=3)
    u0 = ctrl.activities.copy()
    for _ in range(10):
        ctrl.step(np.full((3, 1), 0.5))
    assert np.all(ctrl.weights(2) > p.W)
    ctrl.reset()
    np.testing.assert_array_equal(ctrl.weights(2), p.W)
    np.testing.assert_array_equal(ctrl.activities, u0)
    assert np.all(ctrl.potentials == 0) and ctrl.steps == 0
