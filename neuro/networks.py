"""Evaluate a compiled network on plain arrays: feed-forward and recurrent (CTRNN), batched over rows.

These are the problem-independent faces of a genome (no robots, sensors or actuators); get them from
:meth:`neuro.neat.NEAT.network` or build them from any :class:`~neuro.network.NetworkParams`::

    net = neat.network(genome)          # FeedForwardNetwork if the graph is acyclic
    y = net.activate(X)                 # X (n, n_inputs) -> y (n, n_outputs)

    rnn = neat.network(genome, kind="recurrent")
    rnn.reset(n_rows=8)
    for t in range(T):
        y = rnn.step(X[t])              # (8, n_inputs) -> (8, n_outputs)

Conventions: neuron ``i`` computes ``F_i(g_i (sum_j W_ij x_j + b_i))`` (thesis Eq. 2.2) over
``x = [inputs, activities]``; the outputs are the neurons ``output_index`` (NEAT: the initial output
neurons, in order). With ``bias_input`` a constant 1 is appended to every input row (the NEAT paper's bias
node), so callers pass only their own inputs.
"""

from __future__ import annotations

import heapq
from collections.abc import Sequence

import numpy as np

from neuro import _kernels
from neuro._net_kernels import ff_activate, ff_activate_ref
from neuro.network import NetworkParams

__all__ = ["FeedForwardNetwork", "RecurrentNetwork", "topological_order"]


def topological_order(params: NetworkParams) -> np.ndarray | None:
    """``(H,)`` int64 order of the neurons with every presynaptic neuron first, or ``None`` if the
    neuron-to-neuron synapses (``mask[:, I:]``, self-loops included) contain a cycle (Kahn's algorithm,
    lowest index first among the ready ones)."""
    I, H = params.n_inputs, params.n_neurons
    post, pre = np.nonzero(params.mask[:, I:])
    return _kahn(H, pre, post)


def _kahn(H: int, pre: np.ndarray, post: np.ndarray) -> np.ndarray | None:
    """Kahn's algorithm on the edges ``pre[k] -> post[k]`` between neurons ``0..H-1`` (lowest first)."""
    indeg = np.bincount(post, minlength=H).tolist()
    succ: list[list[int]] = [[] for _ in range(H)]
    for a, b in zip(pre.tolist(), post.tolist(), strict=True):
        succ[a].append(b)
    ready = [i for i in range(H) if indeg[i] == 0]
    heapq.heapify(ready)
    order = []
    while ready:
        i = heapq.heappop(ready)
        order.append(i)
        for b in succ[i]:
            indeg[b] -= 1
            if indeg[b] == 0:
                heapq.heappush(ready, b)
    if len(order) < H:
        return None
    return np.array(order, dtype=np.int64)


class _Net:
    def __init__(self, params: NetworkParams, output_index: Sequence[int] | None, bias_input: bool,
                 validate: bool = True):
        if validate:
            params.validate()
        self.params = params
        self.bias_input = bool(bias_input)
        self.n_inputs = params.n_inputs - int(self.bias_input)
        idx = range(params.n_neurons) if output_index is None else output_index
        self.output_index = idx if isinstance(idx, np.ndarray) else np.asarray(list(idx), dtype=np.int64)
        self.n_outputs = int(self.output_index.size)

    def _inputs(self, X: np.ndarray) -> tuple[np.ndarray, bool]:
        X = np.asarray(X, dtype=np.float64)
        single = X.ndim == 1
        if single:
            X = X[None, :]
        if X.ndim != 2 or X.shape[1] != self.n_inputs:
            raise ValueError(f"inputs have shape {X.shape}, expected (n, {self.n_inputs})")
        if self.bias_input:
            Xb = np.ones((X.shape[0], X.shape[1] + 1))
            Xb[:, :-1] = X
            return Xb, single
        return np.ascontiguousarray(X), single


