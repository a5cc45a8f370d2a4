"""Post-evaluation analysis: the numbers behind the thesis's chapter 5 figures, and :func:`analyze`.

Everything here except :func:`analyze` is a pure function of recorded episodes (:class:`swarm2d.trace.Trace`)
and of the run history (one dict per generation, as :mod:`swarm2d.evolution` records it). Each figure's
numbers come back as a *table*: a ``dict`` of equally long 1-D numpy arrays, one per CSV column, in column
order, so that the CSV written beside a figure holds exactly what the figure plots.

Statistics over time ("bands") are computed per tick over every sample present at that tick: for the
robot-to-light distance and the messages the samples are trials x robots (of the robot group plotted), for
the cube-to-nest distance trials (one cube at a time). Quartiles use :func:`numpy.quantile` with its
default ``linear`` method (type 7 of Hyndman and Fan); ticks beyond a shorter episode are NaN and skipped.

:func:`analyze` writes every figure (PNG + SVG), its CSV, ``summary.csv`` and ``index.md`` into a directory
and returns a :class:`Summary`. See docs/analysis.md for the figure list and the thesis counterparts.
"""

from __future__ import annotations

import csv
import io
import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from swarm2d.fitness import cubes_in_nest, geometric_mean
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


def _stats(values: Sequence[float]) -> tuple[int, float, float, float]:
    v = np.asarray(values, dtype=np.float64).ravel()
    v = v[np.isfinite(v)]
    if v.size == 0:
        return 0, math.nan, math.nan, math.nan
    q1, med, q3 = np.quantile(v, [0.25, 0.5, 0.75])
    return int(v.size), float(q1), float(med), float(q3)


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


# -- tables (one per figure) ---------------------------------------------------------------------------------

def _concat(parts: list[Table], columns: Sequence[str]) -> Table:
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
    return _concat(parts, BAND_COLUMNS)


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
    return _concat(parts, cols)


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
    return _concat(parts, cols)


# -- PCA ----------------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class PCA:
    """Principal components of firing rates.

    Attributes:
        mean: ``(H,)`` the centre subtracted before projecting.
        components: ``(H, H)`` orthonormal principal axes, one per row, by decreasing variance.
        explained_variance: ``(H,)`` variance along each axis (``s_k^2 / (n - 1)``).
        explained_ratio: ``(H,)`` its share of the total variance.
        n_samples: the number of rate vectors used.
    """

    mean: np.ndarray
    components: np.ndarray
    explained_variance: np.ndarray
    explained_ratio: np.ndarray
    n_samples: int

    def project(self, x: np.ndarray, k: int = 3) -> np.ndarray:
        """``(..., H)`` rates -> ``(..., k)`` coordinates on the first ``k`` axes."""
        return (np.asarray(x, dtype=np.float64) - self.mean) @ self.components[:k].T


def pca(x: np.ndarray) -> PCA:
    """PCA of ``(n, H)`` samples by the SVD of the centred data.

    The SVD is taken of the ``(H, H)`` triangular factor ``R`` of a QR decomposition of the centred data
    (``X_c = Q R`` so ``X_c`` and ``R`` share singular values and right singular vectors), which costs
    ``O(n H^2)`` time and no ``(n, n)`` or ``(n, H)`` ``U`` matrix. Signs are fixed so that each axis's
    largest-magnitude loading is positive.
    """
    x = np.asarray(x, dtype=np.float64).reshape(-1, np.shape(x)[-1])
    n, H = x.shape
    mean = x.mean(axis=0) if n else np.zeros(H)
    xc = x - mean
    r = np.linalg.qr(xc, mode="r") if n > H else xc
    _, s, vt = np.linalg.svd(r, full_matrices=False)
    comps = np.zeros((H, H))
    comps[: len(vt)] = vt
    sv = np.zeros(H)
    sv[: len(s)] = s
    flip = np.sign(comps[np.arange(H), np.argmax(np.abs(comps), axis=1)])
    comps *= np.where(flip == 0, 1.0, flip)[:, None]
    var = sv**2 / max(n - 1, 1)
    total = var.sum()
    ratio = var / total if total > 0 else np.zeros(H)
    return PCA(mean, comps, var, ratio, n)


