"""The statistics and presentation of ``swarm2d study`` (the command: :mod:`swarm2d.commands.study`):
variants (the cross product of the ``--vary`` values), best-so-far curves and their bands over runs, the
post-evaluation summary and the pairwise U tests, the printed and Markdown tables, the figures.

Two p-values per pair (docs/evolution.md, "Studies"): ``p_trials`` pools every post-evaluation trial of
every run of a variant (do the variants' best genomes score differently on fresh trials?), ``p_runs``
compares the per-run medians (is the difference reproducible across evolutionary runs? the run is the
experimental unit; with few seeds this test has little power: 3 vs 3 runs cannot go below p = 0.08).
"""

from __future__ import annotations

import itertools
import json
import math
import re
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = ["Variant", "make_variants", "linked_keys", "format_value", "best_so_far", "band_over_time",
           "summarize", "pairwise_tests", "run_summary", "format_table", "format_markdown", "plot_curves",
           "plot_post_boxplots"]


# -- variants ----------------------------------------------------------------------------------------------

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
        """The ``--set`` strings of this variant (a linked key ``K1+K2`` sets each of its keys)."""
        return [f"{k}={json.dumps(v)}" for key, v in self.assignments for k in linked_keys(key)]

    @property
    def dir_name(self) -> str:
        """The label as a directory name (characters other than ``A-Za-z0-9._=,+-`` replaced by ``_``)."""
        return re.sub(r"[^A-Za-z0-9._=,+-]", "_", self.label)


def linked_keys(key: str) -> list[str]:
    """The config paths of a ``--vary`` key: ``K1+K2+...`` links several paths that take the same value
    (e.g. ``algorithm.evaluation_steps+world.objects.task_scheduler.params.total_timesteps``, which the
    config requires equal); a plain key is itself."""
    return [k.strip() for k in key.split("+")]


def _common_suffix(paths: Sequence[str]) -> str:
    """The longest dotted suffix every path ends with (``""`` if their last components differ)."""
    parts = [p.split(".") for p in paths]
    n = 0
    while n < min(len(p) for p in parts) and len({tuple(p[-n - 1:]) for p in parts}) == 1:
        n += 1
    return ".".join(parts[0][len(parts[0]) - n:]) if n else ""


def _unique_suffixes(paths: Sequence[str]) -> list[str]:
    """The shortest dotted suffix of each path that no other path ends with (the whole path if none)."""
    parts = [p.split(".") for p in paths]
    out = []
    for p in parts:
        for n in range(1, len(p) + 1):
            if sum(1 for q in parts if q[-n:] == p[-n:]) == 1:
                out.append(".".join(p[-n:]))
                break
        else:
            out.append(".".join(p))
    return out


def _short_keys(keys: Sequence[str]) -> list[str]:
    """Each key's shortest dotted suffix that no other key ends with (of each path of a linked key,
    joined with ``+``). A linked key whose paths all end alike is named once, by a part of that common
    ending (``light_red.params.orbit.angular_step+light_yellow.params.orbit.angular_step``:
    ``angular_step``), unless two keys would then read the same."""
    groups = [linked_keys(k) for k in keys]
    collapsed = [[c] if len(g) > 1 and (c := _common_suffix(g)) else g for g in groups]
    for names in (collapsed, groups):
        short = iter(_unique_suffixes([p for g in names for p in g]))
        out = ["+".join(next(short) for _ in g) for g in names]
        if len(set(out)) == len(out):
            break
    return out


def format_value(v: Any) -> str:
    """A ``--vary`` value as it appears in a label: strings as they are, anything else as compact JSON."""
    return v if isinstance(v, str) else json.dumps(v, separators=(",", ":"))


def make_variants(vary: Sequence[tuple[str, list[Any]]]) -> list[Variant]:
    """The cross product of the ``--vary`` values, the first key varying slowest; no ``--vary``: one
    variant, the config as it is (label ``config``: a study of seeds)."""
    if not vary:
        return [Variant(label="config", assignments=())]
    keys = [k for k, _ in vary]
    short = _short_keys(keys)
    out = []
    for combo in itertools.product(*(vals for _, vals in vary)):
        label = ",".join(f"{s}={format_value(v)}" for s, v in zip(short, combo, strict=True))
        out.append(Variant(label=label, assignments=tuple(zip(keys, combo, strict=True))))
    return out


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
    from swarm2d.analysis.tables import quartiles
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


