"""The fused sensor pass (SensePlan) equals the per-sensor reference path, and its kernels their twins.

The reference is what the world computed before the fusion (``tests/naive.py``): each sensor object's
``request``/``read`` through the tick's RayTable, then the medium's links at routing. Noise included: both
paths draw the same standard normals in the same (layout) order, so the observations are equal, not just
close.
"""

from __future__ import annotations

import copy
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from backends.rays import boxes_of, cast_rays, circles_of
from swarm2d.controller import FunctionController
from swarm2d.sensing.fused import sense_worlds
from swarm2d.sensing.fused_ref import sense_worlds_ref
from swarm2d.sensing.tables import SENSE_CAST, SENSE_COLLECT, SENSE_LOOKUP, SenseOutputs, WorldArrays
from swarm2d.world import World
from tests.naive import NaiveTick
from tests.world.conftest import EXP1_LAYOUT, robot_world

TWINS = (sense_worlds, sense_worlds_ref)


def call(fn, mode, world, tables, rays, noise, out):
    """``fn`` on the argument groups as the callers pass them: plain tuples (swarm2d.sensing.tables)."""
    fn(mode, tuple(world), tuple(tables), tuple(rays), noise, tuple(out))

EXP1_IR = EXP1_LAYOUT + [("IR_receiver:msg", 8)]
EXP2_LAYOUT = [("yellow_light_sensor", 4), ("red_light_sensor", 4), ("distance_sensor3D", 4),
               ("IR_receiver:msg", 4), ("task_sensor", 1)]


def exp2_world():
    sensors = {
        "yellow_light_sensor": {"n_sectors": 4, "range": 20},
        "red_light_sensor": {"n_sectors": 4, "range": 20},
        "distance_sensor3D": {"n_sectors": 4, "range": 3},
        "IR_receiver": {"n_sectors": 4, "range": 5, "msg_length": 1, "selection_scheme": "cyclic"},
        "task_sensor": {},
    }
    actuators = {"joint_velocity_actuator": {"max_velocity": 13},
                 "wireless_transmitter": {"range": 15, "msg_length": 1}}
    d = robot_world([(0, -1, 0.3), (-1, -1, 2.0), (1, -1, -1.0), (0, -2, 3.0)], sensors, actuators,
                    lights=[(0, 3, "red"), (0, -3, "yellow")], scheduler={"num_tasks": 2, "num_slots": 2,
                                                                          "total_timesteps": 40},
                    perturbations={"stimuli_inhibition": {"affected_robots": [1, 2, 3],
                                                          "stimuli": "task_sensor", "replace_value": -1}})
    return d


def original_world(appendix_a):
    """Every sensor with the original code's constants: occluded, self-shadowed lights, apertures."""
    d = copy.deepcopy(appendix_a)
    d["preset"] = "original"
    return d


def wander(n, seed):
    rng = np.random.default_rng(seed)

    def fn(t, obs):
        return {"joint_velocity_actuator": rng.uniform(-1, 1, (n, 2)),
                "grasp_actuator": rng.integers(0, 3, n), "wireless_transmitter": rng.random((n, 2))}
    return fn


def _cases(appendix_a):
    return [
        ("appendix_a", appendix_a, EXP1_IR, 3),
        ("exp1", appendix_a, EXP1_LAYOUT, 3),
        ("original", original_world(appendix_a), EXP1_IR, 3),
    ]


