"""Batched worlds (swarm2d.batch) compute exactly what each world computes alone.

The batch changes how many worlds one kernel call covers, never a number: world ``b`` of a
:class:`WorldBatch` must give bit-identical observations, poses, cubes, hold buffers and fitness to the
same world ticked alone from the same seed, whatever the other worlds of the batch and its size.
"""

from __future__ import annotations

import numpy as np
import pytest

from neuro.topology import init_params
from swarm2d import tick_kernels as K
from swarm2d.batch import WorldBatch
from swarm2d.config import load_experiment
from swarm2d.episode import EpisodeFitness, EpisodeRunner, run_batched, world_rngs
from swarm2d.evaluation import Evaluator
from swarm2d.evolution import make_experiment_strategy
from swarm2d.sensing import ir
from swarm2d.sensing.fused import sense_worlds
from swarm2d.sensing.fused_ref import sense_worlds_ref
from swarm2d.sensing.tables import SENSE_CAST, SenseOutputs


class RowController:
    """Actions as a fixed function of each observation row (so a row's action never depends on the
    others): wheels ``tanh(obs @ A + 0.3)``, grasp every tick but a drop every 40th, messages
    ``sigmoid(obs @ m)``; its keys follow the robots' actuators."""

    def __init__(self, n_inputs: int, keys, seed: int = 0):
        rng = np.random.default_rng(seed)
        self.A = rng.normal(0, 1.5, (n_inputs, 2))
        self.m = rng.normal(0, 2.0, n_inputs)
        self.keys = keys
        self.t = 0

    def reset(self):
        self.t = 0

    @staticmethod
    def _rowdot(obs, w):
        """``obs @ w`` row by row (BLAS may round a row differently with another number of rows)."""
        acc = np.zeros((obs.shape[0],) + w.shape[1:])
        for q in range(obs.shape[1]):
            acc += obs[:, q, None] * w[q] if w.ndim == 2 else obs[:, q] * w[q]
        return acc

    def step(self, obs):
        out = {"joint_velocity_actuator": np.tanh(self._rowdot(obs, self.A) + 0.3)}
        if "grasp_actuator" in self.keys:
            out["grasp_actuator"] = np.full(obs.shape[0], 2 if self.t % 40 == 39 else 1, dtype=np.int64)
        self.t += 1
        if "wireless_transmitter" in self.keys:
            out["wireless_transmitter"] = (1.0 / (1.0 + np.exp(-self._rowdot(obs, self.m)))).reshape(-1, 1)
        return out


COMM_RANDOM = {"world.objects.robotA.sensors.IR_receiver.selection_scheme": "random",
               "world.objects.robotA.actuators.wireless_transmitter.quantize": True}


def _experiment(name, overrides=None):
    ex = load_experiment(name)
    return ex.with_overrides(**overrides) if overrides else ex


CASES = [("quick_task_switching", None), ("quick_communication", None),
         ("quick_communication", COMM_RANDOM)]


@pytest.mark.parametrize("backend", ["kinematic", "pymunk2d", "numba2d"])
@pytest.mark.parametrize("name,overrides", CASES, ids=["exp1", "exp2", "exp2-random-quantized"])
def test_batch_ticks_equal_single_worlds(name, overrides, backend):
    ex = _experiment(name, overrides)
    runner = EpisodeRunner(ex, backend)
    B, T = 3, 300
    seeds = [(11, b) for b in range(B)]
    alone = runner.make_world()
    keys = set(alone._actuator_of) & {k for k, v in alone._actuator_of.items() if v is not None}
    single = []
    for s in seeds:
        alone.reset(world_rngs(s))
        ctrl = RowController(alone.obs_size, keys, seed=2)
        rows = []
        for _ in range(T):
            rec = alone.tick(ctrl)
            rows.append((rec.obs, rec.state.poses, rec.state.cubes, rec.state.carried,
                         alone.medium.held.copy() if alone.medium is not None else None))
        single.append(rows)
    batch = WorldBatch([runner.make_world() for _ in range(B)])
    batch.reset([world_rngs(s) for s in seeds])
    ctrl = RowController(alone.obs_size, keys, seed=2)
    grasps = 0
    for t in range(T):
        batch.tick(ctrl)
        grasps += int((batch.carried >= 0).sum())
        for b in range(B):
            obs, poses, cubes, carried, held = single[b][t]
            np.testing.assert_array_equal(batch.obs[b], obs, err_msg=f"obs world {b} tick {t}")
            np.testing.assert_array_equal(batch.poses[b], poses, err_msg=f"poses world {b} tick {t}")
            np.testing.assert_array_equal(batch.cubes[b], cubes)
            np.testing.assert_array_equal(batch.carried[b], carried)
            if held is not None:
                np.testing.assert_array_equal(batch.held[b], held)
    if "grasp_actuator" in keys:
        assert grasps > 0, "the scripted controller should carry cubes at some point"
    if alone.medium is not None:
        assert np.any(batch.held != 0), "messages should have been heard"


