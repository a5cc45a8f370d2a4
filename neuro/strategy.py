"""The Strategy contract (ask/tell with explicit state) and helpers shared by every strategy.

A strategy proposes a population with ``ask(rng)``, receives one fitness per genome with ``tell(fitness)``
and can be saved and rebuilt exactly: ``type(s).from_state(s.state_dict())`` behaves bit for bit like
``s`` from then on (like evosax's explicit state; see docs/evolution.md). Fitness is *maximised*, and a NaN
fitness (a failed episode) ranks below every number, so it can never be best.

Strategies are chosen by name from :data:`STRATEGIES` with :func:`make_strategy`; the registry imports
lazily, so ``neuro`` stays importable without optional libraries.

The module also holds the JSON codec used for strategy states and checkpoints (:func:`encode_state`,
:func:`decode_state`): numpy arrays are written as ``{"__ndarray__": [...], "dtype": ..., "shape": ...}``
with floats as shortest round-trip ``repr`` numbers (exact), and non-finite floats as the strings
``"nan"``, ``"inf"``, ``"-inf"``, so the files are strict JSON (``allow_nan=False``).
"""

from __future__ import annotations

import importlib
import math
from collections.abc import Callable, Mapping, Sequence
from typing import Any, ClassVar

import numpy as np

__all__ = [
    "Strategy",
    "STRATEGIES",
    "make_strategy",
    "get_strategy_class",
    "register_strategy",
    "encode_state",
    "decode_state",
    "as_fitness",
    "order_best_first",
    "nes_utilities",
    "shaped_utilities",
    "centered_ranks",
    "to_unit_box",
    "BestTracker",
    "AskTellGuard",
]


class Strategy:
    """An ask/tell optimiser with explicit, JSON-serializable state; every strategy subclasses it.

    Genomes are whatever the strategy decides: a ``(pop, dim)`` float array in the normalized ``[0, 1]``
    gene box for the ES family, JSON-able dicts for NEAT. The evaluator sends each genome (one row, or one
    dict) to a worker, so genomes must pickle cheaply and be meaningful on their own.

    Protocol (called in this order, one ``tell`` per ``ask``)::

        genomes = s.ask(rng)          # len(genomes) == s.population_size
        s.tell(fitness)               # (pop,) float, maximised; NaN = failed
        genome, f = s.best()          # best ever told (never a NaN one)
        state = s.state_dict()        # JSON-safe: json.dumps(state, allow_nan=False) works
        s2 = type(s).from_state(state)

    Checkpointing happens after ``tell``; ``state_dict`` must capture everything that influences later
    ``ask``/``tell`` calls (population, distribution parameters, counters, innovation history, best so
    far). All randomness comes from the ``rng`` given to ``ask`` (and nowhere else), so a strategy rebuilt
    from its state and asked with a generator in the same state proposes the same genomes, bit for bit.

    **What a genome is** is a capability of the class, :attr:`evolves_topology` (read by swarm2d to build
    the strategy, compile and sample genomes and check the config's ``params``):

    * False (the default; GA, CMA-ES, xNES, SNES): a genome is a ``(dim,)`` vector in the ``[0, 1]`` box
      of a :class:`neuro.query.ParamSpace` (Eq. 4.10-4.11); the strategy is built as
      ``cls(dim=..., pop_size=...)`` and knows nothing of networks;
    * True (NEAT): the strategy builds its genomes from the network topology and compiles them itself,
      through the class methods :meth:`from_topology`, :meth:`genome_compiler`, :meth:`sample_genome`
      and :meth:`check_params`, which such a class overrides (here they raise ``NotImplementedError``).
    """

    name: ClassVar[str] = ""

    evolves_topology: ClassVar[bool] = False
    """Whether genomes are networks built from the topology by the class (see the class docstring)."""

    @property
    def population_size(self) -> int:
        """Number of genomes returned by each :meth:`ask`."""
        raise NotImplementedError

    def ask(self, rng: np.random.Generator) -> Sequence[Any]:
        """Propose the next population (uses only ``rng`` for randomness)."""
        raise NotImplementedError

    def tell(self, fitness: Sequence[float] | np.ndarray) -> None:
        """Receive ``(pop,)`` fitness values for the genomes of the last :meth:`ask`, in the same order."""
        raise NotImplementedError

    def best(self) -> tuple[Any, float]:
        """``(genome, fitness)`` of the best genome told so far (NaN fitness never counts)."""
        raise NotImplementedError

    def center(self) -> Any | None:
        """The search distribution's centre as a genome (the ES family's mean, in the ``[0, 1]`` box),
        or None when the strategy has none (GA, NEAT: a population, no distribution). An ES's centre is
        what its samples are perturbations of, and usually scores better on fresh trials than its
        luckiest sample, so ``swarm2d select`` offers it as a candidate."""
        return None

    def state_dict(self) -> dict:
        """JSON-safe dict with the full state (after a ``tell``), see :func:`encode_state`."""
        raise NotImplementedError

    @classmethod
    def from_state(cls, state: dict) -> Strategy:
        """Rebuild a strategy from :meth:`state_dict` output."""
        raise NotImplementedError

    def generation_stats(self) -> dict[str, Any]:
        """Extra numbers of the current generation for the history log (NEAT: ``{"species": count}``);
        none here."""
        return {}

    # -- evolves_topology = True (class docstring) ----------------------------------------------------
    @classmethod
    def from_topology(cls, topology: Any, population_cfg: Mapping, population_size: int | None = None,
                      path: str = "algorithm.populations.p1") -> Strategy:
        """The strategy for a ``neuro.topology.Topology`` and a config ``populations`` entry
        (``{"objects", "max_vals", "min_vals", "params"}``), with ``algorithm.population_size``."""
        raise NotImplementedError(f"{cls.__name__} does not evolve topologies")

    @classmethod
    def genome_compiler(cls, topology: Any, population_cfg: Mapping,
                        path: str = "algorithm.populations.p1") -> Callable[[Any], Any]:
        """``f(genome) -> neuro.network.NetworkParams`` for this topology and population entry."""
        raise NotImplementedError(f"{cls.__name__} does not evolve topologies")

    @classmethod
    def sample_genome(cls, topology: Any, population_cfg: Mapping, rng: np.random.Generator) -> Any:
        """One initial genome (JSON-able) drawn with ``rng``."""
        raise NotImplementedError(f"{cls.__name__} does not evolve topologies")

    @classmethod
    def check_params(cls, params: Mapping | None, path: str) -> None:
        """``ValueError`` (message ``"<JSON path>: <what>"``) for a bad ``populations.pX.params`` at
        ``path``."""
        raise NotImplementedError(f"{cls.__name__} does not evolve topologies")


