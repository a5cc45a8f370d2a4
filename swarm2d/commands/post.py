"""The post-evaluation commands: ``swarm2d eval``, ``render`` and ``analyze`` of a run's best genome (or a
genome file) on fresh trials, ``SeedTree(--seed).trial_seeds(EVAL_GENERATION, --trials)``.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from swarm2d.commands.common import (
    EVAL_GENERATION,
    VALIDATION_GENERATION,
    CLIError,
    eval_scores,
    executor_from_args,
    load_genome_args,
    newest_strategy,
    out_dir,
    print_table,
    stats_table,
    task_names,
)
from swarm2d.runfiles import RunDir, read_history_csv, write_csv_atomic

SELECTED_GENOME = "selected_genome.json"
"""What ``swarm2d select`` writes into the run directory (a genome file: ``eval``, ``analyze``, ``render``
and ``transfer`` take it)."""


def cmd_eval(args) -> int:
    """``swarm2d eval RUN``: per-task fitness statistics over ``--trials`` trials (``--csv``: per trial)."""
    from swarm2d.episode import EpisodeFitness
    from swarm2d.seeding import SeedTree
    from swarm2d.validation import check_runnable, check_writable_file
    if args.csv:
        check_writable_file(args.csv, "--csv")  # before the evaluation, not after it
    experiment, genome, info = load_genome_args(args)
    check_runnable(experiment, genome=genome, backend_from="--backend" if args.backend else "world.engine")
    fitness = EpisodeFitness(experiment)
    seeds = SeedTree(args.seed).trial_seeds(EVAL_GENERATION, args.trials)
    with executor_from_args(args) as ex:
        scores = eval_scores(fitness, genome, seeds, ex)
    names = task_names(experiment) + ["combined"]
    rows = stats_table(scores, names)
    trained = info.get("fitness")  # None: never scored in training (an ES centre, a hand-written file)
    print(f"{args.run}: {info.get('strategy')} genome "
          f"({'no training fitness' if trained is None else f'training fitness {trained}'}), "
          f"{args.trials} trials on {experiment.world.engine}")
    print_table(rows)
    if args.csv:
        write_csv_atomic(Path(args.csv), ["trial", *names],
                         ([t, *[f"{v:.6g}" for v in row]] for t, row in enumerate(scores)))
        print(f"wrote {args.csv}")
    return 0


def genome_key(genome) -> str:
    """An exact, hashable identity of a genome (a NEAT dict, an ES vector): its canonical JSON
    (:func:`neuro.strategy.encode_state`). ``repr`` is not one: numpy abbreviates arrays of more than
    1000 values, so two genomes that differ inside the elided middle would read as the same."""
    import json

    from neuro.strategy import encode_state
    return json.dumps(encode_state(genome), sort_keys=True)


def cmd_select(args) -> int:
    """``swarm2d select RUN``: the run's best-ever genome, the centre of its newest checkpoint's search
    distribution (the ES strategies: :meth:`neuro.strategy.Strategy.center`) and the ``--candidates`` best
    of that checkpoint's population (NEAT, GA: by their last training fitness), each on ``--trials``
    validation trials
    (``SeedTree(--seed).trial_seeds(VALIDATION_GENERATION, n)``: neither training's nor ``eval``'s seeds);
    the one with the highest mean combined fitness goes to ``RUN/selected_genome.json``, the table to
    ``RUN/selection.csv``. The best-ever genome is the one whose training evaluation (a few trials on the
    generation's shared seeds) was luckiest; this picks the one that does best on trials of its own."""
    from swarm2d.episode import EpisodeFitness
    from swarm2d.runfiles import save_genome
    from swarm2d.seeding import SeedTree
    from swarm2d.validation import check_runnable
    run_dir = Path(args.run)
    if not run_dir.is_dir():
        raise CLIError(f"{run_dir}: select needs a run directory (with checkpoints), not a genome file")
    experiment, best, info = load_genome_args(args)
    check_runnable(experiment, genome=best, backend_from="--backend" if args.backend else "world.engine")
    candidates = [("best-ever", best, info.get("fitness"))]
    newest = newest_strategy(experiment, run_dir)
    generation = info.get("generation") or 0
    if newest is not None:
        generation, strategy = newest
        pop, fit = getattr(strategy, "population", None), getattr(strategy, "fitness", None)
        seen = {genome_key(best)}
        centre = strategy.center()
        if centre is not None:  # an ES's mean: never evaluated in training
            seen.add(genome_key(centre))
            candidates.append((f"generation {generation} centre", centre, None))
        if pop and fit is not None:
            order = np.argsort(-np.nan_to_num(np.asarray(fit, dtype=np.float64), nan=-np.inf), kind="stable")
            for rank, i in enumerate(order[: args.candidates]):
                genome = pop[int(i)].to_dict() if hasattr(pop[int(i)], "to_dict") else pop[int(i)]
                if genome_key(genome) not in seen:
                    seen.add(genome_key(genome))
                    candidates.append((f"generation {generation} #{rank + 1}", genome, float(fit[int(i)])))
    fitness = EpisodeFitness(experiment)
    seeds = SeedTree(args.seed).trial_seeds(VALIDATION_GENERATION, args.trials)
    names = task_names(experiment) + ["combined"]
    rows = []
    with executor_from_args(args) as ex:
        for label, genome, train in candidates:
            scores = eval_scores(fitness, genome, seeds, ex)
            comb = scores[:, -1]
            rows.append((label, genome, train, float(np.nanmean(comb)), float(np.nanmedian(comb)),
                         [float(np.nanmedian(scores[:, k])) for k in range(len(names) - 1)]))
    pick = max(range(len(rows)), key=lambda k: (rows[k][3], -k))
    label, genome, train, mean, med, _ = rows[pick]
    save_genome(run_dir / SELECTED_GENOME, experiment, info.get("strategy") or "?", genome,
                float(train) if train is not None else float("nan"), int(generation))
    head = ["candidate", "training_fitness", "validation_mean", "validation_median",
            *[f"median_{n}" for n in names[:-1]], "selected"]
    write_csv_atomic(run_dir / "selection.csv", head,
                     ([r[0], f"{r[2]:.6g}" if r[2] is not None else "", f"{r[3]:.6g}", f"{r[4]:.6g}",
                       *[f"{v:.6g}" for v in r[5]], int(k == pick)] for k, r in enumerate(rows)))
    print(f"{run_dir}: {len(rows)} candidates on {args.trials} validation trials (combined fitness)")
    print(f"{'candidate':24s} {'training':>9s} {'val. mean':>9s} {'val. median':>11s}")
    for k, r in enumerate(rows):
        train_s = f"{r[2]:9.4f}" if r[2] is not None else f"{'?':>9s}"
        print(f"{r[0]:24s} {train_s} {r[3]:9.4f} {r[4]:11.4f}{'  <- selected' if k == pick else ''}")
    print(f"wrote {run_dir / SELECTED_GENOME} ({label}) and {run_dir / 'selection.csv'}; post-evaluate it "
          f"with swarm2d eval/analyze/transfer {run_dir / SELECTED_GENOME}")
    return 0


def cmd_render(args) -> int:
    """``swarm2d render RUN``: record one episode (``--episode``), save its trace, draw its frames."""
    from swarm2d.episode import EpisodeRunner
    from swarm2d.seeding import SeedTree
    from swarm2d.validation import check_runnable, check_writable_dir
    experiment, genome, _info = load_genome_args(args)
    if args.steps or args.slots:
        experiment = experiment.with_schedule(args.steps, args.slots)
    backend = experiment.world.engine
    check_runnable(experiment, backend, genome=genome,
                   backend_from="--backend" if args.backend else "world.engine")
    out = out_dir(args, "render")
    check_writable_dir(out, "--out")
    seed = SeedTree(args.seed).trial_seeds(EVAL_GENERATION, args.episode + 1)[args.episode]
    runner = EpisodeRunner(experiment, backend)
    frames3d = []
    if "visuals" in runner.world.backend.capabilities:
        frames3d = capture_3d_frames(runner, out / "frames3d", args.stride, args.camera)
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


def capture_3d_frames(runner, out: Path, stride: int, camera: str) -> list[Path]:
    """Register a world hook that renders the 3D backend every ``stride`` ticks into ``out`` (PNG)."""
    from matplotlib.image import imsave
    out.mkdir(parents=True, exist_ok=True)
    backend = runner.world.backend
    paths: list[Path] = []

    def hook(rec) -> None:
        if rec.t % stride:
            return
        backend.set_light_positions(np.asarray(rec.sensed.lights))
        backend.set_led_colors(np.asarray(rec.sensed.leds))
        path = out / f"frame_{rec.t:06d}.png"
        imsave(path, backend.render_frame(480, 360, camera=camera))
        paths.append(path)

    runner.world.hooks.append(hook)
    return paths


def cmd_analyze(args) -> int:
    """``swarm2d analyze RUN``: post-evaluate with recorded traces and write the chapter 5 figures."""
    from swarm2d.analysis.report import analyze
    from swarm2d.analysis.summary import LESION
    from swarm2d.config import Clamp
    from swarm2d.episode import EpisodeFitness
    from swarm2d.seeding import SeedTree
    run_dir = Path(args.run)
    from swarm2d.validation import check_runnable, check_writable_dir
    experiment, genome, _info = load_genome_args(args)
    if args.steps or args.slots:
        experiment = experiment.with_schedule(args.steps, args.slots)
    check_runnable(experiment, genome=genome, backend_from="--backend" if args.backend else "world.engine")
    check_writable_dir(out_dir(args, "analysis"), "--out")
    seeds = SeedTree(args.seed).trial_seeds(EVAL_GENERATION, args.trials)
    lesion = "IR_receiver" in experiment.world.robots.sensors and not args.no_lesion
    t0 = time.perf_counter()
    with executor_from_args(args) as ex:
        runs = [EpisodeFitness(experiment)]
        if lesion:  # the same trials with every IR receiver clamped at 0: does the swarm need its messages?
            runs.append(EpisodeFitness(experiment.with_clamps([Clamp.parse(LESION)])))
        futures = [[ex.submit(fitness.record, genome, s) for s in seeds] for fitness in runs]
        traces, *lesioned = [[f.result() for f in fs] for fs in futures]
    t_eval = time.perf_counter() - t0
    hist = RunDir(run_dir if run_dir.is_dir() else run_dir.parent).history  # a genome file in a run dir too
    history = read_history_csv(hist) if hist.is_file() else []
    out = out_dir(args, "analysis")
    summary = analyze(traces, history, out, experiment=experiment.algorithm.fitness_function,
                      task_names=task_names(experiment), lesioned=lesioned[0] if lesioned else None)
    print(summary)
    again = f" (and again lesioned, {LESION})" if lesion else ""
    print(f"post-evaluation of {args.trials} trials{again}: {t_eval:.1f} s; figures in {out} "
          f"(total {time.perf_counter() - t0:.1f} s)")
    return 0
