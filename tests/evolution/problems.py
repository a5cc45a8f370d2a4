"""Cheap, module-level (picklable) episode functions with known answers for the evolution tests."""

import os
import time

import numpy as np

from swarm2d.seeding import rng_from_seed

TARGET = np.linspace(0.2, 0.8, 10)
NOISE = 0.01


def sphere_episode(genome, seeds):
    """``-|x - TARGET[:dim]|^2 + 0.01 * N(0, 1)`` per trial (noise from the trial's seed); ``(n_trials,)``."""
    x = np.asarray(genome, dtype=np.float64)
    base = -float(np.sum((x - TARGET[: x.shape[0]]) ** 2))
    return np.array([base + NOISE * rng_from_seed(s, "sensor_noise").standard_normal() for s in seeds])


def raising_episode(genome, seeds):
    """Like :func:`sphere_episode`, but raises for a genome whose first gene is negative."""
    if genome[0] < 0:
        raise RuntimeError(f"episode blew up for genome starting with {genome[0]}")
    return sphere_episode(genome, seeds)


def crashing_episode(genome, seeds):
    """Like :func:`sphere_episode`, but the worker process dies (``os._exit``) on a negative first gene."""
    if genome[0] < 0:
        os._exit(17)
    return sphere_episode(genome, seeds)


def dict_episode(genome, seeds):
    """Genomes as JSON-able dicts ``{"x": [...]}`` (as NEAT's will be)."""
    return sphere_episode(genome["x"], seeds)


def slow_sphere_episode(genome, seeds):
    """:func:`sphere_episode` that takes a little wall time (for the kill -9 test)."""
    time.sleep(0.002)
    return sphere_episode(genome, seeds)


class _HangOnce:
    """State of :func:`hang_once_episode` (module level, so that executors that pickle the episode function
    by reference, dask's, share it with their in-process workers)."""

    def __init__(self):
        self.arm(None)

    def arm(self, genome) -> None:
        import threading
        self.genome = None if genome is None else np.asarray(genome)
        self.release, self.lock, self.calls = threading.Event(), threading.Lock(), 0


HANG = _HangOnce()


def hang_once_episode(genome, seeds):
    """:func:`sphere_episode`, except that the first call for the armed genome blocks until
    ``HANG.release`` is set (at most 30 s): a hung worker of an executor that cannot be restarted."""
    if HANG.genome is not None and np.array_equal(genome, HANG.genome):
        with HANG.lock:
            HANG.calls += 1
            first = HANG.calls == 1
        if first:
            HANG.release.wait(30.0)
    return sphere_episode(genome, seeds)
