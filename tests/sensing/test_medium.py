"""IR medium (thesis 3.4): the Fig. 3.14 toy example, occlusion, ranges, no self-links."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from swarm2d.controller import FunctionController
from swarm2d.world import World
from tests.world.conftest import robot_world

# Fig. 3.14: A in the centre, B in its sector 1 (ahead), D in sector 3 (behind), C in sector 4 (at its right,
# theta + 3 pi / 2); nobody in sector 2. All static and facing the same way (theta = 0).
A, B, C, D = (0.0, 0.0, 0.0), (1.0, 0.0, 0.0), (0.0, -1.0, 0.0), (-1.0, 0.0, 0.0)
FREQ = np.array([0.0, 0.31, 0.17, 0.07, 0.53, 0.41])  # A, B, C, D (+ extras): distinct sines


def sine(t):
    """Distinct known sequences m_r(t) in [0, 1]."""
    return 0.5 + 0.5 * np.sin(FREQ * (t + 1))[:, None]


def toy_world(scheme="cyclic", extra=None, rx_range=4.0, tx_range=4.0, cubes=None):
    poses = [A, B, C, D] + (extra or [])
    sensors = {
        "IR_receiver": {"n_sectors": 4, "range": rx_range, "msg_length": 1, "selection_scheme": scheme}
    }
    actuators = {"wireless_transmitter": {"range": tx_range, "msg_length": 1}}
    d = robot_world(poses, sensors, actuators, cubes=cubes)
    return World(d, [("IR_receiver:msg", 4)], backend="kinematic", noise=False)


def run(world, steps, fn=sine):
    n = world.n
    ctl = FunctionController(lambda t, obs: {"wireless_transmitter": fn(t)[:n]}, n, record=True)
    world.reset(0, ctl)
    world.run(ctl, steps)
    return np.array(ctl.seen)  # (T, N, 4)


def test_fig_3_14_cyclic_sampling():
    obs = run(toy_world(), 24)[:, 0, :]  # robot A
    sender_of_sector = {0: 1, 1: None, 2: 3, 3: 2}  # B, nobody, D, C
    for t in range(24):
        for j in range(4):
            # sector j is refreshed at the routings s = j, j + 4, ... (step 5 of tick s) and read at s + 1
            s_last = [s for s in range(t) if s % 4 == j]
            who = sender_of_sector[j]
            want = 0.0 if (who is None or not s_last) else sine(s_last[-1])[who, 0]
            assert obs[t, j] == pytest.approx(want, abs=1e-15), (t, j)
    # sample-and-hold: each sector changes at most once every 4 ticks, sector 2 is always zero
    assert np.all(obs[:, 1] == 0.0)
    for j in (0, 2, 3):
        changes = np.flatnonzero(np.diff(obs[:, j]) != 0) + 1
        assert np.all(changes % 4 == (j + 1) % 4)


def test_fig_3_14_random_selection_only_reads_sectors_with_a_sender():
    w = toy_world("random")
    obs = run(w, 200)[:, 0, :]
    assert np.all(obs[:, 1] == 0.0)
    # each held value is a message its sector's sender sent at an earlier tick
    for j, who in ((0, 1), (2, 3), (3, 2)):
        sent = np.array([sine(t)[who, 0] for t in range(200)])
        for t in range(1, 200):
            v = obs[t, j]
            assert v == 0.0 or np.any(np.isclose(v, sent[:t], atol=1e-15))
        assert np.count_nonzero(np.diff(obs[:, j])) > 20


def test_message_sent_at_t_heard_at_t_plus_1():
    obs = run(toy_world(), 3)[:, 0, 0]
    assert obs[0] == 0.0 and obs[1] == pytest.approx(sine(0)[1, 0])


def test_occlusion_blocks_message():
    obs = run(toy_world(cubes=[(0.55, 0.0)]), 8)[:, 0, :]
    assert np.all(obs[:, 0] == 0.0)  # B is behind the cube
    assert np.any(obs[:, 2] != 0.0)  # D still heard


@pytest.mark.parametrize("rx,tx,heard", [(4.0, 4.0, True), (0.9, 4.0, False), (4.0, 0.9, False)])
def test_ranges(rx, tx, heard):
    obs = run(toy_world(rx_range=rx, tx_range=tx), 8)[:, 0, :]
    assert np.any(obs[:, 0] != 0.0) == heard


def test_strongest_sender_wins():
    """Two robots in sector 1 of A: the nearer/better aligned one is heard."""
    w = toy_world(extra=[(2.5, 0.3, 0.0)])
    obs = run(w, 8)[:, 0, :]
    assert obs[1, 0] == pytest.approx(sine(0)[1, 0])
    np.testing.assert_array_equal(w.medium.sender[0], [1, -1, 3, 2])


@settings(max_examples=25, deadline=None)
@given(
    st.lists(
        st.tuples(st.floats(-4.5, 4.5), st.floats(-4.5, 4.5), st.floats(-math.pi, math.pi)),
        min_size=2,
        max_size=6,
    ),
    st.integers(0, 2**31 - 1),
)
def test_hypothesis_no_self_links_and_finite(poses, seed):
    n = len(poses)
    sensors = {"IR_receiver": {"range": 3.0, "msg_length": 2, "noise_sigma": 0.05}}
    actuators = {"wireless_transmitter": {"range": 2.5, "msg_length": 2}}
    d = robot_world(poses, sensors, actuators)
    d["objects"]["robots"]["initializers"]["positions"] = {
        "name": "random_uniform",
        "params": {"low": [-4.5, -4.5], "high": [4.5, 4.5]},
    }
    w = World(d, [("IR_receiver:msg", 8)], backend="kinematic")
    rng = np.random.default_rng(seed)
    ctl = FunctionController(lambda t, obs: {"wireless_transmitter": rng.random((n, 2))}, n)
    w.reset(seed, ctl)
    for _ in range(6):
        rec = w.tick(ctl)
        assert np.all(np.isfinite(rec.obs))
        sender = w.medium.sender
        assert not np.any(sender == np.arange(n)[:, None])
        p = rec.sensed.poses
        for i, j in zip(*np.nonzero(sender >= 0), strict=True):
            k = sender[i, j]
            assert math.hypot(*(p[k, :2] - p[i, :2])) <= 2.5 + 1e-12


@pytest.mark.parametrize("backend", ["kinematic", "numba2d"])
def test_a_transmitter_override_makes_robot_0_send_the_task(backend):
    """``transmitter_override`` (``--clamp wireless_transmitter=task@0``): whatever the networks output
    (here 0.3 for everyone), robot 0 sends task / (num_tasks - 1), 0 in the first slot and 1 in the second
    (2 slots of 20 ticks), and a receiver that selects robot 0 as its sector's sender holds exactly that;
    the other robots' messages stay 0.3 (the hold buffer takes the selected sector's sender each tick)."""
    from swarm2d.config import load_experiment
    from swarm2d.config.world import Clamp

    ex = load_experiment("quick_communication").with_schedule(steps=40).with_clamps(
        [Clamp.parse("wireless_transmitter=task@0")])
    assert ex.world.robots.tx_overrides[0].affected_robots == (0,)
    stimuli = {s.name: {"n": s.n, "sensor": s.sensor} for s in ex.topology.stimuli}
    w = World(ex.world, stimuli, backend=backend)
    w.reset(3)
    ctrl = FunctionController(lambda t, o: {"wireless_transmitter": np.full((4, 1), 0.3)}, 4)
    heard = {0.0: 0, 1.0: 0}
    for t in range(40):
        rec = w.tick(ctrl)
        task = rec.task / 1.0
        assert rec.messages[0, 0] == task and rec.messages[1:, 0].tolist() == [0.3] * 3, t
        sender, held, sel = w.medium.sender, w.medium.held, w.medium.selected
        for i in range(1, 4):
            if sender[i, sel[i]] == 0:
                heard[task] += 1
                assert held[i, sel[i], 0] == task
    assert heard[0.0] > 0 and heard[1.0] > 0


def test_an_override_share_switches_it_per_trial_and_draws_nothing_else():
    """``share`` 0.5: in each trial robot 0 sends the task at every tick (override on) or its network's 0.3
    at every tick (off); on in about half of 40 trials (binomial: 10-30 with probability > 0.998); share 0
    never; the draw comes after the placement, so the start poses equal the share-1 world's."""
    from swarm2d.config import load_experiment
    from swarm2d.config.world import Clamp

    key = "world.objects.robotA.perturbations.transmitter_override"
    base = load_experiment("quick_communication").with_schedule(steps=20)
    stimuli = {s.name: {"n": s.n, "sensor": s.sensor} for s in base.topology.stimuli}
    always = World(base.with_clamps([Clamp.parse("wireless_transmitter=task@0")]).world, stimuli)
    half = World(base.with_overrides(**{key: {"affected_robots": [0], "value": "task", "share": 0.5}}).world,
                 stimuli)
    never = World(base.with_overrides(**{key: {"affected_robots": [0], "value": "task", "share": 0.0}}).world,
                  stimuli)
    ctrl = FunctionController(lambda t, o: {"wireless_transmitter": np.full((4, 1), 0.3)}, 4)
    ons = []
    for seed in range(40):
        start = half.reset(seed).poses.copy()
        np.testing.assert_array_equal(start, always.reset(seed).poses)
        never.reset(seed)
        on = bool(half.tx_override_on[0])
        ons.append(on)
        for _ in range(20):
            rec = half.tick(ctrl)
            assert rec.messages[0, 0] == (rec.task / 1.0 if on else 0.3)
            assert never.tick(ctrl).messages[0, 0] == 0.3
    assert 10 <= sum(ons) <= 30 and not never.tx_override_on.any() and always.tx_override_on.all()