def _compare_paths(d, layout, n, backend, steps=60, seed=5, noise=True, msg_len=2, eager=False):
    """Tick a world with the fused pass; at every tick also run the reference path on a twin world with the
    same state and rng, and compare observations and IR links. ``eager``: the fused pass without the
    backend's footprints (every candidate's ray through its ``cast_rays``)."""
    fused = World(d, layout, backend=backend, noise=noise)
    if eager:
        fused.backend.ray_footprints = lambda: None
    ref = World(d, layout, backend=backend, noise=noise)
    act = wander(n, seed)
    pick = (lambda a: a) if msg_len == 2 else (
        lambda a: {**{k: v for k, v in a.items() if k != "wireless_transmitter"},
                   "wireless_transmitter": a["wireless_transmitter"][:, :msg_len]})
    keys = set(fused._actuator_of) - {k for k, v in fused._actuator_of.items() if v is None}
    fused.reset(seed)
    ref.reset(seed)
    for _ in range(steps):
        actions = {k: v for k, v in pick(act(0, None)).items() if k in keys}
        ctl = FunctionController(lambda t, obs, a=actions: a, n)
        rec = fused.tick(ctl)
        # reference tick, by hand: the old step 2 and step 5 on the twin world
        ref.advance_scripted()
        view = ref._make_view()
        tick = NaiveTick(ref, view)
        obs = tick.sense()
        np.testing.assert_array_equal(rec.obs, obs)
        speeds, grasp, leds, messages = ref.decode(dict(actions))
        if ref.medium is not None:
            tick.route(messages, ref.rngs.medium)
            np.testing.assert_array_equal(fused.medium.sender, ref.medium.sender)
            np.testing.assert_array_equal(fused.medium.held, ref.medium.held)
        if ref.grasp is not None:
            ref.grasp.apply(grasp if grasp is not None else np.zeros(n, np.int64), ref.backend, view.poses,
                            view.cubes, view.carried)
        ref._leds[:] = leds
        ref.backend.set_wheel_speeds(speeds)
        ref.backend.step()
        ref.t += 1
        ref._view = ref._make_view()
        np.testing.assert_array_equal(rec.state.poses, ref.view.poses)
        np.testing.assert_array_equal(rec.state.cubes, ref.view.cubes)
        np.testing.assert_array_equal(rec.state.carried, ref.view.carried)
    return fused


@pytest.mark.parametrize("backend", ["kinematic", "pymunk2d", "numba2d"])
@pytest.mark.parametrize("case", ["appendix_a", "exp1", "original"])
@pytest.mark.parametrize("eager", [False, True])
def test_fused_pass_equals_the_per_sensor_path(appendix_a, backend, case, eager):
    name, d, layout, n = next(c for c in _cases(appendix_a) if c[0] == case)
    w = _compare_paths(d, layout, n, backend, eager=eager)
    assert w._plan.rays > 0


@pytest.mark.parametrize("backend", ["kinematic", "pymunk2d", "numba2d"])
@pytest.mark.parametrize("noise", [True, False])
@pytest.mark.parametrize("eager", [False, True])
def test_fused_pass_exp2_with_perturbation(backend, noise, eager):
    _compare_paths(exp2_world(), EXP2_LAYOUT, 4, backend, steps=50, noise=noise, msg_len=1, eager=eager)


@pytest.mark.parametrize("backend", ["kinematic", "numba2d"])
def test_fused_pass_with_a_list_of_overlapping_perturbations(backend):
    """Clamps (``--clamp``) are perturbations listed after the config's own; where two replace one cell
    the later wins, on every path."""
    d = exp2_world()
    first = d["objects"]["robots"]["perturbations"]["stimuli_inhibition"]
    d["objects"]["robots"]["perturbations"]["stimuli_inhibition"] = [
        first,
        {"affected_robots": [2], "stimuli": "IR_receiver", "replace_value": 0.3},
        {"affected_robots": [3], "stimuli": ["task_sensor"], "replace_value": 0.5},
    ]
    w = _compare_paths(d, EXP2_LAYOUT, 4, backend, steps=30, noise=True, msg_len=1, eager=False)
    cols = {key: sl for key, _n, sl in w.layout}
    obs = w.tick(FunctionController(lambda t, o: {}, 4)).obs
    assert obs[:, cols["task_sensor"]].ravel()[1:].tolist() == [-1.0, -1.0, 0.5]
    assert obs[2, cols["IR_receiver:msg"]].tolist() == [0.3] * 4


@pytest.mark.parametrize("backend", ["kinematic", "numba2d"])
def test_a_task_perturbation_reads_the_task_in_force(backend):
    """``replace_value: "task"`` (the told-receiver scaffold): robots 1-3's IR receivers read the task
    sensor's value, task / (num_tasks - 1) = 0 or 1, in every sector, and follow the scheduler's switch
    (2 slots of 20 ticks); the task inputs keep the config's perturbation; every path gives the same
    readings (``_compare_paths``)."""
    d = exp2_world()
    first = d["objects"]["robots"]["perturbations"]["stimuli_inhibition"]
    d["objects"]["robots"]["perturbations"]["stimuli_inhibition"] = [
        first, {"affected_robots": [1, 2, 3], "stimuli": "IR_receiver", "replace_value": "task"}]
    w = _compare_paths(d, EXP2_LAYOUT, 4, backend, steps=12, noise=True, msg_len=1, eager=False)
    cols = {key: sl for key, _n, sl in w.layout}
    seen = set()
    for _t in range(16):  # across the switch at tick 20
        obs = w.tick(FunctionController(lambda t, o: {}, 4)).obs
        task = obs[0, cols["task_sensor"]].item()  # robot 0 is told: its task input is the reading
        seen.add(task)
        np.testing.assert_array_equal(obs[1:, cols["IR_receiver:msg"]], np.full((3, 4), task))
        assert obs[1:, cols["task_sensor"]].ravel().tolist() == [-1.0] * 3
    assert seen == {0.0, 1.0}


