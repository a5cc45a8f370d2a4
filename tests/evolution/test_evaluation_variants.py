"""Evaluation variants (docs/evolution.md section 5): common vs independent trial seeds, re-evaluation of
the elites; known answers from the seed tree, identical across executors and worker counts, resumable."""

import numpy as np
import pytest

from neuro.strategy import make_strategy
from swarm2d.config import parse_evaluation
from swarm2d.errors import ConfigError
from swarm2d.evaluation import Evaluator, make_executor
from swarm2d.evolution import _genome_seeds, reevaluate_elites, run, strip_wall_clock
from swarm2d.seeding import BRANCH_GENOME, BRANCH_TRIAL, SeedTree, rng_from_seed
from tests.evolution.problems import NOISE, TARGET, sphere_episode


def _noise(seed):
    return NOISE * rng_from_seed(seed, "sensor_noise").standard_normal()


def _base(x):
    return -float(np.sum((np.asarray(x) - TARGET[: len(x)]) ** 2))


def test_genome_seeds_common_and_independent():
    tree = SeedTree(5)
    shared = [(5, 3, BRANCH_TRIAL, 0), (5, 3, BRANCH_TRIAL, 1)]
    assert _genome_seeds(tree, 3, [0, 4], 0, 2, "common") == [shared, shared]
    assert _genome_seeds(tree, 3, [0, 4], 2, 4, "independent") == [
        [(5, 3, BRANCH_GENOME, 0, 2), (5, 3, BRANCH_GENOME, 0, 3)],
        [(5, 3, BRANCH_GENOME, 4, 2), (5, 3, BRANCH_GENOME, 4, 3)]]


@pytest.mark.parametrize("mode", ["common", "independent"])
def test_reevaluate_elites_known_answer(mode):
    """The 2 best of 4 (by their 3-trial mean) get 2 more trials (t = 3, 4 of their branch); their fitness
    is the mean of all 5; the others keep their 3-trial mean. A failed (NaN) genome is never an elite."""
    tree, g = SeedTree(9), 4
    genomes = np.array([[0.2, 0.3], [0.25, 0.3], [0.9, 0.9], [0.21, 0.27]])
    ev = Evaluator(sphere_episode)
    seeds = _genome_seeds(tree, g, range(4), 0, 3, mode)
    F = ev(genomes, genome_seeds=seeds)
    fitness = F.mean(axis=1)
    fitness[0] = np.nan                                  # genome 0 (the best) "failed"
    before = fitness.copy()
    n = reevaluate_elites(ev, genomes, F, fitness, np.mean, tree, g, 2, 2, mode)
    assert n == 4
    elites = [3, 1]                                      # by 3-trial mean, genome 0 excluded
    for i in range(4):
        if i in elites:
            branch = [(9, g, BRANCH_TRIAL, t) if mode == "common" else (9, g, BRANCH_GENOME, i, t)
                      for t in range(5)]
            expected = np.mean([_base(genomes[i]) + _noise(s) for s in branch])
            assert fitness[i] == pytest.approx(expected, abs=1e-15)
        else:
            np.testing.assert_array_equal(fitness[i], before[i])


def test_common_seeds_share_the_noise_independent_do_not():
    tree = SeedTree(1)
    genomes = np.full((3, 2), 0.5)
    ev = Evaluator(sphere_episode)
    F_c = ev(genomes, genome_seeds=_genome_seeds(tree, 0, range(3), 0, 4, "common"))
    F_i = ev(genomes, genome_seeds=_genome_seeds(tree, 0, range(3), 0, 4, "independent"))
    assert np.all(F_c == F_c[0])                         # equal genomes, equal trials: equal fitness
    assert np.unique(F_i).size == F_i.size
    assert F_i[2, 1] == _base([0.5, 0.5]) + _noise((1, 0, BRANCH_GENOME, 2, 1))


SETTINGS = dict(trials=2, seeds="independent", reevaluate=3, reevaluate_trials=2)


def _ga():
    return make_strategy("GA", dim=4, pop_size=12, n_elite=2)


def test_variants_identical_across_executors_and_worker_counts():
    ref = run(_ga(), sphere_episode, 5, seed_tree=SeedTree(3), **SETTINGS)
    with make_executor("process", 2) as ex:
        for bs in (1, 5):
            other = run(_ga(), sphere_episode, 5, seed_tree=SeedTree(3), executor=ex, batch_size=bs,
                        **SETTINGS)
            assert strip_wall_clock(other.history) == strip_wall_clock(ref.history)
            np.testing.assert_array_equal(other.best_genome, ref.best_genome)
    # episodes: 12 x 2 per generation + 3 elites x 2
    assert [r["evaluations"] for r in ref.history] == [30 * (g + 1) for g in range(5)]
    common = run(_ga(), sphere_episode, 5, seed_tree=SeedTree(3), trials=2)
    assert strip_wall_clock(common.history) != strip_wall_clock(ref.history)


def test_variants_resume_bit_for_bit_and_guard_the_hash(tmp_path):
    full = run(_ga(), sphere_episode, 6, seed_tree=SeedTree(4), **SETTINGS)
    run(_ga(), sphere_episode, 3, seed_tree=SeedTree(4), checkpoint_dir=tmp_path, **SETTINGS)
    resumed = run(_ga(), sphere_episode, 6, seed_tree=SeedTree(4), checkpoint_dir=tmp_path, resume=True,
                  **SETTINGS)
    assert resumed.resumed_from == 3
    assert strip_wall_clock(resumed.history) == strip_wall_clock(full.history)
    from swarm2d.checkpoint import CheckpointError
    with pytest.raises(CheckpointError):                 # another evaluation setting: another run
        run(_ga(), sphere_episode, 6, seed_tree=SeedTree(4), checkpoint_dir=tmp_path, resume=True, trials=2)


def test_parse_evaluation_errors():
    assert parse_evaluation(None, "algorithm.evaluation", 10).seeds == "common"
    with pytest.raises(ConfigError, match=r"algorithm\.evaluation\.seeds: expected one of \['common', "
                                          r"'independent'\], got 'indep' \(did you mean 'independent'\?\)"):
        parse_evaluation({"seeds": "indep"}, "algorithm.evaluation", 10)
    with pytest.raises(ConfigError, match=r"reevaluate_elites: expected at most the population size 10"):
        parse_evaluation({"reevaluate_elites": 11}, "algorithm.evaluation", 10)
    with pytest.raises(ConfigError, match=r"algorithm\.evaluation\.reevaluate: unknown key"):
        parse_evaluation({"reevaluate": 1}, "algorithm.evaluation", 10)
