"""The numbers behind the thesis's chapter 5 figures: experiments, task orders, bands, one table per figure.

Everything here is a pure function of recorded episodes (:class:`swarm2d.trace.Trace`)
and of the run history (one dict per generation, as :mod:`swarm2d.evolution` records it). Each figure's
numbers come back as a *table*: a ``dict`` of equally long 1-D numpy arrays, one per CSV column, in column
order, so that the CSV written beside a figure holds exactly what the figure plots.

Statistics over time ("bands") are computed per tick over every sample present at that tick: for the
robot-to-light distance and the messages the samples are trials x robots (of the robot group plotted), for
the cube-to-nest distance trials (one cube at a time). Quartiles use :func:`numpy.quantile` with its
default ``linear`` method (type 7 of Hyndman and Fan); ticks beyond a shorter episode are NaN and skipped.

The PCA of the firing rates is :mod:`swarm2d.analysis.pca`, the headline numbers
:mod:`swarm2d.analysis.summary`, the figures :mod:`swarm2d.plots`; :func:`swarm2d.analysis.report.analyze`
writes them all. See docs/analysis.md for the figure list and the thesis counterparts.
"""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from swarm2d.fitness import cubes_in_nest, geometric_mean
from swarm2d.runfiles import write_text_atomic
from swarm2d.trace import Trace

Table = dict[str, np.ndarray]

#: ticks at the start of each slot left out of the "steady-state" headline numbers (the thesis's transit
#: phase of Eq. 4.3, 100 cycles).
TRANSIT_TICKS = 100

#: history columns plotted and written to fitness_history.csv, in this order (others are appended).
HISTORY_COLUMNS = ("generation", "best", "mean", "median", "best_ever")


# -- experiments ---------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class ExperimentSpec:
    """What the figures of one thesis experiment show.

    Attributes:
        name: ``"task_switching"`` (experiment 1) or ``"communication"`` (experiment 2).
        task_names: display name of each task index.
        task_lights: colour of the light each task pursues, ``None`` for a task without one.
        cube_task: task index scored by cube transport (Eq. 4.5-4.7), ``None`` if no task moves cubes.
        light_figures: light colours that get a robot-to-light distance figure.
        task_light_figure: also plot the distance to the light of the task in force.
    """

    name: str
    task_names: tuple[str, ...]
    task_lights: tuple[str | None, ...]
    cube_task: int | None
    light_figures: tuple[str, ...]
    task_light_figure: bool

    def task_name(self, k: int) -> str:
        return self.task_names[k] if 0 <= k < len(self.task_names) else f"task {k}"

    def order_label(self, order: Sequence[int], sep: str = "->") -> str:
        return sep.join(self.task_name(int(k)) for k in order)


EXPERIMENTS: dict[str, ExperimentSpec] = {
    "task_switching": ExperimentSpec("task_switching", ("A1", "B1"), ("red", None), 1, ("red",), False),
    "communication": ExperimentSpec("communication", ("A2", "B2"), ("red", "yellow"), None,
                                    ("red", "yellow"), True),
}


#: other names accepted for an experiment (the fitness-function names of :mod:`swarm2d.fitness`).
EXPERIMENT_ALIASES = {"light_switching": "communication"}


def detect_experiment(traces: Sequence[Trace]) -> str:
    """``"task_switching"`` if the episodes have cubes and a nest, else ``"communication"`` if they have
    lights of two or more colours, else ``"task_switching"``."""
    if any(tr.cube_pose.shape[1] > 0 and tr.nest >= 0 for tr in traces):
        return "task_switching"
    if any(len(set(map(str, tr.light_colors))) >= 2 for tr in traces):
        return "communication"
    return "task_switching"


def resolve_spec(experiment: str | None, traces: Sequence[Trace],
                 task_names: Sequence[str] | None = None) -> ExperimentSpec:
    """The :class:`ExperimentSpec` for ``experiment`` (``None`` or ``"auto"``: :func:`detect_experiment`),
    with ``task_names`` replacing the default names when given.

    Raises:
        ValueError: unknown experiment name.
    """
    name = detect_experiment(traces) if experiment in (None, "auto") else experiment
    name = EXPERIMENT_ALIASES.get(name, name)
    if name not in EXPERIMENTS:
        valid = ", ".join([*EXPERIMENTS, *EXPERIMENT_ALIASES])
        raise ValueError(f"unknown experiment {name!r}; expected one of {valid} or 'auto'")
    spec = EXPERIMENTS[name]
    if task_names is not None:
        spec = ExperimentSpec(spec.name, tuple(map(str, task_names)), spec.task_lights, spec.cube_task,
                              spec.light_figures, spec.task_light_figure)
    return spec


