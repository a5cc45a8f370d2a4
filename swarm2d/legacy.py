"""Config files in the spelling of the thesis's original implementation, read with their original meaning.

The original code (shared/reference/original-implementation.md) read the same JSON layout as swarm2d
(Appendix A) with a few keys and values of its own, and ran every sensor, actuator and scripted object
with its own constants. A file is taken to be written for the original when it uses at least one spelling
only the original has (:data:`MARKERS`):

* ``world.objects.<robot>.actuators.wireless_transmitter.K``: levels per message component (swarm2d
  ``levels``);
* ``world.objects.<scheduler>.params.replacement``: the task order drawn with (``true``) or without
  (``false``, a permutation) replacement (swarm2d ``repeat``: ``independent`` / ``cycle``);
* ``algorithm.fitness_function`` ``task_switching2`` (experiment 2; swarm2d ``communication``).

Such a file is translated once, at :func:`swarm2d.config.load_raw` (the only hook), into swarm2d's own
spelling, and every key read under its original name -- and every default that meant something else in
the original -- is reported as one line on stderr::

    swarm2d: note: exp2.json: world.objects.robotA.actuators.wireless_transmitter.K: the original's
    levels per message component, read as 'levels' (3)

The defaults a file written for the original meant (the original's constants) become explicit swarm2d
keys, so the converted file means the same whatever swarm2d's defaults are:

* ``world.preset: "original"``: sensor strengths ``exp(-a rho) exp(-phi)`` with the original's ``a``,
  apertures, noise sigma 0.05 and clipping; the colour-blind ground sensor; the grasp cooldown counted on
  grasp attempts; the light orbit of 0.005 rad per tick growing 0.004 per tick up to 2.5; slots of
  ``T // S + 1`` ticks (docs/world.md lists every constant);
* ``world.engine``: ``"3D"`` was the original's pybullet world (``pybullet3d``), ``"2D"`` its pymunk world
  (``pymunk2d``);
* ``topology.bias_mode: "original"`` (``u = F(g v + b)``) and ``topology.learning_rule.timing:
  "original"`` (the Hebbian rule from the third step on, from the previous step's activities);
* NEAT ``params.normalize_structure: true`` (the original divided the unmatched genes by the genome
  size).

Explicit keys of the file are kept (a file that already says ``"preset": "thesis"`` keeps it). What is not
translated (the original's departures in NEAT's operators, its ``evaluation_steps + 1`` loop) is listed in
docs/experiments.md. ``swarm2d config convert FILE`` writes the translation (:func:`convert`).
"""

from __future__ import annotations

import copy
import sys
from collections.abc import Callable, Mapping
from typing import Any

#: fitness-function names of the original and the swarm2d name meaning the same (Eq. 4.3-4.8).
LEGACY_FITNESS: dict[str, str] = {"task_switching2": "communication"}

#: the original's engine aliases and the swarm2d backend each meant.
LEGACY_ENGINES: dict[str, str] = {"3D": "pybullet3d", "2D": "pymunk2d"}

#: spellings only the original has (any one marks a file as written for the original).
MARKERS = (
    "world.objects.<robot>.actuators.wireless_transmitter.K",
    "world.objects.<task_scheduler>.params.replacement",
    "algorithm.fitness_function: " + " | ".join(LEGACY_FITNESS),
)


def _groups(cfg: Mapping, kind: str):
    objects = cfg.get("world", {}).get("objects", {}) if isinstance(cfg.get("world"), Mapping) else {}
    if not isinstance(objects, Mapping):
        return
    for name, g in objects.items():
        if isinstance(g, Mapping) and g.get("type") == kind:
            yield name, g


def _transmitters(cfg: Mapping):
    for name, g in _groups(cfg, "robot"):
        tx = g.get("actuators", {}).get("wireless_transmitter") if isinstance(g.get("actuators"), Mapping) \
            else None
        if isinstance(tx, Mapping):
            yield f"world.objects.{name}.actuators.wireless_transmitter", tx


def _schedulers(cfg: Mapping):
    for name, g in _groups(cfg, "task_scheduler"):
        if isinstance(g.get("params"), Mapping):
            yield f"world.objects.{name}.params", g["params"]


def is_original(cfg: Mapping) -> bool:
    """Whether ``cfg`` uses any spelling only the original implementation has (:data:`MARKERS`)."""
    if not isinstance(cfg, Mapping):
        return False
    if any("K" in tx for _p, tx in _transmitters(cfg)):
        return True
    if any("replacement" in p for _p, p in _schedulers(cfg)):
        return True
    alg = cfg.get("algorithm")
    return isinstance(alg, Mapping) and isinstance(alg.get("fitness_function"), str) and \
        alg["fitness_function"] in LEGACY_FITNESS


