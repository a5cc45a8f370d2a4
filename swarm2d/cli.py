"""The ``swarm2d`` command: evolve, eval, render, analyze, transfer, study (thesis Table 3.2 flags included).

Examples::

    swarm2d evolve quick_communication -n 2            # a bundled config by name
    swarm2d evolve task_switching --set algorithm.population_size=100 --out runs/ts
    swarm2d evolve task_switching -r                   # resume runs/task_switching
    swarm2d eval runs/ts --trials 50                   # per-task fitness statistics
    swarm2d render runs/ts --gif                       # recreated 2D frames of one episode
    swarm2d -f task_switching -r -n 20 -v              # the thesis's own command line (Table 3.2)
    swarm2d study quick_task_switching --vary topology.learning_rule.decay=0,0.01 --seeds 3 -n 2

Every error a user can cause (a bad config, checkpoint, trace or argument) is one line on stderr and exit
code 2; Ctrl-C or SIGTERM during ``evolve`` writes a checkpoint first and exits with 130.
"""

from __future__ import annotations

import argparse
import contextlib
import csv
import json
import logging
import math
import os
import signal
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from swarm2d.config import BOUNDS
from swarm2d.errors import ConfigError, Swarm2DError, run_command
from swarm2d.validation import MAX_SEED, backend_arg, int_arg

log = logging.getLogger("swarm2d")

EVAL_GENERATION = 10**6
"""Generation index of the post-evaluation seeds: far from any training generation's shared seeds."""

GENOME_FORMAT = "swarm2d-genome"


