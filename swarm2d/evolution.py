"""The generic generation loop: ask, evaluate, tell, record, checkpoint (thesis 3.1.4's three steps).

:func:`run` drives any :class:`neuro.strategy.Strategy` (GA, CMA-ES, xNES, SNES, NEAT) with any
episode function and executor. Per generation ``g`` (0-based)::

    genomes = strategy.ask(rng)                          # rng: the run's persistent "strategy" stream
    seeds   = seed_tree.trial_seeds(g, trials)           # shared by every genome of generation g
    F       = evaluate(fitness_fn, genomes, seeds, executor)     # (pop, trials), NaN rows = failed
    fitness = aggregate(F, axis=1)                       # (pop,), mean by default; a NaN trial -> NaN
    [re-evaluate the K best on M more trials; fitness = aggregate over all trials + M]   (opt-in)
    strategy.tell(fitness)

Evaluation variants (``algorithm.evaluation`` in a config; docs/evolution.md section 5): ``seeds``
``"common"`` (default, the thesis's and the original's: every genome of a generation on the same trial
seeds, common random numbers) or ``"independent"`` (genome ``i`` on ``seed_tree.genome_trial_seeds(g, i,
trials)``); ``reevaluate_elites = K`` re-evaluates the ``K`` genomes of highest fitness on ``M``
(``reevaluate_trials``, default ``trials``) further trials, the trial indices ``trials .. trials + M - 1``
of the same branch of the seed tree, and their fitness becomes the aggregate of all ``trials + M``. Every
seed comes from the tree, so results stay identical on any executor and worker count.

then a history record is appended (its columns: :data:`swarm2d.runfiles.HISTORY_FIELDS`) and, every
``every`` generations (and after the last), a checkpoint is written
(:class:`swarm2d.runfiles.CheckpointManager`) holding the strategy state, the RNG state, the history and
the generation. Resuming from the newest checkpoint continues exactly: the final history, without its
wall-clock fields (:data:`WALL_CLOCK_KEYS`), equals that of a run that was never stopped. Ctrl-C writes
a checkpoint of the last completed generation before ``KeyboardInterrupt`` propagates.
"""

from __future__ import annotations

import concurrent.futures as cf
import logging
import math
import os
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from neuro.strategy import Strategy, as_fitness
from swarm2d.checkpoint import CheckpointError, config_hash
from swarm2d.evaluation import EpisodeFn, Evaluator
from swarm2d.runfiles import CheckpointManager
from swarm2d.seeding import SeedTree, generator_from_state, generator_state

__all__ = ["run", "RunResult", "WALL_CLOCK_KEYS", "AGGREGATES", "SEED_MODES", "run_config",
           "strip_wall_clock", "reevaluate_elites", "make_experiment_strategy", "strategy_from_run",
           "differences"]

log = logging.getLogger("swarm2d.evolution")

WALL_CLOCK_KEYS = ("wall_time_s", "evals_per_s")
"""History fields that depend on the machine and the moment, excluded from reproducibility checks."""

AGGREGATES: dict[str, Callable[..., np.ndarray]] = {"mean": np.mean, "median": np.median, "min": np.min}
"""How the ``(pop, trials)`` fitness of the trials combine into one fitness per genome."""

SEED_MODES = ("common", "independent")
"""``algorithm.evaluation.seeds``: trial seeds shared by the generation (common random numbers, the
thesis's and the default) or drawn per genome."""

PAYLOAD_KIND = "swarm2d-evolution"


@dataclass
class RunResult:
    """What :func:`run` returns.

    Attributes:
        strategy: the strategy after the last generation (a rebuilt object when resumed).
        history: one record per generation (see :func:`run`).
        generations: completed generations.
        best_genome: ``strategy.best()[0]`` (``None`` if every genome ever failed).
        best_fitness: ``strategy.best()[1]`` (``-inf`` if every genome ever failed).
        checkpoint: the last checkpoint written or loaded (``None`` without a checkpoint directory).
        resumed_from: generation the run resumed from (``None`` for a fresh run).
        out_of_time: the run ended at its ``max_time`` budget before ``n_generations``.
    """

    strategy: Strategy
    history: list[dict] = field(default_factory=list)
    generations: int = 0
    best_genome: Any = None
    best_fitness: float = -math.inf
    checkpoint: Path | None = None
    resumed_from: int | None = None
    out_of_time: bool = False


