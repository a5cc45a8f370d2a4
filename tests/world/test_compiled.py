"""Whole episodes in one compiled call (swarm2d.compiled) give the per-tick path's numbers bit for bit.

Both paths run on numba2d from the same seeds: the per-tick path (``WorldBatch.tick`` driven from Python,
the one the other backends use) and :class:`swarm2d.compiled.CompiledEpisode` (all ticks in numba). With
sensor noise, softmax grasp sampling, grasps and drops (experiment 1), and IR messages through the cyclic
and the random selection scheme with quantized messages (experiment 2), every position array the fitness
reads and every score must be identical.
"""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest

from neuro import init_params
from swarm2d import compiled as C
from swarm2d.batch import WorldBatch
from swarm2d.config import load_experiment
from swarm2d.episode import EpisodeRunner, world_rngs

COMM_RANDOM = {"world.objects.robotA.sensors.IR_receiver.selection_scheme": "random",
               "world.objects.robotA.actuators.wireless_transmitter.quantize": True}
#: wheels with an acceleration limit (a ramp from the last tick's speeds: state carried across ticks)
RAMP = {"world.objects.robotA.actuators.joint_velocity_actuator.max_acceleration": 200.0}
#: the told-receiver scaffold: robots 1-3 uninformed, their IR receivers reading the task in force
TOLD_RX = {"world.objects.robotA.perturbations.stimuli_inhibition": [
    {"affected_robots": [1, 2, 3], "stimuli": "task_sensor", "replace_value": -1},
    {"affected_robots": [1, 2, 3], "stimuli": "IR_receiver", "replace_value": "task"}]}
#: the messenger scaffold: robot 0 sends the task in force whatever its network's output
MESSENGER = {"world.objects.robotA.perturbations.transmitter_override": {"affected_robots": [0],
                                                                          "value": "task"}}
#: the messenger in about half of the trials (its ``share``: on in the first and the last of these 6)
HALF_MESSENGER = {"world.objects.robotA.perturbations.transmitter_override": {"affected_robots": [0],
                                                                               "value": "task", "share": 0.5}}
CASES = {"exp1": ("quick_task_switching", None), "exp2": ("quick_communication", None),
         "exp2-told-receivers": ("quick_communication", TOLD_RX),
         "exp2-messenger": ("quick_communication", MESSENGER),
         "exp2-messenger-half": ("quick_communication", HALF_MESSENGER),
         "exp1-ramped-wheels": ("quick_task_switching", RAMP),
         "exp2-ramped-wheels": ("quick_communication", RAMP),
         "exp2-random-quantized": ("quick_communication", COMM_RANDOM)}
B, T = 6, 400


def _runner(case, backend="numba2d", steps=T):
    name, overrides = CASES[case]
    ex = load_experiment(name).with_schedule(steps=steps)
    if overrides:
        ex = ex.with_overrides(**overrides)
    return ex, EpisodeRunner(ex, backend)


def _genomes(ex, k=B):
    params = [init_params(ex.topology, np.random.default_rng(100 + g)) for g in range(k)]
    return params, [(7, g) for g in range(k)]


@pytest.mark.parametrize("case", list(CASES))
def test_compiled_episode_equals_per_tick_path(case):
    ex, runner = _runner(case)
    params, seeds = _genomes(ex)
    slow = runner.batch_arrays(params, seeds, compiled=False)
    fast = runner.batch_arrays(params, seeds, compiled=True)
    for a, b in zip(slow, fast, strict=True):
        np.testing.assert_array_equal(a, b)
    assert not np.array_equal(slow[0][0], slow[0][1])  # the episodes differ from each other
    s_slow = runner.run_batch(params=params, seeds=seeds, compiled=False)
    s_fast = runner.run_batch(params=params, seeds=seeds)  # compiled by default on numba2d
    assert [s.total for s in s_slow] == [s.total for s in s_fast]
    for a, b in zip(s_slow, s_fast, strict=True):
        np.testing.assert_array_equal(a.per_task, b.per_task)
    if case == "exp1":  # a cube was grasped, carried and put down elsewhere (episode 5 of these seeds)
        moved = np.abs(fast[1][:, -1] - fast[5]).max(axis=(1, 2))
        assert moved.max() > 0.3
    if case == "exp2":
        assert any(s.total > 0 for s in s_fast)
    if case == "exp2-messenger-half":  # both kinds of trial in the batch
        on = []
        for seed in seeds:
            runner.world.reset(world_rngs(seed))
            on.append(bool(runner.world.tx_override_on[0]))
        assert 0 < sum(on) < len(seeds), on


def test_random_quantized_medium_changes_the_episode():
    """The random scheme and the quantization draw: their episodes differ from the cyclic unquantized ones
    (so the equality above covers those draws)."""
    ex1, r1 = _runner("exp2")
    ex2, r2 = _runner("exp2-random-quantized")
    p, s = _genomes(ex1, 2)
    assert not np.array_equal(r1.batch_arrays(p, s)[0], r2.batch_arrays(p, s)[0])


