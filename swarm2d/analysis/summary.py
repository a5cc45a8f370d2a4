"""The headline numbers of a post-evaluation: one :class:`SummaryRow` (a distribution over trials) per
figure quantity, and the :class:`Summary` :func:`swarm2d.analysis.report.analyze` returns."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from swarm2d.analysis.pca import PCA, captured_variance
from swarm2d.analysis.tables import (
    TRANSIT_TICKS,
    ExperimentSpec,
    Table,
    fitness_table,
    light_distances,
    nest_distances,
    robot_groups,
    task_light_distances,
)
from swarm2d.trace import Trace


def _stats(values: Sequence[float]) -> tuple[int, float, float, float]:
    v = np.asarray(values, dtype=np.float64).ravel()
    v = v[np.isfinite(v)]
    if v.size == 0:
        return 0, math.nan, math.nan, math.nan
    q1, med, q3 = np.quantile(v, [0.25, 0.5, 0.75])
    return int(v.size), float(q1), float(med), float(q3)


def _steady_mask(trace: Trace, tasks: Sequence[int] | None, skip: int = TRANSIT_TICKS) -> np.ndarray:
    """``(T,)`` ticks inside slots of ``tasks`` (all slots if None), without each slot's first ``skip`` ticks
    (kept when the slot is no longer than ``skip``)."""
    mask = np.zeros(trace.n_ticks, bool)
    for k, t0, t1 in np.asarray(trace.slots).reshape(-1, 3):
        if tasks is not None and int(k) not in tasks:
            continue
        t0, t1 = int(t0), min(int(t1), trace.n_ticks)
        start = t0 + skip if t1 - t0 > skip else t0
        mask[start:t1] = True
    return mask



@dataclass(frozen=True)
class SummaryRow:
    """One headline number of a figure: its distribution over ``n`` samples (usually trials).

    Attributes:
        figure: figure file stem (``light_distance_red``, ...).
        quantity: what the number is.
        n: the number of samples.
        q1, median, q3: first quartile, median and third quartile.
    """

    figure: str
    quantity: str
    n: int
    q1: float
    median: float
    q3: float


def _row(figure: str, quantity: str, values: Sequence[float]) -> SummaryRow:
    return SummaryRow(figure, quantity, *_stats(values))


def history_summary(table: Table) -> list[SummaryRow]:
    """Best-ever fitness of the last generation and the mean fitness of the last 10 % of generations."""
    if table["generation"].size == 0:
        return []
    g = table["generation"].size
    last = max(1, g // 10)
    rows = [_row("fitness_history", f"best_ever (generation {int(table['generation'][-1])})",
                 table["best_ever"][-1:])]
    rows.append(_row("fitness_history", f"population mean, last {last} generation(s)", table["mean"][-last:]))
    return rows


def fitness_summary(table: Table, spec: ExperimentSpec) -> list[SummaryRow]:
    """Per-task fitness and geometric mean over the trials, then over the trials of each task order when
    there are several (a genome that scores by the lights' timing rather than by pursuing them is bimodal
    by order: docs/results.md section 3)."""
    keys = [c for c in table if c not in ("trial", "order", "fitness")]
    label = {k: k if k == "geometric_mean" else f"fitness {k}" for k in keys}
    rows = [_row("fitness_boxplot", label[k], table[k]) for k in keys]
    orders = list(dict.fromkeys(table["order"].tolist())) if "order" in table else []
    if len(orders) > 1:
        for order in orders:
            sel = table["order"] == order
            rows += [_row("fitness_boxplot", f"{label[k]}, order {order}", table[k][sel]) for k in keys]
    return rows


def light_summary(traces: Sequence[Trace], spec: ExperimentSpec, light: str, figure: str
                  ) -> list[SummaryRow]:
    """Per-trial mean robot-to-light distance (per robot group) in the steady state (slot ticks after the
    first :data:`TRANSIT_TICKS`) of the slots whose task pursues that light (``light="task"``: all slots
    with a light; a light no task pursues: the whole episode)."""
    if light == "task":
        tasks = [k for k, c in enumerate(spec.task_lights) if c is not None]
        what = "light of the task in force"
    else:
        tasks = [k for k, c in enumerate(spec.task_lights) if c == light] or None
        what = f"{light} light" + (f" during {'/'.join(spec.task_name(k) for k in tasks)}" if tasks else "")
    rows = []
    for gname, masks in robot_groups(traces):
        vals = []
        for i, tr in enumerate(traces):
            d = task_light_distances(tr, spec.task_lights) if light == "task" else light_distances(tr, light)
            sel = _steady_mask(tr, tasks)
            block = d[sel][:, masks[i]]
            vals.append(float(np.nanmean(block)) if np.isfinite(block).any() else math.nan)
        label = f"mean distance to {what}, steady state" + ("" if gname == "all" else f", {gname}")
        rows.append(_row(figure, label, vals))
    return rows


#: Eq. 4.3's reach: a robot within this distance of a light counts as at it (``H(0.5 - d)``), units.
NEAR_LIGHT = 0.5


def following_summary(traces: Sequence[Trace], spec: ExperimentSpec) -> list[SummaryRow]:
    """Which light each robot group follows (experiment 2: the task's light, or any light?).

    Per trial and robot group, over the steady-state ticks (slot ticks after the first
    :data:`TRANSIT_TICKS`) of the slots whose task pursues a light: the share of robot-ticks within
    :data:`NEAR_LIGHT` of the light of the task in force (Eq. 4.3's ``H(0.5 - d)``), and, where the other
    tasks pursue other lights, the share within :data:`NEAR_LIGHT` of one of those. A group that follows the
    task scores high on the first and low on the second; one that follows any light, similar on both."""
    tasks = [k for k, c in enumerate(spec.task_lights) if c is not None]
    rows = []
    for gname, masks in robot_groups(traces):
        own, other = [], []
        for i, tr in enumerate(traces):
            colours = set(map(str, tr.light_colors))
            task = np.asarray(tr.task)
            sel = _steady_mask(tr, tasks)
            d_own = task_light_distances(tr, spec.task_lights)
            d_other = np.full_like(d_own, np.inf)
            for k in tasks:  # during task k: the nearest of the lights the other tasks pursue
                now = task == k
                for c in {spec.task_lights[j] for j in tasks if j != k} & colours:
                    d_other[now] = np.minimum(d_other[now], light_distances(tr, c)[now])
            block = sel & np.isfinite(d_own).any(axis=1)
            if not block.any() or not masks[i].any():
                continue
            own.append(float((d_own[block][:, masks[i]] < NEAR_LIGHT).mean()))
            other.append(float((d_other[block][:, masks[i]] < NEAR_LIGHT).mean()))
        suffix = "" if gname == "all" else f", {gname}"
        rows.append(_row("light_distance_task", f"share of steady-state ticks within {NEAR_LIGHT} of the "
                         f"light of the task in force{suffix}", own))
        if len(tasks) > 1:
            rows.append(_row("light_distance_task", f"share of steady-state ticks within {NEAR_LIGHT} of the "
                             f"other task's light{suffix}", other))
    return rows


#: the thesis's following distance (~0.2 m, section 5.1), units: a group has reached the task's light when
#: its median robot is this close.
REACH_DISTANCE = 0.66
#: the transit the thesis reports after a switch (Fig. 5.3, 5.10-5.11: 300-500 ticks), ticks.
REACH_WITHIN = 500


def transit_summary(traces: Sequence[Trace], spec: ExperimentSpec, figure: str = "light_distance_task",
                    reach: float = REACH_DISTANCE, within: int = REACH_WITHIN) -> list[SummaryRow]:
    """How long each robot group takes to reach the light of the new task after a switch.

    For every slot after the first (a switch at its start ``t0``) whose task pursues a light, per trial and
    robot group: the ticks from ``t0`` to the first tick at which the group's median distance to that
    light is ``<= reach`` units (the slot's length when it never is: censored), and whether that took at
    most ``within`` ticks. Rows: the distribution of the transit time (one sample per trial and such
    slot), and of the per-trial share of such slots reached within ``within`` ticks (its mean over
    trials is the share of trials reaching it when there is one switch)."""
    rows = []
    for gname, masks in robot_groups(traces):
        ticks, reached = [], []
        for i, tr in enumerate(traces):
            if not masks[i].any():
                continue
            d = task_light_distances(tr, spec.task_lights)[:, masks[i]]
            hits = []
            for k, t0, t1 in np.asarray(tr.slots).reshape(-1, 3)[1:]:
                t0, t1 = int(t0), min(int(t1), tr.n_ticks)
                if spec.task_lights[int(k)] is None or t1 <= t0 or not np.isfinite(d[t0:t1]).any():
                    continue
                near = np.flatnonzero(np.median(d[t0:t1], axis=1) <= reach)
                dt = int(near[0]) if near.size else t1 - t0
                ticks.append(dt)
                hits.append(near.size > 0 and dt <= within)
            if hits:
                reached.append(float(np.mean(hits)))
        if not ticks:
            continue
        suffix = "" if gname == "all" else f", {gname}"
        rows.append(_row(figure, f"ticks from a switch until the median robot is within "
                         f"{reach} of the new task's light (slot length if never){suffix}", ticks))
        rows.append(_row(figure, f"share of switches reached within {within} ticks{suffix}",
                         reached))
    return rows


#: the lesion ``swarm2d analyze`` makes where the robots have an IR receiver: every receiver reads 0 (what
#: it reads with no sender in range), so the messages carry nothing (``--clamp`` spelling).
LESION = "IR_receiver=0"
LESION_LABEL = "IR receivers clamped at 0"


@dataclass(frozen=True)
class Lesion:
    """The combined fitness of the swarm intact and with :data:`LESION`, on the same trial seeds.

    Attributes:
        intact, lesioned: the two medians of the per-trial geometric mean (Eq. 4.8).
        kept: ``lesioned / intact`` (NaN where intact is not positive).
        p: two-sided Mann-Whitney U test of the two per-trial distributions.
    """

    intact: float
    lesioned: float
    kept: float
    p: float


def lesion_summary(traces: Sequence[Trace], lesioned: Sequence[Trace], spec: ExperimentSpec
                   ) -> tuple[list[SummaryRow], Lesion]:
    """The post-evaluation again with the IR receivers clamped (``lesioned``: the same trial seeds as
    ``traces``): its per-task fitness and geometric mean, and which light each robot group follows
    (:func:`following_summary`), as rows of the ``lesion`` figure; and the :class:`Lesion` comparison. A
    swarm whose uninformed robots learn the task from the messages loses fitness and its uninformed
    robots' preference for the task's light; one that does not use them keeps both."""
    from swarm2d.transfer import summarize
    intact, cut = fitness_table(traces, spec), fitness_table(lesioned, spec)
    keys = [c for c in cut if c not in ("trial", "order", "fitness")]
    rows = [_row("lesion", (k if k == "geometric_mean" else f"fitness {k}") + f", {LESION_LABEL}", cut[k])
            for k in keys]
    rows += [replace(r, figure="lesion", quantity=f"{r.quantity}, {LESION_LABEL}")
             for r in following_summary(lesioned, spec)]
    a, b = intact["geometric_mean"], cut["geometric_mean"]
    if not (np.isfinite(a).any() and np.isfinite(b).any()):
        return rows, Lesion(math.nan, math.nan, math.nan, math.nan)
    c = summarize({"intact": a[np.isfinite(a), None], "cut": b[np.isfinite(b), None]}, ["combined"])[0]
    return rows, Lesion(c["intact_median"], c["cut_median"], c["cut_kept"], c["cut_p"])


def cube_summary(traces: Sequence[Trace], spec: ExperimentSpec) -> list[SummaryRow]:
    """Per cube: its distance to the nest at the end of the episode's last cube-transport slot."""
    rows = []
    per_cube: dict[int, list[float]] = {}
    for tr in traces:
        if tr.cube_pose.shape[1] == 0 or tr.nest < 0 or spec.cube_task is None:
            continue
        ends = [min(int(t1), tr.n_ticks) - 1 for k, _, t1 in np.asarray(tr.slots).reshape(-1, 3)
                if int(k) == spec.cube_task]
        if not ends:
            continue
        d = nest_distances(tr)[ends[-1]]
        for c, v in enumerate(d):
            per_cube.setdefault(c, []).append(float(v))
    for c in sorted(per_cube):
        rows.append(_row("cube_distance", f"cube {c} distance to nest, end of last cube slot", per_cube[c]))
    return rows


def collected_summary(table: Table) -> list[SummaryRow]:
    """Cubes collected at the end of each cube-transport slot ordinal."""
    return [_row("cubes_collected", f"cubes in nest, end of cube slot {int(j) + 1}",
                 table["collected"][table["cube_slot"] == j]) for j in np.unique(table["cube_slot"])]


def message_summary(traces: Sequence[Trace], spec: ExperimentSpec) -> list[SummaryRow]:
    """Per-trial mean message (per group, channel and task) over the ticks of that task."""
    rows = []
    K = max((tr.messages.shape[2] if tr.messages.ndim == 3 else 0 for tr in traces), default=0)
    n_tasks = max((int(np.max(tr.task)) + 1 for tr in traces if tr.n_ticks), default=0)
    for gname, masks in robot_groups(traces):
        for ch in range(K):
            for k in range(n_tasks):
                vals = []
                for i, tr in enumerate(traces):
                    if tr.messages.ndim != 3 or tr.messages.shape[2] != K:
                        continue
                    block = tr.messages[np.asarray(tr.task) == k][:, masks[i], ch]
                    vals.append(float(block.mean()) if block.size else math.nan)
                ch_label = f" channel {ch}" if K > 1 else ""
                rows.append(_row("messages", f"mean message{ch_label} during {spec.task_name(k)}, {gname}",
                                 vals))
    return rows


def pca_summary(traces: Sequence[Trace], p: PCA) -> list[SummaryRow]:
    """Share of variance on the first 3 axes: of the pooled data (n = 1) and per trial."""
    k = min(3, p.components.shape[0])
    rows = [_row("pca", f"explained variance ratio of {k} PCs, all trials pooled",
                 [float(p.explained_ratio[:k].sum())])]
    vals = [captured_variance(tr, p, k) for tr in traces if tr.activity.ndim == 3 and tr.activity.shape[2]]
    rows.append(_row("pca", f"share of each trial's variance on the {k} pooled PCs", vals))
    return rows



def _fmt(v: float) -> str:
    return "nan" if not np.isfinite(v) else f"{v:.4g}"


@dataclass
class Summary:
    """What :func:`analyze` produced.

    Attributes:
        rows: the headline numbers (also ``summary.csv`` and the table in ``index.md``).
        files: every file written, in writing order.
        index: the ``index.md`` path.
        experiment: the experiment analysed.
        n_trials: the number of episodes.
        timings_s: wall time of each step (figure stem -> seconds).
        checks: the thesis's claims against these numbers (:func:`swarm2d.analysis.thesis.thesis_checks`).
    """

    rows: list[SummaryRow]
    files: list[Path] = field(default_factory=list)
    index: Path | None = None
    experiment: str = ""
    n_trials: int = 0
    timings_s: dict[str, float] = field(default_factory=dict)
    checks: list = field(default_factory=list)

    def table(self) -> Table:
        """The rows as a table (``figure, quantity, n, q1, median, q3``)."""
        cols = ("figure", "quantity", "n", "q1", "median", "q3")
        return {c: np.array([getattr(r, c) for r in self.rows]) for c in cols} if self.rows else \
            {c: np.zeros(0) for c in cols}

    def markdown(self) -> str:
        """The rows as a Markdown table."""
        lines = ["| figure | quantity | n | Q1 | median | Q3 |", "|---|---|---:|---:|---:|---:|"]
        lines += [f"| {r.figure} | {r.quantity} | {r.n} | {_fmt(r.q1)} | {_fmt(r.median)} | {_fmt(r.q3)} |"
                  for r in self.rows]
        return "\n".join(lines)

    def __str__(self) -> str:
        head = ("figure", "quantity", "n", "Q1", "median", "Q3")
        body = [(r.figure, r.quantity, str(r.n), _fmt(r.q1), _fmt(r.median), _fmt(r.q3)) for r in self.rows]
        widths = [max(len(x[j]) for x in [head, *body]) for j in range(len(head))]
        fmt = "  ".join(f"{{:{'<' if j < 2 else '>'}{w}}}" for j, w in enumerate(widths))
        lines = [f"{self.experiment}: {self.n_trials} trials", fmt.format(*head)]
        lines += [fmt.format(*x) for x in body]
        if self.checks:
            lines += ["", "against the thesis:"]
            for c in self.checks:
                met = "" if c.met is None or c.target == "-" else ("  met" if c.met else "  NOT met")
                lines.append(f"  {c.claim}: {_fmt(c.ours)} (target {c.target}; thesis {c.thesis}){met}")
        return "\n".join(lines)


# -- entry point ---------------------------------------------------------------------------------------------
