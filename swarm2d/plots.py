"""Figures of the post-evaluation (thesis chapter 5) and recreated 2D frames of recorded episodes.

Headless: figures are built with the object-oriented :class:`matplotlib.figure.Figure` API on an Agg canvas,
never through pyplot, so importing this module changes no global matplotlib state. The numbers plotted come
from :mod:`swarm2d.analysis.tables` tables; this module only draws them.

Frames (:func:`draw_frame`, :func:`snapshot_grid`, :func:`animate`, :func:`render_frames`) are drawn from a
:class:`~swarm2d.trace.Trace` alone. Geometry not in the trace is read from ``trace.meta`` when present:
``width``/``height`` (arena, default 10 x 10, walls at +-width/2, +-height/2), ``robot_radius`` (default
0.16), ``cube_side`` (default 0.2).
"""

from __future__ import annotations

import shutil
import subprocess
from collections.abc import Sequence
from pathlib import Path

import matplotlib
import numpy as np
from matplotlib import cbook
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.collections import LineCollection
from matplotlib.figure import Figure
from matplotlib.patches import Circle, Rectangle
from PIL import Image

from swarm2d.analysis.tables import ExperimentSpec, Table
from swarm2d.trace import Trace

#: colour of each task index (task 0 blue, task 1 red, as the thesis's Fig. 5.7 / 5.14).
TASK_COLORS = ("tab:blue", "tab:red", "tab:green", "tab:purple", "tab:brown", "tab:olive")
#: colour of each robot group in the band figures.
GROUP_COLORS = {"all": "tab:blue", "informed": "tab:red", "uninformed": "tab:blue"}
DPI = 110


