"""Config loading: Appendix A loads unchanged; broken configs give one-line errors and exit code 2."""

import copy
import json
from dataclasses import replace
from pathlib import Path

import pytest

from swarm2d.cli import main
from swarm2d.config import Experiment, load_experiment, resolve_config_path
from swarm2d.errors import ConfigError

DATA = Path(__file__).resolve().parent.parent / "data"
APPENDIX_A = DATA / "appendix_a.json"


def test_appendix_a_loads_unchanged():
    raw = json.loads(APPENDIX_A.read_text())
    ex = load_experiment(str(APPENDIX_A))
    assert ex.raw == raw  # nothing rewritten
    assert ex.world.engine == "3D"
    assert ex.topology.n_inputs == 19 and ex.topology.n_neurons == 10
    assert [s.sensor for s in ex.topology.stimuli] == [
        "yellow_light_sensor", "red_light_sensor", "distance_sensor3D", "color_sensor", "ground_sensor",
        "object_grasped_sensor", "task_sensor"]
    assert ex.algorithm.name == "NEAT" and ex.algorithm.population_size == 300
    assert ex.algorithm.populations["p1"].max_vals == (4, 3, 1.2, 2)
    assert ex.world.n_robots == 3 and ex.world.n_cubes == 2


@pytest.mark.parametrize("name", ["task_switching", "communication", "quick_task_switching",
                                  "quick_communication", "quick_task_switching_snes"])
def test_bundled_experiments_load_by_name(name):
    ex = load_experiment(name)
    assert ex.name == name
    assert resolve_config_path(name).name == f"{name}.json"


def test_the_snes_quick_variant_changes_only_the_strategy_the_learning_rule_and_the_wheels():
    """quick_task_switching_snes is quick_task_switching's world and network evolved by SNES with learning
    off, its 2D wheels spinning up as pybullet3d's (docs/evolution.md section 6, the nineteenth study):
    the same task, so its figures compare."""
    neat, snes = load_experiment("quick_task_switching"), load_experiment("quick_task_switching_snes")
    spin = {"wheel_acceleration": 180.0}
    assert snes.world == replace(neat.world, physics={"numba2d": spin, "pymunk2d": spin})
    learning_off = replace(neat.topology.learning_rule, rule="none")
    assert snes.topology == replace(neat.topology, learning_rule=learning_off)
    a, b = neat.algorithm, snes.algorithm
    assert (b.name, b.population_size, b.generations) == ("SNES", 40, 1500)
    assert (b.evaluation_steps, b.num_evaluations, b.fitness_function, b.evaluation) == (
        a.evaluation_steps, a.num_evaluations, a.fitness_function, a.evaluation)
    p, q = a.populations["p1"], b.populations["p1"]
    assert q.objects == p.objects[:4] and "learning_rule:params:all" not in q.objects
    assert (q.min_vals, q.max_vals, dict(q.params)) == (p.min_vals[:4], p.max_vals[:4], {"sigma": 0.1})


def test_communication_informs_only_robot_zero():
    ex = load_experiment("communication")
    assert ex.informed.tolist() == [True, False, False, False]
    assert ex.topology.n_inputs == 17 and ex.topology.n_neurons == 13


def _set(path, value):
    def mutate(cfg):
        node = cfg
        keys = path.split(".")
        for k in keys[:-1]:
            node = node[int(k)] if isinstance(node, list) else node[k]
        node[keys[-1]] = value
    return mutate


def _delete(path):
    def mutate(cfg):
        node = cfg
        keys = path.split(".")
        for k in keys[:-1]:
            node = node[k]
        del node[keys[-1]]
    return mutate


ROBOT = "world.objects.robotA"
BROKEN = [
    ("unknown top-level key", _set("algorithmm", {}), "algorithmm: unknown key (did you mean 'algorithm'?)"),
    ("missing world", _delete("world"), "world: missing required key"),
    ("negative population", _set("algorithm.population_size", -3), "algorithm.population_size"),
    ("population as string", _set("algorithm.population_size", "300"), "expected an integer"),
    ("zero trials", _set("algorithm.num_evaluations", 0), "algorithm.num_evaluations"),
    ("unknown strategy", _set("algorithm.name", "NEET"), "did you mean 'NEAT'"),
    ("unknown fitness", _set("algorithm.fitness_function", "task_swiching"), "did you mean 'task_switching'"),
    ("min > max", _set("algorithm.populations.p1.min_vals", [5, -3, -0.9, -2]), "min 5 must be < max 4"),
    ("bounds length", _set("algorithm.populations.p1.max_vals", [4, 3]), "expected a list of 4 numbers"),
    ("unknown query", _set("algorithm.populations.p1.objects",
                           ["synapses:weights:all", "neurons:bias:all", "neurons:taus:all",
                            "learning_rule:params:all"]), "objects[2]: unknown query"),
    ("probability > 1", _set("algorithm.populations.p1.params.p_conn_mut", 1.5), "p_conn_mut"),
    ("unknown NEAT param", _set("algorithm.populations.p1.params.p_conn_mutt", 0.1), "did you mean"),
    ("synapse to a missing ensemble", _set("topology.synapses.H-MOT.post", "OUT_MOTT"), "OUT_MOTT"),
    ("stimulus of a missing sensor", _set("topology.stimuli.I1.sensor", "blue_light_sensor"),
     "has no sensor 'blue_light_sensor'"),
    ("stimulus width", _set("topology.stimuli.I1.n", 3), "topology.stimuli.I1"),
    ("negative robot count", _set(f"{ROBOT}.num_instances", -1), "num_instances"),
    ("unknown object type", _set("world.objects.cube_blue.type", "cubee"), "did you mean 'cube'"),
    ("unknown initializer", _set("world.objects.cube_blue.initializers.positions.name", "uniform"),
     "initializers.positions.name"),
    ("unknown sensor key", _set(f"{ROBOT}.sensors.color_sensor.rang", 3), "did you mean 'range'"),
    ("negative sensor range", _set(f"{ROBOT}.sensors.distance_sensor3D.range", -3), "range"),
    ("output to a missing actuator", _set("topology.outputs.outD.actuator", "gripper"), "outD"),
    ("wrong type for width", _set("world.width", "ten"), "world.width"),
    ("scheduler steps disagree", _set("algorithm.evaluation_steps", 100), "total_timesteps"),
    ("evolvable object", _set("algorithm.evolvable_object", "robotB"), "algorithm.evolvable_object"),
    ("bad decoding scheme", _set("topology.decoding.outD.scheme", "Softmax"), "topology.decoding.outD"),
]


