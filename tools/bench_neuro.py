"""Benchmark of the neural controllers: ns per robot-step, experiment 1 and 2 networks, Hebbian on.

Prints one row per (experiment, batch shape, implementation): the CPU time (process time, robust to other
processes sharing the cores) of one
:meth:`neuro.controller.CTRNNController.step` divided by the number of rows (robots), and, for the
batched case, the decode step too. Run ``python tools/bench_neuro.py`` (or ``python tools/bench.py neuro``).
Figures go into issue notes, never into timed tests.
"""

from __future__ import annotations

import time

import numpy as np

from neuro.controller import CTRNNController
from neuro.examples import exp1_config, exp2_config
from neuro.topology import Topology, init_params


def _time_steps(ctrl: CTRNNController, obs: np.ndarray, budget_s: float) -> float:
    """Median over 5 repeats of the ns per row of one step, each repeat ~budget_s / 5 long."""
    ctrl.step(obs)                                  # compile / warm up
    t0 = time.process_time()
    n = 0
    while time.process_time() - t0 < 0.05:
        ctrl.step(obs)
        n += 1
    per_call = (time.process_time() - t0) / n
    reps = max(1, int(budget_s / 5 / per_call))
    samples = []
    for _ in range(5):
        ctrl.reset()
        t0 = time.process_time()
        for _ in range(reps):
            ctrl.step(obs)
        samples.append((time.process_time() - t0) / reps)
    return float(np.median(samples)) / ctrl.n_rows * 1e9


def _time_decode(ctrl: CTRNNController, rng: np.random.Generator, reps: int = 200) -> float:
    ctrl.decode(rng)
    t0 = time.process_time()
    for _ in range(reps):
        ctrl.decode(rng)
    return (time.process_time() - t0) / reps / ctrl.n_rows * 1e9


def main() -> None:
    """Print the table."""
    rng = np.random.default_rng(0)
    cases = [("exp1 (19 in / 10 neurons, 120 syn)", exp1_config(), 3),
             ("exp2 (17 in / 13 neurons, 115 syn)", exp2_config(), 4)]
    print(f"{'network':36s} {'rows':>16s} {'impl':>6s} {'step ns/robot':>14s} {'decode ns/robot':>16s}")
    for label, cfg, robots in cases:
        topo = Topology.from_config(cfg)
        genomes = [init_params(topo, rng) for _ in range(300)]
        for n_genomes in (1, 300):
            R = n_genomes * robots
            obs = rng.random((R, topo.n_inputs))
            for use_numba in (True, False):
                ctrl = CTRNNController(genomes[:n_genomes], topo, rows_per_genome=robots, use_numba=use_numba)
                budget = 1.0 if use_numba else 0.5
                ns = _time_steps(ctrl, obs, budget)
                dec = _time_decode(ctrl, rng, 200 if n_genomes == 1 else 20)
                shape = f"{n_genomes} x {robots} = {R}"
                impl = "numba" if use_numba else "numpy"
                print(f"{label:36s} {shape:>16s} {impl:>6s} {ns:14.0f} {dec:16.0f}")


if __name__ == "__main__":
    main()
