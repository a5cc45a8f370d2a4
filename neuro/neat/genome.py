"""NEAT genomes (thesis section 2.2): the genotype, the innovation history, initial genomes and the
genotype -> phenotype compiler.

* :class:`Genome` - node genes and connection genes as sorted columnar numpy arrays; every gene value is
  stored normalized in ``[0, 1]`` and mapped to network parameters by Eq. 4.11 in :func:`compile_genome`;
* :class:`InnovationHistory` - the explicit, serializable evolving state that hands out innovation
  numbers (section 2.2.1);
* :func:`init_genome`, :func:`draw_genes` (the section 2.2 initial distributions) and
  :func:`compile_genome`.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np

from neuro.neat.spec import ACT_NAMES, KIND_CODES, KIND_HIDDEN, KIND_NAMES, NODE_PARAMS, NeatParams, NeatSpec
from neuro.network import ACTIVATIONS, NetworkParams

__all__ = ["Genome", "InnovationHistory", "as_genome", "clip01", "draw_genes", "draw_options", "init_genome",
           "compile_genome"]

# Thesis section 2.2 initial distributions, in the *parameter* (denormalized) space:
# weights, Hebbian parameters and biases ~ N(0, 0.1^2), gains ~ N(1, 0.05^2), tau ~ Rayleigh(0.7).
_THESIS_NORMAL = {"weight": (0.0, 0.1), "hebbian": (0.0, 0.1), "bias": (0.0, 0.1), "gain": (1.0, 0.05)}
_THESIS_TAU_RAYLEIGH = 0.7


def _kind_of(key: str) -> str:
    """Parameter kind of a gene column: ``A``..``D`` share the ``hebbian`` bounds."""
    return "hebbian" if key in ("A", "B", "C", "D") else key


# ----------------------------------------------------------------------------------------------------
# Genome


@dataclass(eq=False)
class Genome:
    """A NEAT genotype: node genes and connection genes (thesis section 2.2), columnar and sorted.

    Input nodes (ids ``0..I-1``) are the same in every genome and carry no parameters, so they are not
    stored. All parameter values are normalized to ``[0, 1]`` (Eq. 4.10).

    Attributes:
        node_id: ``(n,)`` int64, node ids = innovation numbers, ascending.
        node_kind: ``(n,)`` int8, ``KIND_HIDDEN`` or ``KIND_MOTOR``.
        node_act: ``(n,)`` int8, activation codes.
        node_x: ``(n, len(spec.node_keys))`` float64 in ``[0, 1]``.
        conn_innov: ``(m,)`` int64, innovation numbers, ascending.
        conn_pre: ``(m,)`` int64, presynaptic node id (an input or a neuron).
        conn_post: ``(m,)`` int64, postsynaptic node id (a neuron).
        conn_enabled: ``(m,)`` bool.
        conn_trainable: ``(m,)`` bool (fixed per innovation by :class:`InnovationHistory`).
        conn_x: ``(m, len(spec.conn_keys))`` float64 in ``[0, 1]``.
        node_keys: names of the ``node_x`` columns.
        conn_keys: names of the ``conn_x`` columns.
    """

    node_id: np.ndarray
    node_kind: np.ndarray
    node_act: np.ndarray
    node_x: np.ndarray
    conn_innov: np.ndarray
    conn_pre: np.ndarray
    conn_post: np.ndarray
    conn_enabled: np.ndarray
    conn_trainable: np.ndarray
    conn_x: np.ndarray
    node_keys: tuple[str, ...] = field(default=())
    conn_keys: tuple[str, ...] = field(default=("weight",))

    _NODE_ARRAYS: ClassVar[tuple[str, ...]] = ("node_id", "node_kind", "node_act", "node_x")
    _CONN_ARRAYS: ClassVar[tuple[str, ...]] = ("conn_innov", "conn_pre", "conn_post", "conn_enabled",
                                               "conn_trainable", "conn_x")

    @property
    def n_nodes(self) -> int:
        """Neurons (hidden + motor) of the genome."""
        return int(self.node_id.shape[0])

    @property
    def n_connections(self) -> int:
        """Connection genes, enabled or not."""
        return int(self.conn_innov.shape[0])

    @property
    def n_hidden(self) -> int:
        """Hidden neurons (initial hidden ensembles included)."""
        return int(np.count_nonzero(self.node_kind == KIND_HIDDEN))

    @property
    def n_enabled(self) -> int:
        """Enabled connection genes."""
        return int(np.count_nonzero(self.conn_enabled))

    def copy(self) -> Genome:
        """Deep copy."""
        return Genome(self.node_id.copy(), self.node_kind.copy(), self.node_act.copy(), self.node_x.copy(),
                      self.conn_innov.copy(), self.conn_pre.copy(), self.conn_post.copy(),
                      self.conn_enabled.copy(), self.conn_trainable.copy(), self.conn_x.copy(),
                      self.node_keys, self.conn_keys)

    def to_dict(self) -> dict:
        """JSON-able dict; floats are exact (``json`` writes round-trip reprs)."""
        ncols = self.node_x.T.tolist()
        ccols = self.conn_x.T.tolist()
        return {
            "nodes": {
                "id": self.node_id.tolist(),
                "kind": [KIND_NAMES[k] for k in self.node_kind.tolist()],
                "activation": [ACT_NAMES[a] for a in self.node_act.tolist()],
                "params": dict(zip(self.node_keys, ncols, strict=True)),
            },
            "connections": {
                "innovation": self.conn_innov.tolist(),
                "pre": self.conn_pre.tolist(),
                "post": self.conn_post.tolist(),
                "enabled": self.conn_enabled.tolist(),
                "trainable": self.conn_trainable.tolist(),
                "params": dict(zip(self.conn_keys, ccols, strict=True)),
            },
        }

    @classmethod
    def from_dict(cls, d: Mapping) -> Genome:
        """Inverse of :meth:`to_dict` (validates shapes, order and ranges).

        Raises:
            ValueError: a malformed genome dict.
        """
        try:
            nd, cd = d["nodes"], d["connections"]
            # canonical column order (the spec's), whatever order a JSON round trip left the keys in
            node_keys = tuple(sorted(nd["params"], key=_param_rank))
            conn_keys = tuple(sorted(cd["params"], key=_param_rank))
            n, m = len(nd["id"]), len(cd["innovation"])
            node_x = np.array([nd["params"][k] for k in node_keys], dtype=np.float64)
            node_x = node_x.reshape(len(node_keys), n).T
            conn_x = np.array([cd["params"][k] for k in conn_keys], dtype=np.float64)
            conn_x = conn_x.reshape(len(conn_keys), m).T
            g = cls(
                node_id=np.array(nd["id"], dtype=np.int64).reshape(n),
                node_kind=np.array([KIND_CODES[k] for k in nd["kind"]], dtype=np.int8).reshape(n),
                node_act=np.array([ACTIVATIONS[a] for a in nd["activation"]], dtype=np.int8).reshape(n),
                node_x=np.ascontiguousarray(node_x),
                conn_innov=np.array(cd["innovation"], dtype=np.int64).reshape(m),
                conn_pre=np.array(cd["pre"], dtype=np.int64).reshape(m),
                conn_post=np.array(cd["post"], dtype=np.int64).reshape(m),
                conn_enabled=np.array(cd["enabled"], dtype=bool).reshape(m),
                conn_trainable=np.array(cd["trainable"], dtype=bool).reshape(m),
                conn_x=np.ascontiguousarray(conn_x),
                node_keys=node_keys, conn_keys=conn_keys,
            )
        except (KeyError, TypeError, ValueError) as exc:
            raise ValueError(f"malformed NEAT genome dict: {exc!r}") from exc
        if np.any(np.diff(g.node_id) <= 0) or np.any(np.diff(g.conn_innov) <= 0):
            raise ValueError("malformed NEAT genome dict: ids/innovations must be strictly increasing")
        if np.any((g.node_x < 0) | (g.node_x > 1)) or np.any((g.conn_x < 0) | (g.conn_x > 1)):
            raise ValueError("malformed NEAT genome dict: gene values must lie in [0, 1]")
        return g


_PARAM_ORDER = ("weight", "A", "B", "C", "D")


def _param_rank(key: str) -> tuple[int, str]:
    """Sort key giving the spec's column order: weight, A-D, then NODE_PARAMS order, then by name."""
    if key in _PARAM_ORDER:
        return (_PARAM_ORDER.index(key), key)
    if key in NODE_PARAMS:
        return (len(_PARAM_ORDER) + NODE_PARAMS.index(key), key)
    return (len(_PARAM_ORDER) + len(NODE_PARAMS), key)


