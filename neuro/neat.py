"""NEAT, NeuroEvolution of Augmenting Topologies, as described in thesis section 2.2.

The pieces, each a plain function or a small class so that it can be tested alone:

* :class:`NeatSpec` - the frozen structure every genome starts from (inputs, initial neurons, candidate
  synapses) and the evolvable objects with their bounds (config ``populations.pX``: ``objects``,
  ``max_vals``, ``min_vals``; thesis section 3.1.5, Table 3.1, Table 4.1).
* :class:`NeatParams` - the frozen hyperparameters (config ``populations.pX.params``, Table 4.2 defaults).
* :class:`Genome` - node genes and connection genes as sorted columnar numpy arrays; every gene value is
  stored normalized in ``[0, 1]`` and mapped to network parameters by Eq. 4.11 in :func:`compile_genome`.
* :class:`InnovationHistory` - the explicit, serializable evolving state that hands out innovation
  numbers (section 2.2.1).
* Operators: :func:`init_genome`, :func:`mutate_parameters` (Eq. 2.10), :func:`mutate_add_connection`,
  :func:`mutate_add_node`, :func:`crossover` (section 2.2.2), :func:`distance` (Eq. 2.11),
  :func:`speciate` (section 2.2.3), :func:`offspring_counts` (Eq. 2.12), :func:`tournament_select`
  (Algorithm 1).
* :class:`NEAT` - the ask/tell :class:`neuro.strategy.Strategy` (registered as ``"NEAT"``);
  :meth:`NEAT.for_network` builds it for any input -> output problem (``NeatParams.paper()`` settings)
  and :meth:`NEAT.network` evaluates a genome on plain arrays (:mod:`neuro.networks`).

Speciation is compiled (:mod:`neuro._neat_kernels`, numba with numpy twins) on packed genomes
(:func:`pack_genomes`); :func:`distance` is the numpy reference of Eq. 2.11.

Innovation numbers: one global counter for node genes and connection genes (a node's id *is* its
innovation number). Inputs take ids ``0..I-1``, the initial neurons ``I..I+H0-1`` (so an initial node's id
is its column in ``x = [phi, u]``), and every candidate synapse of the spec is numbered next, in spec
order, whether or not it exists in a given genome. The history is global over the whole run (thesis
section 2.2.1: "every gene is also registered ... along the entire evolution"): a connection
``(pre, post)`` found again, in any genome and any generation, gets its registered number back, and the
split of connection ``c`` reuses the node id (and so the two connection numbers) of an earlier split of
``c``, unless the genome already holds that node (then the next registered one, or a new one).

Randomness only comes from the ``numpy.random.Generator`` passed in; see ``docs/neat.md`` for the draw
order and for the places where we read the thesis in a particular way.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, fields
from functools import cached_property
from typing import Any, ClassVar

import numpy as np

from neuro.checks import CheckError, Checks, did_you_mean
from neuro.network import ACT_SIGMOID, ACTIVATIONS, NetworkParams
from neuro.query import _denormalize, _normalize  # the Eq. 4.10-4.11 maps, shared with the ES genomes
from neuro.strategy import AskTellGuard, BestTracker, decode_state, encode_state

__all__ = [
    "NeatConfigError",
    "NeuronSpec",
    "SynapseSpec",
    "NeatSpec",
    "NeatParams",
    "Genome",
    "InnovationHistory",
    "Species",
    "TABLE_4_1_BOUNDS",
    "QUERY_KINDS",
    "init_genome",
    "compile_genome",
    "mutate_parameters",
    "mutate_add_connection",
    "mutate_add_node",
    "mutate",
    "crossover",
    "distance",
    "speciate",
    "adjusted_fitness",
    "offspring_counts",
    "tournament_select",
    "tournament_win_probability",
    "pack_genomes",
    "PAPER_PARAMS",
    "NEAT",
]

# ----------------------------------------------------------------------------------------------------
# Constants

KIND_INPUT = 0
KIND_HIDDEN = 1
KIND_MOTOR = 2
KIND_NAMES = {KIND_INPUT: "input", KIND_HIDDEN: "hidden", KIND_MOTOR: "motor"}
KIND_CODES = {v: k for k, v in KIND_NAMES.items()}
ACT_NAMES = {v: k for k, v in ACTIVATIONS.items()}

NODE_PARAMS = ("bias", "tau", "gain")
"""Node gene parameters, in column order (only the evolved ones are stored)."""
CONN_PARAMS = ("weight", "A", "B", "C", "D")
"""Connection gene parameters, in column order (only the evolved ones are stored)."""

QUERY_KINDS = {
    "synapses:weights:all": "weight",
    "neurons:bias:all": "bias",
    "neurons:tau:all": "tau",
    "neurons:gain:all": "gain",
    "learning_rule:params:all": "hebbian",
}
"""Table 3.1 queries NEAT evolves -> the parameter kind they select."""

_TABLE_3_1_OTHER = ("synapses:weights:sensory", "synapses:weights:hidden", "synapses:weights:motor",
                    "neurons:decoding:all")

TABLE_4_1_BOUNDS = {"weight": (-5.0, 5.0), "tau": (-0.8, 1.2), "bias": (-1.5, 1.5), "gain": (0.05, 5.0),
                    "hebbian": (-2.0, 2.0)}
"""Thesis Table 4.1 search-space bounds (tau: bounds of ``log10(tau / 2)``, Eq. 4.10-4.11)."""

# Thesis section 2.2 initial distributions, in the *parameter* (denormalized) space:
# weights, Hebbian parameters and biases ~ N(0, 0.1^2), gains ~ N(1, 0.05^2), tau ~ Rayleigh(0.7).
_THESIS_NORMAL = {"weight": (0.0, 0.1), "hebbian": (0.0, 0.1), "bias": (0.0, 0.1), "gain": (1.0, 0.05)}
_THESIS_TAU_RAYLEIGH = 0.7


class NeatConfigError(CheckError):
    """An invalid NEAT configuration. The message is one line starting with the JSON path."""


def _fail(path: str, msg: str) -> NeatConfigError:
    return NeatConfigError(f"{path}: {msg}")


_check = Checks(NeatConfigError)  # the shared validators (neuro.checks)


def _kind_of(key: str) -> str:
    """Parameter kind of a gene column: ``A``..``D`` share the ``hebbian`` bounds."""
    return "hebbian" if key in ("A", "B", "C", "D") else key


# ----------------------------------------------------------------------------------------------------
# Spec


@dataclass(frozen=True)
class NeuronSpec:
    """One initial neuron.

    Attributes:
        ensemble: name of its ensemble.
        kind: ``"hidden"`` or ``"motor"``.
        activation: ``ACT_SIGMOID`` or ``ACT_TANH``.
        values: ``((param, value), ...)`` parameter-space values given by the ensemble config (``tau`` in
            s, ``gain``, ``bias``). An evolved parameter starts from this value instead of being drawn; a
            parameter that is not evolved keeps it for the whole run.
    """

    ensemble: str
    kind: str
    activation: int
    values: tuple[tuple[str, float], ...] = ()


@dataclass(frozen=True)
class SynapseSpec:
    """One candidate synapse of the initial topology.

    Attributes:
        pre: presynaptic column in ``x = [phi, u]`` (input ``j`` -> ``j``, initial neuron ``k`` -> ``I + k``);
            it is also the presynaptic node id.
        post: postsynaptic initial neuron index ``k`` (node id ``I + k``).
        p: probability that it exists in an initial genome.
        trainable: whether the learning rule may change it.
    """

    pre: int
    post: int
    p: float = 1.0
    trainable: bool = True


@dataclass(frozen=True)
class NeatSpec:
    """The initial structure and the search space of a NEAT population.

    Attributes:
        n_inputs: ``I``, input nodes (node ids ``0..I-1``).
        neurons: the ``H0`` initial neurons (node ids ``I..I+H0-1``), in ensemble order.
        synapses: candidate synapses of the initial genomes.
        bounds: ``((kind, min, max), ...)`` for every evolved parameter kind, in config ``objects`` order;
            kinds are ``weight``, ``bias``, ``tau`` (bounds of ``log10(tau/2)``), ``gain``, ``hebbian``
            (A, B, C, D share one range). ``weight`` is required.
        defaults: ``((param, value), ...)`` parameter-space values of parameters that are neither evolved
            nor set by the neuron's ensemble (neurons added by NEAT use them too): ``bias``, ``tau`` (s),
            ``gain``.
        hidden_activation: activation code of neurons added by node mutation.
        new_synapse_trainable: ``trainable`` flag of synapses added by connection mutation (the split
            synapses of a node mutation inherit the flag of the split one).
        input_names: optional names of the inputs (the bias input excluded), for users' reference.
        bias_input: the last input is a constant 1 that :meth:`NEAT.network` supplies (the NEAT paper's
            bias node; :meth:`NEAT.for_network` with ``bias="input"``).
    """

    n_inputs: int
    neurons: tuple[NeuronSpec, ...]
    synapses: tuple[SynapseSpec, ...]
    bounds: tuple[tuple[str, float, float], ...]
    defaults: tuple[tuple[str, float], ...] = (("bias", 0.0), ("tau", 1.0), ("gain", 1.0))
    hidden_activation: int = ACT_SIGMOID
    new_synapse_trainable: bool = True
    input_names: tuple[str, ...] = ()
    bias_input: bool = False

    def __post_init__(self) -> None:
        if self.n_inputs < 1 or not self.neurons:
            raise NeatConfigError("NeatSpec: needs at least one input and one neuron")
        kinds = [b[0] for b in self.bounds]
        for kind, lo, hi in self.bounds:
            if kind not in TABLE_4_1_BOUNDS:
                raise NeatConfigError(f"NeatSpec.bounds: unknown parameter kind {kind!r}")
            if not lo < hi:
                raise NeatConfigError(f"NeatSpec.bounds: {kind} needs min < max, got [{lo}, {hi}]")
        if len(set(kinds)) != len(kinds):
            raise NeatConfigError(f"NeatSpec.bounds: duplicate kinds {kinds}")
        if "weight" not in kinds:
            raise NeatConfigError("NeatSpec.bounds: NEAT needs the synapse weights evolved "
                                  "('synapses:weights:all')")
        H0, I = len(self.neurons), self.n_inputs
        for s in self.synapses:
            if not (0 <= s.pre < I + H0 and 0 <= s.post < H0):
                raise NeatConfigError(f"NeatSpec.synapses: {s} is out of range (I={I}, H0={H0})")
        for n in self.neurons:
            if n.kind not in ("hidden", "motor"):
                raise NeatConfigError(f"NeatSpec.neurons: kind must be 'hidden' or 'motor', got {n.kind!r}")
            for name, _ in n.values:
                if name not in NODE_PARAMS:
                    raise NeatConfigError(f"NeatSpec.neurons: unknown neuron parameter {name!r}")

    # -- derived --------------------------------------------------------------------------------------

    @cached_property
    def bounds_map(self) -> dict[str, tuple[float, float]]:
        """``kind -> (min, max)`` of the evolved kinds."""
        return {k: (float(lo), float(hi)) for k, lo, hi in self.bounds}

    @cached_property
    def node_keys(self) -> tuple[str, ...]:
        """Evolved node parameters (columns of :attr:`Genome.node_x`)."""
        return tuple(k for k in NODE_PARAMS if k in self.bounds_map)

    @cached_property
    def conn_keys(self) -> tuple[str, ...]:
        """Evolved connection parameters (columns of :attr:`Genome.conn_x`)."""
        keys = ["weight"]
        if "hebbian" in self.bounds_map:
            keys += ["A", "B", "C", "D"]
        return tuple(keys)

    @property
    def n_initial_neurons(self) -> int:
        """``H0``."""
        return len(self.neurons)

    @property
    def n_initial_nodes(self) -> int:
        """``I + H0``: ids below this are inputs or initial neurons."""
        return self.n_inputs + len(self.neurons)

    @cached_property
    def _default_map(self) -> dict[str, float]:
        d = {"bias": 0.0, "tau": 1.0, "gain": 1.0}
        d.update({k: float(v) for k, v in self.defaults})
        return d

    def normalize(self, kind: str, value: np.ndarray | float) -> np.ndarray:
        """Eq. 4.10: parameter space -> ``[0, 1]`` (not clipped). ``kind`` as in :attr:`bounds`."""
        lo, hi = self.bounds_map[kind]
        return _normalize(np.asarray(value, dtype=np.float64), lo, hi, kind == "tau")

    def denormalize(self, kind: str, x: np.ndarray | float) -> np.ndarray:
        """Eq. 4.11: ``[0, 1]`` -> parameter space; linear, except ``tau = 2 * 10**(x (max - min) + min)``."""
        lo, hi = self.bounds_map[kind]
        return _denormalize(np.asarray(x, dtype=np.float64), lo, hi, kind == "tau")

    # -- construction ---------------------------------------------------------------------------------

    @staticmethod
    def parse_objects(population_cfg: Mapping, path: str = "algorithm.populations.p1"
                      ) -> tuple[tuple[str, float, float], ...]:
        """Read ``objects``, ``max_vals``, ``min_vals`` of a ``populations`` entry into :attr:`bounds`.

        Raises:
            NeatConfigError: unknown or unsupported query, length mismatch, ``min >= max``, duplicates.
        """
        if not isinstance(population_cfg, Mapping):
            raise _fail(path, f"expected an object, got {population_cfg!r}")
        for key in ("objects", "max_vals", "min_vals"):
            if key not in population_cfg:
                raise _fail(f"{path}.{key}", "missing required key")
        objs, maxs, mins = population_cfg["objects"], population_cfg["max_vals"], population_cfg["min_vals"]
        for key, val in (("objects", objs), ("max_vals", maxs), ("min_vals", mins)):
            if not isinstance(val, (list, tuple)):
                raise _fail(f"{path}.{key}", f"expected a list, got {val!r}")
        if not len(objs) == len(maxs) == len(mins):
            raise _fail(path, f"objects, max_vals and min_vals need equal lengths, got "
                              f"{len(objs)}, {len(maxs)}, {len(mins)}")
        out = []
        for i, (q, hi, lo) in enumerate(zip(objs, maxs, mins, strict=True)):
            p = f"{path}.objects[{i}]"
            if q in _TABLE_3_1_OTHER or (isinstance(q, str) and q.startswith("synapses:weights:")
                                         and q not in QUERY_KINDS):
                raise _fail(p, f"query {q!r} is not supported by NEAT, which evolves every gene of a kind; "
                               f"use one of {list(QUERY_KINDS)}")
            if q not in QUERY_KINDS:
                raise _fail(p, f"unknown query {q!r}{did_you_mean(q, QUERY_KINDS)}")
            for name, v in (("max_vals", hi), ("min_vals", lo)):
                if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                    raise _fail(f"{path}.{name}[{i}]", f"expected a finite number, got {v!r}")
            if not lo < hi:
                raise _fail(f"{path}.min_vals[{i}]", f"expected min < max for {q!r}, got [{lo}, {hi}]")
            out.append((QUERY_KINDS[q], float(lo), float(hi)))
        kinds = [k for k, _, _ in out]
        dup = {k for k in kinds if kinds.count(k) > 1}
        if dup:
            raise _fail(f"{path}.objects", f"parameter kind(s) {sorted(dup)} selected twice")
        if "weight" not in kinds:
            raise _fail(f"{path}.objects", "NEAT needs 'synapses:weights:all' among the objects")
        return tuple(out)

    @classmethod
    def from_topology(cls, topology: Any, population_cfg: Mapping, path: str = "algorithm.populations.p1",
                      **kwargs: Any) -> NeatSpec:
        """Build the spec from a :class:`neuro.topology.Topology` and one ``populations`` entry.

        Neurons come from the topology's ensembles (ensemble ``tau``/``gain``/``bias`` become
        :attr:`NeuronSpec.values`), candidate synapses from ``Topology.candidate_synapses()``, bounds
        from ``objects``/``max_vals``/``min_vals``. Added synapses are trainable iff the learning rule is on.

        Args:
            topology: a ``neuro.topology.Topology``.
            population_cfg: e.g. ``cfg["algorithm"]["populations"]["p1"]``.
            path: JSON path for error messages.
            **kwargs: overrides of the other fields (``defaults``, ``hidden_activation``, ...).
        """
        neurons = []
        for e in topology.ensembles:
            vals = tuple((k, float(v)) for k, v in (("bias", e.bias), ("tau", e.tau), ("gain", e.gain))
                         if v is not None)
            neurons.extend(NeuronSpec(ensemble=e.name, kind="motor" if e.is_motor else "hidden",
                                      activation=ACTIVATIONS[e.activation], values=vals) for _ in range(e.n))
        synapses = tuple(SynapseSpec(pre=c.pre_column, post=c.post_neuron, p=float(c.p),
                                     trainable=bool(c.trainable)) for c in topology.candidate_synapses())
        kw: dict[str, Any] = {"new_synapse_trainable": bool(topology.learning_rule.enabled)}
        kw.update(kwargs)
        return cls(n_inputs=topology.n_inputs, neurons=tuple(neurons), synapses=synapses,
                   bounds=cls.parse_objects(population_cfg, path), **kw)

    def to_dict(self) -> dict:
        """JSON-able dict (inverse :meth:`from_dict`)."""
        return {
            "n_inputs": self.n_inputs,
            "neurons": [{"ensemble": n.ensemble, "kind": n.kind, "activation": ACT_NAMES[n.activation],
                         "values": {k: v for k, v in n.values}} for n in self.neurons],
            "synapses": [[s.pre, s.post, s.p, s.trainable] for s in self.synapses],
            "bounds": [[k, lo, hi] for k, lo, hi in self.bounds],
            "defaults": {k: v for k, v in self.defaults},
            "hidden_activation": ACT_NAMES[self.hidden_activation],
            "new_synapse_trainable": self.new_synapse_trainable,
            "input_names": list(self.input_names),
            "bias_input": self.bias_input,
        }

    @classmethod
    def from_dict(cls, d: Mapping) -> NeatSpec:
        """Inverse of :meth:`to_dict`."""
        return cls(
            n_inputs=int(d["n_inputs"]),
            neurons=tuple(NeuronSpec(ensemble=n["ensemble"], kind=n["kind"],
                                     activation=ACTIVATIONS[n["activation"]],
                                     values=tuple((k, float(v)) for k, v in n["values"].items()))
                          for n in d["neurons"]),
            synapses=tuple(SynapseSpec(pre=int(a), post=int(b), p=float(p), trainable=bool(t))
                           for a, b, p, t in d["synapses"]),
            bounds=tuple((str(k), float(lo), float(hi)) for k, lo, hi in d["bounds"]),
            defaults=tuple((str(k), float(v)) for k, v in d["defaults"].items()),
            hidden_activation=ACTIVATIONS[d["hidden_activation"]],
            new_synapse_trainable=bool(d["new_synapse_trainable"]),
            input_names=tuple(str(n) for n in d.get("input_names", ())),
            bias_input=bool(d.get("bias_input", False)),
        )


# ----------------------------------------------------------------------------------------------------
# Hyperparameters


PAPER_PARAMS: dict[str, Any] = {
    "population_size": 150,
    "p_weight_mut": 0.9,
    "p_param_genome": 0.8,
    "p_weight_replace": 0.1,
    "sigma_w": 0.1,
    "p_conn_mut": 0.1,
    "p_node_mut": 0.03,
    "compatib_thresh": 3.0,
    "target_species": 10,
    "compatib_step": 0.1,
    "c1": 1.0,
    "c2": 1.0,
    "c3": 2.0,
    "normalize_structure": False,
    "distance_genes": "connections",
    "species_elites": 1,
    "elite_min_size": 6,
    "selection": "truncation",
    "sel_fraction": 0.2,
    "p_mutate_only": 0.25,
    "p_interspecies": 0.001,
    "stagnation": 15,
    "init": "uniform",
    "recurrent": False,
    "reenable": True,
}
"""The settings of :meth:`NeatParams.paper` / :meth:`NEAT.for_network` (NEAT paper section 4 where it
gives a value; docs/neat.md gives the measurements behind the others)."""


@dataclass(frozen=True)
class NeatParams:
    """NEAT hyperparameters; defaults from thesis Table 4.2 (config keys in parentheses).

    Attributes:
        population_size: lambda (``algorithm.population_size``), 300.
        p_weight_mut: p_mw, probability that each gene parameter is perturbed (Eq. 2.10), 0.1.
        p_conn_mut: p_mc, probability that a genome gains a connection, 0.15.
        p_node_mut: p_mn, probability that a genome gains a node, 0.05 (the Appendix A file uses 0.02).
        sigma_w: sigma_w of Eq. 2.10, in the normalized space, 0.1.
        compatib_thresh: delta_t of the speciation, 0.3 (the Appendix A file uses 0.35).
        c1, c2, c3: Eq. 2.11 coefficients of excess, disjoint and parameter terms, 1, 1, 0.6.
        species_elites: E, elites per species copied untouched, 2.
        elite_min_size: only species with at least this many members keep elites; 0 (the thesis: every
            species). The NEAT paper copies the champion of species with more than five members (6).
        tournament_size: K of Algorithm 1 (not given in the thesis), 3.
        sel_fraction: n_sel / lambda_i, the share of each species selected as parents, 0.3.
        p_keep_disabled: probability that a gene disabled in either parent is disabled in the child, 0.75.
        init: ``"thesis"`` (section 2.2 distributions in parameter space, then Eq. 4.10) or ``"uniform"``
            (uniform in the normalized ``[0, 1]``) for drawn gene values.
        split_in_weight: parameter-space weight of the synapse into a new node (1, as in the NEAT paper),
            or ``None`` to draw it like a new synapse (N(0, 0.1^2), as thesis section 2.2.1 says).
        recurrent: connection mutation may add recurrent synapses and self-connections (the thesis);
            ``False`` keeps the graph acyclic (feed-forward benchmarks such as XOR).
        normalize_structure: divide ``E`` and ``D`` of Eq. 2.11 by the larger genome's gene count (the NEAT
            paper, and what the thesis's ``delta_t = 0.3`` was tuned with in the original code); ``False``
            is Eq. 2.11 as printed. See docs/neat.md: with Table 4.2's values the literal form splits a
            300-genome population into ~150 two-member species whose elites fill every place.
        encoding: ``"real"`` (the only one).

    Opt-in variants (issue 14; the defaults are the thesis's choices):

        selection: ``"tournament"`` (Algorithm 1, the thesis) or ``"truncation"`` (the original code: the
            parents are exactly the ``n_sel`` best members of the species).
        sigma_hebbian, p_hebbian_mut: sigma and per-value probability of Eq. 2.10 for the Hebbian A-D
            genes; ``None`` = ``sigma_w`` / ``p_weight_mut`` (the thesis: one sigma and rate for all genes).
        sigma_neuron, p_neuron_mut: the same for the neuron genes (bias, tau, gain).
        hebbian_init: ``"drawn"`` (the thesis: A-D drawn like the weights) or ``"zero"`` (A-D start at 0
            in parameter space, in initial genomes and in new synapses; a plastic synapse then starts
            without learning and mutation switches it on).
        init_sigma: standard deviation of the thesis's parameter-space initial normal of weights, A-D and
            biases, 0.1 (section 2.2; gains keep N(1, 0.05^2), tau Rayleigh(0.7)).

    Opt-in NEAT-paper mechanisms (Stanley & Miikkulainen 2002; not in the thesis, off by default):

        target_species: if > 0, ``delta_t`` is adjusted after every speciation by ``compatib_step`` towards
            this number of species (up if there are more, down if fewer, never below ``compatib_step``);
            the current value is part of the strategy state.
        compatib_step: the adjustment step of ``delta_t``, 0.1.
        stagnation: if > 0, a species whose best fitness has not improved for this many generations gets
            no offspring (unless it holds the best genome of the generation); the paper uses 15.
        p_mutate_only: share of children made by mutating one selected parent without crossover (paper
            0.25).
        p_interspecies: probability that a crossover's second parent is drawn from the whole population
            instead of the species (paper 0.001; the thesis forbids interspecies mating).
        p_param_genome: probability that a child's parameters are mutated at all (paper 0.8); then each
            value with ``p_weight_mut`` etc.; 1 (the thesis: every child).
        p_weight_replace: probability that a mutated value is replaced by a uniform draw in ``[0, 1]``
            instead of perturbed (paper 0.1); 0.
        distance_genes: ``"all"`` (the thesis: node and connection genes count in E, D and theta) or
            ``"connections"`` (the NEAT paper: connection genes only).
        reenable: connection mutation may draw a pair whose gene is disabled and re-enables it
            (neat-python's rule; the thesis adds only new pairs, so a disabled gene comes back only
            through crossover's 25 %).
    """

    population_size: int = 300
    p_weight_mut: float = 0.1
    p_conn_mut: float = 0.15
    p_node_mut: float = 0.05
    sigma_w: float = 0.1
    compatib_thresh: float = 0.3
    c1: float = 1.0
    c2: float = 1.0
    c3: float = 0.6
    species_elites: int = 2
    elite_min_size: int = 0
    tournament_size: int = 3
    sel_fraction: float = 0.3
    p_keep_disabled: float = 0.75
    init: str = "thesis"
    split_in_weight: float | None = 1.0
    recurrent: bool = True
    normalize_structure: bool = False
    encoding: str = "real"
    selection: str = "tournament"
    sigma_hebbian: float | None = None
    p_hebbian_mut: float | None = None
    sigma_neuron: float | None = None
    p_neuron_mut: float | None = None
    hebbian_init: str = "drawn"
    init_sigma: float = 0.1
    target_species: int = 0
    compatib_step: float = 0.1
    stagnation: int = 0
    p_mutate_only: float = 0.0
    p_interspecies: float = 0.0
    p_param_genome: float = 1.0
    p_weight_replace: float = 0.0
    distance_genes: str = "all"
    reenable: bool = False

    _PROBS: ClassVar[tuple[str, ...]] = ("p_weight_mut", "p_conn_mut", "p_node_mut", "sel_fraction",
                                         "p_keep_disabled", "p_mutate_only", "p_interspecies",
                                         "p_param_genome", "p_weight_replace")
    _OPT_PROBS: ClassVar[tuple[str, ...]] = ("p_hebbian_mut", "p_neuron_mut")
    _OPT_FLOATS: ClassVar[tuple[str, ...]] = ("split_in_weight", "sigma_hebbian", "sigma_neuron",
                                              "p_hebbian_mut", "p_neuron_mut")
    _INTS: ClassVar[tuple[str, ...]] = ("population_size", "species_elites", "elite_min_size",
                                        "tournament_size", "target_species", "stagnation")
    _CHOICES: ClassVar[dict[str, tuple[str, ...]]] = {
        "init": ("thesis", "uniform"), "encoding": ("real",), "selection": ("tournament", "truncation"),
        "hebbian_init": ("drawn", "zero"), "distance_genes": ("all", "connections")}
    _BOOLS: ClassVar[tuple[str, ...]] = ("recurrent", "normalize_structure", "reenable")

    def __post_init__(self) -> None:
        self._validate("NeatParams")

    def _validate(self, path: str) -> None:
        for name in self._PROBS:
            v = getattr(self, name)
            if not 0.0 <= v <= 1.0:
                raise _fail(f"{path}.{name}", f"expected a probability in [0, 1], got {v!r}")
        if self.sel_fraction <= 0:
            raise _fail(f"{path}.sel_fraction", f"expected > 0, got {self.sel_fraction!r}")
        for name in self._OPT_PROBS:
            v = getattr(self, name)
            if v is not None and not 0.0 <= v <= 1.0:
                raise _fail(f"{path}.{name}", f"expected a probability in [0, 1] or null, got {v!r}")
        for name in ("sigma_w", "c1", "c2", "c3", "compatib_thresh", "init_sigma", "compatib_step",
                     "sigma_hebbian", "sigma_neuron"):
            v = getattr(self, name)
            if v is not None and v < 0:
                raise _fail(f"{path}.{name}", f"expected >= 0, got {v!r}")
        for name in ("target_species", "stagnation"):
            if getattr(self, name) < 0:
                raise _fail(f"{path}.{name}", f"expected >= 0, got {getattr(self, name)!r}")
        if self.target_species > 0 and self.compatib_step <= 0:
            raise _fail(f"{path}.compatib_step", "expected > 0 when target_species is set")
        if self.population_size < 1:
            raise _fail(f"{path}.population_size", f"expected >= 1, got {self.population_size!r}")
        if self.tournament_size < 1:
            raise _fail(f"{path}.tournament_size", f"expected >= 1, got {self.tournament_size!r}")
        for name in ("species_elites", "elite_min_size"):
            if getattr(self, name) < 0:
                raise _fail(f"{path}.{name}", f"expected >= 0, got {getattr(self, name)!r}")
        for name, choices in self._CHOICES.items():
            _check.choice(getattr(self, name), f"{path}.{name}", choices)

    @classmethod
    def from_config(cls, params: Mapping | None, population_size: int | None = None,
                    path: str = "algorithm.populations.p1.params") -> NeatParams:
        """Strictly parse a ``populations.pX.params`` object (unknown keys are errors).

        Args:
            params: the config object (``None`` -> all defaults).
            population_size: lambda (from ``algorithm.population_size``); overrides a ``population_size``
                key in ``params``.
            path: JSON path for error messages.
        """
        names = [f.name for f in fields(cls)]
        params = _check.keys({} if params is None else params, path, names)
        kw: dict[str, Any] = {}
        for key, val in params.items():
            p = f"{path}.{key}"
            if key in cls._CHOICES:
                val = _check.string(val, p, nonempty=False)
            elif key in cls._BOOLS:
                val = _check.boolean(val, p)
            elif not (key in cls._OPT_FLOATS and val is None):
                val = _check.num(val, p, integer=key in cls._INTS)
            kw[key] = val
        if population_size is not None:
            kw["population_size"] = int(population_size)
        try:
            return cls(**kw)
        except NeatConfigError as exc:
            raise NeatConfigError(str(exc).replace("NeatParams", path, 1)) from None

    def to_dict(self) -> dict:
        """JSON-able dict of every field."""
        return {f.name: getattr(self, f.name) for f in fields(self)}

    @classmethod
    def paper(cls, **overrides: Any) -> NeatParams:
        """NEAT-paper-style settings for general problems (XOR, pole balancing; docs/neat.md).

        Speciation adjusted to ~10 species, stagnation 15, 25 % mutation-only children, champions of
        species of more than five members, truncation to the best 20 %, weight mutation of 80 % of the
        children with 10 % replacements, E/D over connection genes, connection mutation that re-enables
        disabled genes, a feed-forward graph. Keyword arguments override any field.
        """
        base: dict[str, Any] = dict(PAPER_PARAMS)
        base.update(overrides)
        return cls(**base)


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


def _as_genome(g: Genome | Mapping) -> Genome:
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
    return _clip01(spec.normalize(kind, v))


def _draw_block(spec: NeatSpec, keys: tuple[str, ...], n: int, rng: np.random.Generator, init: str,
                init_sigma: float = 0.1, zero_hebbian: bool = False) -> np.ndarray:
    """``(n, len(keys))``: column by column, in ``keys`` order."""
    out = np.empty((n, len(keys)))
    for j, k in enumerate(keys):
        out[:, j] = _draw(spec, k, n, rng, init, init_sigma, zero_hebbian)
    return out


def _init_kw(params: NeatParams) -> dict[str, Any]:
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
    conn_x = _draw_block(spec, spec.conn_keys, len(chosen), rng, init, init_sigma, zero_hebbian)
    node_x = _draw_block(spec, spec.node_keys, H0, rng, init, init_sigma)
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
    g = _as_genome(genome)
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
            nflat[iu] = _clip01(nflat[iu] + z[:nn])
            cflat[ic] = _clip01(cflat[ic] + z[nn:])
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
        nflat[iu] = _clip01(new)
    if nc:
        sig = np.broadcast_to(Sc, g.conn_x.shape).reshape(-1)[ic] if isinstance(Sc, np.ndarray) else Sc
        new = cflat[ic] + sig * rng.standard_normal(nc)
        if rc is not None and rc.any():
            new[rc] = rng.random(int(np.count_nonzero(rc)))
        cflat[ic] = _clip01(new)
    _touch(g)
    return nn + nc


def _clip01(x: np.ndarray) -> np.ndarray:
    """``clip(x, 0, 1)`` (the same values as ``np.clip``, without its overhead on small arrays)."""
    return np.minimum(np.maximum(x, 0.0), 1.0)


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
    x = _draw_block(spec, g.conn_keys, 1, rng, init, init_sigma, zero_hebbian)[0]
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
    node_x = _draw_block(spec, g.node_keys, 1, rng, init, init_sigma)[0]
    in_x = _draw_block(spec, g.conn_keys, 1, rng, init, init_sigma, zero_hebbian)[0]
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
    kw = _init_kw(params)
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
    i_f, i_o = _match(fit.node_id, oth.node_id)
    c_f, c_o = _match(fit.conn_innov, oth.conn_innov)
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


# ----------------------------------------------------------------------------------------------------
# Speciation (thesis section 2.2.3)


def _match(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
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


def _max_innov(g: Genome) -> int:
    m = int(g.node_id[-1]) if g.n_nodes else -1
    return max(m, int(g.conn_innov[-1])) if g.n_connections else m


def distance(g1: Genome, g2: Genome, c1: float, c2: float, c3: float, normalize: bool = False,
             genes: str = "all") -> float:
    """Compatibility distance, Eq. 2.11: ``delta = c1 E + c2 D + c3 (1/d_c) ||theta1 - theta2||_1``.

    ``E`` and ``D`` count excess and disjoint genes, node genes and connection genes alike (one
    innovation counter; input nodes are shared by all genomes and not counted). A gene is excess if its
    number is above the other genome's largest number, else disjoint. ``theta1, theta2`` gather the
    normalized parameters of the matching genes (node parameters, connection weights and, on trainable
    synapses, A-D), and ``d_c`` is their count (the dimension of theta), so the last term is the mean
    absolute difference in ``[0, 1]``; it is 0 when nothing is shared.

    With ``normalize=True`` (not Eq. 2.11; the NEAT paper and the original code) ``E`` and ``D`` are
    divided by ``N``, the gene count of the larger genome. ``genes="connections"`` (the NEAT paper) leaves
    the node genes out of ``E``, ``D``, theta and ``N``.

    This is the plain-numpy reference; :func:`speciate` runs the compiled
    :func:`neuro._neat_kernels.block_distance` (tested equal).
    """
    if genes == "connections":
        g1, g2 = _without_nodes(g1), _without_nodes(g2)
    n1, n2 = _match(g1.node_id, g2.node_id)
    k1, k2 = _match(g1.conn_innov, g2.conn_innov)
    common = n1.size + k1.size
    unmatched = (g1.n_nodes + g1.n_connections - common) + (g2.n_nodes + g2.n_connections - common)
    m = min(_max_innov(g1), _max_innov(g2))
    E = int(np.count_nonzero(g1.node_id > m) + np.count_nonzero(g1.conn_innov > m)
            + np.count_nonzero(g2.node_id > m) + np.count_nonzero(g2.conn_innov > m))
    D = unmatched - E
    total = float(np.abs(g1.node_x[n1] - g2.node_x[n2]).sum())
    dc = n1.size * g1.node_x.shape[1]
    if k1.size:
        dx = np.abs(g1.conn_x[k1] - g2.conn_x[k2])
        if dx.shape[1] > 1:
            tr = g1.conn_trainable[k1]
            total += float(dx[:, 0].sum() + dx[tr, 1:].sum())
            dc += k1.size + 4 * int(tr.sum())
        else:
            total += float(dx.sum())
            dc += k1.size
    term = total / dc if dc else 0.0
    if normalize:
        N = max(g1.n_nodes + g1.n_connections, g2.n_nodes + g2.n_connections, 1)
        return (c1 * E + c2 * D) / N + c3 * term
    return c1 * E + c2 * D + c3 * term


def _without_nodes(g: Genome) -> Genome:
    z = np.zeros(0, dtype=np.int64)
    return Genome(z, z.astype(np.int8), z.astype(np.int8), np.zeros((0, g.node_x.shape[1])), g.conn_innov,
                  g.conn_pre, g.conn_post, g.conn_enabled, g.conn_trainable, g.conn_x, g.node_keys,
                  g.conn_keys)


@dataclass(eq=False)
class Species:
    """One niche (section 2.2.3).

    Attributes:
        id: unique species number (never reused).
        representative: the genome distances to the niche are measured from.
        members: indices into the current population.
        born: generation it appeared in.
    """

    id: int
    representative: Genome
    members: list[int]
    born: int = 0
    best_fitness: float = -math.inf
    last_improved: int = 0

    def to_dict(self) -> dict:
        """JSON-able dict."""
        return {"id": self.id, "representative": self.representative.to_dict(),
                "members": list(self.members), "born": self.born,
                "best_fitness": self.best_fitness, "last_improved": self.last_improved}

    @classmethod
    def from_dict(cls, d: Mapping) -> Species:
        """Inverse of :meth:`to_dict` (states written before stagnation tracking load too)."""
        return cls(id=int(d["id"]), representative=Genome.from_dict(d["representative"]),
                   members=[int(i) for i in d["members"]], born=int(d["born"]),
                   best_fitness=float(d.get("best_fitness", -math.inf)),
                   last_improved=int(d.get("last_improved", d["born"])))


def pack_genomes(genomes: Sequence[Genome], genes: str = "all"
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Pack genomes for the speciation kernels (:mod:`neuro._neat_kernels`): ``(keys, vals, cells, offs)``.

    Genome ``b`` is block ``offs[b]:offs[b + 1]``: its gene innovation numbers ascending (node ids and
    connection innovations; only connections with ``genes="connections"``), their normalized parameters
    ``(T, P)`` and the number of leading parameters that count in Eq. 2.11's theta (node genes: all;
    connections: the weight, plus A-D on trainable synapses). Each genome's block is cached on it.
    """
    blocks = []
    for g in genomes:
        b = g.__dict__.get("_packed")
        if b is None or b[0] != genes:
            b = (genes,) + _pack_one(g, genes)
            g.__dict__["_packed"] = b
        blocks.append(b)
    P = max([1] + [b[2].shape[1] for b in blocks])
    sizes = np.array([b[1].shape[0] for b in blocks], dtype=np.int64)
    offs = np.zeros(len(blocks) + 1, dtype=np.int64)
    np.cumsum(sizes, out=offs[1:])
    T = int(offs[-1])
    keys = np.empty(T, dtype=np.int64)
    vals = np.zeros((T, P))
    cells = np.empty(T, dtype=np.int64)
    for b, (_, k, v, c) in zip(range(len(blocks)), blocks, strict=True):
        a0, a1 = offs[b], offs[b + 1]
        keys[a0:a1] = k
        vals[a0:a1, :v.shape[1]] = v
        cells[a0:a1] = c
    return keys, vals, cells, offs


def _pack_one(g: Genome, genes: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    Pn, Pc = g.node_x.shape[1], g.conn_x.shape[1]
    c_cells = np.ones(g.n_connections, dtype=np.int64)
    if Pc > 1:
        c_cells += 4 * g.conn_trainable.astype(np.int64)
    if genes == "connections":
        return g.conn_innov.copy(), g.conn_x.copy(), c_cells
    P = max(Pn, Pc, 1)
    keys = np.concatenate([g.node_id, g.conn_innov])
    vals = np.zeros((keys.size, P))
    vals[:g.n_nodes, :Pn] = g.node_x
    vals[g.n_nodes:, :Pc] = g.conn_x
    cells = np.concatenate([np.full(g.n_nodes, Pn, dtype=np.int64), c_cells])
    order = np.argsort(keys, kind="stable")
    return keys[order], vals[order], cells[order]


def speciate(population: Sequence[Genome], species: Sequence[Species], params: NeatParams,
             next_id: int, generation: int = 0, *, threshold: float | None = None,
             use_numba: bool = True) -> tuple[list[Species], int]:
    """Assign every genome to a niche (section 2.2.3 steps i-iv); deterministic (no randomness).

    (i) distances (Eq. 2.11) to the representatives of the existing species, in species order, and of the
    species created earlier in this pass; (ii) the genome joins the nearest one if that distance is below
    ``compatib_thresh`` (first of equals), else founds a new species as its representative; (iii) each
    surviving old species takes as new representative the member nearest to its previous one (first of
    equals); (iv) species left without members are extinct and dropped.

    Compiled: the genomes are packed (:func:`pack_genomes`) and the pass runs in
    :func:`neuro._neat_kernels.assign_species` (``use_numba=False``: its numpy twin).

    Args:
        threshold: ``delta_t`` to use instead of ``params.compatib_thresh`` (the adjusted one).

    Returns:
        ``(species, next_id)``: the non-empty species, old ones first in their order then new ones, and
        the next unused species id.
    """
    from neuro import _neat_kernels as K

    thr = params.compatib_thresh if threshold is None else float(threshold)
    reps = [s.representative for s in species]
    keys, vals, cells, offs = pack_genomes(list(reps) + list(population), params.distance_genes)
    N, R = len(population), len(reps)
    assign = np.zeros(N, dtype=np.int64)
    new_rep = np.zeros(R, dtype=np.int64)
    fn = K.assign_species if use_numba else K.assign_species_ref
    n_new = int(fn(keys, vals, cells, offs, R, float(params.c1), float(params.c2), float(params.c3), thr,
                   bool(params.normalize_structure), assign, new_rep))
    members: list[list[int]] = [[] for _ in range(R + n_new)]
    for i, k in enumerate(assign.tolist()):
        members[k].append(i)
    out = []
    for k, s in enumerate(species):
        if members[k]:
            out.append(Species(id=s.id, representative=population[int(new_rep[k])], members=members[k],
                               born=s.born, best_fitness=s.best_fitness, last_improved=s.last_improved))
    for k in range(R, R + n_new):
        out.append(Species(id=next_id, representative=population[members[k][0]], members=members[k],
                           born=generation, last_improved=generation))
        next_id += 1
    return out, next_id


# ----------------------------------------------------------------------------------------------------
# Offspring allocation and selection


def adjusted_fitness(fitness: np.ndarray) -> np.ndarray:
    """Non-negative fitness for Eq. 2.12: NaN/inf become the lowest value; a negative minimum is shifted to 0.

    ``f_adj = where(finite, f, lo) - lo`` with ``lo = min(0, min of the finite values)`` (0 if none is
    finite). Positive fitness (the thesis's fitness functions) is left unchanged.
    """
    f = np.asarray(fitness, dtype=np.float64)
    ok = np.isfinite(f)
    lo = min(0.0, float(f[ok].min())) if ok.any() else 0.0
    return np.where(ok, f, lo) - lo


def offspring_counts(mean_fitness: np.ndarray, population_size: int) -> np.ndarray:
    """Offspring per species, Eq. 2.12: ``n_off,i = floor(F_i / F_tot * lambda)``.

    ``F_i`` is the mean (adjusted, non-negative) fitness of species ``i``, i.e. the sum of its members'
    explicitly shared fitness (NEAT paper), and ``F_tot = sum_i F_i`` is the sum of the shared fitness of
    the whole population, so the shares add up to lambda. The ``lambda - sum floor(...)`` places left by
    the floors go one each to the species with the largest fractional parts (ties: lower index first).
    If ``F_tot = 0`` every species gets the same share.

    Args:
        mean_fitness: ``(S,)`` non-negative species means.
        population_size: lambda.

    Returns:
        ``(S,)`` int64 summing to ``population_size``.
    """
    F = np.asarray(mean_fitness, dtype=np.float64)
    S = F.shape[0]
    if S == 0:
        return np.zeros(0, dtype=np.int64)
    tot = float(F.sum())
    share = (F / tot if tot > 0 else np.full(S, 1.0 / S)) * population_size
    n = np.floor(share).astype(np.int64)
    rest = population_size - int(n.sum())
    if rest > 0:
        frac = share - n
        n[np.argsort(-frac, kind="stable")[:rest]] += 1
    return n


def tournament_select(fitness: np.ndarray, k: int, n_winners: int, rng: np.random.Generator) -> np.ndarray:
    """Tournament selection, Algorithm 1: ``n_winners`` tournaments of ``min(k, n)`` distinct individuals.

    Each tournament draws its members uniformly without replacement (one ``rng.choice(n, k,
    replace=False)`` call per tournament); the winner is the fittest (NaN lowest; among equals the one drawn
    first). Winners may repeat across tournaments.

    Args:
        fitness: ``(n,)`` fitness of the candidates.
        k: tournament size K.
        n_winners: mu, the number of tournaments.
        rng: the only source of randomness.

    Returns:
        ``(n_winners,)`` int64 indices into ``fitness``.
    """
    f = np.asarray(fitness, dtype=np.float64)
    f = np.where(np.isnan(f), -np.inf, f)
    n = f.shape[0]
    kk = min(int(k), n)
    out = np.empty(n_winners, dtype=np.int64)
    for t in range(n_winners):
        T = rng.choice(n, size=kk, replace=False)
        out[t] = T[int(np.argmax(f[T]))]
    return out


def tournament_win_probability(n: int, k: int) -> np.ndarray:
    """``(n,)`` probability that the rank-``r`` individual (0 = best, distinct fitness) wins a tournament of
    ``k`` distinct members drawn from ``n``: ``C(n - 1 - r, k - 1) / C(n, k)``."""
    k = min(k, n)
    return np.array([math.comb(n - 1 - r, k - 1) / math.comb(n, k) for r in range(n)])


# ----------------------------------------------------------------------------------------------------
# Strategy


class NEAT:
    """NEAT as an ask/tell :class:`neuro.strategy.Strategy` (thesis section 2.2, Fig. 2.2).

    ``ask(rng)`` returns the population as genome dicts (:meth:`Genome.to_dict`, JSON-able; turn one
    into a network with :meth:`decode`). The first ask draws the initial population; every later ask
    first breeds the next generation from the fitness given to :meth:`tell`: offspring per species by
    Eq. 2.12, the ``E`` best of each species copied untouched, the rest by tournament selection
    (Algorithm 1) of ``n_sel = max(1, floor(sel_fraction * lambda_i))`` parents per species, crossover
    of two distinct selected parents (random mating) and mutation; then the new population is speciated
    (Eq. 2.11). All randomness comes from the ``rng`` of ``ask``.

    Example::

        neat = NEAT.from_topology(topology, cfg["algorithm"]["populations"]["p1"],
                                  population_size=cfg["algorithm"]["population_size"])
        genomes = neat.ask(rng)
        neat.tell([episode(neat.decode(g)) for g in genomes])

    Args:
        spec: the structure and bounds (or its dict).
        params: hyperparameters (or a dict of :class:`NeatParams` fields); defaults Table 4.2.
    """

    name: ClassVar[str] = "NEAT"

    def __init__(self, spec: NeatSpec | Mapping, params: NeatParams | Mapping | None = None) -> None:
        self.spec = spec if isinstance(spec, NeatSpec) else NeatSpec.from_dict(spec)
        if params is None:
            params = NeatParams()
        elif not isinstance(params, NeatParams):
            params = NeatParams.from_config(params, path="NEAT.params")
        self.params: NeatParams = params
        self.history = InnovationHistory.initial(self.spec)
        self.population: list[Genome] = []
        self.fitness: np.ndarray | None = None
        self.species: list[Species] = []
        self.next_species_id = 0
        self.generation = 0
        self.compatib_thresh = float(self.params.compatib_thresh)
        self._asked: dict[int, tuple[dict, Genome]] = {}  # id(dict of the last ask) -> (dict, genome)
        self._node_base: tuple[np.ndarray, np.ndarray] | None = None
        self._output_index = np.array([k for k, n in enumerate(self.spec.neurons) if n.kind == "motor"],
                                      dtype=np.int64)
        self._outputs_first = bool(np.array_equal(self._output_index, np.arange(self._output_index.size)))
        self._guard = AskTellGuard()
        self._best = BestTracker()

    @classmethod
    def from_topology(cls, topology: Any, population_cfg: Mapping, population_size: int | None = None,
                      path: str = "algorithm.populations.p1") -> NEAT:
        """Build from a ``neuro.topology.Topology`` and a ``populations`` entry of the config.

        Args:
            topology: the parsed topology.
            population_cfg: ``{"objects", "max_vals", "min_vals", "params"}``.
            population_size: ``algorithm.population_size`` (default: ``params.population_size`` or 300).
            path: JSON path for error messages.
        """
        spec = NeatSpec.from_topology(topology, population_cfg, path)
        params = NeatParams.from_config(population_cfg.get("params"), population_size, f"{path}.params")
        return cls(spec, params)

    @classmethod
    def for_network(cls, n_inputs: int, n_outputs: int, *, population_size: int = 150,
                    output_activation: str = "sigmoid", hidden_activation: str = "sigmoid",
                    gain: float = 4.9, weight_range: float = 8.0, bias: str = "gene",
                    recurrent: bool = False, input_names: Sequence[str] | None = None,
                    output_names: Sequence[str] | None = None, **params: Any) -> NEAT:
        """NEAT for a network of ``n_inputs`` inputs and ``n_outputs`` outputs, for any problem.

        The initial genomes connect every input (and the bias input) to every output, with no hidden
        neuron (the NEAT paper's minimal start); hidden neurons and synapses are added by evolution.
        Evaluate a genome of :meth:`ask` with ``neat.network(genome).activate(X)``. The hyperparameters
        are :meth:`NeatParams.paper` (tuned on XOR and pole balancing; docs/neat.md), overridable here.

        Args:
            n_inputs, n_outputs: sizes of the problem's input and output vectors.
            population_size: lambda.
            output_activation, hidden_activation: names from ``neuro.network.ACTIVATIONS`` (``sigmoid``,
                ``tanh``, ``identity``, ``relu``, ``sin``, ``gauss``, ``abs``, ``clamped``).
            gain: fixed gain ``g`` of every neuron, ``F(g (z + b))``; 4.9 with the sigmoid is the NEAT
                paper's steepened sigmoid.
            weight_range: weights are evolved in ``[-weight_range, weight_range]``.
            bias: ``"gene"`` (evolved neuron biases in the weight range; the default, measured better on
                XOR), ``"input"`` (a constant-1 input, the NEAT paper's), ``"both"`` or ``"none"``.
            recurrent: allow recurrent synapses (then evaluate with ``kind="recurrent"``).
            input_names, output_names: optional names (outputs become the neuron groups' names).
            **params: :class:`NeatParams` fields.

        Raises:
            NeatConfigError: bad sizes, unknown activation name, bias mode or parameter.
        """
        if int(n_inputs) < 1 or int(n_outputs) < 1:
            raise NeatConfigError(f"for_network: needs n_inputs >= 1 and n_outputs >= 1, got "
                                  f"{n_inputs}, {n_outputs}")
        for name, act in (("output_activation", output_activation), ("hidden_activation", hidden_activation)):
            _check.choice(act, f"for_network.{name}", ACTIVATIONS)
        if bias not in ("input", "gene", "both", "none"):
            raise NeatConfigError(f"for_network.bias: expected 'input', 'gene', 'both' or 'none', "
                                  f"got {bias!r}")
        if not weight_range > 0:
            raise NeatConfigError(f"for_network.weight_range: expected > 0, got {weight_range!r}")
        n_in, n_out = int(n_inputs), int(n_outputs)
        names_in = tuple(str(x) for x in (input_names or ()))
        names_out = tuple(str(x) for x in (output_names or [f"out{k}" for k in range(n_out)]))
        if (names_in and len(names_in) != n_in) or len(names_out) != n_out:
            raise NeatConfigError("for_network: input_names/output_names must have one name per input/output")
        bias_in = bias in ("input", "both")
        I = n_in + int(bias_in)
        wr = float(weight_range)
        bounds: tuple[tuple[str, float, float], ...] = (("weight", -wr, wr),)
        if bias in ("gene", "both"):
            bounds += (("bias", -float(weight_range), float(weight_range)),)
        spec = NeatSpec(
            n_inputs=I,
            neurons=tuple(NeuronSpec(ensemble=names_out[k], kind="motor",
                                     activation=ACTIVATIONS[output_activation],
                                     values=(("gain", float(gain)),)) for k in range(n_out)),
            synapses=tuple(SynapseSpec(pre=j, post=k, p=1.0, trainable=False)
                           for k in range(n_out) for j in range(I)),
            bounds=bounds,
            defaults=(("bias", 0.0), ("tau", 1.0), ("gain", float(gain))),
            hidden_activation=ACTIVATIONS[hidden_activation],
            new_synapse_trainable=False,
            input_names=names_in,
            bias_input=bias_in,
        )
        kw: dict[str, Any] = {"population_size": int(population_size), "recurrent": bool(recurrent)}
        kw.update(params)
        try:
            return cls(spec, NeatParams.paper(**kw))
        except TypeError as exc:
            raise NeatConfigError(f"for_network: {exc}") from None

    def network(self, genome: Genome | Mapping, kind: str = "auto", **kwargs: Any) -> Any:
        """A genome as a network on plain arrays (:mod:`neuro.networks`).

        Args:
            genome: a genome dict of :meth:`ask` (or :meth:`best`) or a :class:`Genome`.
            kind: ``"feedforward"``, ``"recurrent"`` or ``"auto"`` (feed-forward if the enabled synapses
                are acyclic, else recurrent).
            **kwargs: passed to :class:`~neuro.networks.RecurrentNetwork` (``dt``, ``discrete``).

        Returns:
            A :class:`~neuro.networks.FeedForwardNetwork` (``activate(X)``) or
            :class:`~neuro.networks.RecurrentNetwork` (``reset(n)``, ``step(X)``) whose outputs are the
            spec's output (motor) neurons in order and whose bias input, if any, is supplied.
        """
        from neuro.networks import FeedForwardNetwork, RecurrentNetwork, topological_order

        if kind not in ("auto", "feedforward", "recurrent"):
            raise ValueError(f"kind must be 'auto', 'feedforward' or 'recurrent', got {kind!r}")
        if isinstance(genome, Mapping):  # a dict of the last ask: its Genome is at hand
            hit = self._asked.get(id(genome))
            if hit is not None and hit[0] is genome:
                genome = hit[1]
        if kind != "recurrent" and not self.spec.conn_keys[1:] and "tau" not in self.spec.node_keys:
            ff = self._feedforward(_as_genome(genome))  # the fast path (no plasticity, no tau)
            if ff is not None:
                return ff
            if kind == "feedforward":
                raise ValueError("the genome has a recurrent connection; use kind='recurrent'")
        net = self.decode(genome)
        outs = self._output_index
        order = topological_order(net) if kind != "recurrent" else None
        if kind == "auto":
            kind = "feedforward" if order is not None else "recurrent"
        if kind == "feedforward":
            return FeedForwardNetwork(net, outs, self.spec.bias_input, order=order, validate=False)
        return RecurrentNetwork(net, outs, self.spec.bias_input, **kwargs)

    def _feedforward(self, g: Genome) -> Any:
        """:class:`~neuro.networks.FeedForwardNetwork` of ``g`` built directly from its genes (the same
        weights, gains and biases as :func:`compile_genome`), or ``None`` if its graph has a cycle."""
        from neuro._net_kernels import ff_compile
        from neuro.networks import FeedForwardNetwork

        spec = self.spec
        I, H = spec.n_inputs, g.n_nodes
        W = np.zeros((H, I + H))
        order = np.empty(H, dtype=np.int64)
        lo, hi = spec.bounds_map["weight"]
        if not ff_compile(g.node_id, g.conn_pre, g.conn_post, g.conn_enabled, g.conn_x[:, 0], lo, hi, I, W,
                          order):
            return None
        base = self._node_base
        if base is None or base[0].shape[0] < H:
            self._node_base = base = self._node_defaults(max(H, 16))
        gain, bias = base[0][:H].copy(), base[1][:H].copy()
        for j, key in enumerate(g.node_keys):
            v = spec.denormalize(key, g.node_x[:, j])
            if key == "gain":
                gain = v
            elif key == "bias":
                bias = v
        net = FeedForwardNetwork._from_arrays(W, gain, bias, g.node_act.astype(np.float64), order,
                                              self._output_index, spec.bias_input, I,
                                              outputs_first=self._outputs_first)
        return net

    def _node_defaults(self, n: int) -> tuple[np.ndarray, np.ndarray]:
        d = self.spec._default_map
        gain, bias = np.full(n, d["gain"]), np.full(n, d["bias"])
        for k, nrn in enumerate(self.spec.neurons):
            for name, v in nrn.values:
                if name == "gain":
                    gain[k] = v
                elif name == "bias":
                    bias[k] = v
        return gain, bias

    @property
    def population_size(self) -> int:
        """lambda."""
        return self.params.population_size

    def decode(self, genome: Genome | Mapping) -> NetworkParams:
        """Genome (or dict) -> :class:`~neuro.network.NetworkParams` (:func:`compile_genome`)."""
        return compile_genome(genome, self.spec)

    # -- ask / tell -----------------------------------------------------------------------------------

    def ask(self, rng: np.random.Generator) -> list[dict]:
        """The population to evaluate, as genome dicts (breeds a new generation after a :meth:`tell`)."""
        if self._guard.pending is not None:
            raise RuntimeError("ask() called twice without tell() in between")
        p = self.params
        if not self.population:
            self.population = [init_genome(self.spec, rng, p.init, self.history, init_sigma=p.init_sigma,
                                           zero_hebbian=p.hebbian_init == "zero")
                               for _ in range(p.population_size)]
        else:
            self.population = self._reproduce(rng)
        self.species, self.next_species_id = speciate(self.population, self.species, self.params,
                                                      self.next_species_id, self.generation,
                                                      threshold=self.compatib_thresh)
        if p.target_species > 0:  # the NEAT paper's adjustment of delta_t towards a species count
            n = len(self.species)
            if n > p.target_species:
                self.compatib_thresh += p.compatib_step
            elif n < p.target_species:
                self.compatib_thresh = max(p.compatib_step, self.compatib_thresh - p.compatib_step)
        self.fitness = None
        dicts = [g.to_dict() for g in self.population]
        self._asked = {id(d): (d, g) for d, g in zip(dicts, self.population, strict=True)}
        self._guard.asked(dicts)
        return dicts

    def tell(self, fitness: Sequence[float] | np.ndarray) -> None:
        """Fitness ``(pop,)`` of the last ask, maximised; NaN (or inf) = failed = lowest, never best."""
        f = np.array(fitness, dtype=np.float64).reshape(-1)
        dicts = self._guard.take(f.shape[0])
        f[~np.isfinite(f)] = -np.inf
        self.fitness = f
        self._best.update(dicts, f)
        for s in self.species:  # stagnation bookkeeping (used only when params.stagnation > 0)
            fmax = float(f[s.members].max())
            if fmax > s.best_fitness:
                s.best_fitness, s.last_improved = fmax, self.generation
        self.generation += 1

    def best(self) -> tuple[dict, float]:
        """``(genome dict, fitness)`` of the best genome told so far (never a failed one)."""
        return self._best.get()

    def offspring_per_species(self) -> np.ndarray:
        """``(S,)`` offspring of each species in the next generation (after a :meth:`tell`): Eq. 2.12 on
        the adjusted fitness, with stagnant species (``params.stagnation``) at a mean of 0 unless they
        hold the generation's best genome."""
        p, f = self.params, self.fitness
        assert f is not None
        adj = adjusted_fitness(f)
        means = np.array([adj[s.members].mean() for s in self.species])
        if p.stagnation > 0:
            top = int(np.argmax(f))
            for k, s in enumerate(self.species):
                if self.generation - 1 - s.last_improved >= p.stagnation and top not in s.members:
                    means[k] = 0.0
        return offspring_counts(means, p.population_size)

    def _reproduce(self, rng: np.random.Generator) -> list[Genome]:
        p, pop, f = self.params, self.population, self.fitness
        assert f is not None
        counts = self.offspring_per_species()
        new: list[Genome] = []
        for s, n in zip(self.species, counts.tolist(), strict=True):
            if n == 0:
                continue
            members = np.array(s.members, dtype=np.int64)
            fm = f[members]
            ranked = members[np.argsort(-fm, kind="stable")]
            n_el = min(p.species_elites, n, members.size) if members.size >= p.elite_min_size else 0
            new.extend(pop[i].copy() for i in ranked[:n_el])
            n_child = n - n_el
            if n_child == 0:
                continue
            n_sel = max(1, int(p.sel_fraction * members.size))
            if p.selection == "truncation":
                parents = ranked[:n_sel]
            else:
                parents = members[tournament_select(fm, p.tournament_size, n_sel, rng)]
            for _ in range(n_child):
                if p.p_mutate_only > 0 and rng.random() < p.p_mutate_only:
                    child = pop[int(parents[rng.integers(parents.size)])].copy()
                else:
                    if parents.size == 1:
                        a = b = int(parents[0])
                    else:
                        ia, ib = rng.choice(parents.size, size=2, replace=False)
                        a, b = int(parents[ia]), int(parents[ib])
                    if p.p_interspecies > 0 and rng.random() < p.p_interspecies:
                        b = int(rng.integers(len(pop)))
                    child = crossover(pop[a], float(f[a]), pop[b], float(f[b]), rng, p.p_keep_disabled)
                mutate(child, self.spec, p, self.history, rng)
                new.append(child)
        return new

    # -- state ----------------------------------------------------------------------------------------

    def state_dict(self) -> dict:
        """JSON-safe state ``{"strategy", "config", "generation", "best", "state"}`` (after a tell).

        ``state`` holds the population, its fitness, the species (with representatives), the next species
        id and the innovation history; ``config`` the spec and the hyperparameters.
        """
        if self._guard.pending is not None:
            raise RuntimeError("NEAT.state_dict() called between ask() and tell()")
        return encode_state({
            "strategy": self.name,
            "config": {"spec": self.spec.to_dict(), "params": self.params.to_dict()},
            "generation": self.generation,
            "best": self._best.state(),
            "state": {
                "population": [g.to_dict() for g in self.population],
                "fitness": self.fitness,
                "species": [s.to_dict() for s in self.species],
                "next_species_id": self.next_species_id,
                "compatib_thresh": self.compatib_thresh,
                "history": self.history.to_dict(),
            },
        })

    @classmethod
    def from_state(cls, state: dict) -> NEAT:
        """Rebuild from :meth:`state_dict`; the result continues bit for bit.

        Raises:
            ValueError: the state is not a NEAT state.
        """
        raw = decode_state(state)
        if raw.get("strategy") != cls.name:
            raise ValueError(f"state is for strategy {raw.get('strategy')!r}, not {cls.name!r}")
        obj = cls(NeatSpec.from_dict(raw["config"]["spec"]), raw["config"]["params"])
        st = raw["state"]
        obj.population = [Genome.from_dict(g) for g in st["population"]]
        fit = st["fitness"]
        obj.fitness = None if fit is None else np.asarray(fit, dtype=np.float64)
        obj.species = [Species.from_dict(s) for s in st["species"]]
        obj.next_species_id = int(st["next_species_id"])
        obj.compatib_thresh = float(st.get("compatib_thresh", obj.params.compatib_thresh))
        obj.history = InnovationHistory.from_dict(st["history"])
        obj.generation = int(raw["generation"])
        obj._best = BestTracker.from_raw(raw["best"])
        return obj