def test_compiled_batch_equals_world_alone():
    """Episode b of a compiled batch equals the same episode ticked alone by World.tick (the one-world
    batch, per tick), recorded through EpisodeRunner.run."""
    ex, runner = _runner("exp1")
    params, seeds = _genomes(ex)
    fast = runner.batch_arrays(params, seeds, compiled=True)
    for b in (0, 5):
        res = runner.run(params=params[b], seed=seeds[b], record=True)
        np.testing.assert_array_equal(res.trace.robot_pose[:, :, :2], fast[0][b])
        np.testing.assert_array_equal(res.trace.cube_pose[:, :, :2], fast[1][b])


@pytest.mark.parametrize("case", ["exp1", "exp2-random-quantized"])
def test_repeated_seeds_in_a_batch_equal_each_episode_alone(case):
    """Common seeds put one trial seed on many worlds of a batch: those worlds' streams are drawn once
    and copied (CompiledEpisode._fill), their placements drawn once (PlacementCache). Every episode
    still equals the per-tick path of the same batch, and each genome's episode equals the one it gets
    with that seed alone in a batch of a new runner."""
    ex, runner = _runner(case)
    params, _ = _genomes(ex, 3)
    trials = [(7, 0), (7, 1)]
    jobs = [(p, s) for p in params for s in trials]        # genome-major, as run_batched lays them out
    ps, ss = [p for p, _ in jobs], [s for _, s in jobs]
    fast = runner.batch_arrays(ps, ss, compiled=True)
    slow = runner.batch_arrays(ps, ss, compiled=False)
    for a, b in zip(slow, fast, strict=True):
        np.testing.assert_array_equal(a, b)
    _, fresh = _runner(case)   # its own placement cache: the episode alone draws its placement itself
    for b in (1, 4):
        alone = fresh.batch_arrays([ps[b]], [ss[b]], compiled=True)
        for a, x in zip(alone, fast, strict=True):
            np.testing.assert_array_equal(a[0], x[b])
    assert not np.array_equal(fast[0][0], fast[0][2])  # same seed, another genome: another episode


def test_compiled_needs_numba2d():
    ex, runner = _runner("exp2", backend="kinematic", steps=20)
    params, seeds = _genomes(ex, 2)
    with pytest.raises(ValueError, match="numba2d"):
        runner.batch_arrays(params, seeds, compiled=True)
    batch = WorldBatch([runner.make_world() for _ in range(2)])
    assert batch.joined is None
    from neuro.controller import CTRNNController
    assert not C.supports(batch, CTRNNController(params, ex.topology, rows_per_genome=runner.n))


@pytest.mark.parametrize("seed", range(4))
def test_decode_outputs_twin(seed):
    rng = np.random.default_rng(seed)
    Bw, n, Hm = 3, 4, 9
    R = Bw * n
    u = rng.uniform(-1, 1, (R, Hm))
    # wheels identity on 0:2, grasp softmax on 2:5, transmitter Heaviside on 5:7, a second softmax (LED)
    out_i = np.array([[C.DEC_IDENTITY, 0, 2, C.ACT_WHEELS, 0], [C.DEC_SOFTMAX, 2, 5, C.ACT_GRASP, 0],
                      [C.DEC_HEAVISIDE, 5, 7, C.ACT_TX, 0], [C.DEC_SOFTMAX, 7, 9, C.ACT_LED, 1]],
                     dtype=np.int64)
    out_f = np.array([[0.0, 0.0], [0.0, 5.0], [0.2, 0.0], [0.0, 1.0]])
    dec_u = rng.random((Bw, 2 * n))
    outs = []
    for fn in (C.decode_outputs, C.decode_outputs_ref):
        args = (np.zeros(R), np.zeros(R, dtype=np.int64), np.zeros((R, 2)), np.zeros(R, dtype=np.int64),
                np.zeros((R, 2)))
        fn(u, out_i, out_f, dec_u, *args)
        outs.append(args[2:])
    for a, b in zip(*outs, strict=True):
        np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(outs[0][0], u[:, :2])
    np.testing.assert_array_equal(outs[0][2], (u[:, 5:7] >= 0.2).astype(float))
    assert set(outs[0][1].tolist()) <= {0, 1, 2}
    # the softmax's inverse CDF at uniform 0 picks category 0, at 1 - 1e-12 the last one
    cat = np.zeros(R, dtype=np.int64)
    C.decode_outputs(u, out_i[1:2], out_f[1:2], np.zeros((Bw, 2 * n)), np.zeros(R), cat, np.zeros((R, 2)),
                     cat, np.zeros((R, 2)))
    assert cat.tolist() == [0] * R