class FeedForwardNetwork(_Net):
    """Feed-forward evaluation of an acyclic network (the steady state of its CTRNN).

    Args:
        params: the compiled network; ``mask[:, I:]`` must be acyclic.
        output_index: neurons returned by :meth:`activate` (default: all, in order).
        bias_input: the last network input is a constant 1 added by :meth:`activate`.
        use_numba: the numba kernel (default) or its numpy twin.
        order: a precomputed :func:`topological_order` (else computed).
        validate: check ``params`` (:meth:`NetworkParams.validate`); NEAT's compiled genomes skip it.

    Raises:
        ValueError: the graph has a cycle (use :class:`RecurrentNetwork`).
    """

    def __init__(self, params: NetworkParams, output_index: Sequence[int] | None = None,
                 bias_input: bool = False, *, use_numba: bool = True, order: np.ndarray | None = None,
                 validate: bool = True):
        super().__init__(params, output_index, bias_input, validate)
        if order is None:
            order = topological_order(params)
        if order is None:
            raise ValueError("the network has a recurrent connection; use RecurrentNetwork")
        self.order = order
        p = params
        self._W = p.W if p.W.flags.c_contiguous else np.ascontiguousarray(p.W)  # zero off the mask
        self._gain = p.gain if p.gain.dtype == np.float64 else p.gain.astype(np.float64)
        self._bias = p.bias if p.bias.dtype == np.float64 else p.bias.astype(np.float64)
        self._act = p.activation.astype(np.float64)
        self._fn = ff_activate if use_numba else ff_activate_ref
        oi = self.output_index
        self._outputs_first = bool(np.array_equal(oi, np.arange(oi.size)))

    @classmethod
    def _from_arrays(cls, W, gain, bias, act, order, output_index, bias_input, n_inputs,
                     use_numba: bool = True, outputs_first: bool | None = None) -> FeedForwardNetwork:
        """Build from dense arrays (no :class:`NetworkParams`; :meth:`neuro.neat.NEAT.network`)."""
        self = cls.__new__(cls)
        self.params = None
        self.bias_input = bool(bias_input)
        self.n_inputs = int(n_inputs) - int(self.bias_input)
        self.output_index = output_index
        self.n_outputs = int(output_index.size)
        self.order = order
        self._W, self._gain, self._bias, self._act = W, gain, bias, act
        self._outputs_first = (bool(np.array_equal(output_index, np.arange(output_index.size)))
                               if outputs_first is None else outputs_first)
        self._fn = ff_activate if use_numba else ff_activate_ref
        return self

    def activate(self, X: np.ndarray) -> np.ndarray:
        """Outputs for each input row.

        Args:
            X: ``(n, n_inputs)`` (or ``(n_inputs,)``) inputs, without the bias column.

        Returns:
            ``(n, n_outputs)`` (or ``(n_outputs,)``) float64.
        """
        Xb, single = self._inputs(X)
        out = np.empty((Xb.shape[0], self._W.shape[0]))
        self._fn(Xb, self._W, self._gain, self._bias, self._act, self.order, out)
        oi = self.output_index
        y = out[:, :oi.size] if self._outputs_first else out[:, oi]
        return y[0] if single else y


class RecurrentNetwork(_Net):
    """Recurrent evaluation: the CTRNN of thesis Eq. 2.8-2.9 stepped over rows (no learning).

    ``discrete=True`` (default) sets ``dt / tau = 1``, so a step is ``u(t) = F(g (W_I x(t) + W_N u(t-1)
    + b))``: the discrete-time recurrent network of the NEAT paper and neat-python's RecurrentNetwork.
    ``discrete=False`` integrates the CTRNN with Euler steps of ``dt`` s and the genome's time constants.
    Both run :func:`neuro._kernels.ctrnn_step` (numba) or its numpy twin.

    Args:
        params: the compiled network (any graph).
        output_index: neurons returned by :meth:`step` (default: all).
        bias_input: append a constant-1 input column.
        dt: Euler step, s (``discrete=False``).
        discrete: see above.
        use_numba: kernel or numpy twin.
    """

    def __init__(self, params: NetworkParams, output_index: Sequence[int] | None = None,
                 bias_input: bool = False, *, dt: float = 0.1, discrete: bool = True,
                 use_numba: bool = True):
        super().__init__(params, output_index, bias_input)
        from neuro.controller import stack_params

        self._net_i, self._pre, self._neu_f, self._syn_f, self._w0 = stack_params([params], dt, np.inf)
        if discrete:
            self._neu_f[:, :, 0] = 1.0
        self._syn_f[:, :4] = 0.0
        self._kernel = _kernels.ctrnn_step if use_numba else _kernels.ctrnn_step_ref
        self._opts = np.array([0, 0, 0, 0], dtype=np.int64)
        self.reset(1)

    def reset(self, n_rows: int = 1) -> None:
        """Rest state for ``n_rows`` independent rows: ``v = 0``, ``u = F(g b)`` (Eq. 2.8-2.9)."""
        H = self.params.n_neurons
        Lm = self._w0.shape[1]
        I = self.params.n_inputs
        self.n_rows = int(n_rows)
        self._state = np.zeros((self.n_rows, Lm + 2 * H + I + H))
        self._state[:, :Lm] = self._w0[0]
        nf = self._neu_f[0]
        self._state[:, Lm + H:Lm + 2 * H] = _kernels.activate_ref(nf[:, 3], nf[:, 1] * nf[:, 2])
        self._genome = np.zeros(self.n_rows, dtype=np.int64)
        self._xbuf = np.zeros(I + H)

    @property
    def activities(self) -> np.ndarray:
        """``(n_rows, H)`` current activities ``u`` (a view)."""
        Lm, H = self._w0.shape[1], self.params.n_neurons
        return self._state[:, Lm + H:Lm + 2 * H]

    def step(self, X: np.ndarray) -> np.ndarray:
        """One step of every row; ``X (n_rows, n_inputs)`` (or ``(n_inputs,)`` with one row).

        Returns:
            ``(n_rows, n_outputs)`` (or ``(n_outputs,)``) activities after the step (a copy).
        """
        Xb, single = self._inputs(X)
        if Xb.shape[0] != self.n_rows:
            raise ValueError(f"{Xb.shape[0]} input rows for {self.n_rows} network rows (call reset)")
        self._opts[3] += 1
        self._kernel(Xb, self._genome, self._net_i, self._pre, self._neu_f, self._syn_f, self._state,
                     self._xbuf, 0.0, self._opts)
        y = self.activities[:, self.output_index].copy()
        return y[0] if single else y
