"""``swarm2d evolve``: a run from its config (or resumed, ``-r``) into its run directory.

Ctrl-C or SIGTERM writes a checkpoint of the last completed generation first and exits with 130.
"""

from __future__ import annotations

import contextlib
import json
import logging
import sys
import time
from pathlib import Path

from swarm2d.commands.common import CLIError, executor_from_args, fmt_time, load_experiment_args, start_log
from swarm2d.commands.interrupts import terminate_as_interrupt
from swarm2d.runfiles import RunDir, default_run_dir, save_genome, write_history_csv

log = logging.getLogger("swarm2d")


def cmd_evolve(args) -> int:
    """``swarm2d evolve CONFIG [-r] [--out DIR] ...``: evolve, writing the run directory
    (:mod:`swarm2d.runfiles`) after every generation; 0, or 130 when interrupted."""
    from swarm2d.config import read_json, run_experiment
    from swarm2d.episode import EpisodeFitness
    from swarm2d.evolution import make_experiment_strategy, run, strategy_from_run
    from swarm2d.validation import check_run_config, check_runnable, check_writable_dir

    init_from = getattr(args, "init_from", None)
    if args.resume:  # before the config is read: these conflicts are what a user has to hear first
        if init_from:
            raise CLIError("--init-from starts a run and -r resumes one (a run started with --init-from "
                           "resumes from its own checkpoints)")
        if args.set or args.backend or getattr(args, "clamp", None):
            raise CLIError("-r resumes the run's saved config (config.json); --set, --backend and --clamp "
                           "cannot change it (start a new run with --out instead)")
    experiment = load_experiment_args(args)
    out = Path(args.out) if args.out else default_run_dir(experiment.name)
    files = RunDir(out)
    cfg_path = files.config
    if args.resume:
        if not cfg_path.is_file():
            raise CLIError(f"{out}: nothing to resume (no config.json); run without -r to start")
        saved_doc = read_json(cfg_path)
        seed, saved = check_run_config(saved_doc, str(cfg_path))
        init_from = _saved_init_from(saved_doc, cfg_path)  # re-applied only while no checkpoint exists
        experiment = run_experiment(saved, name=experiment.name, source=str(cfg_path))
        if args.seed is not None and args.seed != seed:
            raise CLIError(f"--seed {args.seed} differs from the run's seed {seed} ({cfg_path})")
    else:
        if files.holds_checkpoints():
            raise CLIError(f"{out}: already holds a run; resume it with -r or choose another --out")
        seed = args.seed if args.seed is not None else int(experiment.algorithm.extra.get("seed", 0))
    alg = experiment.algorithm
    generations = args.generations or alg.generations
    check_runnable(experiment)  # one world, one genome, one tick: config errors now, not in generation 1
    check_writable_dir(out, "--out")
    files.remove_stale_temporaries()  # left by a write that was killed
    start_log(files.log, args.verbose)
    strategy = make_experiment_strategy(experiment)
    origin = None
    if init_from and not files.holds_checkpoints():
        strategy, source, done = strategy_from_run(strategy, init_from)
        origin = {"checkpoint": str(Path(source).resolve()), "generation": done}
        plural = "" if done == 1 else "s"
        print(f"starting from {source} ({done} generation{plural} of its run)"
              f"{_changes(source, experiment.raw)}", flush=True)
    if not args.resume:
        files.write_config(seed, experiment.raw, origin)
    fitness = EpisodeFitness(experiment)
    t_start = time.perf_counter()
    history_path = files.history
    current = {"strategy": strategy}  # replaced by the strategy restored from the checkpoint on resume
    rows: list[dict] = []
    n_resumed = [0]

    def write_best(strat, g: int) -> None:
        try:
            genome, fit = strat.best()
        except RuntimeError:
            return
        save_genome(files.best_genome, experiment, strat.name, genome, float(fit), g)

    def resumed(history: list[dict], strat) -> None:
        """history.csv and best_genome.json as of the checkpoint (a kill may have left them behind it or
        ahead of it)."""
        current["strategy"] = strat
        rows[:] = history
        n_resumed[0] = len(history)
        write_history_csv(history_path, rows)
        write_best(strat, len(history))
        print(f"resumed from the checkpoint of generation {len(history)}", flush=True)

    def progress(rec: dict) -> None:
        rows.append(rec)
        write_history_csv(history_path, rows)
        if rec["n_failed"] == alg.population_size:
            raise CLIError(f"every genome failed in generation {int(rec['generation']) + 1}; the errors are "
                           f"in {files.log}")
        g = int(rec["generation"]) + 1
        per_gen = (time.perf_counter() - t_start) / max(1, len(rows) - n_resumed[0])
        eta = max(per_gen, 0.0) * (generations - g)
        if getattr(args, "max_time", None) is not None:  # or the rest of the budget, if that ends it first
            eta = min(eta, max(0.0, args.max_time - sum(r["wall_time_s"] for r in rows)))
        species = f"  species {rec['species']:3d}" if "species" in rec else ""
        print(f"gen {g:4d}/{generations}  best {rec['best']:.4f}  mean {rec['mean']:.4f}  "
              f"best-ever {rec['best_ever']:.4f}{species}  {rec['evals_per_s'] * alg.num_evaluations:7.1f} "
              f"episodes/s  ETA {fmt_time(eta)}", flush=True)
        log.info("generation %d: %s", g, json.dumps(rec))
        # the best genome so far, after every generation: an interrupted run can be evaluated too
        write_best(current["strategy"], g)

    try:
        with terminate_as_interrupt(), executor_from_args(args) as ex:
            result = run(strategy, fitness, generations, trials=alg.num_evaluations, seed_tree=seed,
                         executor=ex, checkpoint_dir=files.checkpoints, every=alg.checkpoint_every,
                         keep=alg.checkpoint_keep, resume=args.resume, progress=progress,
                         config=experiment.raw, batch_size=alg.extra.get("batch_size"),
                         seeds=alg.evaluation.seeds, reevaluate=alg.evaluation.reevaluate_elites,
                         reevaluate_trials=alg.evaluation.reevaluate_trials,
                         batch_timeout=alg.extra.get("batch_timeout_s"), on_resume=resumed,
                         max_time=getattr(args, "max_time", None))
            write_history_csv(history_path, result.history)  # still covered: a SIGTERM here is an interrupt
            if result.best_genome is not None:
                save_genome(files.best_genome, experiment, result.strategy.name, result.best_genome,
                            float(result.best_fitness), result.generations)
    except KeyboardInterrupt:
        args._interrupt_reported = True  # a further Ctrl-C ends quietly (errors.run_command)
        with contextlib.suppress(KeyboardInterrupt):
            print(interrupted_message(args, out), file=sys.stderr, flush=True)
        return 130
    budget = (f" (its --max-time of {fmt_time(args.max_time)} is spent; a larger one resumes it with -r)"
              if result.out_of_time else "")
    print(f"done: {result.generations} generations{budget}, best fitness {result.best_fitness:.4f}; "
          f"run directory {out}")
    return 0


