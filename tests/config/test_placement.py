"""Initializers and an episode's layout: no overlaps, the fixed_random choices, clear errors."""

from __future__ import annotations

import math

import numpy as np
import pytest

from swarm2d.config import WorldConfig, place
from swarm2d.errors import ConfigError
from tests.world.conftest import robot_world


def test_initializers_no_overlap_and_choices(appendix_a):
    cfg = WorldConfig.from_dict(appendix_a)
    seen_yellow = set()
    for seed in range(60):
        p = place(cfg, 0.16, np.random.default_rng(seed))
        discs = [(x, y, 0.16) for x, y, _ in p.robots] + [(x, y, 0.2 / math.sqrt(2)) for x, y, _ in p.cubes]
        for a in range(len(discs)):
            for b in range(a):
                assert math.dist(discs[a][:2], discs[b][:2]) >= discs[a][2] + discs[b][2]
        assert np.all((p.robots[:, 0] >= -1) & (p.robots[:, 0] <= 1) & (p.robots[:, 1] >= -3))
        assert np.all(np.abs(p.robots[:, 2]) <= math.pi)
        np.testing.assert_array_equal(p.ground[:, 2], 1.5)
        yellow = [g for g in cfg.lights].index([g for g in cfg.lights if g.color == "yellow"][0])
        seen_yellow.add(tuple(p.lights[yellow]))
    assert seen_yellow == {(0.0, 3.5), (3.5, 0.0), (-3.5, 0.0)}
    a = place(cfg, 0.16, np.random.default_rng(5))
    b = place(cfg, 0.16, np.random.default_rng(5))
    np.testing.assert_array_equal(a.robots, b.robots)


def test_impossible_placement_is_a_clear_error():
    d = robot_world([(0, 0, 0)] * 1, {"ground_sensor": {}})
    d["objects"]["robots"]["num_instances"] = 6
    d["objects"]["robots"]["initializers"] = {
        "positions": {"name": "random_uniform", "params": {"low": [0, 0], "high": [0.3, 0.3]}}
    }
    cfg = WorldConfig.from_dict(d)
    with pytest.raises(ConfigError, match="could not place instance"):
        place(cfg, 0.16, np.random.default_rng(0), max_tries=200)
    d = robot_world([(0, 0, 0), (0.2, 0, 0)], {"ground_sensor": {}})
    with pytest.raises(ConfigError, match="overlaps"):
        place(WorldConfig.from_dict(d), 0.16, np.random.default_rng(0))


def _exp2_world():
    from swarm2d.config import load_raw

    return load_raw("communication")[0]["world"]


def test_light_rotation_turns_the_lights_and_keeps_the_rest_of_the_stream():
    d = _exp2_world()
    base = WorldConfig.from_dict(d)
    d["light_rotation"] = {"name": "fixed", "params": {"fixed_values": [math.pi / 2]}}
    quarter = WorldConfig.from_dict(d)
    p0, p1 = place(base, 0.16, np.random.default_rng(3)), place(quarter, 0.16, np.random.default_rng(3))
    np.testing.assert_array_equal(p0.lights, [[0.0, 1.5], [0.0, -1.5]])
    np.testing.assert_allclose(p1.lights, [[-1.5, 0.0], [1.5, 0.0]], atol=1e-15)
    np.testing.assert_array_equal(p0.robots, p1.robots)  # drawn before the rotation
    d["light_rotation"] = {"name": "random_uniform", "params": {"low": 0, "high": 2 * math.pi}}
    spun = WorldConfig.from_dict(d)
    angles = []
    for seed in range(40):
        p = place(spun, 0.16, np.random.default_rng(seed))
        np.testing.assert_array_equal(p.robots, place(base, 0.16, np.random.default_rng(seed)).robots)
        np.testing.assert_allclose(np.hypot(*p.lights.T), 1.5)
        np.testing.assert_allclose(p.lights[0], -p.lights[1], atol=1e-12)  # counterphase kept
        angles.append(math.atan2(p.lights[0, 1], p.lights[0, 0]))
    assert np.ptp(angles) > 5.0  # the phase covers the circle


def test_light_rotation_errors_name_the_path():
    d = _exp2_world()
    d["light_rotation"] = {"name": "random_uniform", "params": {"low": 1}}
    with pytest.raises(ConfigError, match=r"world\.light_rotation\.params"):
        WorldConfig.from_dict(d)
    d["light_rotation"] = {"name": "spin"}
    with pytest.raises(ConfigError, match=r"world\.light_rotation\.name"):
        WorldConfig.from_dict(d)


def test_uniform_rows_draws_what_numpy_uniform_draws():
    """The scalar-bound draws give rng.uniform(low, high, size=(n, d)) bit for bit, equal or per-dimension
    bounds, and leave the generator in the same state."""
    from swarm2d.config.placement import uniform_rows
    bounds = [((-4.5, -3.25), (4.5, 2.75)), ((-1.0, -1.0), (1.0, 1.0)), ((0.0,), (6.28,)),
              ((0.1, -1e-3, 2.0), (0.7, 1e5, 2.5))]
    for (low, high), n in [(lh, n) for lh in bounds for n in (1, 5)]:
        a, b = np.random.default_rng(11), np.random.default_rng(11)
        got = uniform_rows(a, low, high, n)
        want = b.uniform(low, high, size=(n, len(low)))
        assert got.tobytes() == want.tobytes()
        assert a.bit_generator.state == b.bit_generator.state


def test_placement_cache_returns_the_placement_of_the_same_generator_state(appendix_a):
    """A generator in a state seen before gets that placement (read-only) and the state its draws left;
    another state draws afresh; the oldest entry goes beyond the size."""
    from swarm2d.config.placement import PlacementCache
    cfg = WorldConfig.from_dict(appendix_a)
    cache = PlacementCache(cfg, 0.16, size=2)
    fresh = np.random.default_rng(5)
    want = place(cfg, 0.16, fresh)
    first = cache.place(np.random.default_rng(5))
    again = np.random.default_rng(5)
    got = cache.place(again)
    assert got is first                                    # from the cache
    assert again.bit_generator.state == fresh.bit_generator.state
    for a, b in zip((got.robots, got.cubes, got.lights, got.ground),
                    (want.robots, want.cubes, want.lights, want.ground), strict=True):
        np.testing.assert_array_equal(a, b)
        assert not a.flags.writeable
    other = cache.place(np.random.default_rng(6))
    assert not np.array_equal(other.robots, got.robots)
    cache.place(np.random.default_rng(7))                  # evicts seed 5's entry (size 2)
    assert cache.place(np.random.default_rng(5)) is not first
