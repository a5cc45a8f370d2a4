"""Fitness functions (thesis Eq. 4.3-4.8) on placed robots and cubes whose scores are known by hand."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from swarm2d.errors import ConfigError
from swarm2d.fitness import (
    CubeTransportParams,
    EpisodeArrays,
    LightPursuitParams,
    cube_transport,
    cubes_in_nest,
    geometric_mean,
    light_pursuit,
    make_fitness,
    parse_fitness_params,
)

RAW = LightPursuitParams(normalize=False)


def parked(T, R, offset=(0.0, 0.0)):
    light = np.column_stack([np.cos(np.arange(T) * 0.01), np.sin(np.arange(T) * 0.01)]) * 1.5
    robots = np.repeat(light[:, None, :], R, axis=1) + np.asarray(offset)
    return robots, light


def test_parked_on_the_light_for_a_whole_slot_scores_one():
    robots, light = parked(1000, 3)
    assert light_pursuit(robots, light) == pytest.approx(1.0, abs=1e-15)
    assert light_pursuit(robots, light, RAW) == pytest.approx(2.0, abs=1e-15)


def test_far_from_the_light_scores_zero():
    robots, light = parked(1000, 3, offset=(2.0, 0.0))
    assert light_pursuit(robots, light) == 0.0


def test_transit_term_by_hand():
    # robots 0.75 from the light: transit term = mean over t<100 of max(1 - 0.75/rho(t), 0),
    # rho(t) = max(1.5 - t/100, 0.5); steady term = 0 (0.75 > 0.5).
    robots, light = parked(400, 2, offset=(0.75, 0.0))
    t = np.arange(100)
    rho = np.maximum(1.5 - t / 100, 0.5)
    expected = np.maximum(1 - 0.75 / rho, 0).sum() / 100
    assert light_pursuit(robots, light, RAW) == pytest.approx(expected, rel=1e-12)
    assert light_pursuit(robots, light) == pytest.approx(expected / 2, rel=1e-12)


def test_linear_steady_term_by_hand():
    # steady="linear": robots 0.75 from the light score 1 - 0.75 / 1.5 = 0.5 per steady-state tick (the step
    # term gives them 0); the transit term is the thesis's, as in test_transit_term_by_hand
    robots, light = parked(400, 2, offset=(0.75, 0.0))
    t = np.arange(100)
    transit = np.maximum(1 - 0.75 / np.maximum(1.5 - t / 100, 0.5), 0).sum() / 100
    linear = parse_fitness_params({"light": {"steady": "linear", "normalize": False}}).light
    assert light_pursuit(robots, light, linear) == pytest.approx(transit + 0.5, rel=1e-12)
    wide = LightPursuitParams(normalize=False, steady="linear", steady_radius=3.0)
    assert light_pursuit(robots, light, wide) == pytest.approx(transit + 0.75, rel=1e-12)
    far, light = parked(400, 2, offset=(2.0, 0.0))
    assert light_pursuit(far, light, linear) == 0.0  # outside the cone: nothing, as the step term
    on, light = parked(400, 2)
    assert light_pursuit(on, light, linear) == pytest.approx(2.0, abs=1e-15)  # parked: both terms 1


def test_fitness_params_reach_the_fitness_function():
    # one robot 0.75 from the red light all episode (both slots red): the combined score is F_1's
    robots, light = parked(400, 1, offset=(0.75, 0.0))
    ep = EpisodeArrays(robot_xy=robots, light_xy=np.stack([light, light + 9.0], axis=1),
                       light_colors=["red", "yellow"], cube_xy=np.zeros((400, 0, 2)),
                       ground_xy=np.zeros((0, 2)), ground_radius=np.zeros(0), ground_colors=[],
                       slots=[(0, 0, 200), (0, 200, 400)])
    t = np.arange(100)
    transit = np.maximum(1 - 0.75 / np.maximum(1.5 - t / 100, 0.5), 0).sum() / 100
    assert make_fitness("communication")(ep).per_task[0] == pytest.approx(transit / 2, rel=1e-12)
    params = parse_fitness_params({"light": {"steady": "linear"}})
    assert make_fitness("communication", params=params)(ep).per_task[0] == pytest.approx((transit + 0.5) / 2,
                                                                                          rel=1e-12)


def test_light_robots_counts_only_the_listed_robots():
    """``light.robots``: robots 1-3 parked on the red light, robot 0 far from it; counting [1, 2, 3]
    the slot scores 1 (R = 3), counting all of them 3/4 in the steady state, and the transit term
    (robot 0 beyond every radius) is 3/4 of the parked one's too."""
    robots, light = parked(400, 4)
    robots[:, 0] += 5.0
    ep = EpisodeArrays(robot_xy=robots, light_xy=np.stack([light, light + 9.0], axis=1),
                       light_colors=["red", "yellow"], cube_xy=np.zeros((400, 0, 2)),
                       ground_xy=np.zeros((0, 2)), ground_radius=np.zeros(0), ground_colors=[],
                       slots=[(0, 0, 200), (1, 200, 400)])
    uninformed = parse_fitness_params({"light": {"robots": [1, 2, 3]}})
    assert uninformed.light.robots == (1, 2, 3)
    assert make_fitness("communication", params=uninformed)(ep).per_task[0] == pytest.approx(1.0, abs=1e-15)
    assert make_fitness("communication")(ep).per_task[0] == pytest.approx(0.75, abs=1e-15)
    alone = parse_fitness_params({"light": {"robots": [0]}})
    assert make_fitness("communication", params=alone)(ep).per_task[0] == 0.0