def strip_wall_clock(history: list[dict]) -> list[dict]:
    """History records without :data:`WALL_CLOCK_KEYS` (for comparing runs)."""
    return [{k: v for k, v in rec.items() if k not in WALL_CLOCK_KEYS} for rec in history]


def run_config(strategy: Strategy, fitness_fn: EpisodeFn, trials: int, seed_tree: SeedTree,
               aggregate: str, config: Any, evaluation: dict | None = None) -> dict:
    """What a checkpoint must agree with to be resumed (its hash goes into every checkpoint).

    ``n_generations``, the executor, ``every`` and ``keep`` are not part of it: a run may be resumed on
    another machine, with another executor, and for more generations. ``evaluation`` (the non-default
    evaluation variants) is included only when given, so runs with the defaults keep their hash.
    """
    out = {
        "strategy": strategy.name,
        "fitness_fn": f"{getattr(fitness_fn, '__module__', '?')}.{getattr(fitness_fn, '__qualname__', '?')}",
        "trials": int(trials),
        "run_seed": seed_tree.run_seed,
        "aggregate": aggregate,
        "config": config,
    }
    if evaluation:
        out["evaluation"] = evaluation
    return out


def _genome_seeds(seed_tree: SeedTree, g: int, indices: Sequence[int], start: int, stop: int,
                  mode: str) -> list[list[tuple[int, ...]]]:
    """Trial seeds ``start .. stop - 1`` of generation ``g`` for the genomes ``indices`` (one list each).

    ``common``: ``(run_seed, g, BRANCH_TRIAL, t)`` for every genome; ``independent``:
    ``(run_seed, g, BRANCH_GENOME, i, t)`` for genome ``i``.
    """
    if mode == "common":
        shared = seed_tree.trial_seeds(g, stop)[start:]
        return [shared] * len(indices)
    return [seed_tree.genome_trial_seeds(g, int(i), stop)[start:] for i in indices]


def reevaluate_elites(evaluator: Evaluator, genomes: Any, F: np.ndarray, fitness: np.ndarray, agg: Callable,
                      seed_tree: SeedTree, g: int, k: int, extra_trials: int, mode: str) -> int:
    """Re-evaluate the ``k`` genomes of highest ``fitness`` (failed ones excluded) on ``extra_trials``
    further trials and overwrite their ``fitness`` in place with the aggregate over all their trials.

    Ties are broken by population order (stable sort), so the choice is deterministic. The further trials
    are trials ``n .. n + extra_trials - 1`` (``n = F.shape[1]``) of the seed-tree branch of ``mode``.

    Returns:
        the number of episodes run.
    """
    if k <= 0 or extra_trials <= 0:
        return 0
    order = np.argsort(-as_fitness(fitness), kind="stable")[:k]
    elites = [int(i) for i in order if np.isfinite(fitness[i])]
    if not elites:
        return 0
    n = F.shape[1]
    F2 = evaluator([genomes[i] for i in elites],
                   genome_seeds=_genome_seeds(seed_tree, g, elites, n, n + extra_trials, mode))
    with np.errstate(invalid="ignore"):
        for row, i in enumerate(elites):
            fitness[i] = float(agg(np.concatenate([F[i], F2[row]])))
    return int(F2.size)


