"""Load-time validation of what a config, a genome file, a run directory or an argument decides.

Everything here runs before the first generation (or the first post-evaluation episode) and raises a
one-line :class:`~swarm2d.errors.ConfigError` / :class:`~swarm2d.errors.Swarm2DError` naming the file and
the JSON path (docs/evolution.md, "Errors"):

* the size bounds of a config (population, generations, steps, trials, robots, cubes, lights, neurons)
  are :data:`swarm2d.config.BOUNDS`, applied by :meth:`swarm2d.config.Experiment.from_dict` (so by every
  way of loading a config) and by the arguments' ranges;
* :func:`check_runnable`: build one world of the config on its backend, place one episode, compile one
  genome and run one tick, so that an unknown engine, a motor ensemble of the wrong width or robots
  outside the arena fail at load time instead of as "every genome failed" in generation 1.
* :func:`check_genome_file`: a genome file's fields, its strategy, version and genome (NaN weights,
  dangling node ids, unknown activations, a config edited so that the genome no longer fits).
* :func:`int_arg`: argparse types with ranges (``--seed -1``, ``--generations 0``, ``--stride -5``).
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from neuro.checks import did_you_mean
from swarm2d.config import population_config, type_name
from swarm2d.errors import ConfigError, Swarm2DError, shorten

MAX_SEED = 2**63 - 1


class ArgumentError(Swarm2DError):
    """A command-line argument out of range (raised after parsing, e.g. by a command)."""


# -- arguments --------------------------------------------------------------------------------------------

def int_arg(lo: int | None = None, hi: int | None = None, what: str = "an integer"):
    """An argparse ``type=`` for integers in ``[lo, hi]`` (one-line message with the range)."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected {what}, got {shorten(repr(text))}") from None
        if (lo is not None and value < lo) or (hi is not None and value > hi):
            rng = (f">= {lo}" if hi is None else f"<= {hi}" if lo is None else f"in [{lo}, {hi}]")
            raise argparse.ArgumentTypeError(f"expected {what} {rng}, got {value}")
        return value

    parse.__name__ = "integer"
    return parse


_DURATION_UNITS = {"h": 3600.0, "m": 60.0, "s": 1.0}


def duration_arg(text: str) -> float:
    """An argparse ``type=`` for a positive duration: seconds (``5400``) or ``2h``, ``45m``, ``90s``,
    ``1h30m`` (units h, m, s, each at most once, in that order); returns seconds."""
    import re
    t = text.strip().lower()
    m = re.fullmatch(r"(?:(\d+(?:\.\d+)?)h)?(?:(\d+(?:\.\d+)?)m)?(?:(\d+(?:\.\d+)?)s?)?", t)
    value = None
    if t and m is not None:
        parts = zip(m.groups(), _DURATION_UNITS.values(), strict=True)
        value = sum(float(x) * u for x, u in parts if x is not None)
    if value is None or not 0 < value < 1e9:
        raise argparse.ArgumentTypeError(f"expected a positive duration such as 5400, 90m, 2h or 1h30m, "
                                         f"got {shorten(repr(text))}")
    return value