def test_batch_without_ray_footprints_casts_per_world(monkeypatch):
    """A backend without footprints (pybullet rays="bullet") gets its own cast_rays per world: same obs."""
    ex = load_experiment("quick_task_switching")
    runner = EpisodeRunner(ex, "kinematic")
    seeds = [(5, b) for b in range(2)]
    fast = WorldBatch([runner.make_world() for _ in range(2)])
    worlds = [runner.make_world() for _ in range(2)]
    for w in worlds:
        monkeypatch.setattr(w.backend, "ray_footprints", lambda: None)
    slow = WorldBatch(worlds)
    assert slow.footprints is None and fast.footprints is not None
    keys = {"joint_velocity_actuator", "grasp_actuator"}
    for wb in (fast, slow):
        wb.reset([world_rngs(s) for s in seeds])
    ca, cb = RowController(fast.obs.shape[2], keys), RowController(fast.obs.shape[2], keys)
    lazy = eager = 0
    for _ in range(100):
        fast.tick(ca)
        slow.tick(cb)
        np.testing.assert_array_equal(fast.obs, slow.obs)
        np.testing.assert_array_equal(fast.poses, slow.poses)
        assert np.all(fast.rays <= slow.rays)  # the eager path casts every candidate's ray
        lazy += fast.rays.sum()
        eager += slow.rays.sum()
    assert lazy < eager


@pytest.mark.parametrize("backend", ["pymunk2d", "pybullet3d"])
@pytest.mark.parametrize("name", ["quick_task_switching", "quick_communication"])
def test_run_batch_scores_equal_run_whatever_the_batch(name, backend):
    # pybullet3d: run() (the recorded, rendered episode) in the same world as run_batch (the evaluated
    # one): its 3D visuals change Bullet's numbers, so every world has them; and no episode depends on
    # the ones before it in the same world (the runner's worlds are reused here)
    pytest.importorskip("pybullet") if backend == "pybullet3d" else None
    ex = load_experiment(name).with_schedule(steps=300)
    runner = EpisodeRunner(ex, backend)
    params = [init_params(ex.topology, np.random.default_rng(k)) for k in range(4)]
    seeds = [(3, k) for k in range(4)]
    alone = [runner.run(params=p, seed=s).scores for p, s in zip(params, seeds, strict=True)]
    together = runner.run_batch(params=params, seeds=seeds)
    reordered = runner.run_batch(params=params[::-1], seeds=seeds[::-1])[::-1]
    first = runner.run_batch(params=params[:1], seeds=seeds[:1])
    for a, b, c in zip(alone, together, reordered, strict=True):
        np.testing.assert_array_equal(a.per_task, b.per_task)
        np.testing.assert_array_equal(a.per_task, c.per_task)
        assert a.total == b.total == c.total or (np.isnan(a.total) and np.isnan(b.total))
    np.testing.assert_array_equal(first[0].per_task, alone[0].per_task)
    if backend == "pybullet3d":  # the same bodies (visual ones included) in every world of the runner
        import pybullet as p
        worlds = [runner.world, *runner._batch_worlds]
        bodies = {p.getNumBodies(physicsClientId=w.backend.client) for w in worlds}
        assert len(bodies) == 1


