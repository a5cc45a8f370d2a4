"""A small evolution run in its own process, for the kill -9 test.

``python -m tests.evolution.run_script CKPT_DIR N_GENERATIONS [--resume]``: CMA-ES on the noisy 6-D
sphere, 2 trials per genome, a checkpoint every 2 generations, a short sleep per generation (so that the
parent can kill it mid-run).
"""

import sys
import time

from neuro.strategy import make_strategy
from swarm2d.evolution import run
from swarm2d.seeding import SeedTree
from tests.evolution.problems import sphere_episode

SETTINGS = {"trials": 2, "every": 2, "keep": 3, "config": {"problem": "sphere", "dim": 6}}


def new_strategy():
    """The strategy of the test run."""
    return make_strategy("CMAES", dim=6, pop_size=8)


def main(argv: list[str]) -> None:
    ckpt_dir, n_gen = argv[0], int(argv[1])
    run(new_strategy(), sphere_episode, n_gen, seed_tree=SeedTree(77), checkpoint_dir=ckpt_dir,
        resume="--resume" in argv, progress=lambda rec: time.sleep(0.05), **SETTINGS)


if __name__ == "__main__":
    main(sys.argv[1:])
