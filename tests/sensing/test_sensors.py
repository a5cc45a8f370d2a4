"""Hand-computed sensor readings (noise off) for hand-placed layouts (thesis Eq. 3.1, 3.3-3.6)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from swarm2d.world import World
from tests.world.conftest import robot_world

PI = math.pi
H = 0.8  # light height above the floor


def reading(world_dict, layout, backend="kinematic"):
    """Noiseless observation blocks (dict key -> (N, n)) at the reset state."""
    w = World(world_dict, layout, backend=backend, noise=False)
    view = w.reset(0)
    obs = w.sense(view)
    return {key: obs[:, sl] for key, _n, sl in w.layout}


def ls(rho, phi):
    """Eq. 3.5 with the thesis constants (0.15, 0.75, phi^2), one light."""
    return math.exp(-0.15 * rho - 0.75 * phi**2)


def ds(rho, phi):
    """Eq. 3.3 with the thesis constants (0.5, 1.5, phi^2)."""
    return math.exp(-0.5 * rho - 1.5 * phi**2)


# --------------------------------------------------------------------------------------------------------
# light sensor, Eq. 3.5
# --------------------------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    "light,phis",
    [
        ((2.0, 0.0), (0.0, PI / 2, PI, PI / 2)),  # dead ahead
        ((0.0, 2.0), (PI / 2, 0.0, PI / 2, PI)),  # at 90 degrees (left, sector 2)
        ((-2.0, 0.0), (PI, PI / 2, 0.0, PI / 2)),  # behind
    ],
)
def test_light_sensor_eq_3_5(light, phis):
    d = robot_world([(0, 0, 0)], {"red_light_sensor": {}}, lights=[(*light, "red")])
    r = reading(d, [("red_light_sensor", 4)])["red_light_sensor"][0]
    rho = math.sqrt(4.0 + H**2)  # the light's height is part of rho
    np.testing.assert_allclose(r, [ls(rho, p) for p in phis], rtol=1e-12)


def test_light_sensor_rotated_robot_and_sum_of_lights():
    """Sector j points at theta + j pi/2 (Eq. 3.1); lights of the colour add up, clipped to 1."""
    d = robot_world([(1, 1, PI / 2)], {"red_light_sensor": {}}, lights=[(1, 3, "red"), (3, 1, "red")])
    r = reading(d, [("red_light_sensor", 4)])["red_light_sensor"][0]
    rho = math.sqrt(4.0 + H**2)
    up = (0.0, PI / 2, PI, PI / 2)  # light straight ahead of the rotated robot
    right = (PI / 2, PI, PI / 2, 0.0)  # light at its right: sector 4 (theta + 3 pi / 2)
    want = [min(1.0, ls(rho, a) + ls(rho, b)) for a, b in zip(up, right, strict=True)]
    np.testing.assert_allclose(r, want, rtol=1e-12)
    # close lights saturate at 1
    d = robot_world([(0, 0, 0)], {"red_light_sensor": {}}, lights=[(0.3, 0, "red"), (0.3, 0.1, "red")])
    r = reading(d, [("red_light_sensor", 4)])["red_light_sensor"][0]
    assert r[0] == 1.0


def test_light_sensor_colour_and_range():
    d = robot_world(
        [(0, 0, 0)],
        {"red_light_sensor": {}, "yellow_light_sensor": {"range": 2.0}},
        lights=[(2, 0, "yellow"), (-2, 0, "red")],
    )
    r = reading(d, [("red_light_sensor", 4), ("yellow_light_sensor", 4)])
    rho = math.sqrt(4 + H**2)
    np.testing.assert_allclose(r["red_light_sensor"][0], [ls(rho, p) for p in (PI, PI / 2, 0, PI / 2)])
    assert np.all(r["yellow_light_sensor"] == 0.0)  # rho = 2.15 > range 2


def test_light_sensor_original_preset_self_shadow():
    """Original code: exp(-0.1 rho - phi), half-aperture 135 deg, the robot's own body shadows sectors."""
    d = robot_world([(0, 0, 0)], {"red_light_sensor": {"preset": "original"}}, lights=[(2, 0, "red")])
    r = reading(d, [("red_light_sensor", 4)])["red_light_sensor"][0]
    rho = math.sqrt(4 + H**2)
    # the side devices at (0, +-0.16) look at (2, 0) through the body: shadowed; the back one too
    np.testing.assert_allclose(r, [math.exp(-0.1 * rho), 0.0, 0.0, 0.0], rtol=1e-12)
    # switching the shadow off leaves the 135-degree aperture: the back sector (phi = pi) still reads 0
    d = robot_world(
        [(0, 0, 0)],
        {"red_light_sensor": {"preset": "original", "self_occlusion": False}},
        lights=[(2, 0, "red")],
    )
    r = reading(d, [("red_light_sensor", 4)])["red_light_sensor"][0]
    side = math.exp(-0.1 * rho - PI / 2)
    np.testing.assert_allclose(r, [math.exp(-0.1 * rho), side, 0.0, side], rtol=1e-12)