def as_genome(g: Genome | Mapping) -> Genome:
    return g if isinstance(g, Genome) else Genome.from_dict(g)


# ----------------------------------------------------------------------------------------------------
# Innovation history


class InnovationHistory:
    """Global innovation numbers (thesis section 2.2.1), explicit and serializable.

    One counter numbers node genes and connection genes. :meth:`connection` returns the number
    registered for ``(pre, post)`` or registers a new one; :meth:`split` returns the node id created by an
    earlier split of the same connection (if the genome does not hold it yet) or a new one.

    Attributes:
        next_id: the next unused number (the thesis's global innovation pointer + 1).
        connections: ``(pre, post) -> innovation``.
        trainable: ``innovation -> trainable`` flag, fixed when the connection is first registered.
        splits: ``split connection innovation -> [node ids created by splitting it]``.
    """

    def __init__(self, next_id: int, connections: dict[tuple[int, int], int] | None = None,
                 trainable: dict[int, bool] | None = None, splits: dict[int, list[int]] | None = None):
        self.next_id = int(next_id)
        self.connections = dict(connections or {})
        self.trainable = dict(trainable or {})
        self.splits = {k: list(v) for k, v in (splits or {}).items()}

    @classmethod
    def initial(cls, spec: NeatSpec) -> InnovationHistory:
        """Ids ``0..I+H0-1`` for the initial nodes, then the candidate synapses in spec order."""
        h = cls(next_id=spec.n_initial_nodes)
        I = spec.n_inputs
        for s in spec.synapses:
            h.connection(s.pre, I + s.post, s.trainable)
        return h

    def connection(self, pre: int, post: int, trainable: bool) -> tuple[int, bool]:
        """Innovation number and trainable flag of synapse ``pre -> post`` (registered if new).

        Args:
            pre: presynaptic node id.
            post: postsynaptic node id.
            trainable: flag used only if the connection is new.
        """
        key = (int(pre), int(post))
        innov = self.connections.get(key)
        if innov is None:
            innov = self.next_id
            self.next_id += 1
            self.connections[key] = innov
            self.trainable[innov] = bool(trainable)
        return innov, self.trainable[innov]

    def split(self, conn_innov: int, genome_nodes: np.ndarray) -> int:
        """Node id for splitting connection ``conn_innov`` in a genome holding ``genome_nodes`` (sorted)."""
        ids = self.splits.setdefault(int(conn_innov), [])
        for nid in ids:
            pos = np.searchsorted(genome_nodes, nid)
            if pos >= genome_nodes.shape[0] or genome_nodes[pos] != nid:
                return nid
        nid = self.next_id
        self.next_id += 1
        ids.append(nid)
        return nid

    def to_dict(self) -> dict:
        """JSON-able dict (connections as ``[pre, post, innovation, trainable]`` rows)."""
        return {
            "next_id": self.next_id,
            "connections": [[a, b, i, self.trainable[i]] for (a, b), i in self.connections.items()],
            "splits": [[c, ids] for c, ids in self.splits.items()],
        }

    @classmethod
    def from_dict(cls, d: Mapping) -> InnovationHistory:
        """Inverse of :meth:`to_dict`."""
        conns = {(int(a), int(b)): int(i) for a, b, i, _ in d["connections"]}
        train = {int(i): bool(t) for _, _, i, t in d["connections"]}
        splits = {int(c): [int(x) for x in ids] for c, ids in d["splits"]}
        return cls(next_id=int(d["next_id"]), connections=conns, trainable=train, splits=splits)


