"""Batched CTRNN controller: many robots (rows), each with its own plastic weights, in one call.

A row is one robot's network. Rows may run different genomes (``genome x robots`` for many swarms at
once); every row keeps a private copy of its genome's weights, changed by the Hebbian rule during the
episode and restored at :meth:`CTRNNController.reset` (learned weights never carry over, thesis
section 4.3.2).

Example::

    topo = Topology.from_config(cfg["topology"])
    ctrl = CTRNNController([params_a, params_b], topo, rows_per_genome=4)   # 8 rows
    ctrl.reset()
    u = ctrl.step(obs)                 # obs (8, I) -> u (8, Hm)
    actions = ctrl.decode(rng)         # {"outA": (8, 2) float, "outD": (8,) int}
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from neuro import _kernels
from neuro.network import NetworkParams
from neuro.topology import Topology
from neuro.topology_parts import BIAS_THESIS


def stack_params(params_list: Sequence[NetworkParams], dt: float, weight_bound: float):
    """Stack genomes into the padded, post-major, column-span arrays of :mod:`neuro._kernels`.

    Neuron ``i`` of a genome stores one entry per column of the span ``[lo_i, hi_i)`` of its existing
    synapses' presynaptic columns (so its inner loops are contiguous); columns inside the span that have
    no synapse are phantom entries with weight 0, A = B = C = D = 0 and an infinite clip, which stay 0.

    Args:
        params_list: ``G`` networks, all with the same ``n_inputs``.
        dt: Euler step, s.
        weight_bound: clip of the plastic weights.

    Returns:
        ``(net_i, pre, neu_f, syn_f, w0)`` with shapes ``(G, Hm + 2)``, ``(G, Lm)``, ``(G, Hm, 4)``,
        ``(G, 5, Lm)`` and ``(G, Lm)`` (the genomes' weights per entry).
    """
    if len(params_list) == 0:
        raise ValueError("params_list is empty")
    # the same network object repeated (a genome's trials in one batch) is stacked once, its rows indexed
    slot: dict[int, int] = {}
    unique: list[NetworkParams] = []
    for p in params_list:
        if id(p) not in slot:
            slot[id(p)] = len(unique)
            unique.append(p)
    rows = np.array([slot[id(p)] for p in params_list], dtype=np.int64)
    stacked = _stack_unique(unique, dt, weight_bound)
    if len(unique) == len(params_list):
        return stacked
    return tuple(a[rows] for a in stacked)


def _stack_unique(params_list: Sequence[NetworkParams], dt: float, weight_bound: float):
    """:func:`stack_params` of distinct networks."""
    n_in = params_list[0].n_inputs
    for p in params_list:
        p.validate()
        if p.n_inputs != n_in:
            raise ValueError(f"all genomes must have the same n_inputs, got {p.n_inputs} and {n_in}")
    G = len(params_list)
    Hm = max(p.n_neurons for p in params_list)
    spans = []
    for p in params_list:
        any_in = p.mask.any(axis=1)
        lo = np.where(any_in, np.argmax(p.mask, axis=1), 0)
        hi = np.where(any_in, p.mask.shape[1] - np.argmax(p.mask[:, ::-1], axis=1), 0)
        spans.append((lo, hi))
    Lm = max(1, max(int((hi - lo).sum()) for lo, hi in spans))
    net_i = np.zeros((G, Hm + 2), dtype=np.int64)
    pre = np.zeros((G, Lm), dtype=np.int64)
    neu_f = np.zeros((G, Hm, 4))
    syn_f = np.zeros((G, 5, Lm))
    syn_f[:, 4] = np.inf
    w0 = np.zeros((G, Lm))
    for g, (p, (lo, hi)) in enumerate(zip(params_list, spans, strict=True)):
        H = p.n_neurons
        counts = hi - lo
        rowptr = np.concatenate([[0], np.cumsum(counts)])
        L = int(rowptr[-1])
        net_i[g, 0] = H
        net_i[g, 1:H + 2] = rowptr
        net_i[g, H + 2:] = L
        neu_f[g, :H, 0] = dt / p.tau
        neu_f[g, :H, 1] = p.gain
        neu_f[g, :H, 2] = p.bias
        neu_f[g, :H, 3] = p.activation
        rows = np.repeat(np.arange(H), counts)
        # column I + k of a genome with H < Hm neurons stays I + k: padding only appends columns
        cols = np.arange(L) - np.repeat(rowptr[:-1], counts) + np.repeat(lo, counts)
        pre[g, :L] = cols
        plastic = p.plastic[rows, cols] & p.mask[rows, cols]
        for q, M in enumerate((p.A, p.B, p.C, p.D)):
            syn_f[g, q, :L] = np.where(plastic, M[rows, cols], 0.0)
        syn_f[g, 4, :L] = np.where(plastic, weight_bound, np.inf)
        w0[g, :L] = np.where(p.mask[rows, cols], p.W[rows, cols], 0.0)
    return net_i, pre, neu_f, syn_f, w0


class CTRNNController:
    """Steps ``R`` CTRNN rows at once (thesis Eq. 2.8-2.9, 2.13-2.14, section 3.1.3).

    Args:
        params_list: the ``G`` genomes' compiled networks (same ``n_inputs`` as ``topology``). Genomes
            may have different neuron counts (NEAT); smaller ones are padded with masked-out neurons whose
            activity stays 0. Neurons ``0..topology.n_neurons-1`` must be the topology's (NEAT appends).
        topology: gives ``dt``, the learning rule, the bias convention and the outputs to decode.
        rows_per_genome: rows per genome, rows ordered genome-major (``row = g * n + robot``).
        genome_index: alternatively, ``(R,)`` genome index of each row.
        use_numba: run the numba kernel (default) or its numpy twin (for tests and benchmarks).

    Attributes:
        n_rows: ``R``.
        n_inputs: ``I``, observation columns (stimuli in topology order).
        max_neurons: ``Hm``, width of :attr:`activities`.
        genome_index: ``(R,)`` int64.
        steps: network steps since the last :meth:`reset`.
    """

    def __init__(self, params_list: Sequence[NetworkParams], topology: Topology,
                 rows_per_genome: int | None = None, genome_index: Sequence[int] | np.ndarray | None = None,
                 *, use_numba: bool = True):
        params_list = list(params_list)
        if (rows_per_genome is None) == (genome_index is None):
            raise ValueError("give exactly one of rows_per_genome and genome_index")
        if genome_index is None:
            if rows_per_genome < 1:
                raise ValueError(f"rows_per_genome must be >= 1, got {rows_per_genome}")
            genome_index = np.repeat(np.arange(len(params_list)), rows_per_genome)
        gi = np.ascontiguousarray(genome_index, dtype=np.int64)
        if gi.ndim != 1 or gi.size == 0 or gi.min() < 0 or gi.max() >= len(params_list):
            raise ValueError(f"genome_index must be a non-empty 1-D array of values in "
                             f"[0, {len(params_list)})")
        if params_list and params_list[0].n_inputs != topology.n_inputs:
            raise ValueError(f"genomes have {params_list[0].n_inputs} inputs, "
                             f"the topology {topology.n_inputs}")
        for p in params_list:
            if p.n_neurons < topology.n_neurons:
                raise ValueError(f"a genome has {p.n_neurons} neurons, "
                                 f"fewer than the topology's {topology.n_neurons}")
        self.topology = topology
        self.genome_index = gi
        self.n_rows = int(gi.size)
        self.n_inputs = topology.n_inputs
        rule = topology.learning_rule
        (self._net_i, self._pre, self._neu_f, self._syn_f, self._w0) = stack_params(
            params_list, topology.dt, rule.weight_bound)
        self.max_neurons = int(self._neu_f.shape[1])
        R, Hm, Lm = self.n_rows, self.max_neurons, self._w0.shape[1]
        self._state = np.zeros((R, Lm + 2 * Hm + self.n_inputs + Hm))
        self._w = self._state[:, :Lm]
        self._v = self._state[:, Lm:Lm + Hm]
        self._u = self._state[:, Lm + Hm:Lm + 2 * Hm]
        self._xbuf = np.zeros(self.n_inputs + Hm)
        self._eta = float(rule.eta)
        self._decay = float(rule.decay)
        # opts[1]: 0 = no learning, 1 = the thesis rule (hard clip), 2 = soft-bounded (_kernels.LEARN_*)
        self._opts = np.array([topology.bias_mode_code, rule.mode_code, topology.timing_code, 0],
                              dtype=np.int64)
        # u(0) = F(g (v(0) + b)) with v(0) = 0 (Eq. 2.8-2.9); padded neurons stay at 0
        gain, bias, act = self._neu_f[:, :, 1], self._neu_f[:, :, 2], self._neu_f[:, :, 3]
        z0 = gain * bias if topology.bias_mode_code == BIAS_THESIS else bias
        valid = np.arange(Hm)[None, :] < self._net_i[:, :1]
        self._u0 = np.where(valid, _kernels.activate_ref(act, z0), 0.0)
        self._kernel = _kernels.ctrnn_step if use_numba else _kernels.ctrnn_step_ref
        self._sample = _kernels.softmax_sample if use_numba else _kernels.softmax_sample_ref
        self._cat = {o.name: np.zeros(R, dtype=np.int64) for o in topology.outputs}
        self.steps = 0
        self.reset()

    # -- state ----------------------------------------------------------------------------------------

    def reset(self) -> None:
        """Restore every row's genome weights (learned ones are discarded), the step count and the state.

        ``v(0) = 0`` and ``u(0) = F(g (v(0) + b))`` (Eq. 2.8-2.9), the activities the first step's
        recurrent current ``W_N u(0)`` reads.
        """
        self._state.fill(0.0)
        self._w[...] = self._w0[self.genome_index]
        self._u[...] = self._u0[self.genome_index]
        self.steps = 0

    @property
    def activities(self) -> np.ndarray:
        """``(R, Hm)`` firing rates ``u(t)`` of the last step (a view; padded neurons are 0)."""
        return self._u

    @property
    def potentials(self) -> np.ndarray:
        """``(R, Hm)`` membrane potentials ``v(t)`` (a view)."""
        return self._v

    def weights(self, row: int) -> np.ndarray:
        """Current (learned) weights of one row as a dense ``(H_g, I + H_g)`` matrix ``[W_I | W_N]``."""
        g = int(self.genome_index[row])
        H = int(self._net_i[g, 0])
        counts = np.diff(self._net_i[g, 1:H + 2])
        S = int(counts.sum())
        W = np.zeros((H, self.n_inputs + H))
        W[np.repeat(np.arange(H), counts), self._pre[g, :S]] = self._w[row, :S]
        return W

    # -- stepping -------------------------------------------------------------------------------------

    def step(self, obs: np.ndarray) -> np.ndarray:
        """Advance every row by one network step of ``dt`` (synapses, neurons, then Hebbian update).

        Args:
            obs: ``(R, I)`` stimuli ``phi(t)``, columns in the topology's stimulus order.

        Returns:
            ``(R, Hm)`` activities ``u(t)``, a view overwritten by the next step.
        """
        obs = np.ascontiguousarray(obs, dtype=np.float64)
        if obs.shape != (self.n_rows, self.n_inputs):
            raise ValueError(f"obs has shape {obs.shape}, expected {(self.n_rows, self.n_inputs)}")
        self.steps += 1
        self._opts[3] = self.steps
        self._kernel(obs, self.genome_index, self._net_i, self._pre, self._neu_f, self._syn_f, self._state,
                     self._xbuf, self._eta, self._opts, self._decay)
        return self._u

    def decode(self, rng: np.random.Generator | None = None, *, by: str = "output") -> dict[str, np.ndarray]:
        """Decode the last activities into actions (thesis section 3.1.3).

        * ``IdentityDecoding``: ``(R, n)`` float64 copy of the motor activities (tanh in [-1, 1],
          sigmoid in [0, 1]).
        * ``SoftmaxDecoding``: ``(R,)`` int64 category ``k`` in ``0..n-1`` sampled with probability
          ``softmax(u / temperature)_k``; one uniform per row drawn from ``rng`` (outputs in topology
          order), so ``rng`` is required when such an output exists.
        * ``HeavisideDecoding``: ``(R, n)`` int64, 1 where ``u >= threshold``.

        Args:
            rng: numpy Generator for the stochastic decoders, or any object with its ``random(n)``
                (:class:`swarm2d.batch.BlockDraws`: many episodes in one controller, each block of rows
                drawing exactly what a controller of its rows alone would draw from its Generator).
            by: key the result by ``"output"`` name (default) or ``"actuator"`` name.

        Returns:
            dict of fresh arrays, one per output.
        """
        if by not in ("output", "actuator"):
            raise ValueError(f"by must be 'output' or 'actuator', got {by!r}")
        out: dict[str, np.ndarray] = {}
        u = self._u
        for o in self.topology.outputs:
            d = o.decoder
            if d.scheme == "IdentityDecoding":
                a = u[:, o.start:o.stop].copy()
            elif d.scheme == "HeavisideDecoding":
                a = (u[:, o.start:o.stop] >= d.threshold).astype(np.int64)
            else:
                if rng is None:
                    raise ValueError(f"output '{o.name}' uses SoftmaxDecoding: pass a numpy Generator")
                uni = rng.random(self.n_rows)
                cat = self._cat[o.name]
                self._sample(u, o.start, o.stop, 1.0 / d.temperature, uni, cat)
                a = cat.copy()
            out[o.name if by == "output" else o.actuator] = a
        return out
