"""Fixtures shared by the test folders (helpers to import are in tests/support/)."""

from __future__ import annotations

import pytest

from robots import Robot, models


@pytest.fixture(scope="module")
def ur5() -> Robot:
    """The catalog UR5 (one per test module)."""
    return models.ur5()
