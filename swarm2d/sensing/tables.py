"""The fused sensor pass's tables, argument tuples and the scalar geometry both its kernel and twin use.

One sensor pass (:func:`swarm2d.sensing.fused.sense_worlds`) reads ``B`` worlds through three tables
that :class:`swarm2d.sensing.plan.SensePlan` builds once per layout from the sensor kinds' rows:

* **sector clients** (one row per light, distance or colour sensor of the layout, then the IR medium):
  ``sector_rows`` ``(C, 9)`` int64 with the columns ``SECTOR_*`` below and ``sector_consts`` ``(C, 8)``
  float64: the :meth:`~swarm2d.sensing.base.SectorParams.vector` ``[n_sectors, lambda_rho, lambda_phi,
  phi_exponent, half_aperture, self_occlusion]`` then the noise ``sigma`` and its ``scale``;
* **targets** of the clients: ``target_rows`` ``(K, 3)`` int64 ``[kind, index, static valid]`` (kind: a
  :class:`backends.base.BodyKind` code, :data:`TARGET_LIGHT` for a light) and ``target_geometry``
  ``(K, 2)`` float64 ``[height^2, range]``; client ``c`` owns the rows ``first .. first + count``;
* **scalar readings** (ground, object grasped, task, the IR hold buffer): ``scalar_rows`` ``(Q, 5)`` int64
  ``[reading, obs column, width, noise offset, clip]``, ``scalar_sigma`` ``(Q,)`` and ``ground_match``
  ``(Q, G)`` bool (the ground areas a ground reading senses).

The kernel takes the four argument groups :class:`WorldArrays`, :class:`SensorTables`, :class:`RayArgs`,
:class:`SenseOutputs` as **plain tuples of their fields** (``tuple(world)``, built once where the arrays
are): numba's dispatcher types a plain tuple in C but a NamedTuple through Python, element by element
(~4.7 us more per call for these ~30 fields, +75 % on a one-world call of experiment 1). The twin takes
either.

A noise offset is the first of the client's ``N * width`` standard normals in the tick's noise row
(layout order), -1 for none. Sector model (thesis Eq. 3.1, 3.3-3.5): sector ``j`` of robot ``i`` points at
``theta_i + j 2 pi / S``; for a target at ``x_k`` ``rho = sqrt(|x_k - x_i|^2 + h_k^2)``, ``phi = min(|theta_ij
- angle(x_k - x_i)|, 2 pi - |...|)`` (Eq. 3.4) and ``value = exp(-lambda_rho rho - lambda_phi phi^p)``
(Eq. 3.3 / 3.5; ``p`` 2 thesis, 1 original). A target is a *candidate* of sector ``j`` when it is valid,
within range, within the half-aperture and (with self-occlusion on) in front of the sector's IR device
``d_ij = x_i + radius u_ij``, i.e. ``(x_k - d_ij) . u_ij > 0``.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numba as nb
import numpy as np

from backends.rays import KIND_NONE

TWO_PI = 2.0 * math.pi

#: A light is no body: the kind of a light target; its ray must hit nothing (``BodyKind.NONE``).
TARGET_LIGHT = KIND_NONE

#: ``sector_rows`` columns: sectors ``S``, first target row, target count, the client's first flat index in
#: the twin's dense ``(N, S, K)`` blocks, ``REDUCE_*`` code, occluded (0/1), first obs column, noise
#: offset, clip (0/1).
(SECTOR_COUNT, SECTOR_FIRST_TARGET, SECTOR_TARGETS, SECTOR_VALUE_BASE, SECTOR_REDUCE, SECTOR_OCCLUDED,
 SECTOR_COLUMN, SECTOR_NOISE, SECTOR_CLIP) = range(9)
#: ``sector_consts`` columns after the 6-vector of sector constants: noise sigma, noise scale.
SECTOR_SIGMA, SECTOR_SCALE = 6, 7
#: How a sector's reading is made from its visible candidates: light (sum, Eq. 3.5), distance (max,
#: Eq. 3.3), colour (1 if any), IR medium (the strongest sender's index, section 3.4).
REDUCE_SUM, REDUCE_MAX, REDUCE_ANY, REDUCE_SENDER = 0, 1, 2, 3
#: ``target_rows`` / ``target_geometry`` columns.
TARGET_KIND, TARGET_INDEX, TARGET_VALID = 0, 1, 2
TARGET_HEIGHT2, TARGET_RANGE = 0, 1
#: ``scalar_rows`` columns and reading codes: ground (Eq. 3.6), object grasped, task, IR hold buffer.
SCALAR_READING, SCALAR_COLUMN, SCALAR_WIDTH, SCALAR_NOISE, SCALAR_CLIP = range(5)
READ_GROUND, READ_GRASPED, READ_TASK, READ_HELD = 0, 1, 2, 3
#: :func:`~swarm2d.sensing.fused.sense_worlds` modes: rays cast inside the kernel against the footprints
#: (``CAST``), or around a backend's own ``cast_rays``: first every candidate's ray written out
#: (``COLLECT``), then the readings from the hits of those rays (``LOOKUP``).
SENSE_CAST, SENSE_COLLECT, SENSE_LOOKUP = 0, 1, 2


class WorldArrays(NamedTuple):
    """The state of ``B`` worlds the pass reads: ``poses`` ``(B, N, 3)``, ``cubes`` ``(B, M, 3)``,
    ``cube_free`` ``(B, M)`` bool, ``lights`` ``(B, L, 2)``, ``walls`` ``(W, 4)`` segments, ``carried``
    ``(B, N)`` int64, ``ground`` ``(B, G, 3)`` ``[x, y, radius]``, ``held`` ``(B, N, S, M)`` the IR hold
    buffers, ``task`` ``(B,)`` int64."""

    poses: np.ndarray
    cubes: np.ndarray
    cube_free: np.ndarray
    lights: np.ndarray
    walls: np.ndarray
    carried: np.ndarray
    ground: np.ndarray
    held: np.ndarray
    task: np.ndarray


#: The ``replace_value`` (and ``--clamp`` value) of a perturbation whose cells read the task in force as the
#: task sensor does (:func:`task_reading`), not a number (:class:`swarm2d.config.world.Perturbation`).
TASK_VALUE = "task"


class SensorTables(NamedTuple):
    """What a layout senses (module docstring): robot ``radius`` (the IR devices sit on the perimeter),
    the scheduler's ``num_tasks``, the three tables, and the perturbations ``obs[b, cells[p, 0],
    cells[p, 1]] = values[p]`` (``stimuli_inhibition``) applied last; where ``to_task[p]``, the cell
    reads the task sensor's value ``task_reading(task[b], num_tasks)`` instead (``replace_value:
    "task"``)."""

    radius: float
    num_tasks: int
    sector_rows: np.ndarray
    sector_consts: np.ndarray
    target_rows: np.ndarray
    target_geometry: np.ndarray
    scalar_rows: np.ndarray
    scalar_sigma: np.ndarray
    ground_match: np.ndarray
    perturbed_cells: np.ndarray
    perturbed_values: np.ndarray
    perturbed_to_task: np.ndarray


class RayArgs(NamedTuple):
    """The rays: the footprints ``SENSE_CAST`` casts against (robots: circles of ``robot_radius``; free
    cubes: squares of half side ``cube_half_side``; walls: capsules ``wall_capsules`` ``(W, 5)``), the
    buffers ``SENSE_COLLECT`` writes (``start``, ``end`` ``(R, 2)``, ``ignore`` ``(R,)``) and the first hits
    ``SENSE_LOOKUP`` reads (``hit_kind`` ``(R,)`` int8, ``hit_index`` ``(R,)`` int64)."""

    robot_radius: float
    cube_half_side: float
    wall_capsules: np.ndarray
    start: np.ndarray
    end: np.ndarray
    ignore: np.ndarray
    hit_kind: np.ndarray
    hit_index: np.ndarray


class SenseOutputs(NamedTuple):
    """What the pass writes: ``obs`` ``(B, N, I)``, ``sender`` ``(B, N, S)`` the IR medium's strongest
    sender per receiver sector (-1 none), ``rays_cast`` ``(B,)`` rays cast (or written) per world."""

    obs: np.ndarray
    sender: np.ndarray
    rays_cast: np.ndarray


# ---------------------------------------------------------------------------------------------------------
# scalar geometry (scalars only: an inlined helper with array arguments costs atomic reference counts)
# ---------------------------------------------------------------------------------------------------------
@nb.njit(cache=True)
def task_reading(task, num_tasks):
    """The task sensor's value: ``task / (num_tasks - 1)``, 0 without a task or with a single one."""
    return max(task, 0) / max(num_tasks - 1, 1)