P = "algorithm.fitness_params"


@pytest.mark.parametrize("block, message", [
    ({"light": {"stedy": "linear"}}, f"{P}.light.stedy: unknown key (did you mean 'steady'?)"),
    ({"light": {"steady": "cone"}}, f"{P}.light.steady: expected one of ['step', 'linear'], got 'cone'"),
    ({"light": {"transit_steps": 0}}, f"{P}.light.transit_steps: expected an integer >= 1, got 0"),
    ({"cubes": {"normalize": 1}}, f"{P}.cubes.normalize: expected true or false, got 1"),
    ({"lights": {}}, f"{P}.lights: unknown key (did you mean 'light'?)"),
    ({"light": {"steady_radius": -1}}, f"{P}.light.steady_radius: expected a number > 0.0, got -1"),
    ({"light": {"robots": 1}}, f"{P}.light.robots: expected a list of robot indices, e.g. [1, 2, 3], got 1"),
    ({"light": {"robots": [1, -1]}}, f"{P}.light.robots[1]: expected an integer >= 0, got -1"),
    ({"light": {"robots": [1, 1]}}, f"{P}.light.robots: a robot is listed twice in [1, 1]"),
])
def test_fitness_params_errors_name_the_path(block, message):
    with pytest.raises(ConfigError) as err:
        parse_fitness_params(block)
    assert str(err.value).startswith(message)


def test_set_makes_the_fitness_params_sections_and_the_run_scores_with_them():
    from swarm2d.config import apply_override, load_experiment
    raw = {"algorithm": {}}
    apply_override(raw, "algorithm.fitness_params.light.steady=linear")
    assert raw == {"algorithm": {"fitness_params": {"light": {"steady": "linear"}}}}
    with pytest.raises(ConfigError, match="missing section"):
        apply_override(raw, "algorithm.fitnes_params.light.steady=linear")
    ex = load_experiment("quick_communication").with_assignments(
        ["algorithm.fitness_params.light.steady=linear", "algorithm.fitness_params.light.rho_min=0.4"])
    assert ex.algorithm.fitness_params.light == LightPursuitParams(steady="linear", rho_min=0.4)
    assert load_experiment("quick_communication").algorithm.fitness_params.light == LightPursuitParams()
    with pytest.raises(ConfigError, match=r"light.robots: robot 4 is not in the swarm of 4 robots \("):
        load_experiment("quick_communication", ["algorithm.fitness_params.light.robots=[1,4]"])


def test_steady_term_counts_robots_within_half_a_unit():
    # one robot of two parked within 0.4 from t = 100 on, the other 3 units away all the time
    T = 600
    robots, light = parked(T, 2)
    robots[:, 1] += 3.0
    robots[:, 0] += np.array([0.4, 0.0])
    robots[:100, 0] += 10.0  # far away during the transit phase: transit term 0
    assert light_pursuit(robots, light, RAW) == pytest.approx(0.5, rel=1e-12)


def test_boundary_heaviside_is_strict():
    light = np.zeros((300, 2))
    robots = np.tile([0.5, 0.0], (300, 1, 1))
    # at exactly rho_min the Heaviside gives 0; the transit term is max(1 - 0.5/rho, 0)
    t = np.arange(100)
    expected = np.maximum(1 - 0.5 / np.maximum(1.5 - t / 100, 0.5), 0).sum() / 100
    assert light_pursuit(robots, light, RAW) == pytest.approx(expected, rel=1e-12)


