"""``swarm2d study``: compare settings honestly (several seeds per setting, fresh post-evaluation, U tests).

One config, one or more ``--vary KEY=V1,V2,...`` (the variants are the cross product of all of them),
``--seeds K`` evolution runs per variant. Every variant x seed is an ordinary ``swarm2d evolve`` run (the
same code path, :func:`swarm2d.cli.cmd_evolve`, the same executors, checkpoints and files) in its own
directory; rerunning the same command skips the finished runs and resumes the unfinished ones from their
checkpoints. Then each run's best genome is post-evaluated on the same ``--post-trials`` fresh trials
(``SeedTree(post_seed).trial_seeds(EVAL_GENERATION, n)``, exactly what ``swarm2d eval RUN --trials n``
uses), and the study writes, into ``--out``::

    study.json              what was run (config, --set, --vary, seeds, generations, post-evaluation)
    runs/LABEL/seedS/       the evolve run directories (config.json, history.csv, checkpoints/, ...)
    generations.csv         long format: variant, seed, generation, best, mean, best_so_far,
                            wall_time_s (cumulative), evaluations (cumulative)
    post_eval.csv           variant, seed, trial, one column per task and "combined"
    summary.csv / .md       per variant and task: median [q1, q3] over all post-evaluation trials of all
                            runs, and the median of the runs' medians
    pvalues.csv             per task and pair of variants: two-sided Mann-Whitney U tests
    curves.png / .svg       median and interquartile band over the seeds of best-so-far and of the
                            population mean, per variant, against generations and against wall time
    post_eval.png / .svg    post-evaluation boxplots per variant, one panel per task

Two p-values per pair (docs/evolution.md, "Studies"): ``p_trials`` pools every post-evaluation trial of
every run of a variant (do the variants' best genomes score differently on fresh trials?), ``p_runs``
compares the per-run medians (is the difference reproducible across evolutionary runs? the run is the
experimental unit; with few seeds this test has little power: 3 vs 3 runs cannot go below p = 0.08).
"""

from __future__ import annotations

import argparse
import csv
import itertools
import json
import logging
import math
import os
import re
import time
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from swarm2d.errors import ConfigError

__all__ = ["Variant", "parse_vary", "split_values", "make_variants", "main", "best_so_far",
           "band_over_time", "summarize", "pairwise_tests"]

STUDY_FORMAT = "swarm2d-study"
DONE_FILE = "study_done.json"
POST_FILE = "post_eval.json"


# -- variants ----------------------------------------------------------------------------------------------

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
    from swarm2d.cli import CLIError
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
        if key in (k for k, _ in out):
            raise CLIError(f"--vary {key}: the key is given twice (put all values in one --vary)")
        out.append((key, parsed))
    return out


@dataclass(frozen=True)
class Variant:
    """One point of the cross product of the ``--vary`` values.

    Attributes:
        label: display name and directory name, e.g. ``decay=0.01`` (the keys' last components, or more
            of the key where two keys end alike).
        assignments: ``((KEY, value), ...)`` in ``--vary`` order.
    """

    label: str
    assignments: tuple[tuple[str, Any], ...]

    @property
    def overrides(self) -> list[str]:
        """The ``--set`` strings of this variant."""
        return [f"{k}={json.dumps(v)}" for k, v in self.assignments]


def _short_keys(keys: Sequence[str]) -> list[str]:
    """The shortest dotted suffix of each key that no other key ends with."""
    parts = [k.split(".") for k in keys]
    out = []
    for p in parts:
        for n in range(1, len(p) + 1):
            suffix = p[-n:]
            if sum(1 for q in parts if q[-n:] == suffix) == 1:
                out.append(".".join(suffix))
                break
        else:
            out.append(".".join(p))
    return out


def _fmt_value(v: Any) -> str:
    return v if isinstance(v, str) else json.dumps(v, separators=(",", ":"))


def make_variants(vary: Sequence[tuple[str, list[Any]]]) -> list[Variant]:
    """The cross product of the ``--vary`` values, the first key varying slowest."""
    keys = [k for k, _ in vary]
    short = _short_keys(keys)
    out = []
    for combo in itertools.product(*(vals for _, vals in vary)):
        label = ",".join(f"{s}={_fmt_value(v)}" for s, v in zip(short, combo, strict=True))
        out.append(Variant(label=label, assignments=tuple(zip(keys, combo, strict=True))))
    return out


