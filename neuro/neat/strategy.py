"""NEAT as an ask/tell :class:`neuro.strategy.Strategy` (thesis section 2.2, Fig. 2.2): :class:`NEAT`.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import Any, ClassVar

import numpy as np

from neuro.neat.genome import Genome, InnovationHistory, as_genome, compile_genome, init_genome
from neuro.neat.operators import crossover, mutate
from neuro.neat.spec import NeatConfigError, NeatParams, NeatSpec
from neuro.neat.species import Species, adjusted_fitness, offspring_counts, speciate, tournament_select
from neuro.network import NetworkParams
from neuro.strategy import AskTellGuard, BestTracker, Strategy, decode_state, encode_state

__all__ = ["NEAT"]

# ----------------------------------------------------------------------------------------------------
# Strategy


class NEAT(Strategy):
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
    evolves_topology: ClassVar[bool] = True
    """Genomes are networks built from the topology (:class:`neuro.strategy.Strategy`)."""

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

    def generation_stats(self) -> dict[str, int]:
        """``{"species": number of species}`` for the history log."""
        return {"species": len(self.species)}

    @classmethod
    def genome_compiler(cls, topology: Any, population_cfg: Mapping, path: str = "algorithm.populations.p1"
                        ) -> Callable[[Genome | Mapping], NetworkParams]:
        """``f(genome) -> NetworkParams``: :func:`compile_genome` with the spec of this topology and
        population entry (:meth:`NeatSpec.from_topology`)."""
        spec = NeatSpec.from_topology(topology, population_cfg, path)
        return lambda genome: compile_genome(genome, spec)

    @classmethod
    def sample_genome(cls, topology: Any, population_cfg: Mapping, rng: np.random.Generator) -> dict:
        """One initial genome (:func:`init_genome`, thesis initial distributions) as its dict."""
        return init_genome(NeatSpec.from_topology(topology, population_cfg), rng).to_dict()

    @classmethod
    def check_params(cls, params: Mapping | None, path: str) -> None:
        """:class:`NeatConfigError` for bad :class:`NeatParams` fields in ``params`` at ``path``."""
        NeatParams.from_config(params, None, path=path)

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
        spec = NeatSpec.for_network(n_inputs, n_outputs, output_activation=output_activation,
                                    hidden_activation=hidden_activation, gain=gain, weight_range=weight_range,
                                    bias=bias, input_names=input_names, output_names=output_names)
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
            ff = self._feedforward(as_genome(genome))  # the fast path (no plasticity, no tau)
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