class CLIError(Swarm2DError):
    """A bad command-line argument or a missing run file."""


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors (exit 2) instead of usage + error."""

    def error(self, message: str):  # noqa: D102
        from swarm2d.errors import one_line
        sub = self.prog.partition(" ")[2]
        where = f"{sub}: " if sub else ""
        self.exit(2, one_line(f"swarm2d: error: {where}{message} (see {self.prog} --help)") + "\n")


# -- run directories and genome files ----------------------------------------------------------------------

def default_run_dir(config_name: str) -> Path:
    return Path("runs") / config_name


def save_genome(path: Path, experiment, strategy_name: str, genome: Any, fitness: float,
                generation: int) -> None:
    """Write a self-contained genome file (the genome, its fitness and the experiment config), atomically."""
    from neuro.strategy import encode_state
    from swarm2d.checkpoint import write_json_atomic
    doc = {"format": GENOME_FORMAT, "version": 1, "strategy": strategy_name,
           "fitness": fitness if math.isfinite(fitness) else None,
           "generation": generation, "genome": encode_state(genome), "config": experiment.raw}
    try:
        write_json_atomic(path, json.dumps(doc, indent=1) + "\n")
    except OSError as exc:  # name the file (a failed flush has no filename)
        raise OSError(exc.errno, exc.strerror or str(exc), str(path)) from None


def load_genome(run_or_genome: str):
    """``(experiment, genome, info)`` from a run directory (its best_genome.json) or a genome file."""
    from neuro.strategy import decode_state
    from swarm2d.config import Experiment, read_json
    p = Path(run_or_genome)
    if p.is_dir():
        p = p / "best_genome.json"
        if not p.is_file():
            raise CLIError(f"{run_or_genome}: no best_genome.json in this run directory (has it finished a "
                           f"generation?)")
    elif not p.is_file():
        raise CLIError(f"{run_or_genome}: no such run directory or genome file")
    from swarm2d.validation import check_genome, check_genome_file
    d = read_json(p)
    check_genome_file(d, str(p), GENOME_FORMAT)
    name = d["config"].get("checkpoint_file", p.parent.name)
    if not isinstance(name, str):
        name = p.parent.name
    try:
        experiment = Experiment.from_dict(d["config"], name=str(name), source=str(p))
    except ConfigError as exc:  # the config inside a genome file: its JSON paths start at "config"
        raise ConfigError(f"config.{exc.path}", exc.message, source=str(p)) from None
    try:
        genome = decode_state(d["genome"])
    except (KeyError, TypeError, ValueError, AttributeError) as exc:
        raise ConfigError("genome", f"cannot decode the genome ({type(exc).__name__})",
                          source=str(p)) from None
    check_genome(experiment, genome, d["strategy"], str(p))
    return experiment, genome, d


def _write_history_csv(path: Path, history: list[dict]) -> None:
    """``history.csv`` through a temporary file: the columns in :data:`HISTORY_FIELDS` order (records
    restored from a checkpoint come back with their keys sorted), then any others."""
    from swarm2d.evolution import HISTORY_FIELDS

    present = {k for rec in history for k in rec}
    keys = [k for k in HISTORY_FIELDS if k in present]
    for rec in history:
        keys += [k for k in rec if k not in keys]
    tmp = path.with_name(f".{path.name}.tmp")
    try:
        with open(tmp, "w", newline="", encoding="utf-8") as fh:
            w = csv.DictWriter(fh, fieldnames=keys)
            w.writeheader()
            w.writerows(history)
        os.replace(tmp, path)
    except OSError as exc:  # name the file (a failed flush has no filename)
        raise OSError(exc.errno, exc.strerror or str(exc), str(path)) from None
    finally:
        if tmp.exists():
            tmp.unlink()


def read_history_csv(path: Path) -> list[dict]:
    """History rows with numbers parsed (what ``swarm2d analyze`` plots)."""
    if not path.is_file():
        return []
    rows = []
    with open(path, newline="", encoding="utf-8") as fh:
        for row in csv.DictReader(fh):
            rows.append({k: (float(v) if v not in ("", None) else math.nan) for k, v in row.items()})
    return rows


# -- strategies ------------------------------------------------------------------------------------------

def make_experiment_strategy(experiment):
    """The strategy the ``algorithm`` section asks for, sized to the network's parameter space."""
    from neuro.strategy import make_strategy
    from swarm2d.config import param_space, population_config
    alg = experiment.algorithm
    pop = population_config(experiment)
    if alg.name == "NEAT":
        from neuro.neat import NEAT
        return NEAT.from_topology(experiment.topology, pop, population_size=alg.population_size)
    space, _ = param_space(experiment)
    kw: dict[str, Any] = {"dim": space.size, "pop_size": alg.population_size}
    params = pop["params"]
    if "sigma" in params:
        kw["sigma0" if alg.name != "GA" else "sigma_mutation"] = float(params["sigma"])
    if alg.name == "GA" and "elites" in params:
        kw["n_elite"] = int(params["elites"])
    return make_strategy(alg.name, **kw)


# -- commands --------------------------------------------------------------------------------------------

def _load(args) -> Any:
    from swarm2d.config import load_experiment
    overrides = list(args.set or [])
    if getattr(args, "backend", None):
        overrides.append(f"world.engine={args.backend}")
    return load_experiment(args.config, overrides)


def _executor(args):
    from swarm2d.evaluation import make_executor
    kind = args.executor or ("process" if args.ncpu > 1 else "serial")
    if args.ncpu < 1:
        raise CLIError(f"--ncpu must be >= 1, got {args.ncpu}")
    return make_executor(kind, args.ncpu if kind != "serial" else None)


