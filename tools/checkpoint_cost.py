"""What checkpointing every generation costs on the thesis configs (docs/evolution.md, section 4).

Usage: ``python tools/checkpoint_cost.py [task_switching communication]``. For each config: its NEAT
population after 5 generations of random fitness (species and innovations exist), the checkpoint's size,
the process CPU time of ``CheckpointManager.save`` (median of 5) and of ``load_checkpoint``, and the
thread CPU time of one episode (a lockstep batch of 4, divided by 4), extrapolated to a generation
(population x num_evaluations episodes on one core).
"""

from __future__ import annotations

import os
import sys
import tempfile
import time

import numpy as np

from swarm2d.checkpoint import CheckpointManager, load_checkpoint
from swarm2d.cli import make_experiment_strategy
from swarm2d.config import load_experiment
from swarm2d.episode import EpisodeRunner
from swarm2d.evolution import PAYLOAD_KIND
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


if __name__ == "__main__":
    for config in sys.argv[1:] or ["task_switching", "communication"]:
        print(measure(config), flush=True)
