"""Numba kernels of NEAT speciation (thesis Eq. 2.11, section 2.2.3), each with a plain-numpy twin ``*_ref``.

Private: numeric arguments only. The public face is :func:`neuro.neat.species.speciate` and
:func:`neuro.neat.species.distance`.

Packed genomes. Every genome becomes one block of a packed population
(:func:`neuro.neat.species.pack_genomes`):

* ``keys (T,) int64``: the genome's gene innovation numbers (node ids and connection innovations share one
  counter, so they never collide), ascending within a block;
* ``vals (T, P) float64``: the normalized parameters of each gene (``P`` = the widest gene);
* ``cells (T,) int64``: how many leading entries of the row count in theta (node genes: the evolved node
  parameters; connection genes: the weight, plus A-D on a trainable synapse);
* ``offs (G + 1,) int64``: block ``b`` is ``offs[b]:offs[b + 1]``.

Eq. 2.11: ``delta = c1 E + c2 D + c3 * sum |theta_1 - theta_2| / d_c`` where ``E`` counts the genes of
either genome above the smaller of the two largest innovation numbers, ``D`` the other unmatched genes and
``d_c`` the number of theta cells of the matching genes (``normalize``: ``E`` and ``D`` divided by the
larger gene count, the NEAT paper's form).
"""

from __future__ import annotations

import numba as nb
import numpy as np


@nb.njit(cache=True, inline="always")
def _tail_above(keys, lo, hi, m):
    """How many of the sorted ``keys[lo:hi]`` exceed ``m`` (they form the tail)."""
    k = hi
    while k > lo and keys[k - 1] > m:
        k -= 1
    return hi - k


@nb.njit(cache=True)
def block_distance(keys, vals, cells, a0, a1, b0, b1, c1, c2, c3, normalize):
    """Eq. 2.11 between packed blocks ``a0:a1`` and ``b0:b1`` (module docstring)."""
    na = a1 - a0
    nb_ = b1 - b0
    ma = keys[a1 - 1] if na > 0 else -1
    mb = keys[b1 - 1] if nb_ > 0 else -1
    m = min(ma, mb)
    i = a0
    j = b0
    total = 0.0
    dc = 0
    matched = 0
    while i < a1 and j < b1:
        ki = keys[i]
        kj = keys[j]
        if ki == kj:
            c = cells[i]
            for q in range(c):
                total += abs(vals[i, q] - vals[j, q])
            dc += c
            matched += 1
            i += 1
            j += 1
        elif ki < kj:
            i += 1
        else:
            j += 1
    # unmatched genes beyond the other genome's last innovation are excess, the others disjoint; the keys
    # are sorted, so the excess ones are the tails above m
    E = _tail_above(keys, a0, a1, m) + _tail_above(keys, b0, b1, m)
    D = na + nb_ - 2 * matched - E
    term = total / dc if dc > 0 else 0.0
    if normalize:
        N = max(na, nb_, 1)
        return (c1 * E + c2 * D) / N + c3 * term
    return c1 * E + c2 * D + c3 * term


def block_distance_ref(keys, vals, cells, a0, a1, b0, b1, c1, c2, c3, normalize):
    """Numpy twin of :func:`block_distance`."""
    ka, kb = keys[a0:a1], keys[b0:b1]
    m = min(int(ka[-1]) if ka.size else -1, int(kb[-1]) if kb.size else -1)
    common, ia, ib = np.intersect1d(ka, kb, assume_unique=True, return_indices=True)
    un_a = np.setdiff1d(ka, common, assume_unique=True)
    un_b = np.setdiff1d(kb, common, assume_unique=True)
    E = int((un_a > m).sum() + (un_b > m).sum())
    D = int(un_a.size + un_b.size) - E
    c = cells[a0:a1][ia]
    P = vals.shape[1]
    live = np.arange(P)[None, :] < c[:, None]
    diff = np.abs(vals[a0:a1][ia] - vals[b0:b1][ib])
    total = float(np.where(live, diff, 0.0).sum())
    dc = int(c.sum())
    term = total / dc if dc > 0 else 0.0
    if normalize:
        N = max(ka.size, kb.size, 1)
        return (c1 * E + c2 * D) / N + c3 * term
    return c1 * E + c2 * D + c3 * term


