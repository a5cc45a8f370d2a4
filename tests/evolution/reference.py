"""The reference population shared by the executor tests and the MPI helper script."""

import numpy as np


def reference_population(pop: int = 20, dim: int = 6) -> np.ndarray:
    """``(pop, dim)`` genomes in [0, 1] from a fixed generator."""
    return np.random.default_rng(11).random((pop, dim))