def _changes(checkpoint: Path, raw) -> str:
    """``"; this run's config differs at a, b"`` from the config of the run that wrote ``checkpoint``
    (its run directory's config.json), or ``""`` when that is not found."""
    from swarm2d.evolution import differences
    from swarm2d.runfiles import RunDir
    cfg = RunDir(Path(checkpoint).resolve().parent.parent).config
    try:
        source = json.loads(cfg.read_text(encoding="utf-8"))["experiment"]
    except (OSError, ValueError, KeyError, TypeError):
        return ""
    diff = differences(source, raw)
    if not diff:
        return "; the same config"
    more = f" and {len(diff) - 5} more" if len(diff) > 5 else ""
    return f"; this run's config differs at {', '.join(diff[:5])}{more}"


def _saved_init_from(doc, cfg_path: Path) -> str | None:
    """The checkpoint a resumed run was started from (``config.json``'s ``init_from``), or None."""
    origin = doc.get("init_from")
    if origin is None:
        return None
    if not isinstance(origin, dict) or not isinstance(origin.get("checkpoint"), str):
        raise CLIError(f"{cfg_path}: init_from: expected {{\"checkpoint\": file, \"generation\": n}}, got "
                       f"{str(origin)[:60]}")
    return origin["checkpoint"]


def interrupted_message(args, out: Path) -> str:
    """What an interrupted evolve leaves behind, read from the disk (not from what was intended)."""
    newest = RunDir(out).newest_checkpoint()
    if newest is None:
        return (f"interrupted before the first generation completed: no checkpoint was written; start it "
                f"again with swarm2d evolve {args.config} -r --out {out}")
    g, path = newest
    return (f"interrupted: the newest checkpoint is {path} ({g} generation(s) completed; the generation in "
            f"flight is lost); resume with swarm2d evolve {args.config} -r --out {out}")
