"""Numba kernels of the batched CTRNN step with ABCD Hebbian learning, each with a numpy twin ``*_ref``.

Private: numeric arguments only, every output written into preallocated arrays, no allocation inside the
loops. The public face is :class:`neuro.controller.CTRNNController`, which builds these arrays.

Data layout (``R`` rows = robots, ``G`` genomes, ``Hm`` padded neurons, ``Lm`` padded entries,
``I`` inputs, ``C = I + Hm`` presynaptic columns of ``x = [phi, u]``). Each genome stores, **post-major**,
one entry per column of each neuron's *span*: the contiguous range of presynaptic columns from its first
to its last existing synapse. Inner loops are then contiguous (no scatter, no gather); columns inside a
span without a synapse are phantom entries (weight 0, A = B = C = D = 0, infinite clip) that stay 0.

* per genome (stacked, zero padded):
    ``net_i (G, Hm + 2) int64``: ``[n_neurons, rowptr_0 .. rowptr_Hm]``; the entries of neuron ``i``
    are ``rowptr_i <= s < rowptr_{i+1}`` (``rowptr`` stays at the last value for padded neurons);
    ``pre (G, Lm) int64``: presynaptic column of entry ``s`` (consecutive within a neuron);
    ``neu_f (G, Hm, 4) float64``: ``[dt / tau, gain, bias, activation code]`` per neuron;
    ``syn_f (G, 5, Lm) float64``: ``[A, B, C, D, clip]`` per entry, where ``clip`` is the weight bound
    for a plastic synapse and ``inf`` (with A = B = C = D = 0) for a fixed synapse or a phantom entry, so
    the update is branch-free and leaves those weights bit-for-bit unchanged.
* per row, one array ``state (R, Lm + 2 Hm + C) float64`` = ``[w | v | u | xprev]``: plastic weights,
  membrane potentials, activities (``u(t-1)`` on entry, ``u(t)`` on exit) and the previous step's
  ``[phi, u]`` (kept only by the ``original`` Hebbian timing). Padded entries stay 0.
* ``xbuf (C,)`` float64 scratch; ``eta`` the learning rate; ``decay`` the weight decay lambda per step
  (default 0, the thesis rule);
  ``opts (4,) int64 = [bias_mode, learn, timing, k]`` with ``k`` the 1-based index of this step and
  ``learn`` 0 (no learning), :data:`LEARN_CLIP` (the thesis rule, hard clip) or :data:`LEARN_BOUNDED`.

Per row, one step is (thesis section 3.1.3):

1. ``I(t) = W_N u(t-1) + W_I phi(t)`` over the existing synapses;
2. ``v(t) = v(t-1) + dt / tau * (-v(t-1) + I(t))`` (Eq. 2.9);
3. ``u(t) = F(g (v(t) + b))`` (Eq. 2.8, bias_mode 0) or ``F(g v(t) + b)`` (bias_mode 1), F the sigmoid
   (Eq. 2.3, code 0), tanh (Eq. 2.4, code 1) or another activation of ``neuro.network.ACTIVATIONS``
   (:func:`activate`);
4. if ``learn``: every synapse ``j -> i`` gets ``w += eta (A x_j y_i + B x_j + C y_i + D)`` then
   ``w = clip(w, -clip, clip)`` (Eq. 2.13 with B on the presynaptic and C on the postsynaptic activity).
   Timing 0 (thesis): at every step, ``x = [phi(t), u(t)]``, ``y = u(t)``. Timing 1 (original): only for
   ``k >= 3``, ``x = [phi(t-1), u(t-1)]``, ``y = u(t-1)`` (``xprev``); then ``xprev <- [phi(t), u(t)]``.

   Opt-in variants (docs/neuro.md, section 3; neither is in the thesis), on plastic synapses only, with
   ``dw = eta (A x y + B x + C y + D)`` and ``b`` the synapse's clip:

   * ``learn = LEARN_BOUNDED``, soft bound, sign-aware: ``dw <- dw (1 - sign(dw) w / b)``: an update
     towards a bound shrinks linearly to 0 at the bound, one away from it is not damped;
   * ``decay = lambda > 0``: ``w <- w + dw - lambda w`` (weights relax to 0 with a time constant of
     ``1 / lambda`` steps where the Hebbian term is 0);

   then the clip as above. With ``learn = LEARN_CLIP`` and ``decay = 0`` the update is the thesis's, bit
   for bit (the same loop as before the variants existed).
"""

