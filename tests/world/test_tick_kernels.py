"""Every numba kernel of swarm2d.tick_kernels agrees with its numpy twin (also with NUMBA_DISABLE_JIT=1: the
subprocess test of tests/sensing/test_kernels.py runs this file too)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from swarm2d import tick_kernels as K
from swarm2d.scheduler import LightOrbitController, OrbitParams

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
        (_, x), (_, y) = _both("wheel_commands", a, 15.0, np.inf, np.array(cols, dtype=np.int64),
                               np.full((7, 2), 3.3))  # no acceleration limit: the last speeds do not count
        np.testing.assert_array_equal(x[4], y[4])
        np.testing.assert_array_equal(x[4][:, cols[0]], 15.0 * np.clip(a[:, 0], -1, 1))
        assert x[4][2, cols[1]] == 0.0 and x[4][4, cols[0]] == 15.0 and x[4][5, cols[1]] == -15.0
        # a limit of 2 rad/s per tick from last speeds of 1: commands within [-1, 3] are met, others ramp
        last = np.ones((7, 2))
        (_, x), (_, y) = _both("wheel_commands", a, 15.0, 2.0, np.array(cols, dtype=np.int64), last.copy())
        np.testing.assert_array_equal(x[4], y[4])
        want = np.clip(np.where(np.isnan(a), 0.0, 15.0 * np.clip(a, -1, 1)), -1.0, 3.0)
        np.testing.assert_array_equal(x[4][:, cols], want)
    m = rng.uniform(-0.5, 1.5, (7, 2))
    u = rng.random(7)
    for quantize in (False, True):
        (_, x), (_, y) = _both("tx_commands", m, quantize, 3, 0.1, u, np.zeros((7, 2)), np.zeros((7, 2)))
        np.testing.assert_array_equal(x[6], y[6])
        if quantize:
            assert set(np.unique(x[6])) <= {0.0, 0.5, 1.0}
        else:
            np.testing.assert_array_equal(x[6], np.clip(m, 0, 1))


def test_override_messages_twin():
    """Robots 0 and 2 overridden (0 with the task, 2 with 0.25, then 2 again with the task: the later wins)
    in 3 worlds with tasks -1, 0, 1 of 2: task / (num_tasks - 1), 0 without a task; robot 1 untouched."""
    msgs = np.full((3, 3, 2), 0.7)
    robots = np.array([0, 2, 2], dtype=np.int64)
    values = np.array([0.0, 0.25, 0.0])
    to_task = np.array([True, False, True])
    task = np.array([-1, 0, 1], dtype=np.int64)
    on = np.ones((3, 3), dtype=np.bool_)
    (_, x), (_, y) = _both("override_messages", msgs, robots, values, to_task, on, task, 2)
    np.testing.assert_array_equal(x[0], y[0])
    np.testing.assert_array_equal(x[0][:, 0, :], [[0.0, 0.0], [0.0, 0.0], [1.0, 1.0]])
    np.testing.assert_array_equal(x[0][:, 2, :], x[0][:, 0, :])
    np.testing.assert_array_equal(x[0][:, 1, :], 0.7)
    (_, x), (_, y) = _both("override_messages", msgs, robots[:2], values[:2], to_task[:2], on[:, :2], task, 2)
    np.testing.assert_array_equal(x[0], y[0])
    np.testing.assert_array_equal(x[0][:, 2, :], 0.25)
    # off in a world (the share's draw): that world's rows keep their own messages
    on[1, :] = False
    on[2, 2] = False
    (_, x), (_, y) = _both("override_messages", msgs, robots, values, to_task, on, task, 2)
    np.testing.assert_array_equal(x[0], y[0])
    np.testing.assert_array_equal(x[0][1], 0.7)  # world 1: nothing overridden
    np.testing.assert_array_equal(x[0][2, 0], [1.0, 1.0])
    np.testing.assert_array_equal(x[0][2, 2], [0.25, 0.25])  # its later row is off: the earlier one holds
    np.testing.assert_array_equal(x[0][0, 2], [0.0, 0.0])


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


# -- moved from the sensor tests: grasp_prepare, orbit_advance, store_xy -------------------------------------
@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("cycles", [True, False])
def test_grasp_prepare_twin(seed, cycles):
    rng = np.random.default_rng(seed)
    n, m = 4, 3
    act = rng.integers(0, 3, n)
    carried = np.where(rng.random(n) < 0.3, rng.integers(0, m, n), -1)
    cooldown = rng.integers(0, 3, n)
    poses = np.column_stack([rng.uniform(-1, 1, (n, 2)), np.zeros(n)])
    cubes = np.column_stack([rng.uniform(-1, 1, (m, 2)), np.zeros(m)])
    got = []
    for fn in K.PAIRS["grasp_prepare"]:
        cd = cooldown.copy()
        blocked = np.zeros(n, dtype=bool)
        got.append((fn(act, carried, cd, cycles, 0.5, poses, cubes, blocked), cd, blocked))
    assert got[0][0] == got[1][0]
    np.testing.assert_array_equal(got[0][1], got[1][1])
    np.testing.assert_array_equal(got[0][2], got[1][2])


def test_grasp_prepare_idle_means_the_full_pass_does_nothing():
    """Robots that want to grasp with no cube in reach: IDLE; in reach (or a drop): FULL."""
    poses = np.array([[0.0, 0.0, 0.0], [2.0, 0.0, 0.0]])
    cubes = np.array([[0.6, 0.0, 0.0]])
    blocked = np.zeros(2, dtype=bool)
    cd = np.zeros(2, dtype=np.int64)
    act = np.array([1, 1])
    assert K.grasp_prepare(act, np.array([-1, -1]), cd, True, 0.5, poses, cubes, blocked) == K.GRASP_IDLE
    assert K.grasp_prepare(act, np.array([-1, -1]), cd, True, 0.6, poses, cubes, blocked) == K.GRASP_FULL
    assert K.grasp_prepare(np.array([2, 0]), np.array([0, -1]), cd, True, 0.1, poses, cubes,
                           blocked) == K.GRASP_FULL
    cd[:] = 5  # blocked robots cannot grasp
    assert K.grasp_prepare(act, np.array([-1, -1]), cd, True, 0.6, poses, cubes, blocked) == K.GRASP_IDLE
    assert cd.tolist() == [4, 4] and blocked.tolist() == [True, True]


@pytest.mark.parametrize("mode,start", [("relax", "centre"), ("linear", "initial")])
def test_orbit_advance_into_equals_advance(mode, start):
    p = OrbitParams(direction=-1, angular_step=0.013, target_radius=2.2, radius_mode=mode, start=start,
                    centre_xy=(0.3, -0.2))
    a, b = LightOrbitController(p, 2), LightOrbitController(p, 2)
    init = np.array([[1.0, 2.0], [-0.5, 0.1]])
    a.reset(init)
    b.reset(init)
    out = np.zeros((2, 2))
    for t in range(300):
        b.advance_into(t, out)
        np.testing.assert_array_equal(out, a.advance(t))
    fast, ref = K.PAIRS["orbit_advance"]
    params = b._kparams
    x = [np.array([0.1, 2.0]), np.array([0.0, 1.0])]
    y = [v.copy() for v in x]
    o1, o2 = np.zeros((2, 2)), np.zeros((2, 2))
    for t in range(5):
        fast(x[0], x[1], params, t, o1)
        ref(y[0], y[1], params, t, o2)
    np.testing.assert_array_equal(o1, o2)


def test_store_xy_twin():
    rng = np.random.default_rng(0)
    poses, cubes, lights = rng.random((3, 3)), rng.random((2, 3)), rng.random((2, 2))
    outs = []
    for fn in K.PAIRS["store_xy"]:
        arrays = (np.zeros((5, 3, 2)), np.zeros((5, 2, 2)), np.zeros((5, 2, 2)))
        fn(3, poses, cubes, lights, *arrays)
        outs.append(arrays)
    for a, b in zip(*outs, strict=True):
        np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(outs[0][0][3], poses[:, :2])
    assert not outs[0][0][[0, 1, 2, 4]].any()
