"""Light orbit controller (Eq. 4.1-4.2) and task scheduler (slots, permutations)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from swarm2d.controller import ConstantController
from swarm2d.scheduler import (
    LightOrbitController,
    OrbitParams,
    SchedulerParams,
    TaskScheduler,
    orbit_reference,
)
from swarm2d.world import World
from tests.world.conftest import fixed, robot_world


def test_orbit_eq_4_1_closed_form():
    """r(0) = 0, r(t+1) = r + (R - r)/50 gives r(t) = R (1 - (49/50)^t); vartheta(t) = 0.01 t."""
    orbit = LightOrbitController(OrbitParams(), 1)
    orbit.reset(np.array([[0.7, -0.2]]))  # start "centre" ignores the initial position
    t = np.arange(400)
    r = 1.5 * (1 - (49 / 50) ** t)
    want = np.column_stack([r * np.cos(0.01 * t), r * np.sin(0.01 * t)])
    got = np.vstack([orbit.advance(k) for k in t])
    np.testing.assert_allclose(got, want, atol=1e-12)
    np.testing.assert_allclose(orbit_reference(OrbitParams(), 400), want, atol=1e-12)


def test_orbit_clockwise_from_initial_and_original_linear():
    p = OrbitParams(direction=-1, start="initial")
    orbit = LightOrbitController(p, 2)
    orbit.reset(np.array([[0.0, 1.5], [0.0, -1.5]]))  # experiment 2: counterphase on R = 1.5
    for k in range(101):
        pos = orbit.advance(k)
    ang = math.pi / 2 - 100 * 0.01
    np.testing.assert_allclose(
        pos,
        [[1.5 * math.cos(ang), 1.5 * math.sin(ang)], [-1.5 * math.cos(ang), -1.5 * math.sin(ang)]],
        atol=1e-12,
    )
    lin = OrbitParams(angular_step=0.005, target_radius=2.5, radius_mode="linear", start="initial")
    ref = orbit_reference(lin, 1000, (0.0, 0.0))
    np.testing.assert_allclose(np.hypot(*ref[10]), 0.04, atol=1e-12)
    assert np.hypot(*ref[-1]) == pytest.approx(2.5)


def test_world_light_moved_at_t_is_sensed_at_t():
    d = robot_world([(0, -2, 0)], {"red_light_sensor": {}})
    d["objects"]["red"] = {
        "type": "light_source",
        "num_instances": 1,
        "controller": "light_orbit_controller",
        "initializers": {"positions": fixed([(0, 0)])},
        "params": {"color": "red"},
    }
    w = World(d, [("red_light_sensor", 4)], backend="kinematic", noise=False)
    w.reset(0)
    want = orbit_reference(OrbitParams(), 30)
    ctl = ConstantController({}, 1)
    for t in range(30):
        rec = w.tick(ctl)
        np.testing.assert_allclose(rec.sensed.lights[0], want[t], atol=1e-12)
        dx, dy = want[t] - [0.0, -2.0]
        rho = math.sqrt(dx * dx + dy * dy + 0.8**2)
        phi0 = abs(math.atan2(dy, dx))
        assert rec.obs[0, 0] == pytest.approx(math.exp(-0.15 * rho - 0.75 * phi0**2), rel=1e-12)


def test_scheduler_equal_and_original_slots():
    s = TaskScheduler(SchedulerParams(2, 2, 4000))
    assert [s.slot(t) for t in (0, 1999, 2000, 3999, 4000)] == [0, 0, 1, 1, 1]
    s = TaskScheduler(SchedulerParams(2, 3, 10))
    assert [s.slot(t) for t in range(10)] == [0, 0, 0, 0, 1, 1, 1, 2, 2, 2]
    o = TaskScheduler(SchedulerParams(2, 2, 4000, slot_mode="original"))  # slot length 4000 // 2 + 1 = 2001
    assert [o.slot(t) for t in (2000, 2001, 4000)] == [0, 1, 1]
    for sched, steps in ((s, 12), (o, 4100), (TaskScheduler(SchedulerParams(3, 7, 1000)), 1000)):
        assert sched.slots(steps).tolist() == [sched.slot(t) for t in range(steps)]


def test_scheduler_permutations():
    rng = np.random.default_rng(0)
    s = TaskScheduler(SchedulerParams(2, 2, 100))
    firsts = []
    for _ in range(200):
        s.reset(rng)
        assert sorted(s.order) == [0, 1]
        firsts.append(s.order[0])
    assert 70 < sum(firsts) < 130
    c = TaskScheduler(SchedulerParams(2, 4, 100))  # A-B-A-B or B-A-B-A
    for _ in range(20):
        c.reset(rng)
        assert list(c.order[2:]) == list(c.order[:2]) and c.order[0] != c.order[1]
    r = TaskScheduler(SchedulerParams(3, 6, 100, repeat="reshuffle"))
    patterns = set()
    for _ in range(50):
        r.reset(rng)
        assert sorted(r.order[:3]) == sorted(r.order[3:]) == [0, 1, 2]
        patterns.add(tuple(r.order))
    assert len(patterns) > 6
    few = TaskScheduler(SchedulerParams(4, 2, 100))
    for _ in range(20):
        few.reset(rng)
        assert few.order[0] != few.order[1]
    assert few.task(99) == few.order[1]
