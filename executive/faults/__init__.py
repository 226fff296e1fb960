"""Fault injection for missions: `--fault` specs and their schedule (`spec`), the wrappers that make
the executive's clients misbehave (`wrappers`) and the fault matrix (`matrix`)."""
