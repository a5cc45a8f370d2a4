"""``swarm2d study``: compare settings honestly (several seeds per setting, fresh post-evaluation, U tests).

One config, one or more ``--vary KEY=V1,V2,...`` (the variants are the cross product of all of them),
``--seeds K`` evolution runs per variant. Every variant x seed is an ordinary ``swarm2d evolve`` run (the
same code path, :func:`swarm2d.commands.evolve.cmd_evolve`, the same executors, checkpoints and files) in
its own directory; rerunning the same command skips the finished runs and resumes the unfinished ones from
their checkpoints. Then each run's best genome (``--post-genome centre``: an ES run's last distribution
centre, :meth:`neuro.strategy.Strategy.center`) is post-evaluated on the same ``--post-trials`` fresh trials
(``SeedTree(post_seed).trial_seeds(EVAL_GENERATION, n)``, exactly what ``swarm2d eval RUN --trials n``
uses; ``--post-set PATH=VALUE`` changes the config of this post-evaluation only, e.g. ``--post-set
'algorithm.fitness_params={}'`` scores variants of the fitness constants on one scale, the thesis's), and
the study writes, into ``--out``::

    study.json              what was run (config, --set, --vary, seeds, generations, post-evaluation,
                            --init-from)
    runs/LABEL/seedS/       the evolve run directories (config.json, history.csv, checkpoints/, ...)
    generations.csv         long format: variant, seed, generation, best, mean, best_so_far,
                            wall_time_s (cumulative), evaluations (cumulative)
    post_eval.csv           variant, seed, trial, one column per task and "combined"
    summary.csv / .md       per variant and task: median [q1, q3] over all post-evaluation trials of all
                            runs, and the median of the runs' medians
    pvalues.csv             per task and pair of variants: two-sided Mann-Whitney U tests
    runs.csv                per run: generations and generation time spent, evaluations, the training
                            best-ever and the generation that found it, the post-evaluation medians
                            (also a table of summary.md)
    curves.png / .svg       median and interquartile band over the seeds of best-so-far and of the
                            population mean, per variant, against generations and against wall time
    post_eval.png / .svg    post-evaluation boxplots per variant, one panel per task

The statistics, tables and figures: :mod:`swarm2d.study`.
"""

from __future__ import annotations

import argparse
import json
import logging
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from swarm2d.commands.common import (
    EVAL_GENERATION,
    CLIError,
    cli_overrides,
    executor_from_args,
    fmt_time,
    newest_strategy,
    task_names,
)
from swarm2d.errors import ConfigError
from swarm2d.runfiles import (
    RunDir,
    load_genome,
    read_history_csv,
    write_csv_atomic,
    write_json_atomic,
    write_text_atomic,
)
from swarm2d.study import (
    Variant,
    best_so_far,
    format_markdown,
    format_table,
    format_value,
    linked_keys,
    make_variants,
    pairwise_tests,
    plot_curves,
    plot_post_boxplots,
    run_summary,
    summarize,
)

__all__ = ["cmd_study", "parse_vary", "split_values"]


STUDY_FORMAT = "swarm2d-study"
DONE_FILE = "study_done.json"
POST_FILE = "post_eval.json"


# -- --vary ------------------------------------------------------------------------------------------------

def split_values(raw: str) -> list[str]:
    """Split ``V1,V2,...`` at the commas outside brackets, braces and quotes (values may be JSON lists)."""
    out, depth, quote, cur = [], 0, False, []
    for ch in raw:
        if ch == '"':
            quote = not quote
        elif not quote and ch in "[{":
            depth += 1
        elif not quote and ch in "]}":
            depth -= 1
        if ch == "," and depth == 0 and not quote:
            out.append("".join(cur))
            cur = []
        else:
            cur.append(ch)
    out.append("".join(cur))
    return [v.strip() for v in out]


def _parse_value(raw: str) -> Any:
    try:
        return json.loads(raw)
    except json.JSONDecodeError:
        return raw