def activity_pca(traces: Sequence[Trace]) -> PCA | None:
    """PCA over all trials x robots x ticks of the recorded firing rates (``None`` if ``H = 0``)."""
    blocks = [tr.activity.reshape(-1, tr.activity.shape[2]) for tr in traces
              if tr.activity.ndim == 3 and tr.activity.shape[2] > 0]
    if not blocks or len({b.shape[1] for b in blocks}) != 1:
        return None
    return pca(np.concatenate(blocks))


def captured_variance(trace: Trace, p: PCA, k: int = 3) -> float:
    """Share of one episode's rate variance (about the global PCA mean) lying in the first ``k`` global
    axes: ``sum |P_k (u - mean)|^2 / sum |u - mean|^2`` over robots and ticks."""
    xc = trace.activity.reshape(-1, trace.activity.shape[2]) - p.mean
    total = float(np.sum(xc**2))
    return float(np.sum((xc @ p.components[:k].T) ** 2) / total) if total > 0 else math.nan


def pca_robots(traces: Sequence[Trace], trial: int) -> list[tuple[str, int]]:
    """The robots whose trajectories the PCA figure shows for ``trial``: the first informed and the first
    uninformed robot when the episode has both (Fig. 5.14a/b), else robot 0 (Fig. 5.7)."""
    inf = np.asarray(traces[trial].informed, bool)
    if inf.any() and not inf.all():
        return [("informed", int(np.flatnonzero(inf)[0])), ("uninformed", int(np.flatnonzero(~inf)[0]))]
    return [("robot", 0)]


def pca_trajectory_table(traces: Sequence[Trace], p: PCA, trial: int, spec: ExperimentSpec) -> Table:
    """Projected trajectories plotted in Fig. 5.7/5.14: ``trial, robot, group, tick, task, task_name, pc1,
    pc2, pc3`` for the robots of :func:`pca_robots`."""
    parts = []
    tr = traces[trial]
    k = min(3, p.components.shape[0])
    for gname, r in pca_robots(traces, trial):
        z = p.project(tr.activity[:, r, :], k)
        z = np.pad(z, ((0, 0), (0, 3 - k)), constant_values=np.nan)
        T = tr.n_ticks
        task = np.asarray(tr.task, dtype=np.int64)
        parts.append({"trial": np.full(T, trial), "robot": np.full(T, r), "group": np.full(T, gname),
                      "tick": np.arange(T), "task": task,
                      "task_name": np.array([spec.task_name(int(t)) for t in task], dtype=str),
                      "pc1": z[:, 0], "pc2": z[:, 1], "pc3": z[:, 2]})
    return _concat(parts, ("trial", "robot", "group", "tick", "task", "task_name", "pc1", "pc2", "pc3"))


def pca_variance_table(p: PCA) -> Table:
    """``component`` (1-based), ``explained_variance``, ``explained_ratio``, ``cumulative_ratio``."""
    return {"component": np.arange(1, len(p.explained_variance) + 1),
            "explained_variance": p.explained_variance, "explained_ratio": p.explained_ratio,
            "cumulative_ratio": np.cumsum(p.explained_ratio)}


def representative_trial(traces: Sequence[Trace], order: tuple[int, ...] | None = None) -> int:
    """The trial (of ``order`` if given) whose combined fitness is nearest the median of those trials."""
    idx = [i for i, tr in enumerate(traces) if order is None or task_order(tr) == order] or \
        list(range(len(traces)))
    f = np.array([traces[i].fitness for i in idx], dtype=np.float64)
    f = np.where(np.isfinite(f), f, -np.inf)
    med = np.median(f[np.isfinite(f)]) if np.isfinite(f).any() else 0.0
    return idx[int(np.argmin(np.abs(f - med)))]


