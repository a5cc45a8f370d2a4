"""Every numba kernel of swarm2d._kernels agrees with its numpy twin (and runs with NUMBA_DISABLE_JIT=1)."""

from __future__ import annotations

import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from swarm2d import _kernels as K

ROOT = Path(__file__).resolve().parents[2]


def _poses(rng, n):
    return np.column_stack([rng.uniform(-4, 4, (n, 2)), rng.uniform(-math.pi, math.pi, n)])


def _both(name, *args_factory):
    """Run kernel and twin on fresh copies of the same outputs; return both output tuples."""
    fast, ref = K.PAIRS[name]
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


@pytest.mark.parametrize("levels,m_len", [(2, 1), (3, 2), (4, 3)])
def test_quantize_twin(levels, m_len):
    rng = np.random.default_rng(levels)
    msgs = rng.random((50, m_len))
    u = rng.random(50)
    (_, a), (_, b) = _both("quantize_messages", msgs, levels, 0.1, u, np.zeros((50, m_len)))
    np.testing.assert_allclose(a[4], b[4])
    grid = np.linspace(0, 1, levels)
    assert np.all(np.min(np.abs(a[4][..., None] - grid), axis=-1) < 1e-12)


def test_quantize_picks_nearest_symbol_mostly():
    """With temperature 0.1 the nearest grid symbol has the largest probability."""
    msgs = np.full((2000, 1), 0.9)
    u = np.random.default_rng(0).random(2000)
    out = np.zeros_like(msgs)
    K.quantize_messages(msgs, 2, 0.1, u, out)
    # logits (1 - 0.9)/0.1 = 1 for symbol 0 and (1 - 0.1)/0.1 = 9 for symbol 1: p(1) = 1 / (1 + e^-8)
    p1 = 1.0 / (1.0 + math.exp(-8.0))
    assert abs(np.mean(out[:, 0] == 1.0) - p1) < 0.01