@nb.njit(cache=True, inline="always")
def misalignment(tj, ang):
    """Eq. 3.4: ``phi = min(|tj - ang| mod 2 pi, 2 pi - ...)``; the modulo without ``fmod`` for
    ``|tj - ang| < 4 pi`` (exact: Sterbenz)."""
    d = abs(tj - ang)
    if d >= TWO_PI:
        d = d - TWO_PI if d < 2.0 * TWO_PI else d % TWO_PI
    return min(d, TWO_PI - d)


@nb.njit(cache=True, inline="always")
def log_strength(rho, phi, lam_rho, lam_phi, p_exp):
    """The exponent of Eq. 3.3 / 3.5, ``-lambda_rho rho - lambda_phi phi ** p`` (``p`` 2 thesis, 1
    original): what the ranked readings (the distance sensor's maximum, the IR medium's strongest sender)
    compare, so that only the reading itself costs an ``exp``."""
    if p_exp == 2.0:
        mis = phi * phi
    elif p_exp == 1.0:
        mis = phi
    else:
        mis = phi ** p_exp
    return -lam_rho * rho - lam_phi * mis


@nb.njit(cache=True, inline="always")
def strength(rho, phi, lam_rho, lam_phi, p_exp):
    """Eq. 3.3 / 3.5: ``exp(-lambda_rho rho - lambda_phi phi ** p)``, ``exp`` of :func:`log_strength`."""
    return math.exp(log_strength(rho, phi, lam_rho, lam_phi, p_exp))