# ---------------------------------------------------------------------------------------------------------
# Registry
# ---------------------------------------------------------------------------------------------------------

STRATEGIES: dict[str, str | type] = {
    "GA": "neuro.es:GA",
    "CMAES": "neuro.es:CMAES",
    "XNES": "neuro.es:XNES",
    "SNES": "neuro.es:SNES",
    "NEAT": "neuro.neat:NEAT",
}
"""Strategy name -> class, or ``"module:attr"`` imported on first use."""


def register_strategy(name: str, target: str | type) -> None:
    """Register a strategy class (or a lazy ``"module:attr"`` path) under ``name``."""
    STRATEGIES[name] = target


def get_strategy_class(name: str) -> type:
    """The class registered under ``name`` (imported lazily).

    Raises:
        KeyError: unknown name (the message lists the valid names).
        ImportError: the strategy's module cannot be imported (e.g. an optional dependency is missing).
    """
    try:
        target = STRATEGIES[name]
    except KeyError:
        raise KeyError(f"unknown strategy {name!r}; valid: {', '.join(sorted(STRATEGIES))}") from None
    if isinstance(target, str):
        module_name, _, attr = target.partition(":")
        try:
            module = importlib.import_module(module_name)
        except ImportError as exc:
            raise ImportError(f"strategy {name!r} needs module {module_name!r}: {exc}") from exc
        target = getattr(module, attr)
        STRATEGIES[name] = target
    return target


def make_strategy(name: str, **kwargs: Any) -> Strategy:
    """Build the strategy registered under ``name`` with ``kwargs`` (e.g. ``make_strategy("SNES", dim=10)``).

    Raises:
        KeyError: unknown name; the message lists the valid names.
    """
    return get_strategy_class(name)(**kwargs)


# ---------------------------------------------------------------------------------------------------------
# JSON codec (exact)
# ---------------------------------------------------------------------------------------------------------

_NONFINITE = {"nan": math.nan, "inf": math.inf, "-inf": -math.inf}


