"""The seed tree: determinism, independence of the streams, values pinned across processes."""

import json
import subprocess
import sys

import numpy as np
import pytest

from swarm2d.seeding import (
    COMPONENTS,
    SeedTree,
    child_seed,
    component_id,
    generator_from_state,
    generator_state,
    rng_from_seed,
)

# First draws pinned once; SeedSequence + PCG64 are specified bit for bit by numpy, so these never change.
EXPECTED_INIT_INTS = [4545201823477408433, 8132041485132481744, 892710336459308058]
EXPECTED_GENOME_NOISE = [0.7412803355053997, 0.25010130254616525]
EXPECTED_RUN_STRATEGY = [-0.731405604471581, 0.8866338411305333]


def test_pinned_first_draws():
    t = SeedTree(12345)
    assert t.trial_seeds(3, 2) == [(12345, 3, 1, 0), (12345, 3, 1, 1)]
    assert rng_from_seed(t.trial_seeds(3, 2)[1], "init").integers(0, 2**63, 3).tolist() == EXPECTED_INIT_INTS
    assert t.rng(3, 5, 1, "sensor_noise").random(2).tolist() == EXPECTED_GENOME_NOISE
    assert t.run_rng("strategy").standard_normal(2).tolist() == EXPECTED_RUN_STRATEGY
    assert t.generation(0).generate_state(2).tolist() == [959183449, 3196577012]


def test_same_values_in_a_fresh_process():
    code = (
        "import json; from swarm2d.seeding import SeedTree, rng_from_seed; t = SeedTree(12345);"
        "print(json.dumps([rng_from_seed(t.trial_seeds(3, 2)[1], 'init').integers(0, 2**63, 3).tolist(),"
        " t.rng(3, 5, 1, 'sensor_noise').random(2).tolist()]))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert json.loads(out) == [EXPECTED_INIT_INTS, EXPECTED_GENOME_NOISE]


def test_determinism_and_json_round_trip():
    a, b = SeedTree(99), SeedTree(99)
    seeds = a.trial_seeds(4, 5)
    assert seeds == b.trial_seeds(4, 5)
    # Seeds survive JSON (tuples become lists) and rebuild the same stream.
    back = json.loads(json.dumps(seeds))
    for s, s2 in zip(seeds, back, strict=True):
        np.testing.assert_array_equal(
            rng_from_seed(s, "medium").random(8), rng_from_seed(s2, "medium").random(8)
        )
    np.testing.assert_array_equal(a.rng(1, 2, 3, "decoder").random(5), b.rng(1, 2, 3, "decoder").random(5))


def test_trial_seeds_shared_and_prefix_stable():
    t = SeedTree(5)
    # More trials never changes the first ones; different generations differ.
    assert t.trial_seeds(2, 3) == t.trial_seeds(2, 6)[:3]
    assert t.trial_seeds(2, 3) != t.trial_seeds(3, 3)


def test_streams_are_distinct_and_uncorrelated():
    t = SeedTree(2024)
    streams = {}
    for g in range(2):
        for i in range(3):
            for tr in range(2):
                for c in ("init", "sensor_noise", "decoder", "medium"):
                    streams[("genome", g, i, tr, c)] = t.rng(g, i, tr, c).random(2000)
        for tr, s in enumerate(t.trial_seeds(g, 2)):
            for c in ("init", "sensor_noise"):
                streams[("trial", g, tr, c)] = rng_from_seed(s, c).random(2000)
        streams[("gen", g)] = t.generation_rng(g, "strategy").random(2000)
    streams[("run",)] = t.run_rng("strategy").random(2000)
    streams[("other-run",)] = SeedTree(2025).run_rng("strategy").random(2000)
    keys = list(streams)
    X = np.array([streams[k] for k in keys])
    firsts = {float(x[0]) for x in X}
    assert len(firsts) == len(keys)  # no two streams coincide
    corr = np.corrcoef(X)
    off = corr[~np.eye(len(keys), dtype=bool)]
    # 2000 samples: |r| of independent streams is ~N(0, 1/sqrt(2000)) = 0.022; 5 sigma bound.
    assert np.max(np.abs(off)) < 0.12


def test_component_names_and_errors():
    assert component_id("init") == 0 and component_id(7) == 7
    assert len(set(COMPONENTS.values())) == len(COMPONENTS)
    with pytest.raises(KeyError, match="valid: .*sensor_noise"):
        component_id("sensor_nois")
    with pytest.raises(ValueError):
        SeedTree(-1)
    assert child_seed((1, 2), "medium") == (1, 2, 3)


def test_generator_state_round_trip():
    rng = SeedTree(3).run_rng("strategy")
    rng.random(17)
    state = json.loads(json.dumps(generator_state(rng)))
    rng2 = generator_from_state(state)
    np.testing.assert_array_equal(rng.random(10), rng2.random(10))


@pytest.mark.parametrize("kind", ["random", "standard_normal"])
def test_draw_streams_equals_each_generator_drawing_itself(kind):
    """Generators in the same state (repeated trial seeds, and one already advanced) draw once and copy;
    every row and every final state is what the generator's own draw gives."""
    from swarm2d.seeding import draw_streams, generator_key
    seeds = [(3, 0), (3, 1), (3, 0), (3, 0), (3, 2), (3, 1)]
    gens = [rng_from_seed(s, "sensor_noise") for s in seeds]
    own = [rng_from_seed(s, "sensor_noise") for s in seeds]
    gens[3].random(5), own[3].random(5)                    # same seed as 0 and 2, another state
    for _ in range(2):
        rows = np.zeros((len(gens), 7, 3))
        draw_streams(gens, kind, rows)
        for b, g in enumerate(own):
            np.testing.assert_array_equal(rows[b], getattr(g, kind)((7, 3)))
            assert generator_key(gens[b]) == generator_key(g)
    assert np.array_equal(rows[0], rows[2]) and not np.array_equal(rows[0], rows[3])
    same = rng_from_seed((3, 0), "sensor_noise")
    assert generator_key(same) != generator_key(gens[0])   # the shared draws advanced every copy
