"""analyze(): every figure file exists and is a valid image; CSVs hold the plotted numbers."""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET

import numpy as np
import pytest
from PIL import Image

from swarm2d import plots
from swarm2d.analysis import report as rp
from swarm2d.analysis import tables as tb

from . import synth


def _check_png(path):
    with Image.open(path) as im:
        im.verify()
    with Image.open(path) as im:
        assert im.format == "PNG" and im.size[0] > 100 and im.size[1] > 100


def _check_svg(path):
    root = ET.parse(path).getroot()
    assert root.tag.endswith("svg")


def _check_outputs(summary, out, stems):
    for stem in stems:
        _check_png(out / f"{stem}.png")
        _check_svg(out / f"{stem}.svg")
        assert (out / f"{stem}.csv").stat().st_size > 0
    index = (out / "index.md").read_text()
    for stem in stems:
        assert f"]({stem}.png)" in index
    assert "| figure | quantity |" in index
    assert all(p.exists() for p in summary.files)
    rows = tb.read_csv(out / "summary.csv")
    assert len(rows) == len(summary.rows) > 0
    assert [r["quantity"] for r in rows] == [r.quantity for r in summary.rows]


@pytest.fixture(scope="module")
def exp2(tmp_path_factory):
    rng = np.random.default_rng(11)
    traces = [synth.communication_trace(rng, order=(0, 1) if i % 2 == 0 else (1, 0), T=400) for i in range(6)]
    hist = synth.history(12)
    out = tmp_path_factory.mktemp("exp2")
    return traces, hist, out, rp.analyze(traces, hist, out, experiment="auto", gif_stride=40, episode=0)


def test_experiment_2_outputs(exp2):
    traces, hist, out, summary = exp2
    assert summary.experiment == "communication" and summary.n_trials == 6
    stems = ["fitness_history", "fitness_boxplot", "light_distance_red", "light_distance_yellow",
             "light_distance_task", "messages", "pca", "snapshots"]
    _check_outputs(summary, out, stems)
    with Image.open(out / "episode.gif") as gif:
        assert gif.n_frames == math.ceil(400 / 40)
    assert (out / "episode.mp4").exists() == ("episode.mp4" in {p.name for p in summary.files})
    assert {"informed", "uninformed"} <= {r["group"] for r in tb.read_csv(out / "light_distance_red.csv")}
    checks = tb.read_csv(out / "thesis.csv")
    assert [r["claim"] for r in checks] == [c.claim for c in summary.checks] and len(checks) == 5
    assert "## Against the thesis" in (out / "index.md").read_text()


def test_history_csv_equals_the_history(exp2):
    _, hist, out, _ = exp2
    rows = tb.read_csv(out / "fitness_history.csv")
    assert len(rows) == len(hist)
    for rec, row in zip(hist, rows, strict=True):
        for k in tb.HISTORY_COLUMNS:
            assert float(row[k]) == rec[k]
        assert int(row["generation"]) == rec["generation"]


def test_band_csv_holds_the_table(exp2):
    traces, _, out, _ = exp2
    tab = tb.light_distance_table(traces, tb.EXPERIMENTS["communication"], "yellow")
    rows = tb.read_csv(out / "light_distance_yellow.csv")
    assert len(rows) == len(tab["tick"])
    np.testing.assert_array_equal([float(r["median"]) for r in rows], tab["median"])
    np.testing.assert_array_equal([float(r["q3"]) for r in rows], tab["q3"])
    assert [r["order"] for r in rows] == list(tab["order"])


def test_pca_variance_csv(exp2):
    _, _, out, summary = exp2
    rows = tb.read_csv(out / "pca_variance.csv")
    assert len(rows) == 13
    ratios = [float(r["explained_ratio"]) for r in rows]
    assert ratios == sorted(ratios, reverse=True) and sum(ratios) == pytest.approx(1.0)
    (pooled,) = [r for r in summary.rows if r.quantity.startswith("explained variance ratio")]
    assert pooled.median == pytest.approx(sum(ratios[:3]))


