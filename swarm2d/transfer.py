"""The statistics of ``swarm2d transfer`` (the command: :mod:`swarm2d.commands.transfer`): the same genome,
the same trial seeds, two physics worlds, side by side.

For every task and for the combined fitness, the distribution on each backend (median and quartiles,
:func:`summarize`) and a two-sided Mann-Whitney U test of "same distribution" (:func:`mann_whitney_u`:
normal approximation with tie correction; the exact test is not needed at the 50-trial sizes this is used
with); :func:`boxplot` draws them.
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