def _record(g: int, fitness: np.ndarray, strategy: Strategy, n_evals: int, wall: float) -> dict:
    ok = fitness[~np.isnan(fitness)]
    try:
        best_ever = float(strategy.best()[1])
    except RuntimeError:
        best_ever = -math.inf
    return {
        "generation": g,
        "best": float(np.max(as_fitness(fitness))) if fitness.size else -math.inf,
        "mean": float(np.mean(ok)) if ok.size else math.nan,
        "median": float(np.median(ok)) if ok.size else math.nan,
        "best_ever": best_ever,
        "n_failed": int(fitness.size - ok.size),
        "evaluations": n_evals,
        "wall_time_s": wall,
        "evals_per_s": (fitness.size / wall) if wall > 0 else math.inf,
        **strategy.generation_stats(),
    }


def run(
    strategy: Strategy,
    fitness_fn: EpisodeFn,
    n_generations: int,
    trials: int = 1,
    seed_tree: SeedTree | int = 0,
    executor: cf.Executor | None = None,
    checkpoint_dir: str | os.PathLike | None = None,
    every: int = 1,
    keep: int = 3,
    resume: bool = False,
    progress: Callable[[dict], None] | None = None,
    *,
    config: Any = None,
    aggregate: str = "mean",
    batch_size: int | None = None,
    seeds: str = "common",
    reevaluate: int = 0,
    reevaluate_trials: int | None = None,
    batch_timeout: float | None = None,
    on_resume: Callable[[list[dict], Strategy], None] | None = None,
    max_time: float | None = None,
) -> RunResult:
    """Evolve for ``n_generations`` generations (in total, counting those before a resume).

    Args:
        strategy: a fresh strategy (on resume it is replaced by ``type(strategy).from_state(saved)``).
        fitness_fn: module-level ``fn(genome, seeds) -> (trials,)`` fitness (maximised).
        n_generations: total number of generations.
        trials: trials per genome; the seeds of generation ``g`` are ``seed_tree.trial_seeds(g, trials)``.
        seed_tree: the run's :class:`SeedTree` (or its run seed).
        executor: any ``concurrent.futures.Executor`` (``None`` = serial).
        checkpoint_dir: where checkpoints go (``None`` = no checkpoints).
        every: checkpoint every ``every`` generations (the last generation is always saved).
        keep: number of newest checkpoints kept.
        resume: continue from the newest checkpoint in ``checkpoint_dir`` (a fresh start if there is none).
        progress: called with each new history record.
        config: the experiment configuration (JSON-able); its hash guards resumes.
        aggregate: ``"mean"``, ``"median"`` or ``"min"`` over the trials.
        batch_size: genomes per executor task (default: see :class:`~swarm2d.evaluation.Evaluator`).
        seeds: ``"common"`` (every genome of a generation on the same trial seeds, the default) or
            ``"independent"`` (per-genome trial seeds), :data:`SEED_MODES`.
        reevaluate: re-evaluate this many best genomes of each generation before ``tell`` (0 = off);
            see :func:`reevaluate_elites`.
        reevaluate_trials: further trials per re-evaluated genome (default ``trials``).
        batch_timeout: seconds without any finished batch after which the pending batches are declared
            stalled, the workers restarted and the batches resubmitted (default: adaptive, see
            :class:`~swarm2d.evaluation.Evaluator`).
        on_resume: called with ``(history, strategy)`` restored from the checkpoint, before the first new
            generation (the CLI rewrites history.csv and best_genome.json from them).
        max_time: a budget of generation time, seconds: the run also ends (checkpoint written, as after
            its last generation) after the first generation at which the history's ``wall_time_s`` sum,
            before a resume included, reaches it; ``RunResult.out_of_time`` tells. ``None``: no budget.

    History record per generation: ``generation``, ``best`` / ``mean`` / ``median`` fitness of the
    generation (mean and median over non-failed genomes, ``best`` is ``-inf`` if all failed), ``best_ever``,
    ``n_failed``, ``evaluations`` (cumulative episodes), ``wall_time_s``, ``evals_per_s``.

    Raises:
        CheckpointError: resuming from an invalid or foreign checkpoint, or starting fresh (``resume=False``)
            in a directory that already holds checkpoints (they are never overwritten).
    """
    if isinstance(seed_tree, (int, np.integer)):
        seed_tree = SeedTree(int(seed_tree))
    if aggregate not in AGGREGATES:
        raise ValueError(f"unknown aggregate {aggregate!r}; valid: {', '.join(AGGREGATES)}")
    if trials < 1:
        raise ValueError(f"trials must be >= 1, got {trials}")
    if seeds not in SEED_MODES:
        raise ValueError(f"unknown seeds mode {seeds!r}; valid: {', '.join(SEED_MODES)}")
    if reevaluate < 0:
        raise ValueError(f"reevaluate must be >= 0, got {reevaluate}")
    if max_time is not None and not max_time > 0:
        raise ValueError(f"max_time must be > 0 seconds, got {max_time}")
    extra_trials = trials if reevaluate_trials is None else int(reevaluate_trials)
    if extra_trials < 1:
        raise ValueError(f"reevaluate_trials must be >= 1, got {reevaluate_trials}")
    agg = AGGREGATES[aggregate]
    evaluator = Evaluator(fitness_fn, executor, batch_size, timeout=batch_timeout)
    evaluation = {}
    if seeds != "common":
        evaluation["seeds"] = seeds
    if reevaluate:
        evaluation.update(reevaluate_elites=int(reevaluate), reevaluate_trials=extra_trials)
    chash = config_hash(run_config(strategy, fitness_fn, trials, seed_tree, aggregate, config, evaluation))

    manager = None
    if checkpoint_dir is not None:
        manager = CheckpointManager(checkpoint_dir, config_hash=chash, every=every, keep=keep)
        for p in manager.remove_stale_temporaries():
            log.info("removed %s (left by a checkpoint write that was killed)", p)

    rng = seed_tree.run_rng("strategy")
    history: list[dict] = []
    start = 0
    result = RunResult(strategy=strategy)
    if manager is not None:
        if resume:
            ckpt = manager.load_latest()
            if ckpt is not None:
                payload = ckpt["payload"]
                path = ckpt["path"]
                if payload.get("kind") != PAYLOAD_KIND or payload.get("strategy_name") != strategy.name:
                    raise CheckpointError(f"checkpoint {path}: not a {strategy.name} evolution checkpoint")
                strategy, rng, history, start = _restore(payload, type(strategy), path, ckpt["generation"])
                result.checkpoint, result.resumed_from = path, start
                if on_resume is not None:
                    on_resume(list(history), strategy)
                log.info("resumed from %s at generation %d", path, start)
            else:
                log.info("no checkpoint in %s; starting a fresh run", manager.directory)
        elif manager.latest() is not None:
            raise CheckpointError(
                f"checkpoint {manager.latest()}: the directory already holds checkpoints; pass resume=True "
                f"or choose an empty directory (checkpoints are never overwritten)"
            )

    def snapshot(done: int) -> dict:
        return {
            "kind": PAYLOAD_KIND,
            "strategy_name": strategy.name,
            "strategy": strategy.state_dict(),
            "rng_states": {"strategy": generator_state(rng)},
            "generation": done,
            "history": history[:done],
        }

    n_evals = history[-1]["evaluations"] if history else 0
    last_saved = start if result.checkpoint is not None else None
    done = start
    last_state: dict | None = None

    def spent() -> bool:  # the max_time budget is spent
        return max_time is not None and sum(r["wall_time_s"] for r in history) >= max_time

    result.out_of_time = start < n_generations and spent()  # resumed with a budget already spent
    try:
        for g in range(start if not result.out_of_time else n_generations, n_generations):
            t0 = time.perf_counter()
            genomes = strategy.ask(rng)
            if seeds == "common":
                F = evaluator(genomes, seed_tree.trial_seeds(g, trials))
            else:
                F = evaluator(genomes, genome_seeds=_genome_seeds(seed_tree, g, range(len(genomes)), 0,
                                                                  trials, seeds))
            with np.errstate(invalid="ignore"):
                fitness = np.asarray(agg(F, axis=1), dtype=np.float64)
            n_evals += F.size
            n_evals += reevaluate_elites(evaluator, genomes, F, fitness, agg, seed_tree, g, reevaluate,
                                         extra_trials, seeds)
            strategy.tell(fitness)
            history.append(_record(g, fitness, strategy, n_evals, time.perf_counter() - t0))
            done = g + 1
            last_state = snapshot(done)
            out_of_time = done < n_generations and spent()
            if manager is not None and (manager.due(done) or done == n_generations or out_of_time):
                with _signals_deferred():  # a signal blocked meanwhile is raised on exit: after last_saved
                    result.checkpoint = manager.save(done, last_state)
                    last_saved = done
            if progress is not None:
                progress(history[-1])
            if out_of_time:
                result.out_of_time = True
                break
    except KeyboardInterrupt:
        # the checkpoint of the last completed generation, unless it is on disk: a signal that reached the
        # process on another thread (an executor's) interrupts the main thread even while it is blocked
        # there, possibly after the save's rename (the file is complete then) but before last_saved is set
        if (manager is not None and last_state is not None and last_saved != last_state["generation"]
                and not manager.path_for(last_state["generation"]).exists()):
            with _signals_deferred():  # a second Ctrl-C / SIGTERM waits until the file is complete
                path = manager.save(last_state["generation"], last_state)
            log.warning("interrupted: wrote checkpoint %s (generation %d)", path, last_state["generation"])
        raise

    result.strategy = strategy
    result.history = history
    result.generations = max(done, start)
    try:
        result.best_genome, result.best_fitness = strategy.best()
    except RuntimeError:
        pass
    return result