# -- grouping ------------------------------------------------------------------------------------------------

def task_order(trace: Trace) -> tuple[int, ...]:
    """The tuple of the slots' tasks, e.g. ``(0, 1)`` for A->B or ``(0, 1, 0, 1)`` for A-B-A-B."""
    return tuple(int(k) for k in np.asarray(trace.slots).reshape(-1, 3)[:, 0])


def group_by_order(traces: Sequence[Trace]) -> dict[tuple[int, ...], list[int]]:
    """Trial indices grouped by :func:`task_order`, keys sorted, indices ascending."""
    groups: dict[tuple[int, ...], list[int]] = {}
    for i, tr in enumerate(traces):
        groups.setdefault(task_order(tr), []).append(i)
    return {k: groups[k] for k in sorted(groups)}


def switch_ticks(slots: np.ndarray) -> np.ndarray:
    """Ticks at which a new slot starts after the first, ``(S - 1,)`` (every slot boundary)."""
    t0 = np.asarray(slots).reshape(-1, 3)[:, 1]
    return np.sort(t0[t0 > 0]).astype(np.int64)


def order_switches(traces: Sequence[Trace], spec: ExperimentSpec) -> dict[str, np.ndarray]:
    """Slot boundaries (:func:`switch_ticks` of the order's first trial) per task-order label."""
    return {spec.order_label(o): switch_ticks(traces[idx[0]].slots)
            for o, idx in group_by_order(traces).items()}


def robot_groups(traces: Sequence[Trace]) -> list[tuple[str, list[np.ndarray]]]:
    """Robot groups to plot apart: ``[("informed", masks), ("uninformed", masks)]`` if some episode has both
    informed and uninformed robots (experiment 2), else ``[("all", masks)]``; ``masks[i]`` is ``(N_i,)``
    bool."""
    mixed = any(np.any(tr.informed) and not np.all(tr.informed) for tr in traces)
    if mixed:
        return [("informed", [np.asarray(tr.informed, bool) for tr in traces]),
                ("uninformed", [~np.asarray(tr.informed, bool) for tr in traces])]
    return [("all", [np.ones(tr.n_robots, bool) for tr in traces])]


# -- statistics ----------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class Band:
    """Per-tick quartiles over samples.

    Attributes:
        q1, median, q3: ``(T,)`` first quartile, median and third quartile (NaN where no sample).
        n: ``(T,)`` number of samples at each tick.
    """

    q1: np.ndarray
    median: np.ndarray
    q3: np.ndarray
    n: np.ndarray


