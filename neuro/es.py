"""Evolution strategies on the normalized gene box ``[0, 1]^dim``: GA, CMA-ES, xNES, SNES (thesis 3.1.4).

All four follow the :class:`neuro.strategy.Strategy` contract: ``ask(rng)`` returns a ``(pop, dim)``
float64 array of genomes inside ``[0, 1]^dim`` (the gene space that the query system of thesis Table 3.1
maps to network parameters with Eq. 4.10-4.11), ``tell(fitness)`` takes ``(pop,)`` fitness values
(maximised, NaN = failed = worst), ``state_dict()``/``from_state()`` save and rebuild them exactly.

* :class:`GA`: canonical generational GA: tournament selection, uniform or blend (BLX-alpha) crossover,
  per-gene Gaussian mutation, elitism.
* :class:`CMAES`: the ``cma`` package (N. Hansen's reference implementation) through its ask/tell
  interface, with its bound transformation to ``[0, 1]``. Its state is the initial options plus the
  history of ask seeds and told fitness, replayed on :meth:`CMAES.from_state` (exact, see the class).
* :class:`XNES`: exponential NES, Wierstra et al. 2014 (JMLR 15), Algorithm 5.
* :class:`SNES`: separable NES, same paper, Algorithm 6.

The NES samples are unbounded; the genome evaluated is the sample mirrored (or clipped) into the box, and
the update uses the unbounded sample, so the search distribution is a plain Gaussian.
"""

from __future__ import annotations

import abc
import math
from collections.abc import Sequence
from typing import Any, ClassVar

import numpy as np

from neuro.strategy import (
    AskTellGuard,
    BestTracker,
    Strategy,
    as_fitness,
    decode_state,
    encode_state,
    order_best_first,
    shaped_utilities,
    to_unit_box,
)

__all__ = ["GA", "CMAES", "XNES", "SNES", "default_population_size"]


def default_population_size(dim: int) -> int:
    """``lambda = 4 + floor(3 ln dim)`` (Hansen; Wierstra et al. 2014, Table 1)."""
    return 4 + int(math.floor(3.0 * math.log(dim)))


def _check_dim(dim: int) -> int:
    if isinstance(dim, bool) or not isinstance(dim, (int, np.integer)) or dim < 1:
        raise ValueError(f"dim must be a positive int, got {dim!r}")
    return int(dim)


def _x0(x0: Sequence[float] | np.ndarray | None, dim: int) -> np.ndarray:
    if x0 is None:
        return np.full(dim, 0.5)
    x = np.array(x0, dtype=np.float64).reshape(-1)
    if x.shape != (dim,) or np.any((x < 0) | (x > 1)):
        raise ValueError(f"x0 must be {dim} values in [0, 1], got shape {x.shape}")
    return x


class _Base(Strategy, abc.ABC):
    """Shared bookkeeping: ask/tell order, best-ever tracking, state encoding."""

    name: ClassVar[str] = ""

    def __init__(self) -> None:
        self._guard = AskTellGuard()
        self._best = BestTracker()
        self.generation = 0  # number of completed tells

    def best(self) -> tuple[np.ndarray, float]:
        """``(genome (dim,), fitness)`` of the best genome told so far (never a NaN one)."""
        g, f = self._best.get()
        return g.copy(), f

    def _finish_tell(self, genomes: np.ndarray, f: np.ndarray) -> None:
        self._best.update(genomes, f)
        self.generation += 1

    @abc.abstractmethod
    def _config(self) -> dict:
        """Constructor keyword arguments that rebuild this strategy."""

    @abc.abstractmethod
    def _raw_state(self) -> dict:
        """The evolving state (distribution, population, counters) to checkpoint."""

    @abc.abstractmethod
    def _load_raw_state(self, raw: dict) -> None:
        """Restore what :meth:`_raw_state` returned."""

    def state_dict(self) -> dict:
        """JSON-safe state: ``{"strategy", "config", "generation", "best", "state"}``.

        Raises:
            RuntimeError: between ``ask`` and ``tell`` (states are taken after a ``tell``).
        """
        if self._guard.pending is not None:
            raise RuntimeError(f"{self.name}.state_dict() called between ask() and tell()")
        return encode_state(
            {
                "strategy": self.name,
                "config": self._config(),
                "generation": self.generation,
                "best": self._best.state(),
                "state": self._raw_state(),
            }
        )

    @classmethod
    def from_state(cls, state: dict) -> Any:
        """Rebuild from :meth:`state_dict` output; the result continues bit for bit."""
        raw = decode_state(state)
        if raw.get("strategy") != cls.name:
            raise ValueError(f"state is for strategy {raw.get('strategy')!r}, not {cls.name!r}")
        obj = cls(**raw["config"])
        obj._load_raw_state(raw["state"])
        obj.generation = int(raw["generation"])
        obj._best = BestTracker.from_raw(raw["best"])
        return obj


