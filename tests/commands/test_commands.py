"""The swarm2d command end to end on tiny runs: evolve, resume, eval, render, analyze, transfer, ablate."""

import csv
import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from swarm2d.cli import main
from swarm2d.evolution import WALL_CLOCK_KEYS
from swarm2d.runfiles import read_history_csv
from swarm2d.trace import Trace
from swarm2d.transfer import mann_whitney_u

REPO = Path(__file__).resolve().parents[2]
TINY = ["--set", "algorithm.population_size=6", "--set", "algorithm.evaluation_steps=60",
        "--set", "world.objects.task_scheduler.params.total_timesteps=60",
        "--set", "algorithm.num_evaluations=2"]


def _history(run: Path) -> list[dict]:
    rows = read_history_csv(run / "history.csv")
    return [{k: v for k, v in r.items() if k not in WALL_CLOCK_KEYS} for r in rows]


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    run = tmp_path_factory.mktemp("cli") / "run"
    assert main(["evolve", "quick_communication", *TINY, "--generations", "3", "--out", str(run)]) == 0
    return run


def test_evolve_writes_the_run_directory(tiny_run):
    for name in ("config.json", "history.csv", "best_genome.json", "log.txt"):
        assert (tiny_run / name).is_file(), name
    assert any((tiny_run / "checkpoints").iterdir())
    hist = read_history_csv(tiny_run / "history.csv")
    assert [int(r["generation"]) for r in hist] == [0, 1, 2]
    assert [int(r["evaluations"]) for r in hist] == [12, 24, 36]  # 6 genomes x 2 trials per generation
    genome = json.loads((tiny_run / "best_genome.json").read_text())
    assert genome["format"] == "swarm2d-genome" and genome["strategy"] == "NEAT"
    assert genome["fitness"] == pytest.approx(max(r["best"] for r in hist))
    saved = json.loads((tiny_run / "config.json").read_text())
    assert saved["experiment"]["algorithm"]["population_size"] == 6


def test_resume_continues_as_if_never_stopped(tmp_path, tiny_run):
    run = tmp_path / "resumed"
    assert main(["evolve", "quick_communication", *TINY, "--generations", "2", "--out", str(run)]) == 0
    assert main(["evolve", "quick_communication", "-r", "--generations", "3", "--out", str(run)]) == 0
    assert _history(run) == _history(tiny_run)
    header = (run / "history.csv").read_text().splitlines()[0]  # the columns keep their order on resume
    assert header == (tiny_run / "history.csv").read_text().splitlines()[0]
    assert header.startswith("generation,best,mean,median,best_ever")


