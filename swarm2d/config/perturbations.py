"""Robot perturbations (``world.objects.<robots>.perturbations``) and the ``--clamp`` lesions built on them.

* ``stimuli_inhibition`` (the thesis's Appendix A key): the listed stimuli of the listed robots read a
  fixed value (experiment 2's uninformed robots: the task sensor at -1), or the task in force
  (``"task"``, a scaffold);
* ``transmitter_override`` (a scaffold, not in the thesis): the listed robots send a fixed message or the
  task in force whatever their networks output;
* :class:`Clamp`: ``--clamp STIMULUS=VALUE[@ROBOTS]``, one more entry of either list
  (:meth:`swarm2d.config.Experiment.with_clamps`).

docs/experiments.md section 5 says what each is for.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from neuro.checks import did_you_mean
from swarm2d import checks
from swarm2d.errors import ConfigError
from swarm2d.sensing.tables import TASK_VALUE


@dataclass(frozen=True)
class Perturbation:
    """``stimuli_inhibition``: the listed stimuli of the listed robots read ``replace_value``: a number, or
    :data:`TASK_VALUE` (``"task"``), the task sensor's reading of the task in force, ``task / (num_tasks -
    1)`` (a scaffold, not in the thesis: e.g. the uninformed robots' IR receivers told the task,
    docs/experiments.md section 5)."""

    affected_robots: tuple[int, ...]
    stimuli: tuple[str, ...]
    replace_value: float | str

    def value_range(self) -> tuple[float, float]:
        """The ``(low, high)`` the replaced readings take: ``(0, 1)`` for the task, else the value twice."""
        if self.replace_value == TASK_VALUE:
            return 0.0, 1.0
        return float(self.replace_value), float(self.replace_value)


def replace_value(value, path: str) -> float | str:
    """A ``replace_value``: a finite number or ``"task"``; ConfigError at ``path`` otherwise."""
    if value == TASK_VALUE:
        return TASK_VALUE
    if isinstance(value, str):
        raise ConfigError(path, f'expected a number or "task", got {value!r}')
    return checks.num(value, path)


#: the actuator a ``--clamp`` may name besides the sensors: its robots then send the value
#: (``transmitter_override``)
TRANSMITTER = "wireless_transmitter"


@dataclass(frozen=True)
class TransmitterOverride:
    """``transmitter_override`` (a scaffold, not in the thesis): the listed robots send ``value`` (a number
    in [0, 1], or :data:`TASK_VALUE`, the task sensor's reading of the task in force) whatever their
    networks' transmitter outputs; every receiver hears it through the IR medium as it would hear the
    robot's own message (e.g. the informed robot made a perfect messenger, so that the others can learn to
    read its task before it learns to send it; docs/experiments.md section 5).

    ``share`` (default 1): the probability that the override is on in a trial, drawn once per trial (and
    per override) at :meth:`swarm2d.world.World.reset` from the trial's ``init`` stream after everything
    else it places; every genome of a generation meets the same on/off trials, since they share trial
    seeds. Below 1 it is a curriculum: the receivers keep hearing a perfect messenger in some trials while
    the robot's own network must send in the others."""

    affected_robots: tuple[int, ...]
    value: float | str
    share: float = 1.0


def parse_transmitter_overrides(spec, path: str, n: int, actuators) -> tuple[TransmitterOverride, ...]:
    """``transmitter_override``: one ``{"affected_robots", "value"[, "share"]}`` object or a list of them,
    applied in order (the later one wins for a robot listed twice); the robots need a
    ``wireless_transmitter``."""
    items = spec if isinstance(spec, list) else [spec]
    if items and TRANSMITTER not in actuators:
        raise ConfigError(path, "needs a wireless_transmitter actuator on the robots")
    out = []
    for q, item in enumerate(items):
        pp = f"{path}[{q}]" if isinstance(spec, list) else path
        item = checks.keys(item, pp, ("affected_robots", "value", "share"),
                           required=("affected_robots", "value"))
        idx = checks.robot_indices(item["affected_robots"], f"{pp}.affected_robots", n)
        value = replace_value(item["value"], f"{pp}.value")
        if value != TASK_VALUE and not 0.0 <= value <= 1.0:
            raise ConfigError(f"{pp}.value", f'expected a message in [0, 1] or "task", got {value!r}')
        share = checks.num(item.get("share", 1.0), f"{pp}.share", 0.0, 1.0)
        out.append(TransmitterOverride(idx, value, share))
    return tuple(out)