def test_evaluator_batches_equal_genome_by_genome_and_isolate_failures():
    ex = load_experiment("quick_task_switching").with_schedule(steps=200)
    fn = EpisodeFitness(ex, "kinematic")
    genomes = make_experiment_strategy(ex).ask(np.random.default_rng(0))[:5]
    seeds = [(1, 0), (1, 1)]
    alone = EpisodeRunner(ex, "kinematic")
    by_genome = np.array([[alone.run(g, s).scores.total for s in seeds] for g in genomes])
    batched = Evaluator(fn, batch_size=5)(genomes, seeds)
    np.testing.assert_array_equal(batched, by_genome)
    bad = list(genomes)
    bad[2] = {"not": "a genome"}  # this genome alone fails to compile
    out = Evaluator(fn, batch_size=5)(bad, seeds)
    assert np.isnan(out[2]).all()
    np.testing.assert_array_equal(np.delete(out, 2, axis=0), np.delete(by_genome, 2, axis=0))


def test_run_batched_chunks_by_max_batch():
    ex = load_experiment("quick_communication").with_schedule(steps=120)
    runner = EpisodeRunner(ex, "kinematic")
    genomes = make_experiment_strategy(ex).ask(np.random.default_rng(1))[:3]
    seeds = [[(2, 0), (2, 1)]] * 3
    whole = run_batched(runner, genomes, seeds)
    runner.max_batch = 4  # 6 episodes in chunks of 4 and 2
    chunked = run_batched(runner, genomes, seeds)
    assert len(whole) == len(chunked) == 6
    for a, b in zip(whole, chunked, strict=True):
        np.testing.assert_array_equal(a.per_task, b.per_task)


# -- the batched kernels and their numpy twins --------------------------------------------------------------

def test_batched_kernel_twins():
    rng = np.random.default_rng(4)
    B, N, M, S, Ml = 3, 4, 3, 4, 2
    sender = rng.integers(-1, N, (B, N, S))
    messages = rng.random((B, N, Ml))
    u = rng.random((B, N))
    for cycle in (-1, 5):
        outs = []
        for fn in ir.PAIRS["deliver_batch"]:
            held = np.zeros((B, N, S, Ml))
            sel = np.zeros((B, N), dtype=np.int64)
            fn(sender, messages, u, cycle, held, sel)
            outs.append((held, sel))
        np.testing.assert_array_equal(outs[0][0], outs[1][0])
        np.testing.assert_array_equal(outs[0][1], outs[1][1])
        if cycle >= 0:
            assert (outs[0][1] == cycle % S).all()
    carried = np.array([[0, -1, -1, 2], [-1, -1, -1, -1], [1, -1, -1, -1]])
    free = [np.zeros((B, M), dtype=bool) for _ in range(2)]
    for fn, out in zip(K.PAIRS["cube_free_batch"], free, strict=True):
        fn(carried, out)
    np.testing.assert_array_equal(free[0], free[1])
    np.testing.assert_array_equal(free[0], [[False, True, False], [True, True, True], [True, False, True]])
    poses, cubes, lights = rng.random((B, N, 3)), rng.random((B, M, 3)), rng.random((B, 2, 2))
    stores = []
    for fn in K.PAIRS["store_xy_batch"]:
        arrays = (np.zeros((B, 5, N, 2)), np.zeros((B, 5, M, 2)), np.zeros((B, 5, 2, 2)))
        fn(2, poses, cubes, lights, *arrays)
        stores.append(arrays)
    for a, b in zip(*stores, strict=True):
        np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(stores[0][0][:, 2], poses[:, :, :2])
    act = rng.integers(0, 3, (B, N))
    cooldown = rng.integers(0, 3, (B, N))
    results = []
    for fn in K.PAIRS["grasp_prepare_batch"]:
        cd, blocked, flags = cooldown.copy(), np.zeros((B, N), dtype=bool), np.zeros(B, dtype=np.int64)
        results.append((fn(act, carried, cd, True, 0.5, poses, cubes, blocked, flags), cd, blocked, flags))
    assert results[0][0] == results[1][0]
    for a, b in zip(results[0][1:], results[1][1:], strict=True):
        np.testing.assert_array_equal(a, b)


