"""The seed tree: every random stream of a run derives from one integer through ``numpy.random.SeedSequence``.

A run has a single ``run_seed``. Every stream is a PCG64 :class:`numpy.random.Generator` whose
``SeedSequence`` has ``entropy=run_seed`` and a *spawn key* naming its place in the tree::

    run                               spawn_key ()
    └── generation g                  (g,)
        ├── generation stream c       (g, BRANCH_GENERATION, c)      e.g. c = "strategy"
        ├── shared trial t            (g, BRANCH_TRIAL, t)            -> trial_seeds(g, n)
        │   └── component c           (g, BRANCH_TRIAL, t, c)
        └── genome i                  (g, BRANCH_GENOME, i)
            └── trial t               (g, BRANCH_GENOME, i, t)
                └── component c       (g, BRANCH_GENOME, i, t, c)
    run-level stream c                (RUN_LEVEL, c)                  e.g. the strategy's persistent stream

(``c`` is the component's stable integer from :data:`COMPONENTS`; ``RUN_LEVEL`` is ``2**32 - 1`` so it can
never be a generation index used in practice.)

As in the thesis's simulator, every genome of a generation is evaluated on the *same* trials (same initial
positions, same noise): :meth:`SeedTree.trial_seeds` gives those shared per-trial seeds. Per-genome
streams (:meth:`SeedTree.rng`) exist for experiments that want independent noise per genome.

A seed is a plain tuple of ints ``(run_seed, *spawn_key)`` (:data:`Seed`), so it pickles to any worker,
stores in JSON (as a list) and rebuilds the same Generator anywhere with :func:`rng_from_seed`. Values are
stable across processes and machines: SeedSequence and PCG64 are specified bit for bit by numpy (the tests
pin the first draws).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

Seed = tuple[int, ...]
"""``(run_seed, *spawn_key)``: entropy and spawn key of one node of the tree, all non-negative ints."""

COMPONENTS: dict[str, int] = {
    "init": 0,
    "sensor_noise": 1,
    "decoder": 2,
    "medium": 3,
    "strategy": 4,
    "actuator_noise": 5,
    "controller": 6,
    "task": 7,
    "objects": 8,
    "evaluation": 9,
}
"""Component name -> stable integer. Append new names with new integers; never renumber (that would change
every stream of existing runs)."""

BRANCH_GENERATION = 0
BRANCH_TRIAL = 1
BRANCH_GENOME = 2
RUN_LEVEL = 2**32 - 1


def component_id(component: str | int) -> int:
    """Map a component name (or an already numeric id) to its stable integer.

    Raises:
        KeyError: for an unknown name, listing the valid ones.
    """
    if isinstance(component, (int, np.integer)) and not isinstance(component, bool):
        if component < 0:
            raise ValueError(f"component id must be >= 0, got {component}")
        return int(component)
    try:
        return COMPONENTS[component]
    except KeyError:
        raise KeyError(
            f"unknown seed component {component!r}; valid: {', '.join(sorted(COMPONENTS))}"
        ) from None


def _check_index(name: str, value: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 0:
        raise ValueError(f"{name} must be a non-negative int, got {value!r}")
    return int(value)


def seed_sequence(seed: Seed | Sequence[int] | int) -> np.random.SeedSequence:
    """The ``SeedSequence`` of a seed ``(run_seed, *spawn_key)`` (a bare int is a root)."""
    if isinstance(seed, (int, np.integer)):
        return np.random.SeedSequence(int(seed))
    seed = tuple(int(s) for s in seed)
    if not seed:
        raise ValueError("a seed needs at least the run seed")
    return np.random.SeedSequence(seed[0], spawn_key=seed[1:])


def rng_from_seed(
    seed: Seed | Sequence[int] | int, component: str | int | None = None
) -> np.random.Generator:
    """A PCG64 Generator for ``seed``, or for its child stream ``component`` when given.

    This is what an episode function calls in a worker: ``rng_from_seed(trial_seed, "sensor_noise")``.

    Args:
        seed: a :data:`Seed` (a JSON list is accepted too) or a bare root int.
        component: a name from :data:`COMPONENTS` or an int; ``None`` gives the node's own stream.
    """
    if component is not None:
        seed = child_seed(seed, component)
    return np.random.Generator(np.random.PCG64(seed_sequence(seed)))


def child_seed(seed: Seed | Sequence[int] | int, component: str | int) -> Seed:
    """The seed of ``component``'s stream under ``seed``: the spawn key extended by the component id."""
    base = (int(seed),) if isinstance(seed, (int, np.integer)) else tuple(int(s) for s in seed)
    return base + (component_id(component),)


