"""Evaluation: identical fitness for serial, process pools, MPI (mpiexec) and dask; failures become NaN."""

import concurrent.futures as cf
import json
import logging
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from swarm2d.evaluation import RestartingProcessPool, SerialExecutor, evaluate, make_executor
from swarm2d.seeding import SeedTree, rng_from_seed
from tests.evolution.problems import (
    NOISE,
    TARGET,
    crashing_episode,
    dict_episode,
    raising_episode,
    sphere_episode,
)
from tests.evolution.reference import reference_population

REPO = Path(__file__).resolve().parents[2]
GENOMES = reference_population()  # (20, 6)
SEEDS = SeedTree(2024).trial_seeds(3, 4)


def _expected():
    """The known answer, computed directly from the definition of sphere_episode."""
    base = -np.sum((GENOMES - TARGET[:6]) ** 2, axis=1)
    noise = np.array([rng_from_seed(s, "sensor_noise").standard_normal() for s in SEEDS])
    return base[:, None] + NOISE * noise[None, :]


@pytest.fixture(scope="module")
def pool():
    with make_executor("process", 2) as ex:  # forkserver on Linux
        yield ex


def test_serial_known_answer():
    fit = evaluate(sphere_episode, GENOMES, SEEDS)
    assert fit.shape == (20, 4)
    np.testing.assert_array_equal(fit, _expected())
    again = evaluate(sphere_episode, GENOMES, SEEDS, SerialExecutor(), batch_size=7)
    np.testing.assert_array_equal(again, fit)


@pytest.mark.parametrize("batch_size", [None, 1, 3, 20])
def test_process_pool_forkserver_identical(pool, batch_size):
    assert pool.start_method in ("forkserver", "spawn")
    fit = evaluate(sphere_episode, GENOMES, SEEDS, pool, batch_size=batch_size)
    np.testing.assert_array_equal(fit, _expected())


def test_process_pool_spawn_identical():
    with make_executor("process", 2, start_method="spawn") as ex:
        assert ex.start_method == "spawn"
        np.testing.assert_array_equal(evaluate(sphere_episode, GENOMES, SEEDS, ex, batch_size=4), _expected())


def test_plain_executors_work_too(pool):
    with cf.ThreadPoolExecutor(3) as ex:
        np.testing.assert_array_equal(evaluate(sphere_episode, GENOMES, SEEDS, ex), _expected())


def test_dict_genomes_and_per_genome_seeds(pool):
    genomes = [{"x": g.tolist()} for g in GENOMES]
    tree = SeedTree(5)
    per = [tree.genome_trial_seeds(0, i, 2) for i in range(len(genomes))]
    serial = evaluate(dict_episode, genomes, genome_seeds=per)
    np.testing.assert_array_equal(evaluate(dict_episode, genomes, genome_seeds=per, executor=pool), serial)
    assert not np.array_equal(serial[0], serial[1])  # genomes really got different seeds


def test_dask_identical():
    pytest.importorskip("distributed")
    with make_executor("dask", 2, processes=False) as ex:
        fit = evaluate(sphere_episode, GENOMES, SEEDS, ex, batch_size=3)
    np.testing.assert_array_equal(fit, _expected())


def _mpiexec():
    local = Path(sys.executable).with_name("mpiexec")  # the mpich wheel installs it next to python
    return str(local) if local.exists() else shutil.which("mpiexec")


