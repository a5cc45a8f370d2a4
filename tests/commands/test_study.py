"""``swarm2d study``: layout, CSV contents against the runs' own files and the episode definition,
resume/skip without redoing a run, --vary parsing, one-line errors (the statistics: tests/test_study.py)."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
import pytest

from swarm2d import study
from swarm2d.cli import main
from swarm2d.commands.common import EVAL_GENERATION
from swarm2d.commands.study import parse_vary, split_values
from swarm2d.episode import EpisodeFitness
from swarm2d.runfiles import load_genome, read_history_csv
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
                 "runs.csv", "curves.png", "curves.svg", "post_eval.png", "post_eval.svg"):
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

    # runs.csv: one row per run, from its history.csv and its post-evaluation rows
    runs = _rows(out / "runs.csv")
    assert [(r["variant"], int(r["seed"])) for r in runs] == [(v, s) for s in (0, 1) for v in labels]
    for r in runs:
        hist = read_history_csv(out / "runs" / r["variant"] / f"seed{r['seed']}" / "history.csv")
        best = [h["best"] for h in hist]
        assert int(r["generations"]) == len(hist) == 2
        assert float(r["best_ever"]) == max(best) and int(r["best_generation"]) == best.index(max(best))
        assert float(r["generation_time_s"]) == pytest.approx(sum(h["wall_time_s"] for h in hist), rel=1e-12)
        assert int(r["evaluations"]) == hist[-1]["evaluations"]
        mine = [float(p["combined"]) for p in post if p["variant"] == r["variant"] and p["seed"] == r["seed"]]
        assert float(r["median_combined"]) == pytest.approx(np.median(mine), abs=1e-15)
    assert "| decay=0.05 | 1 | 2 |" in (out / "summary.md").read_text()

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


def test_a_study_without_vary_is_the_config_on_several_seeds(tmp_path):
    out = tmp_path / "seeds"
    assert main(["study", "quick_communication", "--seeds", "2", "--post-trials", "2", "--generations", "1",
                 *TINY, "--out", str(out)]) == 0
    post = _rows(out / "post_eval.csv")
    assert {r["variant"] for r in post} == {"config"} and {r["seed"] for r in post} == {"0", "1"}
    # each run is the plain evolve run of its seed: the same history as `swarm2d evolve --seed S`
    solo = tmp_path / "solo"
    assert main(["evolve", "quick_communication", "--seed", "1", "--generations", "1", *TINY,
                 "--out", str(solo)]) == 0
    a = read_history_csv(out / "runs" / "config" / "seed1" / "history.csv")
    b = read_history_csv(solo / "history.csv")
    assert [r["best"] for r in a] == [r["best"] for r in b]


def test_evolve_and_study_with_a_clamp_save_it_in_the_run_config(tmp_path, capsys):
    """``--clamp`` (a control: evolve without messages) is one more stimuli_inhibition entry of the saved
    config, so resume, eval and analyze see it; a study's runs are the evolve runs with it."""
    import json
    mute = {"affected_robots": [0, 1, 2, 3], "stimuli": "IR_receiver", "replace_value": 0.0}
    solo = tmp_path / "solo"
    assert main(["evolve", "quick_communication", "--seed", "1", "--generations", "1", *TINY,
                 "--clamp", "IR_receiver=0", "--out", str(solo)]) == 0
    saved = json.loads((solo / "config.json").read_text())["experiment"]
    perts = saved["world"]["objects"]["robotA"]["perturbations"]["stimuli_inhibition"]
    assert perts[-1] == mute and perts[0]["stimuli"] == "task_sensor"
    assert main(["evolve", "quick_communication", "-r", "--clamp", "IR_receiver=0", "--out", str(solo)]) == 2
    assert "--clamp" in capsys.readouterr().err
    out = tmp_path / "study"
    assert main(["study", "quick_communication", "--seeds", "1", "--seed", "1", "--post-trials", "2",
                 "--generations", "1", *TINY, "--clamp", "IR_receiver=0", "--out", str(out)]) == 0
    run = out / "runs" / "config" / "seed1"
    assert json.loads((run / "config.json").read_text())["experiment"] == saved
    a = read_history_csv(run / "history.csv")
    b = read_history_csv(solo / "history.csv")
    assert [r["best"] for r in a] == [r["best"] for r in b]


