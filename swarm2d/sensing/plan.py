"""The sensor pass of one layout: the kinds' rows gathered into the fused pass's tables, and its runs.

:class:`PlanBuilder` is what a :class:`~swarm2d.sensing.base.SensorKind`'s ``add_rows`` writes into (the
world's static data, one call per sector client or scalar reading, noise offsets in layout order);
:class:`SensePlan` loops over the layout through the registry, builds the tables once and runs the pass:
one world (:meth:`SensePlan.run`, :meth:`SensePlan.run_arrays`) or, from :mod:`swarm2d.batch` and
:mod:`swarm2d.compiled`, ``B`` worlds in one :func:`~swarm2d.sensing.fused.sense_worlds` call.
"""

from __future__ import annotations

import numpy as np

from swarm2d.sensing import ir
from swarm2d.sensing.base import SectorParams
from swarm2d.sensing.fused import sense_worlds
from swarm2d.sensing.registry import kind_of
from swarm2d.sensing.tables import (
    SENSE_CAST,
    SENSE_COLLECT,
    SENSE_LOOKUP,
    TASK_VALUE,
    RayArgs,
    SenseOutputs,
    SensorTables,
    WorldArrays,
)
from swarm2d.sensing.view import WorldView


class PlanBuilder:
    """Collects the rows of the fused pass's tables (:mod:`swarm2d.sensing.tables`) for one world shape.

    Attributes (the world's static data, for the kinds' ``add_rows``):
        n: robots ``N``; m: cubes ``M``; n_walls: walls ``W``.
        light_colors, light_heights, light_ranges: ``(L,)``; cube_colors: ``(M,)``; ground_colors:
        ``(G,)`` colour codes into ``palette``.
        noise_size: standard normals reserved so far (the tick's noise row, layout order).
    """

    def __init__(self, n, m, n_walls, light_colors, light_heights, light_ranges, cube_colors, ground_colors,
                 palette):
        self.n, self.m, self.n_walls = n, m, n_walls
        self.light_colors = np.asarray(light_colors)
        self.light_heights = np.asarray(light_heights)
        self.light_ranges = np.asarray(light_ranges)
        self.cube_colors = np.asarray(cube_colors)
        self.ground_colors = np.asarray(ground_colors)
        self._code = {name: c for c, name in enumerate(palette)}
        self.noise_size = 0
        self.sector_rows, self.sector_consts, self.target_rows, self.target_geometry = [], [], [], []
        self.scalar_rows, self.scalar_sigma, self.ground_match = [], [], []
        self._value_base = 0

    def color_code(self, name: str | None) -> int:
        """Code of colour ``name`` (-1 if no object of the world has it)."""
        return self._code.get(name, -1)

    def reserve_noise(self, count: int) -> int:
        """Offset of ``count`` more standard normals in the tick's noise row."""
        off, self.noise_size = self.noise_size, self.noise_size + count
        return off

    def sector(self, sp: SectorParams, targets, reduce: int, column: int, noisy: bool = True,
               scale: float = 1.0) -> None:
        """One sector client: ``targets`` ``[(kind, index, static valid, height^2, range), ...]`` read
        with ``reduce`` (``REDUCE_*``) into the columns ``column .. column + S``; ``N S`` standard normals
        times ``sp.noise_sigma * scale`` when ``noisy`` and the sigma is positive."""
        n = self.n
        first = len(self.target_rows)
        for kind, index, valid, height2, reach in targets:
            self.target_rows.append((kind, index, 1 if valid else 0))
            self.target_geometry.append((height2, reach))
        k = len(self.target_rows) - first
        off = self.reserve_noise(n * sp.n_sectors) if noisy and sp.noise_sigma > 0 else -1
        self.sector_rows.append((sp.n_sectors, first, k, self._value_base, reduce, 1 if sp.occlusion else 0,
                                 column, off, 1 if sp.clip else 0))
        self.sector_consts.append((*sp.vector(), sp.noise_sigma, scale))
        self._value_base += n * sp.n_sectors * k

    def scalar(self, reading: int, column: int, width: int = 1, sigma: float = 0.0, clip: bool = False,
               ground_match=None) -> None:
        """One scalar reading (``READ_*``) into ``column .. column + width``, with ``N width`` standard
        normals times ``sigma`` when it is positive; ``ground_match`` ``(G,)`` the areas a ground reading
        senses."""
        off = self.reserve_noise(self.n * width) if sigma > 0 else -1
        self.scalar_rows.append((reading, column, width, off, 1 if clip else 0))
        self.scalar_sigma.append(sigma)
        g = len(self.ground_colors)
        self.ground_match.append(np.zeros(g, dtype=np.bool_) if ground_match is None
                                 else np.asarray(ground_match, dtype=np.bool_).reshape(g))