# ----------------------------------------------------------------------------------------------------
# Drawing gene values


def _draw(spec: NeatSpec, key: str, n: int, rng: np.random.Generator, init: str, init_sigma: float = 0.1,
          zero_hebbian: bool = False) -> np.ndarray:
    """``(n,)`` normalized values of gene parameter ``key`` for new genes.

    ``"thesis"``: section 2.2 distributions in parameter space (weights, A-D, bias ~ N(0, init_sigma^2)
    with the thesis's ``init_sigma = 0.1``, gain ~ N(1, 0.05^2), tau ~ Rayleigh(0.7) s), mapped by
    Eq. 4.10 and clipped to ``[0, 1]``. ``"uniform"``: uniform in ``[0, 1]``. ``zero_hebbian``: A-D are
    the normalized 0 (clipped), with no draw.
    """
    kind = _kind_of(key)
    if zero_hebbian and kind == "hebbian":
        return np.full(n, float(np.clip(spec.normalize(kind, 0.0), 0.0, 1.0)))
    if init == "uniform":
        return rng.random(n)
    if kind == "tau":
        v = rng.rayleigh(_THESIS_TAU_RAYLEIGH, size=n)
    else:
        mu, sd = _THESIS_NORMAL[kind]
        if kind != "gain":
            sd = init_sigma
        v = rng.normal(mu, sd, size=n)
    return clip01(spec.normalize(kind, v))