def quartiles(samples: np.ndarray, axis: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """First quartile, median and third quartile of ``samples`` along ``axis`` (NaNs skipped)."""
    samples = np.asarray(samples, dtype=np.float64)
    if samples.size == 0:
        shape = list(samples.shape)
        del shape[axis]
        nan = np.full(shape, np.nan)
        return nan, nan.copy(), nan.copy()
    if np.isnan(samples).any():
        q = np.nanquantile(samples, [0.25, 0.5, 0.75], axis=axis)
    else:
        q = np.quantile(samples, [0.25, 0.5, 0.75], axis=axis)
    return q[0], q[1], q[2]


def time_band(blocks: Sequence[np.ndarray]) -> Band:
    """Quartiles per tick of the samples of several episodes.

    Args:
        blocks: one ``(T_i, n_i)`` array per episode (``n_i`` samples each, e.g. its robots); episodes
            shorter than the longest are padded with NaN.

    Returns:
        the :class:`Band` over ``T = max T_i`` ticks, samples pooled over episodes (``sum n_i`` per tick).
    """
    blocks = [np.asarray(b, dtype=np.float64).reshape(len(b), -1) for b in blocks]
    if not blocks:
        e = np.zeros(0)
        return Band(e, e, e, np.zeros(0, np.int64))
    T = max(b.shape[0] for b in blocks)
    stack = np.full((T, sum(b.shape[1] for b in blocks)), np.nan)
    col = 0
    for b in blocks:
        stack[: b.shape[0], col: col + b.shape[1]] = b
        col += b.shape[1]
    n = np.sum(~np.isnan(stack), axis=1)
    q1, med, q3 = quartiles(stack, axis=1) if stack.shape[1] else (np.full(T, np.nan),) * 3
    return Band(q1, med, q3, n.astype(np.int64))




# -- distances -----------------------------------------------------------------------------------------------

def light_distances(trace: Trace, color: str) -> np.ndarray:
    """``(T, N)`` Euclidean distance of each robot to the first light of ``color``, units."""
    light = trace.light(color)
    return np.linalg.norm(trace.robot_pose[:, :, :2] - light[:, None, :], axis=2)


def task_light_distances(trace: Trace, task_lights: Sequence[str | None]) -> np.ndarray:
    """``(T, N)`` distance of each robot to the light pursued by the task in force (NaN in ticks whose task
    pursues no light)."""
    out = np.full((trace.n_ticks, trace.n_robots), np.nan)
    task = np.asarray(trace.task)
    for k, color in enumerate(task_lights):
        if color is None or color not in set(map(str, trace.light_colors)):
            continue
        sel = task == k
        if sel.any():
            out[sel] = light_distances(trace, color)[sel]
    return out


def nest_distances(trace: Trace) -> np.ndarray:
    """``(T, M)`` distance of each cube to the centre of the nest ground area, units."""
    nest_xy = np.asarray(trace.ground)[trace.nest, :2]
    return np.linalg.norm(trace.cube_pose[:, :, :2] - nest_xy, axis=2)


def _task_column(trace: Trace, T: int) -> np.ndarray:
    task = np.full(T, -1, dtype=np.int64)
    n = min(T, trace.n_ticks)
    task[:n] = np.asarray(trace.task)[:n]
    return task



# -- tables (one per figure) ---------------------------------------------------------------------------------

def concat_tables(parts: list[Table], columns: Sequence[str]) -> Table:
    """The tables ``parts`` one after the other (columns ``columns``; empty columns for no parts)."""
    if not parts:
        return {c: np.zeros(0) for c in columns}
    return {c: np.concatenate([p[c] for p in parts]) for c in columns}


def fitness_history_table(history: Sequence[Mapping]) -> Table:
    """Fitness over generations (Fig. 5.1a, 5.8a): the history's columns as float arrays.

    Args:
        history: one record per generation (values numbers or numeric strings, as read back from CSV).

    Returns:
        ``generation`` (int) and ``best, mean, median, best_ever`` (then any other numeric keys of the
        first record), ``(G,)`` each; a missing value is NaN.
    """
    keys = list(HISTORY_COLUMNS)
    for rec in history[:1]:
        keys += [k for k in rec if k not in keys]
    table: Table = {}
    for k in keys:
        vals = []
        for rec in history:
            v = rec.get(k, math.nan)
            try:
                vals.append(float(v))
            except (TypeError, ValueError):
                vals.append(math.nan)
        arr = np.array(vals, dtype=np.float64)
        if k == "generation" and np.all(np.isfinite(arr)):
            arr = arr.astype(np.int64)
        table[k] = arr
    return table


def fitness_table(traces: Sequence[Trace], spec: ExperimentSpec) -> Table:
    """Per-trial fitness (Fig. 5.1b, 5.8b): ``trial, order``, one column per task (named by
    ``spec.task_names``), ``geometric_mean`` (Eq. 4.8 over the per-task scores) and ``fitness`` (the
    episode's recorded combined fitness)."""
    n_tasks = max((len(tr.per_task_fitness) for tr in traces), default=0)
    per = np.full((len(traces), n_tasks), np.nan)
    for i, tr in enumerate(traces):
        per[i, : len(tr.per_task_fitness)] = tr.per_task_fitness
    table: Table = {
        "trial": np.arange(len(traces)),
        "order": np.array([spec.order_label(task_order(tr)) for tr in traces], dtype=str),
    }
    for k in range(n_tasks):
        table[spec.task_name(k)] = per[:, k]
    table["geometric_mean"] = np.array([geometric_mean(row) for row in per])
    table["fitness"] = np.array([float(tr.fitness) for tr in traces])
    return table


BAND_COLUMNS = ("order", "group", "tick", "task", "q1", "median", "q3", "n")


def _band_rows(order: str, group: str, band: Band, task: np.ndarray, extra: Mapping[str, object] = ()
               ) -> Table:
    T = len(band.median)
    rows: Table = {"order": np.full(T, order), "group": np.full(T, group), "tick": np.arange(T),
                   "task": task, "q1": band.q1, "median": band.median, "q3": band.q3, "n": band.n}
    for k, v in dict(extra).items():
        rows[k] = np.full(T, v)
    return rows


def light_distance_table(traces: Sequence[Trace], spec: ExperimentSpec, light: str) -> Table:
    """Robot-to-light distance bands over time (Fig. 5.3, 5.6a, 5.10, 5.11, 5.12).

    Args:
        traces: the post-evaluation episodes.
        spec: the experiment (task names; ``task_lights`` when ``light == "task"``).
        light: a light colour, or ``"task"`` for the light of the task in force at each tick.

    Returns:
        long table ``order, group, tick, task, q1, median, q3, n``: per task order (``"A1->B1"``) and robot
        group (``all`` / ``informed`` / ``uninformed``), per tick, the quartiles of the distance over the
        trials x robots of that group (``n`` samples), units; ``task`` is the task in force.
    """
    parts = []
    groups = robot_groups(traces)
    for order, idx in group_by_order(traces).items():
        if light == "task":
            dists = {i: task_light_distances(traces[i], spec.task_lights) for i in idx}
        else:
            dists = {i: light_distances(traces[i], light) for i in idx}
        T = max(traces[i].n_ticks for i in idx)
        task = _task_column(traces[idx[0]], T)
        for gname, masks in groups:
            band = time_band([dists[i][:, masks[i]] for i in idx])
            parts.append(_band_rows(spec.order_label(order), gname, band, task))
    return concat_tables(parts, BAND_COLUMNS)


def cube_distance_table(traces: Sequence[Trace], spec: ExperimentSpec) -> Table:
    """Cube-to-nest distance bands over time, one band per cube (Fig. 5.4, 5.6b).

    Returns:
        long table ``order, group, tick, task, q1, median, q3, n, nest_radius``; ``group`` is ``"cube c"``
        and the quartiles are over the trials of that task order (units). Episodes without cubes or nest
        are left out; an empty table if none has both.
    """
    cols = (*BAND_COLUMNS, "nest_radius")
    ok = [i for i, tr in enumerate(traces) if tr.cube_pose.shape[1] > 0 and tr.nest >= 0]
    parts = []
    for order, idx in group_by_order(traces).items():
        idx = [i for i in idx if i in ok]
        if not idx:
            continue
        dists = {i: nest_distances(traces[i]) for i in idx}
        T = max(traces[i].n_ticks for i in idx)
        task = _task_column(traces[idx[0]], T)
        radius = float(np.median([traces[i].ground[traces[i].nest, 2] for i in idx]))
        for c in range(max(dists[i].shape[1] for i in idx)):
            band = time_band([dists[i][:, c: c + 1] for i in idx if dists[i].shape[1] > c])
            parts.append(_band_rows(spec.order_label(order), f"cube {c}", band, task,
                                    {"nest_radius": radius}))
    return concat_tables(parts, cols)


def cubes_collected_table(traces: Sequence[Trace], spec: ExperimentSpec) -> Table:
    """Cubes in the nest at the end of every cube-transport slot (Fig. 5.5), ``n_c`` of Eq. 4.5 through
    :func:`swarm2d.fitness.cubes_in_nest` on the slot's last tick.

    Returns:
        ``trial, order, slot`` (index in the episode's slots), ``cube_slot`` (0 for the episode's first
        cube-transport slot, 1 for the second, ...), ``t_end`` (the slot's last tick), ``collected`` and
        ``n_cubes``; empty when the experiment has no cube task.
    """
    cols = ("trial", "order", "slot", "cube_slot", "t_end", "collected", "n_cubes")
    rows: dict[str, list] = {c: [] for c in cols}
    if spec.cube_task is not None:
        for i, tr in enumerate(traces):
            if tr.cube_pose.shape[1] == 0 or tr.nest < 0:
                continue
            nest_xy, radius = tr.ground[tr.nest, :2], float(tr.ground[tr.nest, 2])
            j = 0
            for s, (k, t0, t1) in enumerate(np.asarray(tr.slots).reshape(-1, 3)):
                t_end = min(int(t1), tr.n_ticks) - 1
                if int(k) != spec.cube_task or t_end < int(t0):
                    continue
                vals = (i, spec.order_label(task_order(tr)), s, j, t_end,
                        cubes_in_nest(tr.cube_pose[t_end, :, :2], nest_xy, radius), tr.cube_pose.shape[1])
                for c, v in zip(cols, vals, strict=True):
                    rows[c].append(v)
                j += 1
    return {c: np.array(v, dtype=str if c == "order" else np.int64) for c, v in rows.items()}


def collected_histogram(table: Table) -> Table:
    """Percentage of trials with ``k`` cubes collected, per cube-transport slot ordinal (Fig. 5.5 bars).

    Returns:
        ``cube_slot, collected`` (0 .. max n_cubes), ``trials`` (count) and ``percent`` (of the trials
        having that cube slot).
    """
    cols = ("cube_slot", "collected", "trials", "percent")
    if table["trial"].size == 0:
        return {c: np.zeros(0) for c in cols}
    m = int(table["n_cubes"].max())
    out: dict[str, list] = {c: [] for c in cols}
    for j in np.unique(table["cube_slot"]):
        sel = table["cube_slot"] == j
        counts = np.bincount(table["collected"][sel], minlength=m + 1)
        for k, cnt in enumerate(counts):
            for c, v in zip(cols, (int(j), k, int(cnt), 100.0 * cnt / sel.sum()), strict=True):
                out[c].append(v)
    return {c: np.array(v) for c, v in out.items()}


def message_table(traces: Sequence[Trace], spec: ExperimentSpec) -> Table:
    """Messages sent over time by informed and uninformed robots (Fig. 5.13).

    Returns:
        long table ``order, group, channel, tick, task, q1, median, q3, n``: quartiles over trials x robots
        of the group of message channel ``channel`` (``K`` channels); empty when ``K = 0``.
    """
    cols = ("order", "group", "channel", "tick", "task", "q1", "median", "q3", "n")
    K = max((tr.messages.shape[2] if tr.messages.ndim == 3 else 0 for tr in traces), default=0)
    parts = []
    if K:
        groups = robot_groups(traces)
        for order, idx in group_by_order(traces).items():
            idx = [i for i in idx if traces[i].messages.ndim == 3 and traces[i].messages.shape[2] == K]
            if not idx:
                continue
            T = max(traces[i].n_ticks for i in idx)
            task = _task_column(traces[idx[0]], T)
            for gname, masks in groups:
                for ch in range(K):
                    band = time_band([traces[i].messages[:, masks[i], ch] for i in idx])
                    rows = _band_rows(spec.order_label(order), gname, band, task, {"channel": ch})
                    parts.append(rows)
    return concat_tables(parts, cols)


# -- PCA ----------------------------------------------------------------------------------------------------


def representative_trial(traces: Sequence[Trace], order: tuple[int, ...] | None = None) -> int:
    """The trial (of ``order`` if given) whose combined fitness is nearest the median of those trials."""
    idx = [i for i, tr in enumerate(traces) if order is None or task_order(tr) == order] or \
        list(range(len(traces)))
    f = np.array([traces[i].fitness for i in idx], dtype=np.float64)
    f = np.where(np.isfinite(f), f, -np.inf)
    med = np.median(f[np.isfinite(f)]) if np.isfinite(f).any() else 0.0
    return idx[int(np.argmin(np.abs(f - med)))]


# -- headline numbers ----------------------------------------------------------------------------------------



def snapshot_times(trace: Trace, count: int = 8) -> list[int]:
    """Ticks for the snapshot grid (Fig. 5.2): the first tick of every slot after the first, and evenly
    spaced ticks from 0 to ``T - 1`` for the rest of ``count``; when an evenly spaced tick coincides with a
    slot start, one more is spaced in (so the grid may hold a tick or two more than ``count``, at most
    ``T``)."""
    T = trace.n_ticks
    if T == 0:
        return []
    starts = {int(t) for t in switch_ticks(trace.slots) if t < T}
    count = min(max(count, len(starts) + 2), T)
    times: set[int] = set(starts)
    rest = count - len(starts)
    while len(times) < count:  # evenly spaced ticks can coincide with a slot start: add one more
        times = starts | set(np.linspace(0, T - 1, rest).round().astype(int).tolist())
        rest += 1
    return sorted(times)


# -- CSV / Markdown ------------------------------------------------------------------------------------------

def _cell(v) -> str:
    if isinstance(v, (float, np.floating)):
        return repr(float(v))
    if isinstance(v, (np.integer, np.bool_)):
        return str(v.item())
    return str(v)


def write_csv(path: Path, table: Table) -> Path:
    """Write a table (columns in order) as CSV; floats as ``repr`` (round-trip exact, ``nan``/``inf``)."""
    cols = list(table)
    n = len(table[cols[0]]) if cols else 0
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(cols)
    arrays = [table[c] for c in cols]
    for j in range(n):
        w.writerow([_cell(a[j]) for a in arrays])
    return write_text_atomic(path, buf.getvalue())


def read_csv(path: str | Path) -> list[dict[str, str]]:
    """Rows of a CSV as dicts of strings (e.g. RUN_DIR/history.csv for :func:`analyze`)."""
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))

