"""The principal components of the networks' firing rates (the thesis's Fig. 5.7 / 5.14) and their tables."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from swarm2d.analysis.tables import ExperimentSpec, Table, concat_tables
from swarm2d.trace import Trace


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
    return concat_tables(parts, ("trial", "robot", "group", "tick", "task", "task_name", "pc1", "pc2", "pc3"))


def pca_variance_table(p: PCA) -> Table:
    """``component`` (1-based), ``explained_variance``, ``explained_ratio``, ``cumulative_ratio``."""
    return {"component": np.arange(1, len(p.explained_variance) + 1),
            "explained_variance": p.explained_variance, "explained_ratio": p.explained_ratio,
            "cumulative_ratio": np.cumsum(p.explained_ratio)}