# --------------------------------------------------------------------------------------------------------
# distance sensor, Eq. 3.3
# --------------------------------------------------------------------------------------------------------
def test_distance_sensor_robot_ahead():
    d = robot_world([(0, 0, 0), (1, 0, 0)], {"distance_sensor3D": {}})
    r = reading(d, [("distance_sensor3D", 4)])["distance_sensor3D"]
    # robot 0 sees robot 1 in its front sector only (the side and back devices are behind their tangent
    # planes: the own body blocks them); robot 1 sees robot 0 in its back sector
    np.testing.assert_allclose(r[0], [ds(1.0, 0), 0, 0, 0], rtol=1e-12)
    np.testing.assert_allclose(r[1], [0, 0, ds(1.0, 0), 0], rtol=1e-12)


def test_distance_sensor_object_hidden_behind_robot():
    """With lambda_rho = 0 the better-aligned far robot would win, but it is hidden behind the near one."""
    sensors = {"distance_sensor3D": {"lambda_rho": 0.0}}
    poses = [(0, 0, 0), (1.0, 0.1, 0), (2.0, 0.0, 0)]
    r = reading(robot_world(poses, sensors), [("distance_sensor3D", 4)])["distance_sensor3D"][0]
    near = math.exp(-1.5 * math.atan2(0.1, 1.0) ** 2)
    assert r[0] == pytest.approx(near, rel=1e-12)
    sensors = {"distance_sensor3D": {"lambda_rho": 0.0, "occlusion": False}}
    r = reading(robot_world(poses, sensors), [("distance_sensor3D", 4)])["distance_sensor3D"][0]
    assert r[0] == pytest.approx(1.0)
    # same with a cube as the hidden object
    d = robot_world(poses[:2], {"distance_sensor3D": {"lambda_rho": 0.0}}, cubes=[(2.0, 0.0)])
    r = reading(d, [("distance_sensor3D", 4)])["distance_sensor3D"][0]
    assert r[0] == pytest.approx(near, rel=1e-12)


@pytest.mark.parametrize("backend", ["kinematic", "pymunk2d"])
def test_distance_sensor_wall_closest_point(backend):
    """Right wall x = 5; robot centre at x = 3.5: rho = 1.5 to the closest point (5, 0)."""
    d = robot_world([(3.5, 0, 0)], {"distance_sensor3D": {}})
    r = reading(d, [("distance_sensor3D", 4)], backend)["distance_sensor3D"][0]
    np.testing.assert_allclose(r, [ds(1.5, 0), 0, 0, 0], rtol=1e-12)
    # facing the corner at 45 degrees: both walls at 1.5, each pi/4 off the front sector
    d = robot_world([(3.5, 3.5, PI / 4)], {"distance_sensor3D": {}})
    r = reading(d, [("distance_sensor3D", 4)], backend)["distance_sensor3D"][0]
    diag = ds(1.5, PI / 4)
    np.testing.assert_allclose(r, [diag, diag, 0, diag], rtol=1e-12)
    # beyond the range (3): nothing
    d = robot_world([(1.5, 0, 0)], {"distance_sensor3D": {}})
    r = reading(d, [("distance_sensor3D", 4)], backend)["distance_sensor3D"][0]
    np.testing.assert_array_equal(r, 0.0)


def test_distance_sensor_original_preset():
    d = robot_world([(0, 0, 0), (1, 0.5, 0)], {"distance_sensor3D": {"preset": "original"}})
    r = reading(d, [("distance_sensor3D", 4)])["distance_sensor3D"][0]
    rho, phi = math.hypot(1, 0.5), math.atan2(0.5, 1)
    # sector 0: exp(-0.7 rho - phi); sector 1 (pi/2): phi = 1.107 < 67.5 deg and the device at (0, 0.16)
    # faces the target ((1, 0.34) . (0, 1) > 0)
    np.testing.assert_allclose(
        r, [math.exp(-0.7 * rho - phi), math.exp(-0.7 * rho - (PI / 2 - phi)), 0, 0], rtol=1e-12
    )


