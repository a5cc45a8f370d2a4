"""Population-level parallel evaluation over any ``concurrent.futures.Executor`` (thesis 3.1.4).

The thesis's ``run_worker`` is here ``fn(genome, seeds) -> (n_trials,) fitness``: a module-level (hence
picklable) function that runs every trial of one genome, trial ``t`` seeded by ``seeds[t]`` (a
:data:`swarm2d.seeding.Seed`, a tuple of ints). :func:`evaluate` cuts the population into batches (the
thesis's mini batches), maps them over an executor and puts the answers back by genome index, so the
``(pop, n_trials)`` result is identical for the serial executor, a process pool of any size, MPI and dask:
no value depends on which worker ran what, or when (as long as ``fn`` depends only on its arguments).

Failures never stop a run:

* an episode that raises: that genome's row is NaN, the traceback is logged (logger
  ``swarm2d.evaluation``) with the genome index, the other genomes are unaffected;
* a worker that dies (segfault, ``os._exit``, OOM kill): every batch lost with it is retried one genome
  per task (first in parallel, then one at a time for those that fail again), the process pool being
  restarted when it broke; the genome that kills its worker when run alone gets NaN and is logged.
  Automatic restarts need an executor with a ``restart()`` method, e.g. the process pool of
  :func:`make_executor`; a plain broken ``ProcessPoolExecutor`` cannot take new work, so its remaining
  genomes get NaN (logged). Under MPI a dying rank usually aborts the whole MPI job (MPI semantics).
* a stalled batch (no batch finished within the stall limit: a stopped or hung worker) is reported in
  one WARNING line and run again: the process pool's workers are killed and restarted; on an executor
  without ``restart()`` (MPI, dask, threads) the batch is submitted once more and the first copy to
  finish is used. Either way the same seeds give the same numbers.

Executors (:func:`make_executor`): ``"serial"`` (in the calling thread), ``"process"`` (a process pool
with the ``forkserver`` start method where available, else ``spawn``: numba's threads and ``fork`` do
not mix), ``"mpi"`` (``mpi4py.futures.MPIPoolExecutor``; launch with
``mpiexec -n K python -m mpi4py.futures script.py``), ``"dask"`` (``distributed.Client.get_executor()``
on a ``LocalCluster`` or a given scheduler address).
"""

from __future__ import annotations

import concurrent.futures as cf
import contextlib
import logging
import math
import multiprocessing
import os
import time
import traceback
from collections.abc import Callable, Iterator, Sequence
from typing import Any

import numpy as np

__all__ = [
    "EpisodeFn",
    "Evaluator",
    "evaluate",
    "make_executor",
    "SerialExecutor",
    "RestartingProcessPool",
    "EXECUTORS",
    "worker_count",
]

log = logging.getLogger("swarm2d.evaluation")

EpisodeFn = Callable[[Any, Sequence[tuple[int, ...]]], Sequence[float]]
"""``fn(genome, seeds) -> (len(seeds),)`` fitness per trial; module-level so that it pickles."""

EXECUTORS = ("serial", "process", "mpi", "dask")


class SerialExecutor(cf.Executor):
    """Runs each task at once in the calling thread; the trivial executor (the default)."""

    def __init__(self) -> None:
        self._shutdown = False

    def submit(self, fn: Callable, /, *args: Any, **kwargs: Any) -> cf.Future:
        """Run ``fn(*args, **kwargs)`` now; return a finished future (exceptions go into the future)."""
        if self._shutdown:
            raise RuntimeError("cannot submit to a SerialExecutor after shutdown")
        fut: cf.Future = cf.Future()
        try:
            fut.set_result(fn(*args, **kwargs))
        except Exception as exc:  # KeyboardInterrupt/SystemExit propagate
            fut.set_exception(exc)
        return fut

    def shutdown(self, wait: bool = True, *, cancel_futures: bool = False) -> None:
        """Refuse further work."""
        self._shutdown = True


def _default_mp_context() -> multiprocessing.context.BaseContext:
    methods = multiprocessing.get_all_start_methods()
    return multiprocessing.get_context("forkserver" if "forkserver" in methods else "spawn")


