"""Checkpoints (atomic, validated, never overwritten) and bit-for-bit resume, kill -9 included."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from neuro.strategy import make_strategy
from swarm2d.checkpoint import CheckpointError, config_hash
from swarm2d.evolution import WALL_CLOCK_KEYS, run, strip_wall_clock
from swarm2d.runfiles import CheckpointManager, load_checkpoint, save_checkpoint
from swarm2d.seeding import SeedTree
from tests.evolution import run_script
from tests.evolution.problems import raising_episode, sphere_episode

REPO = Path(__file__).resolve().parents[2]


def _uninterrupted(n_gen):
    return run(run_script.new_strategy(), sphere_episode, n_gen, seed_tree=SeedTree(77), **{
        k: v for k, v in run_script.SETTINGS.items() if k not in ("every", "keep")})


def _ckpts(d):
    return sorted(Path(d).glob("ckpt_g*.json"))


def test_kill_9_mid_run_then_resume_equals_uninterrupted(tmp_path):
    n_gen = 40
    proc = subprocess.Popen([sys.executable, "-m", "tests.evolution.run_script", str(tmp_path), str(n_gen)],
                            cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    deadline = time.monotonic() + 60
    while len(_ckpts(tmp_path)) < 2 and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.02)
    proc.send_signal(signal.SIGKILL)
    _, err = proc.communicate(timeout=30)
    assert proc.returncode == -signal.SIGKILL, err.decode()
    files = _ckpts(tmp_path)
    assert files, err.decode()
    killed_at = load_checkpoint(files[-1])["generation"]
    assert 2 <= killed_at < n_gen  # really mid-run
    resumed = run(run_script.new_strategy(), sphere_episode, n_gen, seed_tree=SeedTree(77),
                  checkpoint_dir=tmp_path, resume=True, **run_script.SETTINGS)
    assert resumed.resumed_from == killed_at
    reference = _uninterrupted(n_gen)
    assert len(resumed.history) == n_gen
    assert strip_wall_clock(resumed.history) == strip_wall_clock(reference.history)
    assert resumed.best_fitness == reference.best_fitness
    np.testing.assert_array_equal(resumed.best_genome, reference.best_genome)
    assert resumed.strategy.state_dict() == reference.strategy.state_dict()
    assert reference.history[-1]["mean"] > -0.05 > -0.3 > reference.history[0]["best"]  # it did optimise
    assert len(_ckpts(tmp_path)) == 3  # keep=3
    assert not list(tmp_path.glob(".*.tmp"))


@pytest.mark.parametrize("name", ["GA", "XNES", "SNES"])
def test_resume_in_process_each_strategy(tmp_path, name):
    def go(n, **kw):
        return run(make_strategy(name, dim=5, pop_size=10), sphere_episode, n, trials=3, seed_tree=5, **kw)
    go(7, checkpoint_dir=tmp_path, every=3)  # checkpoints after 3, 6, 7 generations
    assert [p.name for p in _ckpts(tmp_path)] == [f"ckpt_g00000{g}.json" for g in (3, 6, 7)]
    resumed = go(15, checkpoint_dir=tmp_path, every=3, resume=True)
    assert resumed.resumed_from == 7
    assert strip_wall_clock(resumed.history) == strip_wall_clock(go(15).history)
    rec = resumed.history[-1]
    assert set(WALL_CLOCK_KEYS) <= set(rec) and rec["evaluations"] == 15 * 10 * 3


def test_ctrl_c_writes_a_checkpoint_and_resume_matches(tmp_path):
    def stop_at_5(rec):
        if rec["generation"] == 5:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run(make_strategy("SNES", dim=4), sphere_episode, 12, seed_tree=9, checkpoint_dir=tmp_path, every=100,
            progress=stop_at_5)
    assert [p.name for p in _ckpts(tmp_path)] == ["ckpt_g000006.json"]
    resumed = run(make_strategy("SNES", dim=4), sphere_episode, 12, seed_tree=9, checkpoint_dir=tmp_path,
                  every=100, resume=True)
    fresh = run(make_strategy("SNES", dim=4), sphere_episode, 12, seed_tree=9)
    assert strip_wall_clock(resumed.history) == strip_wall_clock(fresh.history)


def test_ctrl_c_after_the_rename_of_a_checkpoint_does_not_write_it_twice(tmp_path, monkeypatch):
    """A KeyboardInterrupt inside CheckpointManager.save after the file is complete (here: in prune; in a
    run, a SIGINT that reached the process on an executor thread): Ctrl-C propagates, not
    "already exists", and the file on disk is the checkpoint of the generation just completed."""
    real = CheckpointManager.prune
    calls = []

    def prune_then_interrupt(self):
        real(self)
        calls.append(1)
        if len(calls) == 3:
            raise KeyboardInterrupt

    monkeypatch.setattr(CheckpointManager, "prune", prune_then_interrupt)
    with pytest.raises(KeyboardInterrupt):
        run(make_strategy("SNES", dim=4), sphere_episode, 12, seed_tree=9, checkpoint_dir=tmp_path, every=1)
    assert [p.name for p in _ckpts(tmp_path)] == [f"ckpt_g00000{g}.json" for g in (1, 2, 3)]
    assert load_checkpoint(_ckpts(tmp_path)[-1])["generation"] == 3


def test_failed_genomes_recorded_and_run_goes_on():
    hist = run(make_strategy("GA", dim=3, pop_size=12, sigma_mutation=0.6, p_mutation=1.0, bounds="clip"),
               _half_negative_episode, 4, seed_tree=1).history
    assert sum(r["n_failed"] for r in hist) > 0
    assert all(np.isfinite(r["best"]) for r in hist)


def _half_negative_episode(genome, seeds):
    return raising_episode(np.asarray(genome) - 0.5, seeds)  # raises when genome[0] < 0.5


def _write_run(tmp_path):
    run(make_strategy("SNES", dim=3), sphere_episode, 4, seed_tree=3, checkpoint_dir=tmp_path, every=2,
        config={"a": 1})
    return _ckpts(tmp_path)[-1]


def test_corrupted_checkpoint_is_an_error_and_untouched(tmp_path):
    path = _write_run(tmp_path)
    text = path.read_bytes()
    path.write_bytes(text[: len(text) // 2])  # truncated
    before = path.read_bytes()
    with pytest.raises(CheckpointError) as exc:
        run(make_strategy("SNES", dim=3), sphere_episode, 8, seed_tree=3, checkpoint_dir=tmp_path, every=2,
            config={"a": 1}, resume=True)
    msg = str(exc.value)
    assert "\n" not in msg and str(path) in msg and "invalid JSON" in msg
    assert path.read_bytes() == before
    assert [p.name for p in _ckpts(tmp_path)] == ["ckpt_g000002.json", "ckpt_g000004.json"]


def test_edited_payload_fails_checksum(tmp_path):
    path = _write_run(tmp_path)
    doc = json.loads(path.read_text())
    doc["payload"]["history"][0]["best"] = 0.0  # valid JSON, wrong content
    path.write_text(json.dumps(doc))
    before = path.read_bytes()
    with pytest.raises(CheckpointError, match="sha256"):
        load_checkpoint(path)
    assert path.read_bytes() == before


def test_mismatching_config_is_an_error_and_untouched(tmp_path):
    path = _write_run(tmp_path)
    before = path.read_bytes()
    with pytest.raises(CheckpointError, match=r"different configuration") as exc:
        run(make_strategy("SNES", dim=3), sphere_episode, 8, seed_tree=3, checkpoint_dir=tmp_path, every=2,
            config={"a": 2}, resume=True)
    assert str(path) in str(exc.value) and "\n" not in str(exc.value)
    with pytest.raises(CheckpointError, match="different configuration"):  # another seed is another run
        run(make_strategy("SNES", dim=3), sphere_episode, 8, seed_tree=4, checkpoint_dir=tmp_path,
            config={"a": 1}, resume=True)
    assert path.read_bytes() == before


def test_fresh_run_refuses_a_directory_with_checkpoints(tmp_path):
    path = _write_run(tmp_path)
    before = path.read_bytes()
    with pytest.raises(CheckpointError, match="resume=True"):
        run(make_strategy("SNES", dim=3), sphere_episode, 4, seed_tree=3, checkpoint_dir=tmp_path,
            config={"a": 1})
    assert path.read_bytes() == before


def test_save_load_exact_and_atomic(tmp_path, monkeypatch):
    payload = {"x": np.array([0.1, -0.0, np.inf, np.nan, 1e-310]), "n": np.arange(3, dtype=np.int64),
               "f": float("-inf"), "s": "text", "nested": [{"b": True}]}
    h = config_hash({"cfg": 1})
    p = save_checkpoint(tmp_path / "c.json", payload, generation=3, config_hash=h)
    back = load_checkpoint(p, config_hash=h)
    assert back["generation"] == 3
    x = back["payload"]["x"]
    assert x[[0, 1, 2, 4]].tobytes() == payload["x"][[0, 1, 2, 4]].tobytes() and np.isnan(x[3])
    assert np.signbit(x[1]) and back["payload"]["n"].dtype == np.int64 and back["payload"]["f"] == -np.inf
    # A crash during the write leaves the previous file intact and no temporary file behind.
    before = p.read_bytes()

    def boom(src, dst):
        raise OSError("disk full")

    monkeypatch.setattr(os, "replace", boom)
    with pytest.raises(OSError):
        save_checkpoint(p, {"other": 1}, generation=4, config_hash=h)
    assert p.read_bytes() == before and list(tmp_path.iterdir()) == [p]


def test_manager_keeps_last_n_and_never_overwrites(tmp_path):
    m = CheckpointManager(tmp_path, config_hash="h", every=2, keep=2)
    for g in (2, 4, 6):
        m.save(g, {"g": g})
    assert [g for g, _ in m.list()] == [4, 6]
    assert m.due(8) and not m.due(7)
    with pytest.raises(CheckpointError, match="never overwritten"):
        m.save(6, {"g": 0})
    assert m.load_latest()["payload"] == {"g": 6}
    (tmp_path / "notes.txt").write_text('{"x": 1}')
    (tmp_path / "garbage.json").write_text("{")
    with pytest.raises(CheckpointError, match="not a swarm2d checkpoint"):
        load_checkpoint(tmp_path / "notes.txt")
    with pytest.raises(CheckpointError, match="invalid JSON"):
        load_checkpoint(tmp_path / "garbage.json")
    assert [g for g, _ in m.list()] == [4, 6]


def test_max_time_ends_the_run_checkpointed_and_a_larger_budget_resumes_it(tmp_path, monkeypatch):
    # a clock that advances 1 s per reading: every generation takes exactly 1 s of wall time
    import swarm2d.evolution as ev
    ticks = iter(range(10**6))
    monkeypatch.setattr(ev.time, "perf_counter", lambda: float(next(ticks)))

    def go(n, **kw):
        return run(make_strategy("SNES", dim=4), sphere_episode, n, seed_tree=3, checkpoint_dir=tmp_path,
                   every=100, **kw)
    first = go(20, max_time=4.0)  # 4 generations reach the 4 s budget
    assert first.out_of_time and first.generations == 4
    assert [p.name for p in _ckpts(tmp_path)] == ["ckpt_g000004.json"]
    again = go(20, max_time=4.0, resume=True)  # the budget is spent: no generation
    assert again.generations == 4 and again.out_of_time and again.best_genome is not None
    rest = go(20, max_time=100.0, resume=True)  # a larger budget: to the end
    assert rest.generations == 20 and not rest.out_of_time
    fresh = run(make_strategy("SNES", dim=4), sphere_episode, 20, seed_tree=3)
    assert strip_wall_clock(rest.history) == strip_wall_clock(fresh.history)
    with pytest.raises(ValueError, match="max_time must be > 0"):
        go(20, max_time=0.0, resume=True)