class _NoFootprints:
    """A backend seen without its footprints: the eager path (every ray through its ``cast_rays``)."""

    def __init__(self, backend):
        self.cast_rays = backend.cast_rays

    def ray_footprints(self):
        return None


@pytest.mark.parametrize("name", ["quick_task_switching", "quick_communication"])
def test_sense_worlds_twin_and_loop_of_single_worlds(name):
    ex = load_experiment(name)
    runner = EpisodeRunner(ex, "kinematic")
    B = 4
    wb = WorldBatch([runner.make_world() for _ in range(B)])
    wb.reset([world_rngs((9, b)) for b in range(B)])
    keys = {"joint_velocity_actuator", "grasp_actuator", "wireless_transmitter"} & set(
        k for k, v in wb.worlds[0]._actuator_of.items() if v is not None)
    ctrl = RowController(wb.obs.shape[2], keys)
    for _ in range(40):
        wb.tick(ctrl)
    wb.advance_scripted()
    plan, w0 = wb.plan, wb.worlds[0]
    wb.noise[...] = np.random.default_rng(1).standard_normal(wb.noise.shape)
    outs = []
    for fn in (sense_worlds, sense_worlds_ref):
        obs, sender, rays = np.zeros_like(wb.obs), np.zeros_like(wb.sender), np.zeros(B, dtype=np.int64)
        fn(SENSE_CAST, wb._world_arrays, wb._tables, tuple(plan.ray_args(wb.footprints)), wb.noise,
           tuple(SenseOutputs(obs, sender, rays)))
        outs.append((obs, sender, rays))
    np.testing.assert_allclose(outs[0][0], outs[1][0], rtol=1e-12, atol=1e-14)
    np.testing.assert_array_equal(outs[0][1], outs[1][1])
    np.testing.assert_array_equal(outs[0][2], outs[1][2])
    assert outs[0][2].min() > 0
    # one world at a time through the single-world plan: the same kernel (footprints), and the eager
    # path through the backend's own cast_rays, which casts every candidate's ray
    for b, w in enumerate(wb.worlds):
        for backend in (w.backend, _NoFootprints(w.backend)):
            obs, sender = np.zeros(wb.obs.shape[1:]), np.zeros(wb.sender.shape[1:], dtype=np.int64)
            plan.run_arrays(wb.poses[b], wb.cubes[b], wb.cube_free[b], wb.lights[b], w0.walls,
                            int(wb.task[b]), wb.carried[b], wb.ground[b], wb.held[b], wb.noise[b], backend,
                            obs, sender)
            np.testing.assert_array_equal(outs[0][0][b], obs)
            np.testing.assert_array_equal(outs[0][1][b], sender)
            assert (plan.rays == outs[0][2][b]) == (backend is w.backend)
            assert plan.rays >= outs[0][2][b]


@pytest.mark.parametrize("rays", ["numba", "bullet"])
def test_batch_on_pybullet_equals_single_worlds(rays):
    """pybullet3d worlds in a batch (numba footprints, or their own rayTestBatch per world)."""
    pytest.importorskip("pybullet")
    ex = load_experiment("quick_task_switching")
    runner = EpisodeRunner(ex, "pybullet3d", backend_kwargs={"rays": rays})
    seeds = [(4, b) for b in range(2)]
    keys = {"joint_velocity_actuator", "grasp_actuator"}
    alone = runner.make_world()
    single = []
    for s in seeds:
        alone.reset(world_rngs(s))
        ctrl = RowController(alone.obs_size, keys, seed=2)
        single.append([(alone.tick(ctrl).obs, alone.view.poses) for _ in range(60)])
    batch = WorldBatch([runner.make_world() for _ in seeds])
    assert (batch.footprints is None) == (rays == "bullet")
    batch.reset([world_rngs(s) for s in seeds])
    ctrl = RowController(alone.obs_size, keys, seed=2)
    for t in range(60):
        batch.tick(ctrl)
        for b in range(2):
            np.testing.assert_array_equal(batch.obs[b], single[b][t][0])
            np.testing.assert_array_equal(batch.poses[b], single[b][t][1])
    for w in [alone, *batch.worlds]:
        w.backend.close()
    runner.close()
