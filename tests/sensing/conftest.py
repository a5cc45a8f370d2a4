"""The world tests' fixtures (``appendix_a``) for the sensing tests."""

from tests.world.conftest import appendix_a  # noqa: F401
