"""``world.physics``: per-backend constructor options in the config (parse, errors with their JSON path,
``--set`` on demand, and that an episode runs with them on that backend only)."""

from __future__ import annotations

import numpy as np
import pytest

from backends.numba2d import P_ROBOT_HOLD
from swarm2d.config import apply_override, load_experiment
from swarm2d.episode import EpisodeRunner
from swarm2d.errors import ConfigError


def _with(*assignments):
    ex = load_experiment("quick_communication")
    return ex.with_assignments(list(assignments))


def test_options_parse_by_canonical_name_and_set_makes_the_section():
    raw = {"world": {}}
    apply_override(raw, "world.physics.numba2d.robot_hold=0.68")
    apply_override(raw, "world.physics.3D.wheel_friction=3.0")
    assert raw == {"world": {"physics": {"numba2d": {"robot_hold": 0.68}, "3D": {"wheel_friction": 3.0}}}}
    with pytest.raises(ConfigError, match="missing section"):
        apply_override(raw, "world.phyics.numba2d.robot_hold=1")
    world = _with("world.physics.numba2d.robot_hold=0.68", "world.physics.3D.wheel_friction=3.0").world
    assert world.physics == {"numba2d": {"robot_hold": 0.68}, "pybullet3d": {"wheel_friction": 3.0}}
    assert world.backend_options("3D") == {"wheel_friction": 3.0}
    assert world.backend_options("pymunk2d") == {}
    assert _with().world.physics == {}


@pytest.mark.parametrize(("assignment", "where", "what"), [
    ("world.physics.bullet.x=1", "world.physics.bullet", "unknown backend"),
    ("world.physics.numba2d.robot_hod=0.5", "world.physics.numba2d.robot_hod", "did you mean 'robot_hold'"),
    ('world.physics.numba2d.robot_hold=[1]', "world.physics.numba2d.robot_hold", "expected a number"),
    ('world.physics.numba2d=3', "world.physics.numba2d", "expected an object"),
])
def test_bad_options_name_their_json_path(assignment, where, what):
    with pytest.raises(ConfigError) as info:
        _with(assignment)
    assert f".json: {where}: " in str(info.value) and what in str(info.value)


def test_a_value_the_backend_refuses_is_reported_at_its_section_when_the_world_is_built():
    ex = _with("world.physics.numba2d.robot_hold=1.5")
    with pytest.raises(ConfigError, match=r"world\.physics\.numba2d: robot_hold must be in \[0, 1\)"):
        EpisodeRunner(ex, "numba2d")
    EpisodeRunner(ex, "kinematic").close()  # another backend does not read them


def test_episodes_run_with_the_options_of_their_backend_only_and_explicit_kwargs_win():
    held = _with("world.physics.numba2d.robot_hold=0.68", "world.physics.pymunk2d.contact_friction=0.9")
    plain = _with()
    runners = {
        "held": EpisodeRunner(held, "numba2d"), "plain": EpisodeRunner(plain, "numba2d"),
        "explicit": EpisodeRunner(held, "numba2d", backend_kwargs={"robot_hold": 0.0}),
    }
    hold = {k: r.world.backend._params[P_ROBOT_HOLD] for k, r in runners.items()}
    assert hold == {"held": 0.68, "plain": 0.0, "explicit": 0.0}
    pm = EpisodeRunner(held, "pymunk2d")
    assert pm.world.backend._contact_friction == 0.9
    pm.close()
    # same genomes, same seeds: the held world's episodes differ, the explicit override's equal plain's
    from neuro.topology import init_params
    genomes = [init_params(plain.topology, np.random.default_rng([5, b])) for b in range(4)]
    seeds = [(5, 0, b) for b in range(4)]
    scores = {k: repr(r.run_batch(params=genomes, seeds=seeds)) for k, r in runners.items()}
    assert scores["explicit"] == scores["plain"] != scores["held"]


def test_wheel_acceleration_is_the_world_s_own_ramp_on_that_backend_only():
    """``physics.<backend>.wheel_acceleration`` replaces the wheel actuator's ``max_acceleration`` on that
    backend: from rest at a full command, 180 rad/s^2 over the 0.02 s tick gives 3.6, 7.2, 10.8, 13 rad/s
    (the limit 13), while the other backends take the command at once."""
    from swarm2d.controller import FunctionController
    from swarm2d.world import World

    ex = _with("world.physics.numba2d.wheel_acceleration=180")
    stimuli = {s.name: {"n": s.n, "sensor": s.sensor} for s in ex.topology.stimuli}
    speeds = {}
    for backend in ("numba2d", "kinematic"):
        world = World(ex.world, stimuli, backend=backend)
        world.reset(3)
        n = world.n
        actions = {"joint_velocity_actuator": np.ones((n, 2)), "wireless_transmitter": np.zeros((n, 1))}
        ctl = FunctionController(lambda t, obs, a=actions: a, n)
        speeds[backend] = [world.tick(ctl).wheel_speeds[0, 0] for _ in range(5)]
        world.backend.close()
    np.testing.assert_allclose(speeds["numba2d"], [3.6, 7.2, 10.8, 13.0, 13.0], rtol=1e-12)
    assert speeds["kinematic"] == [13.0] * 5
    assert ex.world.backend_options("numba2d") == {}  # not a constructor keyword
