"""The query system of thesis Table 3.1: flat genome vectors in [0, 1] <-> :class:`NetworkParams`.

An ES strategy (GA, CMA-ES, xNES, SNES) evolves a flat vector ``x``; a :class:`ParamSpace` built from the
population's ``objects``, ``min_vals`` and ``max_vals`` (thesis section 3.1.5, Appendix A) says which
network parameters the entries of ``x`` are and how they are scaled:

=================================  ==========================================================  ========
query                              elements (in this order)                                    map
=================================  ==========================================================  ========
``synapses:weights:all``           every existing synapse                                      linear
``synapses:weights:sensory``       existing synapses whose presynaptic node is an input         linear
``synapses:weights:hidden``        ... whose presynaptic node is a hidden neuron                linear
``synapses:weights:motor``         ... whose presynaptic node is a motor neuron                 linear
``synapses:weights:NAME``          ... whose presynaptic node is in stimulus/ensemble NAME      linear
``neurons:bias:all``               every neuron, by index                                      linear
``neurons:gain:all``               every neuron, by index                                      linear
``neurons:tau:all``                every neuron, by index                                      log
``learning_rule:params:all``       every plastic synapse, ``A, B, C, D`` consecutively          linear
=================================  ==========================================================  ========

Synapse order is **pre-major**: by presynaptic column of ``x = [phi, u]`` ascending, then by
postsynaptic neuron ascending (``np.nonzero(mask.T)``). The objects' blocks follow one another in the
order the objects are listed. Maps (Eq. 4.10-4.11), with ``[lo, hi]`` the object's ``min_vals`` and
``max_vals``:

* linear: ``x = (p - lo) / (hi - lo)``, ``p = x (hi - lo) + lo``;
* tau: ``x = (log10(tau / 2) - lo) / (hi - lo)``, ``tau = 2 * 10**(x (hi - lo) + lo)`` (Eq. 4.10 writes
  ``log(0.5 tau)``; the logarithm is decimal, as the inverse Eq. 4.11 shows). So Table 4.1's tau bounds
  ``[-0.8, 1.2]`` are log10 units and give tau in [0.317, 31.7] s.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Mapping, Sequence

import numpy as np

from neuro.network import NetworkParams
from neuro.topology import Topology

QUERIES = ("synapses:weights:all", "synapses:weights:sensory", "synapses:weights:hidden",
           "synapses:weights:motor", "synapses:weights:NAME", "neurons:bias:all", "neurons:gain:all",
           "neurons:tau:all", "learning_rule:params:all")


def normalize(values: np.ndarray, lo: float, hi: float, log: bool) -> np.ndarray:
    """Eq. 4.10: phenotype values -> [0, 1] (inside the bounds)."""
    y = np.log10(0.5 * values) if log else values
    return (y - lo) / (hi - lo)


def denormalize(x: np.ndarray, lo: float, hi: float, log: bool) -> np.ndarray:
    """Eq. 4.11: [0, 1] -> phenotype values."""
    y = x * (hi - lo) + lo
    return 2.0 * 10.0 ** y if log else y


class ParamSpace:
    """A flat, normalized view of selected network parameters (thesis Table 3.1, Eq. 4.10-4.11).

    Args:
        source: a :class:`Topology` (the structure is every candidate synapse, as if all ``p`` were 1,
            with ``topology.n_neurons`` neurons) or a template :class:`NetworkParams` (its ``mask`` and
            ``plastic`` are the structure).
        objects: queries from :data:`QUERIES` (``NAME`` replaced by a stimulus or ensemble name).
        min_vals: lower bound per object (tau: in log10 units of ``tau / 2``).
        max_vals: upper bound per object (> min).
        topology: with a ``NetworkParams`` source, the topology that tells hidden from motor neurons and
            the ensemble names (neurons past ``topology.n_neurons`` are hidden, e.g. added by NEAT).
            Needed only by the ``hidden``, ``motor`` and ``NAME`` weight queries.

    Attributes:
        size: length of the flat vector.
        objects: the queries, in order.
        slices: ``{query: slice of the flat vector}``.

    Raises:
        ValueError: unknown query, bad bounds, or two objects selecting the same parameter.
    """

    def __init__(self, source: Topology | NetworkParams, objects: Sequence[str], min_vals: Sequence[float],
                 max_vals: Sequence[float], *, topology: Topology | None = None):
        if isinstance(source, Topology):
            topology = source
            mask, plastic = source.full_structure()
            n_inputs = source.n_inputs
        elif isinstance(source, NetworkParams):
            source.validate()
            mask, plastic = source.mask.copy(), (source.plastic & source.mask)
            n_inputs = source.n_inputs
            if topology is not None and (topology.n_inputs != n_inputs
                                         or source.n_neurons < topology.n_neurons):
                raise ValueError("the template NetworkParams does not extend the given topology")
        else:
            raise TypeError(f"source must be a Topology or NetworkParams, got {type(source).__name__}")
        objects = list(objects)
        if not (len(objects) == len(min_vals) == len(max_vals)):
            raise ValueError(f"objects, min_vals and max_vals must have the same length, got "
                             f"{len(objects)}, {len(min_vals)}, {len(max_vals)}")
        self.objects = tuple(objects)
        self._mask = mask
        self._plastic = plastic
        self._n_inputs = n_inputs
        self._n_neurons = mask.shape[0]
        self._topology = topology
        cols, rows = np.nonzero(mask.T)                      # pre-major synapse order
        pcols, prows = np.nonzero((plastic & mask).T)
        self._entries: list[tuple[str, float, float, object]] = []
        self.slices: dict[str, slice] = {}
        taken: dict[str, set] = {"weights": set(), "bias": set(), "gain": set(), "tau": set(), "hebb": set()}
        offset = 0
        for q, lo, hi in zip(objects, min_vals, max_vals, strict=True):
            lo, hi = float(lo), float(hi)
            if not (np.isfinite(lo) and np.isfinite(hi) and hi > lo):
                raise ValueError(f"{q}: expected finite bounds with max > min, got min={lo}, max={hi}")
            parts = q.split(":")
            if len(parts) != 3:
                raise ValueError(f"unknown query '{q}'; expected one of {list(QUERIES)}")
            kind, what, sel = parts
            if kind == "synapses" and what == "weights":
                keep = self._pre_selector(sel, q)(cols)
                idx = (rows[keep], cols[keep])
                key, n = "weights", int(keep.sum())
                ids = set(zip(idx[0].tolist(), idx[1].tolist(), strict=True))
            elif kind == "neurons" and what in ("bias", "gain", "tau") and sel == "all":
                idx = np.arange(self._n_neurons)
                key, n = what, self._n_neurons
                ids = set(idx.tolist())
            elif kind == "learning_rule" and what == "params" and sel == "all":
                idx = (prows, pcols)
                key, n = "hebb", 4 * prows.size
                ids = set(zip(prows.tolist(), pcols.tolist(), strict=True))
            else:
                raise ValueError(f"unknown query '{q}'; expected one of {list(QUERIES)}")
            if taken[key] & ids:
                raise ValueError(f"query '{q}' selects parameters already selected by an earlier object")
            taken[key] |= ids
            self._entries.append((key, lo, hi, idx))
            self.slices[q] = slice(offset, offset + n)
            offset += n
        self.size = offset

    @classmethod
    def from_population(cls, source: Topology | NetworkParams, population: Mapping, *,
                        topology: Topology | None = None) -> ParamSpace:
        """Build from an Appendix A population block (``objects``, ``min_vals``, ``max_vals``)."""
        return cls(source, population["objects"], population["min_vals"], population["max_vals"],
                   topology=topology)

    # -- selection ------------------------------------------------------------------------------------

    def _neuron_kind(self) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        """Per neuron: is-motor flags and the neuron indices of each ensemble/stimulus column set."""
        topo = self._topology
        motor = np.zeros(self._n_neurons, dtype=bool)
        names: dict[str, np.ndarray] = {}
        I = self._n_inputs
        for s in topo.stimuli:
            names[s.name] = np.arange(s.start, s.stop)
        for e in topo.ensembles:
            motor[e.neurons] = e.is_motor
            names[e.name] = I + np.arange(e.start, e.stop)
        return motor, names

    def _pre_selector(self, sel: str, query: str):
        I = self._n_inputs
        if sel == "all":
            return lambda c: np.ones(c.shape, dtype=bool)
        if sel == "sensory":
            return lambda c: c < I
        if self._topology is None:
            raise ValueError(f"query '{query}' needs the topology (pass topology=...)")
        motor, names = self._neuron_kind()
        if sel == "hidden":
            return lambda c: (c >= I) & ~motor[np.maximum(c - I, 0)]
        if sel == "motor":
            return lambda c: (c >= I) & motor[np.maximum(c - I, 0)]
        if sel in names:
            cols = names[sel]
            return lambda c: np.isin(c, cols)
        raise ValueError(f"query '{query}': unknown selector '{sel}'; expected all, sensory, hidden, "
                         f"motor or one of {list(names)}")

    def _check(self, params: NetworkParams) -> None:
        if (params.n_inputs != self._n_inputs or params.mask.shape != self._mask.shape
                or not np.array_equal(params.mask, self._mask)
                or not np.array_equal(params.plastic & params.mask, self._plastic & self._mask)):
            raise ValueError("params do not have this ParamSpace's structure (mask/plastic/shape differ)")

    # -- get / set ------------------------------------------------------------------------------------

    def get(self, params: NetworkParams) -> np.ndarray:
        """GET: the selected parameters of ``params`` as a flat ``(size,)`` vector (Eq. 4.10).

        Values inside the bounds map into [0, 1]; values outside map outside it (no clipping).
        """
        self._check(params)
        x = np.empty(self.size)
        for (key, lo, hi, idx), q in zip(self._entries, self.objects, strict=True):
            sl = self.slices[q]
            if key == "weights":
                vals = params.W[idx]
            elif key == "hebb":
                vals = np.stack([params.A[idx], params.B[idx], params.C[idx], params.D[idx]], axis=1).ravel()
            else:
                vals = getattr(params, key)[idx]
            x[sl] = normalize(vals, lo, hi, key == "tau")
        return x

    def set(self, params: NetworkParams, x: np.ndarray, *, clip: bool = False) -> NetworkParams:
        """SET: a new :class:`NetworkParams` equal to ``params`` with the selected parameters from ``x``.

        Args:
            params: network with this space's structure (unselected parameters are copied from it).
            x: ``(size,)`` flat vector (Eq. 4.11 maps it back).
            clip: clip ``x`` to [0, 1] first (strategies whose samples leave the box).
        """
        self._check(params)
        x = np.asarray(x, dtype=np.float64)
        if x.shape != (self.size,):
            raise ValueError(f"x has shape {x.shape}, expected {(self.size,)}")
        if clip:
            x = np.clip(x, 0.0, 1.0)
        names = ("W", "tau", "gain", "bias", "A", "B", "C", "D")
        new = {name: getattr(params, name).copy() for name in names}
        for (key, lo, hi, idx), q in zip(self._entries, self.objects, strict=True):
            vals = denormalize(x[self.slices[q]], lo, hi, key == "tau")
            if key == "weights":
                new["W"][idx] = vals
            elif key == "hebb":
                v4 = vals.reshape(-1, 4)
                for k, name in enumerate("ABCD"):
                    new[name][idx] = v4[:, k]
            else:
                new[key][idx] = vals
        out = replace(params, **new)
        out.validate()
        return out

    def template(self, rng: np.random.Generator | None = None, *,
                 base: NetworkParams | None = None) -> NetworkParams:
        """A network with this structure: ``base`` if given, else zeros with tau = 1 s, gain = 1.

        With ``rng``, the selected parameters are then drawn uniformly in the normalized space.
        """
        if base is None:
            H, C = self._mask.shape
            act = (self._topology.activation_codes() if self._topology is not None
                   else np.zeros(H, dtype=np.int8))
            if act.size < H:
                act = np.concatenate([act, np.zeros(H - act.size, dtype=np.int8)])
            z = np.zeros((H, C))
            base = NetworkParams(W=z.copy(), mask=self._mask.copy(), tau=np.ones(H), gain=np.ones(H),
                                 bias=np.zeros(H), activation=act, A=z.copy(), B=z.copy(), C=z.copy(),
                                 D=z.copy(), plastic=self._plastic.copy(), n_inputs=self._n_inputs)
        if rng is None:
            return base
        return self.set(base, rng.random(self.size))