@contextlib.contextmanager
def _terminate_as_interrupt():
    """While active, SIGTERM (``kill PID``, a cluster scheduler's notice before the end of a job) stops
    the run as Ctrl-C does: a checkpoint of the last completed generation, then exit code 130. A run
    started in the background by a non-interactive shell ignores SIGINT, so this is its way to stop
    cleanly. Worker processes forked meanwhile keep SIGTERM's default (they just end). From the first
    SIGINT or SIGTERM on, both are ignored: the run is already ending, and a second Ctrl-C (a double
    press, or a terminal's SIGINT to the whole process group twice) must neither interrupt the
    interruption's message nor kill the interpreter's exit (death by SIGINT instead of exit code 130)."""
    main_pid = os.getpid()
    interrupted = False

    def handler(signum, frame):
        nonlocal interrupted
        if os.getpid() != main_pid:  # a forked worker: die as if no handler were installed
            signal.signal(signum, signal.SIG_DFL)
            os.kill(os.getpid(), signum)
            return
        interrupted = True
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        signal.signal(signal.SIGTERM, signal.SIG_IGN)
        raise KeyboardInterrupt

    try:
        previous = signal.signal(signal.SIGTERM, handler)
    except ValueError:  # not the main thread of the interpreter: leave signals alone
        yield
        return
    previous_int = signal.getsignal(signal.SIGINT)
    own_int = previous_int is signal.default_int_handler  # not when SIGINT is ignored (a background run)
    if own_int:
        signal.signal(signal.SIGINT, handler)
    try:
        yield
    finally:
        if not interrupted:
            signal.signal(signal.SIGTERM, previous)
            if own_int:
                signal.signal(signal.SIGINT, previous_int)


def _fmt_time(s: float) -> str:
    if not math.isfinite(s):
        return "?"
    s = int(round(s))
    return f"{s // 3600}h{(s % 3600) // 60:02d}m" if s >= 3600 else f"{s // 60}m{s % 60:02d}s"


