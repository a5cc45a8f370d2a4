"""The bundled experiments are package data: found through importlib.resources from any directory.

(.ci/run builds the wheel, installs it into a fresh virtual environment outside the checkout and runs
``evolve``, ``eval`` and ``analyze`` there; these tests check the mechanism in the test process.)
"""

from __future__ import annotations

import configparser
import json
from importlib.resources import files
from pathlib import Path

import pytest

import swarm2d
from swarm2d.cli import main
from swarm2d.config import EXPERIMENTS_DIR, bundled_experiments, resolve_config_path

REPO = Path(__file__).resolve().parents[2]
NAMES = ["communication", "quick_communication", "quick_task_switching", "quick_task_switching_snes",
         "task_switching"]


@pytest.mark.parametrize("name", NAMES)
def test_bundled_names_resolve_through_the_package_resources_from_any_directory(name, tmp_path,
                                                                                monkeypatch):
    monkeypatch.chdir(tmp_path)
    resource = files("swarm2d") / "experiments" / f"{name}.json"
    path = resolve_config_path(name)
    assert path == Path(str(resource))
    assert path.parent == EXPERIMENTS_DIR == Path(swarm2d.__file__).parent / "experiments"
    assert path.parent.parent.name == "swarm2d"  # inside the package, not the checkout's experiments/
    assert json.loads(resource.read_text(encoding="utf-8"))["algorithm"]["fitness_function"] in (
        "communication", "task_switching")


def test_the_top_level_experiments_folder_is_the_source_of_truth():
    pkg = Path(swarm2d.__file__).parent / "experiments"
    if (REPO / "experiments").is_dir():  # a checkout: the package's folder is the top-level one
        assert pkg.resolve() == (REPO / "experiments").resolve()
    names = {p.name for p in pkg.glob("*.json")}
    assert {f"{n}.json" for n in NAMES} | {"schema.json"} <= names


def test_setup_cfg_ships_the_experiments_and_the_rl_extra():
    cfg = configparser.ConfigParser()
    cfg.read(REPO / "setup.cfg")
    assert cfg["options"]["packages"] == "find_namespace:"  # the data folders are packages
    assert "*.json" in cfg["options.package_data"]["swarm2d.experiments"]
    assert cfg["options.package_data"]["backends.data"] == "*"
    assert cfg["metadata"]["version"] == "attr: swarm2d.__version__"
    assert {"pettingzoo>=1.24", "gymnasium>=0.29"} <= set(cfg["options.extras_require"]["rl"].split())


def test_experiments_command_lists_each_bundled_config_with_its_description(capsys):
    assert main(["experiments"]) == 0
    lines = capsys.readouterr().out.splitlines()
    found = bundled_experiments()
    assert [line.split()[0] for line in lines] == sorted(found) and set(NAMES) <= set(found)
    width = max(map(len, found))
    for line, name in zip(lines, sorted(found), strict=True):
        first = found[name].split("; ")[0].split(". ")[0].rstrip(".")
        assert found[name]  # every bundled config has a description
        assert line[width + 2:].rstrip(".") == (first if len(first) <= 100 else first[:97].rstrip())


def test_version(capsys):
    assert main(["--version"]) == 0          # main() returns argparse's exit code (the error boundary)
    assert capsys.readouterr().out.strip() == f"swarm2d {swarm2d.__version__}"
