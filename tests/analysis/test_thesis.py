"""The thesis's chapter 5 claims as checks: rises of a fitness curve, checks on known rows."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from swarm2d.analysis import thesis as th
from swarm2d.analysis.summary import SummaryRow


def _two_rises(G=600):
    # 0 -> 0.3 over generations 5..15, flat, 0.3 -> 0.6 over 300..320, flat
    g = np.arange(G, dtype=float)
    return np.clip((g - 5) / 10, 0, 1) * 0.3 + np.clip((g - 300) / 20, 0, 1) * 0.3


def test_two_rises_are_found_where_the_curve_climbs():
    rises = th.fitness_rises(_two_rises())
    assert [(a, b) for a, b, _ in rises] == [(5, 15), (300, 320)]
    np.testing.assert_allclose([r[2] for r in rises], [0.3, 0.3])


def test_a_single_climb_is_one_rise_and_flat_curves_none():
    b = np.minimum(np.arange(100) / 50.0, 1.0)  # one steady climb over generations 0..50
    assert [(a, e) for a, e, _ in th.fitness_rises(b)] == [(0, 50)]
    assert th.fitness_rises(np.full(50, 0.4)) == []
    assert th.fitness_rises([0.1]) == []
    # generations where every genome failed (-inf, NaN) keep the previous best
    b = _two_rises(400)
    b[[50, 51, 310]] = [-np.inf, np.nan, -np.inf]
    assert [(a, e) for a, e, _ in th.fitness_rises(b)] == [(5, 15), (300, 320)]


def test_small_steps_below_the_gain_are_not_rises():
    # a 0.6 rise, then 0.02 steps every 50 generations: 0.02 < 0.15 * 0.68
    b = np.where(np.arange(400) >= 10, 0.6, 0.0) + 0.02 * (np.arange(400) // 50)
    assert [(a, e) for a, e, _ in th.fitness_rises(b)] == [(9, 10)]  # the jump from 9 to 10


@settings(max_examples=50, deadline=None)
@given(st.lists(st.floats(0, 1), min_size=2, max_size=300))
def test_rises_are_ordered_disjoint_and_gain_what_the_curve_gains(values):
    b = np.maximum.accumulate(np.asarray(values))
    rises = th.fitness_rises(values)
    ends = -1
    for a, e, gain in rises:
        assert ends < a < e <= len(values) - 1
        assert math.isclose(gain, b[e] - b[a]) and gain > 0
        ends = e


def _r(figure, quantity, median):
    return SummaryRow(figure, quantity, 50, median - 0.1, median, median + 0.1)


def test_experiment_1_checks_read_the_rows():
    rows = [_r("fitness_boxplot", "fitness A1", 0.4), _r("fitness_boxplot", "fitness B1", 0.667),
            _r("fitness_boxplot", "geometric_mean", 0.5),
            _r("light_distance_red", "mean distance to red light during A1, steady state", 0.8),
            _r("light_distance_red", "ticks from a switch until the median robot is within 0.66 of the new "
               "task's light (slot length if never)", 350.0)]
    c = th.thesis_checks("task_switching", rows)
    assert [k.ours for k in c] == [0.667, 0.8, 350.0, 0.5]
    assert [k.met for k in c] == [True, False, True, True]
    assert "no" in th.checks_markdown(c) and "| - |" in th.checks_markdown(c)


def test_experiment_2_checks_message_difference_following_and_second_rise():
    rows = [_r("messages", "mean message during A2, informed", 0.05),
            _r("messages", "mean message during B2, informed", 0.9),
            _r("messages", "mean message during A2, uninformed", 0.0),
            _r("light_distance_task", "share of switches reached within 500 ticks, uninformed", 0.5),
            _r("light_distance_task", "share of steady-state ticks within 0.5 of the light of the task in "
               "force, uninformed", 0.3),
            _r("light_distance_task", "share of steady-state ticks within 0.5 of the other task's light, "
               "uninformed", 0.35),
            _r("fitness_boxplot", "geometric_mean", 0.2)]
    c = th.thesis_checks("communication", rows, _two_rises())
    assert math.isclose(c[0].ours, 0.85) and c[0].met
    assert c[1].ours == 0.5 and c[1].met
    assert math.isclose(c[2].ours, -0.05) and c[2].met is False
    # the per-generation best smoothed by a trailing median of 6: the climb 300-320 shows as 302-323
    assert c[4].ours == 302 and c[4].met and "302-323" in c[4].source
    none = th.thesis_checks("communication", rows[:1])
    assert math.isnan(none[0].ours) and none[0].met is None and none[4].met is None
    assert th.thesis_checks("foraging", rows) == []


def test_smoothing_removes_a_lucky_generation_but_keeps_a_lasting_rise():
    best = np.full(200, 0.1)
    best[50] = 0.9          # one generation on easy seeds
    best[120:] = 0.4        # a lasting rise
    best[130] = np.nan      # every genome failed
    s = th.smoothed_best(best, k=5)
    assert s[50] == 0.1 and s[119] == 0.1 and s[121] == 0.1 and s[122] == 0.4 and s[130] == 0.4
    assert [(a, e) for a, e, _ in th.fitness_rises(th.smoothed_best(best))] == [(121, 122)]
    assert [(a, e) for a, e, _ in th.fitness_rises(best)] == [(49, 50)]  # the best-ever curve: the spike
    assert np.isnan(th.smoothed_best([np.nan, np.nan, 0.2])[:2]).all()


def test_the_lesion_checks_need_a_significant_loss_and_a_lost_task_preference():
    from swarm2d.analysis.summary import LESION_LABEL, Lesion
    near = "share of steady-state ticks within 0.5 of the"
    rows = [_r("fitness_boxplot", "geometric_mean", 0.3),
            _r("light_distance_task", f"{near} light of the task in force, uninformed", 0.5),
            _r("light_distance_task", f"{near} other task's light, uninformed", 0.1),
            _r("lesion", f"{near} light of the task in force, uninformed, {LESION_LABEL}", 0.3),
            _r("lesion", f"{near} other task's light, uninformed, {LESION_LABEL}", 0.25)]
    uses, carries = th.thesis_checks("communication", rows, None, Lesion(0.3, 0.1, 1 / 3, 1e-6))[-2:]
    assert uses.met is True and math.isclose(uses.ours, 1 / 3) and "p = 1e-06" in uses.source
    assert math.isclose(carries.ours, 0.4 - 0.05) and carries.met is True
    assert th.thesis_checks("communication", rows, None, Lesion(0.3, 0.29, 0.97, 0.2))[-2].met is False
    assert th.thesis_checks("communication", rows, None, Lesion(0.3, 0.4, 4 / 3, 1e-6))[-2].met is False
    # a swarm that needs its messages, but not for the task: both margins about 0
    flat = rows[:1] + [_r(r.figure, r.quantity, 0.3) for r in rows[1:]]
    uses, carries = th.thesis_checks("communication", flat, None, Lesion(0.3, 0.2, 2 / 3, 1e-4))[-2:]
    assert uses.met is True and carries.ours == 0.0 and carries.met is False
    assert len(th.thesis_checks("communication", rows)) == 5  # no lesion given: no rows
    assert th.thesis_checks("task_switching", rows, None, Lesion(0.3, 0.1, 1 / 3, 1e-6))[-1].claim.startswith(
        "combined")