def cmd_evolve(args) -> int:
    from swarm2d.config import Experiment, read_json
    from swarm2d.episode import EpisodeFitness
    from swarm2d.evolution import run
    from swarm2d.validation import check_run_config, check_runnable, check_writable_dir

    experiment = _load(args)
    out = Path(args.out) if args.out else default_run_dir(experiment.name)
    cfg_path = out / "config.json"
    if args.resume:
        if args.set or args.backend:
            raise CLIError("-r resumes the run's saved config (config.json); --set and --backend cannot "
                           "change it (start a new run with --out instead)")
        if not cfg_path.is_file():
            raise CLIError(f"{out}: nothing to resume (no config.json); run without -r to start")
        seed, saved = check_run_config(read_json(cfg_path), str(cfg_path))
        try:
            experiment = Experiment.from_dict(saved, name=experiment.name, source=str(cfg_path))
        except ConfigError as exc:
            raise ConfigError(f"experiment.{exc.path}", exc.message, source=str(cfg_path)) from None
        if args.seed is not None and args.seed != seed:
            raise CLIError(f"--seed {args.seed} differs from the run's seed {seed} ({cfg_path})")
    else:
        if (out / "checkpoints").is_dir() and any((out / "checkpoints").iterdir()):
            raise CLIError(f"{out}: already holds a run; resume it with -r or choose another --out")
        seed = args.seed if args.seed is not None else int(experiment.algorithm.extra.get("seed", 0))
    alg = experiment.algorithm
    generations = args.generations or alg.generations
    check_runnable(experiment)  # one world, one genome, one tick: config errors now, not in generation 1
    check_writable_dir(out, "--out")
    from swarm2d.checkpoint import write_json_atomic as _write_atomic
    for stale in [*out.glob(".*.tmp"), *(out / "checkpoints").glob(".*.tmp")]:
        stale.unlink(missing_ok=True)  # left by a write that was killed
    if not args.resume:
        _write_atomic(cfg_path, json.dumps({"seed": seed, "experiment": experiment.raw}, indent=1) + "\n")
    _file_log(out / "log.txt", args.verbose)
    strategy = make_experiment_strategy(experiment)
    fitness = EpisodeFitness(experiment)
    t_start = time.perf_counter()
    history_path = out / "history.csv"
    current = {"strategy": strategy}  # replaced by the strategy restored from the checkpoint on resume
    rows: list[dict] = []
    n_resumed = [0]

    def write_best(strat, g: int) -> None:
        try:
            genome, fit = strat.best()
        except RuntimeError:
            return
        save_genome(out / "best_genome.json", experiment, strat.name, genome, float(fit), g)

    def resumed(history: list[dict], strat) -> None:
        """history.csv and best_genome.json as of the checkpoint (a kill may have left them behind it or
        ahead of it)."""
        current["strategy"] = strat
        rows[:] = history
        n_resumed[0] = len(history)
        _write_history_csv(history_path, rows)
        write_best(strat, len(history))
        print(f"resumed from the checkpoint of generation {len(history)}", flush=True)

    def progress(rec: dict) -> None:
        rows.append(rec)
        _write_history_csv(history_path, rows)
        if rec["n_failed"] == alg.population_size:
            raise CLIError(f"every genome failed in generation {int(rec['generation']) + 1}; the errors are "
                           f"in {out / 'log.txt'}")
        g = int(rec["generation"]) + 1
        per_gen = (time.perf_counter() - t_start) / max(1, len(rows) - n_resumed[0])
        eta = max(per_gen, 0.0) * (generations - g)
        species = f"  species {rec['species']:3d}" if "species" in rec else ""
        print(f"gen {g:4d}/{generations}  best {rec['best']:.4f}  mean {rec['mean']:.4f}  "
              f"best-ever {rec['best_ever']:.4f}{species}  {rec['evals_per_s'] * alg.num_evaluations:7.1f} "
              f"episodes/s  ETA {_fmt_time(eta)}", flush=True)
        log.info("generation %d: %s", g, json.dumps(rec))
        # the best genome so far, after every generation: an interrupted run can be evaluated too
        write_best(current["strategy"], g)

    try:
        with _terminate_as_interrupt(), _executor(args) as ex:
            result = run(strategy, fitness, generations, trials=alg.num_evaluations, seed_tree=seed,
                         executor=ex, checkpoint_dir=out / "checkpoints", every=alg.checkpoint_every,
                         keep=alg.checkpoint_keep, resume=args.resume, progress=progress,
                         config=experiment.raw, batch_size=alg.extra.get("batch_size"),
                         seeds=alg.evaluation.seeds, reevaluate=alg.evaluation.reevaluate_elites,
                         reevaluate_trials=alg.evaluation.reevaluate_trials,
                         batch_timeout=alg.extra.get("batch_timeout_s"), on_resume=resumed)
    except KeyboardInterrupt:
        args._interrupt_reported = True  # a further Ctrl-C ends quietly (errors.run_command)
        with contextlib.suppress(KeyboardInterrupt):
            print(_interrupted_message(args, out), file=sys.stderr, flush=True)
        return 130
    _write_history_csv(history_path, result.history)
    if result.best_genome is not None:
        save_genome(out / "best_genome.json", experiment, result.strategy.name, result.best_genome,
                    float(result.best_fitness), result.generations)
    print(f"done: {result.generations} generations, best fitness {result.best_fitness:.4f}; "
          f"run directory {out}")
    return 0


def _interrupted_message(args, out: Path) -> str:
    """What an interrupted evolve leaves behind, read from the disk (not from what was intended)."""
    import re
    ckpts = sorted((int(m.group(1)), p) for p in (out / "checkpoints").glob("ckpt_g*.json")
                   if (m := re.match(r"ckpt_g(\d+)\.json$", p.name)))
    if not ckpts:
        return (f"interrupted before the first generation completed: no checkpoint was written; start it "
                f"again with swarm2d evolve {args.config} -r --out {out}")
    g, path = ckpts[-1]
    return (f"interrupted: the newest checkpoint is {path} ({g} generation(s) completed; the generation in "
            f"flight is lost); resume with swarm2d evolve {args.config} -r --out {out}")


def _close_log() -> None:
    """Remove the handlers :func:`_file_log` added (a command's log ends with the command)."""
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