@nb.njit(cache=True)
def assign_species(keys, vals, cells, offs, n_reps, c1, c2, c3, thr, normalize, assign, new_rep):
    """Speciation pass (section 2.2.3 steps i-iv) over a packed ``[old representatives | population]``.

    Blocks ``0..n_reps-1`` are the old species' representatives, blocks ``n_reps..`` the population. Each
    genome, in order, joins the nearest species (old ones in order, then those founded earlier in this pass)
    whose representative is closer than ``thr`` (first of equals), else founds a species with itself as
    representative. A lower bound ``min(c1, c2) |n_a - n_b|`` (divided by ``max(n_a, n_b, 1)`` with
    ``normalize``) skips distances that cannot beat the best so far. Then each old species with members
    takes as representative its member nearest to the old representative (first of equals).

    Args:
        keys, vals, cells, offs: the packed blocks (module docstring).
        n_reps: number of old representatives.
        c1, c2, c3, thr, normalize: Eq. 2.11 coefficients, ``delta_t``, the normalized form.
        assign: ``(N,)`` int64 out: species slot of each genome (``< n_reps``: an old species; else the
            ``k``-th founded species has slot ``n_reps + k``).
        new_rep: ``(n_reps,)`` int64 out: population index of each old species' new representative, -1 if
            it has no member.

    Returns:
        The number of species founded in this pass.
    """
    N = offs.shape[0] - 1 - n_reps
    reps = np.empty(n_reps + N, dtype=np.int64)  # block of each species' representative
    for k in range(n_reps):
        reps[k] = k
    n_sp = n_reps
    cmin = min(c1, c2)
    for i in range(N):
        bi = n_reps + i
        a0 = offs[bi]
        a1 = offs[bi + 1]
        n_g = a1 - a0
        best = -1
        best_d = thr
        for k in range(n_sp):
            r = reps[k]
            b0 = offs[r]
            b1 = offs[r + 1]
            n_r = b1 - b0
            bound = cmin * abs(n_r - n_g)
            if normalize:
                bound /= max(n_r, n_g, 1)
            if bound >= best_d:
                continue
            d = block_distance(keys, vals, cells, a0, a1, b0, b1, c1, c2, c3, normalize)
            if d < best_d:
                best = k
                best_d = d
        if best < 0:
            reps[n_sp] = bi
            assign[i] = n_sp
            n_sp += 1
        else:
            assign[i] = best
    for k in range(n_reps):
        new_rep[k] = -1
        best_d = np.inf
        b0 = offs[k]
        b1 = offs[k + 1]
        for i in range(N):
            if assign[i] != k:
                continue
            bi = n_reps + i
            d = block_distance(keys, vals, cells, offs[bi], offs[bi + 1], b0, b1, c1, c2, c3, normalize)
            if new_rep[k] < 0 or d < best_d:
                new_rep[k] = i
                best_d = d
    return n_sp - n_reps


def assign_species_ref(keys, vals, cells, offs, n_reps, c1, c2, c3, thr, normalize, assign, new_rep):
    """Numpy twin of :func:`assign_species` (same arguments and results)."""
    N = offs.shape[0] - 1 - n_reps
    reps = list(range(n_reps))
    cmin = min(c1, c2)
    for i in range(N):
        bi = n_reps + i
        n_g = offs[bi + 1] - offs[bi]
        best, best_d = -1, thr
        for k, r in enumerate(reps):
            n_r = offs[r + 1] - offs[r]
            bound = cmin * abs(n_r - n_g)
            if normalize:
                bound /= max(n_r, n_g, 1)
            if bound >= best_d:
                continue
            d = block_distance_ref(keys, vals, cells, offs[bi], offs[bi + 1], offs[r], offs[r + 1],
                                   c1, c2, c3, normalize)
            if d < best_d:
                best, best_d = k, d
        if best < 0:
            assign[i] = len(reps)
            reps.append(bi)
        else:
            assign[i] = best
    for k in range(n_reps):
        members = np.flatnonzero(assign[:N] == k)
        if members.size == 0:
            new_rep[k] = -1
            continue
        d = [block_distance_ref(keys, vals, cells, offs[n_reps + i], offs[n_reps + i + 1], offs[k],
                                offs[k + 1], c1, c2, c3, normalize) for i in members]
        new_rep[k] = members[int(np.argmin(d))]
    return len(reps) - n_reps