def _dir_name(label: str) -> str:
    return re.sub(r"[^A-Za-z0-9._=,+-]", "_", label)


# -- statistics ----------------------------------------------------------------------------------------------

def best_so_far(best: Sequence[float]) -> np.ndarray:
    """Running maximum of the per-generation best (NaN and -inf generations do not count)."""
    b = np.asarray(best, dtype=np.float64)
    b = np.where(np.isnan(b), -np.inf, b)
    return np.maximum.accumulate(b) if b.size else b


def band_over_time(times: Sequence[np.ndarray], values: Sequence[np.ndarray], grid: np.ndarray):
    """Quartiles over runs of step functions of wall time.

    Run ``r`` has value ``values[r][k]`` from ``times[r][k]`` (its ``k``-th generation done) on, NaN before
    its first generation, and keeps its last value after its end.

    Returns:
        ``(q1, median, q3)``, each ``(len(grid),)``.
    """
    from swarm2d.analysis import quartiles
    stack = np.full((len(times), grid.size), np.nan)
    for r, (t, v) in enumerate(zip(times, values, strict=True)):
        t = np.asarray(t, dtype=np.float64)
        v = np.asarray(v, dtype=np.float64)
        if t.size == 0:
            continue
        k = np.searchsorted(t, grid, side="right") - 1
        stack[r] = np.where(k >= 0, v[np.maximum(k, 0)], np.nan)
    stack = np.where(np.isfinite(stack), stack, np.nan)
    with warnings.catch_warnings():  # grid points before any run's first generation: NaN, no warning
        warnings.simplefilter("ignore", RuntimeWarning)
        return quartiles(stack, axis=0)


def _clean(x: np.ndarray) -> np.ndarray:
    x = np.asarray(x, dtype=np.float64).ravel()
    return x[np.isfinite(x)]


def summarize(post: dict[str, list[np.ndarray]], names: Sequence[str]) -> list[dict]:
    """Per variant and column: runs, trials, median, q1, q3 of all trials, median of the run medians.

    Args:
        post: ``{variant label: [(trials, k) scores of each run]}``.
        names: the ``k`` column names.
    """
    rows = []
    for label, runs in post.items():
        for j, name in enumerate(names):
            pooled = _clean(np.concatenate([r[:, j] for r in runs])) if runs else np.zeros(0)
            meds = _clean(np.array([np.median(_clean(r[:, j])) if _clean(r[:, j]).size else np.nan
                                    for r in runs]))
            q1, med, q3 = np.percentile(pooled, [25, 50, 75]) if pooled.size else (math.nan,) * 3
            rows.append({"variant": label, "task": name, "runs": len(runs), "trials": int(pooled.size),
                         "median": float(med), "q1": float(q1), "q3": float(q3),
                         "run_median": float(np.median(meds)) if meds.size else math.nan})
    return rows


def pairwise_tests(post: dict[str, list[np.ndarray]], names: Sequence[str]) -> list[dict]:
    """Two-sided Mann-Whitney U tests (normal approximation, tie correction,
    :func:`swarm2d.transfer.mann_whitney_u`) for every task and pair of variants: on all post-evaluation
    trials (``U_trials``, ``p_trials``) and on the per-run medians (``U_runs``, ``p_runs``)."""
    from swarm2d.transfer import mann_whitney_u
    rows = []
    labels = list(post)
    for j, name in enumerate(names):
        for a, b in itertools.combinations(labels, 2):
            xa = _clean(np.concatenate([r[:, j] for r in post[a]]))
            xb = _clean(np.concatenate([r[:, j] for r in post[b]]))
            ma = _clean(np.array([np.median(r[:, j]) for r in post[a]]))
            mb = _clean(np.array([np.median(r[:, j]) for r in post[b]]))
            u_t, p_t = mann_whitney_u(xa, xb)
            u_r, p_r = mann_whitney_u(ma, mb)
            rows.append({"task": name, "variant_a": a, "variant_b": b, "U_trials": u_t, "p_trials": p_t,
                         "U_runs": u_r, "p_runs": p_r})
    return rows