def run_summary(label: str, seed: int, history: Sequence[dict], scores: np.ndarray, names: Sequence[str]
                ) -> dict:
    """One row of ``runs.csv``: what one run spent and reached, and its best genome's post-evaluation.

    Args:
        label, seed: the run's variant and seed.
        history: the run's ``history.csv`` rows (``generation``, ``best``, ``wall_time_s``,
            ``evaluations``).
        scores: ``(trials, k)`` post-evaluation scores of its best genome; ``names`` the ``k`` columns.

    Returns:
        ``variant, seed, generations`` (rows of the history), ``generation_time_s`` (their summed
        ``wall_time_s``), ``evaluations`` (the last row's), ``best_ever`` and ``best_generation`` (the
        first generation that reached it; NaN and -1 when no generation scored), then ``median_<name>``
        of each column over the trials.
    """
    best = np.array([h["best"] for h in history], dtype=np.float64)
    k = int(np.nanargmax(best)) if np.isfinite(best).any() else -1  # -1: no generation scored
    row = {"variant": label, "seed": int(seed), "generations": len(history),
           "generation_time_s": float(np.nansum([h.get("wall_time_s", math.nan) for h in history])),
           "evaluations": int(history[-1]["evaluations"]) if history else 0,
           "best_ever": float(best[k]) if k >= 0 else math.nan,
           "best_generation": int(history[k]["generation"]) if k >= 0 else -1}
    for j, name in enumerate(names):
        col = _clean(scores[:, j])
        row[f"median_{name}"] = float(np.median(col)) if col.size else math.nan
    return row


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


def format_markdown(summary: list[dict], tests: list[dict], names: Sequence[str], trials: int, seeds: int,
                    runs: Sequence[dict] = (), post_genome: str = "best") -> str:
    """``summary.md``: the same two tables in markdown, then one row per run (``runs``: rows of
    :func:`run_summary`; ``post_genome`` the study's ``--post-genome``, named in the per-run caption)."""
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
    if runs:
        which = ("its last distribution centre (an ES run; else its best-ever genome)."
                 if post_genome == "centre" else "its best-ever genome.")
        out += ["", "Per run: generations and generation time spent, the training best-ever and the "
                "generation that found it, the post-evaluation medians of " + which, "",
                "| variant | seed | generations | time | best-ever (generation) | " + " | ".join(names)
                + " |", "|---|---|---|---|---|" + "---|" * len(names)]
        for r in runs:
            out.append(f"| {r['variant']} | {r['seed']} | {r['generations']} | "
                       f"{r['generation_time_s'] / 60:.1f} min | {r['best_ever']:.3f} "
                       f"({r['best_generation']}) | " + " | ".join(f"{r['median_' + n]:.3f}" for n in names)
                       + " |")
    return "\n".join(out) + "\n"


def plot_curves(curves: dict[str, list[dict]], title: str):
    """2 x 2 panels: best-so-far and population mean (rows) against generation and wall time (columns);
    per variant the median over its runs (line) and the interquartile band.

    Runs limited by ``--max-time`` end at different generations: against generation the line is solid up
    to the last generation every run reached and dotted beyond it (the median of the runs still going, no
    band), so that a run's end does not read as a fall of the curve. Against wall time a run keeps its
    last value after its end (:func:`band_over_time`)."""
    from swarm2d.analysis.tables import quartiles
    from swarm2d.plots import new_figure
    fig = new_figure(10.0, 6.4)
    axes = fig.subplots(2, 2, sharey="row")
    for j, (label, runs) in enumerate(curves.items()):
        color = f"C{j % 10}"
        G = max(len(r["gen"]) for r in runs)
        for row, key in enumerate(("best_so_far", "mean")):
            stack = np.full((len(runs), G), np.nan)
            for r, run in enumerate(runs):
                v = np.asarray(run[key], dtype=np.float64)
                stack[r, :v.size] = np.where(np.isfinite(v), v, np.nan)
            with warnings.catch_warnings():  # a generation no run's value is finite at: NaN, no warning
                warnings.simplefilter("ignore", RuntimeWarning)
                q1, med, q3 = quartiles(stack, axis=0)
            g = np.arange(G) + 1
            common = min(len(r["gen"]) for r in runs)  # generations every run reached
            ax = axes[row, 0]
            ax.plot(g[:common], med[:common], color=color, lw=1.5, label=f"{label} ({len(runs)} runs)")
            ax.fill_between(g[:common], q1[:common], q3[:common], color=color, alpha=0.2, lw=0)
            if common < G:
                ax.plot(g[common - 1:], med[common - 1:], color=color, lw=1.0, ls=":")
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
    from swarm2d.plots import new_figure
    labels = list(post)
    fig = new_figure(1.5 + (1.0 + 0.7 * len(labels)) * len(names), 3.8)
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
