"""Motion of the arms: collision-checked joint paths and straight tool lines, ruckig trajectories,
the target-grasp repository and the arms' FCL shapes, behind `MotionPlanner`. Imports
`models.robot`, `models.geometry` and `models.planning`."""
