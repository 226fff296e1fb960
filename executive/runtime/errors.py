"""Why a mission could not run, when that is not bad input (exit 1, not 2).

A module of its own that imports nothing, so that the CLI can name these errors without importing
the runtime (and with it the trees, the skills and Zenoh) before a subcommand needs it."""

from __future__ import annotations


class RigUnavailable(Exception):
    """The rig did not come up or answer: the mission could not run."""
