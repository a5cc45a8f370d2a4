"""``task_sensor``: the current task as ``task / (num_tasks - 1)`` (0 with a single task); the world's
``stimuli_inhibition`` perturbation replaces it (e.g. by -1) for uninformed robots. No parameters; needs a
``task_scheduler`` object."""

from __future__ import annotations

from swarm2d import checks
from swarm2d.sensing.base import ScalarSensorParams, SensorKind
from swarm2d.sensing.tables import READ_TASK


def parse(key, d, path, preset):
    checks.keys(d, path, ())
    return ScalarSensorParams()


KIND = SensorKind(name="task", keys=("task_sensor",), params=ScalarSensorParams,
                  presets={"thesis": ScalarSensorParams(), "original": ScalarSensorParams()}, parse=parse,
                  width=lambda p: 1, add_rows=lambda p, column, plan: plan.scalar(READ_TASK, column))

__all__ = ["KIND"]
