"""Skill tests tick leaves on the fake rig: each starts and ends with an empty blackboard."""

from __future__ import annotations

from collections.abc import Iterator

import pytest

from skills import blackboard as keys


@pytest.fixture(autouse=True)
def fresh_blackboard() -> Iterator[None]:
    keys.reset_mission_keys()
    yield
    keys.reset_mission_keys()