def test_sigterm_stops_like_ctrl_c_and_the_run_resumes(tmp_path):
    """``kill PID`` (SIGTERM) on a running evolve with worker processes: exit 130, a checkpoint of the
    last completed generation, and ``-r`` continues exactly as an uninterrupted run."""
    run = tmp_path / "killed"
    cmd = [sys.executable, "-m", "swarm2d.cli", "evolve", "quick_communication", *TINY, "-n", "2",
           "--generations", "500", "--out", str(run)]
    proc = subprocess.Popen(cmd, cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and proc.poll() is None:
        if (run / "history.csv").is_file() and len(read_history_csv(run / "history.csv")) >= 2:
            break
        time.sleep(0.05)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err.decode()[-2000:]
    assert "interrupted: the newest checkpoint is" in err.decode()
    done = max(int(p.stem.split("_g")[1]) for p in (run / "checkpoints").glob("ckpt_g*.json"))
    assert 2 <= done < 500
    best = json.loads((run / "best_genome.json").read_text())  # written after every generation
    assert best["generation"] >= done - 1
    resume = ["evolve", "quick_communication", "-r", "--generations", str(done + 1), "--out", str(run)]
    assert main(resume) == 0
    ref = tmp_path / "straight"
    assert main(["evolve", "quick_communication", *TINY, "--generations", str(done + 1), "--out",
                 str(ref)]) == 0
    assert _history(run) == _history(ref)


def test_fresh_run_refuses_to_overwrite(tiny_run, capsys):
    assert main(["evolve", "quick_communication", *TINY, "--out", str(tiny_run)]) == 2
    assert "already holds a run" in capsys.readouterr().err


def test_eval_prints_statistics_and_writes_csv(tiny_run, tmp_path, capsys):
    out = tmp_path / "scores.csv"
    assert main(["eval", str(tiny_run), "--trials", "3", "--csv", str(out)]) == 0
    text = capsys.readouterr().out
    assert "A2_red" in text and "B2_yellow" in text and "combined" in text
    rows = list(csv.reader(out.open()))
    assert rows[0] == ["trial", "A2_red", "B2_yellow", "combined"] and len(rows) == 4
    again = tmp_path / "again.csv"
    assert main(["eval", str(tiny_run), "--trials", "3", "--csv", str(again), "-n", "2"]) == 0
    assert again.read_text() == out.read_text()  # same seeds, same scores, whatever the executor


def test_post_evaluation_commands_apply_set(tiny_run, tmp_path, capsys):
    """``--set`` changes the genome's saved config in eval and render (it used to be ignored)."""
    still = ["--set", "world.objects.robotA.actuators.joint_velocity_actuator.max_velocity=1e-12"]
    out, moved = tmp_path / "still.csv", tmp_path / "moved.csv"
    assert main(["eval", str(tiny_run), "--trials", "3", "--csv", str(moved)]) == 0
    assert main(["eval", str(tiny_run), "--trials", "3", "--csv", str(out), *still]) == 0
    assert out.read_text() != moved.read_text()
    # the same numbers as the fitness of the config changed by hand, on eval's trial seeds
    from swarm2d.commands.common import EVAL_GENERATION
    from swarm2d.episode import EpisodeFitness
    from swarm2d.runfiles import load_genome
    from swarm2d.seeding import SeedTree
    experiment, genome, _ = load_genome(str(tiny_run))
    fitness = EpisodeFitness(experiment.with_overrides(
        **{"world.objects.robotA.actuators.joint_velocity_actuator.max_velocity": 1e-12}))
    rows = np.array([[float(v) for v in row[1:]] for row in list(csv.reader(out.open()))[1:]])
    seeds = SeedTree(0).trial_seeds(EVAL_GENERATION, 3)
    expected = np.vstack([fitness.scores(genome, [s]) for s in seeds])
    np.testing.assert_allclose(rows, expected, rtol=1e-5)  # the CSV keeps 6 significant digits
    render = tmp_path / "render"
    short = ["--set", "algorithm.evaluation_steps=40", "--set",
             "world.objects.task_scheduler.params.total_timesteps=40"]
    assert main(["render", str(tiny_run), "--out", str(render), "--stride", "20", *still, *short]) == 0
    trace = Trace.load(render / "episode.npz")
    assert trace.robot_pose.shape == (40, 4, 3)
    assert np.abs(trace.robot_pose[:, :, :2] - trace.robot_pose[0, :, :2]).max() < 1e-9  # nobody moves


def test_thesis_style_flags_evaluate_the_run(tiny_run, capsys):
    assert main(["-f", "quick_communication", "-e", "--out", str(tiny_run)]) == 0
    assert "combined" in capsys.readouterr().out


def test_render_writes_trace_and_frames(tiny_run, tmp_path):
    out = tmp_path / "render"
    assert main(["render", str(tiny_run), "--out", str(out), "--stride", "20", "--gif"]) == 0
    trace = Trace.load(out / "episode.npz")
    assert trace.robot_pose.shape == (60, 4, 3)
    assert len(list((out / "frames").glob("*.png"))) == 3
    assert (out / "episode.gif").stat().st_size > 0


def test_analyze_writes_the_figures(tiny_run, tmp_path):
    out = tmp_path / "analysis"
    assert main(["analyze", str(tiny_run), "--trials", "3", "--out", str(out)]) == 0
    assert (out / "index.md").is_file()
    for stem in ("fitness_history", "fitness_boxplot", "light_distance_red", "messages", "pca", "lesion"):
        assert (out / f"{stem}.png").is_file(), stem
    # the lesion: the same trials with the IR receivers clamped at 0 are ablate's "clamped" column
    lesion = [float(r["geometric_mean"]) for r in csv.DictReader((out / "lesion.csv").open())]
    assert main(["ablate", str(tiny_run), "--trials", "3", "--clamp", "IR_receiver=0",
                 "--out", str(tmp_path / "ablate")]) == 0
    clamped = [float(r["combined"]) for r in csv.DictReader((tmp_path / "ablate" / "ablation.csv").open())
               if r["condition"] == "clamped"]
    np.testing.assert_allclose(lesion, clamped, rtol=1e-5, atol=1e-12)
    checks = list(csv.DictReader((out / "thesis.csv").open()))
    assert [c["claim"][:28] for c in checks[-2:]] == ["the swarm uses its messages:",
                                                      "the messages carry the task:"]
    skip = tmp_path / "skip"
    assert main(["analyze", str(tiny_run), "--trials", "3", "--out", str(skip), "--no-lesion"]) == 0
    assert not (skip / "lesion.png").exists()


def test_transfer_compares_backends(tiny_run, tmp_path, capsys):
    out = tmp_path / "transfer"
    assert main(["transfer", str(tiny_run), "--trials", "4", "--backends", "kinematic,numba2d,pymunk2d",
                 "--out", str(out)]) == 0
    printed = capsys.readouterr().out.splitlines()
    rows = list(csv.DictReader((out / "transfer_summary.csv").open()))
    assert [r["task"] for r in rows] == ["A2_red", "B2_yellow", "combined"]
    # every backend after the first is compared with the first (kinematic), none dropped
    per_trial = list(csv.DictReader((out / "transfer.csv").open()))
    for r in rows:
        got = {b: np.array([float(t[r["task"]]) for t in per_trial if t["backend"] == b])
               for b in ("kinematic", "numba2d", "pymunk2d")}
        assert all(len(v) == 4 for v in got.values())
        for b in ("numba2d", "pymunk2d"):
            ref, med = np.median(got["kinematic"]), np.median(got[b])
            assert float(r[f"{b}_median"]) == pytest.approx(med, abs=1e-5)
            want = med / ref if ref > 0 else float("nan")
            assert float(r[f"{b}_kept"]) == pytest.approx(want, abs=1e-4, nan_ok=True)
            assert float(r[f"{b}_p"]) == pytest.approx(mann_whitney_u(got["kinematic"], got[b])[1], abs=1e-4)
    assert "numba2d median [q1, q3]" in printed[1] and "pymunk2d median [q1, q3]" in printed[1]
    assert [line.split()[0] for line in printed[2:5]] == ["A2_red", "B2_yellow", "combined"]
    assert (out / "transfer.png").is_file()
    assert main(["transfer", str(tiny_run), "--backends", "kinematic,nope"]) == 2
    assert "unknown backend 'nope'" in capsys.readouterr().err


def test_ablate_compares_the_genome_intact_and_clamped(tiny_run, tmp_path, capsys):
    """``ablate``'s columns are ``eval``'s scores without and with ``--clamp`` (same seeds); a clamp that
    replaces a reading by the value it already has (the uninformed robots' task input is -1) changes
    nothing: every trial equal, kept 100 %, p = 1."""
    out = tmp_path / "ablation"
    assert main(["ablate", str(tiny_run), "--trials", "4", "--clamp", "red_light_sensor=0", "--clamp",
                 "yellow_light_sensor=0", "--out", str(out)]) == 0
    printed = capsys.readouterr().out.splitlines()
    assert "intact and with red_light_sensor=0, yellow_light_sensor=0" in printed[0]
    per_trial = list(csv.DictReader((out / "ablation.csv").open()))
    assert [t["condition"] for t in per_trial] == ["intact"] * 4 + ["clamped"] * 4
    names = ["A2_red", "B2_yellow", "combined"]
    cells = {c: [t[n] for t in per_trial if t["condition"] == c for n in names]
             for c in ("intact", "clamped")}
    assert cells["intact"] != cells["clamped"]  # blind to both lights, the swarm scores otherwise
    for cond, extra in (("intact", []), ("clamped", ["--clamp", "red_light_sensor=0", "--clamp",
                                                      "yellow_light_sensor=0"])):
        scores = tmp_path / f"{cond}.csv"
        assert main(["eval", str(tiny_run), "--trials", "4", "--csv", str(scores), *extra]) == 0
        want = [[float(v) for v in row[1:]] for row in list(csv.reader(scores.open()))[1:]]
        got = [[float(t[n]) for n in names] for t in per_trial if t["condition"] == cond]
        np.testing.assert_allclose(got, want, rtol=1e-5)
    rows = list(csv.DictReader((out / "ablation_summary.csv").open()))
    assert [r["task"] for r in rows] == names and "clamped_kept" in rows[0] and "clamped_p" in rows[0]
    assert (out / "ablation.png").is_file()
    same = tmp_path / "same"
    assert main(["ablate", str(tiny_run), "--trials", "4", "--clamp", "task_sensor=-1@1,2,3",
                 "--out", str(same)]) == 0
    per_trial = list(csv.DictReader((same / "ablation.csv").open()))
    assert [t[n] for t in per_trial[:4] for n in names] == [t[n] for t in per_trial[4:] for n in names]
    for r in csv.DictReader((same / "ablation_summary.csv").open()):
        assert float(r["clamped_p"]) == 1.0
        assert float(r["intact_median"]) <= 0 or float(r["clamped_kept"]) == 1.0


def test_missing_run_is_one_line(capsys, tmp_path):
    assert main(["eval", str(tmp_path / "nothing")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "no such run directory" in err


def test_python_dash_m_swarm2d_is_the_console_script(tmp_path):
    """``python -m swarm2d`` parses like ``swarm2d``: the same usage line, the same one-line errors."""
    ok = subprocess.run([sys.executable, "-m", "swarm2d", "--help"], cwd=tmp_path, capture_output=True,
                        text=True, timeout=120)
    assert ok.returncode == 0 and ok.stdout.startswith("usage: swarm2d ")
    bad = subprocess.run([sys.executable, "-m", "swarm2d", "eval", str(tmp_path / "nothing")], cwd=tmp_path,
                         capture_output=True, text=True, timeout=120)
    assert bad.returncode == 2 and bad.stderr.strip().count("\n") == 0
    assert "no such run directory" in bad.stderr


@pytest.mark.parametrize("name", ["quick_task_switching", "quick_communication"])
def test_both_experiments_evolve_on_pybullet3d(tmp_path, name):
    pytest.importorskip("pybullet", reason="pybullet3d needs the bullet extra")
    run = tmp_path / "run3d"
    tiny = [a.replace("population_size=6", "population_size=4") for a in TINY]
    args = ["evolve", name, *tiny, "--generations", "1", "--backend", "pybullet3d", "--out", str(run)]
    assert main(args) == 0
    saved = json.loads((run / "config.json").read_text())
    assert saved["experiment"]["world"]["engine"] == "pybullet3d"
    assert len(read_history_csv(run / "history.csv")) == 1


def test_render_3d_frames(tiny_run, tmp_path):
    pytest.importorskip("pybullet", reason="pybullet3d needs the bullet extra")
    from PIL import Image
    out = tmp_path / "r3d"
    args = ["render", str(tiny_run), "--backend", "pybullet3d", "--stride", "30", "--out", str(out)]
    assert main(args) == 0
    frames = sorted((out / "frames3d").glob("*.png"))
    assert [f.name for f in frames] == ["frame_000000.png", "frame_000030.png"]
    img = np.asarray(Image.open(frames[0]).convert("RGB"))
    assert img.shape == (360, 480, 3) and img.std() > 5  # not blank


def test_duration_arg_reads_seconds_and_units():
    from swarm2d.validation import duration_arg
    assert [duration_arg(t) for t in ("5400", "90m", "2h", "1h30m", "1.5h", "45s", "1h0m30s")] == [
        5400.0, 5400.0, 7200.0, 5400.0, 5400.0, 45.0, 3630.0]


def test_evolve_max_time_stops_checkpointed_and_says_so(tmp_path, capsys):
    run = tmp_path / "run"
    # 1 ms of budget: the first generation spends it; the run ends there with its checkpoint and genome
    assert main(["evolve", "quick_communication", *TINY, "--generations", "50", "--max-time", "0.001s",
                 "--out", str(run)]) == 0
    out = capsys.readouterr().out
    assert "done: 1 generations (its --max-time of 0m00s is spent" in out
    assert sorted(p.name for p in (run / "checkpoints").glob("ckpt_*.json")) == ["ckpt_g000001.json"]
    assert len(read_history_csv(run / "history.csv")) == 1 and (run / "best_genome.json").is_file()
    # resumed with a larger budget it goes on where it stopped
    assert main(["evolve", "quick_communication", "-r", "--generations", "3", "--out", str(run)]) == 0
    assert len(read_history_csv(run / "history.csv")) == 3


def test_select_picks_the_candidate_with_the_best_validation_mean(tiny_run, tmp_path, capsys):
    import shutil

    from swarm2d.commands.common import VALIDATION_GENERATION
    from swarm2d.episode import EpisodeFitness
    from swarm2d.runfiles import load_genome
    from swarm2d.seeding import SeedTree
    run = tmp_path / "run"
    shutil.copytree(tiny_run, run)
    assert main(["select", str(run), "--trials", "3", "--candidates", "4"]) == 0
    assert "<- selected" in capsys.readouterr().out
    with open(run / "selection.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert rows[0]["candidate"] == "best-ever" and 2 <= len(rows) <= 5
    means = [float(r["validation_mean"]) for r in rows]
    (pick,) = [k for k, r in enumerate(rows) if r["selected"] == "1"]
    assert means[pick] == max(means) and pick == means.index(max(means))  # ties: the first
    # the file holds that genome: its combined fitness on the validation seeds is the table's mean
    experiment, genome, _ = load_genome(str(run / "selected_genome.json"))
    seeds = SeedTree(0).trial_seeds(VALIDATION_GENERATION, 3)
    combined = [EpisodeFitness(experiment).scores(genome, [s])[0, -1] for s in seeds]
    assert abs(float(np.mean(combined)) - means[pick]) < 1e-5 * max(1.0, abs(means[pick]))
    # a genome file is no run directory
    capsys.readouterr()
    assert main(["select", str(run / "selected_genome.json")]) == 2
    assert "select needs a run directory" in capsys.readouterr().err


ES_TINY = ["--set", 'algorithm.name="SNES"', "--set", 'algorithm.populations.p1.params={"sigma": 0.1}']


@pytest.mark.parametrize("name", ["SNES", "CMAES"])
def test_select_offers_an_es_runs_distribution_centre(name, tmp_path, capsys):
    """An ES run's newest search distribution has a centre no training trial evaluated; select offers it
    (the genome at the mean, in the box) beside the best-ever, and the table says which was picked."""
    from neuro.strategy import decode_state
    from swarm2d.evolution import make_experiment_strategy
    from swarm2d.runfiles import RunDir, load_checkpoint, load_genome
    run = tmp_path / "es"
    es = ["--set", f'algorithm.name="{name}"', *ES_TINY[2:]]
    assert main(["evolve", "quick_communication", *TINY, *es, "--generations", "2", "--out", str(run)]) == 0
    capsys.readouterr()
    assert main(["select", str(run), "--trials", "2"]) == 0
    assert "generation 2 centre" in capsys.readouterr().out
    with open(run / "selection.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert [r["candidate"] for r in rows] == ["best-ever", "generation 2 centre"]
    assert rows[1]["training_fitness"] == ""  # never evaluated in training
    experiment, _, _ = load_genome(str(run))
    _, path = RunDir(run).newest_checkpoint()
    state = load_checkpoint(path)["payload"]["strategy"]
    centre = type(make_experiment_strategy(experiment)).from_state(state).center()
    assert centre.shape == (154 + 460,)  # quick_communication's weights, neuron genes, A-D genes
    assert np.all((0.0 <= centre) & (centre <= 1.0)) and not np.all(centre == 0.5)  # it moved from x0
    if name == "SNES":  # by hand: the mirror map of the stored mean
        mu = np.asarray(decode_state(state)["state"]["mu"])
        y = np.mod(mu, 2.0)
        assert np.array_equal(centre, np.where(y > 1.0, 2.0 - y, y))
    if rows[1]["selected"] == "1":
        _, genome, _ = load_genome(str(run / "selected_genome.json"))
        assert np.array_equal(np.asarray(genome), centre)
    capsys.readouterr()
    assert main(["eval", str(run / "selected_genome.json"), "--trials", "1"]) == 0
    head = capsys.readouterr().out.splitlines()[0]
    said = "no training fitness" if rows[1]["selected"] == "1" else "training fitness "
    assert f" {name} genome ({said}" in head, head


def test_init_from_breeds_on_from_another_runs_population(tiny_run, tmp_path, capsys):
    """Incremental evolution: run B starts from run A's newest checkpoint under another world (no robot
    told the task here), its first population bred from A's, its best-so-far its own."""
    from swarm2d.config import load_experiment
    from swarm2d.evolution import make_experiment_strategy, strategy_from_run
    from swarm2d.runfiles import RunDir, load_checkpoint
    from swarm2d.seeding import SeedTree

    run = tmp_path / "shaped"
    told = ["--set", "world.objects.robotA.perturbations={}"]
    assert main(["evolve", "quick_communication", *TINY, *told, "--generations", "1", "--out", str(run),
                 "--init-from", str(tiny_run)]) == 0
    said = capsys.readouterr().out
    assert "starting from" in said and "differs at world.objects.robotA.perturbations" in said
    saved = json.loads((run / "config.json").read_text())
    assert saved["init_from"]["generation"] == 3
    assert saved["init_from"]["checkpoint"] == str(RunDir(tiny_run).newest_checkpoint()[1].resolve())
    # what it evaluated is A's state bred once with B's own strategy stream
    ex = load_experiment("quick_communication", [a for a in TINY + told if a != "--set"])
    seeded, _, done = strategy_from_run(make_experiment_strategy(ex), tiny_run)
    assert done == 3
    want = seeded.ask(SeedTree(0).run_rng("strategy"))
    got = load_checkpoint(RunDir(run).newest_checkpoint()[1])["payload"]["strategy"]
    from neuro.strategy import decode_state
    assert decode_state(got)["state"]["population"] == want
    hist = read_history_csv(run / "history.csv")
    assert [int(r["generation"]) for r in hist] == [0]
    genome = json.loads((run / "best_genome.json").read_text())
    assert genome["fitness"] == pytest.approx(hist[0]["best"])  # not A's best-ever
    # -r of B goes on from B's own checkpoint
    assert main(["evolve", "quick_communication", "-r", "--generations", "2", "--out", str(run)]) == 0
    assert [int(r["generation"]) for r in read_history_csv(run / "history.csv")] == [0, 1]


def test_init_from_errors_are_one_line(tiny_run, tmp_path, capsys):
    empty = tmp_path / "empty"
    empty.mkdir()
    cases = [
        (["--init-from", str(empty)], "no checkpoint to start from"),
        (["--init-from", str(tiny_run), "--set", "algorithm.population_size=8"],
         "differs from this run's at config.params.population_size"),
    ]
    for k, (extra, msg) in enumerate(cases):
        out = tmp_path / f"r{k}"
        assert main(["evolve", "quick_communication", *TINY, *extra, "--out", str(out)]) == 2
        err = capsys.readouterr().err.strip()
        assert msg in err and len(err.splitlines()) == 1, err
    assert main(["evolve", "quick_communication", "-r", "--init-from", str(tiny_run), "--out",
                 str(tiny_run)]) == 2
    assert "--init-from starts a run" in capsys.readouterr().err


def test_differences_lists_every_differing_json_path():
    from swarm2d.evolution import differences
    a = {"a": 1, "b": {"c": [1, 2], "e": {"f": 0}}, "g": [1]}
    b = {"a": 1, "b": {"c": [1, 3], "e": {"f": 1}}, "d": 0, "g": [1, 2]}
    assert differences(a, b) == ["b.c[1]", "b.e.f", "d", "g"]
    assert differences(a, a) == []


def test_select_tells_genomes_apart_exactly():
    """select's duplicate check: two 2000-gene vectors differing only in the middle (where numpy's repr
    elides) are two genomes; the same genome read back from its JSON file is one."""
    from swarm2d.commands.post import genome_key
    a = np.linspace(0.0, 1.0, 2000)
    b = a.copy()
    b[1000] += 1e-3
    assert repr(a) == repr(b) and genome_key(a) != genome_key(b)
    assert genome_key(a) == genome_key(a.copy())
    neat = {"nodes": [{"id": 0, "bias": 0.5}], "conns": []}
    assert genome_key(neat) == genome_key({"conns": [], "nodes": [{"bias": 0.5, "id": 0}]})
