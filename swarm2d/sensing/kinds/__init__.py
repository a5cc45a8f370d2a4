"""The sensor kinds: one module per kind, each with a module-level ``KIND`` (:class:`~swarm2d.sensing.base.
SensorKind`) that :mod:`swarm2d.sensing.registry` finds by itself (the package docstring of
:mod:`swarm2d.sensing` says how to add one)."""