class RestartingProcessPool(cf.Executor):
    """A ``ProcessPoolExecutor`` (forkserver/spawn) that :func:`evaluate` can restart after a worker died.

    Args:
        n_workers: number of worker processes (default ``os.cpu_count()``).
        start_method: ``"forkserver"`` or ``"spawn"`` (default: forkserver where available). ``"fork"`` is
            refused: numba's threading layer and fork do not mix.
    """

    def __init__(self, n_workers: int | None = None, start_method: str | None = None) -> None:
        if start_method == "fork":
            raise ValueError("start_method 'fork' is not supported (numba threads and fork do not mix); "
                             "use 'forkserver' or 'spawn'")
        self._ctx = multiprocessing.get_context(start_method) if start_method else _default_mp_context()
        self.n_workers = int(n_workers or os.cpu_count() or 1)
        self.restarts = 0
        self._pool = self._new_pool()

    def _new_pool(self) -> cf.ProcessPoolExecutor:
        return cf.ProcessPoolExecutor(max_workers=self.n_workers, mp_context=self._ctx,
                                      initializer=_quiet_worker)

    def kill_workers(self) -> list[int]:
        """SIGKILL every worker process of the current pool (stopped or hung ones included); returns
        their pids. The pool is then broken; :meth:`restart` replaces it."""
        import signal
        pids = []
        for proc in list((getattr(self._pool, "_processes", None) or {}).values()):
            with contextlib.suppress(Exception):
                os.kill(proc.pid, signal.SIGKILL)
                pids.append(proc.pid)
        return pids

    @property
    def start_method(self) -> str:
        """The multiprocessing start method in use."""
        return self._ctx.get_start_method()

    def submit(self, fn: Callable, /, *args: Any, **kwargs: Any) -> cf.Future:
        """Submit to the current pool."""
        return self._pool.submit(fn, *args, **kwargs)

    def restart(self, kill: bool = False) -> None:
        """Replace a (broken) pool by a fresh one with the same settings; ``kill`` first SIGKILLs its
        workers (a stalled pool)."""
        if kill:
            self.kill_workers()
        self._pool.shutdown(wait=not kill, cancel_futures=True)
        self._pool = self._new_pool()
        self.restarts += 1

    def shutdown(self, wait: bool = True, *, cancel_futures: bool = False) -> None:
        """Shut the pool down."""
        self._pool.shutdown(wait=wait, cancel_futures=cancel_futures)


def _quiet_worker() -> None:
    """Worker initializer: ignore SIGINT (Ctrl-C at a terminal reaches the whole process group; the main
    process handles it and ends the workers, which would otherwise print a KeyboardInterrupt traceback
    each)."""
    import signal
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def worker_count(executor: cf.Executor) -> int:
    """Best guess of how many tasks ``executor`` runs at once (only used to size batches)."""
    if isinstance(executor, SerialExecutor):
        return 1
    for attr in ("n_workers", "_max_workers"):
        n = getattr(executor, attr, None)
        if isinstance(n, int) and n > 0:
            return n
    client = getattr(executor, "_client", None)  # distributed.client.ClientExecutor
    if client is not None:
        with contextlib.suppress(Exception):
            return max(1, sum(client.nthreads().values()))
    with contextlib.suppress(Exception):
        n = executor.num_workers  # MPIPoolExecutor
        if isinstance(n, int) and n > 0:
            return n
    return os.cpu_count() or 1


def _run_batch(fn: EpisodeFn, items: list[tuple[int, Any, list]]) -> list[tuple[int, np.ndarray | None, str]]:
    """Worker side: evaluate ``(index, genome, seeds)`` items; an exception becomes ``(index, None, tb)``.

    A ``fn`` with a ``batch(genomes, seeds) -> (len(genomes), trials)`` method (e.g.
    :class:`swarm2d.episode.EpisodeFitness`, whose episodes then run in lockstep) gets the whole batch in
    one call; if that call raises, the items are run one by one so that only the failing genome is NaN.
    """
    batch = getattr(fn, "batch", None)
    if batch is not None and len(items) > 1:
        try:
            values = np.asarray(batch([g for _i, g, _s in items], [s for _i, _g, s in items]),
                                dtype=np.float64)
            if values.shape == (len(items), len(items[0][2])):
                return [(index, values[k], "") for k, (index, _g, _s) in enumerate(items)]
        except Exception:
            log.debug("batched evaluation failed; evaluating genome by genome:\n%s", traceback.format_exc())
    out = []
    for index, genome, seeds in items:
        try:
            values = np.asarray(fn(genome, seeds), dtype=np.float64)
            if values.shape != (len(seeds),):
                raise ValueError(f"fitness function returned shape {values.shape}, expected ({len(seeds)},)")
            out.append((index, values, ""))
        except Exception:
            out.append((index, None, traceback.format_exc()))
    return out


