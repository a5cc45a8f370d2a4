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


@nb.njit(cache=True)
def ff_compile(node_id, pre, post, enabled, wnorm, lo, hi, n_in, W, order):
    """Dense weights and a topological order of a NEAT genome's enabled connection genes.

    Args:
        node_id: ``(H,)`` int64 sorted neuron ids (node ``k`` is row ``k`` and column ``n_in + k``).
        pre, post: ``(m,)`` int64 node ids of each connection (an input id ``< n_in`` is its column).
        enabled: ``(m,)`` bool. wnorm: ``(m,)`` normalized weights; ``w = lo + (hi - lo) wnorm``.
        n_in: number of inputs.
        W: ``(H, n_in + H)`` float64 zeros, filled in place.
        order: ``(H,)`` int64 out: neurons with every presynaptic neuron first, lowest index first among
            the ready ones (Kahn's algorithm).

    Returns:
        ``True``, or ``False`` if the neuron-to-neuron synapses contain a cycle (``order`` is then junk).
    """
    H = node_id.shape[0]
    m = pre.shape[0]
    indeg = np.zeros(H, dtype=np.int64)
    src = np.empty(m, dtype=np.int64)
    dst = np.empty(m, dtype=np.int64)
    ne = 0
    for k in range(m):
        if not enabled[k]:
            continue
        r = np.searchsorted(node_id, post[k])
        p = pre[k]
        c = p if p < n_in else n_in + np.searchsorted(node_id, p)
        W[r, c] = lo + (hi - lo) * wnorm[k]
        if p >= n_in:
            src[ne] = c - n_in
            dst[ne] = r
            indeg[r] += 1
            ne += 1
    done = np.zeros(H, dtype=np.bool_)
    for step in range(H):
        pick = -1
        for i in range(H):
            if not done[i] and indeg[i] == 0:
                pick = i
                break
        if pick < 0:
            return False
        order[step] = pick
        done[pick] = True
        for e in range(ne):
            if src[e] == pick:
                indeg[dst[e]] -= 1
    return True


def ff_compile_ref(node_id, pre, post, enabled, wnorm, lo, hi, n_in, W, order):
    """Numpy twin of :func:`ff_compile` (same arguments and results)."""
    import heapq

    H = node_id.shape[0]
    en = np.asarray(enabled, dtype=bool)
    rows = node_id.searchsorted(post[en])
    p = pre[en]
    inner = p >= n_in
    cols = p.copy()
    cols[inner] = n_in + node_id.searchsorted(p[inner])
    W[rows, cols] = lo + (hi - lo) * wnorm[en]
    a, b = (cols[inner] - n_in).tolist(), rows[inner].tolist()
    indeg = np.bincount(np.array(b, dtype=np.int64), minlength=H).tolist()
    succ: list[list[int]] = [[] for _ in range(H)]
    for x, y in zip(a, b, strict=True):
        succ[x].append(y)
    ready = [i for i in range(H) if indeg[i] == 0]
    heapq.heapify(ready)
    k = 0
    while ready:
        i = heapq.heappop(ready)
        order[k] = i
        k += 1
        for y in succ[i]:
            indeg[y] -= 1
            if indeg[y] == 0:
                heapq.heappush(ready, y)
    return k == H
