"""Config files in the original implementation's spelling (swarm2d/legacy.py).

tests/data/original/ holds both experiments written as the original's files are (``K``, ``replacement``,
``task_switching2``, ``"engine": "3D"``, no swarm2d-only keys) and, next to each, the same experiment
written by hand in swarm2d's spelling (``*.native.json``).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from neuro import init_params
from swarm2d import legacy
from swarm2d.cli import main
from swarm2d.config import load_experiment, load_raw
from swarm2d.episode import EpisodeRunner
from swarm2d.scheduler import SchedulerParams, TaskScheduler
from swarm2d.sensing.kinds.distance import DISTANCE_ORIGINAL
from swarm2d.sensing.kinds.light import LIGHT_ORIGINAL

DATA = Path(__file__).resolve().parent.parent / "data" / "original"
EXPERIMENTS = ["exp1_task_switching", "exp2_communication"]


def _notes(name: str) -> list[str]:
    src = str(DATA / f"{name}.json")
    common = [
        f"swarm2d: note: {src}: world.engine: the original's '3D' (pybullet world), read as 'pybullet3d'",
        f"swarm2d: note: {src}: world.preset: not given: the original's constants (sensor strengths "
        "exp(-a rho - phi), apertures, noise 0.05, no distance clip; colour-blind ground sensor; grasp "
        "cooldown counted on attempts; orbit 0.005 rad/tick up to 2.5; slots of T // S + 1 ticks), written "
        "as 'preset': 'original'",
        f"swarm2d: note: {src}: topology.bias_mode: not given: the original's rate u = F(g v + b), "
        "written as 'bias_mode': 'original'",
        f"swarm2d: note: {src}: topology.learning_rule.timing: not given: the original's Hebbian timing "
        "(from the third step on, previous step's activities), written as 'timing': 'original'",
        f"swarm2d: note: {src}: algorithm.populations.p1.params.normalize_structure: not given: the "
        "original's speciation distance divided the unmatched genes by the genome size, written as "
        "'normalize_structure': true",
    ]
    replacement = (f"swarm2d: note: {src}: world.objects.task_scheduler.params.replacement: the original's "
                   "task order flag false: one random permutation of the tasks per episode (without "
                   "replacement), read as 'repeat': 'cycle'")
    if name == "exp1_task_switching":
        return [replacement, *common]
    return [f"swarm2d: note: {src}: world.objects.robotA.actuators.wireless_transmitter.K: the original's "
            "levels per message component, read as 'levels' (3)", replacement,
            f"swarm2d: note: {src}: algorithm.fitness_function: the original's 'task_switching2', read as "
            "'communication' (the same Eq. 4.3-4.8 scores: red light pursuit, then yellow light pursuit)",
            *common]


@pytest.mark.parametrize("name", EXPERIMENTS)
def test_original_file_converts_to_the_native_file_key_for_key(name, capsys):
    raw, _path = load_raw(str(DATA / f"{name}.json"))
    native = json.loads((DATA / f"{name}.native.json").read_text())
    assert raw == native
    assert list(json.dumps(raw)) == list(json.dumps(native))  # key order too (layouts drawn in order)
    assert capsys.readouterr().err.splitlines() == _notes(name)


@pytest.mark.parametrize("name", EXPERIMENTS)
def test_native_files_and_bundled_configs_print_no_notes(name, capsys):
    load_raw(str(DATA / f"{name}.native.json"))
    load_raw("communication")
    assert capsys.readouterr().err == ""


def test_the_translation_means_the_originals_constants():
    ex = load_experiment(str(DATA / "exp2_communication.json"))
    s = ex.world.robots.sensors
    assert s["distance_sensor3D"].sector == DISTANCE_ORIGINAL
    assert s["red_light_sensor"].sector == LIGHT_ORIGINAL
    tx = ex.world.robots.actuators["wireless_transmitter"]
    assert tx.quantize and tx.levels == 3 and tx.temperature == 0.1
    assert ex.algorithm.fitness_function == "communication" and ex.world.engine == "pybullet3d"
    red = next(g for g in ex.world.lights if g.color == "red")
    assert (red.orbit.angular_step, red.orbit.target_radius, red.orbit.radius_mode) == (0.005, 2.5, "linear")
    assert ex.world.scheduler.params.slot_mode == "original" and ex.world.scheduler.params.repeat == "cycle"
    assert ex.topology.bias_mode == "original" and ex.topology.learning_rule.timing == "original"
    ex1 = load_experiment(str(DATA / "exp1_task_switching.json"))
    grasp = ex1.world.robots.actuators["grasp_actuator"]
    assert grasp.cooldown_mode == "attempts" and ex1.world.robots.sensors["ground_sensor"].color is None


SHORT = ["algorithm.evaluation_steps=40", "world.objects.task_scheduler.params.total_timesteps=40"]


@pytest.mark.parametrize("name", EXPERIMENTS)
def test_an_episode_of_the_original_file_scores_what_the_converted_file_scores(name, tmp_path, capsys):
    assert main(["config", "convert", str(DATA / f"{name}.json"), "-o", str(tmp_path / "c.json")]) == 0
    assert json.loads((tmp_path / "c.json").read_text()) == json.loads((DATA / f"{name}.native.json")
                                                                      .read_text())
    err = capsys.readouterr().err.splitlines()
    assert err[:-1] == _notes(name) and err[-1] == f"wrote {tmp_path / 'c.json'}"
    old = load_experiment(str(DATA / f"{name}.json"), SHORT)
    new = load_experiment(str(tmp_path / "c.json"), SHORT)
    assert old.raw == new.raw and old.world.engine == "pybullet3d"  # "engine": "3D": the pybullet world
    params = init_params(old.topology, np.random.default_rng(4))
    a_runner, b_runner = EpisodeRunner(old), EpisodeRunner(new)
    try:
        a = a_runner.run(params=params, seed=(3, 1))
        b = b_runner.run(params=params, seed=(3, 1))
    finally:
        a_runner.close()
        b_runner.close()
    assert a.scores.total == b.scores.total
    np.testing.assert_array_equal(a.scores.per_task, b.scores.per_task)
    assert np.isfinite(a.scores.per_task).all()


def test_convert_without_output_prints_the_json_and_a_native_file_passes_unchanged(capsys):
    assert main(["config", "convert", str(DATA / "exp1_task_switching.native.json")]) == 0
    out = capsys.readouterr()
    assert json.loads(out.out) == json.loads((DATA / "exp1_task_switching.native.json").read_text())
    assert "no key in the original implementation's spelling; written unchanged" in out.err


def test_replacement_true_draws_every_slot_independently(capsys):
    raw = json.loads((DATA / "exp1_task_switching.json").read_text())
    raw["world"]["objects"]["task_scheduler"]["params"]["replacement"] = True
    lines = []
    out = legacy.convert(raw, lambda path, msg: lines.append(f"{path}: {msg}"))
    assert out["world"]["objects"]["task_scheduler"]["params"]["repeat"] == "independent"
    assert "replacement" not in out["world"]["objects"]["task_scheduler"]["params"]
    assert lines[0] == ("world.objects.task_scheduler.params.replacement: the original's task order flag "
                        "true: every slot's task drawn independently (with replacement), read as 'repeat': "
                        "'independent'")
    assert raw["world"]["objects"]["task_scheduler"]["params"]["replacement"] is True  # input untouched
    sched = TaskScheduler(SchedulerParams(num_tasks=2, num_slots=2, total_timesteps=40, repeat="independent"))
    orders = []
    for seed in range(40):
        sched.reset(np.random.default_rng(seed))
        orders.append(tuple(sched.order))
        assert tuple(sched.order) == tuple(np.random.default_rng(seed).integers(0, 2, size=2))
    assert {(0, 0), (1, 1), (0, 1), (1, 0)} == set(orders)  # A-A and B-B occur: with replacement


def test_explicit_swarm2d_keys_win_and_are_reported():
    raw = json.loads((DATA / "exp2_communication.json").read_text())
    raw["world"]["objects"]["robotA"]["actuators"]["wireless_transmitter"]["levels"] = 4
    raw["world"]["preset"] = "thesis"
    lines = []
    out = legacy.convert(raw, lambda path, msg: lines.append(path))
    assert out["world"]["objects"]["robotA"]["actuators"]["wireless_transmitter"]["levels"] == 4
    assert "K" not in out["world"]["objects"]["robotA"]["actuators"]["wireless_transmitter"]
    assert out["world"]["preset"] == "thesis" and "world.preset" not in lines
    assert "world.objects.robotA.actuators.wireless_transmitter.K" in lines


def test_appendix_a_is_not_a_file_of_the_original():
    raw = json.loads((DATA.parent / "appendix_a.json").read_text())
    assert not legacy.is_original(raw)  # the thesis's printed file: swarm2d's own spelling (thesis meaning)
    assert legacy.is_original(json.loads((DATA / "exp1_task_switching.json").read_text()))


def test_convert_errors_are_one_line_exit_2(tmp_path, capsys):
    assert main(["config", "convert", str(tmp_path / "missing.json")]) == 2
    assert main(["config", "convert", str(DATA / "exp1_task_switching.json"), "-o",
                 str(tmp_path / "no" / "dir" / "c.json")]) == 2
    err = capsys.readouterr().err.splitlines()
    assert err[0].startswith("swarm2d: error: config: no config file ")
    assert err[-1] == (f"swarm2d: error: {tmp_path / 'no' / 'dir' / 'c.json'}: cannot write the converted "
                       "config: No such file or directory")
