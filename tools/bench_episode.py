"""Whole episodes of the thesis experiments: microseconds per robot-step and episodes per second.

Everything an evaluation pays is included: the world tick (scripted objects, the fused sensor pass with its
one ``cast_rays`` call, the IR medium, actuators, physics), the CTRNN + Hebbian controller and its
decoders, the per-tick arrays of :class:`swarm2d.episode.EpisodeRunner` and the fitness at the end.

Configs: ``quick_task_switching`` (experiment 1: 3 robots, 3 cubes, 1000 ticks),
``quick_communication`` (experiment 2: 4 robots, IR, 800 ticks) and the thesis's ``task_switching`` and
``communication`` on ``kinematic`` and ``pymunk2d``; random genomes (``init_params``), one episode at a
time (``B = 1``) or ``B`` episodes in lockstep (:meth:`swarm2d.episode.EpisodeRunner.run_batch`, what the
evaluator runs); a warm-up run (numba compilation, caches), then the best of ``--repeats`` timed runs
(the machine is shared: the best run is the least disturbed one). Times are the thread's CPU time
(``time.thread_time``: what the episodes cost, without the time other jobs hold the core); the
wall-clock figure is printed beside it.

Run ``python tools/bench_episode.py`` (or ``python tools/bench.py episode``).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

CONFIGS = ("quick_task_switching", "quick_communication", "task_switching", "communication")
BACKENDS = ("kinematic", "pymunk2d")


def measure(config: str, backend: str, repeats: int = 5, seed: int = 1, batch: int = 1,
            compiled: bool | None = None) -> dict:
    """Best-of-``repeats`` whole-episode timing of ``config`` on ``backend``, ``batch`` episodes at once
    (1: :meth:`EpisodeRunner.run`, one episode; more: :meth:`EpisodeRunner.run_batch`, what the evaluator
    runs; ``compiled`` as its argument: on numba2d, None/True run whole episodes in numba, False per
    tick)."""
    from neuro.topology import init_params
    from swarm2d.config import load_experiment
    from swarm2d.episode import EpisodeRunner

    ex = load_experiment(config)
    runner = EpisodeRunner(ex, backend)
    params = [init_params(ex.topology, np.random.default_rng([seed, b])) for b in range(batch)]

    def episodes(k):
        seeds = [(seed, k, b) for b in range(batch)]
        if batch == 1:
            runner.run(params=params[0], seed=seeds[0])
        else:
            runner.run_batch(params=params, seeds=seeds, compiled=compiled)

    episodes(0)  # warm-up: numba compilation, first-call caches, the batch's worlds
    best = wall = float("inf")
    for k in range(repeats):
        w0, t0 = time.perf_counter(), time.thread_time()
        episodes(k + 1)
        best = min(best, time.thread_time() - t0)
        wall = min(wall, time.perf_counter() - w0)
    steps = runner.steps * runner.n * batch
    return {"config": config, "backend": backend, "batch": batch, "compiled": compiled, "robots": runner.n,
            "ticks": runner.steps,
            "us_per_robot_step": best * 1e6 / steps, "us_per_tick": best * 1e6 / (runner.steps * batch),
            "episodes_per_s": batch / best, "wall_us_per_robot_step": wall * 1e6 / steps}


def main(argv: list[str] | None = None) -> list[dict]:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3, help="timed runs per cell (best is reported)")
    ap.add_argument("--configs", nargs="*", default=list(CONFIGS))
    ap.add_argument("--backends", nargs="*", default=list(BACKENDS))
    ap.add_argument("--batch", default="1,32", help="episodes in lockstep per run (1: EpisodeRunner.run)")
    args = ap.parse_args(argv if argv is not None else [])
    rows = []
    print(f"{'config':22s} {'backend':10s} {'B':>3s} {'N':>2s} {'ticks':>5s} {'us/robot-step':>14s} "
          f"{'us/tick':>8s} {'episodes/s':>10s} {'wall us/r-s':>11s}")
    for config in args.configs:
        for backend in args.backends:
            for batch in (int(b) for b in args.batch.split(",")):
                r = measure(config, backend, args.repeats, batch=batch)
                rows.append(r)
                print(f"{config:22s} {backend:10s} {batch:3d} {r['robots']:2d} {r['ticks']:5d} "
                      f"{r['us_per_robot_step']:14.1f} {r['us_per_tick']:8.1f} {r['episodes_per_s']:10.1f} "
                      f"{r['wall_us_per_robot_step']:11.1f}")
    print("   us/tick: per world; B > 1: B episodes in one WorldBatch (what the evaluator runs)")
    return rows


if __name__ == "__main__":
    import sys

    main(sys.argv[1:])
