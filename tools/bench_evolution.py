"""Overheads of the evolution infrastructure: strategy ask/tell, evaluation per executor, checkpoints.

Usage: ``python tools/bench_evolution.py [--workers 2] [--dim 100] [--pop 100]``. Prints a table; the
episode is a trivial numpy function, so the figures are the infrastructure's own cost per generation.
On a small, busy machine run it with ``OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1``: multi-threaded BLAS
oversubscribing 2 cores made CMA-ES/xNES at dim 100 20-80x slower here (287 ms vs 14 ms per generation).
"""

from __future__ import annotations

import argparse
import tempfile
import time

import numpy as np

from neuro.strategy import make_strategy
from swarm2d.evaluation import evaluate, make_executor
from swarm2d.runfiles import CheckpointManager
from swarm2d.seeding import SeedTree, rng_from_seed


def cheap_episode(genome, seeds):
    """``-|x - 0.5|^2`` plus seeded noise per trial."""
    x = np.asarray(genome)
    return np.array([-np.sum((x - 0.5) ** 2) + 0.01 * rng_from_seed(s, "sensor_noise").standard_normal()
                     for s in seeds])


def _time(fn, reps: int) -> float:
    fn()  # warm up (pools, imports)
    t0 = time.perf_counter()
    for _ in range(reps):
        fn()
    return (time.perf_counter() - t0) / reps


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--dim", type=int, default=100)
    ap.add_argument("--pop", type=int, default=100)
    ap.add_argument("--trials", type=int, default=4)
    args = ap.parse_args()
    rng = np.random.default_rng(0)
    print(f"dim {args.dim}, population {args.pop}, {args.trials} trials\n")
    print(f"{'what':34s} {'ms / generation':>16s}")
    for name in ("GA", "CMAES", "XNES", "SNES"):
        s = make_strategy(name, dim=args.dim, pop_size=args.pop)

        def step(s=s):
            X = s.ask(rng)
            s.tell(-np.sum((X - 0.5) ** 2, axis=1))

        print(f"{name + ' ask+tell':34s} {1e3 * _time(step, 20):16.2f}")
        print(f"{name + ' state_dict (20 gens)':34s} {1e3 * _time(s.state_dict, 5):16.2f}")
    genomes = rng.random((args.pop, args.dim))
    seeds = SeedTree(1).trial_seeds(0, args.trials)
    for kind in ("serial", "process", "dask"):
        try:
            kw = {"processes": True} if kind == "dask" else {}
            with make_executor(kind, args.workers, **kw) as ex:
                t = _time(lambda ex=ex: evaluate(cheap_episode, genomes, seeds, ex), 5)
            print(f"{'evaluate on ' + kind:34s} {1e3 * t:16.2f}")
        except RuntimeError as exc:
            print(f"{'evaluate on ' + kind:34s} {'n/a':>16s}  ({exc})")
    s = make_strategy("CMAES", dim=args.dim, pop_size=args.pop)
    for _ in range(50):
        X = s.ask(rng)
        s.tell(-np.sum((X - 0.5) ** 2, axis=1))
    with tempfile.TemporaryDirectory() as d:
        m = CheckpointManager(d, config_hash="bench", keep=2)
        counter = iter(range(1, 10**6))
        t = _time(lambda: m.save(next(counter), {"strategy": s.state_dict()}), 5)
    print(f"{'checkpoint CMAES after 50 gens':34s} {1e3 * t:16.2f}")


if __name__ == "__main__":
    main()
