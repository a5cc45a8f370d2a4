"""The world tick: order of the steps, hooks, trace, reproducibility, backends agree on readings."""

from __future__ import annotations

import numpy as np
import pytest

from swarm2d.controller import ConstantController, FunctionController
from swarm2d.world import World, WorldRngs
from tests.world.conftest import EXP1_LAYOUT, robot_world

EXP1_IR = EXP1_LAYOUT + [("IR_receiver:msg", 8)]


def drive(n):
    return ConstantController(
        {"joint_velocity_actuator": [0.8, 0.3], "grasp_actuator": 1, "wireless_transmitter": [0.2, 0.9]}, n
    )


def test_appendix_a_runs_and_is_reproducible(appendix_a):
    runs = []
    for _ in range(2):
        w = World(appendix_a, EXP1_IR, backend="kinematic", record=True)
        w.reset(np.random.SeedSequence(42))
        w.run(drive(3), 30)
        runs.append(w.trace())
    for key in runs[0]:
        np.testing.assert_array_equal(runs[0][key], runs[1][key])
    tr = runs[0]
    assert tr["obs"].shape == (30, 3, 27) and tr["poses"].shape == (30, 3, 3)
    assert tr["lights"].shape == (30, 2, 2) and tr["messages"].shape == (30, 3, 2)
    assert tr["heard"].shape == (30, 3, 4, 2) and tr["task"].shape == (30,)
    assert np.all(np.isfinite(tr["obs"]))
    # quantized messages lie on the 2-level grid
    assert set(np.unique(tr["messages"])) <= {0.0, 1.0}
    w = World(appendix_a, EXP1_IR, backend="kinematic", record=True)
    w.reset(np.random.SeedSequence(43))
    w.run(drive(3), 30)
    assert not np.array_equal(w.trace()["poses"], tr["poses"])


def test_seed_forms():
    gens = WorldRngs.from_seed(np.random.default_rng(1))
    assert isinstance(gens.init, np.random.Generator)
    a = WorldRngs.from_seed(7).init.random()
    b = WorldRngs.from_seed(np.random.SeedSequence(7)).init.random()
    assert a == b


def test_hooks_get_the_new_state():
    d = robot_world([(0, 0, 0)], {"ground_sensor": {}}, {"joint_velocity_actuator": {"max_velocity": 10}})
    w = World(d, [("ground_sensor", 1)], backend="kinematic")
    got = []
    w.hooks.append(got.append)
    w.reset(0)
    w.run(ConstantController({"joint_velocity_actuator": [1.0, 1.0]}, 1), 3)
    assert [r.t for r in got] == [0, 1, 2]
    for r in got:
        assert r.state.poses[0, 0] == pytest.approx(r.sensed.poses[0, 0] + 0.77 * 0.02)
        assert r.state.t == r.t + 1


def test_tick_order_messages_task_lights():
    """Task and light of tick t are sensed at t; a message of tick t at t + 1; perturbation applied."""
    sched = {"num_tasks": 2, "num_slots": 2, "total_timesteps": 6}
    sensors = {"task_sensor": {}, "IR_receiver": {"msg_length": 1}}
    acts = {"wireless_transmitter": {"msg_length": 1}}
    d = robot_world([(0, 0, 0), (1, 0, 0)], sensors, acts, scheduler=sched)
    w = World(d, [("task_sensor", 1), ("IR_receiver:msg", 4)], backend="kinematic", noise=False)
    ctl = FunctionController(lambda t, o: {"wireless_transmitter": np.full((2, 1), 0.1 * (t + 1))}, 2)
    w.reset(0, ctl)
    order = w.scheduler.order
    for t in range(6):
        rec = w.tick(ctl)
        assert rec.obs[0, 0] == order[t // 3]
        # robot 1 is ahead of robot 0 (thesis sector 1, column 1); the cyclic reader refreshes it at the
        # routings of ticks 0, 4, ... (messages 0.1, 0.5) and they are read one tick later
        want = {0: 0.0, 1: 0.1, 2: 0.1, 3: 0.1, 4: 0.1, 5: 0.5}[t]
        assert rec.obs[0, 1] == pytest.approx(want)


@pytest.mark.parametrize("steps", [1, 25])
def test_same_layout_same_noiseless_readings_on_kinematic_and_pymunk2d(appendix_a, steps):
    """Robots driving in free space: pymunk's chord-velocity drive lands on the kinematic reference."""
    appendix_a["objects"]["robotA"]["actuators"].pop("grasp_actuator")
    obs = {}
    for backend in ("kinematic", "pymunk2d"):
        w = World(appendix_a, EXP1_IR, backend=backend, noise=False, record=True)
        w.reset(11)
        w.run(
            ConstantController(
                {"joint_velocity_actuator": [0.4, 0.35], "wireless_transmitter": [0.5, 0.5]}, 3
            ),
            steps,
        )
        obs[backend] = w.trace()
    np.testing.assert_allclose(obs["pymunk2d"]["poses"], obs["kinematic"]["poses"], atol=1e-9)
    np.testing.assert_allclose(obs["pymunk2d"]["obs"], obs["kinematic"]["obs"], atol=1e-8)
    assert np.any(obs["kinematic"]["obs"] > 0)


def test_noise_is_seeded_and_on_by_default(appendix_a):
    a = World(appendix_a, EXP1_LAYOUT, backend="kinematic")
    b = World(appendix_a, EXP1_LAYOUT, backend="kinematic", noise=False)
    a.reset(3)
    b.reset(3)
    oa = a.sense(a.view)
    ob = b.sense(b.view)
    diff = oa[:, :8] - ob[:, :8]
    assert np.std(diff) > 0.03  # sigma 0.1 light noise (clipped at 0 where the reading is small)
    a.reset(3)
    np.testing.assert_array_equal(a.sense(a.view), oa)


def test_one_cast_rays_call_per_tick_without_footprints(appendix_a):
    """A backend without ray footprints gets every ray of a tick in one ``cast_rays`` call; with them the
    kernel casts the rays itself and ``cast_rays`` is not called."""
    w = World(appendix_a, EXP1_IR, backend="kinematic")
    calls = []
    real = w.backend.cast_rays

    def spy(*args, **kw):
        calls.append(len(args[0]))
        return real(*args, **kw)

    w.backend.cast_rays = spy
    w.reset(1)
    w.run(drive(3), 10)
    assert calls == [] and w._plan.rays > 0
    w.backend.ray_footprints = lambda: None
    w.reset(1)
    w.run(drive(3), 10)
    assert len(calls) == 10 and min(calls) > 0
