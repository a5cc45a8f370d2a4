"""ES strategies: convergence on sphere/Rastrigin, exact state round trips, NaN handling, helpers."""

import json
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from neuro.es import CMAES, GA, SNES, XNES
from neuro.strategy import (
    STRATEGIES,
    Strategy,
    centered_ranks,
    decode_state,
    encode_state,
    get_strategy_class,
    make_strategy,
    nes_utilities,
    order_best_first,
    shaped_utilities,
    to_unit_box,
)

DIM = 10
OFFSET = np.linspace(-2.0, 2.0, DIM) * 0.7 + 0.1  # optimum at y = OFFSET, i.e. x = 0.5 + OFFSET / 10


def _y(X):
    return 10.0 * (X - 0.5) - OFFSET  # the box [0, 1] maps to [-5, 5] - OFFSET


def sphere(X):
    """``sum y^2``, minimum 0."""
    return np.sum(_y(X) ** 2, axis=-1)


def rastrigin(X):
    """``sum y^2 + 10 (1 - cos(2 pi y))`` (Rastrigin, A = 10), minimum 0, ~10^10 local minima in the box."""
    Y = _y(X)
    return np.sum(Y**2 + 10.0 * (1.0 - np.cos(2.0 * np.pi * Y)), axis=-1)


# (strategy, kwargs, sphere generations, rastrigin kwargs, rastrigin generations)
CASES = {
    "GA": ({"pop_size": 100}, 400, {"pop_size": 100}, 400),
    "CMAES": ({}, 300, {"pop_size": 100}, 400),
    "XNES": ({}, 600, {"pop_size": 100}, 600),
    "SNES": ({}, 600, {"pop_size": 100}, 600),
}


def _optimise(name, fn, gens, kw, seed=1):
    s = make_strategy(name, dim=DIM, **kw)
    rng = np.random.default_rng(seed)
    initial = None
    for _ in range(gens):
        X = s.ask(rng)
        assert X.shape == (s.population_size, DIM) and X.min() >= 0.0 and X.max() <= 1.0
        v = fn(X)
        if initial is None:
            initial = float(np.median(v))
        s.tell(-v)  # fitness is maximised
    return initial, -s.best()[1]


@pytest.mark.parametrize("name", sorted(CASES))
def test_sphere_reduced_by_orders_of_magnitude(name):
    kw, gens, _, _ = CASES[name]
    before, after = _optimise(name, sphere, gens, kw)
    print(f"{name} sphere-10D: median initial {before:.3g} -> best {after:.3g}")
    assert before > 40.0
    assert after < before * 1e-5


@pytest.mark.parametrize("name", sorted(CASES))
def test_rastrigin_reduced_by_orders_of_magnitude(name):
    _, _, kw, gens = CASES[name]
    before, after = _optimise(name, rastrigin, gens, kw)
    print(f"{name} rastrigin-10D: median initial {before:.3g} -> best {after:.3g}")
    assert before > 150.0
    assert after < before * 1e-2


def _f(X):
    return -np.sum((X - 0.3) ** 2, axis=-1)


@pytest.mark.parametrize("name", ["GA", "CMAES", "XNES", "SNES"])
def test_state_round_trip_is_bit_for_bit(name):
    a = make_strategy(name, dim=6, pop_size=12)
    assert isinstance(a, Strategy)
    rng = np.random.default_rng(5)
    for g in range(15):
        X = a.ask(rng)
        f = _f(X)
        if g == 3:
            f[::3] = np.nan  # failed episodes are part of the state too
        a.tell(f)
    text = json.dumps(a.state_dict(), allow_nan=False)  # strict JSON
    b = get_strategy_class(name).from_state(json.loads(text))
    r1, r2 = np.random.default_rng(9), np.random.default_rng(9)
    for _ in range(10):
        X1, X2 = a.ask(r1), b.ask(r2)
        np.testing.assert_array_equal(X1, X2)
        a.tell(_f(X1))
        b.tell(_f(X2))
    assert a.best()[1] == b.best()[1]
    np.testing.assert_array_equal(a.best()[0], b.best()[0])
    assert json.dumps(a.state_dict()) == json.dumps(b.state_dict())