def new_figure(w: float, h: float) -> Figure:
    """A ``w`` x ``h`` inch Figure (constrained layout) on the Agg canvas, without pyplot."""
    fig = Figure(figsize=(w, h), dpi=DPI, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def save_figure(fig: Figure, base: str | Path) -> list[Path]:
    """Save ``fig`` as ``base.png`` and ``base.svg``; returns both paths."""
    base = Path(base)
    paths = [base.with_name(base.name + ".png"), base.with_name(base.name + ".svg")]
    fig.savefig(paths[0], dpi=DPI)
    fig.savefig(paths[1])
    return paths


def _task_color(k: int) -> str:
    return TASK_COLORS[int(k) % len(TASK_COLORS)]


def _group_color(name: str, j: int) -> str:
    return GROUP_COLORS.get(name, f"C{j % 10}")


def _unique(a: np.ndarray) -> list:
    """Unique values in order of first appearance."""
    _, first = np.unique(a, return_index=True)
    return [a[i] for i in sorted(first)]


# -- statistics figures --------------------------------------------------------------------------------------

def plot_fitness_history(table: Table) -> Figure:
    """Best and mean fitness per generation and the best ever (Fig. 5.1a / 5.8a)."""
    fig = new_figure(6.0, 3.6)
    ax = fig.add_subplot()
    g = table["generation"]
    for key, style in (("best", dict(color="tab:blue", lw=1.4, label="best of generation")),
                       ("mean", dict(color="tab:orange", lw=1.0, label="population mean")),
                       ("best_ever", dict(color="black", lw=1.0, ls="--", label="best ever"))):
        y = np.asarray(table[key], dtype=np.float64)
        ax.plot(g, np.where(np.isfinite(y), y, np.nan), **style)
    ax.set_xlabel("generation")
    ax.set_ylabel("fitness")
    ax.set_title("Fitness over generations")
    ax.grid(alpha=0.3)
    ax.legend(loc="lower right", fontsize=8)
    return fig


def plot_fitness_boxplot(table: Table) -> tuple[Figure, Table]:
    """Boxplots of each task's fitness and the geometric mean over the trials (Fig. 5.1b / 5.8b).

    Returns:
        the figure and the box statistics drawn (``quantity, q1, median, q3, whislo, whishi, n_fliers``;
        whiskers at the farthest points within 1.5 IQR, as matplotlib and the thesis).
    """
    keys = [c for c in table if c not in ("trial", "order", "fitness")]
    data = [np.asarray(table[k], dtype=np.float64) for k in keys]
    data = [d[np.isfinite(d)] for d in data]
    stats = []
    for k, d in zip(keys, data, strict=True):
        s = cbook.boxplot_stats(d if d.size else np.array([np.nan]), whis=1.5)[0]
        s["label"] = "geometric mean" if k == "geometric_mean" else k
        stats.append(s)
    fig = new_figure(1.6 + 1.3 * len(keys), 3.6)
    ax = fig.add_subplot()
    ax.bxp(stats, flierprops=dict(marker="o", markerfacecolor="white", markeredgecolor="black"),
           medianprops=dict(color="tab:orange", lw=1.6))
    ax.set_ylabel("fitness")
    ax.set_title(f"Post-evaluation fitness ({table['trial'].size} trials)")
    ax.grid(alpha=0.3, axis="y")
    out: Table = {"quantity": np.array(keys, dtype=str)}
    for c in ("q1", "med", "q3", "whislo", "whishi"):
        out["median" if c == "med" else c] = np.array([float(s[c]) for s in stats])
    out["n_fliers"] = np.array([len(s["fliers"]) for s in stats])
    return fig, out


def _task_spans(ax, task: np.ndarray, alpha: float = 0.07) -> None:
    """Shade the background by the task in force."""
    if task.size == 0:
        return
    change = np.flatnonzero(np.diff(task)) + 1
    starts = np.r_[0, change]
    ends = np.r_[change, task.size]
    for a, b in zip(starts, ends, strict=True):
        if task[a] >= 0:
            ax.axvspan(a, b, color=_task_color(task[a]), alpha=alpha, lw=0)


def plot_bands(table: Table, spec: ExperimentSpec, switches: dict[str, np.ndarray], *, ylabel: str,
               title: str, hline: float | None = None, hline_label: str = "") -> Figure:
    """Median and Q1-Q3 bands over time, one panel per task order, one curve per group (Fig. 5.3, 5.4, 5.6,
    5.10-5.12).

    Args:
        table: a band table of :mod:`swarm2d.analysis.tables` (``order, group, tick, q1, median, q3, task``).
        spec: the experiment (task names for the panel titles).
        switches: slot boundaries (ticks) per order label, drawn as vertical lines.
        ylabel, title: labels.
        hline: a horizontal reference (the nest radius in Fig. 5.4), drawn in red.
        hline_label: its legend label.
    """
    orders = _unique(table["order"])
    fig = new_figure(max(4.8 * len(orders), 5.0), 3.5)
    axes = fig.subplots(1, max(len(orders), 1), sharey=True, squeeze=False)[0]
    for ax, order in zip(axes, orders, strict=False):
        sel = table["order"] == order
        for j, g in enumerate(_unique(table["group"][sel])):
            m = sel & (table["group"] == g)
            t, c = table["tick"][m], _group_color(str(g), j)
            ax.fill_between(t, table["q1"][m], table["q3"][m], color=c, alpha=0.25, lw=0)
            ax.plot(t, table["median"][m], color=c, lw=1.2, label=str(g))
        for s in switches.get(str(order), ()):
            ax.axvline(s, color="black", lw=1.0)
        if hline is not None:
            ax.axhline(hline, color="red", lw=1.0, label=hline_label)
        ax.set_title(f"{title}: {str(order).replace('->', ' -> ')}", fontsize=9)
        ax.set_xlabel("time step")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="upper right")
    axes[0].set_ylabel(ylabel)
    return fig


def plot_collected(hist: Table) -> Figure:
    """Percentage of trials with 0..M cubes collected, bars per cube-transport slot (Fig. 5.5)."""
    fig = new_figure(5.5, 3.5)
    ax = fig.add_subplot()
    slots = _unique(hist["cube_slot"]) if hist["cube_slot"].size else []
    width = 0.8 / max(len(slots), 1)
    for j, s in enumerate(slots):
        m = hist["cube_slot"] == s
        x = hist["collected"][m] + (j - (len(slots) - 1) / 2) * width
        ax.bar(x, hist["percent"][m], width=width, color=f"C{j}", edgecolor="black",
               label=f"end of cube slot {int(s) + 1}")
    if slots:
        ax.set_xticks(np.unique(hist["collected"]))
        ax.legend(fontsize=8)
    ax.set_xlabel("cubes collected in the nest")
    ax.set_ylabel("trials (%)")
    ax.set_title("Cubes collected per trial")
    ax.grid(alpha=0.3, axis="y")
    return fig