@nb.njit(cache=True, inline="always")
def closest_on_segment(px, py, ax, ay, bx, by):
    """Closest point to ``(px, py)`` on the segment ``(ax, ay) - (bx, by)``."""
    ex = bx - ax
    ey = by - ay
    ll = ex * ex + ey * ey
    u = 0.0
    if ll > 0.0:
        u = ((px - ax) * ex + (py - ay) * ey) / ll
        u = min(max(u, 0.0), 1.0)
    return ax + u * ex, ay + u * ey


@nb.njit(cache=True, inline="always")
def on_ground(w, px, py, areas, match, q):
    """Eq. 3.6: 1.0 if ``(px, py)`` lies inside (``<=`` radius) an area of world ``w`` (``areas``
    ``(B, G, 3)``) that row ``q`` of ``match`` ``(Q, G)`` senses, else 0.0."""
    for g in range(areas.shape[1]):
        if not match[q, g]:
            continue
        dx = px - areas[w, g, 0]
        dy = py - areas[w, g, 1]
        if dx * dx + dy * dy <= areas[w, g, 2] * areas[w, g, 2]:
            return 1.0
    return 0.0


__all__ = ["WorldArrays", "SensorTables", "RayArgs", "SenseOutputs", "task_reading", "misalignment",
           "strength", "closest_on_segment", "on_ground", "TARGET_LIGHT", "REDUCE_SUM", "REDUCE_MAX",
           "REDUCE_ANY", "REDUCE_SENDER", "READ_GROUND", "READ_GRASPED", "READ_TASK", "READ_HELD",
           "SENSE_CAST", "SENSE_COLLECT", "SENSE_LOOKUP"]
