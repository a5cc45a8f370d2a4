"""The post-evaluation commands: ``swarm2d eval``, ``render`` and ``analyze`` of a run's best genome (or a
genome file) on fresh trials, ``SeedTree(--seed).trial_seeds(EVAL_GENERATION, --trials)``.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from swarm2d.commands.common import (
    EVAL_GENERATION,
    eval_scores,
    executor_from_args,
    load_genome_args,
    out_dir,
    print_table,
    stats_table,
    task_names,
)
from swarm2d.runfiles import RunDir, read_history_csv, write_csv_atomic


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
    print(f"{args.run}: {info.get('strategy')} genome (training fitness {info.get('fitness')}), "
          f"{args.trials} trials on {experiment.world.engine}")
    print_table(rows)
    if args.csv:
        write_csv_atomic(Path(args.csv), ["trial", *names],
                         ([t, *[f"{v:.6g}" for v in row]] for t, row in enumerate(scores)))
        print(f"wrote {args.csv}")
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
    t0 = time.perf_counter()
    with executor_from_args(args) as ex:
        fitness = EpisodeFitness(experiment)
        futures = [ex.submit(fitness.record, genome, s) for s in seeds]
        traces = [f.result() for f in futures]
    t_eval = time.perf_counter() - t0
    history = read_history_csv(RunDir(run_dir).history) if run_dir.is_dir() else []
    out = out_dir(args, "analysis")
    summary = analyze(traces, history, out, experiment=experiment.algorithm.fitness_function,
                      task_names=task_names(experiment))
    print(summary)
    print(f"post-evaluation of {args.trials} trials: {t_eval:.1f} s; figures in {out} "
          f"(total {time.perf_counter() - t0:.1f} s)")
    return 0