# -- files --------------------------------------------------------------------------------------------------

def _write_csv(path: Path, fieldnames: Sequence[str], rows: Sequence[dict]) -> None:
    tmp = path.with_name(f".{path.name}.tmp")
    with open(tmp, "w", newline="", encoding="utf-8") as fh:
        w = csv.DictWriter(fh, fieldnames=list(fieldnames))
        w.writeheader()
        for r in rows:
            w.writerow(r)
    os.replace(tmp, path)


def _write_text(path: Path, text: str) -> None:
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(text, encoding="utf-8")
    os.replace(tmp, path)


def _canonical(obj: Any) -> str:
    return json.dumps(obj, sort_keys=True, separators=(",", ":"))


# -- the command ---------------------------------------------------------------------------------------------

@dataclass
class _Run:
    variant: Variant
    seed: int
    dir: Path
    experiment: Any


def _base_sets(args) -> list[str]:
    """``--set`` overrides, then ``--backend`` as ``world.engine`` (before the variant's own)."""
    return list(args.set or []) + ([f"world.engine={args.backend}"] if args.backend else [])


def _plan(args) -> tuple[Any, list[Variant], list[_Run], Path]:
    """Validate everything before any work: the config, every variant's config, the run directories."""
    from swarm2d.cli import CLIError
    from swarm2d.config import load_experiment, read_json
    if args.seeds < 1:
        raise CLIError(f"--seeds must be >= 1, got {args.seeds}")
    if args.post_trials < 1:
        raise CLIError(f"--post-trials must be >= 1, got {args.post_trials}")
    if args.generations is not None and args.generations < 1:
        raise CLIError(f"--generations must be >= 1, got {args.generations}")
    base_sets = _base_sets(args)
    base = load_experiment(args.config, base_sets)
    vary = parse_vary(args.vary)
    variants = make_variants(vary)
    experiments = {}
    for v in variants:
        for key, value in v.assignments:  # each key alone first: the error names the --vary key
            try:
                load_experiment(args.config, base_sets + [f"{key}={json.dumps(value)}"])
            except ConfigError as exc:
                raise CLIError(f"--vary {key}={_fmt_value(value)}: {exc.path}: {exc.message}") from None
        try:
            experiments[v.label] = load_experiment(args.config, base_sets + v.overrides)
        except ConfigError as exc:
            raise CLIError(f"--vary {v.label}: {exc.path}: {exc.message}") from None
    out = Path(args.out) if args.out else Path("runs") / f"study_{base.name}"
    seed0 = int(args.seed or 0)
    runs = []
    for s in range(seed0, seed0 + args.seeds):
        for v in variants:
            d = out / "runs" / _dir_name(v.label) / f"seed{s}"
            exp = experiments[v.label]
            cfg = d / "config.json"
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


def _finished(run: _Run, generations: int) -> bool:
    from swarm2d.config import read_json
    p = run.dir / DONE_FILE
    if not p.is_file():
        return False
    try:
        return int(read_json(p).get("generations", 0)) >= generations
    except (ConfigError, AttributeError, TypeError, ValueError):
        return False


