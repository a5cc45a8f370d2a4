"""The numba kernels against their numpy twins, batched against one-by-one, with and without JIT."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from neuro import _kernels
from neuro.controller import CTRNNController

from .helpers import random_network, tiny_topology

SMALL = [(1, 1), (3, 2), (4, 5)]
LARGE = [(19, 10), (17, 13), (6, 24)]


def _run_pair(params, topo, rows_per_genome, steps, rng):
    fast = CTRNNController(params, topo, rows_per_genome=rows_per_genome)
    slow = CTRNNController(params, topo, rows_per_genome=rows_per_genome, use_numba=False)
    for _ in range(steps):
        obs = rng.uniform(-1, 1.5, (fast.n_rows, fast.n_inputs))
        a = fast.step(obs).copy()
        b = slow.step(obs)
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-12)
    np.testing.assert_allclose(fast._state, slow._state, rtol=0, atol=1e-12)
    return fast


def _check_twins(sizes, steps, seed):
    rng = np.random.default_rng(seed)
    for I, H in sizes:
        for bias_mode in ("thesis", "original"):
            for timing in ("thesis", "original"):
                topo = tiny_topology(I, H, eta=0.05, bound=4.0, timing=timing, bias_mode=bias_mode)
                # genomes of different sizes (NEAT appends neurons): padding must not change anything
                params = [random_network(rng, I, H + extra) for extra in (0, 2, 0, 5)]
                _run_pair(params, topo, 3, steps, rng)


def test_twins_small():
    _check_twins(SMALL, 12, 0)


def test_twins_large():
    _check_twins(LARGE, 25, 1)


def test_batched_equals_one_by_one_small():
    rng = np.random.default_rng(2)
    I, H = 4, 3
    topo = tiny_topology(I, H, eta=0.05, timing="original")
    params = [random_network(rng, I, H + extra) for extra in (0, 3, 1)]
    genome_index = np.array([2, 0, 0, 1, 2, 1, 0])
    batched = CTRNNController(params, topo, genome_index=genome_index)
    singles = [CTRNNController([params[g]], topo, rows_per_genome=1) for g in genome_index]
    for _ in range(15):
        obs = rng.random((genome_index.size, I))
        u = batched.step(obs)
        for r, single in enumerate(singles):
            ur = single.step(obs[r:r + 1])
            H_g = params[genome_index[r]].n_neurons
            np.testing.assert_array_equal(u[r, :H_g], ur[0])
            assert np.all(u[r, H_g:] == 0.0)
            np.testing.assert_array_equal(batched.weights(r), single.weights(0))


def test_a_repeated_network_is_stacked_as_its_copies():
    """One object repeated (a genome's trials in one batch) stacks as distinct equal copies would."""
    import copy

    from neuro.controller import stack_params
    rng = np.random.default_rng(3)
    a, b = random_network(rng, 4, 3), random_network(rng, 4, 5)
    shared = stack_params([a, b, a, a, b], 0.1, 4.0)
    copies = stack_params([a, b, copy.deepcopy(a), copy.deepcopy(a), copy.deepcopy(b)], 0.1, 4.0)
    for x, y in zip(shared, copies, strict=True):
        np.testing.assert_array_equal(x, y)
    assert shared[0][2, 0] == 3 and shared[0][4, 0] == 5


def test_softmax_sample_twin_small():
    rng = np.random.default_rng(3)
    u = rng.random((200, 6))
    uni = rng.random(200)
    a = np.empty(200, dtype=np.int64)
    b = np.empty(200, dtype=np.int64)
    for start, stop, temp in ((1, 4, 1.0), (0, 6, 0.1), (5, 6, 2.0)):
        _kernels.softmax_sample(u, start, stop, 1.0 / temp, uni, a)
        _kernels.softmax_sample_ref(u, start, stop, 1.0 / temp, uni, b)
        np.testing.assert_array_equal(a, b)
        assert a.min() >= 0 and a.max() < stop - start


@pytest.mark.skipif(os.environ.get("NUMBA_DISABLE_JIT") == "1", reason="already without JIT")
def test_small_suite_without_jit():
    """The kernels' plain-Python path (NUMBA_DISABLE_JIT=1) gives the same answers."""
    root = Path(__file__).resolve().parents[2]
    env = dict(os.environ, NUMBA_DISABLE_JIT="1")
    out = subprocess.run(
        [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-k", "small or hand or relaxes",
         "tests/neuro/test_kernels.py", "tests/neuro/test_dynamics.py",
         "tests/neuro/test_plasticity_variants.py"],
        cwd=root, env=env, capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-3000:]
    assert " passed" in out.stdout and "failed" not in out.stdout
