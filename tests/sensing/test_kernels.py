"""The naive path's numba kernels (tests/naive_kernels.py) equal their numpy twins (sensing.fused_ref),
the IR medium's delivery kernels theirs, and the sensing tests pass with NUMBA_DISABLE_JIT=1."""

from __future__ import annotations

import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from swarm2d.sensing import ir
from tests import naive_kernels

ROOT = Path(__file__).resolve().parents[2]


def _poses(rng, n):
    return np.column_stack([rng.uniform(-4, 4, (n, 2)), rng.uniform(-math.pi, math.pi, n)])


def _both(name, *args_factory):
    """Run kernel and twin on fresh copies of the same outputs; return both output tuples."""
    fast, ref = {**naive_kernels.PAIRS, **ir.PAIRS}[name]
    outs = []
    for fn in (fast, ref):
        args = [a.copy() if isinstance(a, np.ndarray) else a for a in args_factory]
        ret = fn(*args)
        outs.append((ret, args))
    return outs


@pytest.mark.parametrize("seed", range(5))
@pytest.mark.parametrize(
    "pexp,self_occ,half_ap", [(2.0, 1.0, math.pi), (1.0, 0.0, math.radians(67.5)), (1.5, 1.0, math.pi / 4)]
)
def test_sector_candidates_twin(seed, pexp, self_occ, half_ap):
    rng = np.random.default_rng(seed)
    n, k, s = 5, 7, 4
    poses = _poses(rng, n)
    targets = rng.uniform(-5, 5, (n, k, 2))
    valid = rng.random((n, k)) < 0.8
    height2 = rng.uniform(0, 1, k)
    max_range = rng.uniform(1, 8, (n, k))
    params = np.array([s, 0.5, 1.5, pexp, half_ap, self_occ])
    (_, a), (_, b) = _both(
        "sector_candidates",
        poses,
        0.16,
        targets,
        valid,
        height2,
        max_range,
        params,
        np.zeros((n, s, k)),
        np.zeros((n, s, k), dtype=bool),
    )
    np.testing.assert_array_equal(a[8], b[8])
    np.testing.assert_allclose(a[7], b[7], rtol=1e-12, atol=1e-15)
    assert a[8].any() and not a[8].all()


@pytest.mark.parametrize("seed", range(3))
def test_geometry_twins(seed):
    rng = np.random.default_rng(seed)
    n, m = 4, 3
    poses = _poses(rng, n)
    walls = np.array([[-5, -5, 5, -5], [5, -5, 5, 5], [5, 5, -5, 5], [-5, 5, -5, -5], [0, 0, 0, 0.0]])
    (_, a), (_, b) = _both("wall_closest_points", poses, walls, np.zeros((n, 5, 2)))
    np.testing.assert_allclose(a[2], b[2], atol=1e-14)
    (_, a), (_, b) = _both("device_points", poses, 0.16, 6, np.zeros((n, 6, 2)))
    np.testing.assert_allclose(a[3], b[3], atol=1e-14)
    cubes = _poses(rng, m)
    free = np.array([True, False, True])
    (_, a), (_, b) = _both(
        "distance_targets",
        poses,
        cubes,
        free,
        walls,
        np.zeros((n, n + m + 5, 2)),
        np.zeros((n, n + m + 5), dtype=bool),
    )
    np.testing.assert_allclose(a[4], b[4], atol=1e-14)
    np.testing.assert_array_equal(a[5], b[5])


@pytest.mark.parametrize("seed", range(3))
def test_ray_table_twins(seed):
    rng = np.random.default_rng(seed)
    n, s, k = 4, 4, 6
    need = rng.random((n, s, k)) < 0.4
    devices = rng.normal(size=(n, s, 2))
    ends = rng.normal(size=(n, k, 2))
    total = int(need.sum()) + 3
    (ra, a), (rb, b) = _both(
        "gather_rays",
        need,
        devices,
        ends,
        3,
        np.zeros((total, 2)),
        np.zeros((total, 2)),
        np.zeros(total, dtype=np.int64),
    )
    assert ra == rb == total
    for x, y in zip(a[4:], b[4:], strict=True):
        np.testing.assert_array_equal(x[3:], y[3:])
    kind = rng.integers(0, 4, total).astype(np.int8)
    index = rng.integers(0, 3, total).astype(np.int64)
    codes = np.array([0, 1, 2, 2, 3, 3], dtype=np.int64)
    idx = np.array([0, 1, 0, 1, 0, 1], dtype=np.int64)
    (ra, a), (rb, b) = _both(
        "scatter_visibility", need, kind, index, 3, codes, idx, np.zeros((n, s, k), bool)
    )
    assert ra == rb == total
    np.testing.assert_array_equal(a[6], b[6])


@pytest.mark.parametrize("seed", range(3))
def test_reduction_twins(seed):
    rng = np.random.default_rng(seed)
    n, s, k = 5, 4, 6
    value = rng.random((n, s, k))
    vis = rng.random((n, s, k)) < 0.5
    noise = rng.normal(0, 0.3, (n, s))
    for name in ("reduce_sum", "reduce_max"):
        for clip in (True, False):
            (_, a), (_, b) = _both(name, value, vis, noise, clip, np.zeros((n, s)))
            np.testing.assert_allclose(a[4], b[4], atol=1e-14)
    (_, a), (_, b) = _both("reduce_any", vis, np.zeros((n, s)))
    np.testing.assert_array_equal(a[1], b[1])
    areas = np.array([[0, 3.5, 1.5], [3.5, 0, 1.5], [-3.5, 0, 1.0]])
    poses = _poses(rng, 40)
    (_, a), (_, b) = _both("ground_reading", poses, areas, np.array([True, False, True]), np.zeros(40))
    np.testing.assert_array_equal(a[3], b[3])


@pytest.mark.parametrize("seed", range(3))
def test_medium_twins(seed):
    rng = np.random.default_rng(seed)
    n, s, m = 6, 4, 3
    value = rng.random((n, s, n))
    vis = rng.random((n, s, n)) < 0.3
    (_, a), (_, b) = _both("strongest_sender", value, vis, np.zeros((n, s), dtype=np.int64))
    np.testing.assert_array_equal(a[2], b[2])
    sender = a[2]
    u = rng.random(n)
    (_, a), (_, b) = _both("pick_random_sector", sender, u, np.zeros(n, dtype=np.int64))
    np.testing.assert_array_equal(a[2], b[2])
    msgs = rng.random((n, m))
    held = rng.random((n, s, m))
    (_, a), (_, b) = _both("hold_update", sender, msgs, a[2], held)
    np.testing.assert_array_equal(a[3], b[3])


@pytest.mark.skipif(os.environ.get("NUMBA_DISABLE_JIT") == "1", reason="already without JIT")
def test_kernels_and_world_without_jit():
    """The twin tests (sensing and tick kernels) and short world runs pass with NUMBA_DISABLE_JIT=1
    (pure-Python kernels)."""
    env = dict(os.environ, NUMBA_DISABLE_JIT="1")
    cmd = [
        sys.executable,
        "-m",
        "pytest",
        "-q",
        "-x",
        "-p",
        "no:cacheprovider",
        str(ROOT / "tests/sensing/test_kernels.py"),
        str(ROOT / "tests/world/test_tick_kernels.py"),
        str(ROOT / "tests/sensing/test_medium.py"),
        str(ROOT / "tests/sensing/test_fused.py"),
        str(ROOT / "tests/backends/test_fast_paths.py"),
        "-k",
        "not without_jit and not hypothesis",
    ]
    res = subprocess.run(cmd, env=env, cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stdout[-3000:] + res.stderr[-3000:]