def clamp_arg(text: str):
    """An argparse ``type=`` for ``--clamp STIMULUS=VALUE[@R1,R2,...]``: a
    :class:`~swarm2d.config.world.Clamp` (the sensor's name is checked against the run's robots later)."""
    from swarm2d.config.world import Clamp
    try:
        return Clamp.parse(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(shorten(str(exc))) from None


def backend_arg(text: str) -> str:
    """An argparse ``type=`` for a backend name (a registered name or an alias; checked, not imported)."""
    from backends import ALIASES, REGISTRY
    if text in REGISTRY or text in ALIASES:
        return text
    raise argparse.ArgumentTypeError(f"unknown backend {shorten(repr(text))}"
                                     f"{did_you_mean(text, [*REGISTRY, *ALIASES])}")


# -- one world, one genome, one tick ----------------------------------------------------------------------

def sample_genome(experiment) -> Any:
    """A genome of the experiment's strategy drawn with a fixed seed (NEAT: an initial genome; ES: the
    centre of the [0, 1] space)."""
    from neuro.strategy import get_strategy_class
    from swarm2d.config import param_space, population_config
    cls = get_strategy_class(experiment.algorithm.name)
    if cls.evolves_topology:
        return cls.sample_genome(experiment.topology, population_config(experiment), np.random.default_rng(0))
    space, _ = param_space(experiment)
    return np.full(space.size, 0.5)


def check_runnable(experiment, backend: str | None = None, genome: Any = None,
                   backend_from: str = "world.engine") -> None:
    """Build one world of ``experiment`` (on ``backend``, default its engine), place one episode, compile
    ``genome`` (default :func:`sample_genome`) and run one tick; any failure is one :class:`ConfigError`.

    Args:
        backend_from: how the backend was chosen, named in the message (``world.engine`` or ``--backend``).
    """
    from backends import UnknownBackendError, backend_class
    from neuro.controller import CTRNNController
    from swarm2d.episode import EpisodeRunner, SwarmController, world_rngs
    from swarm2d.seeding import SeedTree, rng_from_seed
    source = experiment.source
    name = backend or experiment.world.engine
    try:
        backend_class(name)
    except UnknownBackendError as exc:
        raise ConfigError(backend_from, str(exc), source=source) from None
    runner = None
    try:
        runner = EpisodeRunner(experiment, backend)
        params = runner.compile(sample_genome(experiment) if genome is None else genome)
        seed = SeedTree(0).trial_seeds(0, 1)[0]
        ctrl = CTRNNController([params], experiment.topology, rows_per_genome=runner.n)
        swarm = SwarmController(ctrl, rng_from_seed(seed, "decoder"))
        runner.world.reset(world_rngs(seed), controller=swarm)
        runner.world.tick(swarm)
    except ConfigError as exc:
        raise ConfigError(exc.path, exc.message, source=exc.source or source) from None
    except (ValueError, TypeError, IndexError, KeyError, ArithmeticError, RuntimeError) as exc:
        raise ConfigError("world", f"a test tick of this config on {name} fails: {type(exc).__name__}: "
                                   f"{shorten(exc, 200)}", source=source) from None
    finally:
        if runner is not None:
            runner.close()


# -- genome files ---------------------------------------------------------------------------------------

GENOME_VERSION = 1


def _fail(source: str, path: str, message: str) -> ConfigError:
    return ConfigError(path, message, source=source)


def check_genome_file(d: Any, source: str, format_name: str) -> None:
    """The fields of a genome file (before its config is parsed)."""
    if not isinstance(d, Mapping):
        raise _fail(source, "(top level)", f"expected a swarm2d genome object, got {type_name(d)}")
    if d.get("format") != format_name:
        raise _fail(source, "format", f"not a swarm2d genome file (expected \"format\": "
                                      f"\"{format_name}\", got {shorten(repr(d.get('format')))})")
    version = d.get("version")
    if isinstance(version, bool) or version != GENOME_VERSION:
        raise _fail(source, "version", f"genome file version {shorten(repr(version))} is not supported "
                                       f"(expected {GENOME_VERSION})")
    for key in ("genome", "config", "strategy"):
        if key not in d:
            raise _fail(source, key, "missing required key")
    if not isinstance(d["config"], Mapping):
        raise _fail(source, "config", f"expected the experiment config object, got {type_name(d['config'])}")
    if not isinstance(d["strategy"], str):
        raise _fail(source, "strategy", f"expected a strategy name, got {type_name(d['strategy'])}")
    fit = d.get("fitness")
    if fit is not None and (isinstance(fit, bool) or not isinstance(fit, (int, float))
                            or not math.isfinite(fit)):
        raise _fail(source, "fitness", f"expected a finite number or null, got {shorten(repr(fit))}")
    gen = d.get("generation", 0)
    if isinstance(gen, bool) or not isinstance(gen, int) or gen < 0:
        raise _fail(source, "generation", f"expected an integer >= 0, got {shorten(repr(gen))}")


def check_genome(experiment, genome: Any, strategy: str, source: str) -> Any:
    """Check that ``genome`` (decoded) is a genome of ``experiment``'s strategy and network and compile it.

    ES strategies: a flat vector of ``space.size`` finite numbers. NEAT: a genome dict whose node and
    connection genes are well formed, finite and in [0, 1], whose connections join existing nodes, and
    whose initial neurons match the topology's ensembles one for one (an edited ensemble size is refused).

    Returns:
        The compiled :class:`~neuro.network.NetworkParams`.
    """
    alg = experiment.algorithm.name
    if strategy != alg:
        raise _fail(source, "strategy", f"genome of strategy {shorten(repr(strategy))}, but its config's "
                                        f"algorithm.name is {alg!r}")
    from neuro.strategy import get_strategy_class
    if not get_strategy_class(alg).evolves_topology:
        from swarm2d.config import param_space
        space, template = param_space(experiment)
        try:
            x = np.asarray(genome, dtype=np.float64)
        except (TypeError, ValueError):
            raise _fail(source, "genome", f"expected a list of {space.size} numbers") from None
        if x.shape != (space.size,):
            raise _fail(source, "genome", f"expected {space.size} numbers for this config's network, got "
                                          f"shape {x.shape} (was the config edited after the genome was "
                                          f"saved?)")
        bad = np.flatnonzero(~np.isfinite(x))
        if bad.size:
            raise _fail(source, f"genome[{bad[0]}]", f"expected a finite number, got {x[bad[0]]}")
        return space.set(template, x, clip=True)
    from neuro.neat import ACTIVATIONS, KIND_CODES, Genome, NeatSpec, compile_genome
    if not isinstance(genome, Mapping):
        raise _fail(source, "genome", f"expected a NEAT genome object, got {type_name(genome)}")
    for part, keys in (("nodes", ("id", "kind", "activation", "params")),
                       ("connections", ("innovation", "pre", "post", "enabled", "trainable", "params"))):
        sec = genome.get(part)
        if not isinstance(sec, Mapping):
            raise _fail(source, f"genome.{part}", f"expected an object, got {type_name(sec)}")
        for k in keys:
            if k not in sec:
                raise _fail(source, f"genome.{part}.{k}", "missing required key")
            want = Mapping if k == "params" else list
            if not isinstance(sec[k], want):
                kind = "an object" if want is Mapping else "a list"
                raise _fail(source, f"genome.{part}.{k}", f"expected {kind}, got {type_name(sec[k])}")
    nodes, conns = genome["nodes"], genome["connections"]
    for k, a in enumerate(nodes["activation"]):
        if not isinstance(a, str) or a not in ACTIVATIONS:
            raise _fail(source, f"genome.nodes.activation[{k}]",
                        f"unknown activation {shorten(repr(a))} (expected one of: {', '.join(ACTIVATIONS)})")
    for k, kind in enumerate(nodes["kind"]):
        if not isinstance(kind, str) or kind not in KIND_CODES or kind == "input":
            raise _fail(source, f"genome.nodes.kind[{k}]", f"unknown node kind {shorten(repr(kind))} "
                                                           f"(expected hidden or motor)")
    for part, sec, count in (("nodes", nodes, len(nodes["id"])),
                             ("connections", conns, len(conns["innovation"]))):
        for key, col in sec["params"].items():
            path = f"genome.{part}.params.{key}"
            if not isinstance(col, list) or len(col) != count:
                raise _fail(source, path, f"expected a list of {count} numbers")
            for j, v in enumerate(col):
                if (isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v)
                        or not 0 <= v <= 1):
                    raise _fail(source, f"{path}[{j}]", f"expected a finite number in [0, 1], got "
                                                        f"{shorten(repr(v))}")
    for key in ("id", "kind", "activation"):
        if len(nodes[key]) != len(nodes["id"]):
            raise _fail(source, f"genome.nodes.{key}", f"expected {len(nodes['id'])} entries (one per node)")
    for key in ("pre", "post", "enabled", "trainable"):
        if len(conns[key]) != len(conns["innovation"]):
            raise _fail(source, f"genome.connections.{key}",
                        f"expected {len(conns['innovation'])} entries (one per connection)")
    for part, sec, keys in (("nodes", nodes, ("id",)), ("connections", conns, ("innovation", "pre", "post"))):
        for key in keys:
            for j, v in enumerate(sec[key]):
                if isinstance(v, bool) or not isinstance(v, int) or v < 0:
                    raise _fail(source, f"genome.{part}.{key}[{j}]", f"expected an integer id >= 0, got "
                                                                     f"{shorten(repr(v))}")
    for key in ("enabled", "trainable"):
        for j, v in enumerate(conns[key]):
            if not isinstance(v, bool):
                raise _fail(source, f"genome.connections.{key}[{j}]", f"expected true or false, got "
                                                                      f"{shorten(repr(v))}")
    spec = NeatSpec.from_topology(experiment.topology, population_config(experiment))
    I = spec.n_inputs
    ids = set(nodes["id"])
    for j, (pre, post) in enumerate(zip(conns["pre"], conns["post"], strict=True)):
        if pre >= I and pre not in ids:
            raise _fail(source, f"genome.connections.pre[{j}]", f"node {pre} does not exist (a dangling "
                                                                f"connection: inputs are 0..{I - 1})")
        if post not in ids:
            raise _fail(source, f"genome.connections.post[{j}]", f"node {post} does not exist (a dangling "
                                                                 f"connection)")
    H0 = spec.n_initial_neurons
    want_ids = list(range(I, I + H0))
    got = nodes["id"][:H0]
    kinds = nodes["kind"][:H0]
    acts = nodes["activation"][:H0]
    from neuro.neat import ACT_NAMES
    if (got != want_ids or kinds != [n.kind for n in spec.neurons]
            or acts != [ACT_NAMES[n.activation] for n in spec.neurons]):
        sizes = ", ".join(f"{e.name}={e.n}" for e in experiment.topology.ensembles)
        raise _fail(source, "genome.nodes", f"the genome's initial neurons do not match the config's "
                                            f"topology ({H0} neurons in ensembles {sizes}): was the config "
                                            f"edited after the genome was saved?")
    try:
        g = Genome.from_dict(genome)
        params = compile_genome(g, spec)
    except (ValueError, KeyError, TypeError, IndexError) as exc:
        raise _fail(source, "genome", f"not a genome of this config's network: {shorten(exc, 160)}") from None
    for name in ("W", "tau", "gain", "bias"):
        arr = np.asarray(getattr(params, name))
        if not np.all(np.isfinite(arr)):
            raise _fail(source, "genome", f"the compiled network has non-finite {name}")
    return params


