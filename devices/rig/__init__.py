"""The simulated rig (MuJoCo 4): two ViperX 300s arms, a RealSense D435i, the panel, the wire and
the target. Entry point: `devices.rig.sim.SimRig` (a devices.server.backend.RigBackend);
scenarios: `devices.rig.scenario`; picture: `devices.rig.snapshot.write_snapshot`. See
docs/rig.md and docs/camera-model.md.

Modules: layout (fixed geometry), wire_rod (rod material and reference shape), camera_model,
scenario_spec (SPEC parsing, no MuJoCo), world_model (what a robot knows, no MuJoCo), scene_xml
(MJCF with the URDF robot), settle, obstruction, scenario_gen (drawing a scenario: MuJoCo),
scenario (both steps joined; the names callers import), arms, gripper, depth_render, d435_noise,
verdict, faults, mj_ik (test/snapshot helper IK), sim, snapshot: each imports only modules before
it (tests/devices/test_import_graph.py keeps the repository free of import cycles).
"""

import os

os.environ.setdefault("MUJOCO_GL", "egl")  # headless unless the caller chose a backend