def plot_messages(table: Table, spec: ExperimentSpec, switches: dict[str, np.ndarray]) -> Figure:
    """Messages over time by robot group, one column per task order, one row per channel (Fig. 5.13)."""
    orders = _unique(table["order"])
    channels = sorted(set(int(c) for c in table["channel"]))
    fig = new_figure(max(4.8 * len(orders), 5.0), 3.2 * len(channels))
    axes = fig.subplots(len(channels), max(len(orders), 1), sharey=True, squeeze=False)
    for i, ch in enumerate(channels):
        for ax, order in zip(axes[i], orders, strict=False):
            sel = (table["order"] == order) & (table["channel"] == ch)
            if not sel.any():
                continue
            # the task column repeats per group: take one group's copy for the background
            _task_spans(ax, table["task"][sel & (table["group"] == table["group"][sel][0])])
            for j, g in enumerate(_unique(table["group"][sel])):
                m = sel & (table["group"] == g)
                c = _group_color(str(g), j)
                ax.fill_between(table["tick"][m], table["q1"][m], table["q3"][m], color=c, alpha=0.25, lw=0)
                ax.plot(table["tick"][m], table["median"][m], color=c, lw=1.2, label=str(g))
            for s in switches.get(str(order), ()):
                ax.axvline(s, color="black", lw=1.0)
            ch_label = f" (channel {ch})" if len(channels) > 1 else ""
            ax.set_title(f"Message sent{ch_label}: {str(order).replace('->', ' -> ')}", fontsize=9)
            ax.set_xlabel("time step")
            ax.grid(alpha=0.3)
            ax.legend(fontsize=7, loc="upper right")
        axes[i][0].set_ylabel("message")
    return fig


def plot_pca(table: Table, variance: Table, spec: ExperimentSpec) -> Figure:
    """3D trajectories of the projected firing rates, coloured by task (Fig. 5.7 / 5.14)."""
    groups = _unique(table["group"])
    fig = new_figure(4.6 * max(len(groups), 1), 4.4)
    ratio = variance["explained_ratio"]
    for j, g in enumerate(groups):
        ax = fig.add_subplot(1, max(len(groups), 1), j + 1, projection="3d")
        m = table["group"] == g
        z = np.stack([table["pc1"][m], table["pc2"][m], table["pc3"][m]], axis=1)
        task = table["task"][m]
        change = np.flatnonzero(np.diff(task)) + 1
        starts, ends = np.r_[0, change], np.r_[change, task.size]
        seen = set()
        for a, b in zip(starts, ends, strict=True):
            k = int(task[a])
            seg = z[a: min(b + 1, task.size)]  # overlap one tick so the curve stays connected
            ax.plot(seg[:, 0], seg[:, 1], seg[:, 2], color=_task_color(k), lw=0.9,
                    label=None if k in seen else spec.task_name(k))
            seen.add(k)
        for d, name in enumerate(("x", "y", "z")):
            pct = 100 * ratio[d] if d < len(ratio) else float("nan")
            getattr(ax, f"set_{name}label")(f"PC{d + 1} ({pct:.0f} %)", fontsize=8)
        robot = int(table["robot"][m][0])
        ax.set_title(f"{g} (robot {robot}, trial {int(table['trial'][m][0])})", fontsize=9)
        ax.tick_params(labelsize=6)
        ax.legend(fontsize=7)
    return fig


# -- recreated 2D frames -------------------------------------------------------------------------------------

_COLOR_ALIASES = {"grey": "0.6", "gray": "0.6", "white": "0.95"}


def _color(name: str, default: str = "0.6") -> str:
    name = str(name)
    if name in _COLOR_ALIASES:
        return _COLOR_ALIASES[name]
    return name if matplotlib.colors.is_color_like(name) else default


def arena_size(trace: Trace) -> tuple[float, float]:
    """``(width, height)`` of the arena from ``trace.meta`` (default 10 x 10)."""
    m = trace.meta
    w = m.get("width", m.get("arena_width", 10.0))
    return float(w), float(m.get("height", m.get("arena_height", 10.0)))


def frame_extent(trace: Trace, view: str = "auto", margin: float = 0.6) -> tuple[float, float, float, float]:
    """Axis limits ``(x0, x1, y0, y1)``: ``"arena"`` the whole arena; ``"auto"`` a square around everything
    the episode visits (robots, cubes, lights, ground areas), clipped to the arena."""
    w, h = arena_size(trace)
    if view == "arena":
        return -w / 2, w / 2, -h / 2, h / 2
    pts = [trace.robot_pose[:, :, :2].reshape(-1, 2), trace.cube_pose[:, :, :2].reshape(-1, 2),
           trace.light_xy.reshape(-1, 2)]
    g = np.asarray(trace.ground, dtype=np.float64).reshape(-1, 3)
    pts += [g[:, :2] - g[:, 2:3], g[:, :2] + g[:, 2:3]]
    xy = np.concatenate([p for p in pts if p.size])
    lo, hi = xy.min(axis=0) - margin, xy.max(axis=0) + margin
    c, half = (lo + hi) / 2, float(np.max(hi - lo)) / 2
    x0, x1 = max(c[0] - half, -w / 2 - 0.1), min(c[0] + half, w / 2 + 0.1)
    y0, y1 = max(c[1] - half, -h / 2 - 0.1), min(c[1] + half, h / 2 + 0.1)
    return x0, x1, y0, y1


