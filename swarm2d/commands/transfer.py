"""``swarm2d transfer RUN --backends A,B``: the same genome on the same trial seeds in two (or more) physics
worlds; writes the per-trial scores to ``transfer.csv``, the summary to ``transfer_summary.csv`` and a
boxplot to ``transfer.png`` (statistics: :mod:`swarm2d.transfer`). ``swarm2d ablate RUN --clamp S=V``: the
same comparison between the genome intact and with stimuli clamped (a lesion test), into ``ablation*``.
"""

from __future__ import annotations

import time

import numpy as np

from swarm2d.commands.common import (
    EVAL_GENERATION,
    CLIError,
    eval_scores,
    executor_from_args,
    load_genome_args,
    out_dir,
    task_names,
)
from swarm2d.runfiles import write_csv_atomic
from swarm2d.transfer import boxplot, format_summary, summarize


class _quiet_native_output:
    """Silence file descriptors 1 and 2 while active (a C extension's import banner, e.g. pybullet's
    "pybullet build time: ..."); Python-level output is flushed first."""

    def __enter__(self):
        import os
        import sys
        sys.stdout.flush()
        sys.stderr.flush()
        self._saved = []
        try:
            null = os.open(os.devnull, os.O_WRONLY)
            for fd in (1, 2):
                self._saved.append((fd, os.dup(fd)))
                os.dup2(null, fd)
            os.close(null)
        except OSError:  # no real descriptors (e.g. captured output): leave them alone
            self.__exit__()
        return self

    def __exit__(self, *exc):
        import os
        for fd, saved in self._saved:
            os.dup2(saved, fd)
            os.close(saved)
        self._saved = []
        return False


def cmd_transfer(args) -> int:
    """``swarm2d transfer``: evaluate, compare, print the table, write the files."""
    from swarm2d.episode import EpisodeFitness

    backends = [b.strip() for b in args.backends.split(",") if b.strip()]
    if len(backends) < 2:
        raise CLIError(f"--backends needs at least two names, got {args.backends!r}")
    from backends import ALIASES, REGISTRY, UnknownBackendError, backend_class
    from neuro.checks import did_you_mean
    from swarm2d.errors import shorten
    for b in backends:  # names first, without importing an engine (pybullet prints a banner on import)
        if b not in REGISTRY and b not in ALIASES:
            raise CLIError(f"--backends: unknown backend {shorten(repr(b))}"
                           f"{did_you_mean(b, [*REGISTRY, *ALIASES])}")
    _check_trials(args)
    experiment, genome, info = load_genome_args(args)
    for b in backends:
        try:
            with _quiet_native_output():
                backend_class(b)
        except UnknownBackendError as exc:
            raise CLIError(f"--backends: {exc}") from None
    conditions = {b: EpisodeFitness(experiment, b) for b in backends}
    print(f"{args.run}: {info.get('strategy')} genome, {args.trials} trials with the same seeds on "
          f"{' and '.join(backends)}")
    return _compare(args, experiment, genome, conditions, "transfer", "backend", "fitness per backend")


def cmd_ablate(args) -> int:
    """``swarm2d ablate RUN --clamp IR_receiver=0``: the genome intact and with the clamped stimuli (a
    lesion test: a swarm that uses its messages loses fitness when they are clamped), same seeds, same
    backend; writes ``ablation.csv``, ``ablation_summary.csv`` and ``ablation.png``."""
    from swarm2d.episode import EpisodeFitness

    _check_trials(args)
    clamps, args.clamp = args.clamp, []  # the reference is the genome intact (--set and --backend only)
    experiment, genome, info = load_genome_args(args)
    clamped = experiment.with_clamps(clamps)
    label = ", ".join(map(str, clamps))
    conditions = {"intact": EpisodeFitness(experiment), "clamped": EpisodeFitness(clamped)}
    print(f"{args.run}: {info.get('strategy')} genome, {args.trials} trials with the same seeds, intact and "
          f"with {label} (on {experiment.world.engine})")
    return _compare(args, experiment, genome, conditions, "ablation", "condition", f"intact and with {label}")


def _check_trials(args) -> None:
    if args.trials < 2:
        raise CLIError(f"--trials must be >= 2 for a two-sample test, got {args.trials}")


def _compare(args, experiment, genome, conditions: dict, stem: str, column: str, what: str) -> int:
    """Evaluate ``genome`` under every condition (the first is the reference) on the same
    ``--trials`` seeds; print :func:`~swarm2d.transfer.format_summary`'s table; write ``{stem}.csv`` (per
    trial, the condition in column ``column``), ``{stem}_summary.csv`` and ``{stem}.png`` (titled
    ``what``) into ``--out`` (default ``RUN/{stem}``)."""
    from swarm2d.seeding import SeedTree

    seeds = SeedTree(args.seed).trial_seeds(EVAL_GENERATION, args.trials)
    names = task_names(experiment) + ["combined"]
    scores: dict[str, np.ndarray] = {}
    timing: dict[str, float] = {}
    with executor_from_args(args) as ex:
        for c, fitness in conditions.items():
            t0 = time.perf_counter()
            scores[c] = eval_scores(fitness, genome, seeds, ex)
            timing[c] = time.perf_counter() - t0
    out = out_dir(args, stem)
    out.mkdir(parents=True, exist_ok=True)
    labels = list(conditions)
    per_trial = ([t, c, *[f"{v:.6g}" for v in row]] for c in labels for t, row in enumerate(scores[c]))
    write_csv_atomic(out / f"{stem}.csv", ["trial", column, *names], per_trial)
    rows = summarize(scores, names)
    write_csv_atomic(out / f"{stem}_summary.csv", list(rows[0]), rows)
    boxplot(scores, names, out / f"{stem}.png", title=f"same genome, same seeds: {what}")
    print("\n".join(format_summary(rows, labels)))
    print("time: " + ", ".join(f"{c} {timing[c]:.1f} s" for c in labels))
    print(f"wrote {out / f'{stem}.csv'}, {out / f'{stem}_summary.csv'}, {out / f'{stem}.png'}")
    return 0