def _float_out(x: float) -> float | str:
    if math.isfinite(x):
        return x
    return "nan" if math.isnan(x) else ("inf" if x > 0 else "-inf")


def encode_state(obj: Any) -> Any:
    """Convert ``obj`` to strict-JSON-safe data, exactly invertible by :func:`decode_state`.

    * ``np.ndarray`` (bool, int, uint, float) -> ``{"__ndarray__": flat list, "dtype": str, "shape": list}``;
      floats are Python floats (JSON writes the shortest repr that round-trips exactly), non-finite ones
      the strings ``"nan"``, ``"inf"``, ``"-inf"``.
    * non-finite Python floats -> ``{"__float__": "nan"}`` etc.; numpy scalars -> Python scalars.
    * tuples -> lists; dict keys must be strings.

    Raises:
        TypeError: an object that has no JSON form (e.g. a complex array or a non-string dict key).
    """
    if isinstance(obj, np.ndarray):
        kind = obj.dtype.kind
        if kind == "f":
            data = [_float_out(x) for x in obj.ravel().tolist()]
        elif kind in "iub":
            data = obj.ravel().tolist()
        else:
            raise TypeError(f"cannot encode an array of dtype {obj.dtype} as JSON")
        return {"__ndarray__": data, "dtype": obj.dtype.str, "shape": list(obj.shape)}
    if isinstance(obj, dict):
        out = {}
        for k, v in obj.items():
            if not isinstance(k, str):
                raise TypeError(f"dict keys must be str to encode as JSON, got {k!r}")
            out[k] = encode_state(v)
        return out
    if isinstance(obj, (list, tuple)):
        # plain ints, strings, bools, None and finite floats are their own encoding: no call per element
        # (a checkpoint's genomes are columns of ~10^5 floats)
        return [v if (t := type(v)) is int or t is str or t is bool or v is None
                or (t is float and v - v == 0.0) else encode_state(v) for v in obj]
    if isinstance(obj, (bool, np.bool_)):
        return bool(obj)
    if isinstance(obj, (int, np.integer)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        x = float(obj)
        return x if math.isfinite(x) else {"__float__": _float_out(x)}
    if obj is None or isinstance(obj, str):
        return obj
    raise TypeError(f"cannot encode {type(obj).__name__} as JSON")


def decode_state(obj: Any) -> Any:
    """Inverse of :func:`encode_state` (tuples come back as lists)."""
    if isinstance(obj, dict):
        if "__ndarray__" in obj:
            dtype = np.dtype(obj["dtype"])
            data = obj["__ndarray__"]
            if dtype.kind == "f":
                data = [_NONFINITE[x] if isinstance(x, str) else x for x in data]
            return np.array(data, dtype=dtype).reshape(obj["shape"])
        if "__float__" in obj and len(obj) == 1:
            return _NONFINITE[obj["__float__"]]
        return {k: decode_state(v) for k, v in obj.items()}
    if isinstance(obj, list):
        return [decode_state(v) for v in obj]
    return obj


# ---------------------------------------------------------------------------------------------------------
# Fitness utilities
# ---------------------------------------------------------------------------------------------------------


def as_fitness(fitness: Sequence[float] | np.ndarray, n: int | None = None) -> np.ndarray:
    """``(pop,)`` float64 copy of ``fitness`` with NaN replaced by ``-inf`` (a failure is never best).

    Raises:
        ValueError: wrong shape (not 1-D, or not ``n`` values when ``n`` is given).
    """
    f = np.array(fitness, dtype=np.float64)
    if f.ndim != 1 or (n is not None and f.shape[0] != n):
        raise ValueError(f"fitness must have shape ({n if n is not None else 'pop'},), got {f.shape}")
    f[np.isnan(f)] = -np.inf
    return f


def order_best_first(fitness: Sequence[float] | np.ndarray) -> np.ndarray:
    """Indices sorting ``fitness`` from best (largest) to worst; NaN last; ties keep their order (stable)."""
    f = as_fitness(fitness)
    return np.argsort(-f, kind="stable")


def nes_utilities(lam: int) -> np.ndarray:
    """Rank-based fitness shaping of NES (Wierstra et al. 2014, section 3.1; Hansen's CMA weights).

    ``u_k = max(0, log(lam/2 + 1) - log k) / sum_j max(0, log(lam/2 + 1) - log j) - 1/lam`` for rank
    ``k = 1..lam`` (1 = best). The utilities sum to zero, are non-increasing, and only the better half of
    the population gets positive weight.

    Returns:
        ``(lam,)`` float64, indexed by rank (index 0 = best).
    """
    k = np.arange(1, lam + 1, dtype=np.float64)
    raw = np.maximum(0.0, math.log(lam / 2.0 + 1.0) - np.log(k))
    return raw / raw.sum() - 1.0 / lam


def shaped_utilities(fitness: Sequence[float] | np.ndarray) -> np.ndarray:
    """Per-genome NES utilities: ``u[i]`` is :func:`nes_utilities` at genome ``i``'s rank. ``(pop,)``."""
    order = order_best_first(fitness)
    u = np.empty(order.shape[0])
    u[order] = nes_utilities(order.shape[0])
    return u


def centered_ranks(fitness: Sequence[float] | np.ndarray) -> np.ndarray:
    """Ranks mapped linearly to ``[-0.5, 0.5]`` (0.5 = best; Salimans et al. 2017). ``(pop,)`` float64."""
    order = order_best_first(fitness)
    n = order.shape[0]
    r = np.empty(n)
    r[order] = np.arange(n - 1, -1, -1, dtype=np.float64)
    return r / max(n - 1, 1) - 0.5


def to_unit_box(x: np.ndarray, mode: str = "mirror") -> np.ndarray:
    """Map points into the normalized gene box ``[0, 1]^dim``.

    ``"clip"``: ``min(max(x, 0), 1)``. ``"mirror"``: reflect at the faces (period 2),
    ``y = x mod 2``, ``y <- 2 - y`` where ``y > 1``; keeps the sampling density smooth at the faces.

    Args:
        x: any shape, float.
        mode: ``"clip"`` or ``"mirror"``.
    """
    if mode == "clip":
        return np.clip(x, 0.0, 1.0)
    if mode == "mirror":
        y = np.mod(x, 2.0)
        return np.where(y > 1.0, 2.0 - y, y)
    raise ValueError(f"bounds mode must be 'clip' or 'mirror', got {mode!r}")


class BestTracker:
    """The best ``(genome, fitness)`` seen so far; NaN fitness never counts, the first of equals wins."""

    def __init__(self) -> None:
        self.genome: Any = None
        self.fitness: float = -math.inf

    def update(self, genomes: Sequence[Any], fitness: np.ndarray) -> None:
        """Consider a told population. ``fitness`` from :func:`as_fitness` (NaN already ``-inf``)."""
        if len(fitness) == 0:
            return
        i = int(order_best_first(fitness)[0])
        if fitness[i] > self.fitness:  # -inf (failed) never gets in; the earlier of equals stays
            g = genomes[i]
            self.genome = g.copy() if hasattr(g, "copy") else g
            self.fitness = float(fitness[i])

    def get(self) -> tuple[Any, float]:
        """``(genome, fitness)``.

        Raises:
            RuntimeError: nothing with a non-NaN fitness has been told yet.
        """
        if self.genome is None:
            raise RuntimeError("no genome with a valid (non-NaN) fitness has been told yet")
        return self.genome, self.fitness

    def state(self) -> dict:
        """Raw (not yet encoded) state."""
        return {"genome": self.genome, "fitness": self.fitness}

    @classmethod
    def from_raw(cls, state: dict) -> BestTracker:
        """Inverse of :meth:`state` (after :func:`decode_state`)."""
        t = cls()
        t.genome = state["genome"]
        t.fitness = float(state["fitness"])
        return t


class AskTellGuard:
    """Enforces the ask, tell, ask, tell order with clear errors."""

    def __init__(self) -> None:
        self.pending: Any = None
        self.n_pending = 0

    def asked(self, payload: Any, n: int | None = None) -> None:
        """Record what ``ask`` handed out (``n`` genomes, default ``len(payload)``)."""
        if self.pending is not None:
            raise RuntimeError("ask() called twice without tell() in between")
        self.pending = payload
        self.n_pending = len(payload) if n is None else int(n)

    def take(self, n_fitness: int) -> Any:
        """Return (and clear) the pending payload for ``tell``, checking the fitness count."""
        if self.pending is None:
            raise RuntimeError("tell() called without a preceding ask()")
        if n_fitness != self.n_pending:
            raise ValueError(f"tell() got {n_fitness} fitness values for {self.n_pending} genomes")
        pending, self.pending = self.pending, None
        return pending