def test_fused_pass_without_rays_and_empty_light_colour():
    """No occlusion anywhere (lights only), a light colour with no light: no cast_rays call at all."""
    d = robot_world([(0, 0, 0), (1, 1, 1)], {"red_light_sensor": {}, "green_light_sensor": {}},
                    lights=[(2, 0, "red")])
    w = World(d, [("red_light_sensor", 4), ("green_light_sensor", 4)], backend="kinematic")
    calls = []
    real = w.backend.cast_rays
    w.backend.cast_rays = lambda *a, **k: calls.append(1) or real(*a, **k)
    w.reset(0)
    rec = w.tick(FunctionController(lambda t, obs: {}, 2))
    assert calls == [] and w._plan.rays == 0
    ref = World(d, [("red_light_sensor", 4), ("green_light_sensor", 4)], backend="kinematic")
    ref.reset(0)
    ref.advance_scripted()
    np.testing.assert_array_equal(rec.obs, NaiveTick(ref, ref._make_view()).sense())


# -- kernel twins ------------------------------------------------------------------------------------------
def _plan_inputs(w, rng):
    n, m = w.n, w.config.n_cubes
    poses = np.column_stack([rng.uniform(-1.5, 1.5, (n, 2)), rng.uniform(-math.pi, math.pi, n)])
    cubes = np.column_stack([rng.uniform(-2.5, 2.5, (m, 2)), rng.uniform(-math.pi, math.pi, m)])
    free = rng.random(m) < 0.7
    lights = rng.uniform(-4, 4, (len(w.light_colors), 2))
    return poses, cubes, free, lights


def _sense_args(w, p, poses, cubes, free, lights, rng):
    """The (B = 1) world arrays, tables and footprints of ``sense_worlds`` for plan ``p``, and a factory of
    fresh noise + outputs (``obs`` NaN, ``sender`` -7)."""
    n = w.n
    held = rng.random((1, n, 4, 2))
    carried = np.array([[-1, 1, -1]])
    noise = rng.standard_normal((1, p.noise.size))
    world = WorldArrays(poses[None], cubes[None], free[None], lights[None], np.array(w.walls), carried,
                        w.view.ground[None], held, np.array([1]))
    tables = p.tables._replace(radius=0.16, num_tasks=2)
    fp = w.backend.ray_footprints()

    def rest():
        return noise, SenseOutputs(np.full((1, n, w.obs_size), np.nan),
                                   np.full((1, n, 4), -7, dtype=np.int64), np.zeros(1, dtype=np.int64))
    return world, tables, fp, rest


def _rays(p, fp, buf=None, hits=None):
    """Ray arguments on footprints ``fp`` with buffers ``buf`` (start, end, ignore; fresh if None) and
    first hits ``hits`` (kind, index; none if None)."""
    a = p.ray_args(fp)
    if buf is not None:
        a = a._replace(start=buf[0], end=buf[1], ignore=buf[2])
    else:
        a = a._replace(start=np.zeros_like(p.start), end=np.zeros_like(p.end), ignore=np.zeros_like(p.ignore))
    if hits is not None:
        a = a._replace(hit_kind=hits[0], hit_index=hits[1])
    return a