def _restore(payload: dict, cls: type, path: Path, generation: int) -> tuple[Strategy, Any, list[dict], int]:
    """``(strategy, rng, history, generation)`` of a checkpoint payload; a malformed field is one
    :class:`CheckpointError` naming it (the checksum only proves the file is as written, not well formed)."""
    def bad(field: str, why: str) -> CheckpointError:
        return CheckpointError(f"checkpoint {path}: payload.{field}: {why}")
    start = payload.get("generation")
    if isinstance(start, bool) or not isinstance(start, int) or start != generation:
        raise bad("generation", f"expected the file's generation {generation}, got {str(start)[:40]!r}")
    history = payload.get("history")
    if (not isinstance(history, list) or len(history) != start
            or not all(isinstance(r, dict) for r in history)):
        raise bad("history", f"expected a list of {start} generation records")
    try:
        strategy = cls.from_state(payload["strategy"])
    except (KeyError, TypeError, ValueError, IndexError, AttributeError) as exc:
        raise bad("strategy", f"not a valid {cls.__name__} state "
                              f"({type(exc).__name__}: {str(exc)[:80]})") from None
    try:
        rng = generator_from_state(payload["rng_states"]["strategy"])
    except (KeyError, TypeError, ValueError, IndexError, AttributeError) as exc:
        raise bad("rng_states", f"not a generator state ({type(exc).__name__}: {str(exc)[:80]})") from None
    return strategy, rng, list(history), start