class Evaluator:
    """Evaluate populations with ``fn`` over ``executor``; see :func:`evaluate` and the module docstring.

    Args:
        fn: module-level ``fn(genome, seeds) -> (n_trials,)`` fitness.
        executor: any ``concurrent.futures.Executor``; ``None`` = :class:`SerialExecutor`.
        batch_size: genomes per task (default ``ceil(pop / (4 * workers))``: a few tasks per worker for
            load balance).

    Attributes:
        errors: ``{genome index: message}`` of the failures of the last call.
    """

    def __init__(self, fn: EpisodeFn, executor: cf.Executor | None = None, batch_size: int | None = None,
                 timeout: float | None = None, heartbeat: float | None = None):
        if batch_size is not None and batch_size < 1:
            raise ValueError(f"batch_size must be >= 1, got {batch_size}")
        if timeout is not None and not timeout > 0:
            raise ValueError(f"timeout must be > 0 s, got {timeout}")
        self.fn = fn
        self.executor = executor if executor is not None else SerialExecutor()
        self.batch_size = batch_size
        self.timeout = timeout
        self.heartbeat = heartbeat
        self.errors: dict[int, str] = {}
        self.stalls = 0
        self._longest_gap = 0.0
        self._backoff = 1.0  # doubles after each stall until a call ends without one
        self._warm = False  # whether a batch finished since the workers (re)started

    def _stall_limit(self) -> float:
        """Seconds without a finished batch before the pending ones count as stalled: ``timeout`` if given,
        else ``max(STALL_MIN_S, STALL_FACTOR x the longest gap between finished batches seen so far)``
        (before any batch finished: :data:`STALL_FIRST_S`)."""
        if self.timeout is not None:
            limit = self.timeout
        elif self._longest_gap == 0.0:
            limit = STALL_FIRST_S
        else:
            limit = max(STALL_MIN_S, STALL_FACTOR * self._longest_gap)
        if not self._warm:  # no batch finished on these workers yet: they may still be starting
            limit = max(limit, STARTUP_GRACE_S)
        return limit * self._backoff

    def __call__(
        self,
        genomes: Sequence[Any],
        seeds: Sequence[Sequence[int]] | None = None,
        *,
        genome_seeds: Sequence[Sequence[Sequence[int]]] | None = None,
    ) -> np.ndarray:
        """Fitness of every trial of every genome.

        Args:
            genomes: ``pop`` genomes (rows of a ``(pop, dim)`` array, or JSON-able dicts).
            seeds: ``n_trials`` trial seeds shared by all genomes (``SeedTree.trial_seeds``), or
            genome_seeds: ``pop`` lists of ``n_trials`` seeds, one list per genome.

        Returns:
            ``(pop, n_trials)`` float64; the row of a failed genome is all NaN.
        """
        n = len(genomes)
        if (seeds is None) == (genome_seeds is None):
            raise ValueError("give exactly one of seeds (shared) or genome_seeds (per genome)")
        if genome_seeds is not None:
            if len(genome_seeds) != n:
                raise ValueError(f"genome_seeds has {len(genome_seeds)} entries for {n} genomes")
            per = [[tuple(int(v) for v in s) for s in gs] for gs in genome_seeds]
        else:
            shared = [tuple(int(v) for v in s) for s in seeds]
            per = [shared] * n
        n_trials = len(per[0]) if n else 0
        if any(len(p) != n_trials for p in per):
            raise ValueError("every genome needs the same number of trial seeds")
        items = [(i, genomes[i], per[i]) for i in range(n)]
        result = np.full((n, n_trials), np.nan)
        self.errors = {}
        if n == 0:
            return result
        bs = self.batch_size or max(1, math.ceil(n / (4 * worker_count(self.executor))))
        batches = [items[k:k + bs] for k in range(0, n, bs)]
        lost = self._map(batches, result)
        if lost:
            log.warning("%d genome(s) lost with a worker; retrying them one per task", len(lost))
            lost = self._map([[items[i]] for i in lost], result)
        for i in lost:  # one at a time: a genome that kills its worker alone is the culprit
            still = self._map([[items[i]]], result)
            if still:
                self._fail(i, per[i], self.errors.get(i, "worker died"))
        return result

    def _fail(self, index: int, seeds: list, message: str) -> None:
        self.errors[index] = message
        log.error("genome %d failed (seeds %s), fitness set to NaN:\n%s", index, seeds[:3], message.rstrip())

    def _map(self, batches: list[list], result: np.ndarray) -> list[int]:
        """Run ``batches``; fill ``result``; return the indices lost with a dead worker (to retry)."""
        futures: dict[cf.Future, list] = {}
        lost: list[int] = []
        broken = False
        self._restarted = False
        try:
            for batch in batches:
                try:
                    futures[self.executor.submit(_run_batch, self.fn, batch)] = batch
                except Exception as exc:  # e.g. BrokenProcessPool at submit time
                    broken = broken or isinstance(exc, cf.BrokenExecutor)
                    lost.extend(index for index, _, _ in batch)
                    for index, _, _ in batch:
                        self.errors[index] = f"could not submit: {exc!r}"
            for fut in self._finished(futures, lost):
                batch = futures[fut]
                exc = fut.exception()
                if exc is not None:
                    broken = broken or isinstance(exc, cf.BrokenExecutor)
                    lost.extend(index for index, _, _ in batch)
                    for index, _, _ in batch:
                        self.errors[index] = f"worker failed: {exc!r}"
                    continue
                seeds_of = {index: seeds for index, _, seeds in batch}
                for index, values, tb in fut.result():
                    if values is None:
                        self._fail(index, seeds_of[index], tb)
                    else:
                        result[index] = values
                        self.errors.pop(index, None)
        except BaseException:  # KeyboardInterrupt: do not leave work queued
            for fut in futures:
                fut.cancel()
            raise
        if broken and not self._restarted:
            restart = getattr(self.executor, "restart", None)
            if restart is not None:
                log.warning("executor broke (a worker died); restarting it")
                restart()
                self._warm = False
            else:
                log.error("executor %r is broken and has no restart(); its remaining genomes get NaN "
                          "(use make_executor('process') for automatic restarts)",
                          type(self.executor).__name__)
        return sorted(lost)

    def _finished(self, futures: dict[cf.Future, list], lost: list[int]) -> Iterator[cf.Future]:
        """The futures as they finish (``as_completed``), with a heartbeat: every ``heartbeat`` s without a
        finished batch a DEBUG line; after :meth:`_stall_limit` s the pending batches count as stalled
        (a stopped or hung worker): one WARNING line, the workers are killed and restarted, and the batches'
        genomes go to ``lost`` (retried by the caller with the same seeds, so the results do not change).
        After a stall the limit doubles until a whole call finishes without one (restarted workers need their
        start-up time; a genome that hangs on its own is retried with ever longer limits, then set to NaN).
        Executors with ``restart()`` (the process pool of :func:`make_executor`) are recovered that way.
        The others (MPI, dask, thread pools), whose workers cannot be killed from here, get every stalled
        batch submitted once more: the first of the two copies to finish is used (the same seeds give the
        same numbers), the other is cancelled or abandoned, and the run goes on if any worker is alive. A
        serial executor has finished every future already."""
        pending = set(futures)
        recoverable = callable(getattr(self.executor, "restart", None))
        serial = isinstance(self.executor, SerialExecutor)
        twin: dict[cf.Future, cf.Future] = {}  # a resubmitted batch's two futures, each to the other
        delivered: set[int] = set()  # id() of the batches already yielded (through either copy)
        last = time.monotonic()
        while pending:
            limit = self._stall_limit()
            beat = self.heartbeat or min(HEARTBEAT_S, limit / 4)
            done, pending = cf.wait(pending, timeout=None if serial else beat, return_when=cf.FIRST_COMPLETED)
            now = time.monotonic()
            if done:
                if self._warm and self._backoff == 1.0:  # gaps of starting workers are not typical
                    self._longest_gap = max(self._longest_gap, now - last)
                self._warm = True
                last = now
                for fut in done:
                    other = twin.get(fut)
                    if id(futures[fut]) in delivered:
                        continue
                    if other is not None and other in pending:
                        if fut.exception() is not None:
                            continue  # its copy may still succeed
                        other.cancel()
                        pending.discard(other)
                    delivered.add(id(futures[fut]))
                    yield fut
                continue
            idle = now - last
            log.debug("heartbeat: %d batch(es) pending, none finished for %.1f s (stall limit %.0f s)",
                      len(pending), idle, limit)
            if idle < limit:
                continue
            if not recoverable:
                self._resubmit(futures, pending, twin, idle)
                last = now
                continue
            n_genomes = sum(len(futures[f]) for f in pending)
            for fut in pending:  # not cancelled: the killed pool fails them itself (a cancelled future
                # there makes its manager thread die on InvalidStateError in Python 3.11)
                for index, _, _ in futures[fut]:
                    lost.append(index)
                    self.errors[index] = f"stalled: no batch finished for {idle:.0f} s"
            self.stalls += 1
            self._backoff *= 2.0
            kill = getattr(self.executor, "kill_workers", None)
            pids = kill() if kill is not None else []
            log.warning("%d batch(es) (%d genome(s)) made no progress for %.0f s (a stopped or hung "
                        "worker?); killed worker(s) %s, restarted the pool and resubmitted them",
                        len(pending), n_genomes, idle, ", ".join(map(str, pids)) or "?",
                        extra={"notice": True})
            if kill is not None:
                self.executor.restart(kill=True)  # do not wait for the killed pool
            else:
                self.executor.restart()
            self._restarted = True
            self._warm = False
            return
        self._backoff = 1.0  # every batch of this call finished: the (restarted) workers are up

    def _resubmit(self, futures: dict[cf.Future, list], pending: set[cf.Future],
                  twin: dict[cf.Future, cf.Future], idle: float) -> None:
        """A stall on an executor without ``restart()``: submit every stalled batch that has no copy yet
        once more (one WARNING line); a batch whose two copies both stall is waited for (the limit
        doubles)."""
        again = [f for f in pending if f not in twin]
        stalled = len(pending)
        for fut in again:
            try:
                copy = self.executor.submit(_run_batch, self.fn, futures[fut])
            except Exception:  # a broken or shut-down executor: keep waiting for the original
                continue
            futures[copy] = futures[fut]
            twin[fut], twin[copy] = copy, fut
            pending.add(copy)
        self.stalls += 1
        self._backoff *= 2.0
        n_genomes = sum(len(futures[f]) for f in again)
        log.warning("%d batch(es) (%d genome(s)) made no progress for %.1f s (a stopped or hung worker?); "
                    "%s", stalled, n_genomes, idle,
                    f"resubmitted {len(again)} of them to the {type(self.executor).__name__} (its workers "
                    "cannot be restarted from here; the first copy to finish is used)" if again else
                    "every one was resubmitted once already; waiting for them", extra={"notice": True})


