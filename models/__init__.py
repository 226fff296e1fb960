"""The maths, a pure library: `geometry` (curves, the scene and world model, free space, FCL),
`wire` (the mass-spring model and its solvers), `planning` (the clearing planner, its ladder,
allocation, wire grasps and moves), `motion` (collision-checked arm motion) and `robot` (URDF,
kinematics, hand wrench); `errors` and `units` are shared by all. Never imports Zenoh, py_trees,
MuJoCo, skills, devices or the executive."""
