"""Config files: JSON errors name line and column, overrides, bundled experiment names, JSON type names."""

import json

import pytest

from swarm2d.cli import main
from swarm2d.config import (
    apply_override,
    load_experiment,
    load_raw,
    read_json,
    resolve_config_path,
    type_name,
)
from swarm2d.errors import ConfigError


def test_overrides_parse_json_values_and_index_lists():
    cfg = {"a": {"b": [1, 2, 3], "c": "x"}}
    apply_override(cfg, "a.b.1=20")
    apply_override(cfg, "a.c=hello")
    apply_override(cfg, 'a.d={"k": true}')
    assert cfg == {"a": {"b": [1, 20, 3], "c": "hello", "d": {"k": True}}}
    with pytest.raises(ConfigError, match="a.b.7: index 7 out of range"):
        apply_override(cfg, "a.b.7=1")


def test_override_errors_name_the_path():
    cfg = {"a": {"b": [1, 2]}, "s": "x"}
    with pytest.raises(ConfigError) as err:
        apply_override(cfg, "a.bb.d=1")
    assert str(err.value) == "a.bb: --set names a missing section (did you mean 'b'?)"
    with pytest.raises(ConfigError) as err:
        apply_override(cfg, "zz.d=1")
    assert str(err.value) == "zz: --set names a missing section (expected one of: a, s)"
    with pytest.raises(ConfigError) as err:
        apply_override(cfg, "s.k=1")
    assert str(err.value) == "s.k: --set cannot assign inside a string"
    with pytest.raises(ConfigError) as err:
        apply_override(cfg, "a.b.x=1")
    assert str(err.value) == "a.b.x: expected a list index, got 'x'"
    with pytest.raises(ConfigError) as err:
        apply_override(cfg, "a.b")
    assert str(err.value) == "--set: expected path=value, got 'a.b'"


def test_unknown_config_name_suggests_a_bundled_one():
    with pytest.raises(ConfigError) as err:
        resolve_config_path("quick_comunication")
    assert str(err.value) == ("config: no config file 'quick_comunication' "
                              "(did you mean 'quick_communication'?)")


def test_json_syntax_error_names_line_and_column(tmp_path, capsys):
    path = tmp_path / "bad.json"
    path.write_text('{\n  "topology": {},\n  "algorithm": {,\n}')
    assert main(["evolve", str(path)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "line 3 column" in err and "invalid JSON" in err


def test_read_json_names_the_file(tmp_path):
    path = tmp_path / "x.json"
    path.write_text('{"a": [1, 2,]}')
    with pytest.raises(ConfigError) as err:
        read_json(path)
    assert str(err.value) == f"{path}: line 1 column 13: invalid JSON: Expecting value"
    path.write_text(json.dumps({"a": 1}))
    assert read_json(path) == {"a": 1}


@pytest.mark.parametrize("value, name", [({}, "an object"), ([], "a list"), ("x", "a string"),
                                         (True, "a boolean"), (3, "an integer"), (2.5, "a number"),
                                         (None, "null")])
def test_type_name_is_the_json_name(value, name):
    assert type_name(value) == name


def test_a_run_directorys_config_reads_as_its_experiment(tmp_path, capsys):
    """A run's config.json (``{"seed", "experiment"}``, written by evolve) is taken where a config is:
    its experiment, overridden as usual, named after the run directory; errors name ``experiment.``."""
    import dataclasses
    raw, _path = load_raw("quick_communication")
    run = tmp_path / "my_run"
    run.mkdir()
    path = run / "config.json"
    path.write_text(json.dumps({"seed": 7, "experiment": raw, "init_from": None}))
    sets = ["algorithm.population_size=12"]
    ex = load_experiment(str(path), sets)
    ref = load_experiment("quick_communication", sets)
    assert ex.name == "my_run" and ex.source == str(path) and ex.algorithm.population_size == 12
    assert dataclasses.replace(ex, name="x", source="y") == dataclasses.replace(ref, name="x", source="y")
    with pytest.raises(ConfigError) as err:
        load_experiment(str(path), ["algorithm.population_size=0"])
    assert str(err.value).startswith(f"{path}: experiment.algorithm.population_size: expected an integer")
    with pytest.raises(ConfigError) as err:
        load_experiment(str(path), ["world.objects.robotA.num_instance=3"])
    assert str(err.value) == (f"{path}: experiment.world.objects.robotA.num_instance: unknown key "
                              "(did you mean 'num_instances'?)")
    # a file with other keys besides is no run file: read as an experiment config (and refused as one)
    path.write_text(json.dumps({"seed": 7, "experiment": raw, "world": {}}))
    with pytest.raises(ConfigError) as err:
        load_experiment(str(path))
    assert "seed: unknown key" in str(err.value)
    # evolve -r names its own conflict first, whatever the config file
    path.write_text(json.dumps({"seed": 7, "experiment": raw}))
    assert main(["evolve", str(path), "-r", "--backend", "numba2d", "--out", str(run)]) == 2
    err = capsys.readouterr().err.strip()
    assert err == ("swarm2d: error: -r resumes the run's saved config (config.json); --set, --backend and "
                   "--clamp cannot change it (start a new run with --out instead)")