class FrameArtists:
    """The matplotlib artists of one recreated 2D frame, created once and moved by :meth:`update`.

    Robots are green discs with a black edge and a heading line (informed robots dark green when the episode
    has uninformed ones), with an "LED" dot showing the first message channel (grey level, 0 black, 1 white)
    when the trace has messages; cubes are blue squares (red edge while carried); lights are discs of their
    colour; ground areas are shaded circles, the nest with a thick dashed edge; trails show the
    last ``trail`` ticks of each robot (and faintly each light).
    """

    def __init__(self, ax, trace: Trace, *, trail: int = 200, task_names: Sequence[str] | None = None,
                 view: str = "auto", title: bool = True, label: str = "") -> None:
        self.ax, self.trace, self.trail, self.title, self.label = ax, trace, int(trail), title, label
        self.task_names = tuple(task_names or ())
        m = trace.meta
        self.r = float(m.get("robot_radius", 0.16))
        self.side = float(m.get("cube_side", 0.2))
        w, h = arena_size(trace)
        x0, x1, y0, y1 = frame_extent(trace, view)
        ax.set_xlim(x0, x1)
        ax.set_ylim(y0, y1)
        ax.set_aspect("equal")
        ax.set_xticks([])
        ax.set_yticks([])
        ax.set_facecolor("white")
        ax.add_patch(Rectangle((-w / 2, -h / 2), w, h, fill=False, lw=3, edgecolor="black", zorder=1))
        for k, (gx, gy, gr) in enumerate(np.asarray(trace.ground, dtype=np.float64).reshape(-1, 3)):
            col = _color(trace.ground_colors[k]) if k < len(trace.ground_colors) else "0.6"
            nest = k == trace.nest
            ax.add_patch(Circle((gx, gy), gr, facecolor=col, alpha=0.45, lw=2.2 if nest else 0.6, zorder=1,
                                edgecolor="darkgoldenrod" if nest else "0.4", ls="--" if nest else "-"))
        self.light_trails, self.lights = [], []
        for k in range(trace.light_xy.shape[1]):
            col = _color(trace.light_colors[k], "orange")
            (ln,) = ax.plot([], [], color=col, lw=0.8, alpha=0.35, zorder=2)
            self.light_trails.append(ln)
            disc = Circle((0, 0), 0.14, facecolor=col, edgecolor="black", lw=0.8, zorder=6)
            ax.add_patch(disc)
            self.lights.append(disc)
        self.cubes = []
        for _ in range(trace.cube_pose.shape[1]):
            sq = Rectangle((0, 0), self.side, self.side, rotation_point="center", facecolor="tab:blue",
                           edgecolor="navy", lw=0.8, zorder=3)
            ax.add_patch(sq)
            self.cubes.append(sq)
        inf = np.asarray(trace.informed, bool)
        mixed = inf.any() and not inf.all()
        self.trails, self.bodies, self.leds = [], [], []
        for i in range(trace.n_robots):
            (ln,) = ax.plot([], [], color="tab:green", lw=0.9, alpha=0.6, zorder=2)
            self.trails.append(ln)
            face = "forestgreen" if (mixed and inf[i]) else ("lightgreen" if mixed else "limegreen")
            body = Circle((0, 0), self.r, facecolor=face, edgecolor="black", lw=1.0, zorder=4)
            ax.add_patch(body)
            self.bodies.append(body)
        self.has_led = trace.messages.ndim == 3 and trace.messages.shape[2] > 0
        if self.has_led:
            for _ in range(trace.n_robots):
                led = Circle((0, 0), 0.35 * self.r, facecolor="black", edgecolor="none", zorder=5)
                ax.add_patch(led)
                self.leds.append(led)
        self.headings = LineCollection([], colors="black", linewidths=1.3, zorder=5)
        ax.add_collection(self.headings)

    def update(self, t: int) -> list:
        """Move every artist to tick ``t``; returns the artists changed."""
        tr, t = self.trace, int(np.clip(t, 0, self.trace.n_ticks - 1))
        t0 = max(0, t - self.trail)
        pose = tr.robot_pose[t]
        for i, body in enumerate(self.bodies):
            body.center = (pose[i, 0], pose[i, 1])
            self.trails[i].set_data(tr.robot_pose[t0: t + 1, i, 0], tr.robot_pose[t0: t + 1, i, 1])
        tip = pose[:, :2] + 1.6 * self.r * np.stack([np.cos(pose[:, 2]), np.sin(pose[:, 2])], axis=1)
        self.headings.set_segments(np.stack([pose[:, :2], tip], axis=1))
        for i, led in enumerate(self.leds):
            led.center = (pose[i, 0], pose[i, 1])
            led.set_facecolor(str(float(np.clip(tr.messages[t, i, 0], 0.0, 1.0))))
        carried = {int(c) for c in np.asarray(tr.carried[t]).ravel() if c >= 0} if tr.carried.size else set()
        for c, sq in enumerate(self.cubes):
            x, y, th = tr.cube_pose[t, c]
            sq.set_xy((x - self.side / 2, y - self.side / 2))
            sq.set_angle(float(np.degrees(th)))
            sq.set_edgecolor("red" if c in carried else "navy")
            sq.set_linewidth(2.0 if c in carried else 0.8)
        for k, disc in enumerate(self.lights):
            disc.center = tuple(tr.light_xy[t, k])
            self.light_trails[k].set_data(tr.light_xy[t0: t + 1, k, 0], tr.light_xy[t0: t + 1, k, 1])
        if self.title:
            k = int(tr.task[t]) if tr.task.size else -1
            name = self.task_names[k] if 0 <= k < len(self.task_names) else f"task {k}"
            self.ax.set_title(f"{self.label}t = {t} ({t * tr.dt_s:.1f} s), {name}", fontsize=8)
        return [*self.bodies, *self.trails, self.headings, *self.leds, *self.cubes, *self.lights,
                *self.light_trails]


