"""NEAT's variation operators (thesis sections 2.2.1-2.2.2): parameter mutation (Eq. 2.10), structural
mutation (add a connection, split one with a node) and crossover of two genomes.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from neuro.neat.genome import Genome, InnovationHistory, clip01, draw_genes, draw_options
from neuro.neat.spec import KIND_HIDDEN, NeatParams, NeatSpec

__all__ = ["mutate_parameters", "mutate_add_connection", "mutate_add_node", "mutate", "crossover",
           "match_sorted"]

# ----------------------------------------------------------------------------------------------------
# Mutation (thesis section 2.2.1)


def _active_conn_cells(g: Genome) -> np.ndarray:
    """``(m, Pc)`` bool: weight always; Hebbian A-D only on trainable synapses (inert elsewhere)."""
    act = np.ones(g.conn_x.shape, dtype=bool)
    if len(g.conn_keys) > 1:
        act[:, 1:] = g.conn_trainable[:, None]
    return act


def mutate_parameters(g: Genome, p: float, sigma: float, rng: np.random.Generator, *,
                      p_hebbian: float | None = None, sigma_hebbian: float | None = None,
                      p_neuron: float | None = None, sigma_neuron: float | None = None,
                      p_replace: float = 0.0) -> int:
    """Gaussian parameter mutation, Eq. 2.10, in place: ``x <- clip(x + N(0, sigma^2), 0, 1)``.

    Each gene parameter (node and connection, Hebbian ones included) is perturbed independently with
    probability ``p``. Hebbian parameters of non-trainable synapses are inert and left alone.
    Draw order: uniforms ``node_x.shape`` then ``conn_x.shape`` (row-major), then one normal per
    perturbed value, nodes first.

    Per gene kind (issue 14, opt-in): ``p_hebbian``/``sigma_hebbian`` for A-D, ``p_neuron``/
    ``sigma_neuron`` for node genes (bias, tau, gain); ``None`` takes ``p``/``sigma``. ``p_replace``
    (the NEAT paper's 10 %): a mutated value is, with this probability, redrawn uniformly in ``[0, 1]``
    instead (then one more uniform per mutated value, nodes first, before the normals; replaced values
    still consume their normal).

    Returns:
        The number of mutated values.
    """
    per_kind = not (p_hebbian is None and sigma_hebbian is None and p_neuron is None and sigma_neuron is None)
    _contiguous(g)
    nflat, cflat = g.node_x.reshape(-1), g.conn_x.reshape(-1)  # views: flat indices set fast
    Nn = nflat.size
    u = rng.random(Nn + cflat.size)  # node then connection uniforms, in one call (same values)
    if not per_kind and p_replace == 0.0:
        iu = (u[:Nn] < p).nonzero()[0]
        uc = u[Nn:] < p
        if g.conn_x.shape[1] > 1:
            uc &= _active_conn_cells(g).reshape(-1)
        ic = uc.nonzero()[0]
        nn, nc = iu.size, ic.size
        if nn + nc:
            z = rng.normal(0.0, sigma, nn + nc)  # node then connection normals (same values)
            nflat[iu] = clip01(nflat[iu] + z[:nn])
            cflat[ic] = clip01(cflat[ic] + z[nn:])
        _touch(g)
        return nn + nc
    pn = p if p_neuron is None else p_neuron
    sn = sigma if sigma_neuron is None else sigma_neuron
    ph = p if p_hebbian is None else p_hebbian
    sh = sigma if sigma_hebbian is None else sigma_hebbian
    Pc: Any = p
    Sc: Any = sigma
    if g.conn_x.shape[1] > 1 and (ph != p or sh != sigma):
        Pc = np.full(g.conn_x.shape[1], ph)
        Sc = np.full(g.conn_x.shape[1], sh)
        Pc[0], Sc[0] = p, sigma
    iu = (u[:Nn] < pn).nonzero()[0]
    uc = u[Nn:].reshape(g.conn_x.shape) < Pc
    if g.conn_x.shape[1] > 1:
        uc &= _active_conn_cells(g)
    ic = uc.reshape(-1).nonzero()[0]
    nn, nc = iu.size, ic.size
    rn = rc = None
    if p_replace > 0:
        r = rng.random(nn + nc) < p_replace
        rn, rc = r[:nn], r[nn:]
    if nn:
        new = nflat[iu] + sn * rng.standard_normal(nn)
        if rn is not None and rn.any():
            new[rn] = rng.random(int(np.count_nonzero(rn)))
        nflat[iu] = clip01(new)
    if nc:
        sig = np.broadcast_to(Sc, g.conn_x.shape).reshape(-1)[ic] if isinstance(Sc, np.ndarray) else Sc
        new = cflat[ic] + sig * rng.standard_normal(nc)
        if rc is not None and rc.any():
            new[rc] = rng.random(int(np.count_nonzero(rc)))
        cflat[ic] = clip01(new)
    _touch(g)
    return nn + nc


def _ins(a: np.ndarray, pos: int, v: Any) -> np.ndarray:
    """``np.insert(a, pos, v, axis=0)`` for one row/value, without its overhead."""
    out = np.empty((a.shape[0] + 1,) + a.shape[1:], dtype=a.dtype)
    out[:pos] = a[:pos]
    out[pos] = v
    out[pos + 1:] = a[pos:]
    return out


def _contiguous(g: Genome) -> None:
    """Make the parameter arrays C-contiguous (so that ``reshape(-1)`` is a view)."""
    if not g.node_x.flags.c_contiguous:
        g.node_x = np.ascontiguousarray(g.node_x)
    if not g.conn_x.flags.c_contiguous:
        g.conn_x = np.ascontiguousarray(g.conn_x)


def _touch(g: Genome) -> None:
    """Drop the cached packed form of ``g`` (its genes changed)."""
    g.__dict__.pop("_packed", None)


def _insert_conn(g: Genome, innov: int, pre: int, post: int, enabled: bool, trainable: bool,
                 x: np.ndarray) -> None:
    _touch(g)
    pos = int(np.searchsorted(g.conn_innov, innov))
    g.conn_innov = _ins(g.conn_innov, pos, innov)
    g.conn_pre = _ins(g.conn_pre, pos, pre)
    g.conn_post = _ins(g.conn_post, pos, post)
    g.conn_enabled = _ins(g.conn_enabled, pos, enabled)
    g.conn_trainable = _ins(g.conn_trainable, pos, trainable)
    g.conn_x = _ins(g.conn_x, pos, x)


def _pair_matrix(g: Genome, n_inputs: int, enabled_only: bool = False) -> np.ndarray:
    """``(H, I + H)`` bool: which ``post x pre`` pairs already have a gene (enabled or not; only enabled
    ones with ``enabled_only``)."""
    H = g.n_nodes
    occ = np.zeros((H, n_inputs + H), dtype=bool)
    sel = g.conn_enabled if enabled_only else slice(None)
    pre = g.conn_pre[sel]
    cols = np.where(pre < n_inputs, pre, n_inputs + np.searchsorted(g.node_id, pre))
    occ[np.searchsorted(g.node_id, g.conn_post[sel]), cols] = True
    return occ


def _cycle_pairs(g: Genome, n_inputs: int) -> np.ndarray:
    """``(H, I + H)`` bool: pairs ``post x pre`` whose synapse would close a cycle (incl. self-loops)."""
    H = g.n_nodes
    A = np.zeros((H, H), dtype=bool)  # A[a, b]: a gene b -> a between neurons
    nn = g.conn_pre >= n_inputs
    A[np.searchsorted(g.node_id, g.conn_post[nn]), np.searchsorted(g.node_id, g.conn_pre[nn])] = True
    reach = np.eye(H, dtype=bool)  # reach[a, b]: a path b -> ... -> a (or a == b)
    for _ in range(H):
        nxt = reach | ((A.astype(np.int64) @ reach.astype(np.int64)) > 0)
        if np.array_equal(nxt, reach):
            break
        reach = nxt
    out = np.zeros((H, n_inputs + H), dtype=bool)
    out[:, n_inputs:] = reach.T  # pre -> post closes a cycle iff post reaches pre
    return out


def mutate_add_connection(g: Genome, spec: NeatSpec, history: InnovationHistory, rng: np.random.Generator,
                          init: str = "thesis", recurrent: bool = True, *, init_sigma: float = 0.1,
                          zero_hebbian: bool = False, reenable: bool = False) -> int | None:
    """Connection mutation (section 2.2.1), in place: one new synapse between a free pair.

    The pair is drawn uniformly among all (presynaptic input or neuron, postsynaptic neuron) pairs with
    no gene yet (a disabled gene counts as existing); self-connections are allowed, inputs never receive
    connections. With ``recurrent=False`` (not the thesis; for feed-forward benchmarks such as XOR) pairs
    that would close a cycle, self-loops included, are excluded too. Its parameters are drawn like
    initial ones (thesis: N(0, 0.1^2)); its innovation number and trainable flag come from ``history``
    (a re-discovered pair keeps its number).
    Draw order: one integer (the pair), then the parameters column by column.

    ``reenable`` (not the thesis; neat-python's rule, :attr:`NeatParams.reenable`): pairs whose gene is
    disabled are free too, and drawing one re-enables that gene (no new gene, no parameter draw).

    Returns:
        The innovation number, or ``None`` if the network is fully connected.
    """
    I = spec.n_inputs
    occ = _pair_matrix(g, I, enabled_only=reenable)
    if not recurrent:
        occ |= _cycle_pairs(g, I)
    free = np.flatnonzero(~occ.ravel())
    if free.size == 0:
        return None
    flat = int(free[rng.integers(free.size)])
    row, col = divmod(flat, I + g.n_nodes)
    post = int(g.node_id[row])
    pre = col if col < I else int(g.node_id[col - I])
    if reenable:
        hit = np.flatnonzero((g.conn_pre == pre) & (g.conn_post == post))
        if hit.size:  # the pair's gene exists, disabled: switch it back on (neat-python's rule)
            g.conn_enabled[hit[0]] = True
            _touch(g)
            return int(g.conn_innov[hit[0]])
    innov, trainable = history.connection(pre, post, spec.new_synapse_trainable)
    x = draw_genes(spec, g.conn_keys, 1, rng, init, init_sigma, zero_hebbian)[0]
    _insert_conn(g, innov, pre, post, True, trainable, x)
    return innov


def mutate_add_node(g: Genome, spec: NeatSpec, history: InnovationHistory, rng: np.random.Generator,
                    init: str = "thesis", split_in_weight: float | None = 1.0, *, init_sigma: float = 0.1,
                    zero_hebbian: bool = False) -> int | None:
    """Node mutation (section 2.2.1, Fig. 2.4), in place: split an enabled connection ``A -> B``.

    The connection is disabled; a hidden neuron ``N`` (activation ``spec.hidden_activation``) and the
    synapses ``A -> N`` and ``N -> B`` are added. ``N -> B`` copies every parameter of ``A -> B``
    (weight and Hebbian A-D); ``A -> N`` gets weight ``split_in_weight`` (normalized by Eq. 4.10 and
    clipped; ``None`` draws it as the thesis says) and drawn Hebbian parameters. Both inherit the
    trainable flag of ``A -> B``. The neuron's parameters are drawn (thesis: bias N(0, 0.1^2), gain
    N(1, 0.05^2), tau Rayleigh(0.7)). Ids come from ``history`` (the same split gives the same ids).
    Draw order: one integer (the connection), node parameters column by column, then the parameters of
    ``A -> N`` column by column.

    Returns:
        The new node id, or ``None`` if the genome has no enabled connection.
    """
    enabled = np.flatnonzero(g.conn_enabled)
    if enabled.size == 0:
        return None
    c = int(enabled[rng.integers(enabled.size)])
    pre, post = int(g.conn_pre[c]), int(g.conn_post[c])
    trainable = bool(g.conn_trainable[c])
    split_x = g.conn_x[c].copy()
    g.conn_enabled[c] = False
    _touch(g)
    nid = history.split(int(g.conn_innov[c]), g.node_id)
    node_x = draw_genes(spec, g.node_keys, 1, rng, init, init_sigma)[0]
    in_x = draw_genes(spec, g.conn_keys, 1, rng, init, init_sigma, zero_hebbian)[0]
    if split_in_weight is not None:
        in_x[0] = float(np.clip(spec.normalize("weight", split_in_weight), 0.0, 1.0))
    pos = int(np.searchsorted(g.node_id, nid))
    g.node_id = _ins(g.node_id, pos, nid)
    g.node_kind = _ins(g.node_kind, pos, KIND_HIDDEN)
    g.node_act = _ins(g.node_act, pos, spec.hidden_activation)
    g.node_x = _ins(g.node_x, pos, node_x)
    i_in, t_in = history.connection(pre, nid, trainable)
    i_out, t_out = history.connection(nid, post, trainable)
    _insert_conn(g, i_in, pre, nid, True, t_in, in_x)
    _insert_conn(g, i_out, nid, post, True, t_out, split_x)
    return nid


def mutate(g: Genome, spec: NeatSpec, params: NeatParams, history: InnovationHistory,
           rng: np.random.Generator) -> None:
    """All three mutations of one offspring, in place: parameters (p_mw), then a connection with
    probability p_mc, then a node with probability p_mn (one uniform each, drawn after the parameters).

    With ``p_param_genome < 1`` one uniform first decides whether the parameters are mutated at all.
    """
    kw = draw_options(params)
    if params.p_param_genome >= 1.0 or rng.random() < params.p_param_genome:
        mutate_parameters(g, params.p_weight_mut, params.sigma_w, rng, p_hebbian=params.p_hebbian_mut,
                          sigma_hebbian=params.sigma_hebbian, p_neuron=params.p_neuron_mut,
                          sigma_neuron=params.sigma_neuron, p_replace=params.p_weight_replace)
    if rng.random() < params.p_conn_mut:
        mutate_add_connection(g, spec, history, rng, kw["init"], params.recurrent,
                              init_sigma=kw["init_sigma"], zero_hebbian=kw["zero_hebbian"],
                              reenable=params.reenable)
    if rng.random() < params.p_node_mut:
        mutate_add_node(g, spec, history, rng, kw["init"], params.split_in_weight,
                        init_sigma=kw["init_sigma"], zero_hebbian=kw["zero_hebbian"])


# ----------------------------------------------------------------------------------------------------
# Crossover (thesis section 2.2.2)


def _better(f1: float, f2: float) -> bool:
    """``f1`` strictly better than ``f2`` with NaN (and -inf) lowest."""
    a = -math.inf if math.isnan(f1) else f1
    b = -math.inf if math.isnan(f2) else f2
    return a > b


def crossover(g1: Genome, f1: float, g2: Genome, f2: float, rng: np.random.Generator,
              p_keep_disabled: float = 0.75) -> Genome:
    """Crossover by innovation numbers (section 2.2.2, Fig. 2.5); returns a new genome.

    Matching genes (nodes and connections, same innovation number) take all their parameters from a
    parent chosen with equal probability per gene; disjoint and excess genes come from the fitter parent
    only, so the child has the fitter parent's topology. A connection disabled in either parent (where it
    is present) is disabled in the child with probability ``p_keep_disabled``, else enabled. With equal
    fitness (NaN counts as lowest) the parent with fewer genes is the "fitter" one, then ``g1``.
    Draw order: one uniform per matching node, one per matching connection, one per
    disabled-in-either connection.
    """
    if _better(f2, f1) or (not _better(f1, f2)
                           and g2.n_nodes + g2.n_connections < g1.n_nodes + g1.n_connections):
        fit, oth = g2, g1
    else:
        fit, oth = g1, g2
    i_f, i_o = match_sorted(fit.node_id, oth.node_id)
    c_f, c_o = match_sorted(fit.conn_innov, oth.conn_innov)
    disabled = ~fit.conn_enabled
    disabled[c_f] |= ~oth.conn_enabled[c_o]
    idx = disabled.nonzero()[0]
    a, b = i_f.size, c_f.size
    u = rng.random(a + b + idx.size)  # the three draws of the docstring in one call (same values)
    child = fit.copy()
    take = u[:a] < 0.5
    child.node_x[i_f[take]] = oth.node_x[i_o[take]]
    take = u[a:a + b] < 0.5
    child.conn_x[c_f[take]] = oth.conn_x[c_o[take]]
    child.conn_enabled[idx] = u[a + b:] >= p_keep_disabled
    return child


def match_sorted(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Indices ``(ia, ib)`` of the common values of two sorted unique int arrays (``a[ia] == b[ib]``)."""
    if a.size == 0 or b.size == 0:
        e = np.zeros(0, dtype=np.int64)
        return e, e
    if a.size == b.size and (a is b or np.array_equal(a, b)):  # same structure (common in a species)
        r = np.arange(a.size)
        return r, r
    pos = a.searchsorted(b)
    np.minimum(pos, a.size - 1, out=pos)
    hit = a[pos] == b
    return pos[hit], hit.nonzero()[0]