@pytest.mark.skipif(os.environ.get("NUMBA_DISABLE_JIT") == "1", reason="already without JIT")
def test_kernels_and_world_without_jit():
    """The twin tests and a short world run pass with NUMBA_DISABLE_JIT=1 (pure-Python kernels)."""
    env = dict(os.environ, NUMBA_DISABLE_JIT="1")
    cmd = [
        sys.executable,
        "-m",
        "pytest",
        "-q",
        "-x",
        "-p",
        "no:cacheprovider",
        str(ROOT / "tests/world/test_kernels.py"),
        str(ROOT / "tests/world/test_medium.py"),
        str(ROOT / "tests/world/test_fused.py"),
        str(ROOT / "tests/backends/test_fast_paths.py"),
        "-k",
        "not without_jit and not hypothesis",
    ]
    res = subprocess.run(cmd, env=env, cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stdout[-3000:] + res.stderr[-3000:]


# -- the rest of the tick: scripted objects, commands, the grasp pass ----------------------------------------
@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("mode", [0, 1])
def test_scripted_batch_twin(seed, mode):
    rng = np.random.default_rng(seed)
    B, L = 3, 4
    orbit_of = np.array([-1, 0, 1, 0], dtype=np.int64)
    oparams = np.array([[0.01, 1.5, 0.02, 0.004, 0.0, 0.1, -0.2], [-0.03, 2.0, 0.0, 0.01, 1.0, 0.0, 0.0]])
    sched = np.array([4, 100, mode, 1], dtype=np.int64)
    orders = rng.integers(0, 2, (B, 4))
    angle, r = rng.uniform(-3, 3, (B, L)), rng.uniform(0, 3, (B, L))
    lights = rng.uniform(-1, 1, (B, L, 2))
    fixed = lights[:, 0].copy()
    for t in (0, 1, 37, 99, 150):
        (ra, a), (rb, b) = _both("scripted_batch", t, orbit_of, oparams, angle, r, lights, sched, orders,
                                 np.zeros(B, dtype=np.int64))
        for x, y in zip(a, b, strict=True):
            np.testing.assert_array_equal(x, y)
        angle, r, lights = a[3], a[4], a[5]
        np.testing.assert_array_equal(a[8], orders[:, K.slot_of(t, sched)])
    np.testing.assert_array_equal(lights[:, 0], fixed)  # the fixed light is untouched
    # Eq. 4.2 at the written state: c + r (cos, sin)
    np.testing.assert_allclose(lights[:, 1, 0], 0.1 + r[:, 1] * np.cos(angle[:, 1]), rtol=0, atol=1e-15)


def test_slot_of_matches_the_scheduler():
    from swarm2d.scheduler import SchedulerParams, TaskScheduler
    for mode, code in (("equal", 0), ("original", 1)):
        try:
            p = SchedulerParams(num_tasks=2, num_slots=3, total_timesteps=10, slot_mode=mode)
        except TypeError:  # pragma: no cover - other field names
            pytest.skip("SchedulerParams fields changed")
        s = TaskScheduler(p)
        sched = np.array([3, 10, code, 1], dtype=np.int64)
        assert [K.slot_of(t, sched) for t in range(14)] == [s.slot(t) for t in range(14)]
        assert [K.slot_of_ref(t, sched) for t in range(14)] == [s.slot(t) for t in range(14)]


@pytest.mark.parametrize("seed", range(3))
def test_command_twins(seed):
    rng = np.random.default_rng(seed)
    a = rng.uniform(-2, 2, (7, 2))
    a[2, 1] = np.nan                       # a NaN action is a wheel at rest; +-inf clip
    a[4, 0], a[5, 1] = np.inf, -np.inf
    for cols in ([0, 1], [1, 0]):
        (_, x), (_, y) = _both("wheel_commands", a, 15.0, np.array(cols, dtype=np.int64), np.zeros((7, 2)))
        np.testing.assert_array_equal(x[3], y[3])
        np.testing.assert_array_equal(x[3][:, cols[0]], 15.0 * np.clip(a[:, 0], -1, 1))
        assert x[3][2, cols[1]] == 0.0 and x[3][4, cols[0]] == 15.0 and x[3][5, cols[1]] == -15.0
    m = rng.uniform(-0.5, 1.5, (7, 2))
    u = rng.random(7)
    for quantize in (False, True):
        (_, x), (_, y) = _both("tx_commands", m, quantize, 3, 0.1, u, np.zeros((7, 2)), np.zeros((7, 2)))
        np.testing.assert_array_equal(x[6], y[6])
        if quantize:
            assert set(np.unique(x[6])) <= {0.0, 0.5, 1.0}
        else:
            np.testing.assert_array_equal(x[6], np.clip(m, 0, 1))


@pytest.mark.parametrize("seed", range(6))
def test_grasp_pass_twins(seed):
    rng = np.random.default_rng(seed)
    n, m = 5, 4
    poses = _poses(rng, n) * 0.2
    cubes = _poses(rng, m) * 0.2
    cubes[1] = cubes[0]  # equal distances: ties by cube index
    carried = np.array([-1, 2, -1, -1, -1], dtype=np.int64)
    act = rng.integers(0, 3, n)
    act[1] = 2
    (ka, a), (kb, b) = _both("grasp_drops", act, poses, carried, 0.3, 50, np.zeros(n, dtype=np.int64),
                             np.full(n, -1, dtype=np.int64), np.zeros((n, 3)))
    assert ka == kb == 1
    for x, y in zip(a, b, strict=True):
        np.testing.assert_array_equal(x, y)
    np.testing.assert_allclose(a[7][1], [poses[1, 0] + 0.3 * math.cos(poses[1, 2]),
                                         poses[1, 1] + 0.3 * math.sin(poses[1, 2]), poses[1, 2]])
    assert a[2][1] == -1 and a[6][1] == 2 and a[5][1] == 50
    act[[0, 2, 3]] = 1
    blocked = np.array([False, False, False, True, False])
    carried2 = np.array([-1, -1, -1, -1, 3], dtype=np.int64)
    (ka, a), (kb, b) = _both("grasp_candidates", act, carried2, blocked, poses, cubes, 0.9,
                             np.zeros(n, dtype=np.int64), np.zeros((n, m)), np.zeros(n, dtype=np.int64),
                             np.zeros(m, dtype=np.bool_))
    assert ka == kb
    k = ka
    assert a[6][:k].tolist() == b[6][:k].tolist() and 3 not in a[6][:k].tolist()
    np.testing.assert_array_equal(a[7][:k], b[7][:k])
    np.testing.assert_array_equal(a[8][:k], b[8][:k])
    assert a[9][3] and not a[9][:3].any()
    mins = a[7][:k].min(axis=1)
    assert np.all(np.diff(mins[a[8][:k]]) >= 0)  # rows by nearest cube
    held = a[9].copy()
    for row in range(k):
        assert K.grasp_pick(a[7], row, held) == K.grasp_pick_ref(a[7], row, held)
        c = K.grasp_pick(a[7], row, held)
        if c >= 0:
            held[c] = True
