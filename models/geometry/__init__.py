"""Geometry: curves (Bezier, Frenet frames, resampling), the scene file, the target plane and its
free-space test, and FCL collision between the scene and candidate wires. Imports numpy, scipy,
shapely, FCL and `models.errors` / `models.units` only."""
