"""The statistics of ``swarm2d transfer`` (the command: :mod:`swarm2d.commands.transfer`): the same genome,
the same trial seeds, two physics worlds, side by side.

For every task and for the combined fitness, the distribution on each backend (median, quartiles, mean:
:func:`summarize`), and for every backend after the first (the reference) the fraction of the reference's
median it keeps and a two-sided Mann-Whitney U test of "same distribution" against the reference
(:func:`mann_whitney_u`: normal approximation with tie correction; the exact test is not needed at the
50-trial sizes this is used with); :func:`format_summary` prints them, :func:`boxplot` draws them.
"""

from __future__ import annotations

import math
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


def kept(value: float, reference: float) -> float:
    """``value / reference``: the share of the reference backend's score another backend keeps (NaN where
    the reference is not positive, so that a ratio to 0 is never reported as a number)."""
    return float(value / reference) if reference > 0 else math.nan


def summarize(scores: dict[str, np.ndarray], names: list[str]) -> list[dict]:
    """One row per task (columns of the ``(trials, tasks)`` arrays in ``scores``, named ``names``).

    Per backend: median, quartiles and mean. Per backend after the first (the reference, the world the
    genome was evolved on): ``{b}_kept`` and ``{b}_mean_kept``, the fraction of the reference's median and
    mean it keeps (:func:`kept`; issue 13's criterion reads the median), and ``{b}_U``, ``{b}_p``, the
    two-sided U test of the two per-trial distributions (:func:`mann_whitney_u`).
    """
    backends = list(scores)
    ref = backends[0]
    rows = []
    for k, name in enumerate(names):
        row: dict = {"task": name}
        for b in backends:
            q1, med, q3 = np.percentile(scores[b][:, k], [25, 50, 75])
            row[f"{b}_median"], row[f"{b}_q1"], row[f"{b}_q3"] = float(med), float(q1), float(q3)
            row[f"{b}_mean"] = float(np.mean(scores[b][:, k]))
        for b in backends[1:]:
            row[f"{b}_kept"] = kept(row[f"{b}_median"], row[f"{ref}_median"])
            row[f"{b}_mean_kept"] = kept(row[f"{b}_mean"], row[f"{ref}_mean"])
            row[f"{b}_U"], row[f"{b}_p"] = mann_whitney_u(scores[ref][:, k], scores[b][:, k])
        rows.append(row)
    return rows


def format_summary(rows: list[dict], backends: list[str]) -> list[str]:
    """The printed table of :func:`summarize`'s rows: the reference's median [q1, q3], then per other
    backend its median [q1, q3], the median kept (%) and the U test's p against the reference."""
    ref, others = backends[0], backends[1:]

    def cell(r: dict, b: str) -> str:
        return f"{r[f'{b}_median']:.3f} [{r[f'{b}_q1']:.3f}, {r[f'{b}_q3']:.3f}]"

    head = f"{'task':<12}{ref + ' median [q1, q3]':>30}"
    head += "".join(f"{b + ' median [q1, q3]':>30}{'kept':>7}{'p':>9}" for b in others)
    lines = [head]
    for r in rows:
        line = f"{r['task']:<12}{cell(r, ref):>30}"
        for b in others:
            pct = r[f"{b}_kept"]
            kept_pct = "n/a" if math.isnan(pct) else f"{100 * pct:.0f}%"
            line += f"{cell(r, b):>30}{kept_pct:>7}{r[f'{b}_p']:9.3g}"
        lines.append(line)
    return lines


def boxplot(scores: dict[str, np.ndarray], names: list[str], path: Path,
            title: str = "same genome, same seeds: fitness per backend") -> Path:
    """Side-by-side boxplots per task and backend (or condition: the keys of ``scores``)."""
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
    ax.set_title(title)
    ax.legend(loc="best", fontsize=8)
    ax.grid(axis="y", alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    return path
