"""The wire protocol between the executive and the device processes: key expressions, versioned
msgspec schemas (`messages`) and the Zenoh session configuration (`session`). Imports msgspec,
zenoh, numpy and `devices.security`; nothing else of `devices/`."""
