"""The package error root. Every error wireclear raises on purpose derives from WireclearError.

Messages name the field, the value that was given and what is accepted, on one line, so the CLI
can print them as they are and exit with code 2.
"""

from __future__ import annotations


class WireclearError(Exception):
    """Root of every deliberate wireclear error."""


class InputError(WireclearError, ValueError):
    """Bad input: names the field, the value and what is accepted."""

    def __init__(self, field: str, value: object, accepted: str) -> None:
        self.field = field
        self.value = value
        self.accepted = accepted
        shown = repr(value)
        if len(shown) > 80:
            shown = shown[:77] + "..."
        super().__init__(f"{field}: got {shown}; accepted: {accepted}")


class PlanningError(WireclearError):
    """A planning step could not produce an answer (e.g. unreachable pose)."""