def draw_genes(spec: NeatSpec, keys: tuple[str, ...], n: int, rng: np.random.Generator, init: str,
                init_sigma: float = 0.1, zero_hebbian: bool = False) -> np.ndarray:
    """``(n, len(keys))``: column by column, in ``keys`` order."""
    out = np.empty((n, len(keys)))
    for j, k in enumerate(keys):
        out[:, j] = _draw(spec, k, n, rng, init, init_sigma, zero_hebbian)
    return out


def draw_options(params: NeatParams) -> dict[str, Any]:
    """The drawing options of ``params`` (``init``, ``init_sigma``, ``zero_hebbian``)."""
    return {"init": params.init, "init_sigma": params.init_sigma,
            "zero_hebbian": params.hebbian_init == "zero"}


def init_genome(spec: NeatSpec, rng: np.random.Generator, init: str = "thesis",
                history: InnovationHistory | None = None, *, init_sigma: float = 0.1,
                zero_hebbian: bool = False) -> Genome:
    """An initial genome: the spec's minimal topology with drawn parameters (thesis section 2.2).

    Every initial genome has all the spec's neurons; candidate synapse ``s`` exists with probability
    ``s.p``. Draw order: one uniform per candidate synapse (existence, ``u < p``), then the connection
    parameters of the existing synapses column by column (``spec.conn_keys`` order), then the node
    parameters column by column (``spec.node_keys``). An ensemble-given value (``NeuronSpec.values``)
    replaces the drawn one (the draw is still made).

    Args:
        spec: the structure and bounds.
        rng: the only source of randomness.
        init: ``"thesis"`` or ``"uniform"`` (see :class:`NeatParams`).
        history: the run's history (its initial numbers are those of :meth:`InnovationHistory.initial`,
            which is built when ``None``).
        init_sigma, zero_hebbian: :attr:`NeatParams.init_sigma`, ``hebbian_init == "zero"``.
    """
    I, H0 = spec.n_inputs, spec.n_initial_neurons
    syn = spec.synapses
    exists = rng.random(len(syn)) < np.array([s.p for s in syn], dtype=np.float64)
    hist = history if history is not None else InnovationHistory.initial(spec)
    chosen = [s for s, e in zip(syn, exists, strict=True) if e]
    innov = np.array([hist.connections[(s.pre, I + s.post)] for s in chosen], dtype=np.int64)
    pre = np.array([s.pre for s in chosen], dtype=np.int64)
    post = np.array([I + s.post for s in chosen], dtype=np.int64)
    train = np.array([hist.trainable[i] for i in innov.tolist()], dtype=bool)
    conn_x = draw_genes(spec, spec.conn_keys, len(chosen), rng, init, init_sigma, zero_hebbian)
    node_x = draw_genes(spec, spec.node_keys, H0, rng, init, init_sigma)
    for k, n in enumerate(spec.neurons):
        for j, key in enumerate(spec.node_keys):
            for name, val in n.values:
                if name == key:
                    node_x[k, j] = float(np.clip(spec.normalize(key, val), 0.0, 1.0))
    order = np.argsort(innov, kind="stable")
    return Genome(
        node_id=np.arange(I, I + H0, dtype=np.int64),
        node_kind=np.array([KIND_CODES[n.kind] for n in spec.neurons], dtype=np.int8),
        node_act=np.array([n.activation for n in spec.neurons], dtype=np.int8),
        node_x=node_x,
        conn_innov=innov[order], conn_pre=pre[order], conn_post=post[order],
        conn_enabled=np.ones(len(chosen), dtype=bool), conn_trainable=train[order],
        conn_x=conn_x[order], node_keys=spec.node_keys, conn_keys=spec.conn_keys,
    )