def _evolve(args, run: _Run, generations: int) -> int:
    """One run through ``swarm2d evolve`` itself (fresh, or ``-r`` when its directory holds one)."""
    from swarm2d.cli import cmd_evolve
    resume = (run.dir / "config.json").is_file()
    sets = _base_sets(args) + run.variant.overrides  # the order _plan validated (a --vary beats --backend)
    ev = argparse.Namespace(
        config=args.config, set=None if resume else sets, backend=None, out=str(run.dir), resume=resume,
        seed=run.seed, generations=generations, verbose=args.verbose, executor=args.executor, ncpu=args.ncpu)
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
    from swarm2d.cli import EVAL_GENERATION, _executor, load_genome
    from swarm2d.config import read_json
    from swarm2d.episode import EpisodeFitness, write_json_atomic
    from swarm2d.evaluation import _worker_count
    from swarm2d.seeding import SeedTree
    seeds = SeedTree(args.post_seed).trial_seeds(EVAL_GENERATION, args.post_trials)
    out: dict[int, np.ndarray] = {}
    todo = []
    for i, run in enumerate(runs):
        genome_file = run.dir / "best_genome.json"
        g = read_json(genome_file)
        key = {"trials": args.post_trials, "post_seed": args.post_seed,
               "genome_generation": g.get("generation"), "genome_fitness": g.get("fitness")}
        cache = run.dir / POST_FILE
        if cache.is_file():
            c = read_json(cache)
            if isinstance(c, dict) and c.get("key") == key:
                out[i] = np.array(c["scores"], dtype=np.float64)
                continue
        todo.append((i, run, key))
    if not todo:
        return out
    with _executor(args) as ex:
        chunks = max(1, 2 * _worker_count(ex)) if args.ncpu > 1 or args.executor else 1
        size = math.ceil(len(seeds) / chunks)
        for n, (i, run, key) in enumerate(todo):
            t0 = time.perf_counter()
            experiment, genome, _info = load_genome(str(run.dir))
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


def main(args) -> int:
    """The ``swarm2d study`` command (see :mod:`swarm2d.cli` and the module docstring).

    Returns:
        0, or 130 when interrupted (Ctrl-C, SIGTERM during a run): rerun the same command to continue.
    """
    try:
        return _main(args)
    except KeyboardInterrupt:
        print("study interrupted; rerun the same command to continue", flush=True)
        return 130


def _main(args) -> int:
    from swarm2d.cli import CLIError, _fmt_time, read_history_csv, task_names
    from swarm2d.episode import write_json_atomic
    base, variants, runs, out = _plan(args)
    out.mkdir(parents=True, exist_ok=True)
    write_json_atomic(out / "study.json", {
        "format": STUDY_FORMAT, "version": 1, "config": str(args.config), "set": list(args.set or []),
        "backend": args.backend, "vary": list(args.vary), "seeds": [r.seed for r in runs[:: len(variants)]],
        "generations": args.generations, "post_trials": args.post_trials, "post_seed": args.post_seed,
        "variants": [{"label": v.label, "set": v.overrides, "dir": f"runs/{_dir_name(v.label)}"}
                     for v in variants]})
    print(f"study {out}: {len(variants)} variant(s) x {args.seeds} seed(s) = {len(runs)} runs of "
          f"{base.name}: " + "; ".join(v.label for v in variants), flush=True)

    # 1. the runs (seed-major, so that an interrupted study has compared every variant on the first seeds)
    t_study = time.perf_counter()
    spent, executed = 0.0, 0
    for k, run in enumerate(runs):
        gens = _generations(args, run)
        tag = f"[run {k + 1}/{len(runs)}] {run.variant.label} seed {run.seed}"
        if _finished(run, gens):
            print(f"{tag}: finished ({gens} generations), skipped", flush=True)
            continue
        remaining = sum(1 for r in runs[k:] if not _finished(r, _generations(args, r)))
        eta = f", study ETA {_fmt_time(spent / executed * remaining)}" if executed else ""
        action = "resuming" if (run.dir / "config.json").is_file() else "starting"
        print(f"{tag}: {action} ({gens} generations){eta}", flush=True)
        t0 = time.perf_counter()
        rc = _evolve(args, run, gens)
        if rc != 0:
            print(f"study interrupted at {tag}; rerun the same command to continue", flush=True)
            return rc
        spent += time.perf_counter() - t0
        executed += 1
        write_json_atomic(run.dir / DONE_FILE, {"generations": gens})

    # 2. post-evaluation on the same fresh trials for every run
    names_of = lambda e: task_names(e) + ["combined"]  # noqa: E731
    names = names_of(base)
    scores = _post_evaluate(runs, args, names_of)

    # 3. tables and figures
    gen_rows = []
    curves: dict[str, list[dict]] = {v.label: [] for v in variants}
    for run in runs:
        hist = read_history_csv(run.dir / "history.csv")
        if not hist:
            raise CLIError(f"{run.dir}: no history.csv (the run did not complete a generation)")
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
    _write_csv(out / "generations.csv", ["variant", "seed", "generation", "best", "mean", "best_so_far",
                                         "wall_time_s", "evaluations"], gen_rows)
    post_rows = []
    post: dict[str, list[np.ndarray]] = {v.label: [] for v in variants}
    for i, run in enumerate(runs):
        post[run.variant.label].append(scores[i])
        for t, row in enumerate(scores[i]):
            post_rows.append({"variant": run.variant.label, "seed": run.seed, "trial": t,
                              **{n: float(x) for n, x in zip(names, row, strict=True)}})
    _write_csv(out / "post_eval.csv", ["variant", "seed", "trial", *names], post_rows)
    summary = summarize(post, names)
    tests = pairwise_tests(post, names)
    _write_csv(out / "summary.csv", list(summary[0]), summary)
    _write_csv(out / "pvalues.csv", ["task", "variant_a", "variant_b", "U_trials", "p_trials", "U_runs",
                                     "p_runs"], tests)
    md = format_markdown(summary, tests, names, args.post_trials, args.seeds)
    _write_text(out / "summary.md", md)
    from swarm2d import plots
    plots.save_figure(plot_curves(curves, base.name), out / "curves")
    plots.save_figure(plot_post_boxplots(post, names, args.post_trials), out / "post_eval")
    print(format_table(summary, tests, names, args.post_trials))
    print(f"study done in {_fmt_time(time.perf_counter() - t_study)}; wrote {out / 'generations.csv'}, "
          f"post_eval.csv, summary.csv, summary.md, pvalues.csv, curves.png, post_eval.png")
    return 0


