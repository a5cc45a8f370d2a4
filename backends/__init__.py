"""Physics backends behind one contract (:class:`backends.base.Backend`, which every backend subclasses,
declaring its optional capabilities), chosen by name.

``make_backend(name, **kw)`` looks the name up in :data:`REGISTRY` and imports the module lazily, so an
optional engine (pybullet) is only imported when asked for.
"""

from __future__ import annotations

import importlib

from backends.base import Backend, BodyKind, RayHits, RobotSpec

#: name -> "module:Class"; aliases map the thesis's ``"engine": "2D" | "3D"`` values.
REGISTRY: dict[str, str] = {
    "kinematic": "backends.kinematic:KinematicBackend",
    "pymunk2d": "backends.pymunk2d:Pymunk2DBackend",
    "numba2d": "backends.numba2d:Numba2DBackend",
    "pybullet3d": "backends.pybullet3d:PyBullet3DBackend",
}
ALIASES: dict[str, str] = {"2D": "pymunk2d", "3D": "pybullet3d"}


class UnknownBackendError(ValueError):
    """Raised for a backend name that is not registered."""


def backend_class(name: str) -> type:
    """The class registered under ``name`` (or an alias), imported on demand."""
    key = ALIASES.get(name, name)
    if key not in REGISTRY:
        valid = ", ".join(sorted(REGISTRY) + sorted(ALIASES))
        raise UnknownBackendError(f"unknown backend {name!r}; valid names: {valid}")
    module_name, _, cls_name = REGISTRY[key].partition(":")
    try:
        module = importlib.import_module(module_name)
    except ImportError as exc:
        raise UnknownBackendError(f"backend {key!r} is not available: {exc}") from exc
    return getattr(module, cls_name)


def make_backend(name: str, **kw) -> Backend:
    """Instantiate the backend registered under ``name`` with keyword arguments ``kw``."""
    return backend_class(name)(**kw)


__all__ = ["Backend", "BodyKind", "RayHits", "RobotSpec", "REGISTRY", "make_backend", "backend_class",
           "UnknownBackendError"]