def convert(cfg: Mapping, note: Callable[[str, str], None] | None = None) -> dict:
    """``cfg`` (written for the original) in swarm2d's spelling, meaning the same; the input is not changed.

    Args:
        cfg: the config dict as read from the file.
        note: ``note(json_path, message)`` for every key read under its original name and every original
            default made explicit (default: nothing).

    Returns:
        a new dict; key order is kept (renamed keys stay in place), so layouts are drawn in the same order.
    """
    note = note or (lambda path, message: None)
    out = copy.deepcopy(dict(cfg))
    for path, tx in _transmitters(out):
        if "K" in tx:
            k = tx["K"]
            if "levels" in tx:
                note(f"{path}.K", f"the original's levels per message component; 'levels' {tx['levels']!r} "
                     f"is also given and wins, K {k!r} dropped")
                _rename(tx, "K", None)
            else:
                note(f"{path}.K", f"the original's levels per message component, read as 'levels' ({k!r})")
                _rename(tx, "K", "levels")
    for path, params in _schedulers(out):
        if "replacement" in params:
            rep = params["replacement"]
            if not isinstance(rep, bool):
                note(f"{path}.replacement", f"expected true or false, got {rep!r}; kept for the validator")
                continue
            mode = "independent" if rep else "cycle"
            meaning = ("every slot's task drawn independently (with replacement)" if rep else
                       "one random permutation of the tasks per episode (without replacement)")
            if "repeat" in params:
                note(f"{path}.replacement", f"the original's task order flag ({meaning}); 'repeat' "
                     f"{params['repeat']!r} is also given and wins")
                _rename(params, "replacement", None)
            else:
                note(f"{path}.replacement", f"the original's task order flag {str(rep).lower()}: {meaning}, "
                     f"read as 'repeat': {mode!r}")
                _rename(params, "replacement", "repeat", mode)
    alg = out.get("algorithm")
    if isinstance(alg, Mapping) and alg.get("fitness_function") in LEGACY_FITNESS:
        old = alg["fitness_function"]
        new = LEGACY_FITNESS[old]
        note("algorithm.fitness_function", f"the original's {old!r}, read as {new!r} (the same Eq. 4.3-4.8 "
             f"scores: red light pursuit, then yellow light pursuit)")
        alg["fitness_function"] = new
    world = out.get("world")
    if isinstance(world, dict):
        engine = world.get("engine")
        if isinstance(engine, str) and engine in LEGACY_ENGINES:
            meant = "pybullet world" if engine == "3D" else "pymunk world"
            note("world.engine", f"the original's {engine!r} ({meant}), read as {LEGACY_ENGINES[engine]!r}")
            world["engine"] = LEGACY_ENGINES[engine]
        if "preset" not in world:
            note("world.preset", "not given: the original's constants (sensor strengths exp(-a rho - phi), "
                 "apertures, noise 0.05, no distance clip; colour-blind ground sensor; grasp cooldown "
                 "counted on attempts; orbit 0.005 rad/tick up to 2.5; slots of T // S + 1 ticks), "
                 "written as 'preset': 'original'")
            _insert_after(world, "engine", "preset", "original")
    topo = out.get("topology")
    if isinstance(topo, dict):
        if "bias_mode" not in topo:
            note("topology.bias_mode", "not given: the original's rate u = F(g v + b), written as "
                 "'bias_mode': 'original'")
            _insert_after(topo, "synapse_model", "bias_mode", "original")
        rule = topo.get("learning_rule")
        if isinstance(rule, dict) and rule.get("rule") == "generalized_hebbian" and "timing" not in rule:
            note("topology.learning_rule.timing", "not given: the original's Hebbian timing (from the third "
                 "step on, previous step's activities), written as 'timing': 'original'")
            _insert_after(rule, "rule", "timing", "original")
    if isinstance(alg, Mapping) and alg.get("name") == "NEAT" and isinstance(alg.get("populations"), Mapping):
        for pname, pop in alg["populations"].items():
            if not isinstance(pop, dict):
                continue
            params = pop.setdefault("params", {})
            if isinstance(params, dict) and "normalize_structure" not in params:
                note(f"algorithm.populations.{pname}.params.normalize_structure",
                     "not given: the original's speciation distance divided the unmatched genes by the "
                     "genome size, written as 'normalize_structure': true")
                params["normalize_structure"] = True
    return out


def _rename(d: dict, old: str, new: str | None, value: Any = ...) -> None:
    """Replace key ``old`` by ``new`` (None: drop it) in place, keeping the position of the key."""
    items = list(d.items())
    d.clear()
    for k, v in items:
        if k == old:
            if new is not None:
                d[new] = v if value is ... else value
        else:
            d[k] = v


def _insert_after(d: dict, after: str, key: str, value: Any) -> None:
    """Insert ``key`` right after ``after`` (at the end if ``after`` is absent), in place."""
    items = list(d.items())
    if after not in d:
        d[key] = value
        return
    d.clear()
    for k, v in items:
        d[k] = v
        if k == after:
            d[key] = value


def from_original_if_needed(cfg: dict, source: str | None = None, stream=None) -> dict:
    """The hook of :func:`swarm2d.config.load_raw`: ``cfg`` unchanged unless :func:`is_original`, else
    :func:`convert` with one ``swarm2d: note: FILE: PATH: ...`` line per translated key on ``stream``
    (default stderr)."""
    if not is_original(cfg):
        return cfg
    out = stream if stream is not None else sys.stderr
    where = f"{source}: " if source else ""

    def note(path: str, message: str) -> None:
        print(f"swarm2d: note: {where}{path}: {message}", file=out)

    return convert(cfg, note)


__all__ = ["is_original", "convert", "from_original_if_needed", "LEGACY_FITNESS", "LEGACY_ENGINES", "MARKERS"]
