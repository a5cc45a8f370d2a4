"""swarm2d.study: the U tests and the summary against hand computations, variants, best-so-far and bands."""

from __future__ import annotations

import math

import numpy as np
import pytest

from swarm2d import study


def test_mann_whitney_u_hand_computed():
    """x = 1..5, y = 3, 6..10: pooled ranks 1, 2, 3.5 (tie), 5, 6 for x: R_x = 17.5, U_x = 17.5 - 15 = 2.5;
    sigma^2 = 5 * 6 / 12 * (12 - (2^3 - 2) / (11 * 10)) = 29.8636...; z = (2.5 - 15 + 0.5) / sigma;
    p = erfc(|z| / sqrt 2) = 0.0281."""
    x = np.array([1, 2, 3, 4, 5.0])
    y = np.array([3, 6, 7, 8, 9, 10.0])
    var = 5 * 6 / 12 * (12 - 6 / 110)
    p_hand = math.erfc(12 / math.sqrt(var) / math.sqrt(2))
    assert p_hand == pytest.approx(0.02810, abs=5e-5)
    post = {"a": [np.column_stack([x[:3], x[:3]]), np.column_stack([x[3:], x[3:]])],
            "b": [np.column_stack([y, y])]}
    rows = study.pairwise_tests(post, ["task0", "combined"])
    assert len(rows) == 2
    r = rows[0]
    assert (r["task"], r["variant_a"], r["variant_b"]) == ("task0", "a", "b")
    assert r["U_trials"] == 2.5
    assert r["p_trials"] == pytest.approx(p_hand, rel=1e-12)
    # run medians: a -> [2, 4.5], b -> [7.5]: U = 0, no ties, sigma^2 = 2 * 1 / 12 * 4,
    # z = (0 - 1 + 0.5) / sigma
    assert r["U_runs"] == 0.0
    assert r["p_runs"] == pytest.approx(math.erfc(0.5 / math.sqrt(8 / 12) / math.sqrt(2)), rel=1e-12)
    s = {(q["variant"], q["task"]): q for q in study.summarize(post, ["task0", "combined"])}
    assert (s[("a", "task0")]["median"], s[("a", "task0")]["q1"], s[("a", "task0")]["q3"]) == (3.0, 2.0, 4.0)
    assert s[("a", "task0")]["run_median"] == 3.25 and s[("b", "combined")]["runs"] == 1


def test_variants_values_and_bands():
    vs = study.make_variants([("topology.learning_rule.decay", [0, 0.01]),
                              ("algorithm.evaluation.seeds", ["common", "independent"])])
    assert [v.label for v in vs] == ["decay=0,seeds=common", "decay=0,seeds=independent",
                                     "decay=0.01,seeds=common", "decay=0.01,seeds=independent"]
    assert vs[3].overrides == ["topology.learning_rule.decay=0.01",
                               'algorithm.evaluation.seeds="independent"']
    vs = study.make_variants([("a.x.mode", [1, 2]), ("b.y.mode", [3])])
    assert [v.label for v in vs] == ["x.mode=1,y.mode=3", "x.mode=2,y.mode=3"]
    assert study.make_variants([("k", ["a/b c"])])[0].dir_name == "k=a_b_c"
    q1, med, q3 = study.band_over_time([np.array([1.0, 2.0, 3.0]), np.array([2.0, 4.0])],
                                       [np.array([0.1, 0.2, 0.3]), np.array([1.0, 2.0])],
                                       np.array([0.0, 1.5, 2.0, 3.5, 5.0]))
    np.testing.assert_allclose(med, [np.nan, 0.1, 0.6, 0.65, 1.15])
    np.testing.assert_array_equal(study.best_so_far([0.1, np.nan, 0.05, 0.3]), [0.1, 0.1, 0.1, 0.3])


def test_run_summary_hand_computed():
    hist = [{"generation": 0, "best": 0.1, "wall_time_s": 2.0, "evaluations": 10},
            {"generation": 1, "best": 0.4, "wall_time_s": 3.0, "evaluations": 20},
            {"generation": 2, "best": np.nan, "wall_time_s": 1.5, "evaluations": 30},
            {"generation": 3, "best": 0.4, "wall_time_s": 2.5, "evaluations": 40}]
    scores = np.array([[0.1, 0.3, np.nan], [0.5, 0.2, 0.2], [0.3, np.nan, 0.4]])
    row = study.run_summary("k=1", 2, hist, scores, ["A", "B", "combined"])
    assert row == {"variant": "k=1", "seed": 2, "generations": 4, "generation_time_s": 9.0, "evaluations": 40,
                   "best_ever": 0.4, "best_generation": 1, "median_A": 0.3, "median_B": 0.25,
                   "median_combined": pytest.approx(0.3)}
    md = study.format_markdown([], [], ["A", "B", "combined"], 3, 1, [row])
    assert "| k=1 | 2 | 4 | 0.1 min | 0.400 (1) | 0.300 | 0.250 | 0.300 |" in md
    assert "medians of its best-ever genome." in md
    centre = study.format_markdown([], [], ["A", "B", "combined"], 3, 1, [row], post_genome="centre")
    assert "medians of its last distribution centre (an ES run; else its best-ever genome)." in centre
    empty = study.run_summary("k=1", 0, [dict(h, best=np.nan) for h in hist], scores, ["A", "B", "combined"])
    assert math.isnan(empty["best_ever"]) and empty["best_generation"] == -1


def test_curves_against_generation_are_solid_where_every_run_is_and_dotted_beyond():
    """Two runs of 3 and 5 generations (as --max-time ends them): the solid median and band stop at
    generation 3, where both runs are; the dotted line from 3 on is the longer run's own values."""
    short = {"gen": [0, 1, 2], "best_so_far": [0.1, 0.2, 0.4], "mean": [0.0, 0.1, 0.2],
             "wall": [1.0, 2.0, 3.0]}
    long = {"gen": [0, 1, 2, 3, 4], "best_so_far": [0.3, 0.4, 0.6, 0.7, 0.7],
            "mean": [0.1, 0.2, 0.3, 0.4, 0.5], "wall": [1.0, 2.0, 3.0, 4.0, 5.0]}
    fig = study.plot_curves({"v": [short, long]}, "t")
    ax = fig.axes[0]  # best so far against generation
    solid, dotted = ax.lines
    np.testing.assert_array_equal(solid.get_xdata(), [1, 2, 3])
    np.testing.assert_allclose(solid.get_ydata(), [0.2, 0.3, 0.5])  # medians of the two runs
    assert solid.get_linestyle() == "-" and dotted.get_linestyle() == ":"
    np.testing.assert_array_equal(dotted.get_xdata(), [3, 4, 5])
    np.testing.assert_allclose(dotted.get_ydata(), [0.5, 0.7, 0.7])  # from the common end, then the long run
    assert len(fig.axes[2].lines) == 2  # the population mean panel likewise