def _file_log(path: Path, verbose: bool) -> None:
    """The run's log.txt (everything), plus on stderr: INFO lines with -v, else only the one-line notices
    (records with ``extra={"notice": True}``, e.g. a stalled worker). Handlers of an earlier call in the
    same process are replaced."""
    _close_log()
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


def _eval_scores(fitness, genome, seeds, executor) -> np.ndarray:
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
    print(f"{'task':<16}{'median':>9}{'q1':>9}{'q3':>9}{'mean':>9}{'std':>9}{'min':>9}{'max':>9}  trials")
    for r in rows:
        print(f"{r['task']:<16}{r['median']:9.4f}{r['q1']:9.4f}{r['q3']:9.4f}{r['mean']:9.4f}{r['std']:9.4f}"
              f"{r['min']:9.4f}{r['max']:9.4f}  {r['trials']}")


def task_names(experiment) -> list[str]:
    n = experiment.world.scheduler.params.num_tasks if experiment.world.scheduler else 1
    names = {"task_switching": ["A1_light", "B1_cubes"], "communication": ["A2_red", "B2_yellow"],
             "light_switching": ["A2_red", "B2_yellow"]}.get(experiment.algorithm.fitness_function, [])
    return (names + [f"task{k}" for k in range(len(names), n)])[:n]


def cmd_eval(args) -> int:
    from swarm2d.episode import EpisodeFitness
    from swarm2d.seeding import SeedTree
    from swarm2d.validation import check_runnable, check_writable_file
    if args.csv:
        check_writable_file(args.csv, "--csv")  # before the evaluation, not after it
    experiment, genome, info = load_genome(args.run)
    if args.backend:
        experiment = experiment.with_overrides(**{"world.engine": args.backend})
    check_runnable(experiment, genome=genome, backend_from="--backend" if args.backend else "world.engine")
    fitness = EpisodeFitness(experiment)
    seeds = SeedTree(args.seed).trial_seeds(EVAL_GENERATION, args.trials)
    with _executor(args) as ex:
        scores = _eval_scores(fitness, genome, seeds, ex)
    names = task_names(experiment) + ["combined"]
    rows = stats_table(scores, names)
    print(f"{args.run}: {info.get('strategy')} genome (training fitness {info.get('fitness')}), "
          f"{args.trials} trials on {experiment.world.engine}")
    print_table(rows)
    if args.csv:
        csv_path = Path(args.csv)
        tmp = csv_path.with_name(f".{csv_path.name}.tmp")
        try:
            with open(tmp, "w", newline="", encoding="utf-8") as fh:
                w = csv.writer(fh)
                w.writerow(["trial", *names])
                for t, row in enumerate(scores):
                    w.writerow([t, *[f"{v:.6g}" for v in row]])
            os.replace(tmp, csv_path)
        finally:
            if tmp.exists():
                tmp.unlink()
        print(f"wrote {args.csv}")
    return 0


def _out_dir(args, name: str) -> Path:
    """``--out``, else ``RUN_DIR/name`` for a run directory, else ``./name`` for a genome file."""
    if args.out:
        return Path(args.out)
    run = Path(args.run)
    return (run if run.is_dir() else Path(".")) / name


def cmd_render(args) -> int:
    from swarm2d.episode import EpisodeRunner
    from swarm2d.seeding import SeedTree
    from swarm2d.validation import check_runnable, check_writable_dir
    experiment, genome, _info = load_genome(args.run)
    if args.steps or args.slots:
        experiment = experiment.with_schedule(args.steps, args.slots)
    backend = args.backend or experiment.world.engine
    check_runnable(experiment, backend, genome=genome,
                   backend_from="--backend" if args.backend else "world.engine")
    out = _out_dir(args, "render")
    check_writable_dir(out, "--out")
    seed = SeedTree(args.seed).trial_seeds(EVAL_GENERATION, args.episode + 1)[args.episode]
    runner = EpisodeRunner(experiment, backend)
    frames3d = []
    if hasattr(runner.world.backend, "render_frame"):
        frames3d = _capture_3d_frames(runner, out / "frames3d", args.stride, args.camera)
    result = runner.run(genome, seed, record=True)
    runner.close()
    trace = result.trace
    trace_path = trace.save(out / "episode.npz")
    print(f"episode fitness {result.scores.total:.4f} (per task "
          f"{', '.join(f'{v:.3f}' for v in result.scores.per_task)}); trace {trace_path}")
    from swarm2d import plots
    if frames3d:
        print(f"wrote {len(frames3d)} 3D frames ({args.camera} camera) to {out / 'frames3d'}")
    frames = plots.render_frames(trace, out / "frames", stride=args.stride)
    print(f"wrote {len(frames)} 2D frames to {out / 'frames'}")
    if args.gif:
        path = plots.animate(trace, out / "episode.gif", fps=args.fps, stride=args.stride)
        print(f"wrote {path}")
    return 0