from __future__ import annotations

import numba as nb
import numpy as np

LEARN_OFF = 0
"""``opts[1]``: no Hebbian update."""
LEARN_CLIP = 1
"""``opts[1]``: Eq. 2.13 then a hard clip to ``+-bound`` (the thesis's rule, the original's clip)."""
LEARN_BOUNDED = 2
"""``opts[1]``: Eq. 2.13 scaled by the distance to the bound the update points to, then the clip."""


@nb.njit(cache=True, inline="always")
def activate(code, z):
    """Activation ``code`` (float, ``neuro.network.ACTIVATIONS``) of the scalar input ``z``.

    0 sigmoid ``1 / (1 + e^-z)`` (Eq. 2.3), 1 tanh (Eq. 2.4), 2 identity, 3 relu ``max(z, 0)``, 4 ``sin z``,
    5 gauss ``exp(-z^2)``, 6 ``|z|``, 7 clamped ``min(max(z, -1), 1)``; an unknown code gives the sigmoid.
    """
    if code == 0.0:
        return 1.0 / (1.0 + np.exp(-z))
    if code == 1.0:
        return np.tanh(z)
    if code == 2.0:
        return z
    if code == 3.0:
        return z if z > 0.0 else 0.0
    if code == 4.0:
        return np.sin(z)
    if code == 5.0:
        return np.exp(-z * z)
    if code == 6.0:
        return abs(z)
    if code == 7.0:
        return min(max(z, -1.0), 1.0)
    return 1.0 / (1.0 + np.exp(-z))


def activate_ref(code, z):
    """Numpy twin of :func:`activate`, elementwise over broadcast arrays ``code`` and ``z``."""
    code = np.asarray(code, dtype=np.float64)
    z = np.asarray(z, dtype=np.float64)
    with np.errstate(over="ignore"):
        sig = 1.0 / (1.0 + np.exp(-z))
        out = np.select([code == 1.0, code == 2.0, code == 3.0, code == 4.0, code == 5.0, code == 6.0,
                         code == 7.0],
                        [np.tanh(z), z, np.maximum(z, 0.0), np.sin(z), np.exp(-z * z), np.abs(z),
                         np.clip(z, -1.0, 1.0)], sig)
    return out


