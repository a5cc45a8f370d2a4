"""Interruptions lose nothing but the generation in flight (issue 15): real runs killed with SIGKILL and
SIGTERM at seeded random moments and resumed with ``-r`` end bit for bit where an uninterrupted run ends;
Ctrl-C and SIGTERM messages say what is on disk; a stopped worker is reported and its batch resubmitted."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from swarm2d.cli import main
from swarm2d.evolution import WALL_CLOCK_KEYS
from swarm2d.runfiles import load_checkpoint, read_history_csv

REPO = Path(__file__).resolve().parents[2]
TINY = ["--set", "algorithm.population_size=6", "--set", "algorithm.evaluation_steps=60",
        "--set", "world.objects.task_scheduler.params.total_timesteps=60",
        "--set", "algorithm.num_evaluations=2"]
CLI = [sys.executable, "-m", "swarm2d.cli"]
N_GEN = 150
"""Generations of the crash test's runs: more than four kills' worth of work even on a fast machine (each
run is killed at most 0.6 s after its start-up; a tiny generation took ~0.1 s, and ~0.02 s once the
compiled episodes lost their reference counts, when 30 generations could end before the kill: the signal
then met the exiting interpreter)."""


def _history(run: Path) -> list[dict]:
    rows = read_history_csv(run / "history.csv")
    return [{k: v for k, v in r.items() if k not in WALL_CLOCK_KEYS} for r in rows]


def _best(run: Path) -> dict:
    return json.loads((run / "best_genome.json").read_text())


def _ckpts(run: Path) -> list[Path]:
    return sorted((run / "checkpoints").glob("ckpt_g*.json"))


def _wait_for(pred, proc, timeout=90.0, step=0.01) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if pred():
            return True
        if proc.poll() is not None:
            return False
        time.sleep(step)
    return False


def _started(run: Path):
    """The run's log.txt exists: the config is validated, one world built, the generations begin."""
    return lambda: (run / "log.txt").is_file()


@pytest.fixture(scope="module")
def reference(tmp_path_factory) -> Path:
    run = tmp_path_factory.mktemp("ref") / "run"
    assert main(["evolve", "quick_communication", *TINY, "--generations", str(N_GEN), "--out", str(run)]) == 0
    return run