#: heartbeat period, s (at most; a quarter of the stall limit when that is shorter)
HEARTBEAT_S = 10.0
#: the adaptive stall limit: ``max(STALL_MIN_S, STALL_FACTOR x longest gap between finished batches)``
STALL_MIN_S = 120.0
STALL_FACTOR = 20.0
#: the stall limit before any batch finished (the first batch also pays the workers' start-up and JIT)
STALL_FIRST_S = 1800.0
#: the least stall limit while no batch has finished on the current workers (their start-up: imports,
#: numba's cache, building a world), whatever ``timeout`` says
STARTUP_GRACE_S = 60.0


def evaluate(
    fn: EpisodeFn,
    genomes: Sequence[Any],
    seeds: Sequence[Sequence[int]] | None = None,
    executor: cf.Executor | None = None,
    batch_size: int | None = None,
    *,
    genome_seeds: Sequence[Sequence[Sequence[int]]] | None = None,
) -> np.ndarray:
    """Evaluate ``genomes`` on trial ``seeds`` with ``fn`` over ``executor``.

    Args:
        fn: module-level ``fn(genome, seeds) -> (n_trials,)``.
        genomes: ``pop`` genomes.
        seeds: ``n_trials`` seeds shared by every genome (or use ``genome_seeds``).
        executor: any ``concurrent.futures.Executor``, ``None`` = serial.
        batch_size: genomes per task.
        genome_seeds: ``pop`` lists of ``n_trials`` seeds, instead of ``seeds``.

    Returns:
        ``(pop, n_trials)`` float64, NaN rows for failed genomes; identical for every executor.
    """
    return Evaluator(fn, executor, batch_size)(genomes, seeds, genome_seeds=genome_seeds)


