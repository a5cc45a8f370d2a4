"""Episode scores of fixed genomes on two backends side by side (e.g. numba2d beside pymunk2d).

Usage::

    python tools/compare_backends.py                       # both quick configs, numba2d vs pymunk2d
    python tools/compare_backends.py --configs task_switching --genomes 8 --trials 10

Genomes are ``neuro.topology.init_params(topology, default_rng([seed, g]))`` (random, fixed by the
seed); each is scored over the same ``--trials`` episode seeds on every backend through the per-tick path
(:meth:`swarm2d.episode.EpisodeRunner.run_batch`). Prints each genome's mean total score per backend,
their difference, and across genomes the Pearson and Spearman correlations: a world that keeps the
ranking of genomes keeps what evolution selects for. Also the thread CPU time per robot-step of each
backend's batched episodes.
"""

from __future__ import annotations

import argparse
import time

import numpy as np


def scores(config: str, backend: str, genomes: int, trials: int, seed: int, backend_kwargs=None):
    from neuro.topology import init_params
    from swarm2d.config import load_experiment
    from swarm2d.episode import EpisodeRunner

    ex = load_experiment(config)
    runner = EpisodeRunner(ex, backend, backend_kwargs=backend_kwargs)
    params = [init_params(ex.topology, np.random.default_rng([seed, g])) for g in range(genomes)]
    jobs = [(p, (seed, g, k)) for g, p in enumerate(params) for k in range(trials)]
    out = []
    cpu = 0.0
    for k in range(0, len(jobs), 32):
        chunk = jobs[k:k + 32]
        t0 = time.thread_time()
        res = runner.run_batch(params=[p for p, _ in chunk], seeds=[s for _, s in chunk])
        out.extend(s.total for s in res)
        cpu += time.thread_time() - t0
    steps = len(jobs) * runner.steps * runner.n
    return np.array(out).reshape(genomes, trials), cpu * 1e6 / steps


def _rank(x):
    return np.argsort(np.argsort(x)).astype(float)


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--configs", nargs="*", default=["quick_task_switching", "quick_communication"])
    ap.add_argument("--backends", nargs=2, default=["pymunk2d", "numba2d"])
    ap.add_argument("--genomes", type=int, default=8)
    ap.add_argument("--trials", type=int, default=8)
    ap.add_argument("--seed", type=int, default=3)
    args = ap.parse_args(argv)
    a, b = args.backends
    for config in args.configs:
        sa, ua = scores(config, a, args.genomes, args.trials, args.seed)
        sb, ub = scores(config, b, args.genomes, args.trials, args.seed)
        ma, mb = sa.mean(axis=1), sb.mean(axis=1)
        print(f"== {config}: mean total score over {args.trials} trials per genome")
        print(f"{'genome':>6} {a:>12} {b:>12} {'diff':>9}")
        for g in range(args.genomes):
            print(f"{g:>6} {ma[g]:>12.4f} {mb[g]:>12.4f} {mb[g] - ma[g]:>9.4f}")
        pear = float(np.corrcoef(ma, mb)[0, 1]) if np.std(ma) > 0 and np.std(mb) > 0 else float("nan")
        spear = float(np.corrcoef(_rank(ma), _rank(mb))[0, 1])
        print(f"  all: {a} {ma.mean():.4f}, {b} {mb.mean():.4f}; Pearson {pear:.3f}, Spearman {spear:.3f}")
        print(f"  thread CPU us per robot-step (batched episodes, B <= 32): {a} {ua:.2f}, {b} {ub:.2f}\n")


if __name__ == "__main__":
    main()
