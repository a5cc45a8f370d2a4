"""What the commands share: their error type, the argument-derived experiment and executor, the
post-evaluation seeds and tables, the task names, the log of a command.
"""

from __future__ import annotations

import logging
import math
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from swarm2d.errors import Swarm2DError

EVAL_GENERATION = 10**6
"""Generation index of the post-evaluation seeds: far from any training generation's shared seeds."""
VALIDATION_GENERATION = EVAL_GENERATION + 1
"""Generation index of ``swarm2d select``'s validation trials: seeds of their own, apart from every
training generation's and from ``eval``'s (:data:`EVAL_GENERATION`), so that the genome it picks is then
post-evaluated on trials it was not picked on."""


class CLIError(Swarm2DError):
    """A bad command-line argument (or a run directory that does not fit the command)."""


def cli_overrides(args) -> list[str]:
    """``--set`` assignments in order, then ``--backend`` as ``world.engine``."""
    overrides = list(getattr(args, "set", None) or [])
    if getattr(args, "backend", None):
        overrides.append(f"world.engine={args.backend}")
    return overrides


def load_experiment_args(args) -> Any:
    """The experiment of ``args.config`` with ``--set`` and ``--backend`` (as ``world.engine``) applied,
    then ``--clamp`` (:meth:`~swarm2d.config.Experiment.with_clamps`)."""
    from swarm2d.config import load_experiment
    return load_experiment(args.config, cli_overrides(args)).with_clamps(getattr(args, "clamp", None) or ())


def load_genome_args(args) -> tuple[Any, Any, dict]:
    """``(experiment, genome, info)`` of ``args.run`` (a run directory or a genome file), the experiment
    being the genome's own with ``--set``, ``--backend`` and ``--clamp`` applied (what ``eval``, ``render``,
    ``analyze`` and ``transfer`` evaluate)."""
    from swarm2d.runfiles import load_genome
    experiment, genome, info = load_genome(args.run)
    experiment = experiment.with_assignments(cli_overrides(args))
    return experiment.with_clamps(getattr(args, "clamp", None) or ()), genome, info


def executor_from_args(args):
    """The executor of ``--executor`` and ``--ncpu`` (a context manager): ``process`` when ``--ncpu`` > 1
    and no ``--executor``, else ``serial``."""
    from swarm2d.evaluation import make_executor
    kind = args.executor or ("process" if args.ncpu > 1 else "serial")
    if args.ncpu < 1:
        raise CLIError(f"--ncpu must be >= 1, got {args.ncpu}")
    return make_executor(kind, args.ncpu if kind != "serial" else None)


def newest_strategy(experiment, run_dir: Path) -> tuple[int, Any] | None:
    """``(generation, strategy)`` of the run's newest checkpoint, rebuilt with ``experiment``'s strategy
    class (None: no checkpoint yet)."""
    from swarm2d.evolution import make_experiment_strategy
    from swarm2d.runfiles import RunDir, load_checkpoint
    newest = RunDir(run_dir).newest_checkpoint()
    if newest is None:
        return None
    generation, path = newest
    state = load_checkpoint(path)["payload"]["strategy"]
    return generation, type(make_experiment_strategy(experiment)).from_state(state)


def fmt_time(s: float) -> str:
    """``12m05s``, ``1h02m``; ``?`` for a non-finite duration."""
    if not math.isfinite(s):
        return "?"
    s = int(round(s))
    return f"{s // 3600}h{(s % 3600) // 60:02d}m" if s >= 3600 else f"{s // 60}m{s % 60:02d}s"


def out_dir(args, name: str) -> Path:
    """``--out``, else ``RUN_DIR/name`` for a run directory, else ``./name`` for a genome file."""
    if args.out:
        return Path(args.out)
    run = Path(args.run)
    return (run if run.is_dir() else Path(".")) / name


