"""Every bad input is one line naming the file and/or the JSON path, exit code 2, no traceback (issue 15).

Each case is one distinct bad input a user can give: a command-line argument, a ``--set`` override, a
config file's bytes, a run directory's ``config.json``, a checkpoint, a genome file. Each asserts the exit
code, that stderr is exactly one line starting ``swarm2d: error:``, and that the line names the argument,
the file and/or the JSON path. All run in process (``main([...])`` with capsys); the tests that need a
signal or a real exit are in ``test_interruptions.py``.
"""

from __future__ import annotations

import copy
import errno
import hashlib
import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from swarm2d.cli import main

TINY = ["--set", "algorithm.population_size=6", "--set", "algorithm.evaluation_steps=60",
        "--set", "world.objects.task_scheduler.params.total_timesteps=60",
        "--set", "algorithm.num_evaluations=2"]
ROBOT = "world.objects.robotA"
POS = f"{ROBOT}.initializers.positions.params.fixed_values"


def one_line(code: int, err: str, *names: str, exit_code: int = 2) -> str:
    """Assert exit code, exactly one stderr line ``swarm2d: error: ...`` and that it names ``names``."""
    lines = err.splitlines()
    assert code == exit_code, err
    assert len(lines) == 1, err
    line = lines[0]
    assert line.startswith("swarm2d: error: "), line
    assert "Traceback" not in line
    for name in names:
        assert name in line, (name, line)
    assert len(line) < 1000
    return line


def call(capsys, argv) -> tuple[int, str]:
    capsys.readouterr()
    code = main([str(a) for a in argv])
    return code, capsys.readouterr().err


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory) -> Path:
    """A tiny evolved run (2 generations): config.json, checkpoints, best_genome.json, history.csv."""
    run = tmp_path_factory.mktemp("bad") / "run"
    assert main(["evolve", "quick_communication", *TINY, "--generations", "2", "--out", str(run)]) == 0
    return run


@pytest.fixture()
def run_copy(run_dir, tmp_path) -> Path:
    dst = tmp_path / "run"
    shutil.copytree(run_dir, dst)
    return dst


# -- 1. command-line arguments -----------------------------------------------------------------------------

EVOLVE = ["evolve", "quick_communication"]
ARGS = [
    # (argv, names the line must contain); {run}: a finished run; {tmp}: an empty temporary directory
    (EVOLVE + ["--seed", "-1"], ["--seed", "-1"]),
    (EVOLVE + ["--seed", "abc"], ["--seed", "abc"]),
    (EVOLVE + ["--seed", "1.5"], ["--seed"]),
    (EVOLVE + ["--seed", str(2**64)], ["--seed"]),
    (EVOLVE + ["--seed", ""], ["--seed"]),
    (EVOLVE + ["--generations", "0"], ["--generations", "0"]),
    (EVOLVE + ["--generations", "-3"], ["--generations", "-3"]),
    (EVOLVE + ["--generations", "x"], ["--generations"]),
    (EVOLVE + ["--generations", str(10**9)], ["--generations", "1000000"]),
    (EVOLVE + ["--max-time", "0"], ["--max-time", "duration"]),
    (["select", "{run}", "--candidates", "-1"], ["--candidates", "-1"]),
    (["select", "{run}/best_genome.json"], ["select needs a run directory"]),
    (EVOLVE + ["--max-time", "2x"], ["--max-time", "2x"]),
    (EVOLVE + ["--max-time", "m30h"], ["--max-time"]),
    (EVOLVE + ["-n", "0"], ["--ncpu"]),
    (EVOLVE + ["-n", "-2"], ["--ncpu"]),
    (EVOLVE + ["-n", "99999"], ["--ncpu", "1024"]),
    (EVOLVE + ["-n", "two"], ["--ncpu"]),
    (EVOLVE + ["--backend", "nope"], ["--backend", "nope"]),
    (EVOLVE + ["--backend", ""], ["--backend"]),
    (EVOLVE + ["--backend", "4D"], ["--backend", "4D"]),
    (EVOLVE + ["--executor", "threads"], ["--executor"]),
    (EVOLVE + ["--set", "noequals"], ["--set", "noequals"]),
    (EVOLVE + ["--set", "=5"], ["--set"]),
    (EVOLVE + ["--set", "nosuch.key=1"], ["nosuch"]),
    (EVOLVE + ["--set", f"{POS}.9=[0,0]"], ["fixed_values", "out of range"]),
    (EVOLVE + ["--set", f"{POS}.x.0=1"], ["fixed_values.x"]),
    (EVOLVE + ["--set", "algorithm.population_size.x=1"], ["algorithm.population_size"]),
    (EVOLVE + ["--bogus"], ["--bogus"]),
    (["evolve"], ["config"]),
    (["frobnicate"], ["frobnicate"]),
    (["evolve", "no_such_config"], ["no_such_config"]),
    (["evolve", "{tmp}/missing.json"], ["missing"]),
    (EVOLVE + ["--out", "/proc/swarm2d-run"], ["--out", "/proc/swarm2d-run"]),
    (EVOLVE + ["--out", "{run}/history.csv"], ["--out", "history.csv"]),
    (EVOLVE + ["--out", "{run}/history.csv/sub"], ["history.csv"]),
    (EVOLVE + ["--out", "{run}"], ["already holds a run"]),
    (EVOLVE + ["-r", "--out", "{tmp}"], ["nothing to resume"]),
    (EVOLVE + ["-r", "--set", "algorithm.generations=3", "--out", "{run}"], ["--set"]),
    (EVOLVE + ["-r", "--backend", "kinematic", "--out", "{run}"], ["--backend"]),
    (EVOLVE + ["-r", "--seed", "5", "--out", "{run}"], ["--seed 5", "config.json"]),
    (["eval", "{run}", "--trials", "0"], ["--trials", "0"]),
    (["eval", "{run}", "--trials", "-1"], ["--trials"]),
    (["eval", "{run}", "--trials", str(10**9)], ["--trials", "100000"]),
    (["eval", "{run}", "--trials", "many"], ["--trials"]),
    (["eval", "{run}", "--seed", "-1"], ["--seed"]),
    (["eval", "{run}", "--backend", "nope"], ["--backend", "nope"]),
    (["eval", "{run}", "--csv", "{tmp}/nodir/x.csv"], ["--csv", "nodir"]),
    (["eval", "{run}", "--csv", "{tmp}"], ["--csv", "is a directory"]),
    (["eval", "{run}", "--csv", "/proc/x.csv"], ["--csv", "/proc/x.csv"]),
    (["eval", "{run}", "-n", "0"], ["--ncpu"]),
    (["eval", "{tmp}/nothing"], ["nothing"]),
    (["eval", "{tmp}"], ["best_genome.json"]),
    (["eval"], ["run"]),
    (["render", "{run}", "--stride", "0"], ["--stride", "0"]),
    (["render", "{run}", "--stride", "-5"], ["--stride", "-5"]),
    (["render", "{run}", "--stride", "x"], ["--stride"]),
    (["render", "{run}", "--fps", "0", "--gif"], ["--fps", "0"]),
    (["render", "{run}", "--fps", "-1"], ["--fps"]),
    (["render", "{run}", "--episode", "-1"], ["--episode", "-1"]),
    (["render", "{run}", "--episode", str(10**9)], ["--episode"]),
    (["render", "{run}", "--steps", "0"], ["--steps"]),
    (["render", "{run}", "--steps", "-5"], ["--steps"]),
    (["render", "{run}", "--steps", str(10**12)], ["--steps"]),
    (["render", "{run}", "--slots", "0"], ["--slots"]),
    (["render", "{run}", "--camera", "side"], ["--camera", "side"]),
    (["render", "{run}", "--backend", "nope"], ["--backend"]),
    (["render", "{run}", "--out", "{run}/history.csv"], ["--out", "history.csv"]),
    (["render", "{run}", "--out", "/proc/render"], ["--out", "/proc/render"]),
    (["analyze", "{run}", "--trials", "0"], ["--trials"]),
    (["analyze", "{run}", "--steps", "0"], ["--steps"]),
    (["analyze", "{run}", "--slots", "-1"], ["--slots"]),
    (["analyze", "{run}", "--out", "{run}/config.json"], ["--out", "config.json"]),
    (["transfer", "{run}", "--trials", "0"], ["--trials"]),
    (["transfer", "{run}", "--seed", "-7"], ["--seed"]),
    (["transfer", "{run}", "--backends", "kinematic,nope"], ["--backends", "nope"]),
    (["transfer", "{run}", "--backends", "kinematic"], ["--backends"]),
    (["transfer", "{run}", "--trials", "1"], ["--trials"]),
    (["transfer", "{tmp}/none", "--backends", "kinematic,pybullet3d"], ["none"]),
    (["ablate", "{run}"], ["--clamp"]),
    (["ablate", "{run}", "--clamp", "IR_receiver"], ["--clamp", "STIMULUS=VALUE"]),
    (["ablate", "{run}", "--clamp", "IR_receiver=loud"], ["--clamp", "loud"]),
    (["ablate", "{run}", "--clamp", "IR_receiver=0@-1"], ["--clamp", "@-1"]),
    (["ablate", "{run}", "--clamp", "IR_reciever=0"],
     ["--clamp", "IR_reciever", "did you mean 'IR_receiver'"]),
    (["ablate", "{run}", "--clamp", "task_sensor=0@9"], ["--clamp", "robot 9", "0..3"]),
    (["ablate", "{run}", "--clamp", "IR_receiver=0", "--trials", "1"], ["--trials"]),
    (["eval", "{run}", "--clamp", "nope=1"], ["--clamp", "nope"]),
    (["analyze", "{run}", "--clamp", "=1"], ["--clamp"]),
    (["select", "{run}", "--clamp", "IR_receiver=0"], ["--clamp"]),
    (["evolve", "quick_communication", "--clamp", "IR_receiver=x"], ["--clamp", "x"]),
    (["evolve", "quick_communication", "--clamp", "IR_reciever=0", "--out", "{tmp}/e"],
     ["--clamp", "IR_reciever"]),
    (["study", "quick_communication", "--clamp", "task_sensor=0@4", "--out", "{tmp}/s"],
     ["--clamp", "robot 4"]),
]