def draw_frame(ax, trace: Trace, t: int, trail: int = 200, *, task_names: Sequence[str] | None = None,
               view: str = "auto", label: str = "") -> FrameArtists:
    """Draw tick ``t`` of ``trace`` on ``ax`` (see :class:`FrameArtists` for what is drawn).

    Args:
        ax: a matplotlib 2D axes.
        trace: the episode.
        t: tick index.
        trail: ticks of trail behind each robot (0: none).
        task_names: names of the task indices for the title.
        view: ``"auto"`` (zoom on the episode) or ``"arena"``.
        label: prefix of the title (e.g. ``"(a) "``).
    """
    art = FrameArtists(ax, trace, trail=trail, task_names=task_names, view=view, label=label)
    art.update(t)
    return art


def snapshot_figure(trace: Trace, times: Sequence[int], *, trail: int = 200,
                    task_names: Sequence[str] | None = None, ncols: int = 4, view: str = "auto"
                    ) -> tuple[Figure, Table]:
    """Grid of recreated frames at ``times`` (Fig. 5.2 / 5.9) and the poses drawn.

    Returns:
        the figure and a table ``tick, kind (robot/cube/light), index, x, y, theta`` of every object in
        every frame (theta NaN for lights).
    """
    times = [int(t) for t in times]
    ncols = max(1, min(ncols, len(times)))
    nrows = max(1, -(-len(times) // ncols))
    fig = new_figure(2.6 * ncols, 2.75 * nrows)
    axes = fig.subplots(nrows, ncols, squeeze=False).ravel()
    rows: dict[str, list] = {c: [] for c in ("tick", "kind", "index", "x", "y", "theta")}

    def add(t, kind, arr):
        for i, p in enumerate(arr):
            for c, v in zip(rows, (t, kind, i, p[0], p[1], p[2] if len(p) > 2 else np.nan), strict=True):
                rows[c].append(v)

    for j, ax in enumerate(axes):
        if j >= len(times):
            ax.set_axis_off()
            continue
        t = min(times[j], trace.n_ticks - 1)
        draw_frame(ax, trace, t, trail, task_names=task_names, view=view, label=f"({chr(97 + j % 26)}) ")
        add(t, "robot", trace.robot_pose[t])
        add(t, "cube", trace.cube_pose[t])
        add(t, "light", trace.light_xy[t])
    table = {c: np.array(v) for c, v in rows.items()}
    return fig, table


def snapshot_grid(trace: Trace, times: Sequence[int], path: str | Path, *, trail: int = 200,
                  task_names: Sequence[str] | None = None, ncols: int = 4, view: str = "auto") -> list[Path]:
    """Write the snapshot grid of ``trace`` at ``times`` to ``path`` (``.png``) and beside it as ``.svg``."""
    fig, _ = snapshot_figure(trace, times, trail=trail, task_names=task_names, ncols=ncols, view=view)
    return save_figure(fig, Path(path).with_suffix(""))


def _frame_source(trace: Trace, stride: int, trail: int, task_names, view: str, size_in: float):
    fig = new_figure(size_in, size_in)
    ax = fig.add_subplot()
    art = FrameArtists(ax, trace, trail=trail, task_names=task_names, view=view)
    ticks = list(range(0, trace.n_ticks, max(1, int(stride))))

    def frames():
        for t in ticks:
            art.update(t)
            fig.canvas.draw()
            yield t, np.asarray(fig.canvas.buffer_rgba())[..., :3].copy()

    return ticks, frames()


def animate(trace: Trace, path: str | Path, fps: int = 10, stride: int = 10, *, trail: int = 200,
            task_names: Sequence[str] | None = None, view: str = "auto", size_in: float = 5.0,
            mp4: bool | None = None) -> list[Path]:
    """Animation of one episode: a GIF (Pillow) at ``path``, plus an MP4 beside it when ffmpeg is present.

    Frames are ticks ``0, stride, 2 stride, ... < T`` (``ceil(T / stride)`` frames).

    Args:
        trace: the episode.
        path: the ``.gif`` path.
        fps: frames per second.
        stride: ticks between frames.
        trail: trail length in ticks.
        task_names: names of the task indices for the title.
        view: ``"auto"`` or ``"arena"``.
        size_in: frame size, inches (at 110 dpi).
        mp4: write the MP4 (default: when ``shutil.which("ffmpeg")``).

    Returns:
        the paths written (GIF first).
    """
    path = Path(path).with_suffix(".gif")
    ffmpeg = shutil.which("ffmpeg")
    want_mp4 = bool(ffmpeg) if mp4 is None else (mp4 and bool(ffmpeg))
    _, frames = _frame_source(trace, stride, trail, task_names, view, size_in)
    images, proc, mp4_path = [], None, path.with_suffix(".mp4")
    for _, rgb in frames:
        if want_mp4 and proc is None:
            h, w = rgb.shape[:2]
            proc = subprocess.Popen(
                [ffmpeg, "-y", "-loglevel", "error", "-f", "rawvideo", "-pix_fmt", "rgb24", "-s", f"{w}x{h}",
                 "-r", str(fps), "-i", "-", "-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2", "-pix_fmt", "yuv420p",
                 "-c:v", "libx264", str(mp4_path)], stdin=subprocess.PIPE)
        if proc is not None:
            proc.stdin.write(rgb.tobytes())
        images.append(Image.fromarray(rgb).quantize(colors=64, method=Image.Quantize.FASTOCTREE))
    if not images:
        raise ValueError("animate: the trace has no ticks")
    images[0].save(path, save_all=True, append_images=images[1:], duration=max(1, round(1000 / fps)), loop=0,
                   optimize=False, disposal=1)
    out = [path]
    if proc is not None:
        proc.stdin.close()
        if proc.wait() == 0:
            out.append(mp4_path)
    return out


def render_frames(trace: Trace, out_dir: str | Path, stride: int = 10, *, trail: int = 200,
                  task_names: Sequence[str] | None = None, view: str = "auto", size_in: float = 5.0
                  ) -> list[Path]:
    """Write PNG frames ``frame_<tick:06d>.png`` of ticks ``0, stride, ... < T`` into ``out_dir``."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    _, frames = _frame_source(trace, stride, trail, task_names, view, size_in)
    paths = []
    for t, rgb in frames:
        p = out / f"frame_{t:06d}.png"
        Image.fromarray(rgb).save(p)
        paths.append(p)
    return paths


__all__ = [
    "FrameArtists", "animate", "arena_size", "draw_frame", "frame_extent", "plot_bands", "plot_collected",
    "plot_fitness_boxplot", "plot_fitness_history", "plot_messages", "plot_pca", "render_frames",
    "new_figure", "save_figure", "snapshot_figure", "snapshot_grid",
]
