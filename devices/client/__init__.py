"""The executive's side of the devices: the small client interfaces (`interfaces`) that skills
depend on, and their Zenoh implementations. Imports `devices.protocol` only."""