@pytest.mark.parametrize("label, mutate, expected", BROKEN, ids=[b[0] for b in BROKEN])
def test_broken_config_is_one_line_and_exit_code_2(tmp_path, capsys, label, mutate, expected):
    cfg = json.loads(APPENDIX_A.read_text())
    mutate(cfg)
    path = tmp_path / "broken.json"
    path.write_text(json.dumps(cfg))
    rc = main(["evolve", str(path), "--out", str(tmp_path / "run")])
    err = capsys.readouterr().err
    assert rc == 2, label
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert "Traceback" not in err
    assert expected in lines[0], lines[0]
    assert not (tmp_path / "run").exists()  # nothing written before validation passed


def test_bad_override_and_bad_argument(capsys):
    assert main(["evolve", "quick_communication", "--set", "algorithm.population_sizee"]) == 2
    assert "expected path=value" in capsys.readouterr().err
    assert main(["evolve"]) == 2  # argparse's exit becomes main()'s return value
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "required" in err


def test_experiment_from_dict_reports_source_file():
    cfg = json.loads(APPENDIX_A.read_text())
    cfg = copy.deepcopy(cfg)
    cfg["algorithm"]["generations"] = 0
    with pytest.raises(ConfigError) as info:
        Experiment.from_dict(cfg, source="x.json")
    assert str(info.value).startswith("x.json: algorithm.generations")


def test_bundled_configs_and_appendix_a_follow_the_json_schema():
    jsonschema = pytest.importorskip("jsonschema")
    from swarm2d.config import EXPERIMENTS_DIR
    schema = json.loads((EXPERIMENTS_DIR / "schema.json").read_text())
    jsonschema.Draft7Validator.check_schema(schema)
    for path in [*sorted(EXPERIMENTS_DIR.glob("*.json")), APPENDIX_A]:
        if path.name == "schema.json":
            continue
        jsonschema.validate(json.loads(path.read_text()), schema)
    broken = json.loads(APPENDIX_A.read_text())
    broken["algorithm"]["population_size"] = -3
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate(broken, schema)
    told = json.loads((EXPERIMENTS_DIR / "communication.json").read_text())
    pert = {"affected_robots": [1], "stimuli": "IR_receiver", "replace_value": "task"}
    told["world"]["objects"]["robotA"]["perturbations"]["stimuli_inhibition"] = [pert]
    jsonschema.validate(told, schema)  # replace_value: a number or "task"
    pert["replace_value"] = "tasks"
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate(told, schema)


def test_fitness_requirements_are_data_on_the_registry():
    from swarm2d.config import check_fitness_objects
    from swarm2d.fitness import FITNESS_FUNCTIONS, FitnessEntry, TaskSwitchingFitness
    assert FITNESS_FUNCTIONS["task_switching"].light_colors == ("red", "yellow")
    assert FITNESS_FUNCTIONS["task_switching"].object_types == ("cube", "ground_area")
    comm = FITNESS_FUNCTIONS["communication"]
    assert comm.light_colors == ("red", "yellow") and comm.object_types == () and comm.scheduler
    assert all(isinstance(e, FitnessEntry) and isinstance(e.make(), TaskSwitchingFitness)
               for e in FITNESS_FUNCTIONS.values())
    world = load_experiment("quick_task_switching").world
    check_fitness_objects("task_switching", world)  # the bundled world has all it needs
    lights = tuple(g for g in world.lights if g.color != "yellow")
    for name, w, text in [
        ("task_switching", replace(world, lights=lights), "needs light_source objects of colour yellow"),
        ("communication", replace(world, lights=()), "needs light_source objects of colour red, yellow"),
        ("task_switching", replace(world, cubes=()), "needs cube and ground_area objects"),
        ("task_switching", replace(world, grounds=()), "needs cube and ground_area objects"),
        ("light_switching", replace(world, scheduler=None), "needs a task_scheduler object"),
    ]:
        with pytest.raises(ConfigError) as err:
            check_fitness_objects(name, w)
        assert str(err.value) == f"world.objects: fitness function {name!r} {text}"