def test_experiment_1_four_slots(tmp_path):
    rng = np.random.default_rng(5)
    traces = [synth.task_switching_trace(rng, order=(0, 1, 0, 1), T=800, M=4, collect=k % 5)
              for k in range(5)]
    summary = rp.analyze(traces, None, tmp_path, gif_stride=100)
    assert summary.experiment == "task_switching"
    stems = ["fitness_boxplot", "light_distance_red", "cube_distance", "cubes_collected", "pca", "snapshots"]
    _check_outputs(summary, tmp_path, stems)
    assert not (tmp_path / "fitness_history.png").exists() and not (tmp_path / "messages.png").exists()
    col = tb.read_csv(tmp_path / "cubes_collected.csv")
    assert [int(r["slot"]) for r in col] == [1, 3] * 5
    first = [int(r["collected"]) for r in col if r["cube_slot"] == "0"]
    assert first == [0, 1, 2, 3, 4]  # synth: `collect` cubes reach the nest in the first cube slot
    assert all(int(r["collected"]) == 4 for r in col if r["cube_slot"] == "1")
    with Image.open(tmp_path / "episode.gif") as gif:
        assert gif.n_frames == 8
    print(summary)


def test_frames(tmp_path):
    tr = synth.task_switching_trace(np.random.default_rng(2), T=120, M=3)
    paths = plots.render_frames(tr, tmp_path / "frames", stride=25)
    assert [p.name for p in paths] == [f"frame_{t:06d}.png" for t in (0, 25, 50, 75, 100)]
    for p in paths:
        _check_png(p)
    grid = plots.snapshot_grid(tr, [0, 60, 119], tmp_path / "grid.png", task_names=("A1", "B1"))
    _check_png(grid[0])
    _check_svg(grid[1])
    fig, tab = plots.snapshot_figure(tr, [0, 60])
    assert len(tab["tick"]) == 2 * (2 + 3 + 2)  # robots + cubes + lights per frame
    np.testing.assert_array_equal(tab["x"][tab["kind"] == "robot"][:2], tr.robot_pose[0, :, 0])
    gif = plots.animate(tr, tmp_path / "a.gif", fps=5, stride=7)
    with Image.open(gif[0]) as im:
        assert im.n_frames == math.ceil(120 / 7)


def test_draw_frame_places_the_objects():
    tr = synth.communication_trace(np.random.default_rng(4), T=50)
    fig = plots.new_figure(3, 3)
    ax = fig.add_subplot()
    art = plots.draw_frame(ax, tr, 30, trail=10)
    np.testing.assert_allclose([b.center for b in art.bodies], tr.robot_pose[30, :, :2])
    np.testing.assert_allclose([d.center for d in art.lights], tr.light_xy[30])
    np.testing.assert_allclose(art.trails[0].get_xdata(), tr.robot_pose[20:31, 0, 0])
    assert "t = 30" in ax.get_title()


def test_traces_read_back_from_npz_analyse_the_same(tmp_path):
    from swarm2d.trace import Trace

    rng = np.random.default_rng(9)
    traces = [synth.task_switching_trace(rng, T=150, M=2) for _ in range(3)]
    loaded = [Trace.load(t.save(tmp_path / f"t{i}.npz")) for i, t in enumerate(traces)]
    spec = tb.EXPERIMENTS["task_switching"]
    for fn in (tb.cube_distance_table, tb.cubes_collected_table, tb.fitness_table):
        a, b = fn(traces, spec), fn(loaded, spec)
        assert list(a) == list(b)
        for k in a:
            np.testing.assert_array_equal(a[k], b[k])
    summary = rp.analyze(loaded, None, tmp_path / "out", gif_stride=50, snapshot_count=4)
    assert (tmp_path / "out" / "cube_distance.png").exists() and summary.n_trials == 3


def test_trace_save_is_the_atomic_writer(tmp_path, monkeypatch):
    """A trace is written like every run file: a failed fsync (a full disk) leaves the old trace whole and
    no temporary file."""
    import errno
    import os

    from swarm2d.trace import Trace

    tr = synth.communication_trace(np.random.default_rng(5), T=20)
    path = tr.save(tmp_path / "episode.npz")
    before = path.read_bytes()

    def full(fd):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(os, "fsync", full)
    with pytest.raises(OSError) as info:
        synth.communication_trace(np.random.default_rng(6), T=20).save(path)
    assert info.value.filename == str(path)
    assert path.read_bytes() == before and [p.name for p in tmp_path.iterdir()] == ["episode.npz"]
    np.testing.assert_array_equal(Trace.load(path).robot_pose, tr.robot_pose)