@pytest.mark.parametrize("name", ["GA", "CMAES", "XNES", "SNES"])
def test_nan_is_never_best(name):
    s = make_strategy(name, dim=4, pop_size=8)
    rng = np.random.default_rng(0)
    X = s.ask(rng)
    with pytest.raises(RuntimeError, match="non-NaN"):
        s.best()
    s.tell(np.full(8, np.nan))
    with pytest.raises(RuntimeError):
        s.best()
    X = s.ask(rng)
    f = np.full(8, np.nan)
    f[5] = -123.0
    s.tell(f)
    g, fit = s.best()
    assert fit == -123.0
    np.testing.assert_array_equal(g, X[5])
    X = s.ask(rng)  # still samples valid genomes after all-NaN generations
    assert np.all(np.isfinite(X))


def test_ask_tell_order_enforced():
    s = SNES(dim=3)
    rng = np.random.default_rng(0)
    with pytest.raises(RuntimeError, match="without a preceding ask"):
        s.tell(np.zeros(s.population_size))
    s.ask(rng)
    with pytest.raises(RuntimeError, match="twice"):
        s.ask(rng)
    with pytest.raises(ValueError, match="fitness must have shape"):
        s.tell(np.zeros(s.population_size + 1))
    with pytest.raises(RuntimeError, match="between ask"):
        s.state_dict()


def test_registry_error_lists_names():
    with pytest.raises(KeyError, match="valid: CMAES, GA, NEAT, SNES, XNES"):
        make_strategy("CMA-ES", dim=3)
    assert {"GA", "CMAES", "XNES", "SNES", "NEAT"} <= set(STRATEGIES)
    assert get_strategy_class("XNES") is XNES


def test_cmaes_leaves_global_numpy_state_alone():
    before = np.random.get_state()[1].copy()  # noqa: NPY002 (checking the legacy global state)
    s = CMAES(dim=5)
    rng = np.random.default_rng(3)
    for _ in range(3):
        s.tell(_f(s.ask(rng)))
    np.testing.assert_array_equal(np.random.get_state()[1], before)  # noqa: NPY002


def test_ga_elites_survive_unchanged_and_selection_pressure():
    ga = GA(dim=5, pop_size=20, n_elite=3, tournament_size=3)
    rng = np.random.default_rng(4)
    X = ga.ask(rng)
    f = -np.arange(20.0)  # genome 0 best, 19 worst
    ga.tell(f)
    Y = ga.ask(rng)
    np.testing.assert_array_equal(Y[:3], X[:3])  # the three best, best first, bit-identical
    # Tournament of size k over P: P(winner has rank r) = ((P - r + 1)^k - (P - r)^k) / P^k (r = 1 best).
    P, k, n = 20, 3, 200_000
    ga.fitness = f
    wins = np.bincount(ga._tournament(np.random.default_rng(8), n), minlength=P) / n
    r = np.arange(1, P + 1)
    expected = ((P - r + 1.0) ** k - (P - r) ** k) / P**k
    np.testing.assert_allclose(wins, expected, atol=0.004)


def test_ga_blend_crossover_and_bounds():
    ga = GA(dim=4, pop_size=10, crossover="blend", bounds="mirror", sigma_mutation=0.5, p_mutation=1.0)
    rng = np.random.default_rng(1)
    for _ in range(5):
        X = ga.ask(rng)
        assert X.min() >= 0 and X.max() <= 1
        ga.tell(_f(X))


def test_nes_utilities_by_hand():
    # lam = 4: raw = max(0, ln 3 - ln k) = [ln 3, ln 1.5, 0, 0]; u = raw / sum - 1/4.
    raw = np.array([math.log(3), math.log(1.5), 0.0, 0.0])
    np.testing.assert_allclose(nes_utilities(4), raw / raw.sum() - 0.25, rtol=0, atol=1e-15)
    for lam in (2, 5, 10, 101):
        u = nes_utilities(lam)
        assert abs(u.sum()) < 1e-12 and np.all(np.diff(u) <= 0)
    f = np.array([1.0, np.nan, 3.0, 2.0])
    np.testing.assert_array_equal(order_best_first(f), [2, 3, 0, 1])  # NaN last
    np.testing.assert_array_equal(shaped_utilities(f), nes_utilities(4)[[2, 3, 0, 1]])  # by rank
    np.testing.assert_allclose(centered_ranks(f), [-1 / 6, -0.5, 0.5, 1 / 6])


def test_to_unit_box():
    x = np.array([-0.25, 0.0, 0.3, 1.0, 1.25, 2.5, -1.5])
    np.testing.assert_allclose(to_unit_box(x, "mirror"), [0.25, 0.0, 0.3, 1.0, 0.75, 0.5, 0.5])
    np.testing.assert_allclose(to_unit_box(x, "clip"), [0.0, 0.0, 0.3, 1.0, 1.0, 1.0, 0.0])
    with pytest.raises(ValueError):
        to_unit_box(x, "wrap")


