"""swarm2d.runfiles: the one atomic writer (exact bytes, fsync of the file and the directory, nothing left on
failure), the CSV and JSON forms, history.csv's column order and round trip, genome files, the directory
layout. (Checkpoint files: tests/evolution/test_checkpoint_resume.py.)"""

from __future__ import annotations

import errno
import math
import os
from pathlib import Path

import numpy as np
import pytest

from swarm2d import runfiles as rf


def test_write_text_atomic_writes_exact_bytes_and_fsyncs_file_and_directory(tmp_path, monkeypatch):
    synced = []
    real_fsync = os.fsync

    def fsync(fd):
        synced.append(os.path.basename(os.readlink(f"/proc/self/fd/{fd}")) if os.path.exists("/proc/self")
                      else fd)
        real_fsync(fd)

    monkeypatch.setattr(os, "fsync", fsync)
    path = tmp_path / "a.txt"
    text = "line 1\r\nline 2\n\u00e9\n"
    assert rf.write_text_atomic(path, text) == path
    assert path.read_bytes() == text.encode("utf-8")  # verbatim: no newline translation
    if os.path.exists("/proc/self"):
        assert synced == [f".a.txt.{os.getpid()}.tmp", tmp_path.name]  # the data, then the rename
    else:
        assert len(synced) == 2
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.txt"]


def test_a_failed_write_names_the_file_keeps_the_old_one_and_leaves_no_temporary(tmp_path, monkeypatch):
    path = tmp_path / "best_genome.json"
    rf.write_json_atomic(path, {"old": 1})
    before = path.read_bytes()

    def full(fd):
        raise OSError(errno.ENOSPC, "No space left on device")  # as a failed fsync: no file name

    monkeypatch.setattr(os, "fsync", full)
    with pytest.raises(OSError) as info:
        rf.write_json_atomic(path, {"new": 2})
    assert info.value.errno == errno.ENOSPC and info.value.filename == str(path)
    assert path.read_bytes() == before
    assert [p.name for p in tmp_path.iterdir()] == ["best_genome.json"]


def test_json_and_csv_forms(tmp_path):
    p = rf.write_json_atomic(tmp_path / "c.json", {"b": [1, 2], "a": None})
    assert p.read_text() == '{\n "b": [\n  1,\n  2\n ],\n "a": null\n}\n'  # indent 1, key order kept
    rows = rf.write_csv_atomic(tmp_path / "r.csv", ["trial", "x"], [[0, "1.5"], [1, 'a,"b"']])
    assert rows.read_bytes() == b'trial,x\r\n0,1.5\r\n1,"a,""b"""\r\n'
    dicts = rf.write_csv_atomic(tmp_path / "d.csv", ["x", "y"], [{"x": 1, "y": 2.5}])
    assert dicts.read_bytes() == b"x,y\r\n1,2.5\r\n"


def test_history_csv_column_order_and_round_trip(tmp_path):
    # records restored from a checkpoint come back with sorted keys; the file keeps HISTORY_FIELDS order,
    # then other keys in first-seen order
    hist = [{"best": 0.5, "extra": 7, "generation": 0, "mean": math.nan},
            {"generation": 1, "best": 0.75, "mean": 0.25, "extra": 8, "late": 1}]
    path = rf.write_history_csv(tmp_path / rf.HISTORY_FILE, hist)
    lines = path.read_text().splitlines()
    assert lines[0] == "generation,best,mean,extra,late"
    assert lines[1] == "0,0.5,nan,7,"
    back = rf.read_history_csv(path)
    assert [r["generation"] for r in back] == [0.0, 1.0] and back[1]["late"] == 1.0
    assert math.isnan(back[0]["mean"]) and math.isnan(back[0]["late"])  # "nan" and an empty cell
    assert rf.read_history_csv(tmp_path / "missing.csv") == []


def test_run_dir_layout_newest_checkpoint_and_stale_temporaries(tmp_path):
    d = rf.RunDir(tmp_path / "run")
    assert (d.config.name, d.history.name, d.best_genome.name, d.log.name, d.checkpoints.name) == (
        "config.json", "history.csv", "best_genome.json", "log.txt", "checkpoints")
    assert rf.default_run_dir("qc") == Path("runs") / "qc"
    d.path.mkdir()
    assert d.newest_checkpoint() is None and not d.holds_checkpoints()
    m = rf.CheckpointManager(d.checkpoints, config_hash="h", keep=5)
    for g in (1, 2, 10):
        m.save(g, {"g": g})
    assert d.newest_checkpoint() == (10, d.checkpoints / "ckpt_g000010.json") and d.holds_checkpoints()
    stale = [d.path / ".history.csv.99.tmp", d.checkpoints / ".ckpt_g000011.json.99.tmp"]
    for p in stale:
        p.write_text("partial")
    d.remove_stale_temporaries()
    assert not any(p.exists() for p in stale) and [g for g, _ in m.list()] == [1, 2, 10]
    d.write_config(3, {"algorithm": {}})
    assert d.config.read_text() == '{\n "seed": 3,\n "experiment": {\n  "algorithm": {}\n }\n}\n'


def test_genome_file_round_trip_and_missing_files(tmp_path):
    from neuro.strategy import encode_state
    from swarm2d.config import load_experiment
    from swarm2d.evolution import make_experiment_strategy
    exp = load_experiment("quick_communication")
    strategy = make_experiment_strategy(exp)
    genome = strategy.ask(np.random.default_rng(0))[0]
    run = tmp_path / "run"
    run.mkdir()
    rf.save_genome(rf.RunDir(run).best_genome, exp, strategy.name, genome, -math.inf, 4)
    experiment, back, info = rf.load_genome(str(run))
    assert encode_state(back) == encode_state(genome)
    assert (info["format"], info["strategy"], info["fitness"], info["generation"]) == (
        rf.GENOME_FORMAT, strategy.name, None, 4)  # a non-finite fitness is null (strict JSON)
    assert experiment.raw == exp.raw
    with pytest.raises(rf.RunFileError, match="no best_genome.json in this run directory"):
        rf.load_genome(str(tmp_path))
    with pytest.raises(rf.RunFileError, match="no such run directory or genome file"):
        rf.load_genome(str(tmp_path / "nope"))