def _capture_3d_frames(runner, out: Path, stride: int, camera: str) -> list[Path]:
    """Register a world hook that renders the 3D backend every ``stride`` ticks into ``out`` (PNG)."""
    from matplotlib.image import imsave
    out.mkdir(parents=True, exist_ok=True)
    backend = runner.world.backend
    paths: list[Path] = []

    def hook(rec) -> None:
        if rec.t % stride:
            return
        backend.set_light_positions(np.asarray(rec.sensed.lights))
        if hasattr(backend, "set_led_colors"):
            backend.set_led_colors(np.asarray(rec.sensed.leds))
        path = out / f"frame_{rec.t:06d}.png"
        imsave(path, backend.render_frame(480, 360, camera=camera))
        paths.append(path)

    runner.world.hooks.append(hook)
    return paths


def cmd_analyze(args) -> int:
    from swarm2d import analysis
    from swarm2d.episode import EpisodeFitness
    from swarm2d.seeding import SeedTree
    run_dir = Path(args.run)
    from swarm2d.validation import check_runnable, check_writable_dir
    experiment, genome, _info = load_genome(args.run)
    if args.steps or args.slots:
        experiment = experiment.with_schedule(args.steps, args.slots)
    if args.backend:
        experiment = experiment.with_overrides(**{"world.engine": args.backend})
    check_runnable(experiment, genome=genome, backend_from="--backend" if args.backend else "world.engine")
    check_writable_dir(_out_dir(args, "analysis"), "--out")
    seeds = SeedTree(args.seed).trial_seeds(EVAL_GENERATION, args.trials)
    t0 = time.perf_counter()
    with _executor(args) as ex:
        fitness = EpisodeFitness(experiment)
        futures = [ex.submit(fitness.record, genome, s) for s in seeds]
        traces = [f.result() for f in futures]
    t_eval = time.perf_counter() - t0
    history = read_history_csv(run_dir / "history.csv") if run_dir.is_dir() else []
    out = _out_dir(args, "analysis")
    summary = analysis.analyze(traces, history, out, experiment=experiment.algorithm.fitness_function,
                               task_names=task_names(experiment))
    print(summary.format() if hasattr(summary, "format") else summary)
    print(f"post-evaluation of {args.trials} trials: {t_eval:.1f} s; figures in {out} "
          f"(total {time.perf_counter() - t0:.1f} s)")
    return 0


def cmd_transfer(args) -> int:
    from swarm2d import transfer
    return transfer.main(args)


def cmd_experiments(args) -> int:
    """``swarm2d experiments``: the bundled configs (package data), one line each."""
    from swarm2d.config import EXPERIMENTS_DIR, bundled_experiments
    found = bundled_experiments()
    width = max((len(n) for n in found), default=0)
    for name, desc in found.items():
        line = desc.split("; ")[0].split(". ")[0].rstrip(".")
        line = line if len(line) <= 100 else line[:97].rstrip() + "..."
        print(f"{name:<{width}}  {line}")
    if args.verbose:
        print(f"({EXPERIMENTS_DIR})")
    return 0