def strategy_from_run(strategy: Strategy, source: str | os.PathLike) -> tuple[Strategy, Path, int]:
    """``strategy`` replaced by the population of another run's checkpoint: incremental evolution.

    The new run starts where ``source`` stopped (a run directory: its newest checkpoint; or a checkpoint
    file): its population, species and innovation history (NEAT) or its search distribution (ES), with
    the best-so-far forgotten, so that the new run's best genome is one scored by its own fitness. Its
    first generation is bred from the source's last population as ranked by the source's fitness (as a
    resume would), every later one by this run's. The source's config may differ in the world, the
    fitness and the evaluation (a shaping schedule: evolve experiment 2 with every robot told the task,
    then go on with only one told); the strategy's configuration (network spec and hyperparameters, or
    dimension and population size) must be the same.

    Returns:
        ``(strategy, checkpoint file, generations the source had completed)``.

    Raises:
        CheckpointError: the source holds no checkpoint, is invalid, or is of another strategy or
            strategy configuration (one line naming the file and the first differing key).
    """
    from neuro.strategy import BestTracker, decode_state, encode_state
    from swarm2d.runfiles import RunDir, load_checkpoint

    src = Path(source)
    if src.is_dir():
        newest = RunDir(src).newest_checkpoint()
        if newest is None:
            raise CheckpointError(f"{src}: no checkpoint to start from (a run directory of swarm2d evolve, "
                                  f"or one of its checkpoints/*.json)")
        src = newest[1]
    ckpt = load_checkpoint(src)
    payload = ckpt["payload"]
    if payload.get("kind") != PAYLOAD_KIND or payload.get("strategy_name") != strategy.name:
        raise CheckpointError(f"checkpoint {src}: not a {strategy.name} evolution checkpoint "
                              f"(it holds {payload.get('strategy_name')!r})")
    seeded, _rng, _history, done = _restore(payload, type(strategy), src, ckpt["generation"])
    want, got = strategy.state_dict()["config"], seeded.state_dict()["config"]  # JSON-safe: == compares
    if want != got:
        key = differences(want, got, "config")[0]
        raise CheckpointError(f"checkpoint {src}: its {strategy.name} configuration differs from this run's "
                              f"at {key} (the genomes would not fit; start from a run of the same network "
                              f"and strategy settings)")
    raw = decode_state(seeded.state_dict())
    raw["best"] = BestTracker().state()
    return type(strategy).from_state(encode_state(raw)), src, done