class SensePlan:
    """The whole sensor pass of one world (layout + IR medium) compiled into the tables of the fused kernel
    :func:`swarm2d.sensing.fused.sense_worlds`.

    One :meth:`run` is: the tick's standard normals in one draw (layout order), then one kernel for the
    candidates of every sector client (light, distance and colour sensors in layout order, then the IR
    medium), their rays, every observation column, the perturbations and the medium's strongest senders.
    The rays are cast inside the kernel against the backend's footprints (only the rays a reading needs),
    or, for a backend without footprints, all in **one** ``cast_rays`` call between two kernel calls.
    ``tests/naive.py`` computes the same numbers one sensor object at a time (``tests/sensing/``).

    Args:
        entries: ``[(layout key, params, slice), ...]`` the layout's stimuli, their parsed sensor
            parameters and their ``obs`` columns.
        medium: the :class:`swarm2d.sensing.ir.IRMedium` or None.
        n: robots ``N``; m: cubes ``M``.
        light_colors, light_heights, light_ranges: ``(L,)`` static light data; cube_colors ``(M,)``;
        ground_colors ``(G,)``; n_walls: ``W``; palette: colour names by code.
        perturbations: ``[(robots, cols, value), ...]`` (``stimuli_inhibition``), in order: where two
            replace one cell, the later value is kept.
        radius: robot body radius; num_tasks: the scheduler's tasks (0 without one).

    Attributes:
        tables: the :class:`~swarm2d.sensing.tables.SensorTables`.
        noise: ``(Z,)`` the tick's standard normals (:meth:`run` draws into it).
        start, end, ignore: ``(R, 2)``, ``(R, 2)``, ``(R,)`` ray buffers (R: every occluded candidate).
        rays: rays cast by the last :meth:`run`.
    """

    def __init__(self, entries, medium, n, m, light_colors, light_heights, light_ranges, cube_colors,
                 ground_colors, n_walls, palette, perturbations=(), radius=0.16, num_tasks=0):
        b = PlanBuilder(n, m, n_walls, light_colors, light_heights, light_ranges, cube_colors, ground_colors,
                        palette)
        for key, params, sl in entries:
            kind_of(key).add_rows(params, sl.start, b)
        self.n = n
        self.medium = medium
        if medium is not None:
            ir.add_medium_rows(medium, b)
            self._sender = medium.sender
        else:
            self._sender = np.zeros((n, 0), dtype=np.int64)
        rows, replaced = b.sector_rows, {}
        for robots, pcols, value in perturbations:  # in order: a later perturbation of a cell wins
            for r in np.asarray(robots).tolist():
                for c in np.asarray(pcols).tolist():
                    replaced[(r, c)] = value
        cells = list(replaced)
        to_task = [v == TASK_VALUE for v in replaced.values()]
        vals = [0.0 if v == TASK_VALUE else float(v) for v in replaced.values()]
        self.tables = SensorTables(
            radius=float(radius), num_tasks=int(num_tasks),
            sector_rows=np.array(rows, dtype=np.int64).reshape(-1, 9),
            sector_consts=np.array(b.sector_consts, dtype=np.float64).reshape(-1, 8),
            target_rows=np.array(b.target_rows, dtype=np.int64).reshape(-1, 3),
            target_geometry=np.array(b.target_geometry, dtype=np.float64).reshape(-1, 2),
            scalar_rows=np.array(b.scalar_rows, dtype=np.int64).reshape(-1, 5),
            scalar_sigma=np.array(b.scalar_sigma, dtype=np.float64),
            ground_match=np.array(b.ground_match, dtype=np.bool_).reshape(len(b.scalar_rows),
                                                                          len(b.ground_colors)),
            perturbed_cells=np.array(cells, dtype=np.int64).reshape(-1, 2),
            perturbed_values=np.array(vals, dtype=np.float64),
            perturbed_to_task=np.array(to_task, dtype=np.bool_))
        self._tables = tuple(self.tables)  # what the kernel gets (tables module: plain tuples)
        n_rays = int(sum(n * row[0] * row[2] for row in rows if row[5]))
        self.start = np.zeros((n_rays, 2))
        self.end = np.zeros((n_rays, 2))
        self.ignore = np.zeros(n_rays, dtype=np.int64)
        self.noise = np.zeros(b.noise_size)
        self._zeros = np.zeros(b.noise_size)
        self._no_kind = np.zeros(0, dtype=np.int8)
        self._no_index = np.zeros(0, dtype=np.int64)
        self._collect = tuple(self.ray_args(None))
        self._task = np.zeros(1, dtype=np.int64)
        self._rays = np.zeros(1, dtype=np.int64)
        self.rays = 0
        """Rays cast by the last :meth:`run`."""

    def ray_args(self, footprints, hit_kind=None, hit_index=None) -> RayArgs:
        """The :class:`~swarm2d.sensing.tables.RayArgs` of this plan's ray buffers with a backend's
        ``footprints`` ``(robot_radius, cube_half_side, segments)`` (None: none, for ``SENSE_COLLECT`` /
        ``SENSE_LOOKUP``) and the first hits ``SENSE_LOOKUP`` reads."""
        ray_r, half, segments = footprints if footprints is not None else (0.0, 0.0, np.zeros((0, 5)))
        return RayArgs(float(ray_r), float(half), segments, self.start, self.end, self.ignore,
                       self._no_kind if hit_kind is None else hit_kind,
                       self._no_index if hit_index is None else hit_index)

    def run(self, view: WorldView, backend, rng: np.random.Generator | None, obs: np.ndarray) -> None:
        """Fill ``obs`` ``(N, I)`` for ``view`` (and the medium's ``sender``); ``rng`` None: no noise.

        ``backend``: the world's backend; its rays are cast in the kernel on its
        :meth:`~backends.base.Backend.ray_footprints`, or with one call of its ``cast_rays`` when it has
        none (:meth:`run_arrays`).
        """
        if rng is not None and self.noise.size:
            rng.standard_normal(out=self.noise)
            noise = self.noise
        else:
            noise = self._zeros
        self.run_arrays(view.poses, view.cubes, view.cube_free, view.lights, view.walls, view.task,
                        view.carried, view.ground, view.ir_heard, noise, backend, obs, self._sender)

    def run_arrays(self, poses, cubes, cube_free, lights, walls, task, carried, ground, held, noise, backend,
                   obs, sender) -> None:
        """:meth:`run` on plain arrays: one world's state, its tick's standard normals ``noise`` ``(Z,)``
        (zeros: no noise); writes ``obs`` ``(N, I)`` and ``sender`` ``(N, S)``.

        With the backend's footprints, one :func:`~swarm2d.sensing.fused.sense_worlds` call casts the rays
        the readings need; without, ``SENSE_COLLECT`` writes every candidate's ray, the backend's
        ``cast_rays`` casts them in one call (none when no ray is needed), and ``SENSE_LOOKUP`` reads.
        """
        fp = backend.ray_footprints()
        self._task[0] = task
        world = tuple(WorldArrays(poses[None], cubes[None], cube_free[None], lights[None], walls,
                                  carried[None], ground[None], held[None], self._task))
        out = tuple(SenseOutputs(obs[None], sender[None], self._rays))
        if fp is not None:
            sense_worlds(SENSE_CAST, world, self._tables, tuple(self.ray_args(fp)), noise[None], out)
            self.rays = int(self._rays[0])
            return
        sense_worlds(SENSE_COLLECT, world, self._tables, self._collect, noise[None], out)
        r = self.rays = int(self._rays[0])
        rays = self._collect
        if r:
            hits = backend.cast_rays(self.start[:r], self.end[:r], self.ignore[:r])
            rays = tuple(self.ray_args(None, np.asarray(hits.kind, dtype=np.int8),
                                       np.asarray(hits.index, dtype=np.int64)))
        sense_worlds(SENSE_LOOKUP, world, self._tables, rays, noise[None], out)


__all__ = ["SensePlan", "PlanBuilder"]