# -- presentation --------------------------------------------------------------------------------------------

def _cell(r: dict) -> str:
    return f"{r['median']:.3f} [{r['q1']:.3f}, {r['q3']:.3f}]"


def format_table(summary: list[dict], tests: list[dict], names: Sequence[str], trials: int) -> str:
    """The printed table: per variant, median [q1, q3] per task; then the pairwise p-values."""
    labels = list(dict.fromkeys(r["variant"] for r in summary))
    by = {(r["variant"], r["task"]): r for r in summary}
    w = max(12, *(len(v) for v in labels)) + 2
    lines = [f"post-evaluation, {trials} fresh trials per run: median [q1, q3] over all runs' trials",
             f"{'variant':<{w}}" + "".join(f"{n:>26}" for n in names) + "   runs"]
    for v in labels:
        lines.append(f"{v:<{w}}" + "".join(f"{_cell(by[(v, n)]):>26}" for n in names)
                     + f"   {by[(v, names[0])]['runs']}")
    if tests:
        lines.append("Mann-Whitney U, two-sided: p over all trials (p over run medians)")
        pw = max(len(f"{t['variant_a']} vs {t['variant_b']}") for t in tests) + 2
        pairs = list(dict.fromkeys((t["variant_a"], t["variant_b"]) for t in tests))
        tb = {(t["variant_a"], t["variant_b"], t["task"]): t for t in tests}
        lines.append(f"{'pair':<{pw}}" + "".join(f"{n:>26}" for n in names))
        for a, b in pairs:
            cells = "".join(f"{tb[(a, b, n)]['p_trials']:>14.3g} ({tb[(a, b, n)]['p_runs']:.3g})".rjust(26)
                            for n in names)
            lines.append(f"{a + ' vs ' + b:<{pw}}" + cells)
    return "\n".join(lines)


def format_markdown(summary: list[dict], tests: list[dict], names: Sequence[str], trials: int, seeds: int
                    ) -> str:
    """``summary.md``: the same two tables in markdown."""
    labels = list(dict.fromkeys(r["variant"] for r in summary))
    by = {(r["variant"], r["task"]): r for r in summary}
    out = [f"# Study: post-evaluation ({seeds} run(s) per variant, {trials} fresh trials each)", "",
           "Median [q1, q3] over all post-evaluation trials of all runs; in parentheses the median of the "
           "runs' medians.", "",
           "| variant | " + " | ".join(names) + " |", "|---|" + "---|" * len(names)]
    for v in labels:
        out.append(f"| {v} | " + " | ".join(f"{_cell(by[(v, n)])} ({by[(v, n)]['run_median']:.3f})"
                                            for n in names) + " |")
    if tests:
        out += ["", "Two-sided Mann-Whitney U tests (normal approximation with tie correction): p over all "
                "trials (p over the run medians).", "", "| pair | " + " | ".join(names) + " |",
                "|---|" + "---|" * len(names)]
        tb = {(t["variant_a"], t["variant_b"], t["task"]): t for t in tests}
        for a, b in dict.fromkeys((t["variant_a"], t["variant_b"]) for t in tests):
            out.append(f"| {a} vs {b} | " + " | ".join(
                f"{tb[(a, b, n)]['p_trials']:.3g} ({tb[(a, b, n)]['p_runs']:.3g})" for n in names) + " |")
    return "\n".join(out) + "\n"