class SeedTree:
    """All seeds and streams of one run, derived from ``run_seed`` (see the module docstring for the tree).

    Args:
        run_seed: non-negative int (any size).

    Example:
        >>> tree = SeedTree(7)
        >>> seeds = tree.trial_seeds(0, 3)           # shared by every genome of generation 0
        >>> rng = rng_from_seed(seeds[0], "init")    # in the worker
    """

    def __init__(self, run_seed: int):
        self.run_seed = _check_index("run_seed", run_seed)

    def __repr__(self) -> str:
        return f"SeedTree({self.run_seed})"

    def __eq__(self, other: object) -> bool:
        return isinstance(other, SeedTree) and other.run_seed == self.run_seed

    def __hash__(self) -> int:
        return hash(("SeedTree", self.run_seed))

    def _seed(self, *key: int) -> Seed:
        return (self.run_seed, *key)

    # -- nodes ---------------------------------------------------------------------------------------------
    def generation(self, g: int) -> np.random.SeedSequence:
        """The SeedSequence node of generation ``g``."""
        return seed_sequence(self._seed(_check_index("generation", g)))

    def generation_seed(self, g: int, component: str | int) -> Seed:
        """Seed of a generation-wide stream (e.g. ``"strategy"``), the same for every genome."""
        return self._seed(_check_index("generation", g), BRANCH_GENERATION, component_id(component))

    def generation_rng(self, g: int, component: str | int) -> np.random.Generator:
        """Generator of :meth:`generation_seed`."""
        return rng_from_seed(self.generation_seed(g, component))

    def trial_seeds(self, g: int, n_trials: int) -> list[Seed]:
        """The ``n_trials`` per-trial seeds of generation ``g``, shared by every genome of the generation.

        Returns:
            list of ``n_trials`` :data:`Seed` tuples; trial ``t`` is ``(run_seed, g, BRANCH_TRIAL, t)``.
            Components of a trial are ``rng_from_seed(seed, component)``.
        """
        g = _check_index("generation", g)
        return [self._seed(g, BRANCH_TRIAL, t) for t in range(_check_index("n_trials", n_trials))]

    def genome_seed(self, g: int, genome: int) -> Seed:
        """Seed of genome ``genome``'s own node in generation ``g``."""
        return self._seed(_check_index("generation", g), BRANCH_GENOME, _check_index("genome", genome))

    def genome_trial_seeds(self, g: int, genome: int, n_trials: int) -> list[Seed]:
        """Per-genome (not shared) trial seeds: ``(run_seed, g, BRANCH_GENOME, genome, t)``."""
        base = self.genome_seed(g, genome)
        return [base + (t,) for t in range(_check_index("n_trials", n_trials))]

    def rng(self, g: int, genome: int, trial: int, component: str | int) -> np.random.Generator:
        """Generator of one component of one trial of one genome (independent per genome).

        Args:
            g: generation index.
            genome: genome index within the generation.
            trial: trial index.
            component: a name from :data:`COMPONENTS` (or its int).
        """
        seed = self.genome_seed(g, genome) + (_check_index("trial", trial),)
        return rng_from_seed(seed, component)

    def run_seed_of(self, component: str | int) -> Seed:
        """Seed of a run-level stream (not tied to a generation), e.g. the strategy's persistent stream."""
        return self._seed(RUN_LEVEL, component_id(component))

    def run_rng(self, component: str | int) -> np.random.Generator:
        """Generator of :meth:`run_seed_of`."""
        return rng_from_seed(self.run_seed_of(component))


def generator_state(rng: np.random.Generator) -> dict:
    """``rng.bit_generator.state`` (a JSON-safe dict for PCG64: ints and strings only)."""
    return rng.bit_generator.state


def _frozen(x):
    if isinstance(x, dict):
        return tuple((k, _frozen(v)) for k, v in sorted(x.items()))
    if isinstance(x, np.ndarray):
        return (x.dtype.str, x.shape, x.tobytes())
    return x


def generator_key(rng: np.random.Generator):
    """A hashable value equal for two Generators exactly when their whole states are (bit generator,
    counter, increment and the buffered bits): equal keys draw equal numbers from here on."""
    return _frozen(rng.bit_generator.state)


def draw_streams(gens, kind: str, rows) -> None:
    """``gens[b].<kind>(out=rows[b])`` for every ``b`` (``kind``: ``"random"`` or ``"standard_normal"``;
    ``rows[b]`` C-contiguous), each generator drawing in turn; generators in the same state (one trial
    seed on several worlds: under common seeds every genome of a batch runs the same trials) draw once:
    the others copy those numbers and take the state the draw left, which is what their own draws would
    have given."""
    first: dict = {}
    for b, g in enumerate(gens):
        key = generator_key(g)
        f = first.get(key)
        if f is None:
            first[key] = b
            getattr(g, kind)(out=rows[b])
        else:
            rows[b][...] = rows[f]
            g.bit_generator.state = gens[f].bit_generator.state


def generator_from_state(state: dict) -> np.random.Generator:
    """Rebuild a Generator from :func:`generator_state` output (any numpy bit generator by name)."""
    name = state["bit_generator"]
    try:
        bitgen_cls = getattr(np.random, name)
    except AttributeError:
        raise ValueError(f"unknown bit generator {name!r} in RNG state") from None
    bitgen = bitgen_cls()
    bitgen.state = state
    return np.random.Generator(bitgen)
