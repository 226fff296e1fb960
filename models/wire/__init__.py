"""The wire: the planner's mass-spring model, its batched dynamics and equilibrium, the literal
thesis integrator, and the reach and strain limits of a wire move. Imports numpy, scipy and
`models.geometry`."""