def _missing(kind: str, module: str, extra: str) -> RuntimeError:
    return RuntimeError(
        f"executor {kind!r} needs {module}, which is not installed: pip install 'swarm2d[{extra}]'"
    )


@contextlib.contextmanager
def make_executor(kind: str = "serial", n_workers: int | None = None, **kwargs: Any) -> Iterator[cf.Executor]:
    """An executor by name, as a context manager that shuts it down.

    Args:
        kind: ``"serial"``, ``"process"``, ``"mpi"`` or ``"dask"``.
        n_workers: workers (process pool size, MPI workers to spawn, dask workers); ``None`` = default.
        **kwargs: ``process``: ``start_method``; ``mpi``: passed to ``MPIPoolExecutor``; ``dask``:
            ``address`` (connect to a running scheduler) or ``LocalCluster`` options (e.g. ``processes``).

    Raises:
        ValueError: unknown kind (lists the valid ones).
        RuntimeError: mpi4py or dask is not installed (one line with the pip command).

    Example:
        >>> with make_executor("process", 2) as ex:      # doctest: +SKIP
        ...     fit = evaluate(episode, genomes, seeds, ex)
    """
    if kind == "serial":
        ex: cf.Executor = SerialExecutor()
        try:
            yield ex
        finally:
            ex.shutdown()
    elif kind == "process":
        ex = RestartingProcessPool(n_workers, start_method=kwargs.pop("start_method", None))
        try:
            yield ex
        except BaseException:  # Ctrl-C, SIGTERM, an error: do not wait for the running batches
            ex.kill_workers()
            raise
        finally:  # waits for the (killed) workers here, where a second Ctrl-C is still handled
            ex.shutdown(wait=True, cancel_futures=True)
    elif kind == "mpi":
        try:
            from mpi4py.futures import MPIPoolExecutor
        except ImportError:
            raise _missing("mpi", "mpi4py", "mpi") from None
        if n_workers is not None:
            kwargs.setdefault("max_workers", n_workers)
        ex = MPIPoolExecutor(**kwargs)
        try:
            yield ex
        finally:
            ex.shutdown(wait=True, cancel_futures=True)
    elif kind == "dask":
        try:
            from distributed import Client, LocalCluster
        except ImportError:
            raise _missing("dask", "dask.distributed", "dask") from None
        address = kwargs.pop("address", None)
        cluster = None
        if address is None:
            kwargs.setdefault("threads_per_worker", 1)
            kwargs.setdefault("dashboard_address", None)
            if n_workers is not None:
                kwargs.setdefault("n_workers", n_workers)
            cluster = LocalCluster(**kwargs)
            client = Client(cluster)
        else:
            client = Client(address)
        try:
            # pure=False: a resubmitted batch (a stall) is a new task, not dask's cached one of the same key
            yield client.get_executor(pure=False)
        finally:
            client.close()
            if cluster is not None:
                cluster.close()
    else:
        raise ValueError(f"unknown executor {kind!r}; valid: {', '.join(EXECUTORS)}")
