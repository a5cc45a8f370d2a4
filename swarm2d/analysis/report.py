"""``analyze``: every chapter 5 figure of a post-evaluation (PNG + SVG), its CSV, ``summary.csv`` and
``index.md`` into a directory (the numbers: :mod:`swarm2d.analysis.tables`, :mod:`~swarm2d.analysis.pca`,
:mod:`~swarm2d.analysis.summary`; the drawing: :mod:`swarm2d.plots`)."""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from swarm2d.analysis.pca import activity_pca, pca_trajectory_table, pca_variance_table
from swarm2d.analysis.summary import (
    Summary,
    collected_summary,
    cube_summary,
    fitness_summary,
    following_summary,
    history_summary,
    lesion_summary,
    light_summary,
    message_summary,
    pca_summary,
    transit_summary,
)
from swarm2d.analysis.tables import (
    ExperimentSpec,
    Table,
    collected_histogram,
    cube_distance_table,
    cubes_collected_table,
    fitness_history_table,
    fitness_table,
    group_by_order,
    light_distance_table,
    message_table,
    order_switches,
    representative_trial,
    resolve_spec,
    robot_groups,
    snapshot_times,
    task_order,
    write_csv,
)
from swarm2d.analysis.thesis import checks_markdown, checks_table, thesis_checks
from swarm2d.runfiles import write_text_atomic
from swarm2d.trace import Trace

__all__ = ["analyze"]


@dataclass
class _Figure:
    stem: str
    caption: str
    csvs: list[str]
    images: list[str] = field(default_factory=lambda: ["png", "svg"])


def analyze(traces: Sequence[Trace], history: Sequence[Mapping] | None, out_dir: str | Path, *,
            experiment: str | None = "auto", task_names: Sequence[str] | None = None,
            episode: int | None = None, snapshot_count: int = 8, trail: int = 200,
            gif_stride: int | None = None, gif_fps: int = 10, echo: bool = False,
            lesioned: Sequence[Trace] | None = None) -> Summary:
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
        lesioned: the same trials again with the IR receivers clamped at 0
            (:data:`~swarm2d.analysis.summary.LESION`), or None: the ``lesion`` figure (fitness intact and
            clamped), its summary rows (:func:`~swarm2d.analysis.summary.lesion_summary`) and, for
            experiment 2, the checks that the swarm uses its messages and that they carry the task.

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
            if light == "task":
                summary.rows.extend(following_summary(traces, spec))
            if light == lights[-1]:  # the task's light (experiment 2), else the one light (experiment 1)
                summary.rows.extend(transit_summary(traces, spec, stem))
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

    lesion = None
    if lesioned:
        def do_lesion() -> None:
            nonlocal lesion
            from swarm2d.analysis.summary import LESION_LABEL
            from swarm2d.transfer import boxplot
            rows, lesion = lesion_summary(traces, lesioned, spec)
            tab = fitness_table(lesioned, spec)
            save_table("lesion", tab)
            cols = [c for c in tab if c not in ("trial", "order", "fitness")]
            scores = {c: np.column_stack([t[k] for k in cols]) for c, t in
                      (("intact", fitness_table(traces, spec)), (LESION_LABEL, tab))}
            title = f"same genome, same seeds: intact and with the {LESION_LABEL}"
            summary.files.append(boxplot(scores, cols, out / "lesion.png", title=title))
            summary.rows.extend(rows)
            figures.append(_Figure("lesion", f"Fitness of the same {len(traces)} trials intact and with the "
                                   f"{LESION_LABEL} (a lesion test: a swarm that uses its messages loses "
                                   f"fitness without them; combined medians {lesion.intact:.3f} and "
                                   f"{lesion.lesioned:.3f}, U test p = {lesion.p:.3g}).", ["lesion"],
                                   ["png"]))
        step("lesion", do_lesion)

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
    best = fitness_history_table(history)["best"] if history else None
    summary.checks = thesis_checks(spec.name, summary.rows, best, lesion)
    if summary.checks:
        save_table("thesis", checks_table(summary.checks))
    summary.timings_s["total"] = time.perf_counter() - t_all
    summary.index = _write_index(out, spec, traces, figures, summary, ep)
    summary.files.append(summary.index)
    if echo:
        print(summary)
    return summary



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
    if summary.checks:
        lines += ["## Against the thesis", "", f"The claims of the thesis's chapter 5 on {spec.name} with a "
                  "number, and ours (swarm2d.analysis.thesis; docs/analysis.md).", "",
                  checks_markdown(summary.checks), "", "Numbers: [thesis.csv](thesis.csv).", ""]
    for f in figures:
        lines += [f"## {f.stem}", ""]
        main = "gif" if "gif" in f.images else f.images[0]
        lines += [f"![{f.stem}]({f.stem}.{main})", "", f.caption, ""]
        links = [f"[{ext.upper()}]({f.stem}.{ext})" for ext in f.images if ext != main]
        links += [f"[{c}.csv]({c}.csv)" for c in f.csvs]
        if links:
            lines += ["Files: " + ", ".join(links) + ".", ""]
    lines += [f"Representative episode: trial {ep}.", ""]
    return write_text_atomic(out / "index.md", "\n".join(lines))