# -- headline numbers ----------------------------------------------------------------------------------------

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
    """Per-task fitness and geometric mean over the trials."""
    keys = [c for c in table if c not in ("trial", "order", "fitness")]
    return [_row("fitness_boxplot", k if k == "geometric_mean" else f"fitness {k}", table[k]) for k in keys]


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
    path.write_text(buf.getvalue())
    return path


def read_csv(path: str | Path) -> list[dict[str, str]]:
    """Rows of a CSV as dicts of strings (e.g. RUN_DIR/history.csv for :func:`analyze`)."""
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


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
    """

    rows: list[SummaryRow]
    files: list[Path] = field(default_factory=list)
    index: Path | None = None
    experiment: str = ""
    n_trials: int = 0
    timings_s: dict[str, float] = field(default_factory=dict)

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
        return "\n".join(lines)


# -- entry point ---------------------------------------------------------------------------------------------

@dataclass
class _Figure:
    stem: str
    caption: str
    csvs: list[str]
    images: list[str] = field(default_factory=lambda: ["png", "svg"])


def analyze(traces: Sequence[Trace], history: Sequence[Mapping] | None, out_dir: str | Path, *,
            experiment: str | None = "auto", task_names: Sequence[str] | None = None,
            episode: int | None = None, snapshot_count: int = 8, trail: int = 200,
            gif_stride: int | None = None, gif_fps: int = 10, echo: bool = False) -> Summary:
    """Write every chapter 5 figure of a post-evaluation into ``out_dir`` and return the headline numbers.

    For each figure ``<stem>.png`` and ``<stem>.svg`` are written with ``<stem>.csv`` (the plotted numbers),
    then ``summary.csv`` and ``index.md`` (every figure with its caption, and the summary table). Figures
    whose data the episodes lack (no history, no cubes, ``K = 0`` messages, ``H = 0`` activity) are skipped.

    Args:
        traces: post-evaluation episodes of one genome (any task orders, any number of slots).
        history: the run's per-generation records (``generation, best, mean, median, best_ever, ...``;
            numbers or numeric strings, e.g. :func:`read_csv` of history.csv), or None.
        out_dir: directory to write into (created).
        experiment: ``"task_switching"``, ``"communication"`` (alias ``"light_switching"``: the config's
            ``algorithm.fitness_function`` can be passed as is) or ``"auto"``/None
            (:func:`detect_experiment`).
        task_names: display names of the task indices (default ``A1, B1`` / ``A2, B2``).
        episode: trial shown in the snapshots, the animation and the PCA trajectory; default the trial of the
            first task order whose fitness is nearest that order's median (:func:`representative_trial`).
        snapshot_count: frames in the snapshot grid (:func:`snapshot_times`: evenly spaced, slot starts
            included).
        trail: trail length in ticks in the snapshots and the animation.
        gif_stride: ticks between animation frames (default ``max(1, T // 150)``).
        gif_fps: animation frames per second.
        echo: print the summary table.

    Returns:
        the :class:`Summary` (rows, files, index path, timings).
    """
    from swarm2d import plots  # matplotlib only when figures are drawn

    traces = list(traces)
    if not traces:
        raise ValueError("analyze needs at least one trace")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    spec = resolve_spec(experiment, traces, task_names)
    summary = Summary(rows=[], experiment=spec.name, n_trials=len(traces))
    figures: list[_Figure] = []
    switches = order_switches(traces, spec)
    t_all = time.perf_counter()

    def step(stem: str, fn: Callable[[], None]) -> None:
        t0 = time.perf_counter()
        fn()
        summary.timings_s[stem] = time.perf_counter() - t0

    def save_table(name: str, table: Table) -> None:
        summary.files.append(write_csv(out / f"{name}.csv", table))

    def save_fig(fig, stem: str) -> None:
        summary.files.extend(plots.save_figure(fig, out / stem))

    if history:
        def do_history() -> None:
            tab = fitness_history_table(history)
            save_table("fitness_history", tab)
            save_fig(plots.plot_fitness_history(tab), "fitness_history")
            summary.rows.extend(history_summary(tab))
            figures.append(_Figure("fitness_history", "Fitness over generations: best and mean of each "
                                   "generation's population and the best ever (Fig. 5.1a / 5.8a).",
                                   ["fitness_history"]))
        step("fitness_history", do_history)

    def do_boxplot() -> None:
        tab = fitness_table(traces, spec)
        save_table("fitness_boxplot", tab)
        fig, stats = plots.plot_fitness_boxplot(tab)
        save_table("fitness_boxplot_stats", stats)
        save_fig(fig, "fitness_boxplot")
        summary.rows.extend(fitness_summary(tab, spec))
        figures.append(_Figure("fitness_boxplot", f"Post-evaluation fitness over {len(traces)} trials: each "
                               "task and their geometric mean (Eq. 4.8); boxes span Q1-Q3, whiskers 1.5 IQR "
                               "(Fig. 5.1b / 5.8b).", ["fitness_boxplot", "fitness_boxplot_stats"]))
    step("fitness_boxplot", do_boxplot)

    colors = set()
    for tr in traces:
        colors |= set(map(str, tr.light_colors))
    lights = [c for c in spec.light_figures if c in colors]
    if spec.task_light_figure and lights:
        lights.append("task")
    for light in lights:
        stem = f"light_distance_{light}"

        def do_light(light=light, stem=stem) -> None:
            tab = light_distance_table(traces, spec, light)
            save_table(stem, tab)
            what = "the light of the task in force" if light == "task" else f"the {light} light"
            save_fig(plots.plot_bands(tab, spec, switches, ylabel=f"distance to {what}",
                                      title=f"Distance robot to {what}"), stem)
            summary.rows.extend(light_summary(traces, spec, light, stem))
            split = " Informed and uninformed robots apart." if robot_groups(traces)[0][0] != "all" else ""
            figures.append(_Figure(stem, f"Distance of the robots to {what} per task order: median and Q1-Q3 "
                                   "band over trials x robots per tick; vertical lines at the task switches "
                                   f"(Fig. 5.3, 5.6a, 5.10-5.12).{split}", [stem]))
        step(stem, do_light)

    has_cubes = spec.cube_task is not None and any(tr.cube_pose.shape[1] > 0 and tr.nest >= 0
                                                   for tr in traces)
    if has_cubes:
        def do_cubes() -> None:
            tab = cube_distance_table(traces, spec)
            save_table("cube_distance", tab)
            save_fig(plots.plot_bands(tab, spec, switches, ylabel="distance cube to nest centre",
                                      title="Distance cube to nest", hline=float(tab["nest_radius"][0]),
                                      hline_label="nest radius"), "cube_distance")
            summary.rows.extend(cube_summary(traces, spec))
            figures.append(_Figure("cube_distance", "Distance of each cube to the nest centre per task "
                                   "order: median and Q1-Q3 band over trials; horizontal line at the nest "
                                   "radius, vertical lines at the switches (Fig. 5.4, 5.6b).",
                                   ["cube_distance"]))
            col = cubes_collected_table(traces, spec)
            hist = collected_histogram(col)
            save_table("cubes_collected", col)
            save_table("cubes_collected_hist", hist)
            save_fig(plots.plot_collected(hist), "cubes_collected")
            summary.rows.extend(collected_summary(col))
            figures.append(_Figure("cubes_collected", "Share of trials with 0..M cubes in the nest at the "
                                   "end of each cube-transport slot (Eq. 4.5; Fig. 5.5).",
                                   ["cubes_collected", "cubes_collected_hist"]))
        step("cube_distance", do_cubes)

    if any(tr.messages.ndim == 3 and tr.messages.shape[2] > 0 for tr in traces):
        def do_messages() -> None:
            tab = message_table(traces, spec)
            save_table("messages", tab)
            save_fig(plots.plot_messages(tab, spec, switches), "messages")
            summary.rows.extend(message_summary(traces, spec))
            figures.append(_Figure("messages", "Messages sent per task order by informed and uninformed "
                                   "robots: median and Q1-Q3 band over trials x robots per tick; background "
                                   "shaded by the task in force (Fig. 5.13).", ["messages"]))
        step("messages", do_messages)

    ep = representative_trial(traces, next(iter(group_by_order(traces)))) if episode is None else int(episode)
    if not 0 <= ep < len(traces):
        raise ValueError(f"episode {ep} out of range for {len(traces)} traces")

    p = activity_pca(traces)
    if p is not None:
        def do_pca() -> None:
            tab = pca_trajectory_table(traces, p, ep, spec)
            var = pca_variance_table(p)
            save_table("pca", tab)
            save_table("pca_variance", var)
            save_fig(plots.plot_pca(tab, var, spec), "pca")
            summary.rows.extend(pca_summary(traces, p))
            figures.append(_Figure("pca", f"Firing rates of trial {ep} projected on the 3 principal "
                                   "components of all trials x robots x ticks, coloured by task "
                                   "(Fig. 5.7 / 5.14).",
                                   ["pca", "pca_variance"]))
        step("pca", do_pca)

    tr = traces[ep]
    times = snapshot_times(tr, snapshot_count)

    def do_snapshots() -> None:
        fig, tab = plots.snapshot_figure(tr, times, trail=trail, task_names=spec.task_names)
        save_table("snapshots", tab)
        save_fig(fig, "snapshots")
        order = spec.order_label(task_order(tr), " -> ")
        figures.append(_Figure("snapshots", f"Recreated 2D frames of trial {ep} ({order}) at ticks "
                               f"{', '.join(map(str, times))}: robots with heading, cubes (carried: red "
                               "edge), lights, ground areas (nest: dashed edge), trails (Fig. 5.2 / 5.9).",
                               ["snapshots"]))
    step("snapshots", do_snapshots)

    stride = gif_stride or max(1, tr.n_ticks // 150)

    def do_anim() -> None:
        paths = plots.animate(tr, out / "episode.gif", fps=gif_fps, stride=stride, trail=trail,
                              task_names=spec.task_names)
        summary.files.extend(paths)
        figures.append(_Figure("episode", f"Animation of trial {ep}, every {stride} ticks at {gif_fps} "
                               "frames/s.", [], [p.suffix[1:] for p in paths]))
    step("animation", do_anim)

    save_table("summary", summary.table())
    summary.timings_s["total"] = time.perf_counter() - t_all
    summary.index = _write_index(out, spec, traces, figures, summary, ep)
    summary.files.append(summary.index)
    if echo:
        print(summary)
    return summary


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


def _write_index(out: Path, spec: ExperimentSpec, traces: Sequence[Trace], figures: list[_Figure],
                 summary: Summary, ep: int) -> Path:
    orders = group_by_order(traces)
    tr = traces[0]
    lines = [f"# Post-evaluation analysis: {spec.name}", "",
             f"{len(traces)} trials; task orders: "
             + ", ".join(f"{spec.order_label(o, ' -> ')} ({len(i)})" for o, i in orders.items())
             + f"; {tr.n_ticks} ticks of {tr.dt_s:g} s; backend {tr.meta.get('backend', '?')}, "
             f"config {tr.meta.get('config_name', '?')}.", "",
             "Quartiles are per tick over trials x robots (see docs/analysis.md).", "",
             "## Summary", "", summary.markdown(), "", "Numbers: [summary.csv](summary.csv).", ""]
    for f in figures:
        lines += [f"## {f.stem}", ""]
        main = "gif" if "gif" in f.images else f.images[0]
        lines += [f"![{f.stem}]({f.stem}.{main})", "", f.caption, ""]
        links = [f"[{ext.upper()}]({f.stem}.{ext})" for ext in f.images if ext != main]
        links += [f"[{c}.csv]({c}.csv)" for c in f.csvs]
        if links:
            lines += ["Files: " + ", ".join(links) + ".", ""]
    lines += [f"Representative episode: trial {ep}.", ""]
    path = out / "index.md"
    path.write_text("\n".join(lines))
    return path
