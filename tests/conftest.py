"""Fixtures shared across the suite. Tests mirror the packages (tests/models, tests/devices, ...);
helpers live beside this file (fakes.py: fake rig and services; paths.py; waiting.py).

Tests that run the MuJoCo rig carry `@pytest.mark.sim` (or a module-level `pytestmark`):
`make test-fast` runs everything else, `make test` all of it."""

from __future__ import annotations

import pytest
from hypothesis import settings

from models.robot.kinematics import DualArmKinematics


@pytest.fixture(scope="module")
def kin() -> DualArmKinematics:
    """The dual-arm placo model, one per test module (loading it is the slow part; its solver
    keeps warm starts, so modules do not share one)."""
    return DualArmKinematics()


# hypothesis draws the same examples on every run (no example database): a property test that
# fails, fails every time, here and in CI
settings.register_profile("wireclear", derandomize=True, database=None)
settings.load_profile("wireclear")