def differences(a: Any, b: Any, path: str = "") -> list[str]:
    """The JSON paths at which two JSON-like values differ, in key order (a key on one side only is a
    difference at that key; lists of different lengths differ as a whole)."""
    if isinstance(a, dict) and isinstance(b, dict):
        out = []
        for k in sorted(set(a) | set(b), key=str):
            sub = f"{path}.{k}" if path else str(k)
            if k not in a or k not in b:
                out.append(sub)
            elif a[k] != b[k]:
                out.extend(differences(a[k], b[k], sub))
        return out
    if isinstance(a, list) and isinstance(b, list) and len(a) == len(b):
        return [d for i, (x, y) in enumerate(zip(a, b, strict=True)) if x != y
                for d in differences(x, y, f"{path}[{i}]")]
    return [path] if a != b else []


def make_experiment_strategy(experiment):
    """The strategy the ``algorithm`` section asks for, sized to the network's parameter space."""
    from neuro.strategy import get_strategy_class, make_strategy
    from swarm2d.config import param_space, population_config
    alg = experiment.algorithm
    pop = population_config(experiment)
    cls = get_strategy_class(alg.name)
    if cls.evolves_topology:
        return cls.from_topology(experiment.topology, pop, population_size=alg.population_size)
    space, _ = param_space(experiment)
    kw: dict[str, Any] = {"dim": space.size, "pop_size": alg.population_size}
    params = pop["params"]
    if "sigma" in params:
        kw["sigma0" if alg.name != "GA" else "sigma_mutation"] = float(params["sigma"])
    if alg.name == "GA" and "elites" in params:
        kw["n_elite"] = int(params["elites"])
    return make_strategy(alg.name, **kw)


class _signals_deferred:
    """Block SIGINT and SIGTERM while active (main thread, POSIX); they are delivered on exit."""

    def __enter__(self):
        import signal
        self._old = None
        if hasattr(signal, "pthread_sigmask"):
            import threading
            if threading.current_thread() is threading.main_thread():
                self._old = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT, signal.SIGTERM})
        return self

    def __exit__(self, *exc):
        import signal
        if self._old is not None:
            signal.pthread_sigmask(signal.SIG_SETMASK, self._old)
        return False
