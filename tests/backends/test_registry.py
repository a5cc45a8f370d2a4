"""make_backend: lookup by name and alias, clear errors, the Protocol."""

from __future__ import annotations

import pytest

from backends import REGISTRY, UnknownBackendError, make_backend
from backends.base import Backend
from backends.kinematic import KinematicBackend
from backends.numba2d import Numba2DBackend
from backends.pymunk2d import Pymunk2DBackend


def test_unknown_name_lists_the_valid_ones():
    with pytest.raises(UnknownBackendError) as info:
        make_backend("box2d")
    text = str(info.value)
    assert "'box2d'" in text
    for name in [*REGISTRY, "2D", "3D"]:
        assert name in text


def test_names_and_aliases_build_the_registered_classes():
    assert isinstance(make_backend("kinematic"), KinematicBackend)
    assert isinstance(make_backend("pymunk2d", dt=0.01), Pymunk2DBackend)
    assert isinstance(make_backend("2D"), Pymunk2DBackend)
    assert make_backend("pymunk2d", dt=0.01).dt == 0.01
    assert isinstance(make_backend("numba2d", dt=0.01), Numba2DBackend)
    assert make_backend("numba2d", dt=0.01).dt == 0.01


@pytest.mark.parametrize("name", ["kinematic", "pymunk2d", "numba2d"])
def test_backends_satisfy_the_protocol(name):
    assert isinstance(make_backend(name), Backend)


def test_bad_arguments_are_errors():
    with pytest.raises(ValueError, match="dt"):
        make_backend("pymunk2d", dt=0.0)
    with pytest.raises(ValueError, match="drive"):
        make_backend("pymunk2d", drive="wheels")
    with pytest.raises(ValueError, match="iterations"):
        make_backend("numba2d", iterations=0)