# --------------------------------------------------------------------------------------------------------
# colour sensor
# --------------------------------------------------------------------------------------------------------
def test_color_sensor_range_and_sector():
    cs = {"color_sensor": {"range": 3}}
    r = reading(robot_world([(0, 0, 0)], cs, cubes=[(1.0, 0.5)]), [("color_sensor", 4)])["color_sensor"][0]
    np.testing.assert_array_equal(r, [1, 0, 0, 0])
    r = reading(robot_world([(0, 0, 0)], cs, cubes=[(-2.9, 0.0)]), [("color_sensor", 4)])["color_sensor"][0]
    np.testing.assert_array_equal(r, [0, 0, 1, 0])  # inside the range, behind
    r = reading(robot_world([(0, 0, 0)], cs, cubes=[(3.1, 0.0)]), [("color_sensor", 4)])["color_sensor"][0]
    np.testing.assert_array_equal(r, [0, 0, 0, 0])  # outside the range
    r = reading(robot_world([(0, 0, PI / 2)], cs, cubes=[(0.5, 0.0)]), [("color_sensor", 4)])["color_sensor"][
        0
    ]
    np.testing.assert_array_equal(r, [0, 0, 0, 1])  # at the right of a robot facing +y


def test_color_sensor_hidden_cube_and_colour():
    cs = {"color_sensor": {}}
    r = reading(robot_world([(0, 0, 0), (1, 0, 0)], cs, cubes=[(2.0, 0.0)]), [("color_sensor", 4)])
    np.testing.assert_array_equal(r["color_sensor"][0], [0, 0, 0, 0])  # behind robot 1
    np.testing.assert_array_equal(r["color_sensor"][1], [1, 0, 0, 0])
    r = reading(
        robot_world([(0, 0, 0)], {"color_sensor": {"color": "red"}}, cubes=[(1.0, 0.0)]),
        [("color_sensor", 4)],
    )
    np.testing.assert_array_equal(r["color_sensor"][0], 0)  # blue cube, red sensor


# --------------------------------------------------------------------------------------------------------
# ground, grasped, task sensors
# --------------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("x,inside", [(2.01, 1.0), (1.99, 0.0), (3.5, 1.0), (5.0 - 0.17, 1.0)])
def test_ground_sensor_border(x, inside):
    d = robot_world([(x, 0, 0)], {"ground_sensor": {}}, grounds=[(3.5, 0, 1.5, "grey")])
    assert reading(d, [("ground_sensor", 1)])["ground_sensor"][0, 0] == inside


def test_ground_sensor_colour_selective():
    g = [(0, 0, 1.0, "black")]
    assert (
        reading(robot_world([(0, 0, 0)], {"ground_sensor": {}}, grounds=g), [("ground_sensor", 1)])[
            "ground_sensor"
        ][0, 0]
        == 0.0
    )
    for cfg in ({"color": "black"}, {"color": "any"}, {"preset": "original"}):
        d = robot_world([(0, 0, 0)], {"ground_sensor": cfg}, grounds=g)
        assert reading(d, [("ground_sensor", 1)])["ground_sensor"][0, 0] == 1.0


def test_task_sensor_and_inhibition():
    sched = {"num_tasks": 2, "num_slots": 2, "total_timesteps": 10}
    pert = {"stimuli_inhibition": {"affected_robots": [1, 2], "stimuli": "task_sensor", "replace_value": -1}}
    d = robot_world(
        [(0, 0, 0), (1, 0, 0), (2, 0, 0)], {"task_sensor": {}}, scheduler=sched, perturbations=pert
    )
    w = World(d, [("task_sensor", 1)], backend="kinematic", noise=False)
    w.reset(3)
    first = w.scheduler.order[0]
    from swarm2d.controller import ConstantController

    ctl = ConstantController({}, 3)
    seen = [w.tick(ctl).obs[:, 0] for _ in range(10)]
    for t, obs in enumerate(seen):
        task = first if t < 5 else 1 - first
        np.testing.assert_array_equal(obs, [task, -1, -1])