def parse_vary(items: Sequence[str]) -> list[tuple[str, list[Any]]]:
    """``["KEY=V1,V2", ...]`` -> ``[(KEY, [V1, V2]), ...]`` (values parsed as JSON, else strings).

    Raises:
        CLIError: a malformed item, an empty value or a key given twice (one line naming it).
    """
    out: list[tuple[str, list[Any]]] = []
    for item in items:
        key, sep, raw = item.partition("=")
        key = key.strip()
        if not sep or not key:
            raise CLIError(f"--vary {item!r}: expected KEY=V1,V2,... "
                           f"(e.g. topology.learning_rule.decay=0,0.01)")
        values = split_values(raw)
        if any(v == "" for v in values):
            raise CLIError(f"--vary {key}: empty value in {raw!r}")
        parsed = [_parse_value(v) for v in values]
        if len({json.dumps(v, sort_keys=True) for v in parsed}) != len(parsed):
            raise CLIError(f"--vary {key}: a value is given twice in {raw!r}")
        paths = linked_keys(key)
        if any(not p for p in paths):
            raise CLIError(f"--vary {key}: an empty path in a linked key (expected K1+K2=V1,V2,...)")
        if len(set(paths)) != len(paths) or set(paths) & {p for k, _ in out for p in linked_keys(k)}:
            raise CLIError(f"--vary {key}: a key is given twice (put all values in one --vary)")
        out.append((key, parsed))
    return out


# -- the command ---------------------------------------------------------------------------------------------

def _canonical(obj: Any) -> str:
    return json.dumps(obj, sort_keys=True, separators=(",", ":"))


# -- the command ---------------------------------------------------------------------------------------------

@dataclass
class _Run:
    variant: Variant
    seed: int
    dir: Path
    experiment: Any


def _plan(args) -> tuple[Any, list[Variant], list[_Run], Path]:
    """Validate everything before any work: the config, every variant's config, the run directories."""
    from swarm2d.config import load_experiment, read_json
    if args.seeds < 1:
        raise CLIError(f"--seeds must be >= 1, got {args.seeds}")
    if args.post_trials < 1:
        raise CLIError(f"--post-trials must be >= 1, got {args.post_trials}")
    if args.generations is not None and args.generations < 1:
        raise CLIError(f"--generations must be >= 1, got {args.generations}")
    base_sets = cli_overrides(args)  # before the variant's own
    clamps = getattr(args, "clamp", None) or ()

    def load(sets):  # --set and --backend, the variant's keys, then --clamp (as evolve applies them)
        return load_experiment(args.config, sets).with_clamps(clamps)

    base = load(base_sets)
    vary = parse_vary(args.vary)
    variants = make_variants(vary)
    experiments = {}
    for v in variants:
        for key, value in v.assignments:  # each key (with its linked paths) alone first: the error names it
            try:
                sets = [f"{k}={json.dumps(value)}" for k in linked_keys(key)]
                load(base_sets + sets)
            except ConfigError as exc:
                raise CLIError(f"--vary {key}={format_value(value)}: {exc.path}: {exc.message}") from None
        try:
            experiments[v.label] = load(base_sets + v.overrides)
        except ConfigError as exc:
            raise CLIError(f"--vary {v.label}: {exc.path}: {exc.message}") from None
        try:  # the post-evaluation's config, checked before any run
            experiments[v.label].with_assignments(list(args.post_set))
        except ConfigError as exc:
            raise CLIError(f"--post-set (variant {v.label}): {exc.path}: {exc.message}") from None
    out = Path(args.out) if args.out else Path("runs") / f"study_{base.name}"
    seed0 = int(args.seed or 0)
    runs = []
    for s in range(seed0, seed0 + args.seeds):
        for v in variants:
            d = out / "runs" / v.dir_name / f"seed{s}"
            exp = experiments[v.label]
            cfg = RunDir(d).config
            if cfg.is_file():
                saved = read_json(cfg)
                if (not isinstance(saved, dict) or saved.get("seed") != s
                        or _canonical(saved.get("experiment")) != _canonical(exp.raw)):
                    raise CLIError(f"{d}: holds a run of another configuration or seed than this study's "
                                   f"(changed --set, --vary values or --backend?); choose another --out")
            runs.append(_Run(v, s, d, exp))
    return base, variants, runs, out


def _generations(args, run: _Run) -> int:
    return int(args.generations or run.experiment.algorithm.generations)


def _finished(run: _Run, generations: int, max_time: float | None = None) -> bool:
    """The run has its generations, or has spent a ``max_time`` budget at least as large."""
    from swarm2d.config import read_json
    p = run.dir / DONE_FILE
    if not p.is_file():
        return False
    try:
        done = read_json(p)
        spent = done.get("max_time_s")
        return (int(done.get("generations", 0)) >= generations
                or (max_time is not None and spent is not None and float(spent) >= max_time))
    except (ConfigError, AttributeError, TypeError, ValueError):
        return False


