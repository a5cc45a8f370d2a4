"""Numbers behind the figures, on traces with known answers."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from swarm2d.analysis import pca as pc
from swarm2d.analysis import summary as sm
from swarm2d.analysis import tables as tb
from swarm2d.fitness import geometric_mean

from .conftest import at_distances, make_trace

SPEC1 = tb.EXPERIMENTS["task_switching"]
SPEC2 = tb.EXPERIMENTS["communication"]


def _sel(table, **kw):
    m = np.ones(len(table["tick"]), bool)
    for k, v in kw.items():
        m &= table[k] == v
    return m


def test_distance_quartiles_over_trials_exact():
    # 5 trials, one robot each, at distance 1..5 from the red light at every tick: Q1 2, median 3, Q3 4
    T = 50
    traces = [make_trace(at_distances(np.full((T, 1), float(d))), slots=[[0, 0, 25], [1, 25, 50]])
              for d in (3, 1, 5, 2, 4)]
    tab = tb.light_distance_table(traces, SPEC1, "red")
    assert set(tab["group"]) == {"all"} and set(tab["order"]) == {"A1->B1"}
    np.testing.assert_array_equal(tab["tick"], np.arange(T))
    np.testing.assert_allclose(tab["q1"], 2.0)
    np.testing.assert_allclose(tab["median"], 3.0)
    np.testing.assert_allclose(tab["q3"], 4.0)
    np.testing.assert_array_equal(tab["n"], 5)
    np.testing.assert_array_equal(tab["task"], np.r_[np.zeros(25), np.ones(25)])


def test_distance_quartiles_pool_trials_and_robots_per_tick():
    # 2 trials x 2 robots: distances {t, t+1} and {t+2, t+3} -> pooled {t, t+1, t+2, t+3}
    T = 10
    t = np.arange(T, dtype=float)
    tr_a = make_trace(at_distances(np.stack([t, t + 1], 1)))
    tr_b = make_trace(at_distances(np.stack([t + 2, t + 3], 1)))
    tab = tb.light_distance_table([tr_a, tr_b], SPEC1, "red")
    # linear quantiles of {0, 1, 2, 3}: 0.75, 1.5, 2.25
    np.testing.assert_allclose(tab["q1"], t + 0.75)
    np.testing.assert_allclose(tab["median"], t + 1.5)
    np.testing.assert_allclose(tab["q3"], t + 2.25)
    np.testing.assert_array_equal(tab["n"], 4)


def test_informed_and_uninformed_are_banded_apart():
    T = 20
    traces = []
    for i in range(4):
        d = np.stack([np.full(T, 0.1 * (i + 1)), np.full(T, 10.0 + i), np.full(T, 20.0 + i)], 1)
        traces.append(make_trace(at_distances(d), informed=[True, False, False]))
    tab = tb.light_distance_table(traces, SPEC2, "red")
    inf, uninf = _sel(tab, group="informed"), _sel(tab, group="uninformed")
    assert inf.sum() == T and uninf.sum() == T
    q = np.quantile([0.1, 0.2, 0.3, 0.4], [0.25, 0.5, 0.75])
    np.testing.assert_allclose(tab["q1"][inf], q[0])
    np.testing.assert_allclose(tab["median"][inf], q[1])
    np.testing.assert_allclose(tab["q3"][inf], q[2])
    u = np.quantile(np.r_[10.0 + np.arange(4), 20.0 + np.arange(4)], [0.25, 0.5, 0.75])
    np.testing.assert_allclose(tab["median"][uninf], u[1])
    np.testing.assert_allclose(tab["q1"][uninf], u[0])
    np.testing.assert_array_equal(tab["n"][uninf], 8)
    groups = tb.robot_groups(traces)
    assert [g for g, _ in groups] == ["informed", "uninformed"]


def test_distance_to_the_light_of_the_task_in_force():
    # red at the origin, yellow at (3, 0); a robot parked at (1, 0): 1 from red in A2, 2 from yellow in B2
    T = 10
    tr = make_trace(np.tile([[1.0, 0.0]], (T, 1, 1)), slots=[[0, 0, 4], [1, 4, 10]])
    d = tb.task_light_distances(tr, SPEC2.task_lights)
    np.testing.assert_allclose(d[:4, 0], 1.0)
    np.testing.assert_allclose(d[4:, 0], 2.0)
    tab = tb.light_distance_table([tr], SPEC2, "task")
    np.testing.assert_allclose(tab["median"], d[:, 0])
    # experiment 1's task B1 pursues no light: NaN there
    d1 = tb.task_light_distances(tr, SPEC1.task_lights)
    assert np.isnan(d1[4:]).all() and np.allclose(d1[:4], 1.0)


def test_task_order_grouping_and_switches():
    T = 40
    xy = np.zeros((T, 1, 2))
    ab = [[0, 0, 20], [1, 20, 40]]
    ba = [[1, 0, 20], [0, 20, 40]]
    abab = [[0, 0, 10], [1, 10, 20], [0, 20, 30], [1, 30, 40]]
    traces = [make_trace(xy, slots=s) for s in (ba, ab, abab, ab, ba, ab)]
    groups = tb.group_by_order(traces)
    assert groups == {(0, 1): [1, 3, 5], (0, 1, 0, 1): [2], (1, 0): [0, 4]}
    np.testing.assert_array_equal(tb.switch_ticks(np.array(abab)), [10, 20, 30])
    assert {k: list(v) for k, v in tb.order_switches(traces, SPEC1).items()} == \
        {"A1->B1": [20], "A1->B1->A1->B1": [10, 20, 30], "B1->A1": [20]}
    tab = tb.light_distance_table(traces, SPEC1, "red")
    assert list(dict.fromkeys(tab["order"])) == ["A1->B1", "A1->B1->A1->B1", "B1->A1"]
    assert (tab["n"][_sel(tab, order="A1->B1")] == 3).all()
    np.testing.assert_array_equal(tab["task"][_sel(tab, order="A1->B1->A1->B1")],
                                  np.repeat([0, 1, 0, 1], 10))


def test_episodes_of_different_lengths_pad_with_nan():
    tr_a = make_trace(at_distances(np.full((6, 1), 1.0)))
    tr_b = make_trace(at_distances(np.full((4, 1), 3.0)))
    band = tb.time_band([tb.light_distances(t, "red") for t in (tr_a, tr_b)])
    np.testing.assert_array_equal(band.n, [2, 2, 2, 2, 1, 1])
    np.testing.assert_allclose(band.median, [2, 2, 2, 2, 1, 1])


@settings(max_examples=30, deadline=None)
@given(st.lists(st.integers(1, 5), min_size=1, max_size=5), st.integers(1, 8), st.integers(0, 2**31))
def test_time_band_equals_pooled_quantiles(widths, T, seed):
    rng = np.random.default_rng(seed)
    blocks = [rng.normal(size=(T, w)) for w in widths]
    band = tb.time_band(blocks)
    pooled = np.concatenate(blocks, axis=1)
    np.testing.assert_allclose(band.q1, np.quantile(pooled, 0.25, axis=1))
    np.testing.assert_allclose(band.median, np.median(pooled, axis=1))
    np.testing.assert_allclose(band.q3, np.quantile(pooled, 0.75, axis=1))


def _cube_trace(end_inside: int, M: int = 5, slots=((0, 0, 10), (1, 10, 20))) -> object:
    T = int(slots[-1][2])
    ground = np.array([[2.0, 0.0, 0.5], [-2.0, 0.0, 0.5]])
    cubes = np.zeros((T, M, 2))
    cubes[:, :, 0] = -0.5  # start 2.5 from the nest
    for c in range(end_inside):
        cubes[T - 3:, c] = [2.0 + 0.1 * c - 0.2, 0.1]  # inside the nest (< 0.5 from (2, 0))
    cubes[T - 3:, end_inside:] = [2.6, 0.0]  # 0.6 away: outside
    return make_trace(np.zeros((T, 1, 2)), slots=slots, cube_xy=cubes, ground=ground, nest=0)


def test_cubes_collected_counts_and_histogram():
    traces = [_cube_trace(k) for k in (3, 5, 3, 0, 2, 3)]
    tab = tb.cubes_collected_table(traces, SPEC1)
    np.testing.assert_array_equal(tab["collected"], [3, 5, 3, 0, 2, 3])
    np.testing.assert_array_equal(tab["t_end"], 19)
    np.testing.assert_array_equal(tab["slot"], 1)
    np.testing.assert_array_equal(tab["n_cubes"], 5)
    hist = tb.collected_histogram(tab)
    np.testing.assert_array_equal(hist["collected"], np.arange(6))
    np.testing.assert_array_equal(hist["trials"], [1, 0, 1, 3, 0, 1])
    np.testing.assert_allclose(hist["percent"], 100 * np.array([1, 0, 1, 3, 0, 1]) / 6)
    rows = sm.collected_summary(tab)
    assert len(rows) == 1 and rows[0].n == 6 and rows[0].median == 3.0


def test_cubes_collected_at_the_end_of_every_cube_slot():
    # A-B-A-B: 1 cube inside at the end of the first B slot (tick 19), 4 at the end of the second (39)
    slots = ((0, 0, 10), (1, 10, 20), (0, 20, 30), (1, 30, 40))
    tr = _cube_trace(4, M=4, slots=slots)
    tr.cube_pose[17:20, :, :2] = [2.6, 0.0]
    tr.cube_pose[17:20, 0, :2] = [2.0, 0.0]
    tab = tb.cubes_collected_table([tr], SPEC1)
    np.testing.assert_array_equal(tab["slot"], [1, 3])
    np.testing.assert_array_equal(tab["cube_slot"], [0, 1])
    np.testing.assert_array_equal(tab["t_end"], [19, 39])
    np.testing.assert_array_equal(tab["collected"], [1, 4])


def test_cube_distance_bands_and_nest_radius():
    traces = [_cube_trace(k, M=2) for k in (0, 1, 2)]
    tab = tb.cube_distance_table(traces, SPEC1)
    assert set(tab["group"]) == {"cube 0", "cube 1"}
    np.testing.assert_allclose(tab["nest_radius"], 0.5)
    c0 = _sel(tab, group="cube 0")
    np.testing.assert_allclose(tab["median"][c0][:17], 2.5)
    # at the end: cube 0 at 0.2 (inside in trials k >= 1) or 0.6 (k = 0): median 0.2 + (0.1 * 0 - 0.2) ...
    end = np.array([np.linalg.norm(t.cube_pose[-1, 0, :2] - [2.0, 0.0]) for t in traces])
    np.testing.assert_allclose(tab["median"][c0][-1], np.median(end))
    np.testing.assert_allclose(tab["q1"][c0][-1], np.quantile(end, 0.25))


def test_messages_by_group():
    T, N = 30, 3
    slots = [[0, 0, 15], [1, 15, 30]]
    task = np.r_[np.zeros(15), np.ones(15)]
    traces = []
    for i in range(5):
        msg = np.zeros((T, N, 1))
        msg[:, 0, 0] = task * (0.9 + 0.01 * i)  # informed: the task
        msg[:, 1:, 0] = 0.05
        traces.append(make_trace(np.zeros((T, N, 2)), slots=slots, informed=[True, False, False],
                                 messages=msg))
    tab = tb.message_table(traces, SPEC2)
    inf = _sel(tab, group="informed")
    np.testing.assert_allclose(tab["median"][inf][:15], 0.0)
    np.testing.assert_allclose(tab["median"][inf][15:], 0.92)
    np.testing.assert_allclose(tab["q3"][inf][15:], 0.93)
    np.testing.assert_allclose(tab["median"][_sel(tab, group="uninformed")], 0.05)
    rows = {r.quantity: r for r in sm.message_summary(traces, SPEC2)}
    assert rows["mean message during B2, informed"].median == pytest.approx(0.92)
    assert rows["mean message during A2, uninformed"].median == pytest.approx(0.05)


def test_fitness_table_geometric_mean():
    traces = [make_trace(np.zeros((5, 1, 2)), per_task=p, fitness=-1.0) for p in ((0.25, 1.0), (0.0, 0.5))]
    tab = tb.fitness_table(traces, SPEC1)
    assert list(tab) == ["trial", "order", "A1", "B1", "geometric_mean", "fitness"]
    np.testing.assert_allclose(tab["geometric_mean"], [0.5, 0.0])
    assert tab["geometric_mean"][0] == geometric_mean([0.25, 1.0])
    np.testing.assert_array_equal(tab["fitness"], [-1.0, -1.0])


def test_fitness_summary_splits_the_trials_by_task_order():
    # three A2 -> B2 trials scoring (0.04, 0.09) and two B2 -> A2 trials scoring (0.36, 0.25): the pooled
    # median hides the two modes, the per-order rows give each
    ab = [[0, 0, 10], [1, 10, 20]]
    ba = [[1, 0, 10], [0, 10, 20]]
    traces = ([make_trace(np.zeros((20, 1, 2)), slots=ab, per_task=(0.04, 0.09)) for _ in range(3)]
              + [make_trace(np.zeros((20, 1, 2)), slots=ba, per_task=(0.36, 0.25)) for _ in range(2)])
    rows = {r.quantity: r for r in sm.fitness_summary(tb.fitness_table(traces, SPEC2), SPEC2)}
    assert rows["geometric_mean"].n == 5 and rows["geometric_mean"].median == pytest.approx(0.06)
    ab_row = rows["geometric_mean, order A2->B2"]
    assert (ab_row.n, ab_row.median) == (3, pytest.approx(0.06))
    assert rows["geometric_mean, order B2->A2"].median == pytest.approx(0.3)
    assert rows["fitness A2, order B2->A2"].median == pytest.approx(0.36)
    one = sm.fitness_summary(tb.fitness_table(traces[:3], SPEC2), SPEC2)
    assert [r.quantity for r in one] == ["fitness A2", "fitness B2", "geometric_mean"]  # one order: no split


def test_fitness_history_table_accepts_numbers_and_strings():
    hist = [{"generation": 0, "best": 0.1, "mean": 0.05, "median": 0.04, "best_ever": -math.inf},
            {"generation": "1", "best": "0.3", "mean": "0.2", "median": "0.1", "best_ever": "0.3", "x": 2}]
    tab = tb.fitness_history_table(hist)
    assert list(tab)[:5] == list(tb.HISTORY_COLUMNS)
    np.testing.assert_array_equal(tab["generation"], [0, 1])
    np.testing.assert_array_equal(tab["best_ever"], [-math.inf, 0.3])


def test_pca_recovers_a_rank_3_subspace():
    rng = np.random.default_rng(7)
    H, n = 13, 6000
    basis, _ = np.linalg.qr(rng.normal(size=(H, 3)))  # orthonormal (H, 3)
    latent = rng.normal(size=(n, 3)) * [3.0, 2.0, 1.0]
    x = 0.5 + latent @ basis.T + 1e-6 * rng.normal(size=(n, H))
    p = pc.pca(x)
    assert p.explained_ratio[:3].sum() > 1 - 1e-9
    np.testing.assert_allclose(p.explained_ratio.sum(), 1.0)
    proj_true = basis @ basis.T
    proj = p.components[:3].T @ p.components[:3]
    np.testing.assert_allclose(proj, proj_true, atol=1e-6)
    # the QR route gives the plain SVD's singular values and axes
    xc = x - x.mean(0)
    _, s, vt = np.linalg.svd(xc, full_matrices=False)
    np.testing.assert_allclose(p.explained_variance, s**2 / (n - 1), rtol=1e-8, atol=1e-18)
    np.testing.assert_allclose(np.abs(np.sum(vt[:3] * p.components[:3], axis=1)), 1.0, atol=1e-9)
    np.testing.assert_allclose(p.components @ p.components.T, np.eye(H), atol=1e-9)
    # variance ratios of the latent scales 9 : 4 : 1
    np.testing.assert_allclose(p.explained_ratio[:3], np.array([9, 4, 1]) / 14, atol=0.03)


def test_pca_over_traces_pools_trials_robots_ticks():
    rng = np.random.default_rng(3)
    H, T, N = 13, 200, 4
    basis, _ = np.linalg.qr(rng.normal(size=(H, 3)))
    traces = []
    for _ in range(3):
        act = rng.normal(size=(T, N, 3)) @ basis.T + 1e-7 * rng.normal(size=(T, N, H))
        traces.append(make_trace(np.zeros((T, N, 2)), activity=act, informed=[True, False, False, False]))
    p = pc.activity_pca(traces)
    assert p.n_samples == 3 * T * N
    for tr in traces:
        assert pc.captured_variance(tr, p) == pytest.approx(1.0, abs=1e-9)
    tab = pc.pca_trajectory_table(traces, p, 1, SPEC2)
    assert list(dict.fromkeys(tab["group"])) == ["informed", "uninformed"]
    z = p.project(traces[1].activity[:, 0])
    np.testing.assert_allclose(np.stack([tab["pc1"], tab["pc2"], tab["pc3"]], 1)[:T], z)
    var = pc.pca_variance_table(p)
    np.testing.assert_allclose(var["cumulative_ratio"][2], 1.0, atol=1e-9)


def test_detect_experiment_and_spec():
    xy = np.zeros((5, 1, 2))
    comm = make_trace(xy)
    cubes = _cube_trace(1)
    assert tb.detect_experiment([comm]) == "communication"
    assert tb.detect_experiment([cubes]) == "task_switching"
    assert tb.resolve_spec("auto", [comm], ["red", "yellow"]).task_names == ("red", "yellow")
    assert tb.resolve_spec("light_switching", [comm]).name == "communication"
    with pytest.raises(ValueError, match="unknown experiment"):
        tb.resolve_spec("foraging", [comm])


def test_light_summary_steady_state():
    # the robot is 2.0 away during the first 100 ticks of the slot, 0.5 after: steady mean 0.5
    T = 300
    d = np.where(np.arange(T) < 100, 2.0, 0.5)[:, None]
    tr = make_trace(at_distances(d), slots=[[0, 0, 300]])
    (row,) = sm.light_summary([tr, tr], SPEC1, "red", "light_distance_red")
    assert (row.n, row.median) == (2, 0.5)


def test_csv_round_trip(tmp_path):
    tab = {"a": np.array([0.1, 1 / 3, -math.inf, math.nan]), "b": np.array(["x", "y", "z", "w"]),
           "c": np.arange(4)}
    rows = tb.read_csv(tb.write_csv(tmp_path / "t.csv", tab))
    assert [r["b"] for r in rows] == ["x", "y", "z", "w"]
    got = np.array([float(r["a"]) for r in rows])
    np.testing.assert_array_equal(got[:3], tab["a"][:3])
    assert math.isnan(got[3])
    assert [int(r["c"]) for r in rows] == [0, 1, 2, 3]


def test_snapshot_times_include_every_slot_start():
    T = 8000
    slots = [[0, 0, 2000], [1, 2000, 4000], [0, 4000, 6000], [1, 6000, 8000]]
    tr = make_trace(np.zeros((T, 1, 2)), slots=slots)
    times = tb.snapshot_times(tr, 8)
    assert {0, 2000, 4000, 6000, 7999} <= set(times) and len(times) >= 8
    assert times == sorted(set(times))
    assert tb.snapshot_times(make_trace(np.zeros((3, 1, 2))), 8) == [0, 1, 2]


def test_following_summary_tells_the_task_light_from_any_light():
    # experiment 2's lights: red at the origin, yellow at (3, 0); slot A2 (red) ticks 0-300, B2 (yellow)
    # 300-600. Robot 0 (informed) follows the task: at red, then at yellow. Robot 1 sits at red throughout
    # (any light). Steady state = each slot's ticks from 100 on: 200 + 200 ticks.
    T = 600
    xy = np.zeros((T, 2, 2))
    xy[300:, 0] = [3.0, 0.0]
    xy[:, 1] = [0.2, 0.0]
    tr = make_trace(xy, slots=[[0, 0, 300], [1, 300, 600]], informed=[True, False])
    rows = {r.quantity: r.median for r in sm.following_summary([tr], SPEC2)}
    own = "share of steady-state ticks within 0.5 of the light of the task in force"
    other = "share of steady-state ticks within 0.5 of the other task's light"
    assert rows[f"{own}, informed"] == 1.0 and rows[f"{other}, informed"] == 0.0
    assert rows[f"{own}, uninformed"] == 0.5 and rows[f"{other}, uninformed"] == 0.5


def test_transit_summary_counts_ticks_from_the_switch_to_the_new_light():
    # experiment 2: red at the origin, yellow at (3, 0). Slot A2 0-300, B2 300-900. The informed robot is
    # at yellow from tick 300 + 120 on; the two uninformed robots stay at red until 300 + 700 (never
    # within the slot: censored at its length 600). Their median is then at red: never reached.
    T = 900
    xy = np.zeros((T, 3, 2))
    xy[420:, 0] = [3.0, 0.0]
    tr = make_trace(xy, slots=[[0, 0, 300], [1, 300, 900]], informed=[True, False, False])
    rows = {r.quantity: r for r in sm.transit_summary([tr, tr], SPEC2)}
    t_inf = rows["ticks from a switch until the median robot is within 0.66 of the new task's light "
                 "(slot length if never), informed"]
    assert (t_inf.n, t_inf.median) == (2, 120.0)
    assert rows["share of switches reached within 500 ticks, informed"].median == 1.0
    t_un = rows["ticks from a switch until the median robot is within 0.66 of the new task's light "
                "(slot length if never), uninformed"]
    assert t_un.median == 600.0
    assert rows["share of switches reached within 500 ticks, uninformed"].median == 0.0
    # both uninformed robots at yellow from tick 300 + 450: reached after 450 ticks, later than 400
    xy[750:, 1] = [3.0, 0.0]
    xy[750:, 2] = [2.9, 0.0]
    tr2 = make_trace(xy, slots=[[0, 0, 300], [1, 300, 900]], informed=[True, False, False])
    rows = {r.quantity: r for r in sm.transit_summary([tr2], SPEC2, reach=0.5, within=400)}
    assert rows["ticks from a switch until the median robot is within 0.5 of the new task's light "
                "(slot length if never), uninformed"].median == 450.0
    assert rows["share of switches reached within 400 ticks, uninformed"].median == 0.0


def test_lesion_summary_compares_the_same_trials_intact_and_clamped():
    # intact: per-task (0.25, 1.0) -> geometric mean 0.5 in every trial; lesioned: (0.04, 0.25) -> 0.1.
    # The robots of the lesioned trials sit at the red light throughout (any light, not the task's).
    T = 600
    slots = [[0, 0, 300], [1, 300, 600]]
    xy = np.zeros((T, 2, 2))
    xy[300:, 0] = [3.0, 0.0]
    intact = [make_trace(xy, slots=slots, informed=[True, False], per_task=(0.25, 1.0)) for _ in range(6)]
    still = np.zeros((T, 2, 2))
    cut = [make_trace(still, slots=slots, informed=[True, False], per_task=(0.04, 0.25)) for _ in range(6)]
    rows, lesion = sm.lesion_summary(intact, cut, SPEC2)
    assert (lesion.intact, lesion.lesioned) == (pytest.approx(0.5), pytest.approx(0.1))
    assert lesion.kept == pytest.approx(0.2) and lesion.p < 0.01
    got = {r.quantity: r.median for r in rows}
    assert got["geometric_mean, IR receivers clamped at 0"] == pytest.approx(0.1)
    assert got["fitness A2, IR receivers clamped at 0"] == pytest.approx(0.04)
    own = "share of steady-state ticks within 0.5 of the light of the task in force"
    assert got[f"{own}, informed, IR receivers clamped at 0"] == 0.5  # at red in A2 only
    assert {r.figure for r in rows} == {"lesion"}
    same = sm.lesion_summary(intact, intact, SPEC2)[1]
    assert same.kept == 1.0 and same.p == 1.0
