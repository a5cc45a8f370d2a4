"""What checkpointing every generation costs on the thesis configs (docs/evolution.md, section 4).

Usage: ``python tools/checkpoint_cost.py [task_switching communication]``. For each config: its NEAT
population after 5 generations of random fitness (species and innovations exist), the checkpoint's size,
the process CPU time of ``CheckpointManager.save`` (median of 5) and of ``load_checkpoint``, and the
thread CPU time of one episode (a lockstep batch of 4, divided by 4), extrapolated to a generation
(population x num_evaluations episodes on one core). Then the other files rewritten every generation
(``history.csv`` of ``algorithm.generations`` rows, ``best_genome.json``) through
:func:`swarm2d.runfiles.write_text_atomic`: wall and process CPU time (median of 5) with its fsyncs and with
``os.fsync`` stubbed out, so their difference is what the fsyncs cost (I/O wait: wall time, not CPU).
"""

from __future__ import annotations

import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from swarm2d.config import load_experiment
from swarm2d.episode import EpisodeRunner
from swarm2d.evolution import PAYLOAD_KIND, make_experiment_strategy
from swarm2d.runfiles import CheckpointManager, load_checkpoint, save_genome, write_history_csv
from swarm2d.seeding import SeedTree, generator_state


def measure(name: str) -> str:
    exp = load_experiment(name)
    strat = make_experiment_strategy(exp)
    rng = np.random.default_rng(1)
    for _ in range(5):
        genomes = strat.ask(rng)
        strat.tell(rng.random(len(genomes)))
    history = [{"generation": g, "best": 1.0, "mean": 0.5} for g in range(5)]
    payload = {"kind": PAYLOAD_KIND, "strategy_name": strat.name, "strategy": strat.state_dict(),
               "rng_states": {"strategy": generator_state(rng)}, "generation": 5, "history": history}
    with tempfile.TemporaryDirectory() as d:
        manager = CheckpointManager(d, config_hash="0" * 64, keep=3)
        saves = []
        for g in range(5, 10):
            t0 = time.process_time()
            path = manager.save(g, payload)
            saves.append(time.process_time() - t0)
        t0 = time.process_time()
        load_checkpoint(path)
        t_load = time.process_time() - t0
        size = os.path.getsize(path)
    runner = EpisodeRunner(exp)
    genomes = strat.ask(rng)[:4]
    seed = SeedTree(0).trial_seeds(0, 1)[0]
    runner.run_batch(genomes[:1], [seed])  # warm-up (numba, worlds)
    t0 = time.thread_time()
    runner.run_batch(genomes, [seed] * 4)
    episode = (time.thread_time() - t0) / 4
    pop, trials = exp.algorithm.population_size, exp.algorithm.num_evaluations
    generation = episode * pop * trials
    save = float(np.median(saves))
    return (f"{name}: population {pop}, checkpoint {size / 1e6:.2f} MB, save {save * 1e3:.0f} ms CPU, load "
            f"{t_load * 1e3:.0f} ms; episode {episode:.2f} s CPU -> generation ~{generation:.0f} s CPU "
            f"({pop} x {trials} episodes); checkpoint = {100 * save / generation:.3f} % of a generation")


def files_cost(name: str) -> str:
    exp = load_experiment(name)
    strat = make_experiment_strategy(exp)
    rng = np.random.default_rng(1)
    genome = strat.ask(rng)[0]
    G = exp.algorithm.generations
    rec = {"generation": 0, "best": 0.123456789, "mean": 0.0123456789, "median": 0.01234, "best_ever": 0.1234,
           "n_failed": 0, "evaluations": 3000, "wall_time_s": 123.456789, "evals_per_s": 24.3012345,
           "species": 12}
    history = [{**rec, "generation": g} for g in range(G)]
    out = {}
    real_fsync = os.fsync
    with tempfile.TemporaryDirectory(dir=os.environ.get("COST_DIR")) as d:
        for label, fsync in (("fsync", real_fsync), ("no fsync", lambda fd: None)):
            os.fsync = fsync
            try:
                wall, cpu = [], []
                for _ in range(5):
                    t0, c0 = time.perf_counter(), time.process_time()
                    write_history_csv(Path(d) / "history.csv", history)
                    save_genome(Path(d) / "best_genome.json", exp, strat.name, genome, 0.5, G)
                    wall.append(time.perf_counter() - t0)
                    cpu.append(time.process_time() - c0)
            finally:
                os.fsync = real_fsync
            out[label] = (float(np.median(wall)), float(np.median(cpu)))
    (w1, c1), (w0, c0) = out["fsync"], out["no fsync"]
    return (f"{name}: history.csv ({G} rows) + best_genome.json per generation: {w1 * 1e3:.1f} ms wall / "
            f"{c1 * 1e3:.1f} ms CPU with fsync, {w0 * 1e3:.1f} ms wall / {c0 * 1e3:.1f} ms CPU without "
            f"(the fsyncs: {(w1 - w0) * 1e3:.1f} ms wall per generation)")


if __name__ == "__main__":
    for config in sys.argv[1:] or ["task_switching", "communication"]:
        print(measure(config), flush=True)
        print(files_cost(config), flush=True)
