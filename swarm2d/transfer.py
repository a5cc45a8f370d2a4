"""``swarm2d transfer``: the same genome, the same trial seeds, two physics worlds, side by side.

For every task and for the combined fitness it reports the distribution on each backend (median and
quartiles) and a two-sided Mann-Whitney U test of "same distribution" (normal approximation with tie
correction; the exact test is not needed at the 50-trial sizes this is used with), writes the per-trial
scores to ``transfer.csv``, the summary to ``transfer_summary.csv`` and a boxplot to ``transfer.png``.
"""

from __future__ import annotations

import csv
import math
import time
from pathlib import Path

import numpy as np


def mann_whitney_u(x: np.ndarray, y: np.ndarray) -> tuple[float, float]:
    """Two-sided Mann-Whitney U test: ``(U_x, p)``.

    ``U_x = R_x - n_x (n_x + 1) / 2`` with ``R_x`` the rank sum of ``x`` in the pooled sample (mid-ranks
    for ties); ``z = (U_x - n_x n_y / 2 - 1/2 sign) / sigma`` with the tie-corrected
    ``sigma^2 = n_x n_y / 12 ((n + 1) - sum(t^3 - t) / (n (n - 1)))`` and a continuity correction;
    ``p = erfc(|z| / sqrt 2)``. Identical samples give ``p = 1``.
    """
    x = np.asarray(x, dtype=np.float64).ravel()
    y = np.asarray(y, dtype=np.float64).ravel()
    nx, ny = x.size, y.size
    if nx == 0 or ny == 0:
        return math.nan, math.nan
    pooled = np.concatenate([x, y])
    order = np.argsort(pooled, kind="mergesort")
    sorted_vals = pooled[order]
    ranks = np.empty(pooled.size)
    # mid-ranks over runs of equal values
    starts = np.flatnonzero(np.concatenate([[True], sorted_vals[1:] != sorted_vals[:-1]]))
    ends = np.concatenate([starts[1:], [pooled.size]])
    ties = ends - starts
    for s, e in zip(starts, ends, strict=True):
        ranks[order[s:e]] = 0.5 * (s + 1 + e)
    u = ranks[:nx].sum() - nx * (nx + 1) / 2.0
    n = nx + ny
    var = nx * ny / 12.0 * ((n + 1) - (ties ** 3 - ties).sum() / (n * (n - 1))) if n > 1 else 0.0
    if var <= 0:
        return float(u), 1.0
    diff = u - nx * ny / 2.0
    z = (diff - 0.5 * np.sign(diff)) / math.sqrt(var)
    return float(u), float(math.erfc(abs(z) / math.sqrt(2.0)))


def summarize(scores: dict[str, np.ndarray], names: list[str]) -> list[dict]:
    """One row per (task, backend pair): medians, quartiles and the U test of the first two backends."""
    backends = list(scores)
    rows = []
    for k, name in enumerate(names):
        row: dict = {"task": name}
        for b in backends:
            q1, med, q3 = np.percentile(scores[b][:, k], [25, 50, 75])
            row[f"{b}_median"], row[f"{b}_q1"], row[f"{b}_q3"] = float(med), float(q1), float(q3)
        if len(backends) >= 2:
            u, p = mann_whitney_u(scores[backends[0]][:, k], scores[backends[1]][:, k])
            row["U"], row["p_value"] = u, p
        rows.append(row)
    return rows


def boxplot(scores: dict[str, np.ndarray], names: list[str], path: Path) -> Path:
    """Side-by-side boxplots per task and backend."""
    from matplotlib.figure import Figure

    backends = list(scores)
    fig = Figure(figsize=(1.8 + 1.6 * len(names), 3.6))
    ax = fig.add_subplot(1, 1, 1)
    width = 0.8 / len(backends)
    colors = ["#4C72B0", "#DD8452", "#55A868", "#C44E52"]
    for j, b in enumerate(backends):
        pos = np.arange(len(names)) + (j - (len(backends) - 1) / 2) * width
        bp = ax.boxplot([scores[b][:, k] for k in range(len(names))], positions=pos, widths=width * 0.9,
                        patch_artist=True, showfliers=True)
        for patch in bp["boxes"]:
            patch.set_facecolor(colors[j % len(colors)])
            patch.set_alpha(0.75)
        ax.plot([], [], color=colors[j % len(colors)], lw=6, alpha=0.75, label=b)
    ax.set_xticks(np.arange(len(names)))
    ax.set_xticklabels(names)
    ax.set_ylabel("fitness")
    ax.set_title("same genome, same seeds: fitness per backend")
    ax.legend(loc="best", fontsize=8)
    ax.grid(axis="y", alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    return path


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


def main(args) -> int:
    """The ``swarm2d transfer`` command (see :mod:`swarm2d.cli`)."""
    from swarm2d.cli import (
        EVAL_GENERATION,
        CLIError,
        _eval_scores,
        _executor,
        _out_dir,
        load_genome,
        task_names,
    )
    from swarm2d.episode import EpisodeFitness
    from swarm2d.seeding import SeedTree

    if args.trials < 2:
        raise CLIError(f"--trials must be >= 2 for a two-sample test, got {args.trials}")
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
    experiment, genome, info = load_genome(args.run)
    for b in backends:
        try:
            with _quiet_native_output():
                backend_class(b)
        except UnknownBackendError as exc:
            raise CLIError(f"--backends: {exc}") from None
    seeds = SeedTree(args.seed).trial_seeds(EVAL_GENERATION, args.trials)
    names = task_names(experiment) + ["combined"]
    scores: dict[str, np.ndarray] = {}
    timing: dict[str, float] = {}
    with _executor(args) as ex:
        for b in backends:
            t0 = time.perf_counter()
            scores[b] = _eval_scores(EpisodeFitness(experiment, b), genome, seeds, ex)
            timing[b] = time.perf_counter() - t0
    out = _out_dir(args, "transfer")
    out.mkdir(parents=True, exist_ok=True)
    with open(out / "transfer.csv", "w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        w.writerow(["trial", "backend", *names])
        for b in backends:
            for t, row in enumerate(scores[b]):
                w.writerow([t, b, *[f"{v:.6g}" for v in row]])
    rows = summarize(scores, names)
    with open(out / "transfer_summary.csv", "w", newline="", encoding="utf-8") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    boxplot(scores, names, out / "transfer.png")
    print(f"{args.run}: {info.get('strategy')} genome, {args.trials} trials with the same seeds on "
          f"{' and '.join(backends)}")
    b0, b1 = backends[0], backends[1]
    print(f"{'task':<12}{b0 + ' median [q1, q3]':>34}{b1 + ' median [q1, q3]':>34}{'p (U test)':>12}")
    for r in rows:
        a = f"{r[f'{b0}_median']:.3f} [{r[f'{b0}_q1']:.3f}, {r[f'{b0}_q3']:.3f}]"
        c = f"{r[f'{b1}_median']:.3f} [{r[f'{b1}_q1']:.3f}, {r[f'{b1}_q3']:.3f}]"
        print(f"{r['task']:<12}{a:>34}{c:>34}{r.get('p_value', math.nan):12.3g}")
    print("time: " + ", ".join(f"{b} {timing[b]:.1f} s" for b in backends))
    print(f"wrote {out / 'transfer.csv'}, {out / 'transfer_summary.csv'}, {out / 'transfer.png'}")
    return 0
