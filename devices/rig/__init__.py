"""The simulated rig (MuJoCo 4): two ViperX 300s arms, a RealSense D435i, the panel, the wire and
the target. Entry point: `devices.rig.sim.SimRig`; scenarios: `devices.rig.scenario`; picture:
`devices.rig.snapshot.write_snapshot`. See docs/rig.md and docs/camera-model.md.

Modules: layout (fixed geometry), wire_rod (rod material and reference shape), scene_xml (MJCF
with the URDF robot), settle, scenario, obstruction, arms, gripper, camera_model, depth_render,
d435_noise, verdict, faults, mj_ik (test/snapshot helper IK), sim, snapshot.
"""

import os

os.environ.setdefault("MUJOCO_GL", "egl")  # headless unless the caller chose a backend
