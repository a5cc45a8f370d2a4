"""Config files: JSON errors name line and column, overrides, bundled experiment names, JSON type names."""

import json

import pytest

from swarm2d.cli import main
from swarm2d.config import apply_override, read_json, resolve_config_path, type_name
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