def cmd_config_convert(args) -> int:
    """``swarm2d config convert FILE [-o OUT]``: a config in the original implementation's spelling
    rewritten in swarm2d's (swarm2d/legacy.py), validated, to OUT (atomically) or stdout."""
    from swarm2d.config import Experiment, load_raw, read_json
    from swarm2d.episode import write_json_atomic
    from swarm2d.legacy import is_original
    cfg, path = load_raw(args.file)  # translated there (the notes go to stderr)
    if not is_original(read_json(path)):
        print(f"swarm2d: note: {path}: no key in the original implementation's spelling; written unchanged",
              file=sys.stderr)
    Experiment.from_dict(cfg, name=path.stem, source=str(path))  # the converted file must validate
    if args.output:
        try:
            write_json_atomic(Path(args.output), cfg)
        except OSError as exc:
            raise CLIError(f"{args.output}: cannot write the converted config: {exc.strerror}") from None
        print(f"wrote {args.output}", file=sys.stderr)
    else:
        print(json.dumps(cfg, indent=1))
    return 0


def cmd_study(args) -> int:
    from swarm2d import study
    return study.main(args)


# -- parser ----------------------------------------------------------------------------------------------

def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="swarm2d", description="Evolutionary swarm robotics: CTRNN + NEAT + Hebbian learning.")
    p.add_argument("-f", "--cfg", help="thesis-style: config to evolve (or to eval with -e, render with -R)")
    p.add_argument("-e", "--eval", action="store_true", help="thesis-style: evaluate the run of -f")
    p.add_argument("-R", "--render", action="store_true", help="thesis-style: render the run of -f")
    _common(p, top=True)
    sub = p.add_subparsers(dest="command", parser_class=_Parser)

    e = sub.add_parser("evolve", help="evolve controllers for an experiment config")
    e.add_argument("config", help="config file or bundled name (e.g. quick_communication)")
    _common(e)
    e.add_argument("--generations", type=int_arg(1, BOUNDS["generations"]),
                   help="override algorithm.generations")
    e.set_defaults(func=cmd_evolve)

    v = _post(sub, "eval", "post-evaluate a run's best genome (or a genome file)", cmd_eval)
    v.add_argument("--csv", help="write per-trial scores to this CSV file")

    r = _post(sub, "render", "record one episode and draw it as 2D (or 3D) frames", cmd_render,
              trials=False, schedule=True)
    r.add_argument("--stride", type=int_arg(1, BOUNDS["evaluation_steps"]), default=20,
                   help="draw every k-th tick")
    r.add_argument("--gif", action="store_true", help="also write an animated GIF")
    r.add_argument("--fps", type=int_arg(1, 1000), default=20)
    r.add_argument("--episode", type=int_arg(0, BOUNDS["trials"] - 1), default=0,
                   help="which post-evaluation trial to record")
    r.add_argument("--camera", default="oblique", choices=("oblique", "top"), help="3D backends: camera")

    _post(sub, "analyze", "post-evaluate a run and write the thesis's analysis figures", cmd_analyze,
          schedule=True)

    t = _post(sub, "transfer", "evaluate a genome on pymunk2d and pybullet3d side by side", cmd_transfer)
    t.add_argument("--backends", default="pymunk2d,pybullet3d")

    x = sub.add_parser("experiments", help="list the bundled experiment configs")
    _common(x)
    x.set_defaults(func=cmd_experiments)
    c = sub.add_parser("config", help="config file tools")
    csub = c.add_subparsers(dest="config_command", parser_class=_Parser, required=True)
    cc = csub.add_parser("convert",
                         help="rewrite a config of the original implementation in swarm2d's spelling")
    cc.add_argument("file", help="config file (or bundled name)")
    cc.add_argument("-o", "--output", help="output file (default: stdout)")
    cc.set_defaults(func=cmd_config_convert)
    p.add_argument("--version", action="version", version=f"swarm2d {_version()}")
    st = sub.add_parser("study", help="evolve every variant x seed, post-evaluate, compare (U tests)")
    st.add_argument("config", help="config file or bundled name")
    st.add_argument("--vary", action="append", required=True, metavar="KEY=V1,V2,...",
                    help="a config key and its values (JSON); several --vary: their cross product")
    st.add_argument("--seeds", type=int, default=3, help="runs per variant, run seeds SEED..SEED+K-1")
    st.add_argument("--post-trials", type=int, default=50, help="fresh trials of each run's best genome")
    st.add_argument("--post-seed", type=int, default=0, help="seed of the post-evaluation trials (as eval)")
    st.add_argument("--generations", type=int, help="override algorithm.generations")
    _common(st)
    st.set_defaults(func=cmd_study)
    return p