@nb.njit(cache=True, error_model="numpy")
def ctrnn_step(obs, genome, net_i, pre, neu_f, syn_f, state, xbuf, eta, opts, decay=0.0):
    """One Euler step (Eq. 2.8-2.9) then one Hebbian update (Eq. 2.13-2.14) of every row, in place.

    Args:
        obs: ``(R, I)`` float64 stimuli ``phi(t)``.
        genome: ``(R,)`` int64 genome of each row.
        net_i, pre, neu_f, syn_f: stacked genome arrays (module docstring).
        state: ``(R, Lm + 2 Hm + I + Hm)`` float64 ``[w | v | u | xprev]``, updated in place.
        xbuf: ``(I + Hm,)`` float64 scratch.
        eta: learning rate.
        opts: ``(4,)`` int64 ``[bias_mode, learn, timing, k]`` (``learn``: ``LEARN_*``).
        decay: weight decay ``lambda`` per step (0: none, the thesis rule).

    Two consecutive rows of one genome (robots of one swarm) take their Euler step in one loop: two
    independent current sums the CPU overlaps, each summed in its own order, so every number is the one
    the row gets alone (-4 % of the kernel on experiment 2).
    """
    # Unsigned indices: numba then skips its negative-index wraparound code, which otherwise costs
    # about half of the time of the synapse loops.
    one = np.uint64(1)
    R = np.uint64(obs.shape[0])
    n_in = np.uint64(obs.shape[1])
    Lm = np.uint64(pre.shape[1])
    Hm = np.uint64(neu_f.shape[1])
    ov = Lm
    ou = Lm + Hm
    ox = Lm + Hm + Hm
    bias_mode = opts[0]
    learn = opts[1] != 0
    timing = opts[2]
    do_learn = learn and (timing == 0 or opts[3] >= 3)
    bounded = opts[1] == LEARN_BOUNDED
    plain = opts[1] == LEARN_CLIP and decay == 0.0
    xx = np.empty((2, xbuf.shape[0]))  # [phi(t), u(t-1)] of the (up to) two rows stepped together
    r = np.uint64(0)
    while r < R:
        g = np.uint64(genome[r])
        nh = np.uint64(net_i[g, 0])
        npair = one + one if (r + one < R and genome[r + one] == genome[r]) else one
        for p in range(npair):
            for j in range(n_in):
                xx[p, j] = obs[r + p, j]
            for i in range(nh):
                xx[p, n_in + i] = state[r + p, ou + i]
        # 1.-3. currents from [phi(t), u(t-1)], Euler step, firing rates; two rows of one genome in one
        # loop (two independent sums, each in its own order: the numbers of one row alone)
        for i in range(nh):
            s0 = np.uint64(net_i[g, one + i])
            s1 = np.uint64(net_i[g, one + one + i])
            acc = 0.0
            acc2 = 0.0
            if s1 > s0:
                c0 = np.uint64(pre[g, s0])           # the entries of neuron i are columns c0, c0 + 1, ...
                if npair == one:
                    for s in range(s0, s1):
                        acc += state[r, s] * xx[0, c0 + (s - s0)]
                else:
                    q = r + one
                    for s in range(s0, s1):
                        acc += state[r, s] * xx[0, c0 + (s - s0)]
                        acc2 += state[q, s] * xx[1, c0 + (s - s0)]
            for p in range(npair):
                rr = r + p
                vi = state[rr, ov + i]
                vi = vi + neu_f[g, i, 0] * (-vi + (acc if p == 0 else acc2))
                state[rr, ov + i] = vi
                if bias_mode == 0:
                    z = neu_f[g, i, 1] * (vi + neu_f[g, i, 2])
                else:
                    z = neu_f[g, i, 1] * vi + neu_f[g, i, 2]
                state[rr, ou + i] = activate(neu_f[g, i, 3], z)
        for p in range(npair):
            rr = r + p
            # 4. Hebbian update (fixed synapses have A = B = C = D = 0 and an infinite clip)
            if do_learn:
                if timing == 0:
                    for i in range(nh):
                        xx[p, n_in + i] = state[rr, ou + i]
                else:
                    for j in range(n_in + nh):
                        xx[p, j] = state[rr, ox + j]
                for i in range(nh):
                    yi = xx[p, n_in + i]
                    s0 = np.uint64(net_i[g, one + i])
                    s1 = np.uint64(net_i[g, one + one + i])
                    if s1 == s0:
                        continue
                    c0 = np.uint64(pre[g, s0])
                    if plain:
                        for s in range(s0, s1):
                            xj = xx[p, c0 + (s - s0)]
                            wn = state[rr, s] + eta * (syn_f[g, 0, s] * xj * yi + syn_f[g, 1, s] * xj
                                                       + syn_f[g, 2, s] * yi + syn_f[g, 3, s])
                            b = syn_f[g, 4, s]
                            state[rr, s] = min(max(wn, -b), b)
                    else:
                        for s in range(s0, s1):
                            b = syn_f[g, 4, s]
                            if b == np.inf:                  # fixed synapse or phantom entry: unchanged
                                continue
                            xj = xx[p, c0 + (s - s0)]
                            w = state[rr, s]
                            dw = eta * (syn_f[g, 0, s] * xj * yi + syn_f[g, 1, s] * xj
                                        + syn_f[g, 2, s] * yi + syn_f[g, 3, s])
                            if bounded:
                                if dw > 0.0:
                                    dw *= 1.0 - w / b
                                else:
                                    dw *= 1.0 + w / b
                            wn = w + dw - decay * w
                            state[rr, s] = min(max(wn, -b), b)
            if learn and timing == 1:
                for j in range(n_in):
                    state[rr, ox + j] = obs[rr, j]
                for i in range(nh):
                    state[rr, ox + n_in + i] = state[rr, ou + i]
        r += npair