def _evolve(args, run: _Run, generations: int) -> int:
    """One run through ``swarm2d evolve`` itself (fresh, or ``-r`` when its directory holds one)."""
    from swarm2d.commands.evolve import cmd_evolve
    resume = RunDir(run.dir).config.is_file()
    sets = cli_overrides(args) + run.variant.overrides  # the order _plan validated (a --vary beats --backend)
    ev = argparse.Namespace(
        config=args.config, set=None if resume else sets, backend=None, out=str(run.dir), resume=resume,
        clamp=None if resume else getattr(args, "clamp", None),
        seed=run.seed, generations=generations, verbose=args.verbose, executor=args.executor, ncpu=args.ncpu,
        max_time=args.max_time, init_from=None if resume else getattr(args, "init_from", None))
    root = logging.getLogger()
    handlers = list(root.handlers)
    try:
        return cmd_evolve(ev)
    finally:  # cmd_evolve adds a log.txt handler per run: keep one run's log out of the next one's
        for h in root.handlers[:]:
            if h not in handlers:
                root.removeHandler(h)
                h.close()


def _post_evaluate(runs: list[_Run], args, names_of) -> dict[int, np.ndarray]:
    """``{index: (trials, k) scores}`` of each run's best genome on the study's fresh trials (cached in
    the run directory as post_eval.json, keyed by the trials, the seed and the genome)."""
    from swarm2d.config import read_json
    from swarm2d.episode import EpisodeFitness
    from swarm2d.evaluation import worker_count
    from swarm2d.seeding import SeedTree
    seeds = SeedTree(args.post_seed).trial_seeds(EVAL_GENERATION, args.post_trials)
    out: dict[int, np.ndarray] = {}
    todo = []
    for i, run in enumerate(runs):
        genome_file = RunDir(run.dir).best_genome
        g = read_json(genome_file)
        key = {"trials": args.post_trials, "post_seed": args.post_seed, "post_set": list(args.post_set),
               "genome_generation": g.get("generation"), "genome_fitness": g.get("fitness")}
        if args.post_genome == "centre":  # the centre is the newest checkpoint's: key it by that generation
            newest = RunDir(run.dir).newest_checkpoint()
            key["centre_of"] = newest[0] if newest is not None else None
        cache = run.dir / POST_FILE
        if cache.is_file():
            c = read_json(cache)
            if isinstance(c, dict) and c.get("key") == key:
                out[i] = np.array(c["scores"], dtype=np.float64)
                continue
        todo.append((i, run, key))
    if not todo:
        return out
    with executor_from_args(args) as ex:
        chunks = max(1, 2 * worker_count(ex)) if args.ncpu > 1 or args.executor else 1
        size = math.ceil(len(seeds) / chunks)
        for n, (i, run, key) in enumerate(todo):
            t0 = time.perf_counter()
            experiment, genome, _info = load_genome(str(run.dir))
            if args.post_genome == "centre":
                newest = newest_strategy(experiment, run.dir)
                centre = newest[1].center() if newest is not None else None
                genome = genome if centre is None else centre
            if args.post_set:
                experiment = experiment.with_assignments(list(args.post_set))
            fitness = EpisodeFitness(experiment)
            futures = [ex.submit(fitness.scores, genome, seeds[k:k + size])
                       for k in range(0, len(seeds), size)]
            scores = np.vstack([f.result() for f in futures])
            write_json_atomic(run.dir / POST_FILE, {"key": key, "names": names_of(experiment),
                                                    "scores": [[None if not math.isfinite(v) else v
                                                                for v in row] for row in scores.tolist()]})
            out[i] = scores
            print(f"post-evaluation {n + 1}/{len(todo)}: {run.variant.label} seed {run.seed}: combined "
                  f"median {np.nanmedian(scores[:, -1]):.4f} over {len(seeds)} trials "
                  f"({time.perf_counter() - t0:.1f} s)", flush=True)
    return out


def cmd_study(args) -> int:
    """The ``swarm2d study`` command (see the module docstring).

    Returns:
        0, or 130 when interrupted (Ctrl-C, SIGTERM during a run): rerun the same command to continue.
    """
    try:
        return _main(args)
    except KeyboardInterrupt:
        print("study interrupted; rerun the same command to continue", flush=True)
        return 130


