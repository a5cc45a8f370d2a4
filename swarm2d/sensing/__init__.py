"""Robot sensors (thesis section 3.2) and the IR medium (section 3.4): the registry and the fused pass.

Rooms:

* :mod:`~swarm2d.sensing.registry`: :data:`SENSORS` ``{config key: SensorKind}``, :func:`kind_of`,
  :func:`parse_sensor` (the ``sensors`` block of a robot group);
* :mod:`~swarm2d.sensing.kinds`: one module per kind (``light``, ``distance``, ``color``, ``ground``,
  ``grasped``, ``task``, ``ir_receiver``), each with its parameters dataclass, presets, ``parse``,
  ``width`` and ``add_rows`` gathered in a module-level ``KIND``;
* :mod:`~swarm2d.sensing.base`: :class:`~swarm2d.sensing.base.SensorKind`,
  :class:`~swarm2d.sensing.base.SectorParams` and the sector keys' reader;
* :mod:`~swarm2d.sensing.ir`: the IR medium (hold buffers, links, step 5's delivery kernels);
* :mod:`~swarm2d.sensing.plan`: :class:`~swarm2d.sensing.plan.SensePlan`, a layout's kinds' rows as the
  fused pass's tables, and its runs;
* :mod:`~swarm2d.sensing.tables`: the tables' columns, the kernel's argument tuples, the scalar
  geometry; :mod:`~swarm2d.sensing.fused`: the kernel ``sense_worlds``;
  :mod:`~swarm2d.sensing.fused_ref`: its numpy twin ``sense_worlds_ref``;
* :mod:`~swarm2d.sensing.view`: :class:`~swarm2d.sensing.view.WorldView`, the read-only snapshot.

The naive per-sensor reference (one object per sensor, rays through one ``cast_rays`` per tick) is
``tests/naive.py``; ``tests/sensing/`` binds it, the kernel and the twin bit for bit.

Adding a sensor kind
--------------------
1. Write ``swarm2d/sensing/kinds/<name>.py`` with a frozen parameters dataclass, its presets
   (``{"thesis": ..., "original": ...}``), ``parse(key, block, path, preset)`` (read the block with
   :mod:`swarm2d.checks`, which names the JSON path in every error; ``preset`` is already resolved), and
   ``add_rows(params, column, plan)``: its rows of the fused pass through the
   :class:`~swarm2d.sensing.plan.PlanBuilder`, either a sector client (``plan.sector(sector_params,
   targets, REDUCE_SUM | REDUCE_MAX | REDUCE_ANY, column)`` with targets ``(kind, index, static valid,
   height^2, range)`` over lights (:data:`~swarm2d.sensing.tables.TARGET_LIGHT`), robots, cubes or walls
   (``backends.rays.KIND_*``)) or a scalar reading (``plan.scalar(READ_GROUND | READ_GRASPED | READ_TASK |
   READ_HELD, column, ...)``); noise offsets are reserved for you, in layout order. End with
   ``KIND = SensorKind(name, keys, params, presets, parse, width, add_rows)`` (``pattern`` for keys like
   ``<color>_light_sensor``, ``stimuli`` for layout keys other than the config key). The registry finds the
   module by itself.
2. Add the key's block to ``experiments/schema.json`` (``world.objects.<robot>.sensors``).
3. A reading that no existing reduction or scalar code makes also needs its branch in
   :func:`~swarm2d.sensing.fused.sense_worlds` *and* :func:`~swarm2d.sensing.fused_ref.sense_worlds_ref`
   (a new ``REDUCE_*`` / ``READ_*`` code in :mod:`~swarm2d.sensing.tables`), and a naive reference
   sensor in ``tests/naive.py``; the twin tests then bind it.
"""

from swarm2d.sensing.registry import SENSOR_KEYS, SENSORS, kind_of, parse_sensor

__all__ = ["SENSORS", "SENSOR_KEYS", "kind_of", "parse_sensor"]