@settings(max_examples=60, deadline=None)
@given(hnp.arrays(np.float64, hnp.array_shapes(max_dims=3, max_side=4),
                  elements=st.floats(allow_nan=True, allow_infinity=True, width=64)))
def test_codec_round_trip_exact(a):
    text = json.dumps(encode_state({"a": a, "t": (1, 2.5, float("nan"))}), allow_nan=False)
    back = decode_state(json.loads(text))
    assert back["a"].dtype == a.dtype and back["a"].shape == a.shape
    # Bit for bit, -0.0 included; NaN stays NaN (its sign and payload bits are not kept).
    nan = np.isnan(a)
    assert np.array_equal(np.isnan(back["a"]), nan)
    assert back["a"][~nan].tobytes() == a[~nan].tobytes()
    assert back["t"][:2] == [1, 2.5] and math.isnan(back["t"][2])


_SCALARS = st.one_of(st.integers(-2**70, 2**70), st.floats(allow_nan=True, allow_infinity=True, width=64),
                    st.booleans(), st.none(), st.text(max_size=3),
                    st.integers(-100, 100).map(np.int32), st.floats(-1e3, 1e3).map(np.float32),
                    st.booleans().map(np.bool_))


@settings(max_examples=80, deadline=None)
@given(st.lists(st.one_of(_SCALARS, st.lists(_SCALARS, max_size=3)), max_size=8))
def test_codec_lists_of_scalars_as_the_element_by_element_rule(items):
    """The list fast path (plain scalars pass through) equals encoding every element on its own, and a
    non-finite float or a numpy scalar is still converted."""
    text = json.dumps(encode_state(items), allow_nan=False)   # strict JSON: no NaN or Infinity got through
    assert text == json.dumps([encode_state(v) for v in items], allow_nan=False)
    back = decode_state(json.loads(text))
    assert len(back) == len(items)
    for b, v in zip(back, items, strict=True):
        if isinstance(v, list):
            continue
        if isinstance(v, (float, np.floating)) and math.isnan(v):
            assert math.isnan(b)
        else:
            assert b == v and type(b) in (int, float, bool, str, type(None))


def test_xnes_update_matches_the_paper_by_hand():
    s = XNES(dim=2, pop_size=4, sigma0=0.1, x0=[0.5, 0.5])
    S = np.array([[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0], [0.0, -1.0]])
    rng = np.random.default_rng(0)
    s.ask(rng)
    s._guard.pending = (S, np.zeros((4, 2)))
    s.tell([4.0, 3.0, 2.0, 1.0])  # ranks = order
    u = nes_utilities(4)
    g_delta = u @ S
    g_M = sum(u[k] * (np.outer(S[k], S[k]) - np.eye(2)) for k in range(4))
    g_sigma = np.trace(g_M) / 2
    g_B = g_M - g_sigma * np.eye(2)
    np.testing.assert_allclose(s.mu, 0.5 + 0.1 * g_delta, atol=1e-15)
    np.testing.assert_allclose(s.sigma, 0.1 * math.exp(s.eta_sigma / 2 * g_sigma), atol=1e-15)
    w, V = np.linalg.eigh(s.eta_B / 2 * g_B)
    np.testing.assert_allclose(s.B, V @ np.diag(np.exp(w)) @ V.T, atol=1e-14)
    assert abs(np.linalg.det(s.B) - 1.0) < 1e-12  # tr(G_B) = 0 keeps det B = 1


@pytest.mark.parametrize("name", ["CMAES", "XNES", "SNES"])
def test_es_centre_is_the_distribution_mean_and_beats_the_samples_on_the_sphere(name):
    """``center()``: the ES mean in the box (x0 before any tell); on the sphere after 60 generations it
    scores better than the median sample of the last population (the samples are its perturbations)."""
    s = make_strategy(name, dim=DIM, pop_size=20, sigma0=0.1, x0=np.full(DIM, 0.3))
    assert np.array_equal(s.center(), np.full(DIM, 0.3))
    rng = np.random.default_rng(4)
    for _ in range(60):
        X = s.ask(rng)
        s.tell(-sphere(X))
    c = s.center()
    mean = s.mean if name == "CMAES" else to_unit_box(s.mu, s.bounds)
    assert c.shape == (DIM,) and np.array_equal(c, mean)
    assert sphere(c) < np.median(sphere(s.ask(rng)))


def test_population_strategies_have_no_centre():
    assert GA(dim=DIM, pop_size=10).center() is None
    assert Strategy.center(None) is None  # the base class default (NEAT inherits it)