def _main(args) -> int:
    base, variants, runs, out = _plan(args)
    out.mkdir(parents=True, exist_ok=True)
    write_json_atomic(out / "study.json", {
        "format": STUDY_FORMAT, "version": 1, "config": str(args.config), "set": list(args.set or []),
        "backend": args.backend, "vary": list(args.vary), "seeds": [r.seed for r in runs[:: len(variants)]],
        "generations": args.generations, "max_time_s": args.max_time, "post_trials": args.post_trials,
        "post_seed": args.post_seed, "post_set": list(args.post_set), "post_genome": args.post_genome,
        "init_from": getattr(args, "init_from", None),
        "variants": [{"label": v.label, "set": v.overrides, "dir": f"runs/{v.dir_name}"}
                     for v in variants]})
    print(f"study {out}: {len(variants)} variant(s) x {args.seeds} seed(s) = {len(runs)} runs of "
          f"{base.name}: " + "; ".join(v.label for v in variants), flush=True)

    # 1. the runs (seed-major, so that an interrupted study has compared every variant on the first seeds)
    t_study = time.perf_counter()
    spent, executed = 0.0, 0
    for k, run in enumerate(runs):
        gens = _generations(args, run)
        tag = f"[run {k + 1}/{len(runs)}] {run.variant.label} seed {run.seed}"
        if _finished(run, gens, args.max_time):
            print(f"{tag}: finished ({gens} generations), skipped", flush=True)
            continue
        remaining = sum(1 for r in runs[k:] if not _finished(r, _generations(args, r), args.max_time))
        eta = f", study ETA {fmt_time(spent / executed * remaining)}" if executed else ""
        action = "resuming" if RunDir(run.dir).config.is_file() else "starting"
        print(f"{tag}: {action} ({gens} generations){eta}", flush=True)
        t0 = time.perf_counter()
        rc = _evolve(args, run, gens)
        if rc != 0:
            print(f"study interrupted at {tag}; rerun the same command to continue", flush=True)
            return rc
        spent += time.perf_counter() - t0
        executed += 1
        newest = RunDir(run.dir).newest_checkpoint()  # fewer than gens when the --max-time budget ended it
        write_json_atomic(run.dir / DONE_FILE, {"generations": newest[0] if newest else gens,
                                                "max_time_s": args.max_time})

    # 2. post-evaluation on the same fresh trials for every run
    names_of = lambda e: task_names(e) + ["combined"]  # noqa: E731
    names = names_of(base)
    scores = _post_evaluate(runs, args, names_of)

    # 3. tables and figures
    gen_rows, run_rows = [], []
    curves: dict[str, list[dict]] = {v.label: [] for v in variants}
    for i, run in enumerate(runs):
        hist = read_history_csv(RunDir(run.dir).history)
        if not hist:
            raise CLIError(f"{run.dir}: no history.csv (the run did not complete a generation)")
        run_rows.append(run_summary(run.variant.label, run.seed, hist, scores[i], names))
        best = np.array([h["best"] for h in hist])
        mean = np.array([h["mean"] for h in hist])
        bsf = best_so_far(best)
        wall = np.cumsum([h.get("wall_time_s", math.nan) for h in hist])
        for h, b, w in zip(hist, bsf, wall, strict=True):
            gen_rows.append({"variant": run.variant.label, "seed": run.seed,
                             "generation": int(h["generation"]), "best": h["best"], "mean": h["mean"],
                             "best_so_far": float(b), "wall_time_s": float(w),
                             "evaluations": int(h["evaluations"])})
        curves[run.variant.label].append({"gen": np.array([h["generation"] for h in hist]),
                                          "best_so_far": bsf, "mean": mean, "wall": wall})
    write_csv_atomic(out / "generations.csv", ["variant", "seed", "generation", "best", "mean", "best_so_far",
                                         "wall_time_s", "evaluations"], gen_rows)
    post_rows = []
    post: dict[str, list[np.ndarray]] = {v.label: [] for v in variants}
    for i, run in enumerate(runs):
        post[run.variant.label].append(scores[i])
        for t, row in enumerate(scores[i]):
            post_rows.append({"variant": run.variant.label, "seed": run.seed, "trial": t,
                              **{n: float(x) for n, x in zip(names, row, strict=True)}})
    write_csv_atomic(out / "post_eval.csv", ["variant", "seed", "trial", *names], post_rows)
    summary = summarize(post, names)
    tests = pairwise_tests(post, names)
    write_csv_atomic(out / "summary.csv", list(summary[0]), summary)
    write_csv_atomic(out / "pvalues.csv", ["task", "variant_a", "variant_b", "U_trials", "p_trials", "U_runs",
                                     "p_runs"], tests)
    write_csv_atomic(out / "runs.csv", list(run_rows[0]), run_rows)
    md = format_markdown(summary, tests, names, args.post_trials, args.seeds, run_rows, args.post_genome)
    write_text_atomic(out / "summary.md", md)
    from swarm2d import plots
    plots.save_figure(plot_curves(curves, base.name), out / "curves")
    plots.save_figure(plot_post_boxplots(post, names, args.post_trials), out / "post_eval")
    print(format_table(summary, tests, names, args.post_trials))
    print(f"study done in {fmt_time(time.perf_counter() - t_study)}; wrote {out / 'generations.csv'}, "
          f"runs.csv, post_eval.csv, summary.csv, summary.md, pvalues.csv, curves.png, post_eval.png")
    return 0