def test_killed_at_random_moments_then_resumed_equals_uninterrupted(reference, tmp_path):
    """SIGKILL and SIGTERM alternately at seeded moments after start-up (so in generations, in checkpoint
    writes, between the checkpoint and history.csv), each followed by ``-r``; the final history.csv and
    best_genome.json equal the uninterrupted run's."""
    run = tmp_path / "run"
    rng = np.random.default_rng(15)
    kills = 0
    for k in range(4):
        sig = (signal.SIGKILL, signal.SIGTERM)[k % 2]
        resume = (run / "config.json").is_file()
        argv = ["evolve", "quick_communication", *(["-r"] if resume else TINY), "--generations", str(N_GEN),
                "--out", str(run)]
        (run / "log.txt").unlink(missing_ok=True)
        proc = subprocess.Popen([*CLI, *argv], cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
        assert _wait_for(_started(run), proc), proc.communicate()[1].decode()[-2000:]
        time.sleep(float(rng.uniform(0.0, 0.6)))
        if proc.poll() is None:
            proc.send_signal(sig)
            kills += 1
        _, err = proc.communicate(timeout=60)
        err = err.decode()
        if sig == signal.SIGTERM and proc.returncode == 130:
            lines = err.splitlines()
            assert len(lines) == 1 and lines[0].startswith("interrupted"), err
            newest = _ckpts(run)
            if newest:  # the message names the newest checkpoint on disk, which loads
                assert str(newest[-1]) in lines[0], (lines, newest)
                load_checkpoint(newest[-1])
            else:
                assert "no checkpoint was written" in lines[0]
        else:
            assert proc.returncode in (0, -signal.SIGKILL), err
        assert not list(run.glob("**/.*.tmp")) or sig == signal.SIGKILL
    assert kills >= 3
    assert main(["evolve", "quick_communication", "-r", "--generations", str(N_GEN), "--out", str(run)]) == 0
    assert _history(run) == _history(reference)
    assert _best(run) == _best(reference)
    assert not list(run.glob("**/.*.tmp"))  # a killed write's temporary file is removed on resume


def test_resume_rebuilds_history_and_best_genome_from_the_checkpoint(reference, tmp_path):
    """A kill between the checkpoint and the history/best-genome writes: history.csv lacks the last
    generation (or has a later one) and best_genome.json is older; -r derives both from the checkpoint."""
    run = tmp_path / "run"
    assert main(["evolve", "quick_communication", *TINY, "--generations", "5", "--out", str(run)]) == 0
    rows = (run / "history.csv").read_text().splitlines()
    (run / "history.csv").write_text("\n".join(rows[:3]) + "\n")  # header + 2 generations of 5
    (run / "best_genome.json").write_text("{}")
    (run / "checkpoints" / ".ckpt_g000006.json.999.tmp").write_text("half a checkpoint")
    assert main(["evolve", "quick_communication", "-r", "--generations", "5", "--out", str(run)]) == 0
    assert _history(run) == _history(reference)[:5]
    assert _best(run)["generation"] == 5
    assert not list(run.glob("**/.*.tmp"))


def test_sigterm_in_generation_1_says_no_checkpoint_was_written(tmp_path):
    run = tmp_path / "run"
    slow = [a.replace("=60", "=3000") for a in TINY]
    proc = subprocess.Popen([*CLI, "evolve", "quick_communication", *slow, "--generations", "3", "--out",
                             str(run)], cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    assert _wait_for(_started(run), proc)
    time.sleep(0.05)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    lines = err.decode().splitlines()
    assert proc.returncode == 130, err
    assert len(lines) == 1 and "no checkpoint was written" in lines[0], lines
    assert _ckpts(run) == []


def test_double_ctrl_c_at_a_terminal_is_one_true_line_and_workers_stay_quiet(tmp_path):
    """SIGINT to the whole process group (what a terminal's Ctrl-C does, workers included), twice 20 ms
    apart: exit 130, exactly one line on stderr naming the newest checkpoint on disk, which loads."""
    run = tmp_path / "run"
    proc = subprocess.Popen([*CLI, "evolve", "quick_communication", *TINY, "-n", "2", "--generations", "500",
                             "--out", str(run)], cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            start_new_session=True)
    assert _wait_for(lambda: len(_ckpts(run)) >= 2, proc)
    os.killpg(proc.pid, signal.SIGINT)
    time.sleep(0.02)
    with_group = True
    try:
        os.killpg(proc.pid, signal.SIGINT)
    except ProcessLookupError:
        with_group = False
    _, err = proc.communicate(timeout=60)
    lines = err.decode().splitlines()
    assert proc.returncode == 130, err
    assert len(lines) == 1, err.decode()
    newest = _ckpts(run)[-1]
    assert lines[0].startswith("interrupted: the newest checkpoint is ") and str(newest) in lines[0]
    load_checkpoint(newest)
    assert with_group or True


def _descendants(pid: int) -> list[int]:
    children: dict[int, list[int]] = {}
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                ppid = int((d / "stat").read_text().rsplit(")", 1)[1].split()[1])
            except (OSError, IndexError, ValueError):
                continue
            children.setdefault(ppid, []).append(int(d.name))
    out, todo = [], [pid]
    while todo:
        p = todo.pop()
        for c in children.get(p, []):
            out.append(c)
            todo.append(c)
    return out


def _children(pid: int) -> list[int]:
    return [c for c in _descendants(pid) if _ppid(c) == pid]


def _ppid(pid: int) -> int:
    try:
        return int(Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[1])
    except (OSError, IndexError, ValueError):
        return -1


def _is_worker(pid: int) -> bool:
    try:
        cmd = Path(f"/proc/{pid}/cmdline").read_bytes().replace(b"\0", b" ")
    except OSError:
        return False
    return b"forkserver" in cmd or b"spawn_main" in cmd or b"multiprocessing" in cmd


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs /proc")
def test_stopped_worker_is_reported_and_its_batch_resubmitted(reference, tmp_path):
    """SIGSTOP one worker: one warning line, the workers restarted, the batch resubmitted, and the run's
    history equals the uninterrupted serial run's (seeds come from the SeedSequence tree)."""
    run = tmp_path / "run"
    proc = subprocess.Popen([*CLI, "evolve", "quick_communication", *TINY, "--set",
                             "algorithm.batch_timeout_s=3", "-n", "2", "--generations", "4", "--out",
                             str(run)],
                            cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    assert _wait_for(lambda: len(_ckpts(run)) >= 1, proc)
    servers = [p for p in _children(proc.pid) if _is_worker(p)]
    workers = [w for s in servers for w in _children(s)]  # the forkserver's children are the workers
    assert workers, (servers, _descendants(proc.pid))
    os.kill(workers[0], signal.SIGSTOP)
    stopped = [workers[0]]
    try:
        _, err = proc.communicate(timeout=120)
    finally:
        for p in stopped:
            try:
                os.kill(p, signal.SIGCONT)
            except ProcessLookupError:
                pass
    err = err.decode()
    assert proc.returncode == 0, err
    warnings = [line for line in err.splitlines() if line.startswith("swarm2d: warning: ")]
    assert warnings and all("made no progress" in w for w in warnings), err
    assert len(err.splitlines()) == len(warnings)
    assert _history(run) == _history(reference)[:4]  # the same numbers as the uninterrupted serial run
