"""NEAT, NeuroEvolution of Augmenting Topologies, as described in thesis section 2.2.

The pieces, each a plain function or a small class so that it can be tested alone, in the modules
:mod:`~neuro.neat.spec` (spec and hyperparameters), :mod:`~neuro.neat.genome` (genomes, innovation
history, compiler), :mod:`~neuro.neat.operators` (mutation, crossover), :mod:`~neuro.neat.species`
(speciation, offspring, selection), :mod:`~neuro.neat.strategy` (the ask/tell strategy) and
:mod:`~neuro.neat.kernels` (compiled speciation); every public name is importable from ``neuro.neat``:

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

Speciation is compiled (:mod:`neuro.neat.kernels`, numba with numpy twins) on packed genomes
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

from neuro.neat.genome import Genome, InnovationHistory, compile_genome, init_genome
from neuro.neat.operators import crossover, mutate, mutate_add_connection, mutate_add_node, mutate_parameters
from neuro.neat.spec import (
    ACT_NAMES,
    CONN_PARAMS,
    KIND_CODES,
    KIND_HIDDEN,
    KIND_INPUT,
    KIND_MOTOR,
    KIND_NAMES,
    NODE_PARAMS,
    PAPER_PARAMS,
    QUERY_KINDS,
    TABLE_4_1_BOUNDS,
    NeatConfigError,
    NeatParams,
    NeatSpec,
    NeuronSpec,
    SynapseSpec,
)
from neuro.neat.species import (
    Species,
    adjusted_fitness,
    distance,
    offspring_counts,
    pack_genomes,
    speciate,
    tournament_select,
    tournament_win_probability,
)
from neuro.neat.strategy import NEAT
from neuro.network import ACTIVATIONS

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
    "KIND_INPUT",
    "KIND_HIDDEN",
    "KIND_MOTOR",
    "KIND_NAMES",
    "KIND_CODES",
    "ACT_NAMES",
    "NODE_PARAMS",
    "CONN_PARAMS",
    "ACTIVATIONS",
]
