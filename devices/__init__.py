"""Devices: the wire protocol (`protocol`), the executive's clients (`client`), the device process
and its typed backend contract (`server`), credentials (`security`), fuzzing (`fuzz`) and the
MuJoCo rig (`rig`). Imports nothing from skills, trees or the executive."""