def test_study_init_from_starts_every_run_from_one_source(tmp_path):
    """``--init-from``: each variant x seed run is ``evolve --init-from`` of the same source run."""
    import json
    src = tmp_path / "src"
    assert main(["evolve", "quick_communication", "--generations", "2", *TINY, "--out", str(src)]) == 0
    out = tmp_path / "shaped"
    assert main(["study", "quick_communication", "--seeds", "1", "--seed", "1", "--post-trials", "2",
                 "--generations", "1", *TINY, "--init-from", str(src), "--out", str(out)]) == 0
    run = out / "runs" / "config" / "seed1"
    assert json.loads((run / "config.json").read_text())["init_from"]["generation"] == 2
    assert json.loads((out / "study.json").read_text())["init_from"] == str(src)
    solo = tmp_path / "solo"
    assert main(["evolve", "quick_communication", "--seed", "1", "--generations", "1", *TINY,
                 "--init-from", str(src), "--out", str(solo)]) == 0
    a = read_history_csv(run / "history.csv")
    b = read_history_csv(solo / "history.csv")
    assert [r["best"] for r in a] == [r["best"] for r in b]


def test_post_set_scores_every_variant_of_the_fitness_on_one_scale(tmp_path, capsys):
    # two variants of the steady-state term, post-evaluated with the thesis's fitness (--post-set): the
    # post_eval.csv scores are the run's genome under the thesis constants, not under its own
    out = tmp_path / "fit"
    argv = ["study", "quick_communication", "--vary", "algorithm.fitness_params.light.steady=step,linear",
            "--seeds", "1", "--post-trials", "2", "--generations", "1", *TINY,
            # slots longer than the transit phase, and a wide cone
            "--set", "algorithm.evaluation_steps=300",
            "--set", "world.objects.task_scheduler.params.total_timesteps=300",
            "--set", "algorithm.fitness_params.light.steady_radius=5",
            "--out", str(out), "--post-set", "algorithm.fitness_params={}"]
    assert main(argv) == 0
    post = _rows(out / "post_eval.csv")
    experiment, genome, _ = load_genome(str(out / "runs" / "steady=linear" / "seed0"))
    assert experiment.algorithm.fitness_params.light.steady == "linear"
    seeds = SeedTree(0).trial_seeds(EVAL_GENERATION, 2)
    thesis_fitness = EpisodeFitness(experiment.with_assignments(["algorithm.fitness_params={}"]))
    thesis = thesis_fitness.scores(genome, seeds)
    own = EpisodeFitness(experiment).scores(genome, seeds)
    got = [[float(r[k]) for k in ("A2_red", "B2_yellow", "combined")] for r in post
           if r["variant"] == "steady=linear"]
    np.testing.assert_array_equal(got, thesis)
    assert not np.array_equal(thesis, own)  # the cone pays robots the step term does not
    capsys.readouterr()
    assert main([*argv[:-1], "algorithm.fitness_params.light.stedy=1"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["swarm2d: error: --post-set (variant steady=step): algorithm.fitness_params.light.stedy: "
                   "unknown key (did you mean 'steady'?)"]


def test_post_genome_centre_scores_an_es_runs_distribution_centre(tmp_path):
    """``--post-genome centre``: an ES run contributes the genome at its last distribution's mean (scores
    equal to that genome's on the study's trials); a NEAT run, which has none, its best-ever genome."""
    from swarm2d.commands.common import newest_strategy
    out = tmp_path / "centre"
    es = ["--set", 'algorithm.name="SNES"', "--set", 'algorithm.populations.p1.params={"sigma": 0.1}']
    argv = ["study", "quick_communication", "--seeds", "1", "--post-trials", "2", "--generations", "2",
            *TINY, *es, "--post-genome", "centre", "--out", str(out)]
    assert main(argv) == 0
    run = out / "runs" / "config" / "seed0"
    experiment, best, _ = load_genome(str(run))
    centre = newest_strategy(experiment, run)[1].center()
    seeds = SeedTree(0).trial_seeds(EVAL_GENERATION, 2)
    got = [float(r["combined"]) for r in _rows(out / "post_eval.csv")]
    np.testing.assert_array_equal(got, EpisodeFitness(experiment).scores(centre, seeds)[:, -1])
    assert not np.array_equal(centre, best)
    neat = tmp_path / "neat"
    assert main(["study", "quick_communication", "--seeds", "1", "--post-trials", "2", "--generations", "1",
                 *TINY, "--post-genome", "centre", "--out", str(neat)]) == 0
    experiment, best, _ = load_genome(str(neat / "runs" / "config" / "seed0"))
    got = [float(r["combined"]) for r in _rows(neat / "post_eval.csv")]
    np.testing.assert_array_equal(got, EpisodeFitness(experiment).scores(best, seeds)[:, -1])


def test_vary_values_and_variants():
    """--vary: values split at the commas outside brackets and quotes, parsed as JSON (else strings), the
    variants their cross product with labels from the keys' shortest distinct suffixes."""
    assert (split_values('[1,2], [3,4],"a,b",{"x":1,"y":2}')
            == ['[1,2]', '[3,4]', '"a,b"', '{"x":1,"y":2}'])
    vary = parse_vary(["topology.learning_rule.decay=0,0.01",
                       "algorithm.evaluation.seeds=common,independent"])
    assert vary == [("topology.learning_rule.decay", [0, 0.01]),
                    ("algorithm.evaluation.seeds", ["common", "independent"])]
    vs = study.make_variants(parse_vary(["a.x.mode=1,2", "b.y.mode=3"]))
    assert [v.label for v in vs] == ["x.mode=1,y.mode=3", "x.mode=2,y.mode=3"]
    (only,) = study.make_variants(parse_vary([]))  # no --vary: the config itself, a study of seeds
    assert (only.label, only.assignments) == ("config", ())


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


def test_a_run_is_finished_by_its_generations_or_by_a_spent_budget(tmp_path):
    import json
    from types import SimpleNamespace

    from swarm2d.commands.study import DONE_FILE, _finished
    run = SimpleNamespace(dir=tmp_path)
    assert not _finished(run, 10)
    (tmp_path / DONE_FILE).write_text(json.dumps({"generations": 4, "max_time_s": 60.0}))
    assert not _finished(run, 10)                 # no budget asked: 4 of 10 generations
    assert _finished(run, 10, max_time=60.0)      # the same budget, spent
    assert _finished(run, 10, max_time=30.0)      # a smaller one
    assert not _finished(run, 10, max_time=120.0)  # a larger one resumes it
    assert _finished(run, 4)


def test_a_linked_key_sets_several_paths_to_one_value():
    from swarm2d.config import load_experiment
    key = "algorithm.evaluation_steps+world.objects.task_scheduler.params.total_timesteps"
    vs = study.make_variants(parse_vary([f"{key}=400,600", "topology.learning_rule.decay=0"]))
    assert [v.label for v in vs] == ["evaluation_steps+total_timesteps=400,decay=0",
                                     "evaluation_steps+total_timesteps=600,decay=0"]
    assert vs[1].overrides == ["algorithm.evaluation_steps=600",
                               "world.objects.task_scheduler.params.total_timesteps=600",
                               "topology.learning_rule.decay=0"]
    ex = load_experiment("quick_communication", vs[1].overrides)  # the config requires them equal
    assert ex.algorithm.evaluation_steps == 600
    assert study.linked_keys("a.b") == ["a.b"]
    # paths that all end alike name the linked key once, unless two keys would then read the same
    lights = "+".join(f"world.objects.light_{c}.params.orbit.angular_step" for c in ("red", "yellow"))
    assert study.make_variants(parse_vary([f"{lights}=0.01,0.005"]))[1].label == "angular_step=0.005"
    assert study._short_keys(["a.x.s+b.x.s", "c.x.s"]) == ["x.s", "c.x.s"]
    assert study._short_keys(["a.b.s+c.b.s", "b.s"]) == ["a.b.s+c.b.s", "b.s"]
    assert study._short_keys(["a.s+b.s", "c.s+d.s"]) == ["a.s+b.s", "c.s+d.s"]


@pytest.mark.parametrize("items", [["a.b+a.b=1"], ["a.b+=1"], ["a.b+c.d=1", "c.d=2"]])
def test_bad_linked_keys_are_refused(items):
    with pytest.raises(Exception, match="--vary"):
        parse_vary(items)
