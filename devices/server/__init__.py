"""The device process: `DeviceServer` serves any `RigBackend` (`backend`: the MuJoCo rig, a real
rig's drivers, or the kinematic `fake_rig` for unit tests) over Zenoh. Imports
`devices.protocol`, `devices.security` and the backends; never skills, trees or the executive."""
