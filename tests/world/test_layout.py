"""A world's observation layout is checked against the robot's sensors (names, widths, JSON paths)."""

from __future__ import annotations

import pytest

from swarm2d.errors import ConfigError
from swarm2d.world import World


def test_layout_errors(appendix_a):
    with pytest.raises(ConfigError, match="no sensor 'blue_light_sensor'"):
        World(appendix_a, [("blue_light_sensor", 4)], backend="kinematic")
    with pytest.raises(ConfigError, match="gives 4 value"):
        World(appendix_a, [("red_light_sensor", 3)], backend="kinematic")
    with pytest.raises(ConfigError, match=r"topology\.stimuli\.I1\.sensor"):
        World(appendix_a, {"I1": {"n": 4, "sensor": "distance_sensor"}}, backend="kinematic")
    w = World(
        appendix_a,
        {"I1": {"n": 8, "sensor": "IR_receiver:msg"}, "I2": {"n": 1, "sensor": "task_sensor"}},
        backend="kinematic",
    )
    assert w.obs_size == 9 and w.layout[0][2] == slice(0, 8)