def check_run_config(saved: Any, source: str) -> tuple[int, Mapping]:
    """``(seed, experiment dict)`` of a run directory's ``config.json``."""
    if not isinstance(saved, Mapping):
        raise _fail(source, "(top level)", f"expected an object with \"seed\" and \"experiment\", got "
                                           f"{type_name(saved)}")
    for key in ("seed", "experiment"):
        if key not in saved:
            raise _fail(source, key, "missing required key (this file is written by swarm2d evolve)")
    seed = saved["seed"]
    if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed <= MAX_SEED:
        raise _fail(source, "seed", f"expected an integer in [0, {MAX_SEED}], got {shorten(repr(seed))}")
    if not isinstance(saved["experiment"], Mapping):
        raise _fail(source, "experiment", f"expected the experiment config object, got "
                                          f"{type_name(saved['experiment'])}")
    return seed, saved["experiment"]


def check_writable_dir(path, what: str) -> None:
    """``path`` is (or can be created as) a writable directory; checked before any work starts."""
    from pathlib import Path
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise ArgumentError(f"{what} {shorten(str(p), 200)}: exists and is not a directory")
    try:
        p.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ArgumentError(f"{what} {shorten(str(p), 200)}: cannot create the directory "
                            f"({exc.strerror or exc})") from None
    why = _probe(p)
    if why:
        raise ArgumentError(f"{what} {shorten(str(p), 200)}: the directory is not writable ({why})")


def check_writable_file(path, what: str) -> None:
    """``path`` can be written as a file (its directory exists and is writable, it is not a directory)."""
    import os
    from pathlib import Path
    p = Path(path)
    if p.is_dir():
        raise ArgumentError(f"{what} {shorten(str(p), 200)}: is a directory (expected a file name)")
    parent = p.parent if str(p.parent) else Path(".")
    if not parent.is_dir():
        raise ArgumentError(f"{what} {shorten(str(p), 200)}: no such directory {shorten(str(parent), 200)}")
    why = _probe(parent)
    if why or (p.exists() and not os.access(p, os.W_OK)):
        raise ArgumentError(f"{what} {shorten(str(p), 200)}: not writable ({why or 'permission denied'})")


def _probe(directory) -> str:
    """``""`` if a file can be created in ``directory`` (tried: permissions alone do not tell, e.g. for
    root or on a read-only mount), else the reason."""
    import os
    import tempfile
    try:
        fd, name = tempfile.mkstemp(dir=directory, prefix=".swarm2d-probe-", suffix=".tmp")
    except OSError as exc:
        return exc.strerror or type(exc).__name__
    os.close(fd)
    os.unlink(name)
    return ""