_NO_JIT = """
import numpy as np
from neuro import init_params
from swarm2d.config import load_experiment
from swarm2d.episode import EpisodeRunner, world_rngs
for name in ("quick_task_switching", "quick_communication"):
    ex = load_experiment(name).with_schedule(steps=12)
    r = EpisodeRunner(ex, "numba2d")
    p = [init_params(ex.topology, np.random.default_rng(g)) for g in range(2)]
    s = [(3, g) for g in range(2)]
    a, b = r.batch_arrays(p, s, compiled=False), r.batch_arrays(p, s, compiled=True)
    assert all(np.array_equal(x, y) for x, y in zip(a, b)), name
print("ok")
"""


@pytest.mark.skipif(os.environ.get("NUMBA_DISABLE_JIT") == "1", reason="already without JIT")
def test_compiled_episode_without_jit():
    """With NUMBA_DISABLE_JIT=1 the compiled path runs as plain Python and still equals the per-tick path."""
    env = dict(os.environ, NUMBA_DISABLE_JIT="1")
    res = subprocess.run([sys.executable, "-c", _NO_JIT], env=env, capture_output=True, text=True,
                         timeout=600)
    assert res.returncode == 0 and res.stdout.strip() == "ok", res.stdout[-2000:] + res.stderr[-3000:]


def test_grasp_world_pass_equals_grasp_actuator_resolve():
    """The compiled grasp pass on numba2d's arrays == GraspActuator.resolve through the backend contract:
    robot 0 drops its cube, robots 1 and 2 want the same free cube (the nearer one gets it, the other the
    next one in reach), robot 3 is blocked."""
    from backends import make_backend
    from backends.base import RobotSpec
    from swarm2d.actuators import GraspActuator, GraspParams

    spec = RobotSpec()
    robots = np.array([[0.0, 0.0, 0.3], [1.0, 0.0, 0.0], [1.5, 0.05, np.pi], [3.0, 0.0, 0.0]])
    cubes = np.array([[0.3, 0.0, 0.0], [1.25, 0.0, 0.0], [1.6, 0.4, 0.0], [3.2, 0.0, 0.0]])

    def backend():
        be = make_backend("numba2d")
        be.add_robots(spec, robots)
        be.add_cubes(0.2, 0.1, cubes)
        be.add_walls(np.array([[-5, -5, 5, -5], [5, -5, 5, 5], [5, 5, -5, 5], [-5, 5, -5, -5]], float))
        assert be.grasp(0, 0)
        return be

    act = np.array([2, 1, 1, 1], dtype=np.int64)
    blocked = np.array([False, False, False, True])
    p = GraspParams()
    ref = backend()
    ga = GraspActuator(p, 4)
    cd_ref = np.zeros(4, dtype=np.int64)
    grasped, dropped = ga.resolve(act, ref, ref.robot_poses(), ref.cube_poses(), ref.carried(), blocked,
                                  cd_ref)
    assert dropped.tolist() == [0, -1, -1, -1] and grasped.tolist() == [-1, 1, 2, -1]
    fast = backend()
    jb = type(fast).join_batch([fast])
    cd = np.zeros((1, 4), dtype=np.int64)
    C.grasp_world_pass(0, act, jb.robots[0].copy(), jb.cubes[0].copy(), jb.carried[0].copy(), blocked, cd[0],
                       p.reach, p.drop_distance, p.cooldown, jb.robots, jb.cubes, jb.cube_vel, jb.carried,
                       jb.holder, jb.params, np.zeros((4, 4), dtype=np.int64), np.zeros((4, 3)),
                       np.zeros((4, 4)), np.zeros(4, dtype=np.bool_))
    np.testing.assert_array_equal(fast.carried(), ref.carried())
    np.testing.assert_array_equal(fast.cube_poses(), ref.cube_poses())
    np.testing.assert_array_equal(cd[0], cd_ref)
    assert cd_ref.tolist() == [p.cooldown, 0, 0, 0]
    np.testing.assert_allclose(ref.cube_poses()[0], [0.3 * np.cos(0.3), 0.3 * np.sin(0.3), 0.3])


def test_cache_refresh_follows_the_kernels_sources(tmp_path, monkeypatch):
    """The compiled episode's numba cache is emptied when a source it links in changes (numba keys it by
    swarm2d/compiled.py alone), and kept when nothing changed."""
    if os.environ.get("NUMBA_DISABLE_JIT") == "1":
        pytest.skip("no cache without JIT")
    flushed = []
    for fn in (C.run_ticks, C.grasp_world_pass, C.decode_outputs):
        monkeypatch.setattr(fn._cache, "_cache_path", str(tmp_path))
        monkeypatch.setattr(fn._cache, "flush", lambda f=fn: flushed.append(f))
    C._refresh_cache()  # no stamp yet: flush, write the stamp
    assert len(flushed) == 3 and (tmp_path / "compiled.dependencies.sha1").is_file()
    C._refresh_cache()  # same sources: keep
    assert len(flushed) == 3
    (tmp_path / "compiled.dependencies.sha1").write_text("0" * 40 + "\n")  # as after an edit
    C._refresh_cache()
    assert len(flushed) == 6
