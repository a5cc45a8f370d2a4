"""Numba kernel of the feed-forward evaluation of a network, with its numpy twin ``*_ref``.

Private: numeric arguments only; the public face is :class:`neuro.networks.FeedForwardNetwork`.

Layout: ``W (H, I + H)`` dense weights ``[W_I | W_N]`` (zero where there is no synapse), ``gain, bias,
act (H,)`` float64 (activation codes of ``neuro.network.ACTIVATIONS``), ``order (H,)`` int64 a
topological order of the neurons (every presynaptic neuron before its postsynaptic one).
Neuron ``i`` computes ``u_i = F_i(g_i (sum_j W_ij x_j + b_i))`` over ``x = [phi, u]`` (Eq. 2.2 at its
fixed point, i.e. the CTRNN's steady state for an acyclic graph).
"""

from __future__ import annotations

import numba as nb
import numpy as np

from neuro._kernels import activate, activate_ref


@nb.njit(cache=True, error_model="numpy")
def ff_activate(X, W, gain, bias, act, order, out):
    """Feed-forward pass of every row of ``X (n, I)`` into ``out (n, H)`` (neuron activities)."""
    n, I = X.shape
    H = W.shape[0]
    x = np.empty(I + H)
    for r in range(n):
        for j in range(I):
            x[j] = X[r, j]
        for i in range(H):
            x[I + i] = 0.0
        for k in range(H):
            i = order[k]
            z = 0.0
            for c in range(I + H):
                z += W[i, c] * x[c]
            u = activate(act[i], gain[i] * (z + bias[i]))
            x[I + i] = u
        for i in range(H):
            out[r, i] = x[I + i]


def ff_activate_ref(X, W, gain, bias, act, order, out):
    """Numpy twin of :func:`ff_activate`, vectorized over rows."""
    n, I = X.shape
    H = W.shape[0]
    x = np.zeros((n, I + H))
    x[:, :I] = X
    for i in order:
        z = x @ W[i]
        x[:, I + i] = activate_ref(act[i], gain[i] * (z + bias[i]))
    out[...] = x[:, I:]
