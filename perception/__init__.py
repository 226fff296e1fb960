"""Perception, a pure library: one RGB-D frame in, a 20-node wire estimate out (`estimate`), the
thesis's method and the robust one. Imports numpy, scipy, OpenCV and `models.errors` /
`models.geometry`; never Zenoh, py_trees or MuJoCo."""
