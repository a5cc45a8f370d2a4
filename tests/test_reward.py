"""swarm2d.reward: the running fitness S(t) against the fitness function on the truncated episode."""

from __future__ import annotations

import numpy as np
import pytest

from swarm2d.fitness import EpisodeArrays, make_fitness, parse_fitness_params
from swarm2d.reward import RunningScore

LINEAR = {"light": {"steady": "linear", "steady_radius": 1.2, "rho_min": 0.4},
          "cubes": {"displacement_norm": 2}}


@pytest.mark.parametrize("fitness_params", [None, LINEAR, {"light": {"robots": [2, 0]}}],
                         ids=["thesis", "linear", "two-robots"])
@pytest.mark.parametrize("name", ["task_switching", "communication"])
def test_the_running_score_is_the_fitness_of_the_episode_so_far(name, fitness_params):
    """RunningScore tick by tick against the fitness function on the truncated episode, on random walks of
    robots, lights and cubes around the nest (so every Eq. 4.3-4.7 term is non-zero), four slots; with the
    thesis's constants and with ``algorithm.fitness_params`` changing every term."""
    params = parse_fitness_params(fitness_params)
    rng = np.random.default_rng(1)
    B, T, N, M, S = 3, 400, 3, 3, 4
    ground = np.tile(np.array([[0.0, 3.5, 1.5], [3.5, 0.0, 1.5], [-3.5, 0.0, 1.5]]), (B, 1, 1))
    colors = ["red", "yellow"]
    lights = np.cumsum(rng.normal(0, 0.02, (B, T, 2, 2)), axis=1) + np.array([[0.0, 0.0], [0.0, 0.6]])
    robots = lights[:, :, :1] + np.cumsum(rng.normal(0, 0.05, (B, T, N, 2)), axis=1) * 0.3
    cubes = np.cumsum(rng.normal(0, 0.03, (B, T, M, 2)), axis=1) + np.array([0.0, 2.0])
    cube0 = cubes[:, 0] - 0.01
    slot_of_tick = (np.arange(T) * S) // T
    order = np.array([[0, 1, 0, 1], [1, 0, 1, 0], [1, 1, 0, 0]])
    task = order[:, slot_of_tick]
    rs = RunningScore(name, B, S, colors, params)
    rs.reset(cube0, ground)
    fit = make_fitness(name, params=params)
    checked = 0
    for t in range(T):
        got = rs.update(int(slot_of_tick[t]), task[:, t], robots[:, t], lights[:, t], cubes[:, t])
        if t % 7 and t not in (99, 100, 101, 199, 200):
            continue
        for b in range(B):
            cut = np.flatnonzero(np.diff(slot_of_tick[:t + 1])) + 1
            starts, ends = np.r_[0, cut], np.r_[cut, t + 1]
            slots = [(int(task[b, s0]), int(s0), int(e)) for s0, e in zip(starts, ends, strict=True)]
            ep = EpisodeArrays(robot_xy=robots[b, :t + 1], light_xy=lights[b, :t + 1], light_colors=colors,
                               cube_xy=cubes[b, :t + 1], ground_xy=ground[b, :, :2],
                               ground_radius=ground[b, :, 2], ground_colors=["grey"] * 3,
                               slots=slots,
                               cube_xy_start=cube0[b])
            want = fit(ep)
            np.testing.assert_allclose(rs.per_task[b], want.per_task, rtol=0, atol=1e-12)
            assert got[b] == pytest.approx(want.total, abs=1e-12)
            checked += want.total > 0
    assert checked > 20 and (rs.per_task > 0).sum() >= 5  # non-trivial: the terms are exercised