@pytest.mark.mpi
def test_mpi_identical(tmp_path):
    pytest.importorskip("mpi4py")
    mpiexec = _mpiexec()
    assert mpiexec, "mpi4py is installed but no mpiexec was found (install the 'mpi' extra: mpich)"
    out = tmp_path / "mpi.json"
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(REPO), os.environ.get("PYTHONPATH", "")]))
    version = subprocess.run([mpiexec, "--version"], capture_output=True, text=True).stdout
    if "HYDRA" not in version:  # Open MPI refuses root (CI) and oversubscription without these
        env.update(OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1",
                   OMPI_MCA_rmaps_base_oversubscribe="1")
    # MPICH (the mpich wheel of the 'mpi' extra, Hydra launcher) runs as root with no flag or variable.
    cmd = [mpiexec, "-n", "3", sys.executable, "-m", "mpi4py.futures",
           str(REPO / "tests" / "evolution" / "mpi_eval_script.py"), str(out)]
    proc = subprocess.run(cmd, cwd=REPO, env=env, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    data = json.loads(out.read_text())
    assert data["world_size"] == 3 and data["n_workers"] == 2
    np.testing.assert_array_equal(np.array(data["fitness"]), _expected())


@pytest.mark.parametrize("kind", ["serial", "process"])
def test_raising_episode_gives_nan_and_is_logged(kind, pool, caplog):
    genomes = GENOMES.copy()
    genomes[[2, 11], 0] = -1.0
    ex = pool if kind == "process" else None
    with caplog.at_level(logging.ERROR, logger="swarm2d.evaluation"):
        fit = evaluate(raising_episode, genomes, SEEDS, ex, batch_size=3)
    assert np.isnan(fit[[2, 11]]).all()
    ok = np.setdiff1d(np.arange(20), [2, 11])
    np.testing.assert_array_equal(fit[ok], _expected()[ok])
    messages = [r.getMessage() for r in caplog.records]
    assert any("genome 2 failed" in m and "episode blew up" in m for m in messages)
    assert any("genome 11 failed" in m for m in messages)


def test_killed_worker_gives_nan_rest_completes(pool, caplog):
    genomes = GENOMES.copy()
    genomes[7, 0] = -1.0  # this genome's episode calls os._exit in the worker
    with caplog.at_level(logging.ERROR, logger="swarm2d.evaluation"):
        fit = evaluate(crashing_episode, genomes, SEEDS, pool, batch_size=4)
    assert np.isnan(fit[7]).all()
    ok = np.setdiff1d(np.arange(20), [7])
    np.testing.assert_array_equal(fit[ok], _expected()[ok])
    assert pool.restarts >= 1
    assert any("genome 7 failed" in r.getMessage() for r in caplog.records)
    # The restarted pool keeps working.
    np.testing.assert_array_equal(evaluate(sphere_episode, GENOMES, SEEDS, pool), _expected())


def test_bad_return_shape_is_a_failure():
    fit = evaluate(_wrong_shape, GENOMES[:3], SEEDS)
    assert np.isnan(fit).all()


def _wrong_shape(genome, seeds):
    return np.zeros(len(seeds) + 1)


def test_make_executor_errors(monkeypatch):
    with pytest.raises(ValueError, match="valid: serial, process, mpi, dask"):
        with make_executor("threads"):
            pass
    monkeypatch.setitem(sys.modules, "mpi4py.futures", None)  # simulate a missing mpi4py
    with pytest.raises(RuntimeError, match=r"needs mpi4py.*pip install 'swarm2d\[mpi\]'"):
        with make_executor("mpi"):
            pass
    monkeypatch.setitem(sys.modules, "distributed", None)
    with pytest.raises(RuntimeError, match=r"pip install 'swarm2d\[dask\]'"):
        with make_executor("dask"):
            pass
    with pytest.raises(ValueError, match="fork"):
        RestartingProcessPool(1, start_method="fork")
    with pytest.raises(ValueError, match="exactly one"):
        evaluate(sphere_episode, GENOMES, None)



@pytest.mark.parametrize("kind", ["threads", "dask"])
def test_stalled_batch_on_an_executor_without_restart_is_resubmitted(kind, caplog):
    """A batch that hangs on an executor without ``restart()`` (threads; dask's in-process workers, as MPI)
    is reported once and submitted again; the first copy to finish is used, so the fitness is exactly the
    known answer, and the run goes on."""
    from swarm2d.evaluation import Evaluator
    from tests.evolution import problems
    problems.HANG.arm(GENOMES[7])
    if kind == "dask":
        pytest.importorskip("distributed")
        ctx = make_executor("dask", 2, processes=False)
    else:
        ctx = cf.ThreadPoolExecutor(2)
    try:
        with ctx as ex, caplog.at_level(logging.WARNING, logger="swarm2d.evaluation"):
            ev = Evaluator(problems.hang_once_episode, ex, batch_size=1, timeout=0.3, heartbeat=0.05)
            ev._warm = True  # these workers are up (no start-up grace)
            fit = ev(GENOMES, SEEDS)
            problems.HANG.release.set()  # let the abandoned copy end, so that the executor can shut down
    finally:
        problems.HANG.release.set()
    np.testing.assert_array_equal(fit, _expected())
    assert ev.stalls == 1 and problems.HANG.calls == 2 and not ev.errors
    warnings = [r.getMessage() for r in caplog.records if r.levelno == logging.WARNING]
    # the hung batch, and on dask the batches queued behind it on the same worker
    assert len(warnings) == 1 and "made no progress" in warnings[0] and "resubmitted" in warnings[0], warnings