def eval_scores(fitness, genome, seeds, executor) -> np.ndarray:
    """``(trials, n_tasks + 1)`` scores, one trial per task on the executor."""
    futures = [executor.submit(fitness.scores, genome, [s]) for s in seeds]
    return np.vstack([f.result() for f in futures])


def stats_table(scores: np.ndarray, names: Sequence[str]) -> list[dict]:
    """Median, quartiles, mean, std, min and max per column of ``scores`` ``(trials, k)``."""
    rows = []
    for k, name in enumerate(names):
        col = scores[:, k]
        col = col[~np.isnan(col)]  # a task the schedule never ran is NaN
        if col.size == 0:
            rows.append({"task": name, **dict.fromkeys(("median", "q1", "q3", "mean", "std", "min", "max"),
                                                       math.nan), "trials": 0})
            continue
        q1, med, q3 = np.percentile(col, [25, 50, 75])
        rows.append({"task": name, "median": med, "q1": q1, "q3": q3, "mean": float(np.mean(col)),
                     "std": float(np.std(col)), "min": float(np.min(col)), "max": float(np.max(col)),
                     "trials": int(col.size)})
    return rows


def print_table(rows: list[dict]) -> None:
    """The rows of :func:`stats_table` as the table ``swarm2d eval`` prints."""
    print(f"{'task':<16}{'median':>9}{'q1':>9}{'q3':>9}{'mean':>9}{'std':>9}{'min':>9}{'max':>9}  trials")
    for r in rows:
        print(f"{r['task']:<16}{r['median']:9.4f}{r['q1']:9.4f}{r['q3']:9.4f}{r['mean']:9.4f}{r['std']:9.4f}"
              f"{r['min']:9.4f}{r['max']:9.4f}  {r['trials']}")


def task_names(experiment) -> list[str]:
    """Display names of the experiment's task indices (``A1_light, B1_cubes`` / ``A2_red, B2_yellow``,
    else ``task<k>``)."""
    n = experiment.world.scheduler.params.num_tasks if experiment.world.scheduler else 1
    names = {"task_switching": ["A1_light", "B1_cubes"], "communication": ["A2_red", "B2_yellow"],
             "light_switching": ["A2_red", "B2_yellow"]}.get(experiment.algorithm.fitness_function, [])
    return (names + [f"task{k}" for k in range(len(names), n)])[:n]


# -- the log of a command ----------------------------------------------------------------------------------

def close_log() -> None:
    """Remove the handlers :func:`start_log` added (a command's log ends with the command)."""
    root = logging.getLogger()
    for h in [h for h in root.handlers if getattr(h, "_swarm2d", False)]:
        root.removeHandler(h)
        h.close()


class _StderrHandler(logging.StreamHandler):
    """A StreamHandler on whatever ``sys.stderr`` is when a record is emitted."""

    @property
    def stream(self):  # noqa: D102
        return sys.stderr

    @stream.setter
    def stream(self, value) -> None:
        pass


def start_log(path: Path, verbose: bool) -> None:
    """The run's log.txt (everything), plus on stderr: INFO lines with -v, else only the one-line notices
    (records with ``extra={"notice": True}``, e.g. a stalled worker). Handlers of an earlier call in the
    same process are replaced."""
    close_log()
    root = logging.getLogger()
    root.setLevel(logging.DEBUG if verbose else logging.INFO)
    fh = logging.FileHandler(path, encoding="utf-8")
    fh.setFormatter(logging.Formatter("%(asctime)s %(levelname)s %(name)s: %(message)s"))
    fh._swarm2d = True
    root.addHandler(fh)
    sh = _StderrHandler()
    sh._swarm2d = True
    if verbose:
        sh.setLevel(logging.INFO)
        sh.setFormatter(logging.Formatter("%(levelname)s %(name)s: %(message)s"))
    else:
        sh.setLevel(logging.WARNING)
        sh.addFilter(lambda rec: getattr(rec, "notice", False))
        sh.setFormatter(logging.Formatter("swarm2d: warning: %(message)s"))
    root.addHandler(sh)