def plot_curves(curves: dict[str, list[dict]], title: str):
    """2 x 2 panels: best-so-far and population mean (rows) against generation and wall time (columns);
    per variant the median over its runs (line) and the interquartile band."""
    from swarm2d.analysis import quartiles
    from swarm2d.plots import _new_figure
    fig = _new_figure(10.0, 6.4)
    axes = fig.subplots(2, 2, sharey="row")
    for j, (label, runs) in enumerate(curves.items()):
        color = f"C{j % 10}"
        G = max(len(r["gen"]) for r in runs)
        for row, key in enumerate(("best_so_far", "mean")):
            stack = np.full((len(runs), G), np.nan)
            for r, run in enumerate(runs):
                v = np.asarray(run[key], dtype=np.float64)
                stack[r, :v.size] = np.where(np.isfinite(v), v, np.nan)
            q1, med, q3 = quartiles(stack, axis=0)
            g = np.arange(G) + 1
            ax = axes[row, 0]
            ax.plot(g, med, color=color, lw=1.5, label=f"{label} ({len(runs)} runs)")
            ax.fill_between(g, q1, q3, color=color, alpha=0.2, lw=0)
            t_end = max(float(np.nanmax(run["wall"])) for run in runs)
            grid = np.linspace(0.0, t_end, 300)
            tq1, tmed, tq3 = band_over_time([run["wall"] for run in runs], [run[key] for run in runs], grid)
            ax = axes[row, 1]
            ax.plot(grid, tmed, color=color, lw=1.5)
            ax.fill_between(grid, tq1, tq3, color=color, alpha=0.2, lw=0)
    for row, name in enumerate(("best so far", "population mean")):
        axes[row, 0].set_ylabel(f"fitness: {name}")
        for col in range(2):
            axes[row, col].grid(alpha=0.3)
    axes[1, 0].set_xlabel("generation")
    axes[1, 1].set_xlabel("wall time, s (cumulative generation time)")
    axes[0, 0].legend(loc="lower right", fontsize=8)
    fig.suptitle(f"{title}: median and interquartile band over runs")
    return fig


def plot_post_boxplots(post: dict[str, list[np.ndarray]], names: Sequence[str], trials: int):
    """One panel per task (and the combined fitness): a box per variant over all its runs' trials."""
    from swarm2d.plots import _new_figure
    labels = list(post)
    fig = _new_figure(1.5 + (1.0 + 0.7 * len(labels)) * len(names), 3.8)
    axes = np.atleast_1d(fig.subplots(1, len(names), sharey=True))
    for j, (ax, name) in enumerate(zip(axes, names, strict=True)):
        data = [_clean(np.concatenate([r[:, j] for r in post[v]])) for v in labels]
        data = [d if d.size else np.array([np.nan]) for d in data]
        bp = ax.boxplot(data, patch_artist=True, widths=0.6,
                        flierprops=dict(marker="o", markersize=3, markerfacecolor="white"),
                        medianprops=dict(color="black", lw=1.4))
        for k, patch in enumerate(bp["boxes"]):
            patch.set_facecolor(f"C{k % 10}")
            patch.set_alpha(0.6)
        ax.set_xticks(np.arange(1, len(labels) + 1))
        ax.set_xticklabels(labels, rotation=30, ha="right", fontsize=8)
        ax.set_title(name)
        ax.grid(axis="y", alpha=0.3)
    axes[0].set_ylabel(f"post-evaluation fitness ({trials} trials per run)")
    return fig
