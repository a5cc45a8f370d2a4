"""The episode runner: determinism, schedules, traces, genome compilation."""

import numpy as np
import pytest

from neuro import init_params
from swarm2d.config import load_experiment, param_space
from swarm2d.episode import EpisodeFitness, EpisodeRunner, genome_compiler
from swarm2d.seeding import SeedTree


@pytest.fixture(scope="module")
def comm():
    ex = load_experiment("quick_communication").with_schedule(steps=120)
    return ex, EpisodeRunner(ex, "pymunk2d"), init_params(ex.topology, np.random.default_rng(3))


def test_same_seed_same_episode_and_other_seed_differs(comm):
    ex, runner, params = comm
    a = runner.run(params=params, seed=(5, 1), record=True)
    b = runner.run(params=params, seed=(5, 1), record=True)
    c = runner.run(params=params, seed=(5, 2), record=True)
    np.testing.assert_array_equal(a.trace.robot_pose, b.trace.robot_pose)
    np.testing.assert_array_equal(a.trace.messages, b.trace.messages)
    assert a.scores.total == b.scores.total
    assert not np.array_equal(a.trace.robot_pose, c.trace.robot_pose)


def test_trace_agrees_with_scores_and_schedule(comm):
    ex, runner, params = comm
    res = runner.run(params=params, seed=(5, 1), record=True)
    tr = res.trace
    assert tr.fitness == res.scores.total
    np.testing.assert_array_equal(tr.per_task_fitness, res.scores.per_task)
    assert tr.slots[0, 1] == 0 and tr.slots[-1, 2] == 120 and set(tr.slots[:, 0]) == {0, 1}
    np.testing.assert_array_equal(tr.slots[1:, 1], tr.slots[:-1, 2])  # contiguous
    assert tr.informed.tolist() == [True, False, False, False]
    assert tr.activity.shape == (120, 4, 13) and tr.messages.shape == (120, 4, 1)
    assert np.all((tr.messages >= 0) & (tr.messages <= 1))
    assert tr.meta["backend"] == "pymunk2d" and tr.meta["dt_s"] == 0.02


def test_four_slots_alternate_the_tasks():
    ex = load_experiment("quick_communication").with_schedule(steps=200, slots=4)
    runner = EpisodeRunner(ex, "kinematic")
    res = runner.run(params=init_params(ex.topology, np.random.default_rng(0)), seed=1, record=True)
    tasks = res.trace.slots[:, 0].tolist()
    assert len(tasks) == 4 and tasks[0] != tasks[1] and tasks[:2] == tasks[2:]  # A-B-A-B
    assert [int(t1 - t0) for _, t0, t1 in res.trace.slots] == [50, 50, 50, 50]


def test_es_genomes_compile_through_the_query_system():
    ex = load_experiment("quick_communication").with_overrides(
        **{"algorithm.name": "CMAES", "algorithm.populations.p1.params": {"sigma": 0.2}})
    space, template = param_space(ex)
    compile_ = genome_compiler(ex)
    x = space.get(template)
    params = compile_(x)
    np.testing.assert_allclose(params.W, template.W, atol=1e-12)
    np.testing.assert_allclose(params.tau, template.tau, rtol=1e-12)
    moved = compile_(np.clip(x + 0.1, 0, 1))
    assert not np.allclose(moved.W[template.mask], template.W[template.mask])


def test_episode_fitness_returns_the_combined_score_per_trial(comm):
    ex, _runner, _params = comm
    fn = EpisodeFitness(ex, "pymunk2d")
    from neuro.neat import NEAT
    from swarm2d.config import population_config
    neat = NEAT.from_topology(ex.topology, population_config(ex), population_size=4)
    genomes = neat.ask(np.random.default_rng(0))
    seeds = SeedTree(0).trial_seeds(0, 2)
    f = fn(genomes[0], seeds)
    s = fn.scores(genomes[0], seeds)
    assert f.shape == (2,) and s.shape == (2, 3)
    np.testing.assert_array_equal(f, s[:, 2])


def test_worker_fitness_equals_an_in_process_runner(comm):
    """The evaluator's runner (built from the config's JSON) draws the same episodes as any other."""
    ex, runner, params = comm
    from neuro.neat import NEAT
    from swarm2d.config import population_config
    genome = NEAT.from_topology(ex.topology, population_config(ex), population_size=2).ask(
        np.random.default_rng(1))[0]
    seeds = SeedTree(3).trial_seeds(0, 3)
    direct = [runner.run(genome, s).scores.total for s in seeds]
    np.testing.assert_array_equal(EpisodeFitness(ex, "pymunk2d")(genome, seeds), direct)
    trace = EpisodeFitness(ex, "pymunk2d").record(genome, seeds[1])
    assert trace.fitness == direct[1] and trace.meta["config_name"] == ex.name


@pytest.mark.parametrize("backend", ["kinematic", "pymunk2d"])
def test_an_episode_does_not_depend_on_the_previous_one(backend):
    """Seed A after seed B on one runner equals seed A on a fresh runner (no contact memory)."""
    ex = load_experiment("quick_task_switching")
    params = init_params(ex.topology, np.random.default_rng(3))  # seed 2's episode ends at the walls
    runner = EpisodeRunner(ex, backend)
    first = runner.run(params=params, seed=1, record=True).trace
    runner.run(params=params, seed=2)  # ends somewhere else, possibly pressed against walls
    again = runner.run(params=params, seed=1, record=True).trace
    fresh = EpisodeRunner(ex, backend).run(params=params, seed=1, record=True).trace
    np.testing.assert_array_equal(again.robot_pose, fresh.robot_pose)
    np.testing.assert_array_equal(first.robot_pose, fresh.robot_pose)
    np.testing.assert_array_equal(again.cube_pose, fresh.cube_pose)


def test_consecutive_slots_of_one_task_stay_separate_slots():
    from swarm2d.episode import _slots
    task = np.array([1, 1, 0, 0, 0, 0, 1, 1])
    slot = np.array([0, 0, 1, 1, 2, 2, 3, 3])  # reshuffled order 1-0-0-1
    assert _slots(task, slot) == [(1, 0, 2), (0, 2, 4), (0, 4, 6), (1, 6, 8)]
    assert _slots(task) == [(1, 0, 2), (0, 2, 6), (1, 6, 8)]  # without slot indices: runs of tasks