@dataclass(frozen=True)
class Clamp:
    """A lesion (``--clamp STIMULUS=VALUE[@ROBOTS]``): ``stimulus`` (a sensor key, e.g. ``IR_receiver``,
    ``task_sensor``) of ``robots`` (None: every robot) reads ``value`` at every tick; applied as one more
    ``stimuli_inhibition`` entry (:meth:`swarm2d.config.Experiment.with_clamps`)."""

    stimulus: str
    value: float | str
    robots: tuple[int, ...] | None = None

    @classmethod
    def parse(cls, text: str) -> Clamp:
        """``IR_receiver=0``, ``task_sensor=-1@0``, ``IR_receiver=task@1,2,3`` (the task in force, as the
        task sensor reads it); ValueError (one line)."""
        name, eq, rest = text.partition("=")
        value_text, at, robots_text = rest.partition("@")
        expected = ("expected STIMULUS=VALUE or STIMULUS=VALUE@R1,R2,... with VALUE a number or 'task' "
                    "(e.g. IR_receiver=0, task_sensor=-1@0)")
        try:
            value = TASK_VALUE if value_text.strip() == TASK_VALUE else float(value_text)
            robots = tuple(int(r) for r in robots_text.split(",")) if at else None
        except ValueError:
            raise ValueError(f"{expected}, got {text!r}") from None
        finite = value == TASK_VALUE or math.isfinite(value)
        if not eq or not name.strip() or not finite or (robots and min(robots) < 0):
            raise ValueError(f"{expected}, got {text!r}")
        return cls(name.strip(), value, robots)

    def __str__(self) -> str:
        where = "" if self.robots is None else "@" + ",".join(map(str, self.robots))
        value = self.value if self.value == TASK_VALUE else f"{self.value:g}"
        return f"{self.stimulus}={value}{where}"


def parse_perturbations(spec, path: str, name: str, n: int, sensors) -> tuple[Perturbation, ...]:
    """``stimuli_inhibition``: one ``{"affected_robots", "stimuli", "replace_value"}`` object or a list of
    them (``replace_value``: a number or ``"task"``, :class:`Perturbation`), applied in order (where two
    replace the same reading of the same robot, the later one wins)."""
    items = spec if isinstance(spec, list) else [spec]
    perts = []
    for q, si in enumerate(items):
        pp = f"{path}[{q}]" if isinstance(spec, list) else path
        si = checks.keys(si, pp, ("affected_robots", "stimuli", "replace_value"),
                         required=("affected_robots", "stimuli", "replace_value"))
        idx = checks.robot_indices(si["affected_robots"], f"{pp}.affected_robots", n)
        stim = si["stimuli"]
        stim = [stim] if isinstance(stim, str) else stim
        if not isinstance(stim, list) or not all(isinstance(s, str) for s in stim):
            raise ConfigError(f"{pp}.stimuli",
                              f"expected a sensor name or a list of them, got {si['stimuli']!r}")
        for s in stim:
            if s.split(":")[0] not in sensors:
                raise ConfigError(f"{pp}.stimuli",
                                  f"{s!r} is not a sensor of {name}" + did_you_mean(s, sensors))
        value = replace_value(si["replace_value"], f"{pp}.replace_value")
        perts.append(Perturbation(idx, tuple(stim), value))
    return tuple(perts)


__all__ = ["Perturbation", "TransmitterOverride", "Clamp", "TRANSMITTER", "TASK_VALUE", "replace_value",
           "parse_perturbations", "parse_transmitter_overrides"]