def _version() -> str:
    from swarm2d import __version__
    return __version__


def _post(sub, name: str, help_text: str, func, *, trials: bool = True, schedule: bool = False):
    """A post-evaluation subcommand: a run directory or genome file, trials, episode schedule."""
    p = sub.add_parser(name, help=help_text)
    p.add_argument("run", help="run directory or genome JSON file")
    if trials:
        p.add_argument("--trials", type=int_arg(1, BOUNDS["trials"]), default=50)
    if schedule:
        p.add_argument("--steps", type=int_arg(1, BOUNDS["evaluation_steps"]),
                       help="episode length (ticks), e.g. 8000")
        p.add_argument("--slots", type=int_arg(1, 10_000), help="task slots (e.g. 4 for A-B-A-B)")
    _common(p)
    p.set_defaults(func=func)
    return p


def _common(p: argparse.ArgumentParser, top: bool = False) -> None:
    d = argparse.SUPPRESS if not top else None
    p.add_argument("-n", "--ncpu", type=int_arg(1, 1024), default=d if not top else 1,
                   help="worker processes")
    p.add_argument("-r", "--resume", action="store_true", default=d if not top else False,
                   help="resume the run's newest checkpoint")
    p.add_argument("-v", "--verbose", action="store_true", default=d if not top else False)
    p.add_argument("--seed", type=int_arg(0, MAX_SEED), default=d)
    p.add_argument("--out", default=d, help="run / output directory")
    p.add_argument("--backend", type=backend_arg, default=d,
                   help="kinematic, numba2d (fast, compiled episodes), pymunk2d (2D) or pybullet3d (3D)")
    p.add_argument("--executor", choices=("serial", "process", "mpi", "dask"), default=d)
    p.add_argument("--set", action="append", metavar="PATH=VALUE", default=d,
                   help="override a config value (JSON), e.g. algorithm.population_size=50")


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # argparse: --help (0) or a bad argument (2, one line already printed)
        return int(exc.code or 0) if not isinstance(exc.code, str) else 2
    if args.command is None:
        if not args.cfg:
            parser.print_help()
            return 2
        args.config = args.cfg
        if args.eval or args.render:
            args.run = args.out or str(default_run_dir(Path(args.cfg).stem))
            args.trials, args.csv, args.stride, args.gif, args.fps = 50, None, 20, False, 20
            args.episode, args.steps, args.slots, args.camera = 0, None, None, "oblique"
            args.func = cmd_eval if args.eval else cmd_render
        else:
            args.generations = None
            args.func = cmd_evolve
    for key, default in (("seed", None), ("out", None), ("backend", None), ("executor", None), ("set", None),
                         ("ncpu", 1), ("resume", False), ("verbose", False)):
        if not hasattr(args, key):
            setattr(args, key, default)
    if args.func is not cmd_evolve and args.seed is None:
        args.seed = 0  # post-evaluation seeds; evolve takes the config's seed (or 0)
    # the error boundary of every command, those added later included (swarm2d/errors.py)
    try:
        return run_command(args.func, args)
    finally:
        _close_log()


if __name__ == "__main__":
    raise SystemExit(main())