@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("original", [False, True])
def test_sense_worlds_twins_in_every_mode(appendix_a, seed, original):
    """numba == numpy twin for SENSE_COLLECT (the rays), SENSE_LOOKUP (readings from given hits) and
    SENSE_CAST (rays cast in the kernel: only those a reading needs); and in numba, SENSE_CAST equals
    COLLECT + cast_rays + LOOKUP exactly with no more rays."""
    d = original_world(appendix_a) if original else appendix_a
    w = World(d, EXP1_IR, backend="kinematic")
    p = w._plan
    rng = np.random.default_rng(seed)
    poses, cubes, free, lights = _plan_inputs(w, rng)
    world, tables, fp, rest = _sense_args(w, p, poses, cubes, free, lights, rng)
    # COLLECT: the rays of every occluded candidate
    rays = []
    for fn in TWINS:
        ra = _rays(p, fp)
        noise, out = rest()
        call(fn, SENSE_COLLECT, world, tables, ra, noise, out)
        rays.append((int(out.rays_cast[0]), (ra.start, ra.end, ra.ignore)))
    (ra, a), (rb, b) = rays
    assert ra == rb and ra > 0
    np.testing.assert_allclose(a[0][:ra], b[0][:ra], rtol=0, atol=1e-14)
    np.testing.assert_array_equal(a[1][:ra], b[1][:ra])
    np.testing.assert_array_equal(a[2][:ra], b[2][:ra])
    # LOOKUP with arbitrary hits
    kind = np.where(rng.random(ra) < 0.5, 0, rng.integers(1, 4, ra)).astype(np.int8)
    index = rng.integers(0, 3, ra).astype(np.int64)
    outs = []
    for fn in TWINS:
        noise, out = rest()
        call(fn, SENSE_LOOKUP, world, tables, _rays(p, fp, a, (kind, index)), noise, out)
        outs.append(out)
    np.testing.assert_allclose(outs[0].obs, outs[1].obs, rtol=1e-12, atol=1e-15)
    np.testing.assert_array_equal(outs[0].sender, outs[1].sender)
    assert np.all(np.isfinite(outs[0].obs))
    # CAST, numba against its twin and against numba's COLLECT + cast_rays_kernel + LOOKUP
    outs = []
    for fn in TWINS:
        noise, out = rest()
        call(fn, SENSE_CAST, world, tables, _rays(p, fp, a), noise, out)
        outs.append(out)
    np.testing.assert_allclose(outs[0].obs, outs[1].obs, rtol=1e-12, atol=1e-15)
    np.testing.assert_array_equal(outs[0].sender, outs[1].sender)
    np.testing.assert_array_equal(outs[0].rays_cast, outs[1].rays_cast)
    assert np.any(outs[0].sender >= 0), "some robot should hear a sender"
    _f, kd, ix = cast_rays(a[0][:ra], a[1][:ra], circles_of(poses, fp[0]), boxes_of(cubes, fp[1]), free,
                           fp[2], a[2][:ra])
    noise, eager = rest()
    call(sense_worlds, SENSE_LOOKUP, world, tables, _rays(p, fp, a, (kd, ix)), noise, eager)
    np.testing.assert_array_equal(outs[0].obs, eager.obs)
    np.testing.assert_array_equal(outs[0].sender, eager.sender)
    assert 0 < outs[0].rays_cast[0] < ra


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(seed=st.integers(0, 2**31 - 1), spread=st.sampled_from([0.4, 1.0, 2.5]),
       original=st.booleans())
def test_hypothesis_lazy_rays_give_the_eager_readings(appendix_a, seed, spread, original):
    """SENSE_CAST (only the rays a reading needs, cast in the kernel) == SENSE_COLLECT + the ray kernel on
    every candidate's ray + SENSE_LOOKUP, bit for bit, on crowded random layouts (bodies overlapping,
    rays starting inside bodies, robots on top of cubes) and sparse ones."""
    d = original_world(appendix_a) if original else appendix_a
    w = World(d, EXP1_IR, backend="kinematic")
    p = w._plan
    rng = np.random.default_rng(seed)
    n, m = w.n, w.config.n_cubes
    poses = np.column_stack([rng.uniform(-spread, spread, (n, 2)), rng.uniform(-math.pi, math.pi, n)])
    cubes = np.column_stack([rng.uniform(-spread, spread, (m, 2)), rng.uniform(-math.pi, math.pi, m)])
    if rng.random() < 0.3:
        cubes[0, :2] = poses[0, :2] + rng.normal(0, 0.05, 2)  # a robot on a cube
    free = rng.random(m) < 0.7
    lights = rng.uniform(-4, 4, (len(w.light_colors), 2))
    world, tables, fp, rest = _sense_args(w, p, poses, cubes, free, lights, rng)
    ra = _rays(p, fp)
    noise, collect = rest()
    call(sense_worlds, SENSE_COLLECT, world, tables, ra, noise, collect)
    r = int(collect.rays_cast[0])
    _f, kd, ix = cast_rays(ra.start[:r], ra.end[:r], circles_of(poses, fp[0]), boxes_of(cubes, fp[1]), free,
                           fp[2], ra.ignore[:r])
    (noise, eager), (_, lazy) = rest(), rest()
    call(sense_worlds, SENSE_LOOKUP, world, tables, ra._replace(hit_kind=kd, hit_index=ix), noise, eager)
    call(sense_worlds, SENSE_CAST, world, tables, ra, noise, lazy)
    np.testing.assert_array_equal(lazy.obs, eager.obs)
    np.testing.assert_array_equal(lazy.sender, eager.sender)
    assert lazy.rays_cast[0] <= r
