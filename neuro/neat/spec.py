"""NEAT's configuration: the network spec every genome starts from and the hyperparameters.

* :class:`NeatSpec` - the frozen structure every genome starts from (inputs, initial neurons, candidate
  synapses) and the evolvable objects with their bounds (config ``populations.pX``: ``objects``,
  ``max_vals``, ``min_vals``; thesis section 3.1.5, Table 3.1, Table 4.1);
* :class:`NeatParams` - the frozen hyperparameters (config ``populations.pX.params``, Table 4.2 defaults);
* the gene codes and tables they share (``KIND_*``, ``NODE_PARAMS``, ``CONN_PARAMS``, ``QUERY_KINDS``,
  ``TABLE_4_1_BOUNDS``) and :class:`NeatConfigError`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, fields
from functools import cached_property
from typing import Any, ClassVar

import numpy as np

from neuro.checks import CheckError, Checks, did_you_mean
from neuro.network import ACT_SIGMOID, ACTIVATIONS
from neuro.query import denormalize, normalize  # the Eq. 4.10-4.11 maps, shared with the ES genomes

__all__ = ["KIND_INPUT", "KIND_HIDDEN", "KIND_MOTOR", "KIND_NAMES", "KIND_CODES", "ACT_NAMES", "NODE_PARAMS",
           "CONN_PARAMS", "QUERY_KINDS", "TABLE_4_1_BOUNDS", "NeatConfigError", "NeuronSpec", "SynapseSpec",
           "NeatSpec", "PAPER_PARAMS", "NeatParams"]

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


class NeatConfigError(CheckError):
    """An invalid NEAT configuration. The message is one line starting with the JSON path."""


def _fail(path: str, msg: str) -> NeatConfigError:
    return NeatConfigError(f"{path}: {msg}")


_check = Checks(NeatConfigError)  # the shared validators (neuro.checks)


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
        return normalize(np.asarray(value, dtype=np.float64), lo, hi, kind == "tau")

    def denormalize(self, kind: str, x: np.ndarray | float) -> np.ndarray:
        """Eq. 4.11: ``[0, 1]`` -> parameter space; linear, except ``tau = 2 * 10**(x (max - min) + min)``."""
        lo, hi = self.bounds_map[kind]
        return denormalize(np.asarray(x, dtype=np.float64), lo, hi, kind == "tau")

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

    @classmethod
    def for_network(cls, n_inputs: int, n_outputs: int, *, output_activation: str = "sigmoid",
                    hidden_activation: str = "sigmoid", gain: float = 4.9, weight_range: float = 8.0,
                    bias: str = "gene", input_names: Sequence[str] | None = None,
                    output_names: Sequence[str] | None = None) -> NeatSpec:
        """The spec of :meth:`neuro.neat.NEAT.for_network` (its arguments, documented there): every input
        (and the bias input, ``bias`` ``"input"`` or ``"both"``) connected to every output, no hidden
        neuron, weights (and with ``bias`` ``"gene"`` or ``"both"`` the biases) evolved in
        ``[-weight_range, weight_range]``.

        Raises:
            NeatConfigError: bad sizes, unknown activation name or bias mode.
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
        return spec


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
