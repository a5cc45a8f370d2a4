"""``swarm2d study``: layout, CSV contents against the runs' own files and the episode definition,
resume/skip without redoing a run, the U test against a hand computation, one-line errors."""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np
import pytest

from swarm2d import study
from swarm2d.cli import EVAL_GENERATION, load_genome, main, read_history_csv
from swarm2d.episode import EpisodeFitness
from swarm2d.seeding import SeedTree

TINY = ["--set", "algorithm.population_size=6", "--set", "algorithm.evaluation_steps=150",
        "--set", "world.objects.task_scheduler.params.total_timesteps=150",
        "--set", "algorithm.num_evaluations=1"]
VARY = ["--vary", "topology.learning_rule.decay=0,0.05"]


def _argv(out: Path, generations: int) -> list[str]:
    return ["study", "quick_communication", *VARY, "--seeds", "2", "--post-trials", "3",
            "--generations", str(generations), *TINY, "--out", str(out)]


def _rows(path: Path) -> list[dict]:
    with open(path, newline="", encoding="utf-8") as fh:
        return list(csv.DictReader(fh))


def _mtimes(root: Path) -> dict[str, int]:
    return {str(p.relative_to(root)): p.stat().st_mtime_ns for p in sorted(root.rglob("*")) if p.is_file()}


def test_study_layout_contents_resume_and_skip(tmp_path, capsys):
    out = tmp_path / "st"
    assert main(_argv(out, 2)) == 0
    printed = capsys.readouterr().out
    labels = ["decay=0", "decay=0.05"]
    for label in labels:
        for seed in (0, 1):
            d = out / "runs" / label / f"seed{seed}"
            for name in ("config.json", "history.csv", "best_genome.json", "log.txt", "post_eval.json",
                         "study_done.json", "checkpoints/ckpt_g000002.json"):
                assert (d / name).is_file(), d / name
    for name in ("study.json", "generations.csv", "post_eval.csv", "summary.csv", "summary.md", "pvalues.csv",
                 "curves.png", "curves.svg", "post_eval.png", "post_eval.svg"):
        assert (out / name).is_file(), name
    assert printed.count("starting (2 generations)") == 4

    # generations.csv: one row per variant x seed x generation, equal to each run's history.csv
    rows = _rows(out / "generations.csv")
    assert len(rows) == 2 * 2 * 2
    for label in labels:
        for seed in (0, 1):
            mine = [r for r in rows if r["variant"] == label and int(r["seed"]) == seed]
            hist = read_history_csv(out / "runs" / label / f"seed{seed}" / "history.csv")
            assert [int(r["generation"]) for r in mine] == [0, 1]
            best = np.array([float(r["best"]) for r in mine])
            bsf = np.array([float(r["best_so_far"]) for r in mine])
            np.testing.assert_array_equal(best, [h["best"] for h in hist])
            np.testing.assert_array_equal([float(r["mean"]) for r in mine], [h["mean"] for h in hist])
            np.testing.assert_array_equal(bsf, np.maximum.accumulate(best))
            assert np.all(np.diff(bsf) >= 0)
            np.testing.assert_allclose([float(r["wall_time_s"]) for r in mine],
                                       np.cumsum([h["wall_time_s"] for h in hist]), rtol=1e-12)

    # post_eval.csv: the best genome on SeedTree(0).trial_seeds(EVAL_GENERATION, 3), as swarm2d eval
    post = _rows(out / "post_eval.csv")
    assert len(post) == 4 * 3
    experiment, genome, _ = load_genome(str(out / "runs" / "decay=0.05" / "seed1"))
    expected = EpisodeFitness(experiment).scores(genome, SeedTree(0).trial_seeds(EVAL_GENERATION, 3))
    got = [[float(r[k]) for k in ("A2_red", "B2_yellow", "combined")] for r in post
           if r["variant"] == "decay=0.05" and r["seed"] == "1"]
    np.testing.assert_array_equal(got, expected)
    summary = {(r["variant"], r["task"]): r for r in _rows(out / "summary.csv")}
    pooled = [float(r["A2_red"]) for r in post if r["variant"] == "decay=0"]
    assert float(summary[("decay=0", "A2_red")]["median"]) == pytest.approx(np.median(pooled), abs=1e-15)
    assert int(summary[("decay=0", "A2_red")]["trials"]) == 6
    assert len(_rows(out / "pvalues.csv")) == 3                      # 1 pair x (2 tasks + combined)

    # rerunning the same command redoes nothing: every run file keeps its mtime
    before = _mtimes(out / "runs")
    assert main(_argv(out, 2)) == 0
    printed = capsys.readouterr().out
    assert printed.count("skipped") == 4 and "gen " not in printed
    assert _mtimes(out / "runs") == before

    # more generations: each run resumes from its checkpoint and runs only generation 3
    assert main(_argv(out, 3)) == 0
    printed = capsys.readouterr().out
    assert printed.count("resuming (3 generations)") == 4
    assert printed.count("gen    3/3") == 4 and "gen    1/3" not in printed and "gen    2/3" not in printed
    after = _mtimes(out / "runs")
    for key, t in before.items():
        if key.endswith("ckpt_g000002.json"):
            assert after[key] == t
    assert len(_rows(out / "generations.csv")) == 2 * 2 * 3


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
    assert (study.split_values('[1,2], [3,4],"a,b",{"x":1,"y":2}')
            == ['[1,2]', '[3,4]', '"a,b"', '{"x":1,"y":2}'])
    vs = study.make_variants(study.parse_vary(["topology.learning_rule.decay=0,0.01",
                                               "algorithm.evaluation.seeds=common,independent"]))
    assert [v.label for v in vs] == ["decay=0,seeds=common", "decay=0,seeds=independent",
                                     "decay=0.01,seeds=common", "decay=0.01,seeds=independent"]
    assert vs[3].overrides == ["topology.learning_rule.decay=0.01",
                               'algorithm.evaluation.seeds="independent"']
    vs = study.make_variants(study.parse_vary(["a.x.mode=1,2", "b.y.mode=3"]))
    assert [v.label for v in vs] == ["x.mode=1,y.mode=3", "x.mode=2,y.mode=3"]
    q1, med, q3 = study.band_over_time([np.array([1.0, 2.0, 3.0]), np.array([2.0, 4.0])],
                                       [np.array([0.1, 0.2, 0.3]), np.array([1.0, 2.0])],
                                       np.array([0.0, 1.5, 2.0, 3.5, 5.0]))
    np.testing.assert_allclose(med, [np.nan, 0.1, 0.6, 0.65, 1.15])
    np.testing.assert_array_equal(study.best_so_far([0.1, np.nan, 0.05, 0.3]), [0.1, 0.1, 0.1, 0.3])


@pytest.mark.parametrize("vary,needle", [
    ("topology.learning_rule.decai=0,0.1",
     "--vary topology.learning_rule.decai=0: topology.learning_rule.decai: unknown key "
     "(did you mean 'decay'?)"),
    ("topology.learning_rule.decay=0,7",
     "--vary topology.learning_rule.decay=7: topology.learning_rule.decay: expected a number <= 1"),
    ("decay", "--vary 'decay': expected KEY=V1,V2,..."),
])
def test_bad_vary_is_one_error_line_naming_the_key(tmp_path, capsys, vary, needle):
    rc = main(["study", "quick_communication", "--vary", vary, "--out", str(tmp_path / "x")])
    err = capsys.readouterr().err
    assert rc == 2
    assert err.count("\n") == 1 and err.startswith("swarm2d: error: ") and needle in err, err
    assert not (tmp_path / "x").exists()                              # validated before any work