# ----------------------------------------------------------------------------------------------------
# Phenotype


def compile_genome(genome: Genome | Mapping, spec: NeatSpec) -> NetworkParams:
    """Genotype -> phenotype: the CTRNN arrays of :class:`~neuro.network.NetworkParams` (thesis 4.3.2).

    Neurons are the genome's node genes in id order: the initial neurons first (ids ``I..I+H0-1``, so the
    output ensembles keep their indices), then the neurons added by NEAT in order of creation. Enabled
    connection genes become the synapse mask; ``plastic = enabled & trainable``. Gene values are mapped by
    Eq. 4.11; parameters that are not evolved take the neuron's ensemble value or ``spec.defaults``;
    Hebbian A-D are zero when not evolved and off the plastic synapses.

    Args:
        genome: a :class:`Genome` or its dict.
        spec: the spec the genome was built with.
    """
    g = as_genome(genome)
    if g.node_keys != spec.node_keys or g.conn_keys != spec.conn_keys:
        raise ValueError(f"genome parameters {g.node_keys}/{g.conn_keys} do not match the spec's "
                         f"{spec.node_keys}/{spec.conn_keys}")
    I, H = spec.n_inputs, g.n_nodes
    H0 = spec.n_initial_neurons
    if H < H0 or not np.array_equal(g.node_id[:H0], np.arange(I, I + H0)):
        raise ValueError("genome lacks initial neurons of the spec")

    def column(ids: np.ndarray) -> np.ndarray:
        return np.where(ids < I, ids, I + np.searchsorted(g.node_id, ids))

    en = g.conn_enabled
    rows = np.searchsorted(g.node_id, g.conn_post[en])
    cols = column(g.conn_pre[en])
    mask = np.zeros((H, I + H), dtype=bool)
    mask[rows, cols] = True
    plastic = np.zeros((H, I + H), dtype=bool)
    tr = g.conn_trainable[en]
    plastic[rows[tr], cols[tr]] = True
    W = np.zeros((H, I + H))
    xs = g.conn_x[en]
    W[rows, cols] = spec.denormalize("weight", xs[:, 0])
    abcd = np.zeros((4, H, I + H))
    if "A" in g.conn_keys:
        j0 = g.conn_keys.index("A")
        abcd[:, rows[tr], cols[tr]] = spec.denormalize("hebbian", xs[tr, j0:j0 + 4].T)
    d = spec._default_map
    vals = {k: np.full(H, d[k]) for k in NODE_PARAMS}
    for k, n in enumerate(spec.neurons):
        for name, v in n.values:
            vals[name][k] = v
    for j, key in enumerate(g.node_keys):
        vals[key] = spec.denormalize(key, g.node_x[:, j])
    params = NetworkParams(W=W, mask=mask, tau=vals["tau"], gain=vals["gain"], bias=vals["bias"],
                           activation=g.node_act.astype(np.int8), A=abcd[0], B=abcd[1], C=abcd[2], D=abcd[3],
                           plastic=plastic, n_inputs=I)
    return params


def clip01(x: np.ndarray) -> np.ndarray:
    """``clip(x, 0, 1)`` (the same values as ``np.clip``, without its overhead on small arrays)."""
    return np.minimum(np.maximum(x, 0.0), 1.0)