class GA(_Base):
    """Canonical generational GA with elitism on ``[0, 1]^dim``.

    Each generation after the first (uniform random in the box): the ``n_elite`` best genomes are copied
    unchanged; every other child has parents chosen by tournament (``tournament_size`` genomes drawn
    uniformly with replacement, the fittest wins; ties to the first drawn), with probability
    ``p_crossover`` a crossover

    * uniform: each gene from either parent with probability 1/2,
    * blend (BLX-alpha): ``c = a + u (b - a)``, ``u ~ U(-alpha, 1 + alpha)`` per gene,

    (otherwise a copy of the first parent), then Gaussian mutation: each gene with probability
    ``p_mutation`` gets ``+ N(0, sigma_mutation^2)``; finally the child is clipped or mirrored into the box.

    Args:
        dim: genome length.
        pop_size: population size ``P``.
        n_elite: elites per generation ``E`` (``0 <= E < P``).
        tournament_size: ``k >= 1``.
        crossover: ``"uniform"`` or ``"blend"``.
        p_crossover: crossover probability per child.
        blend_alpha: BLX ``alpha``.
        p_mutation: per-gene mutation probability (default ``1 / dim``).
        sigma_mutation: mutation standard deviation in gene units.
        bounds: ``"clip"`` or ``"mirror"``.
    """

    name: ClassVar[str] = "GA"

    def __init__(
        self,
        dim: int,
        pop_size: int = 50,
        n_elite: int = 2,
        tournament_size: int = 3,
        crossover: str = "uniform",
        p_crossover: float = 0.9,
        blend_alpha: float = 0.5,
        p_mutation: float | None = None,
        sigma_mutation: float = 0.1,
        bounds: str = "clip",
    ) -> None:
        super().__init__()
        self.dim = _check_dim(dim)
        if pop_size < 2 or not 0 <= n_elite < pop_size or tournament_size < 1:
            raise ValueError("GA needs pop_size >= 2, 0 <= n_elite < pop_size, tournament_size >= 1")
        if crossover not in ("uniform", "blend"):
            raise ValueError(f"crossover must be 'uniform' or 'blend', got {crossover!r}")
        to_unit_box(np.zeros(1), bounds)  # validates the mode
        self.pop_size = int(pop_size)
        self.n_elite = int(n_elite)
        self.tournament_size = int(tournament_size)
        self.crossover = crossover
        self.p_crossover = float(p_crossover)
        self.blend_alpha = float(blend_alpha)
        self.p_mutation = 1.0 / self.dim if p_mutation is None else float(p_mutation)
        self.sigma_mutation = float(sigma_mutation)
        self.bounds = bounds
        self.population: np.ndarray | None = None  # (P, dim), the last told population
        self.fitness: np.ndarray | None = None  # (P,), its fitness (NaN as -inf)

    @property
    def population_size(self) -> int:
        """``P``."""
        return self.pop_size

    def _config(self) -> dict:
        return {
            "dim": self.dim, "pop_size": self.pop_size, "n_elite": self.n_elite,
            "tournament_size": self.tournament_size, "crossover": self.crossover,
            "p_crossover": self.p_crossover, "blend_alpha": self.blend_alpha,
            "p_mutation": self.p_mutation, "sigma_mutation": self.sigma_mutation, "bounds": self.bounds,
        }

    def _raw_state(self) -> dict:
        return {"population": self.population, "fitness": self.fitness}

    def _load_raw_state(self, raw: dict) -> None:
        self.population = raw["population"]
        self.fitness = raw["fitness"]

    def _tournament(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """``(n,)`` winners of ``n`` tournaments of size ``k`` over the told population."""
        idx = rng.integers(0, self.pop_size, size=(n, self.tournament_size))
        return idx[np.arange(n), np.argmax(self.fitness[idx], axis=1)]  # argmax: first of ties

    def ask(self, rng: np.random.Generator) -> np.ndarray:
        """Next population, ``(P, dim)`` in ``[0, 1]``; elites first (best first)."""
        if self.population is None:
            pop = rng.random((self.pop_size, self.dim))
        else:
            order = order_best_first(self.fitness)
            n = self.pop_size - self.n_elite
            a = self.population[self._tournament(rng, n)]
            b = self.population[self._tournament(rng, n)]
            do_cross = rng.random(n) < self.p_crossover
            if self.crossover == "uniform":
                mixed = np.where(rng.random((n, self.dim)) < 0.5, a, b)
            else:
                u = rng.uniform(-self.blend_alpha, 1.0 + self.blend_alpha, size=(n, self.dim))
                mixed = a + u * (b - a)
            children = np.where(do_cross[:, None], mixed, a)
            mutate = rng.random((n, self.dim)) < self.p_mutation
            children = children + mutate * rng.normal(0.0, self.sigma_mutation, size=(n, self.dim))
            children = to_unit_box(children, self.bounds)
            pop = np.concatenate([self.population[order[: self.n_elite]], children], axis=0)
        self._guard.asked(pop)
        return pop.copy()

    def tell(self, fitness: Sequence[float] | np.ndarray) -> None:
        """Store ``(P,)`` fitness of the last :meth:`ask`."""
        f = as_fitness(fitness, self.pop_size)
        pop = self._guard.take(len(f))
        self.population, self.fitness = pop, f
        self._finish_tell(pop, f)


class CMAES(_Base):
    """CMA-ES (Hansen) from the ``cma`` package, restricted to ``[0, 1]^dim`` by its ``BoundTransform``.

    Minimises ``-fitness`` with ``cma.CMAEvolutionStrategy(x0, sigma0, options)``; non-finite fitness
    (NaN = failed) is replaced by a value worse than every finite one before it reaches ``cma``.

    Randomness: each :meth:`ask` draws one integer ``s`` from the ``rng`` passed in, and ``cma`` samples
    its ``N(0, I)`` vectors from ``Generator(PCG64(s))`` (through the ``randn`` option); ``cma``'s own
    ``seed`` option is disabled, so the global numpy state is never touched.

    State: ``cma`` objects do not serialize to JSON, so :meth:`state_dict` keeps the constructor arguments
    and the history ``[(s, fitness), ...]`` of every completed generation; :meth:`from_state` builds a
    fresh ``cma`` object and replays ``ask`` (with the same ``s``) and ``tell`` (with the same fitness) for
    each one. Every floating-point operation repeats in the same order, so the rebuilt object is
    bit-identical (test: tests/evolution/test_strategies.py). The cost is one extra ask/tell per past
    generation at load time (about 0.3 ms each at dim 10) and ``pop`` floats per generation in the file.

    Args:
        dim: genome length (``cma`` needs ``dim >= 2``).
        pop_size: ``lambda`` (default ``4 + floor(3 ln dim)``).
        sigma0: initial step size in gene units.
        x0: initial mean, ``(dim,)`` in ``[0, 1]`` (default the centre).
        cma_options: extra ``cma`` options (JSON-safe values), e.g. ``{"CMA_diagonal": True}``.
    """

    name: ClassVar[str] = "CMAES"

    def __init__(
        self,
        dim: int,
        pop_size: int | None = None,
        sigma0: float = 0.25,
        x0: Sequence[float] | np.ndarray | None = None,
        cma_options: dict | None = None,
    ) -> None:
        super().__init__()
        import cma  # the `es`/`dev` extra

        self.dim = _check_dim(dim)
        if self.dim < 2:
            raise ValueError("CMAES needs dim >= 2 (the cma package does not do 1-D)")
        self.pop_size = int(pop_size) if pop_size is not None else default_population_size(self.dim)
        self.sigma0 = float(sigma0)
        self.x0 = _x0(x0, self.dim)
        self.cma_options = dict(cma_options or {})
        self._gen = np.random.Generator(np.random.PCG64(0))
        opts = {
            "popsize": self.pop_size,
            "bounds": [0.0, 1.0],
            "verbose": -9,
            "verb_disp": 0,
            "verb_log": 0,
            "verb_filenameprefix": "",
            "tolfun": 0.0,
            "tolfunhist": 0.0,
            "tolflatfitness": 10**9,
            "tolstagnation": 10**9,
            "tolx": 0.0,
            "maxiter": math.inf,
        }
        opts.update(self.cma_options)
        opts["seed"] = math.nan  # never let cma seed the global numpy RNG
        opts["randn"] = self._randn
        self._es = cma.CMAEvolutionStrategy(self.x0.tolist(), self.sigma0, opts)
        self.history: list[tuple[int, np.ndarray]] = []

    def _randn(self, *shape: int) -> np.ndarray:
        return self._gen.standard_normal(shape)

    @property
    def population_size(self) -> int:
        """``lambda``."""
        return self.pop_size

    @property
    def mean(self) -> np.ndarray:
        """Current distribution mean in the box, ``(dim,)``."""
        return np.array(self._es.gp.pheno(self._es.mean), dtype=np.float64)

    @property
    def sigma(self) -> float:
        """Current step size."""
        return float(self._es.sigma)

    def center(self) -> np.ndarray:
        """The distribution mean, ``(dim,)`` in the box (:attr:`mean`)."""
        return self.mean

    def _config(self) -> dict:
        return {"dim": self.dim, "pop_size": self.pop_size, "sigma0": self.sigma0, "x0": self.x0,
                "cma_options": self.cma_options}

    def _raw_state(self) -> dict:
        return {"history": [{"seed": s, "fitness": f} for s, f in self.history]}

    def _load_raw_state(self, raw: dict) -> None:
        for entry in raw["history"]:
            self._ask_with_seed(int(entry["seed"]))
            self._tell_raw(entry["fitness"])

    def _ask_with_seed(self, seed: int) -> list[np.ndarray]:
        self._gen = np.random.Generator(np.random.PCG64(seed))
        solutions = self._es.ask()
        self._guard.asked((seed, solutions), len(solutions))
        return solutions

    def _tell_raw(self, fitness: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        f = as_fitness(fitness, self.pop_size)
        seed, solutions = self._guard.take(len(f))
        loss = -f
        finite = np.isfinite(loss)
        if not finite.all():
            worst = loss[finite].max() if finite.any() else 0.0
            loss[~finite] = worst + 1.0 + abs(worst)  # worse than all finite values
        self._es.tell(solutions, loss.tolist())
        self.history.append((seed, np.array(fitness, dtype=np.float64)))
        return np.clip(np.array(solutions, dtype=np.float64), 0.0, 1.0), f

    def ask(self, rng: np.random.Generator) -> np.ndarray:
        """``(lambda, dim)`` samples in ``[0, 1]`` (``cma``'s bound transform keeps them inside)."""
        seed = int(rng.integers(0, 2**63 - 1))
        return np.clip(np.array(self._ask_with_seed(seed), dtype=np.float64), 0.0, 1.0)

    def tell(self, fitness: Sequence[float] | np.ndarray) -> None:
        """Update the distribution with ``(lambda,)`` fitness of the last :meth:`ask`."""
        genomes, f = self._tell_raw(fitness)
        self._finish_tell(genomes, f)


def _expm_sym(M: np.ndarray) -> np.ndarray:
    """Matrix exponential of a symmetric matrix, ``V diag(exp(w)) V^T`` from ``eigh``."""
    w, V = np.linalg.eigh((M + M.T) * 0.5)
    return (V * np.exp(w)) @ V.T


class _NES(_Base):
    """Shared parts of xNES and SNES: samples ``s_k ~ N(0, I)``, genomes ``to_box(z_k)``, utilities."""

    def __init__(self, dim: int, pop_size: int | None, sigma0: float, x0: Any, bounds: str) -> None:
        super().__init__()
        self.dim = _check_dim(dim)
        self.pop_size = int(pop_size) if pop_size is not None else default_population_size(self.dim)
        if self.pop_size < 2:
            raise ValueError("NES needs pop_size >= 2")
        to_unit_box(np.zeros(1), bounds)
        self.bounds = bounds
        self.sigma0 = float(sigma0)
        self.x0 = _x0(x0, self.dim)
        self.mu = self.x0.copy()

    @property
    def population_size(self) -> int:
        """``lambda``."""
        return self.pop_size

    def center(self) -> np.ndarray:
        """``to_box(mu)``, ``(dim,)``: the genome at the distribution's mean."""
        return to_unit_box(self.mu, self.bounds)

    @abc.abstractmethod
    def _sample(self, s: np.ndarray) -> np.ndarray:
        """Map standard-normal draws ``s`` ``(lambda, dim)`` to search points ``z`` (before the box)."""

    def ask(self, rng: np.random.Generator) -> np.ndarray:
        """``(lambda, dim)`` genomes ``to_box(z_k)`` with ``z_k`` from the search distribution."""
        s = rng.standard_normal((self.pop_size, self.dim))
        genomes = to_unit_box(self._sample(s), self.bounds)
        self._guard.asked((s, genomes), len(genomes))
        return genomes.copy()

    @abc.abstractmethod
    def _update(self, s: np.ndarray, u: np.ndarray) -> None:
        """Natural-gradient update of the distribution from draws ``s`` and utilities ``u``."""

    def tell(self, fitness: Sequence[float] | np.ndarray) -> None:
        """NES update with utilities from the ranks of ``(lambda,)`` fitness (NaN ranks last)."""
        f = as_fitness(fitness, self.pop_size)
        s, genomes = self._guard.take(len(f))
        self._update(s, shaped_utilities(f))
        self._finish_tell(genomes, f)


class XNES(_NES):
    """Exponential natural evolution strategies (Wierstra et al. 2014, Algorithm 5).

    Search distribution ``N(mu, sigma^2 B B^T)`` with ``det B = 1``. Per generation, with ``s_k ~ N(0, I)``,
    ``z_k = mu + sigma B s_k`` and utilities ``u_k`` by rank (:func:`neuro.strategy.nes_utilities`)::

        G_delta = sum_k u_k s_k
        G_M     = sum_k u_k (s_k s_k^T - I)
        G_sigma = tr(G_M) / d,      G_B = G_M - G_sigma I
        mu    <- mu + eta_mu sigma B G_delta
        sigma <- sigma exp(eta_sigma / 2 G_sigma)
        B     <- B expm(eta_B / 2 G_B)

    Defaults (Table 1): ``eta_mu = 1``, ``eta_sigma = eta_B = (9 + 3 ln d) / (5 d sqrt(d))``,
    ``lambda = 4 + floor(3 ln d)``.

    Args:
        dim: ``d``.
        pop_size: ``lambda``.
        sigma0: initial ``sigma`` in gene units.
        x0: initial ``mu`` (default the centre of the box).
        eta_mu, eta_sigma, eta_B: learning rates (``None`` = paper defaults).
        bounds: how samples map into the box for evaluation, ``"mirror"`` or ``"clip"``.
    """

    name: ClassVar[str] = "XNES"

    def __init__(
        self,
        dim: int,
        pop_size: int | None = None,
        sigma0: float = 0.25,
        x0: Sequence[float] | np.ndarray | None = None,
        eta_mu: float = 1.0,
        eta_sigma: float | None = None,
        eta_B: float | None = None,
        bounds: str = "mirror",
    ) -> None:
        super().__init__(dim, pop_size, sigma0, x0, bounds)
        d = self.dim
        default = (9.0 + 3.0 * math.log(d)) / (5.0 * d * math.sqrt(d))
        self.eta_mu = float(eta_mu)
        self.eta_sigma = default if eta_sigma is None else float(eta_sigma)
        self.eta_B = default if eta_B is None else float(eta_B)
        self.sigma = self.sigma0
        self.B = np.eye(d)

    def _config(self) -> dict:
        return {"dim": self.dim, "pop_size": self.pop_size, "sigma0": self.sigma0, "x0": self.x0,
                "eta_mu": self.eta_mu, "eta_sigma": self.eta_sigma, "eta_B": self.eta_B,
                "bounds": self.bounds}

    def _raw_state(self) -> dict:
        return {"mu": self.mu, "sigma": self.sigma, "B": self.B}

    def _load_raw_state(self, raw: dict) -> None:
        self.mu, self.sigma, self.B = raw["mu"], float(raw["sigma"]), raw["B"]

    def _sample(self, s: np.ndarray) -> np.ndarray:
        return self.mu + self.sigma * (s @ self.B.T)

    def _update(self, s: np.ndarray, u: np.ndarray) -> None:
        d = self.dim
        g_delta = u @ s
        g_M = (s.T * u) @ s - u.sum() * np.eye(d)
        g_sigma = np.trace(g_M) / d
        g_B = g_M - g_sigma * np.eye(d)
        self.mu = self.mu + self.eta_mu * self.sigma * (self.B @ g_delta)
        self.sigma = float(self.sigma * math.exp(0.5 * self.eta_sigma * g_sigma))
        self.B = self.B @ _expm_sym(0.5 * self.eta_B * g_B)


class SNES(_NES):
    """Separable natural evolution strategies (Wierstra et al. 2014, Algorithm 6).

    Diagonal Gaussian ``N(mu, diag(sigma)^2)``; with ``s_k ~ N(0, I)``, ``z_k = mu + sigma * s_k``::

        grad_mu    = sum_k u_k s_k
        grad_sigma = sum_k u_k (s_k^2 - 1)
        mu    <- mu + eta_mu sigma * grad_mu
        sigma <- sigma * exp(eta_sigma / 2 grad_sigma)

    Defaults (Table 1): ``eta_mu = 1``, ``eta_sigma = (3 + ln d) / (5 sqrt(d))``,
    ``lambda = 4 + floor(3 ln d)``.

    Args:
        dim: ``d``.
        pop_size: ``lambda``.
        sigma0: initial ``sigma`` (all coordinates) in gene units.
        x0: initial ``mu`` (default the centre of the box).
        eta_mu, eta_sigma: learning rates (``None`` = paper default).
        bounds: ``"mirror"`` or ``"clip"``.
    """

    name: ClassVar[str] = "SNES"

    def __init__(
        self,
        dim: int,
        pop_size: int | None = None,
        sigma0: float = 0.25,
        x0: Sequence[float] | np.ndarray | None = None,
        eta_mu: float = 1.0,
        eta_sigma: float | None = None,
        bounds: str = "mirror",
    ) -> None:
        super().__init__(dim, pop_size, sigma0, x0, bounds)
        self.eta_mu = float(eta_mu)
        self.eta_sigma = (3.0 + math.log(self.dim)) / (5.0 * math.sqrt(self.dim)) if eta_sigma is None \
            else float(eta_sigma)
        self.sigma = np.full(self.dim, self.sigma0)

    def _config(self) -> dict:
        return {"dim": self.dim, "pop_size": self.pop_size, "sigma0": self.sigma0, "x0": self.x0,
                "eta_mu": self.eta_mu, "eta_sigma": self.eta_sigma, "bounds": self.bounds}

    def _raw_state(self) -> dict:
        return {"mu": self.mu, "sigma": self.sigma}

    def _load_raw_state(self, raw: dict) -> None:
        self.mu, self.sigma = raw["mu"], raw["sigma"]

    def _sample(self, s: np.ndarray) -> np.ndarray:
        return self.mu + self.sigma * s

    def _update(self, s: np.ndarray, u: np.ndarray) -> None:
        self.mu = self.mu + self.eta_mu * self.sigma * (u @ s)
        self.sigma = self.sigma * np.exp(0.5 * self.eta_sigma * (u @ (s * s - 1.0)))