NEST = np.array([3.5, 0.0])


def test_all_cubes_placed_in_the_right_nest():
    start = np.array([[0.0, 0.0], [0.5, 0.5], [-0.5, 0.2]])
    end = NEST + np.array([[0.0, 0.0], [0.3, 0.1], [-0.2, -0.4]])
    # each cube in the nest (n_c = 3) and moved >= 1.5 toward it (d_c = 1): (3 + 3) / (2 * 3) = 1
    assert cube_transport(start, end, NEST, 1.5) == pytest.approx(1.0)
    assert cube_transport(start, end, NEST, 1.5, CubeTransportParams(normalize=False)) == pytest.approx(2.0)
    assert cubes_in_nest(end, NEST, 1.5) == 3


def test_cubes_moved_toward_and_away_from_the_nest():
    start = np.array([[0.0, 0.0], [0.0, 1.0]])
    end = np.array([[0.75, 0.0], [-1.0, 1.0]])  # cube 0: 0.75 toward (d = 0.5); cube 1: away (d = 0)
    assert cube_transport(start, end, NEST, 1.5, CubeTransportParams(normalize=False)) == pytest.approx(0.25)
    assert cube_transport(start, end, NEST, 1.5) == pytest.approx(0.125)


def test_untouched_cubes_score_zero():
    start = np.array([[0.0, 0.0], [1.0, 1.0]])
    assert cube_transport(start, start, NEST, 1.5) == 0.0


def test_geometric_mean_of_a_zero_and_a_one():
    assert geometric_mean([0.0, 1.0]) == 0.0
    assert geometric_mean([0.25, 1.0]) == pytest.approx(0.5)
    assert geometric_mean([0.5, 0.5]) == pytest.approx(0.5)
    assert np.isnan(geometric_mean([np.nan, 1.0]))


@settings(max_examples=50, deadline=None)
@given(st.lists(st.floats(0.01, 1.0), min_size=1, max_size=5))
def test_geometric_mean_bounded_by_min_and_max(values):
    g = geometric_mean(values)
    assert min(values) - 1e-12 <= g <= max(values) + 1e-12


def _episode(T=400, slots=((0, 0, 200), (1, 200, 400))):
    robots, red = parked(T, 3)
    yellow = np.tile(NEST, (T, 1))
    cubes = np.zeros((T, 2, 2))
    cubes[200:] = NEST  # both cubes carried into the nest during slot 1 (teleport at 200)
    cubes[200, :] = 0.0
    return EpisodeArrays(robot_xy=robots, light_xy=np.stack([red, yellow], axis=1),
                         light_colors=["red", "yellow"], cube_xy=cubes,
                         ground_xy=np.array([[0, 3.5], [3.5, 0], [-3.5, 0]]),
                         ground_radius=np.full(3, 1.5), ground_colors=["grey"] * 3, slots=list(slots))


def test_task_switching_scores_each_task_on_its_own_slot():
    scores = make_fitness("task_switching")(_episode())
    np.testing.assert_allclose(scores.per_task, [1.0, 1.0])
    assert scores.total == pytest.approx(1.0)


def test_task_switching_with_the_tasks_in_the_wrong_slots():
    # light followed in slot 1 only while the task there is cube transport -> light task fails in slot 0
    ep = _episode(slots=((1, 0, 200), (0, 200, 400)))
    ep.robot_xy[:200] += 5.0
    scores = make_fitness("task_switching")(ep)
    assert scores.per_task[1] == 0.0  # cubes did not move during slot 0
    assert scores.total == 0.0


def test_communication_fitness_pursues_red_then_yellow():
    ep = _episode()
    scores = make_fitness("communication")(ep)
    assert scores.per_task[0] == pytest.approx(1.0)
    assert scores.per_task[1] == 0.0  # robots stay on the red light, the yellow one is 3.5+ away
    assert scores.total == 0.0


def test_unknown_fitness_name_suggests_the_closest():
    with pytest.raises(ConfigError, match="did you mean 'task_switching'"):
        make_fitness("task_switchin")


def test_a_task_never_scheduled_is_left_out_of_the_geometric_mean():
    ep = _episode(slots=((0, 0, 400),))
    scores = make_fitness("task_switching")(ep)
    assert scores.per_task[0] == pytest.approx(1.0) and np.isnan(scores.per_task[1])
    assert scores.total == pytest.approx(1.0)
