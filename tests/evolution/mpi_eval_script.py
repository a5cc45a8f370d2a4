"""Run under ``mpiexec -n 3 python -m mpi4py.futures tests/evolution/mpi_eval_script.py OUT.json``.

Evaluates the reference population of test_executors.py on the MPI workers and writes the fitness array
(as exact JSON) and the number of MPI workers to OUT.json.
"""

import json
import sys

from mpi4py import MPI

from swarm2d.evaluation import evaluate, make_executor
from swarm2d.seeding import SeedTree
from tests.evolution.problems import sphere_episode
from tests.evolution.reference import reference_population


def main(out_path: str) -> None:
    genomes = reference_population()
    seeds = SeedTree(2024).trial_seeds(3, 4)
    with make_executor("mpi") as ex:
        n_workers = ex.num_workers
        fit = evaluate(sphere_episode, genomes, seeds, ex, batch_size=3)
    with open(out_path, "w") as fh:
        info = {"fitness": fit.tolist(), "n_workers": n_workers, "world_size": MPI.COMM_WORLD.Get_size()}
        json.dump(info, fh)


if __name__ == "__main__":
    main(sys.argv[1])