@pytest.mark.parametrize(("argv", "names"), ARGS, ids=[" ".join(a)[:60] for a, _ in ARGS])
def test_bad_argument(argv, names, run_dir, tmp_path, capsys):
    argv = [a.format(run=run_dir, tmp=tmp_path) for a in argv]
    code, err = call(capsys, argv)
    one_line(code, err, *names)


# -- 2. --set overrides: the JSON path is named ------------------------------------------------------------

SETS = [
    # (assignments, path named)
    (["algorithm.population_size=-3"], "algorithm.population_size"),
    (["algorithm.population_size=0"], "algorithm.population_size"),
    (["algorithm.population_size=1"], "algorithm.population_size"),
    (["algorithm.population_size=\"six\""], "algorithm.population_size"),
    (["algorithm.population_size=2.5"], "algorithm.population_size"),
    (["algorithm.population_size=true"], "algorithm.population_size"),
    (["algorithm.population_size=null"], "algorithm.population_size"),
    (["algorithm.population_size=1000000000"], "algorithm.population_size"),
    (["algorithm.population_size=1e400"], "algorithm.population_size"),
    (["algorithm.generations=0"], "algorithm.generations"),
    (["algorithm.generations=1000000000"], "algorithm.generations"),
    (["algorithm.generations=[]"], "algorithm.generations"),
    (["algorithm.evaluation_steps=0"], "algorithm.evaluation_steps"),
    (["algorithm.evaluation_steps=1000000000000",
      "world.objects.task_scheduler.params.total_timesteps=1000000000000"], "algorithm.evaluation_steps"),
    (["algorithm.evaluation_steps=900000",
      "world.objects.task_scheduler.params.total_timesteps=900000",
      f"{ROBOT}.num_instances=200", f"{ROBOT}.initializers.positions.name=\"random_uniform\"",
      f"{ROBOT}.initializers.positions.params={{\"low\": -4, \"high\": 4}}"], "algorithm.evaluation_steps"),
    (["algorithm.evaluation_steps=61"], "algorithm.evaluation_steps"),
    (["algorithm.num_evaluations=0"], "algorithm.num_evaluations"),
    (["algorithm.num_evaluations=1000000000"], "algorithm.num_evaluations"),
    (["algorithm.num_evaluations=\"3\""], "algorithm.num_evaluations"),
    (["algorithm.name=\"FOO\""], "algorithm.name"),
    (["algorithm.name=5"], "algorithm.name"),
    (["algorithm.fitness_function=\"nope\""], "algorithm.fitness_function"),
    (["algorithm.checkpoint_every=0"], "algorithm.checkpoint_every"),
    (["algorithm.checkpoint_keep=0"], "algorithm.checkpoint_keep"),
    (["algorithm.seed=-1"], "algorithm.seed"),
    (["algorithm.seed=\"x\""], "algorithm.seed"),
    (["algorithm.batch_size=0"], "algorithm.batch_size"),
    (["algorithm.batch_timeout_s=0"], "algorithm.batch_timeout_s"),
    (["algorithm.batch_timeout_s=-1"], "algorithm.batch_timeout_s"),
    (["algorithm.batch_timeout_s=\"soon\""], "algorithm.batch_timeout_s"),
    (["algorithm.unknown_key=1"], "algorithm.unknown_key"),
    (["algorithm.evolvable_object=\"robotZ\""], "algorithm.evolvable_object"),
    (["algorithm.populations.p1.objects=[]"], "algorithm.populations.p1.objects"),
    (["algorithm.populations.p1.objects=[\"bogus\"]"], "algorithm.populations.p1.objects[0]"),
    (["algorithm.populations.p1.max_vals=[1]"], "algorithm.populations.p1.max_vals"),
    (["algorithm.populations.p1.min_vals.0=10"], "algorithm.populations.p1.min_vals[0]"),
    (["algorithm.populations.p1.max_vals.1=\"x\""], "algorithm.populations.p1.max_vals[1]"),
    (["algorithm.populations.p1.params.p_weight_mut=2"], "p_weight_mut"),
    (["algorithm.populations.p1.params.bogus=1"], "algorithm.populations.p1.params.bogus"),
    (["algorithm.populations.p1=5"], "algorithm.populations.p1"),
    (["algorithm=[]"], "algorithm"),
    (["world.engine=\"4D\""], "world.engine"),
    (["world.engine=5"], "world.engine"),
    (["world.engine=\"pymunk\""], "world.engine"),
    (["world.width=-1"], "world.width"),
    (["world.width=0"], "world.width"),
    (["world.width=1e400"], "world.width"),
    (["world.height=\"x\""], "world.height"),
    (["world.preset=\"nope\""], "world.preset"),
    (["world.world_delay=-1"], "world.world_delay"),
    (["world.bogus=1"], "world.bogus"),
    (["world.objects=[]"], "world.objects"),
    ([f"{ROBOT}.num_instances=0"], f"{ROBOT}.num_instances"),
    ([f"{ROBOT}.num_instances=1000000"], "num_instances"),
    ([f"{ROBOT}.num_instances=1000000", f"{ROBOT}.initializers.positions.name=\"random_uniform\"",
      f"{ROBOT}.initializers.positions.params={{\"low\": -4, \"high\": 4}}"], f"{ROBOT}.num_instances"),
    ([f"{ROBOT}.num_instances=2.5"], f"{ROBOT}.num_instances"),
    ([f"{ROBOT}.num_instances=1e300"], f"{ROBOT}.num_instances"),  # bounded before anything is sized by it
    (["world.objects.light_red.num_instances=1e300"], "world.objects.light_red.num_instances"),
    ([f"{ROBOT}.num_instances=\"4\""], f"{ROBOT}.num_instances"),
    ([f"{POS}.0=[20,0]"], f"{ROBOT}.initializers.positions"),
    ([f"{POS}.0=[4.99,0]"], f"{ROBOT}.initializers.positions"),
    ([f"{POS}.1=[0,0]"], f"{ROBOT}.initializers.positions"),
    ([f"{POS}.1=[0.05,0.05]"], f"{ROBOT}.initializers.positions"),
    ([f"{POS}=[[0,0]]"], f"{POS}"),
    ([f"{POS}.0=[0]"], f"{POS}[0]"),
    ([f"{POS}.0=[\"a\",0]"], f"{POS}[0]"),
    ([f"{ROBOT}.initializers.positions.name=\"nope\""], f"{ROBOT}.initializers.positions.name"),
    ([f"{ROBOT}.initializers.orientations.name=\"spin\""], f"{ROBOT}.initializers.orientations.name"),
    ([f"{ROBOT}.type=\"robt\""], f"{ROBOT}.type"),
    ([f"{ROBOT}.controller=\"brain\""], f"{ROBOT}.controller"),
    ([f"{ROBOT}.sensors.distance_sensor3D.range=-1"], f"{ROBOT}.sensors.distance_sensor3D.range"),
    ([f"{ROBOT}.sensors.distance_sensor3D.n_sectors=0"], f"{ROBOT}.sensors.distance_sensor3D.n_sectors"),
    ([f"{ROBOT}.sensors.red_light_sensor.range=0"], f"{ROBOT}.sensors.red_light_sensor.range"),
    ([f"{ROBOT}.sensors.red_light_sensor.half_aperture=4"],
     f"{ROBOT}.sensors.red_light_sensor.half_aperture"),
    ([f"{ROBOT}.sensors.IR_receiver.selection_scheme=\"x\""],
     f"{ROBOT}.sensors.IR_receiver.selection_scheme"),
    ([f"{ROBOT}.sensors.IR_receiver.msg_length=0"], f"{ROBOT}.sensors.IR_receiver.msg_length"),
    ([f"{ROBOT}.sensors.bogus_sensor={{}}"], f"{ROBOT}.sensors.bogus_sensor"),
    ([f"{ROBOT}.sensors.task_sensor.x=1"], f"{ROBOT}.sensors.task_sensor.x"),
    ([f"{ROBOT}.actuators.joint_velocity_actuator.max_velocity=0"],
     f"{ROBOT}.actuators.joint_velocity_actuator.max_velocity"),
    ([f"{ROBOT}.actuators.joint_velocity_actuator.max_acceleration=-5"],
     f"{ROBOT}.actuators.joint_velocity_actuator.max_acceleration"),
    ([f"{ROBOT}.actuators.joint_velocity_actuator.joint_ids=[0,0]"],
     f"{ROBOT}.actuators.joint_velocity_actuator.joint_ids"),
    ([f"{ROBOT}.actuators.wireless_transmitter.msg_length=0"],
     f"{ROBOT}.actuators.wireless_transmitter.msg_length"),
    ([f"{ROBOT}.actuators.wireless_transmitter.levels=1"], f"{ROBOT}.actuators.wireless_transmitter.levels"),
    ([f"{ROBOT}.actuators.wireless_transmitter.temperature=-1"],
     f"{ROBOT}.actuators.wireless_transmitter.temperature"),
    ([f"{ROBOT}.actuators.rocket={{}}"], f"{ROBOT}.actuators.rocket"),
    ([f"{ROBOT}.perturbations.stimuli_inhibition.stimuli=\"nope\""], f"{ROBOT}.perturbations"),
    ([f"{ROBOT}.params.bogus=1"], f"{ROBOT}.params.bogus"),
    (["world.objects.light_red.params.color=5"], "world.objects.light_red.params.color"),
    (["world.objects.light_red.params.range=-1"], "world.objects.light_red.params.range"),
    (["world.objects.light_red.params.orbit.direction=\"up\""],
     "world.objects.light_red.params.orbit.direction"),
    (["world.objects.light_red.params.orbit.angular_step=-1"],
     "world.objects.light_red.params.orbit.angular_step"),
    (["world.objects.light_red.params.orbit.centre=[1]"], "world.objects.light_red.params.orbit.centre"),
    (["world.objects.light_red.controller=\"x\""], "world.objects.light_red.controller"),
    (["world.objects.light_red.num_instances=1000"], "world.objects.light_red"),
    (["world.objects.light_red.params.color=\"blue\""], "world.objects"),
    (["world.objects.task_scheduler.params.num_tasks=0"], "world.objects.task_scheduler.params.num_tasks"),
    (["world.objects.task_scheduler.params.num_slots=0"], "world.objects.task_scheduler.params.num_slots"),
    (["world.objects.task_scheduler.params.total_timesteps=-1"],
     "world.objects.task_scheduler.params.total_timesteps"),
    (["world.objects.task_scheduler.params.slot_mode=\"x\""],
     "world.objects.task_scheduler.params.slot_mode"),
    (["world.objects.task_scheduler.num_instances=2"], "world.objects.task_scheduler.num_instances"),
    (["topology.dt=0"], "topology.dt"),
    (["topology.dt=-1"], "topology.dt"),
    (["topology.ensembles.HA.n=0"], "topology.ensembles.HA.n"),
    (["topology.ensembles.HA.n=10000000"], "topology.ensembles.HA.n"),
    (["topology.ensembles.HB.n=9000", "topology.ensembles.HA.n=9000", "topology.ensembles.OUT_COMM.n=5000"],
     "topology.ensembles"),
    (["topology.ensembles.OUT_MOT.n=3"], "topology.ensembles.OUT_MOT.n"),
    (["topology.ensembles.OUT_MOT.n=1"], "topology.ensembles.OUT_MOT.n"),
    (["topology.ensembles.HA.params.activation=\"relu\""], "topology.ensembles.HA.params.activation"),
    (["topology.ensembles.HA.params.tau=0"], "topology.ensembles.HA.params.tau"),
    (["topology.stimuli.I_DS.n=0"], "topology.stimuli.I_DS"),
    (["topology.stimuli.I_DS.n=5"], "topology.stimuli"),
    (["topology.stimuli.I_DS.sensor=\"nope\""], "topology.stimuli"),
    (["topology.outputs.outA.actuator=\"nope\""], "topology.outputs.outA.actuator"),
    (["topology.outputs.outA.ensemble=\"NOPE\""], "topology.outputs.outA.ensemble"),
    (["topology.synapses.DS-HA.p=2"], "topology.synapses.DS-HA.p"),
    (["topology.synapses.DS-HA.pre=\"NOPE\""], "topology.synapses.DS-HA.pre"),
    (["topology.decoding.outA.scheme=\"Nope\""], "topology.decoding.outA.scheme"),
    (["topology.learning_rule.rule=\"x\""], "topology.learning_rule.rule"),
    (["topology.neuron_model=\"x\""], "topology.neuron_model"),
    (["topology=7"], "topology"),
    (["bogus=1"], "bogus"),
    (["description=" + "d" * 5], None),  # a valid change, as a control: this one must run (see the test)
]
SETS = [s for s in SETS if s[1] is not None]


