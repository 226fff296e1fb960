"""Placeholder, filled in below."""

from __future__ import annotations


def equilibrium_batch(*args: object, **kwargs: object) -> object:
    raise NotImplementedError