def ctrnn_step_ref(obs, genome, net_i, pre, neu_f, syn_f, state, xbuf, eta, opts, decay=0.0):
    """Numpy twin of :func:`ctrnn_step` (same arguments, same in-place results), vectorized over rows."""
    R, n_in = obs.shape
    Lm = pre.shape[1]
    Hm = neu_f.shape[1]
    bias_mode, learn, timing, k = (int(o) for o in opts)
    w = state[:, :Lm]
    v = state[:, Lm:Lm + Hm]
    u = state[:, Lm + Hm:Lm + 2 * Hm]
    xprev = state[:, Lm + 2 * Hm:]
    nh = net_i[genome, 0]
    rowptr = net_i[genome, 1:]                                            # (R, Hm + 1)
    s_idx = np.arange(Lm)
    valid_syn = s_idx[None, :] < rowptr[:, -1:]                           # (R, Lm)
    post = np.minimum((s_idx[None, :, None] >= rowptr[:, None, 1:]).sum(axis=2), Hm - 1)
    valid_neu = np.arange(Hm)[None, :] < nh[:, None]
    pre_r = pre[genome]                                                   # (R, Lm)
    rows = np.broadcast_to(np.arange(R)[:, None], post.shape)
    x = np.concatenate([obs, u], axis=1)                                  # [phi(t), u(t-1)]
    contrib = np.where(valid_syn, w * np.take_along_axis(x, pre_r, axis=1), 0.0)
    currents = np.zeros((R, Hm))
    np.add.at(currents, (rows, post), contrib)
    nf = neu_f[genome]                                                    # (R, Hm, 4)
    v_new = v + nf[..., 0] * (-v + currents)
    z = nf[..., 1] * (v_new + nf[..., 2]) if bias_mode == 0 else nf[..., 1] * v_new + nf[..., 2]
    u_new = activate_ref(nf[..., 3], z)
    v[...] = np.where(valid_neu, v_new, v)
    u[...] = np.where(valid_neu, u_new, u)
    if learn and (timing == 0 or k >= 3):
        xs = np.concatenate([obs, u], axis=1) if timing == 0 else xprev
        xj = np.take_along_axis(xs, pre_r, axis=1)
        yi = np.take_along_axis(xs[:, n_in:], post, axis=1)
        sf = syn_f[genome]                                                # (R, 5, Lm)
        dw = eta * (sf[:, 0] * xj * yi + sf[:, 1] * xj + sf[:, 2] * yi + sf[:, 3])
        if learn == LEARN_BOUNDED:
            dw = dw * (1.0 - np.sign(dw) * w / sf[:, 4])
        wn = w + dw
        if decay != 0.0:
            wn = wn - decay * w
        wn = np.minimum(np.maximum(wn, -sf[:, 4]), sf[:, 4])
        plastic = valid_syn if learn == LEARN_CLIP and decay == 0.0 else valid_syn & np.isfinite(sf[:, 4])
        w[...] = np.where(plastic, wn, w)
    if learn and timing == 1:
        xprev[:, :n_in] = obs
        xprev[:, n_in:] = np.where(valid_neu, u, xprev[:, n_in:])


@nb.njit(cache=True, error_model="numpy")
def softmax_sample(u, start, stop, inv_temp, uniforms, out):
    """Sample one category per row from ``softmax(u[:, start:stop] * inv_temp)`` by inverse CDF.

    Args:
        u: ``(R, Hm)`` float64 activities (any row stride).
        start, stop: neuron range of the output ensemble (``K = stop - start`` categories).
        inv_temp: ``1 / temperature``.
        uniforms: ``(R,)`` float64 in [0, 1), drawn in numpy from the caller's Generator.
        out: ``(R,)`` int64, the chosen category in ``0..K-1``.
    """
    R = u.shape[0]
    for r in range(R):
        m = u[r, start] * inv_temp
        for i in range(start + 1, stop):
            m = max(m, u[r, i] * inv_temp)
        total = 0.0
        for i in range(start, stop):
            total += np.exp(u[r, i] * inv_temp - m)
        target = uniforms[r] * total
        acc = 0.0
        choice = stop - start - 1
        for i in range(start, stop):
            acc += np.exp(u[r, i] * inv_temp - m)
            if target < acc:
                choice = i - start
                break
        out[r] = choice


def softmax_sample_ref(u, start, stop, inv_temp, uniforms, out):
    """Numpy twin of :func:`softmax_sample`."""
    z = u[:, start:stop] * inv_temp
    e = np.exp(z - z.max(axis=1, keepdims=True))
    cdf = np.cumsum(e, axis=1)
    target = uniforms * cdf[:, -1]
    choice = (cdf <= target[:, None]).sum(axis=1)
    out[:] = np.minimum(choice, stop - start - 1)
