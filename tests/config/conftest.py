"""Shared configs for the config tests: the thesis's Appendix A world block (tests/world/conftest.py)."""

from __future__ import annotations

import copy

import pytest

from tests.world.conftest import APPENDIX_A_WORLD


@pytest.fixture
def appendix_a():
    return copy.deepcopy(APPENDIX_A_WORLD)