@pytest.mark.parametrize(("sets", "path"), SETS, ids=[s[0][-1][:60] for s in SETS])
def test_bad_override(sets, path, tmp_path, capsys):
    argv = ["evolve", "quick_communication", *TINY]
    for s in sets:
        argv += ["--set", s]
    code, err = call(capsys, [*argv, "--generations", "1", "--out", tmp_path / "out"])
    line = one_line(code, err, path)
    assert "quick_communication.json" in line  # the file is named too


def test_huge_cube_count_is_one_line(tmp_path, capsys):
    """A count far beyond the bound is refused where it is parsed (it once sized a tuple: OverflowError)."""
    code, err = call(capsys, ["evolve", "quick_task_switching", *TINY, "--set",
                              "world.objects.cube_blue.num_instances=1e300", "--out", tmp_path / "out"])
    line = one_line(code, err, "world.objects.cube_blue.num_instances", "1.00e+300", "1000")
    assert "quick_task_switching.json" in line


def test_bad_set_on_a_genome_names_the_genome_file(run_dir, capsys):
    """eval applies --set to the genome's saved config (and names the file when the value is bad)."""
    code, err = call(capsys, ["eval", run_dir, "--trials", "1", "--set", f"{ROBOT}.sensors.task_sensor=5"])
    line = one_line(code, err, f"{ROBOT}.sensors.task_sensor")
    assert "best_genome.json" in line


