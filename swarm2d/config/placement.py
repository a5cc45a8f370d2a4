"""Initializers and the initial layout of an episode (the ``initializers`` blocks of the ``world`` config).

Initializers (``positions``, ``orientations``): ``fixed`` (``fixed_values``: one value per instance),
``fixed_random`` (``possible_values``: each episode picks ``num_instances`` distinct values),
``random_uniform`` (``low``, ``high``: scalars or per-dimension lists; ``size``). Tangible objects (robots,
cubes) never overlap, across groups too, and stay inside the walls: fixed ones are checked, random ones
are drawn by rejection sampling (:func:`place`).
"""

from __future__ import annotations

import math
from collections import OrderedDict
from dataclasses import dataclass

import numpy as np

from swarm2d import checks
from swarm2d.errors import ConfigError
from swarm2d.seeding import generator_key

INITIALIZERS = ("fixed", "fixed_random", "random_uniform")


# ---------------------------------------------------------------------------------------------------------
# initializers
# ---------------------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Initializer:
    """A ``positions`` or ``orientations`` initializer.

    Attributes:
        name: ``fixed``, ``fixed_random`` or ``random_uniform``.
        values: ``(n, dims)`` values of ``fixed`` (one per instance) or ``fixed_random`` (the choices).
        low, high: ``(dims,)`` bounds of ``random_uniform``.
        dims: 2 for positions, 1 for orientations.
    """

    name: str
    values: tuple[tuple[float, ...], ...] = ()
    low: tuple[float, ...] = ()
    high: tuple[float, ...] = ()
    dims: int = 2

    def draw(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """Values ``(n, dims)`` (``random_uniform``: one draw per instance, no overlap check)."""
        if self.name == "fixed":
            return np.array(self.values, dtype=np.float64).reshape(n, self.dims)
        if self.name == "fixed_random":
            pick = rng.choice(len(self.values), size=n, replace=False)
            return np.array(self.values, dtype=np.float64)[pick].reshape(n, self.dims)
        return uniform_rows(rng, self.low, self.high, n)


def uniform_rows(rng: np.random.Generator, low: tuple[float, ...], high: tuple[float, ...],
                 n: int) -> np.ndarray:
    """``rng.uniform(low, high, size=(n, len(low)))``, the same numbers from the same stream, drawn with
    scalar bounds: numpy checks array bounds at ~16 us a call, scalar ones cost ~2 us (an episode's
    placement made ~7 such draws). Each element is numpy's ``low_k + (high_k - low_k) U``, in C order."""
    d = len(low)
    if min(low) == max(low) and min(high) == max(high):
        return rng.uniform(low[0], high[0], size=(n, d)) if d else np.empty((n, 0))
    out = np.empty((n, d))
    for i in range(n):
        for k in range(d):
            out[i, k] = rng.uniform(low[k], high[k])
    return out


def parse_initializer(d, path: str, n: int, dims: int) -> Initializer:
    """Parse ``{"name": ..., "params": {...}}`` for ``n`` instances of ``dims``-vectors."""
    d = checks.keys(d, path, ("name", "params"), required=("name",))
    name = checks.choice(d["name"], f"{path}.name", INITIALIZERS)
    p = checks.obj(d.get("params", {}), f"{path}.params")
    pp = f"{path}.params"

    def vectors(v, vpath):
        if not isinstance(v, list) or not v:
            raise ConfigError(vpath, f"expected a non-empty list of values, got {v!r}")
        out = []
        for i, item in enumerate(v):
            item = [item] if (dims == 1 and not isinstance(item, list)) else item
            if not isinstance(item, list) or len(item) != dims:
                raise ConfigError(f"{vpath}[{i}]", f"expected {dims} number(s), got {item!r}")
            out.append(tuple(checks.num(x, f"{vpath}[{i}]") for x in item))
        return tuple(out)

    if name == "fixed":
        checks.keys(p, pp, ("fixed_values",), required=("fixed_values",))
        values = vectors(p["fixed_values"], f"{pp}.fixed_values")
        if len(values) != n:
            raise ConfigError(
                f"{pp}.fixed_values", f"expected {n} value(s) (num_instances), got {len(values)}"
            )
        return Initializer(name, values=values, dims=dims)
    if name == "fixed_random":
        checks.keys(p, pp, ("possible_values",), required=("possible_values",))
        values = vectors(p["possible_values"], f"{pp}.possible_values")
        if len(values) < n:
            raise ConfigError(
                f"{pp}.possible_values", f"expected at least {n} value(s) (num_instances), got {len(values)}"
            )
        return Initializer(name, values=values, dims=dims)
    checks.keys(p, pp, ("low", "high", "size"), required=("low", "high"))
    if "size" in p:
        size = checks.num(p["size"], f"{pp}.size", lo=1, integer=True)
        if size != dims:
            raise ConfigError(f"{pp}.size", f"expected {dims} for this initializer, got {size}")

    def bound(key):
        v = p[key]
        vals = v if isinstance(v, list) else [v] * dims
        if len(vals) != dims:
            raise ConfigError(f"{pp}.{key}", f"expected a number or {dims} numbers, got {v!r}")
        return tuple(checks.num(x, f"{pp}.{key}") for x in vals)

    low, high = bound("low"), bound("high")
    for k in range(dims):
        if high[k] < low[k]:
            raise ConfigError(f"{pp}.high", f"high {high} is below low {low}")
    return Initializer(name, low=low, high=high, dims=dims)


# ---------------------------------------------------------------------------------------------------------
# placement
# ---------------------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Placement:
    """Initial state of one episode: robot poses ``(N, 3)``, cube poses ``(M, 3)``, light positions
    ``(L, 2)``, ground areas ``(G, 3)`` ``[x, y, radius]``."""

    robots: np.ndarray
    cubes: np.ndarray
    lights: np.ndarray
    ground: np.ndarray


def place(
    config,
    robot_radius: float,
    rng: np.random.Generator,
    max_tries: int = 10_000,
    margin: float = 0.0,
) -> Placement:
    """Draw an episode's initial layout.

    Order (so the rng stream is fixed by the config): (1) positions of ``fixed``/``fixed_random`` groups
    in config order; (2) ``random_uniform`` positions of tangible objects (robots, then cubes, each
    instance in turn) by rejection sampling: a draw is rejected if its disc (robots: ``robot_radius``;
    cubes: the half-diagonal ``side / sqrt 2``) plus ``margin`` overlaps an already placed tangible object
    or crosses a wall; (3) random positions of intangible objects; (4) orientations (robots, then cubes);
    (5) with ``light_rotation``, one angle ``phi`` rotating every light about the origin,
    ``x_l <- R(phi) x_l`` (last, so that a config without it draws the same stream).

    Args:
        config: the parsed world (:class:`swarm2d.config.world.WorldConfig`).
        robot_radius: the robots' radius, units.
        rng: the episode's ``init`` generator.
        max_tries: draws per instance before giving up.
        margin: extra clearance between tangible objects, units.

    Raises:
        ConfigError: a fixed layout overlaps or leaves the arena, or ``max_tries`` draws were rejected.
    """
    hx, hy = 0.5 * config.width, 0.5 * config.height
    base = "world.objects"
    tangible: list[tuple[str, int, float, Initializer]] = [
        (config.robots.name, config.robots.num_instances, robot_radius, config.robots.positions)
    ]
    tangible += [(c.name, c.num_instances, c.side_len / math.sqrt(2.0), c.positions) for c in config.cubes]
    placed_xy: list[np.ndarray] = []
    placed_r: list[float] = []
    pos: dict[str, np.ndarray] = {}

    def fits(xy, r):
        if abs(xy[0]) > hx - r or abs(xy[1]) > hy - r:
            return False
        for q, rq in zip(placed_xy, placed_r, strict=True):
            if (xy[0] - q[0]) ** 2 + (xy[1] - q[1]) ** 2 < (r + rq + margin) ** 2:
                return False
        return True

    intangible = [(g.name, g.num_instances, g.positions) for g in config.lights]
    intangible += [(g.name, g.num_instances, g.positions) for g in config.grounds]
    for name, n, _r, init in tangible:
        if init.name != "random_uniform":
            pos[name] = init.draw(n, rng)
    for name, n, init in intangible:
        if init.name != "random_uniform":
            pos[name] = init.draw(n, rng)
    for name, _n, r, init in tangible:
        if init.name != "random_uniform":
            for k, xy in enumerate(pos[name]):
                if not fits(xy, r):
                    raise ConfigError(
                        f"{base}.{name}.initializers.positions",
                        f"instance {k} at {tuple(float(v) for v in xy)} overlaps another object or a wall",
                    )
                placed_xy.append(xy)
                placed_r.append(r)
    for name, n, r, init in tangible:
        if init.name != "random_uniform":
            continue
        out = np.empty((n, 2))
        for k in range(n):
            for _ in range(max_tries):
                xy = uniform_rows(rng, init.low, init.high, 1)[0]
                if fits(xy, r):
                    break
            else:
                raise ConfigError(
                    f"{base}.{name}.initializers.positions",
                    f"could not place instance {k} without overlap after {max_tries} draws in "
                    f"[{init.low}, {init.high}]; enlarge the area or reduce num_instances",
                )
            out[k] = xy
            placed_xy.append(xy)
            placed_r.append(r)
        pos[name] = out
    for name, n, init in intangible:
        if init.name == "random_uniform":
            pos[name] = init.draw(n, rng)
    robot_th = config.robots.orientations.draw(config.n_robots, rng)[:, 0]
    robots = np.column_stack([pos[config.robots.name], _wrap(robot_th)])
    cube_rows = []
    for c in config.cubes:
        th = c.orientations.draw(c.num_instances, rng)[:, 0]
        cube_rows.append(np.column_stack([pos[c.name], _wrap(th)]))
    cubes = np.vstack(cube_rows) if cube_rows else np.zeros((0, 3))
    lights = np.vstack([pos[g.name] for g in config.lights]) if config.lights else np.zeros((0, 2))
    if config.light_rotation is not None:
        phi = float(config.light_rotation.draw(1, rng)[0, 0])
        c, s = math.cos(phi), math.sin(phi)
        lights = np.column_stack([c * lights[:, 0] - s * lights[:, 1], s * lights[:, 0] + c * lights[:, 1]])
    ground = (
        np.vstack(
            [np.column_stack([pos[g.name], np.full(g.num_instances, g.radius)]) for g in config.grounds]
        )
        if config.grounds
        else np.zeros((0, 3))
    )
    return Placement(robots, cubes, lights, ground)


class PlacementCache:
    """The :func:`place` results of one world config, by the state of the ``init`` generator they were
    drawn from: an episode whose generator is in a state seen before (the same trial seed: under common
    seeds every genome of a generation runs the same trials) gets that placement again, and its generator
    the state the draws left it in, without drawing. Least recently used entries go beyond ``size``.

    The placements handed out are shared: their arrays are read-only.
    """

    def __init__(self, config, robot_radius: float, size: int = 256):
        self.config, self.robot_radius, self.size = config, float(robot_radius), int(size)
        self._entries: OrderedDict = OrderedDict()

    def place(self, rng: np.random.Generator) -> Placement:
        """``place(config, robot_radius, rng)``, from the cache when ``rng``'s state was seen before."""
        key = generator_key(rng)
        hit = self._entries.get(key)
        if hit is not None:
            self._entries.move_to_end(key)
            pl, after = hit
            rng.bit_generator.state = after
            return pl
        pl = place(self.config, self.robot_radius, rng)
        for a in (pl.robots, pl.cubes, pl.lights, pl.ground):
            a.setflags(write=False)
        self._entries[key] = (pl, rng.bit_generator.state)
        if len(self._entries) > self.size:
            self._entries.popitem(last=False)
        return pl


def _wrap(theta: np.ndarray) -> np.ndarray:
    wrapped = np.mod(theta + np.pi, 2.0 * np.pi) - np.pi
    return np.where(wrapped <= -np.pi, wrapped + 2.0 * np.pi, wrapped)


__all__ = ["Initializer", "Placement", "PlacementCache", "place", "parse_initializer", "uniform_rows",
           "INITIALIZERS"]
