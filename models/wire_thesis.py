"""Placeholder, filled in below."""

from __future__ import annotations


def simulate_thesis(*args: object, **kwargs: object) -> object:
    raise NotImplementedError