def test_huge_key_is_cut_in_the_message(tmp_path, capsys):
    key = "k" * 200_000
    code, err = call(capsys, ["evolve", "quick_communication", "--set", f"algorithm.{key}=1",
                              "--out", tmp_path])
    line = one_line(code, err, "algorithm.kkk", "...")
    message = line.partition("quick_communication.json: ")[2]  # what follows the config's path
    assert message.startswith("algorithm.kkk") and len(message) < 400


def test_huge_value_is_cut_in_the_message(tmp_path, capsys):
    code, err = call(capsys, ["evolve", "quick_communication", "--set",
                              "algorithm.name=\"" + "N" * 200_000 + "\"", "--out", tmp_path])
    line = one_line(code, err, "algorithm.name", "...")
    assert len(line) < 400


# -- 3. config files -----------------------------------------------------------------------------------------

def _quick_text() -> str:
    from swarm2d.config import EXPERIMENTS_DIR
    return (EXPERIMENTS_DIR / "quick_communication.json").read_text()


FILES = {
    "latin1": lambda: _quick_text().replace("Quick variant", "Quick variant caf\u00e9").encode("latin-1"),
    "empty": lambda: b"",
    "blank": lambda: b"  \n\t ",
    "list": lambda: b"[]",
    "null": lambda: b"null",
    "number": lambda: b"42",
    "string": lambda: b'"config"',
    "open-brace": lambda: b"{",
    "empty-object": lambda: b"{}",
    "only-topology": lambda: b'{"topology": {}}',
    "deep-list": lambda: b"[" * 100_000 + b"]" * 100_000,
    "deep-object": lambda: b'{"a":' * 100_000 + b"1" + b"}" * 100_000,
    "bom": lambda: b"\xef\xbb\xbf" + _quick_text().encode(),
    "nan-population": lambda: _quick_text().replace('"population_size": 80',
                                                    '"population_size": NaN').encode(),
    "infinite-width": lambda: _quick_text().replace('"width": 10', '"width": Infinity').encode(),
    "truncated": lambda: _quick_text()[: len(_quick_text()) // 2].encode(),
    "binary": lambda: bytes(range(256)) * 4,
    "utf16": lambda: _quick_text().encode("utf-16"),
    "huge-key": lambda: ('{"' + "x" * 200_000 + '": 1}').encode(),
    "trailing-garbage": lambda: (_quick_text() + "\n}}").encode(),
    "comments": lambda: ("// a comment\n" + _quick_text()).encode(),
}


@pytest.mark.parametrize("kind", sorted(FILES))
def test_bad_config_file(kind, tmp_path, capsys):
    path = tmp_path / f"cfg_{kind}.json"
    path.write_bytes(FILES[kind]())
    code, err = call(capsys, ["evolve", path, "--out", tmp_path / "out"])
    one_line(code, err, f"cfg_{kind}.json")


def test_config_that_is_a_directory(tmp_path, capsys):
    d = tmp_path / "dir.json"
    d.mkdir()
    code, err = call(capsys, ["evolve", d, "--out", tmp_path / "out"])
    one_line(code, err, "dir.json")


# -- 4. a run directory's config.json (-r) ----------------------------------------------------------------

def _saved(run: Path) -> dict:
    return json.loads((run / "config.json").read_text())


RUN_CONFIGS = {
    "list": (lambda d: [d], "(top level)"),
    "no-seed": (lambda d: {"experiment": d["experiment"]}, "seed"),
    "no-experiment": (lambda d: {"seed": 0}, "experiment"),
    "seed-string": (lambda d: {**d, "seed": "zero"}, "seed"),
    "seed-negative": (lambda d: {**d, "seed": -1}, "seed"),
    "seed-float": (lambda d: {**d, "seed": 1.5}, "seed"),
    "seed-bool": (lambda d: {**d, "seed": True}, "seed"),
    "experiment-list": (lambda d: {**d, "experiment": []}, "experiment"),
    "experiment-bad-pop": (lambda d: {**d, "experiment": {**d["experiment"], "algorithm": {
        **d["experiment"]["algorithm"], "population_size": -1}}}, "experiment.algorithm.population_size"),
    "experiment-no-world": (lambda d: {**d, "experiment": {k: v for k, v in d["experiment"].items()
                                                         if k != "world"}}, "experiment.world"),
}


@pytest.mark.parametrize("kind", sorted(RUN_CONFIGS))
def test_bad_run_config_on_resume(kind, run_copy, capsys):
    edit, path = RUN_CONFIGS[kind]
    (run_copy / "config.json").write_text(json.dumps(edit(_saved(run_copy))))
    code, err = call(capsys, ["evolve", "quick_communication", "-r", "--out", run_copy])
    one_line(code, err, "config.json", path)


@pytest.mark.parametrize("raw", [b"", b"{", b"\xe9t\xe9", b"[" * 50_000],
                         ids=["empty", "brace", "latin1", "deep"])
def test_unreadable_run_config_on_resume(raw, run_copy, capsys):
    (run_copy / "config.json").write_bytes(raw)
    code, err = call(capsys, ["evolve", "quick_communication", "-r", "--out", run_copy])
    one_line(code, err, "config.json")


# -- 5. checkpoints ----------------------------------------------------------------------------------------

def _latest_ckpt(run: Path) -> Path:
    return sorted((run / "checkpoints").glob("ckpt_g*.json"))[-1]


def _resign(doc: dict) -> dict:
    """The checkpoint with its payload checksum recomputed (so the deeper checks are reached)."""
    from swarm2d.checkpoint import canonical_json
    body = canonical_json(doc["payload"])
    doc["payload_sha256"] = hashlib.sha256(body.encode()).hexdigest()
    return doc


def _payload(key, value):
    def edit(doc):
        doc["payload"][key] = value
        return _resign(doc)
    return edit


CKPTS = {
    "format": (lambda d: {**d, "format": "other"}, "not a swarm2d checkpoint"),
    "version-99": (lambda d: {**d, "version": 99}, "version 99"),
    "version-string": (lambda d: {**d, "version": "1"}, "version"),
    "no-payload": (lambda d: {k: v for k, v in d.items() if k != "payload"}, "missing payload"),
    "checksum": (lambda d: {**d, "payload_sha256": "0" * 64}, "checksum"),
    "edited-payload": (lambda d: {**d, "payload": {**d["payload"], "generation": 7}}, "checksum"),
    "generation-string": (lambda d: {**d, "generation": "2"}, "generation"),
    "generation-negative": (lambda d: {**d, "generation": -2}, "generation"),
    "config-hash-number": (lambda d: {**d, "config_hash": 5}, "config_hash"),
    "config-hash-other": (lambda d: {**d, "config_hash": "ab" * 32}, "different configuration"),
    "payload-list": (lambda d: _resign({**d, "payload": [1, 2]}), "payload"),
    "kind": (_payload("kind", "other"), "not a NEAT evolution checkpoint"),
    "strategy-name": (_payload("strategy_name", "GA"), "not a NEAT evolution checkpoint"),
    "strategy-empty": (_payload("strategy", {}), "payload.strategy"),
    "strategy-list": (_payload("strategy", [1]), "payload.strategy"),
    "rng-empty": (_payload("rng_states", {}), "payload.rng_states"),
    "rng-garbage": (_payload("rng_states", {"strategy": {"bit_generator": "Nope"}}), "payload.rng_states"),
    "history-string": (_payload("history", "x"), "payload.history"),
    "history-short": (_payload("history", []), "payload.history"),
    "payload-generation": (_payload("generation", 1), "payload.generation"),
    "payload-generation-string": (_payload("generation", "2"), "payload.generation"),
}


@pytest.mark.parametrize("kind", sorted(CKPTS))
def test_bad_checkpoint_on_resume(kind, run_copy, capsys):
    edit, what = CKPTS[kind]
    path = _latest_ckpt(run_copy)
    before = edit(json.loads(path.read_text()))
    path.write_text(json.dumps(before))
    code, err = call(capsys, ["evolve", "quick_communication", "-r", "--generations", "3", "--out", run_copy])
    one_line(code, err, path.name, what)
    assert json.loads(path.read_text()) == before  # a checkpoint that fails is never rewritten


@pytest.mark.parametrize("raw", [b"", b"[]", b"{", b"\xff\xfe", b"[" * 100_000, b"null"],
                         ids=["empty", "list", "brace", "latin1", "deep", "null"])
def test_unreadable_checkpoint_on_resume(raw, run_copy, capsys):
    path = _latest_ckpt(run_copy)
    path.write_bytes(raw)
    code, err = call(capsys, ["evolve", "quick_communication", "-r", "--generations", "3", "--out", run_copy])
    one_line(code, err, path.name)


# -- 6. genome files ---------------------------------------------------------------------------------------

def _genome(run: Path) -> dict:
    return json.loads((run / "best_genome.json").read_text())


def _g(edit):
    """An edit of the genome part (a deep copy is passed in)."""
    def f(d):
        d = copy.deepcopy(d)
        edit(d["genome"])
        return d
    return f


def _set(path: str, value):
    def edit(g):
        node = g
        keys = path.split(".")
        for k in keys[:-1]:
            node = node[int(k)] if isinstance(node, list) else node[k]
        last = keys[-1]
        if isinstance(node, list):
            node[int(last)] = value
        else:
            node[last] = value
    return _g(edit)


def _config(path: str, value):
    def f(d):
        d = copy.deepcopy(d)
        node = d["config"]
        keys = path.split(".")
        for k in keys[:-1]:
            node = node[k]
        node[keys[-1]] = value
        return d
    return f


GENOMES = {
    "top-list": (lambda d: [d], "(top level)"),
    "top-null": (lambda d: None, "(top level)"),
    "format": (lambda d: {**d, "format": "pickle"}, "format"),
    "no-format": (lambda d: {k: v for k, v in d.items() if k != "format"}, "format"),
    "version-99": (lambda d: {**d, "version": 99}, "version"),
    "version-string": (lambda d: {**d, "version": "1"}, "version"),
    "no-version": (lambda d: {k: v for k, v in d.items() if k != "version"}, "version"),
    "strategy-GA": (lambda d: {**d, "strategy": "GA"}, "strategy"),
    "strategy-number": (lambda d: {**d, "strategy": 5}, "strategy"),
    "no-genome": (lambda d: {k: v for k, v in d.items() if k != "genome"}, "genome"),
    "no-config": (lambda d: {k: v for k, v in d.items() if k != "config"}, "config"),
    "config-list": (lambda d: {**d, "config": []}, "config"),
    "config-bad-pop": (_config("algorithm.population_size", 0), "config.algorithm.population_size"),
    "config-engine": (_config("world.engine", "4D"), "config.world.engine"),
    "fitness-string": (lambda d: {**d, "fitness": "high"}, "fitness"),
    "generation-negative": (lambda d: {**d, "generation": -1}, "generation"),
    "generation-string": (lambda d: {**d, "generation": "1"}, "generation"),
    "genome-list": (lambda d: {**d, "genome": [0.5, 0.5]}, "genome"),
    "genome-string": (lambda d: {**d, "genome": "ACGT"}, "genome"),
    "genome-empty": (lambda d: {**d, "genome": {}}, "genome.nodes"),
    "no-connections": (_g(lambda g: g.pop("connections")), "genome.connections"),
    "nodes-list": (_set("nodes", []), "genome.nodes"),
    "no-node-ids": (_g(lambda g: g["nodes"].pop("id")), "genome.nodes.id"),
    "activation-unknown": (_set("nodes.activation.0", "swish"), "genome.nodes.activation[0]"),
    "activation-number": (_set("nodes.activation.3", 1), "genome.nodes.activation[3]"),
    "kind-input": (_set("nodes.kind.0", "input"), "genome.nodes.kind[0]"),
    "kind-unknown": (_set("nodes.kind.1", "sensor"), "genome.nodes.kind[1]"),
    "node-id-string": (_set("nodes.id.0", "x"), "genome.nodes.id[0]"),
    "dangling-pre": (_set("connections.pre.0", 99_999), "genome.connections.pre[0]"),
    "dangling-post": (_set("connections.post.0", 99_999), "genome.connections.post[0]"),
    "negative-pre": (_set("connections.pre.1", -4), "genome.connections.pre[1]"),
    "weight-nan": (_set("connections.params.weight.0", {"__float__": "nan"}),
                   "genome.connections.params.weight[0]"),
    "weight-large": (_set("connections.params.weight.2", 2.0), "genome.connections.params.weight[2]"),
    "weight-string": (_set("connections.params.weight.0", "w"), "genome.connections.params.weight[0]"),
    "bias-nan": (_set("nodes.params.bias.0", {"__float__": "nan"}), "genome.nodes.params.bias[0]"),
    "tau-negative": (_set("nodes.params.tau.1", -0.5), "genome.nodes.params.tau[1]"),
    "enabled-int": (_set("connections.enabled.0", 1), "genome.connections.enabled[0]"),
    "short-pre": (_g(lambda g: g["connections"]["pre"].pop()), "genome.connections.pre"),
    "short-weights": (_g(lambda g: g["connections"]["params"]["weight"].pop()),
                      "genome.connections.params.weight"),
    "short-kinds": (_g(lambda g: g["nodes"]["kind"].pop()), "genome.nodes.kind"),
    "ensemble-5-to-3": (_config("topology.ensembles.HA.n", 3), "genome.nodes"),
    "ensemble-5-to-7": (_config("topology.ensembles.HB.n", 7), "genome.nodes"),
    "motor-activation": (_config("topology.ensembles.OUT_MOT.params", {}), "genome.nodes"),
    "other-experiment": (lambda d: {**d, "genome": _other_genome()}, "genome"),
}


def _other_genome() -> dict:
    """An initial NEAT genome of the other experiment (task switching: other sensors, other outputs)."""
    from swarm2d.config import load_experiment
    from swarm2d.validation import sample_genome
    return sample_genome(load_experiment("quick_task_switching"))


@pytest.mark.parametrize("kind", sorted(GENOMES))
def test_bad_genome_file(kind, run_dir, tmp_path, capsys):
    edit, path = GENOMES[kind]
    f = tmp_path / f"genome_{kind}.json"
    f.write_text(json.dumps(edit(_genome(run_dir))))
    code, err = call(capsys, ["eval", f, "--trials", "1"])
    one_line(code, err, f.name, path)


@pytest.mark.parametrize("kind", ["weight-nan", "dangling-pre", "version-99", "ensemble-5-to-3",
                                  "strategy-GA", "activation-unknown"])
@pytest.mark.parametrize("command", ["render", "analyze", "transfer"])
def test_bad_genome_file_other_commands(command, kind, run_dir, tmp_path, capsys):
    edit, path = GENOMES[kind]
    f = tmp_path / f"genome_{kind}.json"
    f.write_text(json.dumps(edit(_genome(run_dir))))
    code, err = call(capsys, [command, f, "--out", tmp_path / "out"])
    one_line(code, err, f.name, path)


@pytest.mark.parametrize("raw", [b"", b"{", b"\xe9", b"[" * 100_000, b"1e999"],
                         ids=["empty", "brace", "latin1", "deep", "number"])
def test_unreadable_genome_file(raw, tmp_path, capsys):
    f = tmp_path / "g.json"
    f.write_bytes(raw)
    code, err = call(capsys, ["eval", f])
    one_line(code, err, "g.json")


def _es_genome(run_dir: Path, name: str = "GA") -> tuple[dict, int]:
    """The run's genome file turned into an ES genome file (config algorithm.name GA), and its size."""
    from swarm2d.config import Experiment, param_space
    d = copy.deepcopy(_genome(run_dir))
    d["strategy"] = name
    d["config"]["algorithm"]["name"] = name
    d["config"]["algorithm"]["populations"]["p1"]["params"] = {}
    size = param_space(Experiment.from_dict(d["config"]))[0].size
    d["genome"] = [0.5] * size
    return d, size


ES_GENOMES = {
    "short": (lambda g: g[:-1], "genome"),
    "long": (lambda g: g + [0.5], "genome"),
    "empty": (lambda g: [], "genome"),
    "nan": (lambda g: [{"__float__": "nan"}] + g[1:], "genome[0]"),
    "inf": (lambda g: g[:3] + [{"__float__": "inf"}] + g[4:], "genome[3]"),
    "string": (lambda g: ["x"] + g[1:], "genome"),
    "nested": (lambda g: [g], "genome"),
    "object": (lambda g: {"x": g}, "genome"),
}


@pytest.mark.parametrize("kind", sorted(ES_GENOMES))
def test_bad_es_genome_file(kind, run_dir, tmp_path, capsys):
    d, _size = _es_genome(run_dir)
    edit, path = ES_GENOMES[kind]
    d["genome"] = edit(d["genome"])
    f = tmp_path / f"es_{kind}.json"
    f.write_text(json.dumps(d))
    code, err = call(capsys, ["eval", f, "--trials", "1"])
    one_line(code, err, f.name, path)


def test_es_genome_of_an_edited_config_is_refused(run_dir, tmp_path, capsys):
    """ensemble 5 -> 3 changes the ES genome's length: refused with the sizes, not evaluated."""
    d, size = _es_genome(run_dir, "SNES")
    d["config"]["topology"]["ensembles"]["HA"]["n"] = 3
    f = tmp_path / "es_edited.json"
    f.write_text(json.dumps(d))
    code, err = call(capsys, ["eval", f, "--trials", "1"])
    line = one_line(code, err, f.name, "genome", f"({size},)")
    assert "edited" in line


def test_valid_es_genome_file_evaluates(run_dir, tmp_path, capsys):
    """The control of the ES cases: the unedited ES genome file evaluates (exit 0)."""
    d, _ = _es_genome(run_dir)
    f = tmp_path / "es_ok.json"
    f.write_text(json.dumps(d))
    code, err = call(capsys, ["eval", f, "--trials", "1"])
    assert code == 0, err


# -- 7. the boundary itself --------------------------------------------------------------------------------

def _boom(exc):
    def cmd(args):
        raise exc
    return cmd


@pytest.mark.parametrize(("exc", "names"), [
    (MemoryError(), ["out of memory"]),
    (RecursionError("maximum recursion depth exceeded"), ["nested too deeply"]),
    (OSError(errno.ENOSPC, "No space left on device", "/runs/x/history.csv"),
     ["/runs/x/history.csv", "No space left on device", "disk is full"]),
    (PermissionError(errno.EACCES, "Permission denied", "/etc/x"), ["/etc/x", "Permission denied"]),
    (FileNotFoundError(errno.ENOENT, "No such file or directory", "nofile.json"), ["nofile.json"]),
    (b"\xe9".decode("utf-8", errors="replace") and UnicodeDecodeError("utf-8", b"\xe9", 0, 1, "invalid"),
     ["not UTF-8"]),
])
def test_boundary_maps_user_errors_to_one_line(exc, names, monkeypatch, capsys):
    import swarm2d.cli as cli
    monkeypatch.setattr(cli, "cmd_eval", _boom(exc))
    code, err = call(capsys, ["eval", "whatever"])
    one_line(code, err, *names)


def test_internal_error_is_one_line_exit_1_with_the_traceback_file(monkeypatch, capsys):
    import swarm2d.cli as cli
    monkeypatch.setattr(cli, "cmd_eval", _boom(ZeroDivisionError("a bug")))
    code, err = call(capsys, ["eval", "whatever"])
    lines = err.splitlines()
    assert code == 1 and len(lines) == 1, err
    assert lines[0].startswith("swarm2d: internal error: ZeroDivisionError: a bug")
    tb_file = lines[0].split("the traceback is in ")[1].split(";")[0]
    text = Path(tb_file).read_text()
    assert "ZeroDivisionError: a bug" in text and "Traceback" in text
    assert "report" in lines[0]


def test_subcommands_added_later_inherit_the_boundary(monkeypatch, capsys):
    """A subcommand registered by build_parser's callers gets the same boundary (no code of its own)."""
    import swarm2d.cli as cli
    from swarm2d.errors import ConfigError
    real = cli.build_parser

    def build():
        p = real()
        sub = next(a for a in p._actions if a.dest == "command")
        x = sub.add_parser("newcmd")
        x.set_defaults(func=_boom(ConfigError("study.trials", "expected an integer >= 1, got 0", "s.json")))
        return p

    monkeypatch.setattr(cli, "build_parser", build)
    code, err = call(capsys, ["newcmd"])
    one_line(code, err, "s.json", "study.trials")


def test_disk_full_keeps_the_last_good_checkpoint(tmp_path, monkeypatch, capsys):
    """ENOSPC while writing the checkpoint of generation 2: one line naming the file and the last good
    checkpoint (generation 1), which stays loadable; no temporary file is left."""
    import swarm2d.runfiles as rf
    real = rf.save_checkpoint

    def full(path, payload, *, generation, config_hash):
        if generation >= 2:
            tmp = Path(path).with_name(f".{Path(path).name}.{12345}.tmp")
            tmp.write_text("partial")
            tmp.unlink()
            raise OSError(errno.ENOSPC, "No space left on device")
        return real(path, payload, generation=generation, config_hash=config_hash)

    monkeypatch.setattr(rf, "save_checkpoint", full)
    run = tmp_path / "run"
    code, err = call(capsys, ["evolve", "quick_communication", *TINY, "--generations", "3", "--out", run])
    line = one_line(code, err, "ckpt_g000002.json", "No space left on device", "ckpt_g000001.json")
    assert "last good checkpoint" in line
    files = sorted(p.name for p in (run / "checkpoints").iterdir())
    assert files == ["ckpt_g000001.json"]
    rf.load_checkpoint(run / "checkpoints" / files[0])  # still valid


def test_nan_wheel_command_is_a_wheel_at_rest():
    """docs/world.md: a NaN command is 0 rad/s (+-inf clip to +-1); the input is not modified."""
    from swarm2d.actuators import WheelActuator, WheelParams
    act = WheelActuator(WheelParams(max_velocity=10.0))
    a = np.array([[np.nan, 0.5], [np.inf, -np.inf], [-0.25, np.nan]])
    keep = a.copy()
    np.testing.assert_array_equal(act.decode(a), [[0.0, 5.0], [10.0, -10.0], [-2.5, 0.0]])
    np.testing.assert_array_equal(a, keep)
    swapped = WheelActuator(WheelParams(joint_ids=(1, 0), max_velocity=2.0))
    np.testing.assert_array_equal(swapped.decode(np.array([[np.nan, 1.0]])), [[2.0, 0.0]])


def test_nan_wheel_command_keeps_the_pose_finite():
    """A controller that outputs NaN on the wheels for a whole episode leaves every pose finite (and the
    robots where they started, since the wheels rest)."""
    from swarm2d.config import load_experiment
    from swarm2d.seeding import SeedTree
    from swarm2d.world import World, WorldRngs

    exp = load_experiment("quick_communication")
    stimuli = {s.name: {"n": s.n, "sensor": s.sensor} for s in exp.topology.stimuli}
    world = World(exp.world, stimuli, backend="kinematic", noise=False)
    n = exp.world.n_robots

    class NaNController:
        def reset(self):
            pass

        def step(self, obs):
            return {"joint_velocity_actuator": np.full((n, 2), np.nan),
                    "wireless_transmitter": np.zeros((n, 1))}

    seed = SeedTree(3).trial_seeds(0, 1)[0]
    from swarm2d.seeding import rng_from_seed
    rngs = WorldRngs(init=rng_from_seed(seed, "init"), sensors=rng_from_seed(seed, "sensor_noise"),
                     medium=rng_from_seed(seed, "medium"), actuators=rng_from_seed(seed, "actuator_noise"))
    ctrl = NaNController()
    start = world.reset(rngs, controller=ctrl)
    p0 = np.array(start.poses)
    for _ in range(20):
        rec = world.tick(ctrl)
    poses = np.asarray(rec.state.poses)
    assert np.all(np.isfinite(poses))
    np.testing.assert_allclose(poses[:, :2], p0[:, :2], atol=1e-12)


def test_there_are_at_least_200_distinct_bad_inputs():
    n = (len(ARGS) + len(SETS) + 4 + len(FILES) + 1 + len(RUN_CONFIGS) + 4 + len(CKPTS) + 6 + len(GENOMES)
         + 6 * 3 + 5 + len(ES_GENOMES) + 1 + 6 + 1)
    assert n >= 200, n


def test_disk_full_on_a_real_tiny_tmpfs(tmp_path, capsys):
    """The same on a real full disk: a 200 kB tmpfs holds config.json, best_genome.json and the first
    checkpoint (~120 kB) but not the second (needs root to mount; skipped otherwise)."""
    import os
    import subprocess
    mnt = tmp_path / "tiny"
    mnt.mkdir()
    if os.geteuid() != 0 or subprocess.run(["mount", "-t", "tmpfs", "-o", "size=200k", "tmpfs", str(mnt)],
                                           capture_output=True).returncode != 0:
        pytest.skip("cannot mount a tmpfs here")
    try:
        run = mnt / "run"
        code, err = call(capsys, ["evolve", "quick_communication", *TINY, "--generations", "4", "--out", run])
        line = one_line(code, err, "ckpt_g000002.json", "No space left on device", "ckpt_g000001.json",
                        "resume with -r")
        assert sorted(p.name for p in (run / "checkpoints").iterdir()) == ["ckpt_g000001.json"]
        assert not list(run.glob("**/.*.tmp"))
        from swarm2d.runfiles import load_checkpoint
        assert load_checkpoint(run / "checkpoints" / "ckpt_g000001.json")["generation"] == 1
        assert "last good checkpoint" in line
    finally:
        if subprocess.run(["umount", str(mnt)], capture_output=True).returncode != 0:
            subprocess.run(["umount", "-l", str(mnt)], capture_output=True)  # busy: detach lazily
