"""The thesis's chapter 5 claims as checks: what the thesis reports, our number, the target, met or not.

:func:`thesis_checks` reads the headline rows of :mod:`swarm2d.analysis.summary` (the post-evaluation)
and the run's fitness history, and returns one :class:`Check` per claim of section 5.1 (experiment 1) or
5.2 (experiment 2) that has a number. :func:`fitness_rises` finds the rises of a best-ever fitness curve
(the thesis: a first abrupt rise, then "the second fitness score rise, approximately at generation 300",
Fig. 5.8a, a plot of each generation's best), taken on the per-generation best smoothed by a running
median (:func:`smoothed_best`). ``analyze`` writes them to ``thesis.csv`` and the "Against the thesis"
table of ``index.md`` (docs/analysis.md).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from swarm2d.analysis.summary import LESION_LABEL, REACH_DISTANCE, REACH_WITHIN, Lesion, SummaryRow
from swarm2d.study import best_so_far

#: a rise of the best-ever curve gains at least this share of the curve's whole range ...
RISE_MIN_GAIN = 0.15
#: ... within this share of the generations (at least :data:`RISE_MIN_WINDOW` generations).
RISE_WINDOW = 0.025
RISE_MIN_WINDOW = 10
#: the uninformed robots follow the task's light when their share of steady-state ticks near it beats
#: their share near the other task's light by at least this much (a group following any light: ~0).
FOLLOW_MARGIN = 0.1
#: the lesion's loss counts when the two-sided U test of intact against lesioned is below this.
LESION_P = 0.05
#: the fewest generations :func:`smoothed_best` takes the median over.
SMOOTH_MIN = 5


@dataclass(frozen=True)
class Check:
    """One claim of the thesis against our number.

    Attributes:
        claim: what is checked, in words.
        thesis: what the thesis reports (figure and value).
        target: the criterion our number must meet (e.g. ``>= 0.66``).
        ours: our number (``nan`` when the data lack it).
        met: whether it meets the target (``None``: nothing to compare, e.g. no history).
        source: the summary row or file the number comes from.
    """

    claim: str
    thesis: str
    target: str
    ours: float
    met: bool | None
    source: str


def fitness_rises(best_ever: Sequence[float], window: int | None = None, min_gain: float | None = None
                  ) -> list[tuple[int, int, float]]:
    """The rises of a best-ever fitness curve: ``[(first generation, last generation, gain), ...]``.

    A generation ``g`` is *rising* when the curve gains at least ``min_gain`` over the next ``window``
    generations (``b[g + window] - b[g]``, the last generations looking to the end); each run of rising
    generations, extended by ``window``, is one rise, overlapping ones merged, trimmed to the generations
    where the curve actually increases. ``window`` defaults to :data:`RISE_WINDOW` of the generations (at
    least :data:`RISE_MIN_WINDOW`), ``min_gain`` to :data:`RISE_MIN_GAIN` of ``max - min`` of the curve.
    NaN and ``-inf`` entries (generations where every genome failed) count as the previous value.
    """
    b = best_so_far(np.where(np.isfinite(np.asarray(best_ever, dtype=np.float64)), best_ever, np.nan))
    if b.size < 2 or not np.isfinite(b[-1]):
        return []
    b = np.where(np.isfinite(b), b, b[np.isfinite(b)][0])
    G = b.size
    W = window if window is not None else max(RISE_MIN_WINDOW, int(round(RISE_WINDOW * G)))
    gain = min_gain if min_gain is not None else RISE_MIN_GAIN * float(b[-1] - b[0])
    if gain <= 0.0:
        return []
    ahead = b[np.minimum(np.arange(G) + W, G - 1)] - b
    rising = np.flatnonzero(ahead >= gain)
    spans: list[list[int]] = []
    for g in rising:
        end = min(int(g) + W, G - 1)
        if spans and g <= spans[-1][1]:
            spans[-1][1] = max(spans[-1][1], end)
        else:
            spans.append([int(g), end])
    out = []
    up = np.flatnonzero(np.diff(b) > 0)  # b[g + 1] > b[g]
    for s, e in spans:
        inside = up[(up >= s) & (up < e)]
        first, last = int(inside[0]), int(inside[-1]) + 1
        out.append((first, last, float(b[last] - b[first])))
    return out


def smoothed_best(best: Sequence[float], k: int | None = None) -> np.ndarray:
    """The per-generation best fitness, each generation the median of it and the ``k - 1`` before it
    (default ``k`` = 1 % of the generations, at least :data:`SMOOTH_MIN`): a generation whose trial seeds
    were easy (one lucky genome) does not make a rise of its own, as it would in the best-ever curve.
    NaN and ``-inf`` generations are left out of the medians (NaN where a window has none)."""
    b = np.asarray(best, dtype=np.float64)
    b = np.where(np.isfinite(b), b, np.nan)
    k = k if k is not None else max(SMOOTH_MIN, int(round(0.01 * b.size)))
    out = np.full(b.size, np.nan)
    for g in range(b.size):
        w = b[max(0, g - k + 1): g + 1]
        if np.isfinite(w).any():
            out[g] = np.nanmedian(w)
    return out


def _row(rows: Sequence[SummaryRow], figure: str, starts: str, ends: str = "") -> SummaryRow | None:
    for r in rows:
        if r.figure == figure and r.quantity.startswith(starts) and r.quantity.endswith(ends):
            return r
    return None


def _check(claim: str, thesis: str, target: str, row: SummaryRow | None, ok, source: str = "",
           value: float | None = None) -> Check:
    ours = value if value is not None else (row.median if row is not None else math.nan)
    met = None if not np.isfinite(ours) else bool(ok(ours))
    src = source or (f"{row.figure}: {row.quantity} (median)" if row is not None else "-")
    return Check(claim, thesis, target, float(ours), met, src)


def _rise_check(history_best: Sequence[float] | None) -> Check:
    rises = fitness_rises(smoothed_best(history_best)) if history_best is not None else []
    second = rises[1][0] if len(rises) > 1 else math.nan
    src = ("history: " + ", ".join(f"{a}-{b} (+{g:.3f})" for a, b, g in rises)) if rises else "history: -"
    return Check("a second rise of the best fitness curve (communication emerging)",
                 "Fig. 5.8a: second rise at about generation 300", "a second rise", float(second),
                 None if history_best is None else len(rises) > 1, src)


def thesis_checks(experiment: str, rows: Sequence[SummaryRow],
                  history_best: Sequence[float] | None = None, lesion: Lesion | None = None) -> list[Check]:
    """The claims of the thesis's section 5.1 (``experiment="task_switching"``) or 5.2
    (``"communication"``) against the post-evaluation ``rows`` (:class:`~swarm2d.analysis.report.Summary`
    rows) and the run's per-generation best fitness ``history_best`` (the curve of Fig. 5.8a; its rises
    are those of :func:`fitness_rises` on :func:`smoothed_best`).

    Experiment 1: task B1's median fitness ``>= 0.66`` (2 of 3 cubes, Fig. 5.1b); the red light followed
    at a steady-state distance ``<= 0.66`` units (the thesis's ~0.2 m, Fig. 5.3); the light reached within
    :data:`~swarm2d.analysis.summary.REACH_WITHIN` ticks of a switch to A1 (Fig. 5.3's "almost
    instantaneously"). Experiment 2: the informed robots' mean message differs between the tasks by
    ``>= 0.5`` (Fig. 5.13: ~0 for A2, ~1 for B2); the uninformed robots reach the new task's light within
    500 ticks of the switch in at least half of the trials (Fig. 5.10-5.11); they follow the task's light
    more than the other one (steady-state shares near each); the second rise of Fig. 5.8a; and, where
    ``lesion`` is given (:func:`~swarm2d.analysis.summary.lesion_summary`), the causal half of the claim,
    which the thesis shows but never tests: with the IR receivers clamped the swarm's combined median is
    lower (U test ``p <`` :data:`LESION_P`), and the uninformed robots' margin for the task's light falls
    by at least :data:`FOLLOW_MARGIN` (the messages carry the task, not only where the others are).
    """
    if experiment == "task_switching":
        return [
            _check("cubes collected in task B1: median fitness", "Fig. 5.1b: B1 median about 0.66 (2 of 3 "
                   "cubes)", ">= 0.66", _row(rows, "fitness_boxplot", "fitness B1"), lambda v: v >= 0.66),
            _check("red light followed in A1: steady-state distance, median over trials",
                   "Fig. 5.3: about 0.2 m (0.66 units)", "<= 0.66",
                   _row(rows, "light_distance_red", "mean distance to red light during A1"),
                   lambda v: v <= 0.66),
            _check(f"ticks from the switch to A1 until the median robot is within {REACH_DISTANCE} of the "
                   "light", "Fig. 5.3: the robots change behaviour 'almost instantaneously'",
                   f"<= {REACH_WITHIN}", _row(rows, "light_distance_red", "ticks from a switch"),
                   lambda v: v <= REACH_WITHIN),
            _check("combined fitness (geometric mean of A1 and B1), median", "Fig. 5.1b (no number in the "
                   "text)", "-", _row(rows, "fitness_boxplot", "geometric_mean"), lambda v: True),
        ]
    if experiment == "communication":
        a2 = _row(rows, "messages", "mean message during A2", ", informed")
        b2 = _row(rows, "messages", "mean message during B2", ", informed")
        diff = abs(b2.median - a2.median) if a2 is not None and b2 is not None else math.nan
        src = (f"messages: informed mean message, medians A2 {a2.median:.3f}, B2 {b2.median:.3f}"
               if a2 is not None and b2 is not None else "-")
        near = "share of steady-state ticks"
        own = _row(rows, "light_distance_task", near, "task in force, uninformed")
        other = _row(rows, "light_distance_task", near, "other task's light, uninformed")
        margin = own.median - other.median if own is not None and other is not None else math.nan
        src2 = (f"light_distance_task: uninformed share near the task's light {own.median:.3f}, near the "
                f"other light {other.median:.3f} (medians)" if own is not None and other is not None else "-")
        return [
            _check("informed robots' message depends on the task: |median B2 - median A2|",
                   "Fig. 5.13: about 0 during A2, about 1 during B2", ">= 0.5", None, lambda v: v >= 0.5,
                   src, diff),
            _check(f"uninformed robots reach the new task's light (median robot within {REACH_DISTANCE}) "
                   f"within {REACH_WITHIN} ticks of the switch: share of trials (median)",
                   "Fig. 5.10-5.11: transit about 500 ticks", ">= 0.5",
                   _row(rows, "light_distance_task", f"share of switches reached within {REACH_WITHIN}",
                        ", uninformed"), lambda v: v >= 0.5),
            _check("uninformed robots follow the task's light, not any light: share near the task's light "
                   "minus share near the other", "Fig. 5.10-5.11: both groups at the task's light",
                   f">= {FOLLOW_MARGIN}", None, lambda v: v >= FOLLOW_MARGIN, src2, margin),
            _check("combined fitness (geometric mean of A2 and B2), median", "Fig. 5.8b (no number in the "
                   "text)", "-", _row(rows, "fitness_boxplot", "geometric_mean"), lambda v: True),
            _rise_check(history_best),
            *([] if lesion is None else _lesion_checks(lesion, rows, margin)),
        ]
    return []


def _lesion_checks(lesion: Lesion, rows: Sequence[SummaryRow], margin: float) -> list[Check]:
    """The two lesion rows: the swarm loses fitness without its messages, and the uninformed robots lose
    their preference for the task's light (the messages carry the task, not only, e.g., where the others
    are)."""
    lower = lesion.lesioned < lesion.intact and lesion.p < LESION_P
    uses = Check(f"the swarm uses its messages: combined median with the {LESION_LABEL}, share of the "
                 "intact one", "section 5.2 (the thesis shows the messages, Fig. 5.13, but never silences "
                 "them)", f"< 1, U test p < {LESION_P}", float(lesion.kept),
                 None if not np.isfinite(lesion.p) else bool(lower),
                 f"lesion: combined median intact {lesion.intact:.3f}, clamped {lesion.lesioned:.3f}, "
                 f"p = {lesion.p:.3g}")
    near = "share of steady-state ticks"
    own = _row(rows, "lesion", near, f"task in force, uninformed, {LESION_LABEL}")
    other = _row(rows, "lesion", near, f"other task's light, uninformed, {LESION_LABEL}")
    cut = own.median - other.median if own is not None and other is not None else math.nan
    carries = _check("the messages carry the task: the uninformed robots' margin for the task's light "
                     "(near it minus near the other) intact minus clamped",
                     "section 5.2: the uninformed robots learn the task over IR", f">= {FOLLOW_MARGIN}", None,
                     lambda v: v >= FOLLOW_MARGIN, f"uninformed margin intact {margin:.3f}, clamped "
                     f"{cut:.3f} (medians)", margin - cut)
    return [uses, carries]


def checks_table(checks: Sequence[Check]) -> dict[str, np.ndarray]:
    """The checks as a table (``claim, thesis, target, ours, met, source``; ``met`` empty where ``None``),
    for :func:`swarm2d.analysis.tables.write_csv`."""
    cols = ("claim", "thesis", "target", "ours", "met", "source")
    return {name: np.array(["" if getattr(c, name) is None else getattr(c, name) for c in checks])
            for name in cols}


def checks_markdown(checks: Sequence[Check]) -> str:
    """The checks as a Markdown table."""
    lines = ["| claim | thesis | target | ours | met | from |", "|---|---|---|---:|---|---|"]
    for c in checks:
        met = "-" if c.met is None or c.target == "-" else ("yes" if c.met else "**no**")
        lines.append(f"| {c.claim} | {c.thesis} | {c.target} | {c.ours:.4g} | {met} | {c.source} |")
    return "\n".join(lines)


__all__ = ["Check", "checks_markdown", "checks_table", "fitness_rises", "smoothed_best", "thesis_checks"]
