"""Behaviour-tree leaves (py_trees): sense wire, estimate, simulate, allocate, grasp wire, move
wire, grasp target, extract, release, go home, and the guards. Thin: each leaf starts a goal or
a computation in `initialise`, polls it in `update` and cancels it in `terminate`; the maths is
in `models/` and `perception/`, reached through the typed seam in `services` (bound to the real
libraries by `bindings`), and devices only through the clients of `devices.client`. State moves
between leaves as typed blackboard values (`blackboard`). May import models, perception and
devices.client; never devices.rig, MuJoCo, trees or the executive."""
